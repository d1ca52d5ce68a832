"""Hock-Schittkowski 13: degenerate cusp (constraint qualification fails)."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 13: degenerate cusp (constraint qualification fails)"
x = ca.SX.sym("x", 2)
f = (x[0]-2)**2 + x[1]**2
g = (1-x[0])**3 - x[1]
lbg = 0
ubg = inf
lbx = 0
ubx = inf
x0 = [-2, -2]
f_opt = 1.0

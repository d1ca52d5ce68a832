"""Hock-Schittkowski 12: quadratic, ellipse inequality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 12: quadratic, ellipse inequality"
x = ca.SX.sym("x", 2)
f = 0.5*x[0]**2 + x[1]**2 - x[0]*x[1] - 7*x[0] - 7*x[1]
g = 25 - 4*x[0]**2 - x[1]**2
lbg = 0
ubg = inf
lbx = -inf
ubx = inf
x0 = [0, 0]
f_opt = -30.0

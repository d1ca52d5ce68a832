"""Hock-Schittkowski 10: linear, quadratic inequality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 10: linear, quadratic inequality"
x = ca.SX.sym("x", 2)
f = x[0] - x[1]
g = -3*x[0]**2 + 2*x[0]*x[1] - x[1]**2 + 1
lbg = 0
ubg = inf
lbx = -inf
ubx = inf
x0 = [-10, 10]
f_opt = -1.0

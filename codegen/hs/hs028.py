"""Hock-Schittkowski 28: quadratic, linear equality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 28: quadratic, linear equality"
x = ca.SX.sym("x", 3)
f = (x[0]+x[1])**2 + (x[1]+x[2])**2
g = x[0] + 2*x[1] + 3*x[2] - 1
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [-4, 1, 1]
f_opt = 0.0

"""Hock-Schittkowski 30: sphere, cylinder inequality, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 30: sphere, cylinder inequality, bounds"
x = ca.SX.sym("x", 3)
f = ca.sumsqr(x)
g = x[0]**2 + x[1]**2 - 1
lbg = 0
ubg = inf
lbx = [1, -10, -10]
ubx = 10
x0 = [1, 1, 1]
f_opt = 1.0

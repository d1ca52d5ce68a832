"""Hock-Schittkowski 6: quadratic, one equality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 6: quadratic, one equality"
x = ca.SX.sym("x", 2)
f = (1-x[0])**2
g = 10*(x[1]-x[0]**2)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [-1.2, 1]
f_opt = 0.0

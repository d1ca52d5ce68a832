"""Hock-Schittkowski 81: exponential of product, three equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 81: exponential of product, three equalities"
x = ca.SX.sym("x", 5)
f = ca.exp(x[0]*x[1]*x[2]*x[3]*x[4]) - 0.5*(x[0]**3 + x[1]**3 + 1)**2
g = ca.vertcat(ca.sumsqr(x) - 10, x[1]*x[2] - 5*x[3]*x[4], x[0]**3 + x[1]**3 + 1)
lbg = 0
ubg = 0
lbx = [-2.3, -2.3, -3.2, -3.2, -3.2]
ubx = [2.3, 2.3, 3.2, 3.2, 3.2]
x0 = [-2, 2, 2, -1, -1]
f_opt = 0.0539498478

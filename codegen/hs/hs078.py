"""Hock-Schittkowski 78: product, three equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 78: product, three equalities"
x = ca.SX.sym("x", 5)
f = x[0]*x[1]*x[2]*x[3]*x[4]
g = ca.vertcat(ca.sumsqr(x) - 10, x[1]*x[2] - 5*x[3]*x[4], x[0]**3 + x[1]**3 + 1)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [-2, 1.5, 2, -1, -1]
f_opt = -2.91970041

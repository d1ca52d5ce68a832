"""Hock-Schittkowski 71: cubic, product and sphere."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 71: cubic, product and sphere"
x = ca.SX.sym("x", 4)
f = x[0]*x[3]*(x[0] + x[1] + x[2]) + x[2]
g = ca.vertcat(x[0]*x[1]*x[2]*x[3], ca.sumsqr(x))
lbg = [25, 40]
ubg = [inf, 40]
lbx = 1
ubx = 5
x0 = [1, 5, 5, 1]
f_opt = 17.0140173

"""Hock-Schittkowski 55: exponential, six linear equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 55: exponential, six linear equalities"
x = ca.SX.sym("x", 6)
f = x[0] + 2*x[1] + 4*x[4] + ca.exp(x[0]*x[3])
g = ca.vertcat(x[0] + 2*x[1] + 5*x[4] - 6, x[0] + x[1] + x[2] - 3, x[3] + x[4] + x[5] - 2, x[0] + x[3] - 1, x[1] + x[4] - 2, x[2] + x[5] - 2)
lbg = 0
ubg = 0
lbx = 0
ubx = [1, inf, inf, 1, inf, inf]
x0 = [1, 2, 0, 0, 0, 2]
f_opt = 19.0/3.0

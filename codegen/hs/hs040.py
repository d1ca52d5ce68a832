"""Hock-Schittkowski 40: product, three equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 40: product, three equalities"
x = ca.SX.sym("x", 4)
f = -x[0]*x[1]*x[2]*x[3]
g = ca.vertcat(x[0]**3 + x[1]**2 - 1, x[0]**2*x[3] - x[2], x[3]**2 - x[1])
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [0.8, 0.8, 0.8, 0.8]
f_opt = -0.25

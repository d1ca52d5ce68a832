"""Hock-Schittkowski 39: linear, two equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 39: linear, two equalities"
x = ca.SX.sym("x", 4)
f = -x[0]
g = ca.vertcat(x[1] - x[0]**3 - x[2]**2, x[0]**2 - x[1] - x[3]**2)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [2, 2, 2, 2]
f_opt = -1.0

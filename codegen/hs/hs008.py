"""Hock-Schittkowski 8: constant objective, two equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 8: constant objective, two equalities"
x = ca.SX.sym("x", 2)
f = -1 + 0*x[0]
g = ca.vertcat(x[0]**2+x[1]**2-25, x[0]*x[1]-9)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [2, 1]
f_opt = -1.0

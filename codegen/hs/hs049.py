"""Hock-Schittkowski 49: sixth power, two linear equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 49: sixth power, two linear equalities"
x = ca.SX.sym("x", 5)
f = (x[0]-x[1])**2 + (x[2]-1)**2 + (x[3]-1)**4 + (x[4]-1)**6
g = ca.vertcat(x[0] + x[1] + x[2] + 4*x[3] - 7, x[2] + 5*x[4] - 6)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [10, 7, 2, -3, 0.8]
f_opt = 0.0

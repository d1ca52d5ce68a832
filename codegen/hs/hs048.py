"""Hock-Schittkowski 48: quadratic, two linear equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 48: quadratic, two linear equalities"
x = ca.SX.sym("x", 5)
f = (x[0]-1)**2 + (x[1]-x[2])**2 + (x[3]-x[4])**2
g = ca.vertcat(x[0] + x[1] + x[2] + x[3] + x[4] - 5, x[2] - 2*(x[3] + x[4]) + 3)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [3, 5, -3, 2, -2]
f_opt = 0.0

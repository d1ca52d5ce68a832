"""Hock-Schittkowski 44: bilinear, six linear inequalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 44: bilinear, six linear inequalities"
x = ca.SX.sym("x", 4)
f = x[0] - x[1] - x[2] - x[0]*x[2] + x[0]*x[3] + x[1]*x[2] - x[1]*x[3]
g = ca.vertcat(8 - x[0] - 2*x[1], 12 - 4*x[0] - x[1], 12 - 3*x[0] - 4*x[1], 8 - 2*x[2] - x[3], 8 - x[2] - 2*x[3], 5 - x[2] - x[3])
lbg = 0
ubg = inf
lbx = 0
ubx = inf
x0 = [0, 0, 0, 0]
f_opt = -15.0

"""Hock-Schittkowski 76: convex QP, three linear inequalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 76: convex QP, three linear inequalities"
x = ca.SX.sym("x", 4)
f = x[0]**2 + 0.5*x[1]**2 + x[2]**2 + 0.5*x[3]**2 - x[0]*x[2] + x[2]*x[3] - x[0] - 3*x[1] + x[2] - x[3]
g = ca.vertcat(5 - x[0] - 2*x[1] - x[2] - x[3], 4 - 3*x[0] - x[1] - 2*x[2] + x[3], x[1] + 4*x[2] - 1.5)
lbg = 0
ubg = inf
lbx = 0
ubx = inf
x0 = [0.5, 0.5, 0.5, 0.5]
f_opt = -4.681818181

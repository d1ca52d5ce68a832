"""Hock-Schittkowski 23: quadratic, five inequalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 23: quadratic, five inequalities"
x = ca.SX.sym("x", 2)
f = x[0]**2 + x[1]**2
g = ca.vertcat(x[0] + x[1] - 1, x[0]**2 + x[1]**2 - 1, 9*x[0]**2 + x[1]**2 - 9, x[0]**2 - x[1], x[1]**2 - x[0])
lbg = 0
ubg = inf
lbx = -50
ubx = 50
x0 = [3, 1]
f_opt = 2.0

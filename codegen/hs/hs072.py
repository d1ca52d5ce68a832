"""Hock-Schittkowski 72: linear, reciprocal inequalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 72: linear, reciprocal inequalities"
x = ca.SX.sym("x", 4)
f = 1 + x[0] + x[1] + x[2] + x[3]
g = ca.vertcat(0.0401 - 4/x[0] - 2.25/x[1] - 1/x[2] - 0.25/x[3], 0.010085 - 0.16/x[0] - 0.36/x[1] - 0.64/x[2] - 0.64/x[3])
lbg = 0
ubg = inf
lbx = 0.001
ubx = [4e5, 3e5, 2e5, 1e5]
x0 = [1, 1, 1, 1]
f_opt = 727.67937

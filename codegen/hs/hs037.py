"""Hock-Schittkowski 37: product, two linear inequalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 37: product, two linear inequalities"
x = ca.SX.sym("x", 3)
f = -x[0]*x[1]*x[2]
g = ca.vertcat(72 - x[0] - 2*x[1] - 2*x[2], x[0] + 2*x[1] + 2*x[2])
lbg = 0
ubg = inf
lbx = 0
ubx = 42
x0 = [10, 10, 10]
f_opt = -3456.0

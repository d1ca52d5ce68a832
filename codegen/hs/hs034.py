"""Hock-Schittkowski 34: linear, exponential inequalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 34: linear, exponential inequalities"
x = ca.SX.sym("x", 3)
f = -x[0]
g = ca.vertcat(x[1] - ca.exp(x[0]), x[2] - ca.exp(x[1]))
lbg = 0
ubg = inf
lbx = 0
ubx = [100, 100, 10]
x0 = [0, 1.05, 2.9]
f_opt = -math.log(math.log(10))

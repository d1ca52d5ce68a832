"""Hock-Schittkowski 64: posynomial."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 64: posynomial"
x = ca.SX.sym("x", 3)
f = 5*x[0] + 50000/x[0] + 20*x[1] + 72000/x[1] + 10*x[2] + 144000/x[2]
g = 1 - 4/x[0] - 32/x[1] - 120/x[2]
lbg = 0
ubg = inf
lbx = 1e-5
ubx = inf
x0 = [1, 1, 1]
f_opt = 6299.842428

"""Hock-Schittkowski 41: product, linear equality, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 41: product, linear equality, bounds"
x = ca.SX.sym("x", 4)
f = 2 - x[0]*x[1]*x[2]
g = x[0] + 2*x[1] + 2*x[2] - x[3]
lbg = 0
ubg = 0
lbx = 0
ubx = [1, 1, 1, 2]
x0 = [2, 2, 2, 2]
f_opt = 52.0/27.0

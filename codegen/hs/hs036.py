"""Hock-Schittkowski 36: product, linear inequality, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 36: product, linear inequality, bounds"
x = ca.SX.sym("x", 3)
f = -x[0]*x[1]*x[2]
g = 72 - x[0] - 2*x[1] - 2*x[2]
lbg = 0
ubg = inf
lbx = 0
ubx = [20, 11, 42]
x0 = [10, 10, 10]
f_opt = -3300.0

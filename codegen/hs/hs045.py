"""Hock-Schittkowski 45: product, bounds only."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 45: product, bounds only"
x = ca.SX.sym("x", 5)
f = 2 - x[0]*x[1]*x[2]*x[3]*x[4]/120
lbx = 0
ubx = [1, 2, 3, 4, 5]
x0 = [2, 2, 2, 2, 2]
f_opt = 1.0

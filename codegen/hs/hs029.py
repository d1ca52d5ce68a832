"""Hock-Schittkowski 29: product, ellipsoid."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 29: product, ellipsoid"
x = ca.SX.sym("x", 3)
f = -x[0]*x[1]*x[2]
g = -x[0]**2 - 2*x[1]**2 - 4*x[2]**2 + 48
lbg = 0
ubg = inf
lbx = -inf
ubx = inf
x0 = [1, 1, 1]
f_opt = -16*math.sqrt(2)

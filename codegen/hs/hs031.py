"""Hock-Schittkowski 31: quadratic, hyperbola, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 31: quadratic, hyperbola, bounds"
x = ca.SX.sym("x", 3)
f = 9*x[0]**2 + x[1]**2 + 9*x[2]**2
g = x[0]*x[1] - 1
lbg = 0
ubg = inf
lbx = [-10, 1, -10]
ubx = [10, 10, 1]
x0 = [1, 1, 1]
f_opt = 6.0

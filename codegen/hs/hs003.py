"""Hock-Schittkowski 3: quadratic, bound."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 3: quadratic, bound"
x = ca.SX.sym("x", 2)
f = x[1] + 1e-5*(x[1]-x[0])**2
lbx = [-inf, 0]
ubx = inf
x0 = [10, 1]
f_opt = 0.0

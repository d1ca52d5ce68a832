"""Hock-Schittkowski 32: quadratic, cubic inequality and simplex."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 32: quadratic, cubic inequality and simplex"
x = ca.SX.sym("x", 3)
f = (x[0] + 3*x[1] + x[2])**2 + 4*(x[0]-x[1])**2
g = ca.vertcat(6*x[1] + 4*x[2] - x[0]**3 - 3, 1 - x[0] - x[1] - x[2])
lbg = [0, 0]
ubg = [inf, 0]
lbx = 0
ubx = inf
x0 = [0.1, 0.7, 0.2]
f_opt = 1.0

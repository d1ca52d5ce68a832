"""Hock-Schittkowski 18: quadratic, two inequalities, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 18: quadratic, two inequalities, bounds"
x = ca.SX.sym("x", 2)
f = 0.01*x[0]**2 + x[1]**2
g = ca.vertcat(x[0]*x[1] - 25, x[0]**2 + x[1]**2 - 25)
lbg = 0
ubg = inf
lbx = [2, 0]
ubx = [50, 50]
x0 = [2, 2]
f_opt = 5.0

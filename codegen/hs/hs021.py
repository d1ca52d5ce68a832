"""Hock-Schittkowski 21: quadratic, linear inequality, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 21: quadratic, linear inequality, bounds"
x = ca.SX.sym("x", 2)
f = 0.01*x[0]**2 + x[1]**2 - 100
g = 10*x[0] - x[1] - 10
lbg = 0
ubg = inf
lbx = [2, -50]
ubx = [50, 50]
x0 = [-1, -1]
f_opt = -99.96

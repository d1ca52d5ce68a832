"""Hock-Schittkowski 46: sixth power, two equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 46: sixth power, two equalities"
x = ca.SX.sym("x", 5)
f = (x[0]-x[1])**2 + (x[2]-1)**2 + (x[3]-1)**4 + (x[4]-1)**6
g = ca.vertcat(x[0]**2*x[3] + ca.sin(x[3]-x[4]) - 1, x[1] + x[2]**4*x[3]**2 - 2)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [math.sqrt(2)/2, 1.75, 0.5, 2, 2]
f_opt = 0.0

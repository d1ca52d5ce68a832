"""Hock-Schittkowski 27: Rosenbrock-like, one equality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 27: Rosenbrock-like, one equality"
x = ca.SX.sym("x", 3)
f = 0.01*(x[0]-1)**2 + (x[1]-x[0]**2)**2
g = x[0] + x[2]**2 + 1
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [2, 2, 2]
f_opt = 0.04

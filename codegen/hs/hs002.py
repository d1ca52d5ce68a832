"""Hock-Schittkowski 2: Rosenbrock, x2 >= 1.5."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 2: Rosenbrock, x2 >= 1.5"
x = ca.SX.sym("x", 2)
f = 100*(x[1]-x[0]**2)**2 + (1-x[0])**2
lbx = [-inf, 1.5]
ubx = inf
x0 = [-2, 1]
f_opt = 0.0504261879

"""Hock-Schittkowski 1: Rosenbrock, x2 >= -1.5."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 1: Rosenbrock, x2 >= -1.5"
x = ca.SX.sym("x", 2)
f = 100*(x[1]-x[0]**2)**2 + (1-x[0])**2
lbx = [-inf, -1.5]
ubx = inf
x0 = [-2, 1]
# Least-squares form (f = 0.5 |r|^2) for Gauss-Newton.
r = ca.vertcat(math.sqrt(200)*(x[1]-x[0]**2), math.sqrt(2)*(1-x[0]))
f_opt = 0.0

"""Hock-Schittkowski 17: Rosenbrock, two inequalities, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 17: Rosenbrock, two inequalities, bounds"
x = ca.SX.sym("x", 2)
f = 100*(x[1]-x[0]**2)**2 + (1-x[0])**2
g = ca.vertcat(x[1]**2 - x[0], x[0]**2 - x[1])
lbg = 0
ubg = inf
lbx = [-2, -inf]
ubx = [0.5, 1]
x0 = [-2, 1]
f_opt = 1.0

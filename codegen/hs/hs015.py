"""Hock-Schittkowski 15: Rosenbrock, two inequalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 15: Rosenbrock, two inequalities"
x = ca.SX.sym("x", 2)
f = 100*(x[1]-x[0]**2)**2 + (1-x[0])**2
g = ca.vertcat(x[0]*x[1] - 1, x[0] + x[1]**2)
lbg = 0
ubg = inf
lbx = -inf
ubx = [0.5, inf]
x0 = [-2, 1]
f_opt = 306.5

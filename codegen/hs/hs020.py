"""Hock-Schittkowski 20: Rosenbrock, three inequalities, infeasible start."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 20: Rosenbrock, three inequalities, infeasible start"
x = ca.SX.sym("x", 2)
f = 100*(x[1]-x[0]**2)**2 + (1-x[0])**2
g = ca.vertcat(x[0] + x[1]**2, x[0]**2 + x[1], x[0]**2 + x[1]**2 - 1)
lbg = 0
ubg = inf
lbx = [-0.5, -inf]
ubx = [0.5, inf]
x0 = [-2, 1]
f_opt = 81.5 - 25 * math.sqrt(3)  # 38.19872981 at x* = (0.5, sqrt(3)/2)

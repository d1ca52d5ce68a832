"""Hock-Schittkowski 14: quadratic, equality and ellipse."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 14: quadratic, equality and ellipse"
x = ca.SX.sym("x", 2)
f = (x[0]-2)**2 + (x[1]-1)**2
g = ca.vertcat(x[0] - 2*x[1] + 1, -x[0]**2/4 - x[1]**2 + 1)
lbg = [0, 0]
ubg = [0, inf]
lbx = -inf
ubx = inf
x0 = [2, 2]
f_opt = 9 - 2.875*math.sqrt(7)

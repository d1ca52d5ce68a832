"""Hock-Schittkowski 22: quadratic, linear and parabola."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 22: quadratic, linear and parabola"
x = ca.SX.sym("x", 2)
f = (x[0]-2)**2 + (x[1]-1)**2
g = ca.vertcat(-x[0] - x[1] + 2, -x[0]**2 + x[1])
lbg = 0
ubg = inf
lbx = -inf
ubx = inf
x0 = [2, 2]
f_opt = 1.0

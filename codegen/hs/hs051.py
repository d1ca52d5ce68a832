"""Hock-Schittkowski 51: quadratic, three linear equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 51: quadratic, three linear equalities"
x = ca.SX.sym("x", 5)
f = (x[0]-x[1])**2 + (x[1]+x[2]-2)**2 + (x[3]-1)**2 + (x[4]-1)**2
g = ca.vertcat(x[0] + 3*x[1] - 4, x[2] + x[3] - 2*x[4], x[1] - x[4])
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [2.5, 0.5, 2, -1, 0.5]
f_opt = 0.0

"""Hock-Schittkowski 61: quadratic, two equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 61: quadratic, two equalities"
x = ca.SX.sym("x", 3)
f = 4*x[0]**2 + 2*x[1]**2 + 2*x[2]**2 - 33*x[0] + 16*x[1] - 24*x[2]
g = ca.vertcat(3*x[0] - 2*x[1]**2 - 7, 4*x[0] - x[2]**2 - 11)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [0, 0, 0]
f_opt = -143.6461422

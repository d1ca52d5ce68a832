"""Hock-Schittkowski 63: quadratic, plane and sphere."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 63: quadratic, plane and sphere"
x = ca.SX.sym("x", 3)
f = 1000 - x[0]**2 - 2*x[1]**2 - x[2]**2 - x[0]*x[1] - x[0]*x[2]
g = ca.vertcat(8*x[0] + 14*x[1] + 7*x[2] - 56, ca.sumsqr(x) - 25)
lbg = 0
ubg = 0
lbx = 0
ubx = inf
x0 = [2, 2, 2]
f_opt = 961.7151721

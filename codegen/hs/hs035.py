"""Hock-Schittkowski 35: convex QP (Beale)."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 35: convex QP (Beale)"
x = ca.SX.sym("x", 3)
f = 9 - 8*x[0] - 6*x[1] - 4*x[2] + 2*x[0]**2 + 2*x[1]**2 + x[2]**2 + 2*x[0]*x[1] + 2*x[0]*x[2]
g = 3 - x[0] - x[1] - 2*x[2]
lbg = 0
ubg = inf
lbx = 0
ubx = inf
x0 = [0.5, 0.5, 0.5]
f_opt = 1.0/9.0

"""Hock-Schittkowski 50: quartic, three linear equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 50: quartic, three linear equalities"
x = ca.SX.sym("x", 5)
f = (x[0]-x[1])**2 + (x[1]-x[2])**2 + (x[2]-x[3])**4 + (x[3]-x[4])**2
g = ca.vertcat(x[0] + 2*x[1] + 3*x[2] - 6, x[1] + 2*x[2] + 3*x[3] - 6, x[2] + 2*x[3] + 3*x[4] - 6)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [35, -31, 11, 5, -5]
f_opt = 0.0

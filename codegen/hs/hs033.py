"""Hock-Schittkowski 33: cubic, cone and sphere."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 33: cubic, cone and sphere"
x = ca.SX.sym("x", 3)
f = (x[0]-1)*(x[0]-2)*(x[0]-3) + x[2]
g = ca.vertcat(x[2]**2 - x[1]**2 - x[0]**2, ca.sumsqr(x) - 4)
lbg = 0
ubg = inf
lbx = 0
ubx = [inf, inf, 5]
x0 = [0, 0, 3]
f_opt = math.sqrt(2) - 6

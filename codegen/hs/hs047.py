"""Hock-Schittkowski 47: quartic, three equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 47: quartic, three equalities"
x = ca.SX.sym("x", 5)
f = (x[0]-x[1])**2 + (x[1]-x[2])**3 + (x[2]-x[3])**4 + (x[3]-x[4])**4
g = ca.vertcat(x[0] + x[1]**2 + x[2]**3 - 3, x[1] - x[2]**2 + x[3] - 1, x[0]*x[4] - 1)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [2, math.sqrt(2), -1, 2 - math.sqrt(2), 0.5]
f_opt = 0.0

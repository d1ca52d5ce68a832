"""Hock-Schittkowski 26: quartic, one equality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 26: quartic, one equality"
x = ca.SX.sym("x", 3)
f = (x[0]-x[1])**2 + (x[1]-x[2])**4
g = (1+x[1]**2)*x[0] + x[2]**4 - 3
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [-2.6, 2, 2]
f_opt = 0.0

"""Hock-Schittkowski 7: log objective, one equality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 7: log objective, one equality"
x = ca.SX.sym("x", 2)
f = ca.log(1+x[0]**2) - x[1]
g = (1+x[0]**2)**2 + x[1]**2 - 4
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [2, 2]
f_opt = -math.sqrt(3)

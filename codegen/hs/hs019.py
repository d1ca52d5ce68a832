"""Hock-Schittkowski 19: cubic, two circles."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 19: cubic, two circles"
x = ca.SX.sym("x", 2)
f = (x[0]-10)**3 + (x[1]-20)**3
g = ca.vertcat((x[0]-5)**2 + (x[1]-5)**2 - 100, -(x[1]-5)**2 - (x[0]-6)**2 + 82.81)
lbg = 0
ubg = inf
lbx = [13, 0]
ubx = [100, 100]
x0 = [20.1, 5.84]
f_opt = -6961.81381

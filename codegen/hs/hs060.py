"""Hock-Schittkowski 60: quartic, one equality, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 60: quartic, one equality, bounds"
x = ca.SX.sym("x", 3)
f = (x[0]-1)**2 + (x[0]-x[1])**2 + (x[1]-x[2])**4
g = x[0]*(1 + x[1]**2) + x[2]**4 - 4 - 3*math.sqrt(2)
lbg = 0
ubg = 0
lbx = -10
ubx = 10
x0 = [2, 2, 2]
f_opt = 0.0325682003

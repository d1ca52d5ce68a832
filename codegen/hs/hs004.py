"""Hock-Schittkowski 4: cubic, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 4: cubic, bounds"
x = ca.SX.sym("x", 2)
f = (x[0]+1)**3/3 + x[1]
lbx = [1, 0]
ubx = inf
x0 = [1.125, 0.125]
f_opt = 8.0/3.0

"""Hock-Schittkowski 110: logarithmic barrier-like, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 110: logarithmic barrier-like, bounds"
x = ca.SX.sym("x", 10)
f = sum(ca.log(x[i]-2)**2 + ca.log(10-x[i])**2 for i in range(10)) - (x[0]*x[1]*x[2]*x[3]*x[4]*x[5]*x[6]*x[7]*x[8]*x[9])**0.2
lbx = 2.001
ubx = 9.999
x0 = [9]*10
f_opt = -45.77846971

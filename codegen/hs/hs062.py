"""Hock-Schittkowski 62: logarithmic, simplex."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 62: logarithmic, simplex"
x = ca.SX.sym("x", 3)
f = -32.174*(255*ca.log((x[0]+x[1]+x[2]+0.03)/(0.09*x[0]+x[1]+x[2]+0.03)) + 280*ca.log((x[1]+x[2]+0.03)/(0.07*x[1]+x[2]+0.03)) + 290*ca.log((x[2]+0.03)/(0.13*x[2]+0.03)))
g = x[0] + x[1] + x[2] - 1
lbg = 0
ubg = 0
lbx = 0
ubx = 1
x0 = [0.7, 0.2, 0.1]
f_opt = -26272.51448

"""Hock-Schittkowski 11: quadratic, quadratic inequality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 11: quadratic, quadratic inequality"
x = ca.SX.sym("x", 2)
f = (x[0]-5)**2 + x[1]**2 - 25
g = -x[0]**2 + x[1]
lbg = 0
ubg = inf
lbx = -inf
ubx = inf
x0 = [4.9, 0.1]
f_opt = -8.498464223

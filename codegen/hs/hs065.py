"""Hock-Schittkowski 65: quadratic, sphere, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 65: quadratic, sphere, bounds"
x = ca.SX.sym("x", 3)
f = (x[0]-x[1])**2 + (x[0]+x[1]-10)**2/9 + (x[2]-5)**2
g = 48 - ca.sumsqr(x)
lbg = 0
ubg = inf
lbx = [-4.5, -4.5, -5]
ubx = [4.5, 4.5, 5]
x0 = [-5, 5, 0]
f_opt = 0.9535288567

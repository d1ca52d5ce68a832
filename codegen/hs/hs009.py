"""Hock-Schittkowski 9: trigonometric, linear equality."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 9: trigonometric, linear equality"
x = ca.SX.sym("x", 2)
f = ca.sin(ca.pi*x[0]/12)*ca.cos(ca.pi*x[1]/16)
g = 4*x[0] - 3*x[1]
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [0, 0]
f_opt = -0.5

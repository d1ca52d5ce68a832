"""Hock-Schittkowski 5: trigonometric, bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 5: trigonometric, bounds"
x = ca.SX.sym("x", 2)
f = ca.sin(x[0]+x[1]) + (x[0]-x[1])**2 - 1.5*x[0] + 2.5*x[1] + 1
lbx = [-1.5, -3]
ubx = [4, 3]
x0 = [0, 0]
f_opt = -math.sqrt(3)/2 - math.pi/3

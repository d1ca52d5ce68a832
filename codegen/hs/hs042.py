"""Hock-Schittkowski 42: quadratic, two equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 42: quadratic, two equalities"
x = ca.SX.sym("x", 4)
f = (x[0]-1)**2 + (x[1]-2)**2 + (x[2]-3)**2 + (x[3]-4)**2
g = ca.vertcat(x[0] - 2, x[2]**2 + x[3]**2 - 2)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
x0 = [1, 1, 1, 1]
f_opt = 28 - 10*math.sqrt(2)

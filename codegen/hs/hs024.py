"""Hock-Schittkowski 24: cubic, triangle."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 24: cubic, triangle"
x = ca.SX.sym("x", 2)
s3 = math.sqrt(3)
f = ((x[0]-3)**2 - 9)*x[1]**3/(27*s3)
g = ca.vertcat(x[0]/s3 - x[1], x[0] + s3*x[1], -x[0] - s3*x[1] + 6)
lbg = 0
ubg = inf
lbx = 0
ubx = inf
x0 = [1, 0.5]
f_opt = -1.0

"""Hock-Schittkowski 43: Rosen-Suzuki."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 43: Rosen-Suzuki"
x = ca.SX.sym("x", 4)
f = x[0]**2 + x[1]**2 + 2*x[2]**2 + x[3]**2 - 5*x[0] - 5*x[1] - 21*x[2] + 7*x[3]
g = ca.vertcat(8 - x[0]**2 - x[1]**2 - x[2]**2 - x[3]**2 - x[0] + x[1] - x[2] + x[3], 10 - x[0]**2 - 2*x[1]**2 - x[2]**2 - 2*x[3]**2 + x[0] + x[3], 5 - 2*x[0]**2 - x[1]**2 - x[2]**2 - 2*x[0] + x[1] + x[3])
lbg = 0
ubg = inf
lbx = -inf
ubx = inf
x0 = [0, 0, 0, 0]
f_opt = -44.0

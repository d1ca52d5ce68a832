"""Hock-Schittkowski 75: load flow, a = 0.48."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 75: load flow, a = 0.48"
x = ca.SX.sym("x", 4)
a = 0.48
f = 3*x[0] + 1e-6*x[0]**3 + 2*x[1] + 2e-6/3*x[1]**3
g = ca.vertcat(x[3] - x[2] + a, x[2] - x[3] + a,
    1000*ca.sin(-x[2] - 0.25) + 1000*ca.sin(-x[3] - 0.25) + 894.8 - x[0],
    1000*ca.sin(x[2] - 0.25) + 1000*ca.sin(x[2] - x[3] - 0.25) + 894.8 - x[1],
    1000*ca.sin(x[3] - 0.25) + 1000*ca.sin(x[3] - x[2] - 0.25) + 1294.8)
lbg = [0, 0, 0, 0, 0]
ubg = [inf, inf, 0, 0, 0]
lbx = [0, 0, -a, -a]
ubx = [1200, 1200, a, a]
x0 = [0, 0, 0, 0]
f_opt = 5174.4129

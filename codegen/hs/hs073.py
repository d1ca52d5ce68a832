"""Hock-Schittkowski 73: cattle feed, chance constraint."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 73: cattle feed, chance constraint"
x = ca.SX.sym("x", 4)
f = 24.55*x[0] + 26.75*x[1] + 39*x[2] + 40.5*x[3]
g = ca.vertcat(2.3*x[0] + 5.6*x[1] + 11.1*x[2] + 1.3*x[3] - 5, 12*x[0] + 11.9*x[1] + 41.8*x[2] + 52.1*x[3] - 21 - 1.645*ca.sqrt(0.28*x[0]**2 + 0.19*x[1]**2 + 20.5*x[2]**2 + 0.62*x[3]**2), x[0] + x[1] + x[2] + x[3] - 1)
lbg = [0, 0, 0]
ubg = [inf, inf, 0]
lbx = 0
ubx = inf
x0 = [1, 1, 1, 1]
f_opt = 29.894378

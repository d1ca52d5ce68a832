"""Hock-Schittkowski 106: heat exchanger design (badly scaled)."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 106: heat exchanger design (badly scaled)"
x = ca.SX.sym("x", 8)
f = x[0] + x[1] + x[2]
g = ca.vertcat(1 - 0.0025*(x[3] + x[5]), 1 - 0.0025*(x[4] + x[6] - x[3]), 1 - 0.01*(x[7] - x[4]), x[0]*x[5] - 833.33252*x[3] - 100*x[0] + 83333.333, x[1]*x[6] - 1250*x[4] - x[1]*x[3] + 1250*x[3], x[2]*x[7] - 1250000 - x[2]*x[4] + 2500*x[4])
lbg = 0
ubg = inf
lbx = [100, 1000, 1000, 10, 10, 10, 10, 10]
ubx = [10000, 10000, 10000, 1000, 1000, 1000, 1000, 1000]
x0 = [5000, 5000, 5000, 200, 350, 150, 225, 425]
f_opt = 7049.248021

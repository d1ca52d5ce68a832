"""Hock-Schittkowski 112: chemical equilibrium."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 112: chemical equilibrium"
x = ca.SX.sym("x", 10)
c = [-6.089, -17.164, -34.054, -5.914, -24.721, -14.986, -24.1, -10.708, -26.662, -22.179]
S = sum(x[j] for j in range(10))
f = sum(x[j]*(c[j] + ca.log(x[j]/S)) for j in range(10))
g = ca.vertcat(x[0] + 2*x[1] + 2*x[2] + x[5] + x[9] - 2, x[3] + 2*x[4] + x[5] + x[6] - 1, x[2] + x[6] + x[7] + 2*x[8] + x[9] - 1)
lbg = 0
ubg = 0
lbx = 1e-6
ubx = inf
x0 = [0.1]*10
f_opt = -47.76109026

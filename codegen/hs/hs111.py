"""Hock-Schittkowski 111: chemical equilibrium (exponential variables)."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 111: chemical equilibrium (exponential variables)"
x = ca.SX.sym("x", 10)
c = [-6.089, -17.164, -34.054, -5.914, -24.721, -14.986, -24.1, -10.708, -26.662, -22.179]
e = [ca.exp(x[j]) for j in range(10)]
S = sum(e)
f = sum(e[j]*(c[j] + x[j] - ca.log(S)) for j in range(10))
g = ca.vertcat(e[0] + 2*e[1] + 2*e[2] + e[5] + e[9] - 2, e[3] + 2*e[4] + e[5] + e[6] - 1, e[2] + e[6] + e[7] + 2*e[8] + e[9] - 1)
lbg = 0
ubg = 0
lbx = -100
ubx = 100
x0 = [-2.3]*10
f_opt = -47.76109026

"""Hock-Schittkowski 104: reactor design (signomial)."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 104: reactor design (signomial)"
x = ca.SX.sym("x", 8)
fo = 0.4*x[0]**0.67*x[6]**-0.67 + 0.4*x[1]**0.67*x[7]**-0.67 + 10 - x[0] - x[1]
f = fo
g = ca.vertcat(1 - 0.0588*x[4]*x[6] - 0.1*x[0], 1 - 0.0588*x[5]*x[7] - 0.1*x[0] - 0.1*x[1], 1 - 4*x[2]/x[4] - 2*x[2]**-0.71/x[4] - 0.0588*x[2]**-1.3*x[6], 1 - 4*x[3]/x[5] - 2*x[3]**-0.71/x[5] - 0.0588*x[3]**-1.3*x[7], fo)
lbg = [0, 0, 0, 0, 0.1]
ubg = [inf, inf, inf, inf, 4.2]
lbx = 0.1
ubx = 10
x0 = [6, 3, 0.4, 0.2, 6, 6, 1, 0.5]
f_opt = 3.9511634396

"""Hock-Schittkowski 83: Colville no. 3 (Himmelblau)."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 83: Colville no. 3 (Himmelblau)"
x = ca.SX.sym("x", 5)
f = 5.3578547*x[2]**2 + 0.8356891*x[0]*x[4] + 37.293239*x[0] - 40792.141
g = ca.vertcat(85.334407 + 0.0056858*x[1]*x[4] + 0.0006262*x[0]*x[3] - 0.0022053*x[2]*x[4], 80.51249 + 0.0071317*x[1]*x[4] + 0.0029955*x[0]*x[1] + 0.0021813*x[2]**2, 9.300961 + 0.0047026*x[2]*x[4] + 0.0012547*x[0]*x[2] + 0.0019085*x[2]*x[3])
lbg = [0, 90, 20]
ubg = [92, 110, 25]
lbx = [78, 33, 27, 27, 27]
ubx = [102, 45, 45, 45, 45]
x0 = [78, 33, 27, 27, 27]
f_opt = -30665.53867

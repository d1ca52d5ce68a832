"""Hock-Schittkowski 100: polynomial, four inequalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 100: polynomial, four inequalities"
x = ca.SX.sym("x", 7)
f = (x[0]-10)**2 + 5*(x[1]-12)**2 + x[2]**4 + 3*(x[3]-11)**2 + 10*x[4]**6 + 7*x[5]**2 + x[6]**4 - 4*x[5]*x[6] - 10*x[5] - 8*x[6]
g = ca.vertcat(127 - 2*x[0]**2 - 3*x[1]**4 - x[2] - 4*x[3]**2 - 5*x[4], 282 - 7*x[0] - 3*x[1] - 10*x[2]**2 - x[3] + x[4], 196 - 23*x[0] - x[1]**2 - 6*x[5]**2 + 8*x[6], -4*x[0]**2 - x[1]**2 + 3*x[0]*x[1] - 2*x[2]**2 - 5*x[5] + 11*x[6])
lbg = 0
ubg = inf
lbx = -inf
ubx = inf
x0 = [1, 2, 0, 4, 0, 1, 1]
f_opt = 680.6300573

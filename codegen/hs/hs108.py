"""Hock-Schittkowski 108: largest hexagon of unit diameter."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 108: largest hexagon of unit diameter"
x = ca.SX.sym("x", 9)
f = -0.5*(x[0]*x[3] - x[1]*x[2] + x[2]*x[8] - x[4]*x[8] + x[4]*x[7] - x[5]*x[6])
g = ca.vertcat(1 - x[2]**2 - x[3]**2, 1 - x[8]**2, 1 - x[4]**2 - x[5]**2, 1 - x[0]**2 - (x[1]-x[8])**2, 1 - (x[0]-x[4])**2 - (x[1]-x[5])**2, 1 - (x[0]-x[6])**2 - (x[1]-x[7])**2, 1 - (x[2]-x[4])**2 - (x[3]-x[5])**2, 1 - (x[2]-x[6])**2 - (x[3]-x[7])**2, 1 - x[6]**2 - (x[7]-x[8])**2, x[0]*x[3] - x[1]*x[2], x[2]*x[8], -x[4]*x[8], x[4]*x[7] - x[5]*x[6])
lbg = 0
ubg = inf
lbx = [-inf]*8 + [0]
ubx = inf
x0 = [1]*9
f_opt = -0.8660254038

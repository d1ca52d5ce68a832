"""Hock-Schittkowski 38: Colville (Wood), bounds."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 38: Colville (Wood), bounds"
x = ca.SX.sym("x", 4)
f = 100*(x[1]-x[0]**2)**2 + (1-x[0])**2 + 90*(x[3]-x[2]**2)**2 + (1-x[2])**2 + 10.1*((x[1]-1)**2 + (x[3]-1)**2) + 19.8*(x[1]-1)*(x[3]-1)
lbx = -10
ubx = 10
x0 = [-3, -1, -3, -1]
f_opt = 0.0

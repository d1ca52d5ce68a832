"""Hock-Schittkowski 25: data fitting, 99 residuals."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 25: data fitting, 99 residuals"
x = ca.SX.sym("x", 3)
r = []
for i in range(1, 100):
    u = 25 + (-50*math.log(0.01*i))**(2.0/3.0)
    r.append(-0.01*i + ca.exp(-(u - x[1])**x[2]/x[0]))
f = ca.sumsqr(ca.vertcat(*r))
# Least-squares form (f = 0.5 |r|^2) for Gauss-Newton.
r = math.sqrt(2)*ca.vertcat(*r)
lbx = [0.1, 0, 0]
ubx = [100, 25.6, 5]
x0 = [100, 12.5, 3]
f_opt = 0.0

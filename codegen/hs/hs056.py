"""Hock-Schittkowski 56: product, trigonometric equalities."""
import math

import casadi as ca

inf = ca.inf
doc = "Hock-Schittkowski 56: product, trigonometric equalities"
x = ca.SX.sym("x", 7)
f = -x[0]*x[1]*x[2]
g = ca.vertcat(x[0] - 4.2*ca.sin(x[3])**2, x[1] - 4.2*ca.sin(x[4])**2, x[2] - 4.2*ca.sin(x[5])**2, x[0] + 2*x[1] + 2*x[2] - 7.2*ca.sin(x[6])**2)
lbg = 0
ubg = 0
lbx = -inf
ubx = inf
a = math.asin(math.sqrt(1/4.2))
b = math.asin(math.sqrt(5/7.2))
x0 = [1, 1, 1, a, a, a, b]
f_opt = -3.456

"""Minimum-time double integrator with a speed limit, trapezoidal
transcription on N intervals (scaling family of `seawalk bench nlp --scaling`).

Move a unit mass from rest at p = 0 to rest at p = 1 in minimum time T with
|u| <= 1 and v <= V_MAX. Variables `[p_0..p_N, v_0..v_N, u_0..u_{N-1}, T]`
(n = 3N + 3); constraints: the trapezoidal position update
`p_{k+1} = p_k + h/2 (v_k + v_{k+1})` and `v_{k+1} = v_k + h u_k` with
`h = T/N` (2N), and the four boundary values (m = 2N + 4); control and speed
limits are variable bounds. The continuous optimum (accelerate, cruise at
V_MAX, brake) is T = 1/V_MAX + V_MAX = 2.5; with N a multiple of 5 its
switching times 0.2 T and 0.8 T lie on the grid, piecewise-constant u is
exact and the trapezoid integrates the piecewise-linear v exactly, so the
discrete optimum is exactly 2.5.
"""
import casadi as ca

V_MAX = 0.5
INSTANCES = {f"n{N}": {"N": N} for N in (30, 100, 300, 1000)}


def build(N):
    p = ca.SX.sym("p", N + 1)
    v = ca.SX.sym("v", N + 1)
    u = ca.SX.sym("u", N)
    T = ca.SX.sym("T")
    h = T / N
    g = []
    for k in range(N):
        g.append(p[k + 1] - p[k] - 0.5 * h * (v[k] + v[k + 1]))
        g.append(v[k + 1] - v[k] - h * u[k])
    g += [p[0], v[0], p[N] - 1.0, v[N]]
    inf = ca.inf
    lbx = [-inf] * (N + 1) + [-V_MAX] * (N + 1) + [-1.0] * N + [0.1]
    ubx = [inf] * (N + 1) + [V_MAX] * (N + 1) + [1.0] * N + [100.0]
    # Start: a straight-line move at constant speed over T = 4, no control.
    x0 = [k / N for k in range(N + 1)] + [0.25] * (N + 1) + [0.0] * N + [4.0]
    return dict(
        x=ca.vertcat(p, v, u, T),
        f=T,
        g=ca.vertcat(*g),
        lbg=0.0,
        ubg=0.0,
        lbx=lbx,
        ubx=ubx,
        x0=x0,
        f_opt=1.0 / V_MAX + V_MAX,
        doc=f"Minimum-time double integrator with speed limit, trapezoidal, N = {N}",
    )

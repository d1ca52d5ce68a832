"""Hanging chain of N rigid links (scaling family of `seawalk bench nlp
--scaling`): minimise the potential energy of N uniform links of length
L = 2/N between the fixed ends (0, 0) and (1, 0).

Variables: the interior joints `(x_1, y_1, ..., x_{N-1}, y_{N-1})`
(n = 2N - 2); constraints: each link's squared length equals L^2 (m = N
nonconvex equalities). Objective: the sum of the link midpoints' heights,
`sum_k (y_{k-1} + y_k) / 2`.

`f_opt` comes from the equilibrium of the discrete chain, independently of
any optimiser: the objective puts half of each link's weight L on each of
its joints, so the horizontal tension H is the same in every link and the
vertical one grows by L per joint, `tan(theta_k) = (k - (N + 1)/2) L / H`
for link k = 1..N; H follows from the span `sum_k L cos(theta_k) = 1` by
bisection, then the heights by summing `L sin(theta_k)`.
"""
import math

import casadi as ca

INSTANCES = {f"n{N}": {"N": N} for N in (30, 100, 300, 1000)}


def equilibrium(N):
    """The optimal objective from the force balance (see the module doc)."""
    L = 2.0 / N

    def span(H):
        return sum(L / math.sqrt(1.0 + ((k - (N + 1) / 2) * L / H) ** 2) for k in range(1, N + 1))

    lo, hi = 1e-9, 1e9  # span(H) increases with H from ~0 to N L = 2 > 1
    for _ in range(300):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if span(mid) < 1.0 else (lo, mid)
    H = math.sqrt(lo * hi)
    y, f = 0.0, 0.0
    for k in range(1, N + 1):
        t = (k - (N + 1) / 2) * L / H
        dy = L * t / math.sqrt(1.0 + t * t)
        f += y + 0.5 * dy
        y += dy
    return f


def build(N):
    L = 2.0 / N
    z = ca.SX.sym("z", 2 * (N - 1))
    xs = [0.0] + [z[2 * i] for i in range(N - 1)] + [1.0]
    ys = [0.0] + [z[2 * i + 1] for i in range(N - 1)] + [0.0]
    f = sum(0.5 * (ys[k] + ys[k + 1]) for k in range(N))
    g = [(xs[k + 1] - xs[k]) ** 2 + (ys[k + 1] - ys[k]) ** 2 - L * L for k in range(N)]
    # Start: a symmetric V of the right total length (feasible), each half
    # a straight segment from an end to the lowest point.
    depth = math.sqrt(1.0 - 0.25)
    x0 = []
    for i in range(1, N):
        s = i / N
        x0 += [s, -depth * (2 * s if s <= 0.5 else 2 * (1 - s))]
    return dict(
        x=z,
        f=f,
        g=ca.vertcat(*g),
        lbg=0.0,
        ubg=0.0,
        lbx=-ca.inf,
        ubx=ca.inf,
        x0=x0,
        f_opt=equilibrium(N),
        doc=f"Hanging chain of N = {N} links (discrete catenary)",
    )

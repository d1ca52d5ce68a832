#!/usr/bin/env python3
"""The step planner's NLP (seawalk src/planner, paper (15)-(16)) built
independently with CasADi and solved by Ipopt, for `seawalk bench planner`
and tests/planner_ipopt.rs.

    seawalk-side JSON on stdin -> one JSON object on stdout

Input: {"settings": {...}, "states": [...], "repeat": N}. Everything else is
rebuilt here from the settings: the clamped uniform knot vector (CasADi's
`bspline`, derivatives by AD), the contact sequence and the load split
alpha, the CoP bounds with their margin ramp, the acceleration integral by
Gauss-Legendre quadrature per knot interval. Unlike the Rust planner, all
spline coefficients are variables and x, xd, xdd at t = 0 are equality
constraints. Ipopt's time is the median wall time of `repeat` calls of the
solver object (construction excluded), printing off.
"""
import json
import statistics
import sys
import time

import casadi as ca
import numpy as np


def smooth_alpha(u):
    u = min(max(u, 0.0), 1.0)
    return 1.0 - (10 * u**3 - 15 * u**4 + 6 * u**5)


def contact_sequence(s, st):
    """List of (t0, t1, tau0, rear, front) with feet as ('known', x_rel)
    or ('var', k); returns (segments, touchdowns)."""
    prev_rel = st["previous_x"] - st["stance_x"]
    in_ssp = st["phase"] == "ssp"
    tau = st["t_in_phase"]
    t, k = 0.0, 0
    cur = ("known", 0.0)
    rear = ("known", prev_rel)
    segs, tds = [], []
    first = True
    while t < s["horizon"]:
        if in_ssp:
            t1 = t + s["t_ssp"] - tau
            segs.append((t, t1, tau, cur, None))
            t = t1
            if t < s["horizon"]:
                tds.append(t)
                rear, cur = cur, ("var", k)
                k += 1
        else:
            t1 = t + s["t_dsp"] - tau
            front = ("known", 0.0) if first else cur
            segs.append((t, t1, tau, rear, front))
            cur = front
            t = t1
        first = False
        in_ssp = not in_ssp
        tau = 0.0
    return segs, tds


def support(s, segs, t):
    seg = next((g for g in segs if t < g[1]), segs[-1])
    t0, _, tau0, rear, front = seg
    if front is None:
        return [(rear, 1.0)]
    a = smooth_alpha((t - t0 + tau0) / s["t_dsp"])
    return [(rear, a), (front, 1.0 - a)]


class Basis:
    """Numeric basis rows of CasADi's B-spline (value, 1st, 2nd derivative)."""

    def __init__(self, s):
        deg, nc, T = s["degree"], s["n_coeffs"], s["horizon"]
        bp = np.linspace(0.0, T, nc - deg + 1)
        self.knots = [0.0] * deg + list(bp) + [T] * deg
        c = ca.MX.sym("c", nc)
        t = ca.MX.sym("t")
        x = ca.bspline(t, c.T, [self.knots], [deg], 1, {})
        xd = ca.jacobian(x, t)
        xdd = ca.jacobian(xd, t)
        f = ca.Function("f", [t, c], [x, xd, xdd])
        self.nc = nc
        self.eye = np.eye(nc)
        self.f = f.map(nc)

    def rows(self, t):
        out = self.f(t, self.eye)
        return [np.array(o).ravel() for o in out]


def build(s, st, basis):
    nc = s["n_coeffs"]
    segs, tds = contact_sequence(s, st)
    K = len(tds)
    h = st.get("com_z") or s["com_height"]
    g = s["gravity"]
    v = ca.SX.sym("v", nc + K)
    c, d = v[:nc], v[nc:]
    x0 = st["com"][0] - st["stance_x"]
    cons, lbg, ubg = [], [], []
    b0, b1, b2 = basis.rows(0.0)
    for row, val in zip((b0, b1, b2), (x0, st["com"][1], st["com"][2])):
        cons.append(ca.dot(ca.DM(row), c))
        lbg.append(val)
        ubg.append(val)
    heel, toe, frac_end = s["heel"], s["toe"], s["cop_fraction"]
    mid, half = 0.5 * (heel + toe), 0.5 * (toe - heel)
    n_grid = int(round(s["horizon"] / s["grid_dt"])) + 1
    for j in range(n_grid):
        t = min(j * s["grid_dt"], s["horizon"])
        r0, _, r2 = basis.rows(t)
        r = 0
        for foot, share in support(s, segs, t):
            r = r + share * (foot[1] if foot[0] == "known" else d[foot[1]])
        cop = ca.dot(ca.DM(r0), c) - h / g * ca.dot(ca.DM(r2), c) - r
        ramp = min(max(t / s["margin_ramp"], 0.0), 1.0) if s["margin_ramp"] > 0 else 1.0
        frac = 1.0 - (1.0 - frac_end) * ramp
        cons.append(cop)
        lbg.append(mid - half * frac)
        ubg.append(mid + half * frac)
        cons.append(ca.dot(ca.DM(r2), c))
        lbg.append(-s["mu"] * g)
        ubg.append(s["mu"] * g)
    for k in range(K):
        cons.append(d[k] - (d[k - 1] if k > 0 else 0.0))
        lbg.append(s["step_min"])
        ubg.append(s["step_max"])
    # Cost (15) and the tie-break.
    e0, e1, _ = basis.rows(s["horizon"])
    x_hat = x0 + st["v_des"] * s["horizon"]
    J = s["w_terminal_pos"] * (x_hat - ca.dot(ca.DM(e0), c)) ** 2
    J += s["w_terminal_vel"] * (st["v_des"] - ca.dot(ca.DM(e1), c)) ** 2
    xi, wi = np.polynomial.legendre.leggauss(6)
    acc = 0
    for a, b in zip(basis.knots[:-1], basis.knots[1:]):
        if b <= a:
            continue
        for xg, wg in zip(xi, wi):
            tq = 0.5 * (a + b) + 0.5 * (b - a) * xg
            _, _, rq = basis.rows(tq)
            acc = acc + 0.5 * (b - a) * wg * ca.dot(ca.DM(rq), c) ** 2
    J += s["w_accel"] * acc
    l_nom = st["v_des"] * (s["t_ssp"] + s["t_dsp"])
    for k in range(K):
        J += s["w_tie_break"] * (d[k] - (d[k - 1] if k > 0 else 0.0) - l_nom) ** 2
    nlp = {"x": v, "f": J, "g": ca.vertcat(*cons)}
    return nlp, lbg, ubg, K


def main():
    req = json.load(sys.stdin)
    s = req["settings"]
    repeat = max(1, int(req.get("repeat", 5)))
    basis = Basis(s)
    opts = {
        "print_time": False,
        "ipopt.print_level": 0,
        # Tight and exact: no bound relaxation, and a barrier driven close
        # to zero, so Ipopt's optimum is feasible to round-off like ours and
        # not pushed off the inactive rows (footholds have little curvature:
        # only the tie-break's) and the two can agree to 1e-6.
        "ipopt.tol": 1e-13,
        "ipopt.mu_strategy": "adaptive",
        "ipopt.mu_min": 1e-16,
        "ipopt.constr_viol_tol": 1e-12,
        "ipopt.bound_relax_factor": 0.0,
        "ipopt.hessian_constant": "yes",
        "ipopt.jac_c_constant": "yes",
        "ipopt.jac_d_constant": "yes",
        "ipopt.sb": "yes",
    }
    out = []
    for st in req["states"]:
        nlp, lbg, ubg, K = build(s, st, basis)
        solver = ca.nlpsol("planner", "ipopt", nlp, opts)
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            sol = solver(x0=0, lbg=lbg, ubg=ubg)
            times.append(time.perf_counter() - t0)
        stats = solver.stats()
        v = np.array(sol["x"]).ravel()
        nc = s["n_coeffs"]
        out.append(
            {
                "success": bool(stats["success"]),
                "status": stats["return_status"],
                "iterations": int(stats["iter_count"]),
                "solve_time_s": statistics.median(times),
                "f": float(sol["f"]),
                "coeffs": v[:nc].tolist(),
                "footholds": (v[nc:] + st["stance_x"]).tolist(),
            }
        )
    json.dump({"results": out}, sys.stdout)


if __name__ == "__main__":
    main()

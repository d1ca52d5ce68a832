#!/usr/bin/env python3
"""The step primitive's NLP (seawalk src/gait, Sec. IV) rebuilt in CasADi and
solved by Ipopt, for `seawalk bench gait`.

    seawalk-side JSON on stdin -> one JSON object on stdout

The NLP is the identical one, not a look-alike: the per-grid-point chain is
the same symbolic graph the codegen emits (`codegen.gait.build_gait_point`
on the same URDF, whose SHA-256 must match the compiled kernels'), and the
linear structure comes from seawalk as data: each grid point's affine input
map `u_j = G_j z + h_j` (spline basis rows times the cyclic projector), the
derived outputs (tau_m, thetad as combinations of kernel outputs), every
constraint row (one or two terms over those outputs, with its bounds) and
every cost residual. The variables are the free coefficients z.

Before solving, f and g are evaluated at the points seawalk sent and must
agree with seawalk's values to 1e-9 (relative, floor 1); otherwise the
script stops with exit code 1. Then Ipopt solves from seawalk's initial
guess with the exact Hessian of the Lagrangian and with limited-memory
BFGS (`hessians`: [[mode, wall-time cap in s], ...]); every result is
returned. Derivatives are CasADi's AD of the same
graph, evaluated by CasADi's virtual machine (no code generation for
Ipopt). Times are wall times of the solver call (construction excluded),
printing off.
"""
import json
import os
import sys
import time

import casadi as ca
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from codegen.emit_rust import prepare  # noqa: E402
from codegen.gait import N_IN, N_OUT, build_gait_point  # noqa: E402
from codegen.urdf import foot_extent, read_urdf  # noqa: E402

AGREE_TOL = 1e-9


def fail(msg, code=2):
    print(f"error: gait_ipopt: {msg}", file=sys.stderr)
    sys.exit(code)


def bound(v, inf):
    return inf if v is None else float(v)


def build(req):
    robot = read_urdf(os.path.join(ROOT, req["urdf"]))
    if robot.sha256 != req["urdf_sha256"]:
        fail(f"{req['urdf']} (sha256 {robot.sha256[:12]}) is not the URDF seawalk's kernels were generated from ({req['urdf_sha256'][:12]})")
    u, out = build_gait_point(robot, foot_extent(robot, "r_sole"))
    # Exactly as codegen/gen_gait.py prepares the kernel it emits.
    point = prepare("gait_point", [u], [out])
    pts = req["points"]
    npt, n = len(pts), req["n"]
    if req["n_in"] != N_IN or req["n_out"] != N_OUT:
        fail(f"kernel sizes {req['n_in']}/{req['n_out']} differ from codegen's {N_IN}/{N_OUT}")
    # u_j = G_j z + h_j, stacked: row N_IN j + i.
    gi, gj, gv, h = [], [], [], []
    for j, p in enumerate(pts):
        ptr = p["ptr"]
        for i in range(N_IN):
            for e in range(ptr[i], ptr[i + 1]):
                gi.append(N_IN * j + i)
                gj.append(p["cols"][e])
                gv.append(p["vals"][e])
        h.extend(p["h"])
    G = ca.DM.triplet(gi, gj, ca.DM(gv), N_IN * npt, n)
    # Derived outputs (rows N_OUT.. of the extended outputs).
    der = req["derived"]
    ne = N_OUT + len(der)
    di, dj, dv = [], [], []
    for d, terms in enumerate(der):
        for o, c in terms:
            di.append(d)
            dj.append(o)
            dv.append(c)
    D = ca.DM.triplet(di, dj, ca.DM(dv), max(len(der), 1), N_OUT)

    def rows_matrix(rows):
        ri, rj, rv = [], [], []
        for r, row in enumerate(rows):
            for o, c in row["terms"]:
                ri.append(r)
                rj.append(row["point"] * ne + o)
                rv.append(c)
        return ca.DM.triplet(ri, rj, ca.DM(rv), len(rows), ne * npt)

    R = rows_matrix(req["rows"])
    Rr = rows_matrix(req["residuals"])
    z = ca.MX.sym("z", n)
    U = ca.reshape(ca.mtimes(G, z) + ca.DM(h), N_IN, npt)
    OUT = point.map(npt, "serial")(U)
    EXT = ca.vertcat(OUT, ca.mtimes(D, OUT)[: len(der), :]) if der else OUT
    v = ca.vec(EXT)
    g = ca.mtimes(R, v)
    r = ca.mtimes(Rr, v)
    f = 0.5 * ca.dot(r, r)
    lbg = [bound(row["lo"], -np.inf) for row in req["rows"]]
    ubg = [bound(row["hi"], np.inf) for row in req["rows"]]
    return z, f, g, lbg, ubg


def agreement(z, f, g, checks):
    """Largest relative (floor 1) difference of f and g at seawalk's points."""
    fg = ca.Function("fg", [z], [f, g])
    worst_f = worst_g = 0.0
    for c in checks:
        fv, gv = fg(c["z"])
        fv, gv = float(fv), np.asarray(gv).ravel()
        gr = np.asarray(c["g"])
        df = abs(fv - c["f"]) / max(1.0, abs(c["f"]))
        dg = float(np.max(np.abs(gv - gr) / np.maximum(1.0, np.abs(gr))))
        # NaN (a failed evaluation on either side) counts as disagreement.
        worst_f = df if not df <= worst_f else worst_f
        worst_g = dg if not dg <= worst_g else worst_g
    return worst_f, worst_g


def solve(z, f, g, lbg, ubg, x0, hessian, max_wall, tol, max_iter):
    opts = {
        "ipopt.max_wall_time": float(max_wall),
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.tol": tol,
        "ipopt.max_iter": max_iter,
        "ipopt.hessian_approximation": hessian,
    }
    s = ca.nlpsol("gait", "ipopt", {"x": z, "f": f, "g": g}, opts)
    t0 = time.perf_counter()
    sol = s(x0=x0, lbg=lbg, ubg=ubg)
    dt = time.perf_counter() - t0
    st = s.stats()
    it = st.get("iterations", {})
    last = lambda k: float(it[k][-1]) if it.get(k) else None  # noqa: E731
    return {
        "hessian": hessian,
        "status": st.get("return_status", "unknown"),
        "success": bool(st.get("success", False)),
        "iterations": int(st.get("iter_count", -1)),
        "time_s": dt,
        "f": float(sol["f"]),
        "inf_pr": last("inf_pr"),
        "inf_du": last("inf_du"),
        "x": np.asarray(sol["x"]).ravel().tolist(),
    }


def main():
    try:
        req = json.load(sys.stdin)
    except json.JSONDecodeError as e:
        fail(f"stdin is not JSON: {e}")
    z, f, g, lbg, ubg = build(req)
    wf, wg = agreement(z, f, g, req["checks"])
    reply = {"agreement": {"f": wf, "g": wg, "tol": AGREE_TOL, "points": len(req["checks"])}}
    if not (wf <= AGREE_TOL and wg <= AGREE_TOL):
        print(json.dumps(reply))
        fail(f"the CasADi NLP differs from seawalk's (f {wf:.2e}, g {wg:.2e} > {AGREE_TOL:g})", 1)
    reply["solves"] = [
        solve(z, f, g, lbg, ubg, req["x0"], hess, wall, req["tol"], req["max_iter"])
        for hess, wall in req["hessians"]
    ]
    print(json.dumps(reply))


if __name__ == "__main__":
    main()

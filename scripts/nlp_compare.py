#!/usr/bin/env python3
"""Solve the NLP test set (codegen/hs/*.py) with Ipopt, CasADi's bundled
`nlpsol('ipopt')`, and optionally with seawalk's SQP (`seawalk nlp solve
NAME --json`), and write a side-by-side table as JSON.

    python3 scripts/nlp_compare.py --seawalk target/release/seawalk
    python3 scripts/nlp_compare.py --ipopt-only --stdout     # used by `seawalk bench nlp`
    python3 scripts/nlp_compare.py --scaling --ipopt-only --stdout   # `bench nlp --scaling`

A family file (`codegen/scaling/*.py`: `build(**kw)` and `INSTANCES`)
stands for one problem per instance, named `STEM_SUFFIX` as the generator
names them.

Ipopt's time is the median wall time of `repeat` calls of the solver object
(construction excluded), with printing off; `--ipopt-max-cpu` and
`--ipopt-max-iter` cap each call (Ipopt's `max_cpu_time`, `max_iter`), and
a call that hits a cap is not repeated: its row reports Ipopt's status
(`Maximum_CpuTime_Exceeded`, ...) with `capped` true, so its time is a
lower bound on Ipopt's; seawalk's is the median of as
many in-process solves (setup included). A result counts as a success
when the solver reports success and the objective matches the published
optimum to 1e-6 relative (absolute near zero).
"""
import argparse
import glob
import json
import math
import os
import runpy
import statistics
import subprocess
import sys
import time

import casadi as ca

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def matches(f, f_opt, tol=1e-6):
    if f is None or f_opt is None or not math.isfinite(f):
        return False
    return abs(f - f_opt) <= tol * max(1.0, abs(f_opt))


def dm(v, n):
    d = ca.DM(v)
    vals = [float(d[i]) for i in range(d.numel())]
    return vals * n if len(vals) == 1 and n != 1 else vals


def problems(path):
    """(name, definitions) of every problem of a problem or family file."""
    ns = runpy.run_path(path)
    stem = os.path.splitext(os.path.basename(path))[0]
    if "build" not in ns:
        return [(stem, ns)]
    return [(f"{stem}_{suffix}", ns["build"](**kw)) for suffix, kw in ns["INSTANCES"].items()]


# Ipopt's return statuses of a run stopped by a limit rather than by convergence.
CAPPED = {"Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded", "Maximum_Iterations_Exceeded"}


def ipopt_solve(ns, repeat, max_cpu=None, max_iter=None):
    x = ns["x"]
    n = x.numel()
    g = ns.get("g", ca.SX(0, 1))
    m = ca.SX(g).numel()
    nlp = {"x": x, "f": ns["f"], "g": g}
    opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}
    if max_cpu is not None:
        opts["ipopt.max_cpu_time"] = float(max_cpu)
    if max_iter is not None:
        opts["ipopt.max_iter"] = int(max_iter)
    solver = ca.nlpsol("s", "ipopt", nlp, opts)
    args = {"x0": dm(ns["x0"], n), "lbx": dm(ns["lbx"], n), "ubx": dm(ns["ubx"], n)}
    if m:
        args["lbg"] = dm(ns.get("lbg", 0), m)
        args["ubg"] = dm(ns.get("ubg", 0), m)
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        sol = solver(**args)
        times.append(time.perf_counter() - t)
        st = solver.stats()
        if st["return_status"] in CAPPED:
            break
    f = float(sol["f"])
    return {
        "status": st["return_status"],
        "success": bool(st["success"]),
        "capped": st["return_status"] in CAPPED,
        "f": f,
        "iterations": int(st["iter_count"]),
        "solve_time_s": statistics.median(times),
        "f_opt": ns.get("f_opt"),
    }


def seawalk_solve(exe, name, repeat):
    cmd = [exe, "nlp", "solve", name, "--json", "--repeat", str(repeat)]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        return {"status": "error", "error": out.stderr.strip()}
    return json.loads(out.stdout)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", help="glob of problem files (default codegen/hs/*.py)")
    ap.add_argument("--scaling", action="store_true", help="the scaling families, codegen/scaling/*.py")
    ap.add_argument("--max-grid", type=int, help="only family instances with grid size N at most this")
    ap.add_argument("--seawalk", help="path of the seawalk binary to compare")
    ap.add_argument("--ipopt-only", action="store_true")
    ap.add_argument("--repeat", type=int, default=5, help="timed Ipopt runs per problem")
    ap.add_argument("--ipopt-max-cpu", type=float, help="Ipopt's max_cpu_time per call [s]")
    ap.add_argument("--ipopt-max-iter", type=int, help="Ipopt's max_iter per call")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "nlp-compare.json"))
    ap.add_argument("--stdout", action="store_true", help="print the JSON instead of writing it")
    a = ap.parse_args(argv)
    rows = []
    pattern = a.problems or os.path.join(ROOT, "codegen", "scaling" if a.scaling else "hs", "*.py")
    todo = [p for path in sorted(glob.glob(pattern)) for p in problems(path)]
    if a.max_grid is not None:
        todo = [(k, v) for k, v in todo if not k.rsplit("_n", 1)[-1].isdigit() or int(k.rsplit("_n", 1)[-1]) <= a.max_grid]
    for name, ns in todo:
        row = {"name": name, "n": ca.SX(ns["x"]).numel(), "m": ca.SX(ns.get("g", ca.SX(0, 1))).numel()}
        ip = ipopt_solve(ns, a.repeat, a.ipopt_max_cpu, a.ipopt_max_iter)
        row["f_opt"] = ip.pop("f_opt")
        ip["matches_f_opt"] = matches(ip["f"], row["f_opt"])
        row["ipopt"] = ip
        if a.seawalk and not a.ipopt_only:
            sw = seawalk_solve(a.seawalk, name, a.repeat)
            sw["matches_f_opt"] = matches(sw.get("f"), row["f_opt"])
            row["seawalk"] = sw
            t_i, t_s = ip["solve_time_s"], sw.get("solve_time_s")
            row["time_ratio"] = (t_s / t_i) if t_s and t_i else None
        rows.append(row)
        if not a.stdout:
            line = f"{name:8} ipopt {ip['status'][:16]:16} f={ip['f']:.10g} it={ip['iterations']:3d} {1e3*ip['solve_time_s']:.2f} ms"
            if "seawalk" in row:
                sw = row["seawalk"]
                line += f" | seawalk {sw.get('status', '?')[:16]:16} f={sw.get('f', float('nan')):.10g} it={sw.get('iterations', -1):3d}"
            print(line)
    summary = {"problems": len(rows)}
    for solver in ("ipopt", "seawalk"):
        ok = [r for r in rows if solver in r and r[solver].get("matches_f_opt")]
        if any(solver in r for r in rows):
            summary[f"{solver}_success"] = len(ok)
    ratios = [r["time_ratio"] for r in rows if r.get("time_ratio")]
    if ratios:
        summary["median_time_ratio"] = statistics.median(ratios)
    doc = {"summary": summary, "problems": rows}
    text = json.dumps(doc, indent=1)
    if a.stdout:
        print(text)
    else:
        os.makedirs(os.path.dirname(a.out), exist_ok=True)
        tmp = a.out + ".tmp"
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, a.out)
        print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""`python3 -m codegen nlp PROBLEM.py [...] --out DIR`: any NLP to Rust.

A problem file defines, at module level, with CasADi SX and `nlpsol` names:
`x`, `f`, `g`, `lbx`, `ubx`, `lbg`, `ubg`, `x0`, optionally `p`, `p0`,
`f_opt` (published optimum), `doc`, and `r`: least-squares residuals with
`f = 0.5 |r|^2` (checked numerically), which add a residual-Jacobian kernel
for Gauss-Newton. The problem's name is the file stem.

A *family* file (a transcription parameterised by its grid size, e.g.
`codegen/scaling/double_integrator.py`) instead defines `build(**kw)`,
returning a dictionary of those definitions, and `INSTANCES`, a dictionary
`suffix -> kw`: each instance becomes the problem `STEM_SUFFIX`.

For each problem this writes `DIR/NAME.rs` with exact kernels (objective,
gradient, constraints, the structural nonzeros of the constraint Jacobian
and of the lower triangle of the Hessian of `sigma f + lambda^T g`, and of
the residual Jacobian, each with its row/column pattern in CasADi's
column-compressed order) through the shared emitter, so the code grows with
the nonzeros, plus a `seawalk_generated::nlp::NlpDescriptor` named `DESC`; then it rewrites the
registry `DIR/mod.rs` from every module present in DIR (so problems are
discovered automatically) and `DIR/descriptor.rs`.
"""
import argparse
import glob
import hashlib
import math
import os
import runpy
import sys
import tempfile

import casadi as ca

from .emit_rust import EmitError, emit_function, rust_str
from .errors import CodegenError, short
from .outdir import prepare as prepare_out
from .outdir import write_files
from .stamp import REGEN_NLP as REGEN
from .stamp import combined_sha256, compare_trees, header, rust_consts, source_hashes

DEFAULT_PROBLEMS = ("codegen/hs/*.py", "codegen/scaling/*.py")
DEFAULT_OUT = "generated/nlp"


def _generator():
    """(hashes, combined sha256) of the NLP generator's own sources."""
    hashes = source_hashes("nlp")
    return hashes, combined_sha256(hashes)

DESCRIPTOR_RS = '''//! Plain description of one generated NLP: dimensions, bounds, start and
//! the exact derivative kernels. Matrices are sparse: a kernel writes only
//! the structural nonzeros, in column-compressed order, and `*_rows` /
//! `*_cols` give each nonzero's position (same order).

/// Kernel `out = k(x, p)`.
pub type Kernel = fn(x: &[f64], p: &[f64], out: &mut [f64]);
/// Kernel `out = H(x, p, sigma, lambda)` of `sigma f + lambda^T g`.
pub type HessKernel = fn(x: &[f64], p: &[f64], sigma: f64, lambda: &[f64], out: &mut [f64]);

/// One NLP `min f s.t. lbg <= g <= ubg, lbx <= x <= ubx`.
pub struct NlpDescriptor {
    /// Problem name (the definition file's stem).
    pub name: &'static str,
    /// One-line description.
    pub doc: &'static str,
    /// Path of the definition file the module came from.
    pub source: &'static str,
    /// SHA-256 of the definition file (staleness check).
    pub source_sha256: &'static str,
    /// Number of variables.
    pub n: usize,
    /// Number of constraints.
    pub m: usize,
    /// Number of parameters.
    pub np: usize,
    /// Standard starting point.
    pub x0: &'static [f64],
    /// Variable lower bounds.
    pub lbx: &'static [f64],
    /// Variable upper bounds.
    pub ubx: &'static [f64],
    /// Constraint lower bounds.
    pub lbg: &'static [f64],
    /// Constraint upper bounds.
    pub ubg: &'static [f64],
    /// Default parameter values.
    pub p0: &'static [f64],
    /// Published optimal objective value, if known.
    pub f_opt: Option<f64>,
    /// Objective (out: 1).
    pub f: Kernel,
    /// Gradient (out: n).
    pub grad: Kernel,
    /// Constraints (out: m).
    pub g: Kernel,
    /// Jacobian nonzeros (out: `jac_rows.len()`).
    pub jac: Kernel,
    /// Row of each Jacobian nonzero.
    pub jac_rows: &'static [usize],
    /// Column of each Jacobian nonzero (nondecreasing).
    pub jac_cols: &'static [usize],
    /// Lower-triangle Lagrangian Hessian nonzeros (out: `hess_rows.len()`).
    pub hess: HessKernel,
    /// Row of each Hessian nonzero (>= its column).
    pub hess_rows: &'static [usize],
    /// Column of each Hessian nonzero (nondecreasing).
    pub hess_cols: &'static [usize],
    /// Number of least-squares residuals (`f = 0.5 |r|^2`), 0 if none.
    pub nr: usize,
    /// Residual Jacobian nonzeros (out: `jr_rows.len()`).
    pub jr: Kernel,
    /// Row of each residual Jacobian nonzero.
    pub jr_rows: &'static [usize],
    /// Column of each residual Jacobian nonzero (nondecreasing).
    pub jr_cols: &'static [usize],
}
'''


def lit(v, path="?", what="value"):
    v = float(v)
    if math.isinf(v):
        return "f64::INFINITY" if v > 0 else "f64::NEG_INFINITY"
    if math.isnan(v):
        raise CodegenError(path, what, "NaN in problem data")
    r = repr(v)
    return r if ("." in r or "e" in r) else r + ".0"


def vec(v, n, what, path):
    """A length-n float list from a scalar, list or DM; broadcasts scalars."""
    try:
        d = ca.DM(v)
    except Exception as e:  # CasADi raises NotImplementedError/RuntimeError
        raise CodegenError(path, what, f"not numeric: {e}") from None
    vals = [float(d[i]) for i in range(d.numel())]
    if len(vals) == 1 and n != 1:
        vals = vals * n
    if len(vals) != n:
        raise CodegenError(path, what, f"has {len(vals)} entries, expected {n}")
    for i, v in enumerate(vals):
        if math.isnan(v):
            raise CodegenError(path, f"{what}[{i}]", "is NaN")
    return vals


def run_file(path):
    """Run a problem or family file and return its module dictionary."""
    if not os.path.isfile(path):
        raise CodegenError(path, "file", "does not exist")
    try:
        return runpy.run_path(path)
    except Exception as e:
        raise CodegenError(path, "module", f"failed to run: {type(e).__name__}: {e}") from None


def instances(path):
    """The (name, definitions) of every problem a file defines: one for a
    plain problem file, one per `INSTANCES` entry for a family file."""
    ns = run_file(path)
    stem = os.path.splitext(os.path.basename(path))[0]
    if "build" not in ns:
        return [(stem, check_defs(path, ns))]
    inst = ns.get("INSTANCES")
    if not isinstance(inst, dict) or not inst:
        raise CodegenError(path, "INSTANCES", "a family file (with build) needs a non-empty dict suffix -> keyword arguments")
    out = []
    for suffix, kw in inst.items():
        try:
            defs = ns["build"](**kw)
        except Exception as e:
            raise CodegenError(path, f"build({kw})", f"failed: {type(e).__name__}: {e}") from None
        out.append((f"{stem}_{suffix}", check_defs(f"{path} [{suffix}]", dict(defs))))
    return out


def check_defs(path, ns):
    """Check the required definitions of one problem."""
    for key in ("x", "f", "lbx", "ubx", "x0"):
        if key not in ns:
            raise CodegenError(path, key, "missing module-level definition")
    if not isinstance(ns["x"], ca.SX) or not ns["x"].is_valid_input():
        raise CodegenError(path, "x", "must be a CasADi SX symbol vector")
    return ns


RUST_KEYWORDS = set(
    "as break const continue crate else enum extern false fn for if impl in let loop match mod move mut "
    "pub ref return self Self static struct super trait true type unsafe use where while async await dyn "
    "abstract become box do final macro override priv typeof unsized virtual yield try gen union".split()
)


def check_name(path, name):
    """The file stem becomes a Rust module and function prefix: it must be an identifier."""
    import re

    if not re.fullmatch(r"[a-z_][a-z0-9_]*", name) or name == "_":
        raise CodegenError(path, "file name", f"'{name}' is not usable as a Rust module name: use lower-case letters, digits and _ (not starting with a digit)")
    if name in RUST_KEYWORDS or name in ("mod", "descriptor"):
        raise CodegenError(path, "file name", f"'{name}' is reserved (a Rust keyword or a registry file): rename the file")


def check_symbols(path, ns, x, p):
    """Every symbol in f, g, r must be one of x or p (else CasADi cannot build the kernels)."""
    known = {str(v) for v in ca.symvar(ca.vertcat(ca.vec(x), ca.vec(p)))}
    for key in ("f", "g", "r"):
        if key not in ns:
            continue
        try:
            e = ca.SX(ns[key]) if not isinstance(ns[key], list) else ca.vertcat(*ns[key])
        except Exception as err:  # CasADi raises NotImplementedError/RuntimeError
            raise CodegenError(path, key, f"not a CasADi SX expression: {short(err)}") from None
        free = sorted({str(v) for v in ca.symvar(e)} - known)
        if free:
            raise CodegenError(path, key, f"depends on symbols that are neither x nor p: {', '.join(free[:5])}")


def rust_array(vals):
    return "&[" + ", ".join(lit(v) for v in vals) + "]"


def generate(path, name, ns):
    """Return the Rust source of problem `name` with definitions `ns` from `path`."""
    x = ns["x"]
    n = x.numel()
    g = ns.get("g", ca.SX(0, 1))
    g = ca.vec(ca.SX(g)) if not isinstance(g, list) else ca.vertcat(*g)
    m = g.numel()
    p = ns.get("p", ca.SX(0, 1))
    np_ = p.numel()
    check_symbols(path, ns, x, p)
    f = ca.SX(ns["f"])
    if f.numel() != 1:
        raise CodegenError(path, "f", f"must be scalar, has {f.numel()} entries")
    lbx = vec(ns["lbx"], n, "lbx", path)
    ubx = vec(ns["ubx"], n, "ubx", path)
    x0 = vec(ns["x0"], n, "x0", path)
    lbg = vec(ns.get("lbg", []), m, "lbg", path) if m else []
    ubg = vec(ns.get("ubg", []), m, "ubg", path) if m else []
    p0 = vec(ns.get("p0", []), np_, "p0", path) if np_ else []
    for lo, hi, what in ((lbx, ubx, "lbx"), (lbg, ubg, "lbg")):
        for i, (a, b) in enumerate(zip(lo, hi)):
            if a > b:
                raise CodegenError(path, f"{what}[{i}]", f"lower bound {a} exceeds upper bound {b}")
    f_opt = ns.get("f_opt")
    if f_opt is not None and not isinstance(f_opt, (int, float)):
        raise CodegenError(path, "f_opt", f"must be a number, got {type(f_opt).__name__}")
    doc = str(ns.get("doc", name))

    sigma = ca.SX.sym("sigma")
    lam = ca.SX.sym("lam", m)
    ins = [x] + ([p] if np_ else [])
    kernels = []
    kernels.append(("f", ca.Function(f"{name}_f", ins, [f]), "objective"))
    kernels.append(("grad", ca.Function(f"{name}_grad", ins, [ca.densify(ca.gradient(f, x))]), "gradient"))
    if m:
        kernels.append(("g", ca.Function(f"{name}_g", ins, [g]), "constraints"))
        kernels.append(("jac", ca.Function(f"{name}_jac", ins, [ca.jacobian(g, x)]),
                        "constraint Jacobian nonzeros (column-compressed)"))
    lag = sigma * f + (ca.dot(lam, g) if m else 0)
    hins = ins + [sigma] + ([lam] if m else [])
    hess = ca.tril(ca.hessian(lag, x)[0])
    kernels.append(("hess", ca.Function(f"{name}_hess", hins, [hess]),
                    "lower-triangle Hessian nonzeros of sigma f + lambda^T g (column-compressed)"))
    nr = 0
    if "r" in ns:
        r = ca.vec(ca.SX(ns["r"]))
        nr = r.numel()
        check = ca.Function("check", ins, [f - 0.5 * ca.sumsqr(r)])
        for shift in (0.0, 0.1):
            pt = [v + shift for v in x0]
            diff = float(check(pt, p0) if np_ else check(pt))
            fv = float(ca.Function("fv", ins, [f])(pt, p0) if np_ else ca.Function("fv", ins, [f])(pt))
            if abs(diff) > 1e-9 * (1 + abs(fv)):
                raise CodegenError(path, "r", f"f - 0.5 |r|^2 = {diff:.3e} at x0 + {shift}: f must equal 0.5 |r|^2")
        kernels.append(("jr", ca.Function(f"{name}_jr", ins, [ca.jacobian(r, x)]),
                        "residual Jacobian nonzeros (column-compressed)"))

    with open(path, "rb") as fh:
        sha = hashlib.sha256(fh.read()).hexdigest()
    src = os.path.relpath(path).replace(os.sep, "/")
    if src.startswith(".."):
        src = os.path.basename(path)
    out = [
        header(f"'{src}'", sha, REGEN, _generator()[1]),
        f"//! {' '.join(doc.split())}",
        "use super::NlpDescriptor;",
        "",
    ]
    nnz = {}
    pattern = {}
    for key, fn, what in kernels:
        ins_names = ["x", "p", "sigma", "lambda"][: fn.n_in()] if np_ else ["x", "sigma", "lambda"][: fn.n_in()]
        sparse = key in ("jac", "hess", "jr")
        try:
            out.append(emit_function(fn, fn.name(), f"{name}: {what}.", dense=not sparse,
                                     in_names=ins_names, out_names=["out"]))
        except EmitError as e:
            raise CodegenError(path, key, str(e)) from None
        sp = fn.sparsity_out(0)
        nnz[key] = sp.nnz()
        if sparse:
            pattern[key] = f"&{fn.name().upper()}_OUT_ROWS", f"&{fn.name().upper()}_OUT_COLS"
    for key in ("jac", "hess", "jr"):
        pattern.setdefault(key, ("&[]", "&[]"))
        nnz.setdefault(key, 0)
    ax = lambda v, k: f"<&[f64; {k}]>::try_from({v}).expect(\"{name}: {v} length\")"
    axm = lambda v, k: f"<&mut [f64; {k}]>::try_from({v}).expect(\"{name}: out length\")"
    pa = f", {ax('p', np_)}" if np_ else ""
    out.append(f"fn f(x: &[f64], p: &[f64], out: &mut [f64]) {{\n    {name}_f({ax('x', n)}{pa}, {axm('out', 1)});\n}}\n")
    out.append(f"fn grad(x: &[f64], p: &[f64], out: &mut [f64]) {{\n    {name}_grad({ax('x', n)}{pa}, {axm('out', n)});\n}}\n")
    if m:
        out.append(f"fn g(x: &[f64], p: &[f64], out: &mut [f64]) {{\n    {name}_g({ax('x', n)}{pa}, {axm('out', m)});\n}}\n")
        out.append(f"fn jac(x: &[f64], p: &[f64], out: &mut [f64]) {{\n    {name}_jac({ax('x', n)}{pa}, {axm('out', nnz['jac'])});\n}}\n")
    else:
        out.append("fn g(_x: &[f64], _p: &[f64], _out: &mut [f64]) {}\n")
        out.append("fn jac(_x: &[f64], _p: &[f64], _out: &mut [f64]) {}\n")
    la = f", {ax('lambda', m)}" if m else ""
    out.append(
        f"fn hess(x: &[f64], p: &[f64], sigma: f64, lambda: &[f64], out: &mut [f64]) {{\n"
        f"    {name}_hess({ax('x', n)}{pa}, &[sigma]{la}, {axm('out', nnz['hess'])});\n}}\n"
    )
    if nr:
        out.append(f"fn jr(x: &[f64], p: &[f64], out: &mut [f64]) {{\n    {name}_jr({ax('x', n)}{pa}, {axm('out', nnz['jr'])});\n}}\n")
    else:
        out.append("fn jr(_x: &[f64], _p: &[f64], _out: &mut [f64]) {}\n")
    fo = "None" if f_opt is None else f"Some({lit(f_opt)})"
    out.append(
        f"/// Descriptor of `{name}`.\n"
        f"pub static DESC: NlpDescriptor = NlpDescriptor {{\n"
        f"    name: \"{name}\",\n    doc: {rust_str(doc)},\n"
        + f"    source: {rust_str(src)},\n    source_sha256: \"{sha}\",\n"
        f"    n: {n},\n    m: {m},\n    np: {np_},\n"
        f"    x0: {rust_array(x0)},\n    lbx: {rust_array(lbx)},\n    ubx: {rust_array(ubx)},\n"
        f"    lbg: {rust_array(lbg)},\n    ubg: {rust_array(ubg)},\n    p0: {rust_array(p0)},\n"
        f"    f_opt: {fo},\n    f,\n    grad,\n    g,\n    jac,\n"
        f"    jac_rows: {pattern['jac'][0]},\n    jac_cols: {pattern['jac'][1]},\n"
        f"    hess,\n    hess_rows: {pattern['hess'][0]},\n    hess_cols: {pattern['hess'][1]},\n"
        f"    nr: {nr},\n    jr,\n    jr_rows: {pattern['jr'][0]},\n    jr_cols: {pattern['jr'][1]},\n}};\n"
    )
    return "\n".join(out)


def registry_files(out_dir, new=()):
    """mod.rs and descriptor.rs for every problem module in `out_dir` plus
    the file names `new` about to be written beside them."""
    mods = sorted(
        {fn[:-3] for fn in os.listdir(out_dir) if fn.endswith(".rs")}.union(n[:-3] for n in new)
        - {"mod", "descriptor"}
    )
    hashes, gen_sha = _generator()
    listing = hashlib.sha256("".join(f"{m}\n" for m in mods).encode()).hexdigest()
    lines = [
        header("the list of modules in this directory", listing, REGEN, gen_sha),
        "//! Registry of the generated NLPs: every module in this directory.",
        "mod descriptor;",
        "pub use descriptor::*;",
        "",
    ]
    lines += [f"pub mod {m};" for m in mods]
    lines += [
        "",
        "/// Every generated problem, sorted by name.",
        "pub static ALL: &[&NlpDescriptor] = &[",
    ]
    lines += [f"    &{m}::DESC," for m in mods]
    lines += ["];", "", rust_consts(hashes)]
    return {
        "mod.rs": "\n".join(lines),
        "descriptor.rs": header("codegen/nlp.py", dict(hashes)["codegen/nlp.py"], REGEN, gen_sha) + DESCRIPTOR_RS,
    }


def write_all(problems, out_dir):
    """Generate every problem file into `out_dir` and rewrite its registry.
    All problems are generated before anything is written, so a bad one
    leaves `out_dir` as it was."""
    prepare_out(out_dir)
    texts = {}
    for path in problems:
        for name, ns in instances(path):
            check_name(path, name)
            if f"{name}.rs" in texts:
                raise CodegenError(path, "file name", f"a second problem named '{name}'")
            texts[f"{name}.rs"] = generate(path, name, ns)
    # One commit: the problems and the registry that lists them.
    texts.update(registry_files(out_dir, list(texts)))
    write_files(out_dir, texts)


def check(problems, out_dir):
    """Regenerate into a temporary directory and compare with `out_dir` byte
    for byte; returns the differences (empty: up to date)."""
    with tempfile.TemporaryDirectory(prefix="seawalk-codegen-check-") as tmp:
        write_all(problems, tmp)
        return compare_trees(tmp, out_dir)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m codegen nlp", description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="*", help=f"problem definition files (*.py; default {' '.join(DEFAULT_PROBLEMS)})")
    ap.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    ap.add_argument("--check", action="store_true", help="regenerate into a temporary directory and compare with --out byte for byte; exit 1 if they differ")
    a = ap.parse_args(argv)
    problems = a.problems or [p for pat in DEFAULT_PROBLEMS for p in sorted(glob.glob(pat))]
    if not problems:
        raise CodegenError(" ".join(DEFAULT_PROBLEMS), "problems", "no problem files given or found")
    if a.check:
        diffs = check(problems, a.out)
        if diffs:
            for rel, what in diffs:
                print(f"{a.out}/{rel}: {what}", file=sys.stderr)
            print(f"error: {a.out} is stale ({len(diffs)} file(s)): regenerate with `{REGEN}` and commit", file=sys.stderr)
            return 1
        print(f"ok: {a.out} is what `{REGEN}` writes ({len(problems)} problems)")
        return 0
    write_all(problems, a.out)
    print(f"codegen nlp: {len(problems)} problem(s) -> {a.out}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except CodegenError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)

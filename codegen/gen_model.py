"""`python3 -m codegen model`: URDF -> generated/model/*.rs."""

import argparse
import os
import sys
import tempfile
import time

from . import GENERATOR_VERSION
from .emit_rust import EmitError, emit_function, prepare, rust_str
from .outdir import prepare as prepare_out
from .outdir import JOURNAL, interrupted, staged, write_files
from .errors import CodegenError
from .kernels import build_specs
from .model import GRAVITY
from .stamp import REGEN_MODEL, combined_sha256, compare_trees, header, rust_consts, source_hashes
from .urdf import JOINT_ORDER, SOLE_FRAMES, foot_extent, read_urdf


def _arr(vals, fmt=repr):
    return "[" + ", ".join(fmt(v) for v in vals) + "]"


def _f(v):
    from .emit_rust import literal

    return literal(v).replace("_f64", "").replace("(", "").replace(")", "")


DEFAULT_URDF = "urdf/c_runner.urdf"
DEFAULT_OUT = "generated"


def regenerate_command(urdf_path):
    """The command that regenerates from `urdf_path` (bare for the bundled robot)."""
    if os.path.normpath(urdf_path) == os.path.normpath(DEFAULT_URDF):
        return REGEN_MODEL
    return f"{REGEN_MODEL} --urdf {urdf_path}"


def _consts(robot, mdl, counts, regen, hashes):
    lim = lambda attr: _arr([getattr(robot.joint(j), attr) for j in JOINT_ORDER], _f)
    masses = [robot.links[b].inertial.mass for b in mdl.bodies]
    ext = [foot_extent(robot, s) for s in SOLE_FRAMES]
    src = [
        f'/// SHA-256 of the URDF these kernels were generated from.\npub const URDF_SHA256: &str = "{robot.sha256}";',
        f'/// Version of the generator that wrote these kernels.\npub const GENERATOR_VERSION: &str = "{GENERATOR_VERSION}";',
        f'/// The command that regenerates this module.\npub const REGENERATE: &str = "{regen}";',
        rust_consts(hashes).rstrip("\n"),
        f'/// Robot name from the URDF.\npub const ROBOT_NAME: &str = {rust_str(robot.name)};',
        "/// Configuration size (x, z, phi + 6 joints).\npub const NQ: usize = 9;",
        f"/// Number of bodies (links with mass).\npub const N_BODIES: usize = {len(mdl.bodies)};",
        f"/// Bodies, in the order of `link_poses` and of the `scale` inputs.\npub const BODY_NAMES: [&str; {len(mdl.bodies)}] = {_arr(mdl.bodies, rust_str)};",
        f"/// Body masses [kg].\npub const BODY_MASSES: [f64; {len(mdl.bodies)}] = {_arr(masses, _f)};",
        f"/// Total mass [kg].\npub const TOTAL_MASS: f64 = {_f(sum(masses))};",
        f"/// Gravity used by the kernels [m/s^2], along -z.\npub const GRAVITY: f64 = {_f(GRAVITY)};",
        f"/// Joint names, in the order of q.\npub const JOINT_NAMES: [&str; 6] = {_arr(JOINT_ORDER, rust_str)};",
        f"/// Lower joint limits [rad].\npub const JOINT_LOWER: [f64; 6] = {lim('lower')};",
        f"/// Upper joint limits [rad].\npub const JOINT_UPPER: [f64; 6] = {lim('upper')};",
        f"/// Link-side torque limits from the URDF [Nm].\npub const JOINT_EFFORT: [f64; 6] = {lim('effort')};",
        f"/// Joint speed limits from the URDF [rad/s].\npub const JOINT_VELOCITY: [f64; 6] = {lim('velocity')};",
        f"/// (heel, toe) of the [left, right] foot along its sole x axis [m].\npub const FOOT_EXTENT: [[f64; 2]; 2] = [{_arr(ext[0], _f)}, {_arr(ext[1], _f)}];",
        "/// CasADi instruction count of every kernel (after CSE).\npub const KERNEL_INSTRUCTIONS: &[(&str, usize)] = &["
        + "".join(f'\n    ("{n}", {c}),' for n, c in counts)
        + "\n];",
    ]
    return "\n".join(src) + "\n"


# The directories `generate` writes under --out, replaced together.
OUT_DIRS = ("model", "gait")


def generate(urdf_path, out_dir, verbose=True):
    """Every kernel of the robot into `out_dir`/model and `out_dir`/gait, all
    or nothing: both are generated into a staging directory and replace the
    old ones only when every generator succeeded."""
    robot = read_urdf(urdf_path)
    prepare_out(out_dir)  # before the expensive part: a bad --out fails at once
    with staged(out_dir, OUT_DIRS) as stage:
        counts = _generate_into(robot, urdf_path, stage, verbose)
    if verbose:
        print(f"replaced {', '.join(d + '/' for d in OUT_DIRS)} in {out_dir}", file=sys.stderr)
    return counts


def _generate_into(robot, urdf_path, out_dir, verbose):
    mdir = os.path.join(out_dir, "model")
    t0 = time.time()
    mdl, specs = build_specs(robot)
    groups = {}
    counts = []
    for s in specs:
        fn = prepare(s.name, [v for _, v in s.inputs], [v for _, v in s.outputs])
        try:
            src = emit_function(fn, s.name, s.doc, in_names=[n for n, _ in s.inputs], out_names=[n for n, _ in s.outputs])
        except EmitError as e:
            raise CodegenError(urdf_path, f"kernel {s.name}", str(e)) from None
        groups.setdefault(s.group, []).append(src)
        counts.append((s.name, fn.n_instructions()))
        if verbose:
            print(f"  {s.name:32s} {fn.n_instructions():7d} instructions", file=sys.stderr)
    hashes = source_hashes("gen_model")
    regen = regenerate_command(urdf_path)
    hdr = header(f"the URDF '{os.path.basename(urdf_path)}'", robot.sha256, regen, combined_sha256(hashes))
    files = {}
    for g, srcs in groups.items():
        files[f"{g}.rs"] = hdr + f"// {g} kernels of the planar model (included by mod.rs).\n\n" + "\n".join(srcs)
    # include! keeps rustfmt (which overflows its stack on 35k-statement
    # functions) out of the kernel files; mod.rs itself stays small.
    mods = "".join(f"/// {g} kernels.\npub mod {g} {{\n    include!(\"{g}.rs\");\n}}\npub use {g}::*;\n" for g in groups)
    files["mod.rs"] = hdr + "//! Planar model kernels (see codegen/kernels.py for the list).\n\n" + mods + "\n" + _consts(robot, mdl, counts, regen, hashes)
    write_files(mdir, files)
    from .gen_gait import generate as generate_gait

    generate_gait(robot, os.path.basename(urdf_path), out_dir, regen, combined_sha256(hashes), verbose)
    if verbose:
        total = sum(c for _, c in counts)
        print(f"generated {len(files)} model files ({total} instructions, {time.time() - t0:.1f} s)", file=sys.stderr)
    return counts


def check(urdf_path, out_dir):
    """Regenerate into a temporary directory and compare with `out_dir`/model
    and `out_dir`/gait byte for byte; returns the differences (empty: up to
    date), paths relative to `out_dir`/model."""
    with tempfile.TemporaryDirectory(prefix="seawalk-codegen-check-") as tmp:
        generate(urdf_path, tmp, verbose=False)
        diffs = compare_trees(os.path.join(tmp, "model"), os.path.join(out_dir, "model"))
        gait = compare_trees(os.path.join(tmp, "gait"), os.path.join(out_dir, "gait"))
        diffs += [(f"../gait/{rel}", what) for rel, what in gait]
    if interrupted(out_dir):
        diffs.append((f"../{JOURNAL}", "an interrupted commit (the next run completes it)"))
    return diffs


def main(argv):
    ap = argparse.ArgumentParser(prog="python3 -m codegen model", description="URDF -> Rust model kernels")
    ap.add_argument("--urdf", default=DEFAULT_URDF, help=f"robot description (default {DEFAULT_URDF})")
    ap.add_argument("--out", default=DEFAULT_OUT, help=f"directory that receives model/*.rs (default {DEFAULT_OUT}/)")
    ap.add_argument("--check", action="store_true", help="regenerate into a temporary directory and compare with --out byte for byte; exit 1 if they differ")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    if a.check:
        diffs = check(a.urdf, a.out)
        out = os.path.join(a.out, "model")
        if diffs:
            for rel, what in diffs:
                print(f"{out}/{rel}: {what}", file=sys.stderr)
            print(f"error: {out} is stale ({len(diffs)} file(s)): regenerate with `{regenerate_command(a.urdf)}` and commit", file=sys.stderr)
            return 1
        if not a.quiet:
            print(f"ok: {out} is what `{regenerate_command(a.urdf)}` writes")
        return 0
    generate(a.urdf, a.out, verbose=not a.quiet)
    return 0

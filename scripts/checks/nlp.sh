#!/usr/bin/env bash
# NLP checks: the generated NLP modules are reproducible from codegen/hs (--check),
# bad problem files are rejected with exit code 2, and the Ipopt comparison
# table is written to target/nlp-compare.json.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY="${SEAWALK_PYTHON:-python3}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$PY" -m codegen nlp --check >/dev/null
printf 'import casadi as ca\nx = ca.SX.sym("x", 2)\nf = x[0]\nlbx = [0, 1, 2]\nubx = 1\nx0 = 0\n' > "$tmp/bad.py"
set +e
"$PY" -m codegen nlp "$tmp/bad.py" --out "$tmp/bad" 2>"$tmp/err"
rc=$?
set -e
[ "$rc" = 2 ] && grep -q "lbx" "$tmp/err" || { echo "codegen nlp accepted a bad file (rc $rc)" >&2; exit 1; }
# Parameters and least-squares residuals go through the generator too.
printf 'import casadi as ca\nx = ca.SX.sym("x", 2)\np = ca.SX.sym("p")\nr = ca.vertcat(x[0] - p, x[1])\nf = 0.5*ca.sumsqr(r)\ng = x[0] + x[1]\nlbg = 1\nubg = 1\nlbx = -ca.inf\nubx = ca.inf\nx0 = 0\np0 = 3\n' > "$tmp/param.py"
"$PY" -m codegen nlp "$tmp/param.py" --out "$tmp/param" >/dev/null
grep -q "np: 1," "$tmp/param/param.rs" && grep -q "nr: 2," "$tmp/param/param.rs" || {
  echo "codegen nlp: parameters/residuals not emitted" >&2
  exit 1
}
printf 'import casadi as ca\nx = ca.SX.sym("x", 2)\nr = x\nf = ca.sumsqr(x)\nlbx = -1\nubx = 1\nx0 = 0.5\n' > "$tmp/badr.py"
set +e
"$PY" -m codegen nlp "$tmp/badr.py" --out "$tmp/badr" 2>"$tmp/err"
rc=$?
set -e
[ "$rc" = 2 ] && grep -q "0.5 |r|^2" "$tmp/err" || { echo "codegen nlp accepted f != 0.5|r|^2 (rc $rc)" >&2; exit 1; }
# Release build: the table's time ratios are meaningless for a debug binary.
cargo build --quiet --release --bin seawalk
"$PY" scripts/nlp_compare.py --seawalk target/release/seawalk --repeat 3

#!/usr/bin/env bash
# NLP checks: the generated NLP modules are reproducible from codegen/hs,
# bad problem files are rejected with exit code 2, and the Ipopt comparison
# table is written to target/nlp-compare.json.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY="${SEAWALK_PYTHON:-python3}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$PY" -m codegen nlp codegen/hs/*.py --out "$tmp/nlp" >/dev/null
diff -r "$tmp/nlp" generated/nlp >/dev/null || {
  echo "generated/nlp is stale: run python3 -m codegen nlp codegen/hs/*.py --out generated/nlp" >&2
  exit 1
}
printf 'import casadi as ca\nx = ca.SX.sym("x", 2)\nf = x[0]\nlbx = [0, 1, 2]\nubx = 1\nx0 = 0\n' > "$tmp/bad.py"
set +e
"$PY" -m codegen nlp "$tmp/bad.py" --out "$tmp/bad" 2>"$tmp/err"
rc=$?
set -e
[ "$rc" = 2 ] && grep -q "lbx" "$tmp/err" || { echo "codegen nlp accepted a bad file (rc $rc)" >&2; exit 1; }
# Release build: the table's time ratios are meaningless for a debug binary.
cargo build --quiet --release --bin seawalk
"$PY" scripts/nlp_compare.py --seawalk target/release/seawalk --repeat 3

#!/usr/bin/env bash
# Another robot end to end (issue 9, docs/gait.md "Another URDF"): a scratch
# copy of the checkout gets a URDF with other masses (-15 .. +15 %) and link
# lengths (thigh +9 %, shank -9 %, trunk CoM -11 %, sole +10 %), the model and
# gait kernels are regenerated from it, the copy is compiled, its stamp check
# must accept the new URDF (and the bundled binary must refuse it), and
# `optimize` must reach `solved` with every constraint group at zero on the
# 1 ms grid, at a cost other than the bundled robot's.
#
# Cost: the regeneration (~1 min) and compiling the generated crate and
# seawalk (the dependencies are reused from target/release). The generated
# crate is built at opt-level 1 in the copy: its kernels are straight-line
# code, and opt-level 3 on them is most of the compile time (see docs/gait.md).
# SEAWALK_REGEN_OPT_LEVEL overrides it.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT="$PWD"
PY="${SEAWALK_PYTHON:-python3}"
OPT="${SEAWALK_REGEN_OPT_LEVEL:-1}"
L=0.12
# A fixed place under target/: the copy's path-dependency artefacts keep their
# hashes between runs, so a second run compiles only what changed.
scratch="$ROOT/target/regen-urdf"
copy="$scratch/repo"
rm -rf "$copy" "$scratch/out"
mkdir -p "$copy" "$scratch/out"
cp -r Cargo.toml Cargo.lock src generated codegen urdf scenes benches scripts "$copy/"
rm -rf "$copy/generated/model" "$copy/generated/gait"
stamp() { date +%s; }

# The other robot: the same joints, limits and feet; both legs alike (the
# cyclic primitive mirrors one leg onto the other).
"$PY" - "$copy/urdf/c_runner.urdf" <<'EOF'
import re, sys
path = sys.argv[1]
text = open(path).read()
def sub(old, new, count):
    global text
    n = text.count(old)
    assert n == count, f"{old!r}: {n} occurrences, expected {count}"
    text = text.replace(old, new)
sub('<mass value="37.0"/>', '<mass value="42.5"/>', 1)    # trunk +15 %
sub('<mass value="10.5"/>', '<mass value="9.0"/>', 2)     # thighs -14 %
sub('<mass value="3.3"/>', '<mass value="3.7"/>', 2)      # shanks +12 %
sub('<mass value="1.2"/>', '<mass value="1.02"/>', 2)     # feet -15 %
sub('<origin xyz="0.0 0.0 0.28" rpy="0 0 0"/>', '<origin xyz="0.0 0.0 0.25" rpy="0 0 0"/>', 1)  # trunk CoM
# Knee joints sit 0.44 m below the hip (thigh), ankles 0.44 m below the knee (shank).
parts = text.split('<origin xyz="0.0 0.0 -0.44" rpy="0 0 0"/>')
assert len(parts) == 5, len(parts) - 1
lengths = ["-0.48", "-0.40", "-0.48", "-0.40"]  # l_knee, l_ankle, r_knee, r_ankle
text = parts[0] + "".join(f'<origin xyz="0.0 0.0 {l}" rpy="0 0 0"/>' + p for l, p in zip(lengths, parts[1:]))
sub('<origin xyz="0.0 0.0 -0.20" rpy="0 0 0"/>', '<origin xyz="0.0 0.0 -0.18" rpy="0 0 0"/>', 2)  # shank CoM
sub('<origin xyz="0.0 0.0 -0.08" rpy="0 0 0"/>', '<origin xyz="0.0 0.0 -0.088" rpy="0 0 0"/>', 2)  # sole
open(path, "w").write(text)
EOF
new_sha="$(sha256sum "$copy/urdf/c_runner.urdf" | cut -d' ' -f1)"
old_sha="$(sha256sum urdf/c_runner.urdf | cut -d' ' -f1)"
[ "$new_sha" != "$old_sha" ] || { echo "regen_urdf: the scratch URDF is the bundled one" >&2; exit 1; }

t0=$(stamp)
(cd "$copy" && "$PY" -m codegen model --quiet && "$PY" -m codegen model --check --quiet)
grep -q "pub const URDF_SHA256: &str = \"$new_sha\";" "$copy/generated/model/mod.rs" || {
  echo "regen_urdf: generated/model/mod.rs does not carry the scratch URDF's hash" >&2
  exit 1
}
t1=$(stamp)

# The copy's binary is renamed so that it cannot replace target/release/seawalk.
sed -i 's/^default-run = "seawalk"$/default-run = "seawalk-regen"/; /^\[\[bin\]\]$/,/^path/ s/^name = "seawalk"$/name = "seawalk-regen"/' "$copy/Cargo.toml"
printf '\n[profile.release.package.seawalk-generated]\nopt-level = %s\n' "$OPT" >>"$copy/Cargo.toml"
(cd "$copy" && CARGO_TARGET_DIR="$ROOT/target" cargo build --quiet --release --bin seawalk-regen)
bin="$ROOT/target/release/seawalk-regen"
t2=$(stamp)

# The stamp check: the copy's binary accepts the copy (kernels, generated/ and
# URDF agree); the bundled binary refuses it (its kernels are another robot's).
(cd "$copy" && "$bin" model check) >"$scratch/out/check.txt"
cargo build --quiet --release --bin seawalk
if (cd "$copy" && "$ROOT/target/release/seawalk" model check) >/dev/null 2>&1; then
  echo "regen_urdf: the bundled binary accepted the scratch URDF" >&2
  exit 1
fi

(cd "$copy" && "$bin" optimize --step-length "$L" --out "$scratch/out/scratch")
t3=$(stamp)
target/release/seawalk optimize --step-length "$L" --out "$scratch/out/bundled" >/dev/null
"$PY" - "$scratch/out" <<'EOF'
import json, sys
out = sys.argv[1]
new = json.load(open(f"{out}/scratch/primitive.json"))
old = json.load(open(f"{out}/bundled/primitive.json"))
assert new["status"] == "solved", new["status"]
assert new["max_violation_fine_grid"] == 0.0, new["max_violation_fine_grid"]
rel = abs(new["cost"] - old["cost"]) / old["cost"]
assert rel > 1e-2, f"the scratch robot's cost {new['cost']} is the bundled one's {old['cost']}"
print(f"regen_urdf: scratch robot solved in {new['iterations']} iterations, cost {new['cost']:.1f} "
      f"(bundled {old['cost']:.1f}), 1 ms grid violation 0")
EOF
echo "regen_urdf: regenerate $((t1 - t0)) s, compile $((t2 - t1)) s (generated crate at opt-level $OPT), check + solve $((t3 - t2)) s"

"""Generated code cannot drift from its generator: `--check` regenerates into a
temporary directory and compares byte for byte; the stamp names every
generator source file the generator imports."""

import ast
import os
import re
import shutil
import subprocess
import sys

import pytest

from common import ROOT


def run_codegen(args, cwd):
    return subprocess.run([sys.executable, "-m", "codegen"] + args, cwd=cwd, capture_output=True, text=True)


def scratch(tmp_path, with_nlp=False):
    """A scratch checkout: codegen/, urdf/ and generated/ (model; nlp too if asked)."""
    shutil.copytree(os.path.join(ROOT, "codegen"), tmp_path / "codegen", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(os.path.join(ROOT, "urdf"), tmp_path / "urdf")
    shutil.copytree(os.path.join(ROOT, "generated", "model"), tmp_path / "generated" / "model")
    if with_nlp:
        shutil.copytree(os.path.join(ROOT, "generated", "nlp"), tmp_path / "generated" / "nlp")
    return tmp_path


@pytest.mark.parametrize("what", ["model", "nlp"])
def test_check_passes_on_the_committed_tree(what):
    r = run_codegen([what, "--check"], ROOT)
    assert r.returncode == 0, r.stderr
    assert "ok:" in r.stdout


@pytest.mark.parametrize("what", ["model", "nlp"])
def test_one_character_in_the_emitter_fails_the_check(what, tmp_path):
    root = scratch(tmp_path, with_nlp=(what == "nlp"))
    p = root / "codegen" / "emit_rust.py"
    text = p.read_text()
    p.write_text(text.replace("#", "# ", 1))
    r = run_codegen([what, "--check"], root)
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert "stale" in r.stderr and f"python3 -m codegen {what}" in r.stderr
    assert "Traceback" not in r.stderr
    # Regenerating repairs it.
    assert run_codegen([what] + (["--quiet"] if what == "model" else []), root).returncode == 0
    assert run_codegen([what, "--check"], root).returncode == 0


def test_a_hand_edit_of_generated_code_fails_the_check(tmp_path):
    root = scratch(tmp_path)
    p = root / "generated" / "model" / "kinematics.rs"
    p.write_text(p.read_text().replace("let ", "let  ", 1))
    r = run_codegen(["model", "--check"], root)
    assert r.returncode == 1
    assert "kinematics.rs: differs" in r.stderr


def imported_package_modules(entry):
    """Package modules reachable from codegen/<entry>.py by relative imports (checked independently)."""
    seen, todo = set(), [entry]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        tree = ast.parse(open(os.path.join(ROOT, "codegen", m + ".py")).read())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                names = [node.module] if node.module else [a.name for a in node.names]
                todo += [n for n in names if os.path.exists(os.path.join(ROOT, "codegen", n + ".py"))]
    return seen | {"__init__"}


@pytest.mark.parametrize("entry,stamped", [("gen_model", "generated/model/mod.rs"), ("nlp", "generated/nlp/mod.rs")])
def test_the_stamp_lists_every_generator_module(entry, stamped):
    text = open(os.path.join(ROOT, stamped)).read()
    listed = set(re.findall(r'\("codegen/(\w+)\.py", "[0-9a-f]{64}"\)', text))
    assert listed == imported_package_modules(entry)
    # Modules loaded when the generator actually runs are all stamped.
    probe = f"import sys, codegen.{entry}; print(' '.join(sorted(m.split('.')[1] for m in sys.modules if m.startswith('codegen.'))))"
    loaded = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    assert set(loaded) <= listed | {"__init__"}


def test_bare_command_defaults_to_the_bundled_robot(tmp_path):
    root = scratch(tmp_path)
    shutil.rmtree(root / "generated")
    r = run_codegen(["model", "--quiet"], root)
    assert r.returncode == 0, r.stderr
    for name in os.listdir(os.path.join(ROOT, "generated", "model")):
        assert (root / "generated" / "model" / name).read_bytes() == open(os.path.join(ROOT, "generated", "model", name), "rb").read()

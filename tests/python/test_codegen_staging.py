"""`codegen model` is all or nothing over model/ and gait/: a generator that
fails leaves the output directory byte for byte as it was, a run that
succeeds replaces both directories as a whole (no stale file survives),
and no staging directory is ever left behind."""

import os
import sys

from common import ROOT, URDF

sys.path.insert(0, ROOT)
import codegen.__main__ as cli  # noqa: E402
import codegen.gen_gait as gen_gait  # noqa: E402
from codegen.errors import CodegenError  # noqa: E402


def snapshot(d):
    """{relative path: bytes} of every file under `d`."""
    out = {}
    for root, _, files in os.walk(d):
        for f in files:
            p = os.path.join(root, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, d)] = fh.read()
    return out


def test_failing_gait_generator_leaves_out_untouched_then_a_run_replaces_both(tmp_path, monkeypatch, capsys):
    out = tmp_path / "generated"
    for sub, name in [("model", "mod.rs"), ("model", "stale.rs"), ("gait", "mod.rs"), ("", "Cargo.toml")]:
        (out / sub).mkdir(parents=True, exist_ok=True)
        (out / sub / name).write_text(f"// committed {sub}/{name}\n")
    before = snapshot(out)

    def broken(*_args, **_kw):
        raise CodegenError("codegen/gait.py", "gait_point", "a generator bug")

    # The model step runs to completion, then the gait step fails.
    monkeypatch.setattr(gen_gait, "generate", broken)
    rc = cli.main(["model", "--urdf", URDF, "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "a generator bug" in err and "Traceback" not in err
    assert snapshot(out) == before, "a failed run must leave --out as it was"
    assert sorted(os.listdir(out)) == ["Cargo.toml", "gait", "model"], "no staging directory left"

    monkeypatch.undo()
    rc = cli.main(["model", "--urdf", URDF, "--out", str(out), "--quiet"])
    assert rc == 0, capsys.readouterr().err
    after = snapshot(out)
    assert after["Cargo.toml"] == before["Cargo.toml"], "files beside model/ and gait/ are not touched"
    assert "model/stale.rs" not in after, "model/ is replaced as a whole"
    assert after["model/mod.rs"] != before["model/mod.rs"] and after["gait/mod.rs"] != before["gait/mod.rs"]
    assert {"model/mod.rs", "model/dynamics.rs", "gait/mod.rs", "gait/point.rs"} <= set(after)
    assert sorted(os.listdir(out)) == ["Cargo.toml", "gait", "model"], "no staging directory left"

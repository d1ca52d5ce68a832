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


# ---- crash safety: a process killed between two renames ----------------------

import codegen.outdir as outdir  # noqa: E402


class Killed(BaseException):
    """Stands for the process dying: not an OSError, so no rollback runs."""


def kill_at(monkeypatch, k):
    """Make the k-th os.replace (0-based) in codegen.outdir kill the run."""
    real, calls = os.replace, [0]

    def replace(src, dst):
        if calls[0] == k:
            raise Killed()
        calls[0] += 1
        real(src, dst)

    monkeypatch.setattr(outdir.os, "replace", replace)
    return calls


def make_tree(d, tag):
    for sub in ("model", "gait"):
        (d / sub).mkdir(parents=True, exist_ok=True)
        (d / sub / "mod.rs").write_text(f"// {tag} {sub}\n")
    (d / "model" / f"{tag}_only.rs").write_text(f"// {tag}\n")


def staged_run(out):
    with outdir.staged(str(out), ("model", "gait")) as stage:
        make_tree(type(out)(stage), "new")


def test_a_swap_killed_between_any_two_renames_is_completed_by_the_next_run(tmp_path, monkeypatch):
    # The commit takes 5 renames (journal, then park + move per directory).
    for k in range(6):
        out = tmp_path / f"k{k}"
        make_tree(out, "old")
        (out / "Cargo.toml").write_text("keep\n")
        old = snapshot(out)
        calls = kill_at(monkeypatch, k)
        try:
            staged_run(out)
            killed = False
        except Killed:
            killed = True
        monkeypatch.undo()
        assert killed == (k < 5) and calls[0] == min(k, 5), k
        if killed:
            # What a crash leaves: the journal once committed (k >= 1).
            assert outdir.interrupted(str(out)) == (k >= 1), k
        outdir.prepare(str(out))  # the next codegen run starts with this
        snap = snapshot(out)
        assert sorted(os.listdir(out)) == ["Cargo.toml", "gait", "model"], (k, os.listdir(out))
        if k == 0:
            assert snap == old, "killed before the commit point: the old tree, intact"
        else:
            assert snap == {
                "Cargo.toml": b"keep\n",
                "model/mod.rs": b"// new model\n",
                "model/new_only.rs": b"// new\n",
                "gait/mod.rs": b"// new gait\n",
            }, k


def test_a_recovery_killed_midway_is_completed_by_the_one_after(tmp_path, monkeypatch):
    for j in range(4):
        out = tmp_path / f"j{j}"
        make_tree(out, "old")
        kill_at(monkeypatch, 2)  # journal written, model/ parked, not yet replaced
        try:
            staged_run(out)
        except Killed:
            pass
        monkeypatch.undo()
        assert not (out / "model").exists() and outdir.interrupted(str(out))
        kill_at(monkeypatch, j)
        try:
            outdir.prepare(str(out))
        except Killed:
            pass
        monkeypatch.undo()
        outdir.prepare(str(out))
        assert not outdir.interrupted(str(out))
        assert snapshot(out) == {
            "model/mod.rs": b"// new model\n",
            "model/new_only.rs": b"// new\n",
            "gait/mod.rs": b"// new gait\n",
        }, j


def test_write_files_killed_midway_is_completed_and_leftovers_of_an_uncommitted_run_go(tmp_path, monkeypatch):
    out = tmp_path / "nlp"
    out.mkdir()
    for name in ("a.rs", "b.rs", "mod.rs"):
        (out / name).write_text("old\n")
    new = {"a.rs": "new a\n", "b.rs": "new b\n", "mod.rs": "new mod\n"}
    kill_at(monkeypatch, 2)  # journal and a.rs renamed, b.rs and mod.rs not
    try:
        outdir.write_files(str(out), new)
    except Killed:
        pass
    monkeypatch.undo()
    assert (out / "a.rs").read_text() == "new a\n" and (out / "b.rs").read_text() == "old\n"
    outdir.prepare(str(out))
    assert {n: (out / n).read_text() for n in os.listdir(out)} == new
    # Killed before the commit point: only temporary files, removed; old files kept.
    kill_at(monkeypatch, 0)
    try:
        outdir.write_files(str(out), {"a.rs": "newer\n", "b.rs": "newer\n"})
    except Killed:
        pass
    monkeypatch.undo()
    assert len(os.listdir(out)) > 3
    outdir.prepare(str(out))
    assert {n: (out / n).read_text() for n in os.listdir(out)} == new


def test_a_failing_rename_puts_everything_back(tmp_path, monkeypatch):
    out = tmp_path / "generated"
    make_tree(out, "old")
    old = snapshot(out)
    real, calls = os.replace, [0]

    def replace(src, dst):
        calls[0] += 1
        if calls[0] == 5:  # the move of the staged gait/
            raise OSError(13, "Permission denied", dst)
        real(src, dst)

    monkeypatch.setattr(outdir.os, "replace", replace)
    try:
        staged_run(out)
        raise AssertionError("the failing rename must be reported")
    except CodegenError as e:
        assert "left as it was" in str(e)
    monkeypatch.undo()
    assert snapshot(out) == old
    assert sorted(os.listdir(out)) == ["gait", "model"]

"""Writing generated files all or nothing.

`prepare(out)` checks an output directory before any work (a regular file
or an unwritable place is a one-line CodegenError); `write_files(out,
files)` writes every file to a temporary name in `out` first and renames
them only when all were written, so a run that fails leaves `out` as it was.
`staged(out, names)` does the same for a run that writes several
directories (`codegen model`: model/ and gait/): every generator writes
into one staging directory inside `out`, and only when all of them
succeeded does each `out/<name>` get replaced as a whole (old files of that
directory go with it); a failing generator leaves `out` untouched.
"""

import contextlib
import os
import shutil
import tempfile

from .errors import CodegenError


def prepare(out):
    """Create `out` if needed; CodegenError if it cannot hold files."""
    if os.path.exists(out) and not os.path.isdir(out):
        raise CodegenError(out, "--out", "exists and is not a directory")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        raise CodegenError(out, "--out", f"cannot create: {e.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise CodegenError(out, "--out", "is not writable")


def write_files(out, files):
    """Write {name: text} into `out`: all of them, or none."""
    prepare(out)
    tmps = []
    try:
        for name, text in files.items():
            tmp = os.path.join(out, f".{name}.tmp{os.getpid()}")
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(text)
            tmps.append((tmp, os.path.join(out, name)))
    except OSError as e:
        for tmp, _ in tmps:
            os.unlink(tmp)
        raise CodegenError(out, "--out", f"cannot write: {e.strerror}") from None
    for tmp, path in tmps:
        os.replace(tmp, path)


@contextlib.contextmanager
def staged(out, names):
    """Yield a staging directory in `out`; on a clean exit replace every
    `out/<name>` by the staged one, on an exception leave `out` as it was."""
    prepare(out)
    stage = tempfile.mkdtemp(prefix=".codegen-stage-", dir=out)
    try:
        yield stage
        missing = [n for n in names if not os.path.isdir(os.path.join(stage, n))]
        if missing:
            raise CodegenError(out, "--out", f"generator wrote no {', '.join(missing)}/ (nothing replaced)")
        _swap(out, stage, names)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _swap(out, stage, names):
    """Move each `stage/<name>` to `out/<name>`, the old one into `stage`;
    if a rename fails, put back what was already moved."""
    done = []
    try:
        for n in names:
            dst, old = os.path.join(out, n), os.path.join(stage, f".old-{n}")
            had = os.path.exists(dst)
            if had:
                os.replace(dst, old)
            done.append((n, had))
            os.replace(os.path.join(stage, n), dst)
    except OSError as e:
        for n, had in reversed(done):
            dst, old = os.path.join(out, n), os.path.join(stage, f".old-{n}")
            if os.path.isdir(dst) and not os.path.exists(os.path.join(stage, n)):
                os.replace(dst, os.path.join(stage, n))
            if had:
                os.replace(old, dst)
        raise CodegenError(out, "--out", f"cannot replace {n}/: {e.strerror} (left as it was)") from None

"""Writing generated files all or nothing.

`prepare(out)` checks an output directory before any work (a regular file
or an unwritable place is a one-line CodegenError); `write_files(out,
files)` writes every file to a temporary name in `out` first and renames
them only when all were written, so a run that fails leaves `out` as it was.
"""

import os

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

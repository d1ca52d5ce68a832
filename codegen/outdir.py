"""Writing generated files all or nothing, and recoverably.

`prepare(out)` checks an output directory before any work (a regular file
or an unwritable place is a one-line CodegenError); `write_files(out,
files)` writes every file to a temporary name in `out` first and renames
them only when all were written, so a run that fails leaves `out` as it was.
`staged(out, names)` does the same for a run that writes several
directories (`codegen model`: model/ and gait/): every generator writes
into one staging directory inside `out`, and only when all of them
succeeded does each `out/<name>` get replaced as a whole (old files of that
directory go with it); a failing generator leaves `out` untouched.

**Crash safety.** Replacing several files or directories takes several
renames, and a process killed between two of them would leave `out` half
old, half new. So every multi-rename commit is journalled: once everything
new is written, the list of renames goes into `out/.codegen-journal`
(written to a temporary name and renamed: that rename is the commit point),
the renames follow, and the journal is removed last. The next `prepare` on
`out` (every codegen run calls it first) finds a journal and completes it:
each rename is idempotent to redo (a move whose source is gone was done),
so a crash during the recovery itself is recovered the same way. Without a
journal, leftovers of a run that died before its commit point (staging
directories, temporary files) are removed: the old tree is intact.
"""

import contextlib
import json
import os
import shutil
import tempfile

from .errors import CodegenError

JOURNAL = ".codegen-journal"
STAGE_PREFIX = ".codegen-stage-"
TMP_MARK = ".tmp-codegen-"


def prepare(out):
    """Create `out` if needed, complete an interrupted commit in it;
    CodegenError if it cannot hold files."""
    if os.path.exists(out) and not os.path.isdir(out):
        raise CodegenError(out, "--out", "exists and is not a directory")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        raise CodegenError(out, "--out", f"cannot create: {e.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise CodegenError(out, "--out", "is not writable")
    recover(out)


def interrupted(out):
    """True when `out` holds the journal of a commit that did not finish."""
    return os.path.exists(os.path.join(out, JOURNAL))


def recover(out):
    """Complete a journalled commit in `out`, then remove what an earlier
    run left behind (staging directories, temporary files). Returns True if
    a commit was completed."""
    path = os.path.join(out, JOURNAL)
    done = False
    if os.path.exists(path):
        try:
            with open(path, encoding="utf-8") as fh:
                journal = json.load(fh)
            moves = journal["moves"]
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise CodegenError(path, "journal", f"unreadable ({e}); remove it and regenerate") from None
        _redo(out, moves)
        os.unlink(path)
        done = True
    for name in os.listdir(out):
        p = os.path.join(out, name)
        if name.startswith(STAGE_PREFIX) and os.path.isdir(p):
            shutil.rmtree(p, ignore_errors=True)
        elif TMP_MARK in name and os.path.isfile(p):
            os.unlink(p)
    return done


def _redo(out, moves):
    """Carry out the journal's moves `[src, dst, park]` (relative to `out`)
    in order, skipping what was done: a move whose source is gone happened.
    `park` (or None) is where an existing `dst` goes first (a directory
    cannot be replaced by a rename)."""
    for src, dst, park in moves:
        s, d = os.path.join(out, src), os.path.join(out, dst)
        if not os.path.lexists(s):
            continue
        if park is not None:
            p = os.path.join(out, park)
            if os.path.lexists(d) and not os.path.lexists(p):
                os.replace(d, p)
        os.replace(s, d)


def _commit(out, moves):
    """Journal `moves` (see `_redo`), carry them out, drop the journal."""
    path = os.path.join(out, JOURNAL)
    tmp = os.path.join(out, f"{JOURNAL}{TMP_MARK}{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump({"moves": moves}, fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    _redo(out, moves)
    os.unlink(path)


def write_files(out, files):
    """Write {name: text} into `out`: all of them, or none."""
    prepare(out)
    tmps = []
    try:
        for name, text in files.items():
            tmp = f".{name}{TMP_MARK}{os.getpid()}"
            with open(os.path.join(out, tmp), "w", encoding="utf-8") as fh:
                fh.write(text)
            tmps.append(tmp)
    except OSError as e:
        for tmp in tmps:
            os.unlink(os.path.join(out, tmp))
        raise CodegenError(out, "--out", f"cannot write: {e.strerror}") from None
    if len(files) == 1:
        # One rename is atomic by itself.
        os.replace(os.path.join(out, tmps[0]), os.path.join(out, next(iter(files))))
        return
    _commit(out, [[tmp, name, None] for tmp, name in zip(tmps, files)])


@contextlib.contextmanager
def staged(out, names):
    """Yield a staging directory in `out`; on a clean exit replace every
    `out/<name>` by the staged one, on an exception leave `out` as it was."""
    prepare(out)
    stage = tempfile.mkdtemp(prefix=STAGE_PREFIX, dir=out)
    try:
        yield stage
        missing = [n for n in names if not os.path.isdir(os.path.join(stage, n))]
        if missing:
            raise CodegenError(out, "--out", f"generator wrote no {', '.join(missing)}/ (nothing replaced)")
        _swap(out, stage, names)
    finally:
        # An interrupted commit (Ctrl-C between two renames) keeps the
        # stage: the journal's moves start there.
        if not interrupted(out):
            shutil.rmtree(stage, ignore_errors=True)


def _swap(out, stage, names):
    """Move each `stage/<name>` to `out/<name>`, the old one into `stage`,
    journalled (see the module doc); if a rename fails, put back what was
    already moved."""
    rel = os.path.basename(stage)
    moves = [[f"{rel}/{n}", n, f"{rel}/.old-{n}"] for n in names]
    try:
        _commit(out, moves)
    except OSError as e:
        for src, dst, park in reversed(moves):
            s, d, p = (os.path.join(out, x) for x in (src, dst, park))
            if os.path.lexists(d) and not os.path.lexists(s):
                os.replace(d, s)
            if os.path.lexists(p) and not os.path.lexists(d):
                os.replace(p, d)
        with contextlib.suppress(OSError):
            os.unlink(os.path.join(out, JOURNAL))
        raise CodegenError(out, "--out", f"cannot replace {e.filename or out}: {e.strerror} (left as it was)") from None

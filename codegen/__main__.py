"""Entry point: `python3 -m codegen {model,nlp} ...`.

Every error a user can cause is one line on stderr and exit code 2 (a
`--check` that finds stale files exits 1); never a Python traceback.
"""

import os
import sys

from .errors import CodegenError, short


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    cmds = ("model", "nlp")
    if not argv or argv[0] not in cmds:
        print("usage: python3 -m codegen {model,nlp} ... (see --help of each)", file=sys.stderr)
        return 2
    try:
        if argv[0] == "model":
            from .gen_model import main as run
        else:
            from .nlp import main as run
        rc = run(argv[1:])
    except CodegenError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        # An output path that is a file, unwritable, on a full disk, ...
        print(f"error: {short(e.filename or '')}: {e.strerror or short(e)}", file=sys.stderr)
        return 2
    except RecursionError:
        print(f"error: {argv[0]}: input too deeply nested", file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 - a traceback is never the answer to a user
        if os.environ.get("SEAWALK_CODEGEN_TRACEBACK"):
            raise
        print(
            f"error: codegen {argv[0]}: {type(e).__name__}: {short(e)} "
            "(SEAWALK_CODEGEN_TRACEBACK=1 shows where)",
            file=sys.stderr,
        )
        return 2
    return rc or 0


if __name__ == "__main__":
    sys.exit(main())

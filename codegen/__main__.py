"""Entry point: `python3 -m codegen {model,nlp} ...`."""

import sys

from .errors import CodegenError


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
    return rc or 0


if __name__ == "__main__":
    sys.exit(main())

"""Re-render firmware/jet_constants.h from jetshape.model.constants: python -m jetshape.emit.jet_constants OUT.h.

The header is committed, so a firmware build needs no Python; this is the
command a maintainer runs after changing model/constants.py (the guard test
in generator/tests/test_constants.py names it when the two differ).
"""
from __future__ import annotations

import sys

from ..util import atomic
from . import codegen


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: python -m jetshape.emit.jet_constants OUT.h", file=sys.stderr)
        return 2
    atomic.write_atomic(argv[0], codegen.render_constants_h())
    return 0


if __name__ == "__main__":
    sys.exit(main())

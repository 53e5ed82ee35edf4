"""The host's C compiler, which builds the re-solver for the envelope check and measures it without a cross compiler."""
from __future__ import annotations

import os
import shutil

from ..util.errors import EnvelopeError


def compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if not cc:
        raise EnvelopeError("onboard: no C compiler to build the re-solver for the envelope check (set CC)")
    return cc

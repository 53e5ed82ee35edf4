"""One updating status line on stderr while `generate` works: the stage, points verified, the table's size.

The stages report through the module functions, which do nothing unless a
command shows a line (`shown`), so the pipeline never depends on a terminal.
The line is redrawn in place (carriage return) at most every REDRAW_S, and
erased when the block ends, normally or not, so the lines printed after it
start clean.
"""
from __future__ import annotations

import contextlib
import time

REDRAW_S = 0.1


class Line:
    def __init__(self, stream):
        self.stream = stream
        self.stage = ""
        self.points = ""
        self.size = ""
        self._drawn = 0.0

    def update(self, stage=None, points=None, size=None, force=False) -> None:
        self.stage = self.stage if stage is None else stage
        self.points = self.points if points is None else points
        self.size = self.size if size is None else size
        now = time.monotonic()
        if force or now - self._drawn >= REDRAW_S:
            self._drawn = now
            parts = [p for p in (self.stage, self.points, self.size) if p]
            self.stream.write("\r\x1b[Kjetshape: " + " | ".join(parts))
            self.stream.flush()

    def erase(self) -> None:
        self.stream.write("\r\x1b[K")
        self.stream.flush()


_line: Line | None = None


@contextlib.contextmanager
def shown(stream, enabled: bool):
    """The stages' reports drawn on `stream` in the block, when `enabled`."""
    global _line
    _line = Line(stream) if enabled else None
    try:
        yield
    finally:
        if _line is not None:
            _line.erase()
        _line = None


def stage(name: str, size: str | None = None) -> None:
    """A stage begins (its points so far forgotten); `size`: the table it works on, if it changed."""
    if _line is not None:
        _line.update(stage=name, points="", size=size, force=True)


def verified(done: int, total: int) -> None:
    if _line is not None:
        _line.update(points=f"{done}/{total} points verified", force=done == total)


def table_size(text: str) -> None:
    if _line is not None:
        _line.update(size=text, force=True)

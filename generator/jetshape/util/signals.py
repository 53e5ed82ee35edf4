"""SIGINT and SIGTERM as exceptions that stop a run, and cannot be lost.

Python runs a signal handler in the main thread between any two bytecodes,
also inside a finalizer (`__del__` of one of dask's futures, say), where an
exception raised is printed and dropped: the run would go on as if the
signal never came. So the handler also records the signal, and the loops
of the long runs (cluster.Engine.results, for campaigns and sweeps alike)
call check(), which raises it again.
"""
from __future__ import annotations

import contextlib
import signal
import threading

HANDLED = (signal.SIGINT, signal.SIGTERM)


class Terminated(BaseException):
    """SIGTERM, raised like KeyboardInterrupt for SIGINT, so every `with` and `finally` on the way out cleans up."""


_pending: int | None = None


def _exception(signum: int) -> BaseException:
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated()


def _handler(signum, frame):
    global _pending
    _pending = signum
    raise _exception(signum)


def check() -> None:
    """Raise the signal that arrived, if one did (see the module docstring)."""
    if _pending is not None:
        raise _exception(_pending)


@contextlib.contextmanager
def handled():
    """SIGINT and SIGTERM raise KeyboardInterrupt and Terminated in the block (in the main thread; elsewhere nothing changes)."""
    global _pending
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {n: signal.signal(n, _handler) for n in HANDLED}
    _pending = None
    try:
        yield
    finally:
        for n, h in previous.items():
            signal.signal(n, signal.SIG_DFL if h is None else h)
        _pending = None

"""Write a file so that readers see the old content or the new, never a part."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _file_mode() -> int:
    # mkstemp makes files 0600; outputs are build products and reports that
    # others read, so they get the mode an ordinary new file would.
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def stage(path: str | Path, data: bytes | str, mode: int | None = None) -> Path:
    """Write `data` to a new temporary file beside `path` (flushed to disk); return its name.

    `os.replace(returned, path)` then publishes it in one step. The file gets
    `mode`, or the mode an ordinary new file would; it is never more open
    than that while it is written (mkstemp creates it 0600).
    """
    path = Path(path)
    payload = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _file_mode() if mode is None else mode)
    except BaseException:
        os.unlink(tmp)
        raise
    return Path(tmp)


def write_atomic(path: str | Path, data: bytes | str) -> None:
    tmp = stage(path, data)
    try:
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def write_new(path: str | Path, data: bytes | str, mode: int) -> None:
    """Create `path` complete with `data`; FileExistsError if it exists, never replacing it.

    The staged file is hard-linked to `path`, which fails when the name is
    taken, also by another process creating it at the same moment: of two
    concurrent writers exactly one succeeds.
    """
    tmp = stage(path, data, mode)
    try:
        os.link(tmp, path)
    finally:
        os.unlink(tmp)

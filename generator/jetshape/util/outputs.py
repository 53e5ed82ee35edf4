"""Output paths: every command checks all of its targets before it computes
anything, then writes them all or none (docs/design.md, "Outputs").

* No path may be empty. A file target must name a file (not end with /),
  and its folder must exist. If the target exists it must be a
  regular file (not a folder, device, pipe, socket or symbolic link) and not
  one of the command's inputs: jetshape replaces regular files only.
* A folder target must be a folder if it exists; otherwise its nearest
  existing ancestor must be a folder (the missing ones are created, and
  removed again if writing fails).
* A folder replaced as a whole (a report, a sweep) must be empty or carry the marker
  file of an earlier one, must not be a symbolic link and must not hold one
  of the command's inputs.
* Files are staged beside their targets and renamed into place only when
  every one of them is staged, so a failure leaves the old files untouched;
  a folder replaced as a whole is built beside it and swapped in. The
  renames happen under a lock on their folder with SIGINT and SIGTERM held
  back (locked()), so concurrent runs publish one after the other and a
  signal never stops a publication half way.

Every failure is an OutputError naming the path and the reason (exit 2).
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import stat
import tempfile
import threading
from pathlib import Path

from .atomic import stage
from .errors import OutputError

_KINDS = ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket"))


def _lstat(p: Path) -> os.stat_result | None:
    try:
        return os.lstat(p)
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        raise OutputError(p, "a folder on its path is a file, not a folder") from None
    except OSError as e:
        raise OutputError(p, e.strerror or str(e)) from None


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def same_file(a, b) -> bool:
    """True when a and b name one file: the same path, or one file under two names."""
    if os.path.abspath(a) == os.path.abspath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _writable_folder(folder: Path, target: Path) -> None:
    st = _lstat(folder)
    if st is None:
        raise OutputError(target, f"its folder {folder} does not exist")
    if not os.path.isdir(folder):
        raise OutputError(target, f"{folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(target, f"its folder {folder} is not writable")


def _named(path) -> str:
    text = os.fspath(path)
    if not text:
        raise OutputError("''", "an empty path names no file or folder")
    return text


def check_file(path, inputs=()) -> Path:
    """Refuse a file target jetshape must not or cannot replace (see the module docstring)."""
    text = _named(path)
    p = Path(path)
    if p.name in ("", ".", "..") or text.endswith(os.sep):
        raise OutputError(text, "is not a file name")
    st = _lstat(p)
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(p, "is a folder, not a file")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(p, f"exists and is {_kind(st.st_mode)}; jetshape only replaces regular files")
        for source in inputs:
            if same_file(p, source):
                raise OutputError(p, f"is the input {source}; jetshape never overwrites its input")
    _writable_folder(p.parent, p)
    return p


def _nearest_existing(p: Path) -> Path:
    for candidate in (p, *p.parents):
        if _lstat(candidate) is not None:
            return candidate
    return Path(".")


def _inside(path, folder: Path) -> bool:
    try:
        return Path(os.path.realpath(path)).is_relative_to(os.path.realpath(folder))
    except OSError:
        return False


def check_folder(path, inputs=(), marker: str | None = None, what: str = "report") -> Path:
    """Refuse a folder target jetshape must not or cannot write into.

    With `marker` the folder is replaced as a whole: it must be new, empty or
    hold `marker` (left there by the run that wrote it), and its parent must
    be writable.
    """
    p = Path(_named(path))
    st = _lstat(p)
    if st is None:
        top = _nearest_existing(p.parent)
        if not os.path.isdir(top):
            raise OutputError(p, f"{top} is not a folder")
        if not os.access(top, os.W_OK | os.X_OK):
            raise OutputError(p, f"{top} is not writable")
        return p
    if marker is not None and stat.S_ISLNK(st.st_mode):
        raise OutputError(p, "is a symbolic link; give the folder itself, which is replaced as a whole")
    if not os.path.isdir(p):
        raise OutputError(p, f"exists and is {'a file' if stat.S_ISREG(st.st_mode) else _kind(st.st_mode)}, not a folder")
    if not os.access(p, os.W_OK | os.X_OK):
        raise OutputError(p, "is not writable")
    if marker is None:
        return p
    _writable_folder(p.parent if p.name not in ("", ".", "..") else p.resolve().parent, p)
    if not (p / marker).is_file() and any(p.iterdir()):
        raise OutputError(p, f"exists and is not an earlier jetshape {what} (it has no {marker}); "
                             "it would be replaced as a whole: give a new or empty folder")
    for source in inputs:
        if _inside(source, p):
            raise OutputError(p, f"holds the input {source}, which replacing the folder would remove")
    return p


def make_folders(path) -> list[Path]:
    """Create `path` and its missing parents; return those created, outermost first."""
    p = Path(path)
    missing = [d for d in (p, *p.parents) if _lstat(d) is None][::-1]
    created = []
    try:
        for d in missing:
            os.mkdir(d)
            created.append(d)
    except OSError as e:
        remove_folders(created)
        raise OutputError(p, f"cannot create {d}: {e.strerror or e}") from None
    return created


def remove_folders(created: list[Path]) -> None:
    """Undo make_folders: remove the folders it created, innermost first, if they are empty."""
    for d in reversed(created):
        try:
            os.rmdir(d)
        except OSError:
            return


@contextlib.contextmanager
def replaced_folder(out_dir, marker: str, note: str):
    """Yield a new temporary folder beside out_dir; when the block ends without an
    error it gets `marker` (holding `note`) and replaces out_dir as a whole, so
    readers see the old folder or the new one. On an error nothing is left behind."""
    out_dir = Path(out_dir)
    created = make_folders(out_dir.parent)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".tmp", dir=out_dir.parent))
    except OSError as e:
        remove_folders(created)
        raise OutputError(out_dir, e.strerror or str(e)) from None
    try:
        yield tmp
        (tmp / marker).write_text(note)
        with locked([out_dir.parent]):
            _publish(tmp, out_dir)
    except BaseException as e:
        shutil.rmtree(tmp, ignore_errors=True)
        remove_folders(created)
        if isinstance(e, OSError):  # a full disk, a folder made read-only meanwhile
            raise OutputError(out_dir, e.strerror or str(e)) from None
        raise


def _publish(tmp: Path, out_dir: Path) -> None:
    os.chmod(tmp, 0o755)  # mkdtemp makes it 0700; reports and sweeps are for sharing
    if out_dir.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".old", dir=out_dir.parent))
        os.rmdir(old)
        os.replace(out_dir, old)
        os.replace(tmp, out_dir)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, out_dir)


class Staged:
    """Context manager: every file (path -> bytes or str) staged beside its target.

    publish() renames them into place in the dict's order (call it under
    locked(staged.folders)); whatever is not published when the block ends
    (an error, a signal) is removed, so the targets keep their old content.
    """

    def __init__(self, files: dict):
        self._staged: list[tuple[Path, Path]] = []
        try:
            for path, data in files.items():
                try:
                    self._staged.append((stage(path, data), Path(path)))
                except OSError as e:
                    raise OutputError(path, e.strerror or str(e)) from None
        except BaseException:
            self._discard()
            raise
        self.folders = sorted({path.parent for _, path in self._staged})

    def __enter__(self) -> "Staged":
        return self

    def __exit__(self, *exc) -> None:
        self._discard()

    def publish(self) -> None:
        while self._staged:
            tmp, path = self._staged[0]
            try:
                os.replace(tmp, path)
            except OSError as e:
                raise OutputError(path, e.strerror or str(e)) from None
            self._staged.pop(0)

    def _discard(self) -> None:
        for tmp, _ in self._staged:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        self._staged = []


def write_files(files: dict) -> None:
    """Write every file (path -> bytes or str) or none; renamed into place in the dict's order."""
    with Staged(files) as staged, locked(staged.folders):
        staged.publish()


def write_file(path, data) -> None:
    write_files({path: data})


@contextlib.contextmanager
def locked(folders):
    """Publish into `folders` alone: hold each one's lock, and hold back SIGINT and SIGTERM until the block ends.

    The lock (flock on the folder) serializes the publications of concurrent
    runs, so two `generate` into one folder leave one run's files, not a
    mix; the signals wait so that a publication, once begun, completes. The
    lock is released when this process ends, however it ends.
    """
    with contextlib.ExitStack() as stack:
        for folder in sorted({os.path.abspath(f) for f in folders}):
            try:
                fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
            except OSError as e:
                raise OutputError(folder, e.strerror or str(e)) from None
            stack.callback(os.close, fd)
            fcntl.flock(fd, fcntl.LOCK_EX)
        stack.enter_context(_signals_held())
        yield


@contextlib.contextmanager
def _signals_held():
    """SIGINT and SIGTERM arriving in the block take effect when it ends (Python runs handlers in the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = {n: signal.signal(n, lambda number, _: caught.append(number)) for n in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, signal.SIG_DFL if handler is None else handler)
        if caught:
            signal.raise_signal(caught[0])

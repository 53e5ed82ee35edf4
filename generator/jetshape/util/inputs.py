"""Reading an input file (spec, image, limits, key) without ever blocking or running out of memory.

A path given as an input may name anything: a named pipe no one writes to
(open() would wait forever), /dev/zero or /dev/urandom (read() never ends),
a folder, or a huge sparse file. So every input is opened non-blocking,
must be a regular file, and is read up to the most its format can hold;
anything else is an InputError naming the path and why (exit 2).
"""
from __future__ import annotations

import json
import os
import stat
from dataclasses import dataclass

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a named pipe"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


class InputError(ValueError):
    """An input file jetshape will not or cannot read: the message says why."""


@dataclass(frozen=True)
class Loaded:
    data: bytes
    mode: int  # st_mode of the file that was read (not of whatever the path names now)


def _size_text(limit: int) -> str:
    return f"{limit >> 20} MiB" if limit >= 1 << 20 else f"{limit >> 10} KiB" if limit >= 1 << 10 else f"{limit} bytes"


def read(path, limit: int) -> Loaded:
    """The bytes of the regular file `path` (at most `limit`); InputError otherwise."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except OSError as e:
        raise InputError(f"cannot read it ({e.strerror or e})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = next((name for test, name in _KINDS if test(st.st_mode)), "not a regular file")
            raise InputError(f"is {kind}; jetshape reads regular files only")
        if st.st_size > limit:
            raise InputError(f"is larger than {_size_text(limit)}, more than this kind of file can hold")
        chunks, left = [], limit + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    except OSError as e:
        raise InputError(f"cannot read it ({e.strerror or e})") from None
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > limit:  # it grew while it was read
        raise InputError(f"is larger than {_size_text(limit)}, more than this kind of file can hold")
    return Loaded(data, st.st_mode)


def _unique_keys(pairs: list[tuple[str, object]]) -> dict:
    seen = {}
    for key, value in pairs:
        if key in seen:
            raise ValueError(f"the key {key!r} appears twice in one object")
        seen[key] = value
    return seen


def parse_json(text: str):
    """json.loads refusing what a last-wins or recursive parser would hide: duplicate keys, deep nesting."""
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except RecursionError:
        raise ValueError("arrays or objects nested too deeply to parse") from None

"""The verification cache: an [onboard] envelope verified once is not verified again (docs/resolve.md).

The envelope check (envelope.py) compiles the re-solver and runs it at every
point of the envelope against the ground's certified optimum: minutes. Its
result is a function of what went in, so it is stored under the SHA-256 of
all of it: the normalised spec and the options that change the check, the
nominal solution, the generator's version and the bytes of its own code,
templates and C runtime (an editable checkout changes code without changing
the version), the numerical libraries' versions, and the identity of the C
compiler the check builds with. An entry holds the Verification, the start
cells and envelope chosen, and the re-solver files that were checked; with
them `generate` writes the same bytes as without the cache.

An entry is one JSON file <key>.json, written atomically; it carries its key
and the SHA-256 of its payload. One that does not parse, is truncated, holds
another key or whose checksum does not match is ignored: the check runs and
the entry is replaced.

With $JETSHAPE_CACHE_LOG naming a file, each lookup and each check kept
appends one line to it: `miss|cached|verified KEY16 PREFIX PRECISION`, and
for a check the seconds since its lookup. `make test` counts them per step
(scripts/run-steps), which shows where the checks are paid.
"""
from __future__ import annotations

import base64
import dataclasses
import hashlib
import json
import os
import subprocess
import time
from pathlib import Path

from ..util import atomic, inputs, resources, versions
from . import envelope, flash
from .cc import compiler

SCHEMA = "jetshape.vcache/2"
MAX_ENTRY_BYTES = 256 << 20  # far more than an entry of the largest re-solver
ENV_VAR = "JETSHAPE_CACHE_DIR"
LOG_VAR = "JETSHAPE_CACHE_LOG"
# The types an entry may hold, by name: decoding builds only these.
TYPES = {cls.__name__: cls for cls in (envelope.Verification, envelope.Box, envelope.Outcome, envelope.Point,
                                             flash.Footprint)}


def default_dir() -> Path:
    """$JETSHAPE_CACHE_DIR, else $XDG_CACHE_HOME/jetshape, else ~/.cache/jetshape."""
    if os.environ.get(ENV_VAR):
        return Path(os.environ[ENV_VAR])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "jetshape"


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def code_digest() -> str:
    """SHA-256 over the generator's Python, templates and C runtime, each file named by its path."""
    runtime = resources.runtime_dir()
    files = resources.generator_inputs() + sorted(runtime.glob("jet_*.[ch]"))
    h = hashlib.sha256()
    for path in files:
        h.update(f"{path.name}\0{_digest(path.read_bytes())}\0".encode())
    return h.hexdigest()


def compiler_identity() -> dict:
    """The compiler the envelope check builds with, and what it says it is."""
    cc = compiler()
    try:
        run = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=60)
        said = run.stdout.strip()
    except (OSError, subprocess.SubprocessError) as e:
        said = f"unknown ({e})"
    return {"path": cc, "version": said}


def key(spec, solution, shrink: bool, bound) -> str:
    """The entry's name: SHA-256 of everything the envelope check's result depends on."""
    import casadi
    import numpy
    import scipy

    parts = {
        "schema": SCHEMA,
        "spec_sha256": spec.sha256,
        "require_authentication": bool(spec.require_authentication),
        "shrink_envelope": bool(shrink),
        "bound": bound,
        "solution_sha256": _digest(solution.to_json().encode()),
        "jetshape": versions.jetshape_version(),
        "code_sha256": code_digest(),
        "libraries": {"casadi": casadi.__version__, "numpy": numpy.__version__, "scipy": scipy.__version__},
        "compiler": compiler_identity(),
    }
    return _digest(json.dumps(parts, sort_keys=True).encode())


# ------------------------------------------------------------- encoding


def _encode(value):
    if dataclasses.is_dataclass(value):
        return {"type": type(value).__name__,
                "fields": {f.name: _encode(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, tuple):
        return {"tuple": [_encode(v) for v in value]}
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, float):
        return float(value)
    if hasattr(value, "__index__"):  # numpy integers too
        return int(value)
    raise TypeError(f"cannot cache a {type(value).__name__}")


def _decode(value):
    if isinstance(value, dict) and "tuple" in value:
        return tuple(_decode(v) for v in value["tuple"])
    if isinstance(value, dict):
        fields = {name: _decode(v) for name, v in value["fields"].items()}
        return TYPES[value["type"]](**fields)
    if isinstance(value, list):
        raise ValueError("a list where a tuple was stored")
    return value


def payload(verification, resolver: dict[str, bytes]) -> dict:
    return {"verification": _encode(verification),
            "resolver": {name: base64.b64encode(data).decode() for name, data in sorted(resolver.items())}}


def _checksum(body: dict) -> str:
    return _digest(json.dumps(body, sort_keys=True).encode())


# ------------------------------------------------------------- the cache


class Cache:
    """The entries in `folder`; `outcome` says what the last lookup found ("cached", "verified", or None)."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self.outcome = None
        self._name = None
        self._looked_up = None  # (spec, time) of the last lookup, for the log

    def path(self, name: str) -> Path:
        return self.folder / f"{name}.json"

    def lookup(self, spec, solution, shrink: bool, bound):
        """(Verification, spec to generate for, re-solver files) of an earlier check of the same; None if none."""
        self._name = key(spec, solution, shrink, bound)
        hit = self.load(self._name, spec)
        self.outcome = "cached" if hit is not None else None
        self._looked_up = (spec, time.monotonic())
        self._log("cached" if hit is not None else "miss")
        return hit

    def keep(self, verification, resolver: dict[str, bytes]) -> None:
        """Store what the check after the last lookup established; a folder that cannot take it costs only the
        next run's check (`outcome` says why)."""
        try:
            self.store(self._name, verification, resolver)
            self.outcome = "verified"
        except OSError as e:
            self.outcome = f"verified, not kept: {e.strerror or e}"
        self._log(f"verified {time.monotonic() - self._looked_up[1]:.1f}s")

    def _log(self, event: str) -> None:
        """One line of $JETSHAPE_CACHE_LOG, if set; a log that cannot be written is not the cache's failure."""
        path = os.environ.get(LOG_VAR)
        if not path:
            return
        spec = self._looked_up[0]
        head, _, tail = event.partition(" ")
        line = " ".join([head, self._name[:16], spec.prefix, spec.onboard.precision, *([tail] if tail else [])])
        try:
            with open(path, "a", encoding="utf-8") as f:  # one short write: lines of parallel runs do not mix
                f.write(line + "\n")
        except OSError:
            pass

    def load(self, name: str, spec):
        """The entry `name` as lookup returns it; None if absent or not sound."""
        try:
            doc = json.loads(inputs.read(self.path(name), MAX_ENTRY_BYTES).data)
            body = doc["payload"]
            if doc["schema"] != SCHEMA or doc["key"] != name or doc["checksum"] != _checksum(body):
                return None
            verification = _decode(body["verification"])
            resolver = {n: base64.b64decode(d, validate=True) for n, d in body["resolver"].items()}
        except (inputs.InputError, ValueError, TypeError, KeyError, AttributeError):
            return None
        if not isinstance(verification, envelope.Verification) or not resolver:
            return None
        return verification, chosen_spec(spec, verification), resolver

    def store(self, name: str, verification, resolver: dict[str, bytes]) -> None:
        body = payload(verification, resolver)
        doc = {"schema": SCHEMA, "key": name, "checksum": _checksum(body), "payload": body}
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic.write_atomic(self.path(name), json.dumps(doc, sort_keys=True) + "\n")


def chosen_spec(spec, verification):
    """The spec the check chose to generate for: its start cells and, when shrunk, the verified box."""
    chosen = envelope.with_cells(spec, verification.cells)
    return envelope.with_envelope(chosen, verification.verified) if verification.shrunk else chosen

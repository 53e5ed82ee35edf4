"""Jet names for `jetshape inspect`: which jet each mask bit is, from a manifest or a spec.

An image carries bits only; the names live in the spec's [jets] and in the
manifest.json `generate` wrote. Read without the solver's modules (no numpy),
as `inspect` loads nothing heavy.
"""
from __future__ import annotations

import json
import tomllib
from pathlib import Path


class JetNamesError(ValueError):
    """A --jets file that names no jets: says which file and why."""


def _from_manifest(doc: dict) -> list[tuple[int, str]]:
    jets = doc.get("jets")
    if not isinstance(jets, list) or not all(isinstance(j, dict) and "bit" in j and "name" in j for j in jets):
        raise JetNamesError("has no \"jets\" list of {\"name\", \"bit\"} (a manifest.json of `jetshape generate`)")
    return [(j["bit"], j["name"]) for j in jets]


def _from_spec(doc: dict) -> list[tuple[int, str]]:
    jets = doc.get("jets")
    if not isinstance(jets, dict):
        raise JetNamesError("has no [jets] section")
    pairs = []
    for side in ("positive", "negative"):
        names, bits = jets.get(side), jets.get(f"{side}_bits")
        if not isinstance(names, list) or not isinstance(bits, list) or len(names) != len(bits):
            raise JetNamesError(f"jets.{side} and jets.{side}_bits must be lists of the same length")
        pairs += zip(bits, names)
    return pairs


def load(path: str | Path) -> dict[int, str]:
    """bit -> jet name, from a manifest.json (JSON) or a spec (TOML, its [jets])."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise JetNamesError(f"cannot be read ({getattr(e, 'strerror', None) or e})") from None
    try:
        pairs = _from_manifest(json.loads(text)) if p.suffix == ".json" else _from_spec(tomllib.loads(text))
    except (ValueError, RecursionError) as e:
        if isinstance(e, JetNamesError):
            raise
        raise JetNamesError(f"is not valid {'JSON' if p.suffix == '.json' else 'TOML'}: {e}") from None
    names = {}
    for bit, name in pairs:
        if not (isinstance(bit, int) and not isinstance(bit, bool) and 0 <= bit <= 31) or not isinstance(name, str):
            raise JetNamesError(f"names bit {bit!r} as {name!r}: a bit must be 0 .. 31 and a name a string")
        if bit in names:
            raise JetNamesError(f"names bit {bit} twice ({names[bit]!r}, {name!r})")
        names[bit] = name
    return names

"""Table image: the binary, versioned, CRC-protected encoding of a Schedule.

This module is the ground-side half of table image format v1
(``docs/table-format.md``); ``firmware/jet_table.c`` is the on-board half.
Both apply the same validation rules in the same order and return the same
status names, and both encode a table to the same bytes. The shared test
vectors (``python -m jetshape.testing.vectors OUTDIR``) hold them to that.

Public API:

* :class:`TableImage` -- the decoded content of an image (header + edges).
* :func:`encode` -- ``TableImage`` to bytes (a serializer: it checks field
  ranges only, so it can also build the faulty images the tests need).
* :func:`decode` -- bytes to ``TableImage``; checks the format rules 1-8 and
  raises :class:`TableImageError` naming the first one broken.
* :class:`OnboardLimits` and :func:`validate` -- every on-board rule, in the
  on-board order; returns a status name (``"OK"``, ``"E_CRC"``, ...).
* :func:`write_image` -- encode and write atomically (``jetshape uplink``).
* :func:`inspect` -- what ``jetshape inspect`` reports about an image.
"""

from __future__ import annotations

import json
import os
import zlib
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Iterable

from .atomic import write_atomic

# --------------------------------------------------------------------------
# Format constants (docs/table-format.md, "Layout")
# --------------------------------------------------------------------------

MAGIC = 0x4A455453  # "JETS" in ASCII
FORMAT_MAJOR = 1
FORMAT_MINOR = 0  # newest minor this reader accepts (it accepts 1.0 .. 1.FORMAT_MINOR)
HEADER_LEN = 48
RECORD_LEN = 8
CRC_LEN = 4
MIN_IMAGE_LEN = HEADER_LEN + CRC_LEN  # 52: header and CRC, no record
U32_MAX = 0xFFFFFFFF
U16_MAX = 0xFFFF

# Capacities of the on-board store. They are the defaults of the C macros
# JET_TABLE_MAX_EDGES, JET_TABLE_MAX_MASKS, JET_TABLE_MAX_PAIRS and the
# scheduler's duration bound; rule 0 (E_LIMITS) checks limits against them.
CAP_MAX_EDGES = 256
CAP_MAX_MASKS = 32
CAP_MAX_PAIRS = 16
CAP_MAX_JETS = 32
CAP_MAX_DURATION = 0x7FFFFFFF  # the scheduler needs durations below 2^31 ticks

# Header field offsets (big-endian).
OFF_MAGIC = 0
OFF_MAJOR = 4
OFF_MINOR = 6
OFF_HEADER_LEN = 8
OFF_FLAGS = 10
OFF_IMAGE_LEN = 12
OFF_SPACECRAFT = 16
OFF_TABLE_ID = 20
OFF_VERSION = 24
OFF_THRUSTER_CONFIG = 28
OFF_TICK_RATE = 32
OFF_DURATION = 36
OFF_EDGE_COUNT = 40
OFF_RESERVED = 44

# Status names, in the order of the rules that return them (C: JET_TABLE_<name>).
STATUS_DESCRIPTIONS: dict[str, str] = {
    "OK": "the image is valid",
    "E_NULL": "a pointer argument was NULL (C only)",
    "E_LIMITS": "the on-board limits themselves are invalid",
    "E_TOO_SHORT": "fewer bytes than a header and a CRC (52)",
    "E_MAGIC": "magic is not 'JETS' (0x4A455453)",
    "E_FORMAT_VERSION": "unsupported format version (major must be 1, minor at most 0)",
    "E_HEADER_LENGTH": "header length field is not 48",
    "E_IMAGE_LENGTH": "image length field differs from the number of bytes received",
    "E_EDGE_COUNT": "edge count does not match the image length",
    "E_CRC": "CRC-32 of the image does not match its trailer",
    "E_RESERVED": "flags or reserved field not zero",
    "E_SPACECRAFT": "built for another spacecraft",
    "E_TABLE_ID": "built for another table",
    "E_THRUSTER_CONFIG": "built for another thruster configuration",
    "E_TICK_RATE": "built for another tick rate",
    "E_VERSION_REPLAY": "table version not newer than the active one",
    "E_NO_EDGES": "the table has no edge",
    "E_TOO_MANY_EDGES": "more edges than the on-board maximum",
    "E_DURATION": "duration longer than the on-board maximum",
    "E_TICK_ORDER": "edge ticks not strictly increasing",
    "E_JET_INDEX": "a mask names a jet outside the thruster configuration",
    "E_OPPOSING_JETS": "a mask opens both jets of a forbidden pair",
    "E_MASK": "a mask not in the allowed set",
    "E_MIN_ON": "a pulse shorter than the minimum on-time",
    "E_MIN_OFF": "a gap between two pulses of one jet shorter than the minimum off-time",
    "E_JETS_ON_AT_END": "the last edge leaves a jet open",
    "E_DURATION_MISMATCH": "the last edge's tick differs from the duration field",
}
# Statuses only the on-board store returns (staging/activation), never validate().
STORE_STATUSES = ("E_NOT_STAGED", "E_BUSY", "E_CORRUPT", "E_NO_PREVIOUS", "E_SCHEDULER", "E_BUFFER")
VALIDATION_STATUSES = tuple(STATUS_DESCRIPTIONS)

class TableImageError(ValueError):
    """An image broke a rule; ``status`` is the rule's status name."""

    def __init__(self, status: str, message: str):
        super().__init__(f"{status}: {message}")
        self.status = status
        self.message = message


# --------------------------------------------------------------------------
# CRC
# --------------------------------------------------------------------------


def crc32(data: bytes) -> int:
    """CRC-32/ISO-HDLC (zlib's crc32): crc32(b"123456789") == 0xCBF43926."""
    return zlib.crc32(data) & U32_MAX


# --------------------------------------------------------------------------
# Image content
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class TableImage:
    """Everything an image holds. ``edges`` are (tick, jet mask) pairs.

    ``duration_ticks`` defaults to the last edge's tick. ``format_major``,
    ``format_minor``, ``flags``, ``reserved``, ``header_len``, ``image_len``,
    ``edge_count`` and ``crc`` default to the correct values; setting them
    makes a deliberately faulty image (test vectors).
    """

    spacecraft_id: int
    table_id: int
    version: int
    thruster_config_id: int
    tick_rate_hz: int
    edges: tuple[tuple[int, int], ...]
    duration_ticks: int | None = None
    format_major: int = FORMAT_MAJOR
    format_minor: int = FORMAT_MINOR
    flags: int = 0
    reserved: int = 0
    magic: int = MAGIC
    header_len: int | None = None
    image_len: int | None = None
    edge_count: int | None = None
    crc: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "edges", tuple((int(t), int(m)) for t, m in self.edges))
        if self.duration_ticks is None:
            object.__setattr__(self, "duration_ticks", self.edges[-1][0] if self.edges else 0)

    @property
    def duration_s(self) -> float:
        return self.duration_ticks / self.tick_rate_hz if self.tick_rate_hz else float("nan")

    def summary_dict(self) -> dict:
        return {
            "format": f"{self.format_major}.{self.format_minor}",
            "spacecraft_id": self.spacecraft_id,
            "table_id": self.table_id,
            "version": self.version,
            "thruster_config_id": self.thruster_config_id,
            "tick_rate_hz": self.tick_rate_hz,
            "duration_ticks": self.duration_ticks,
            "edge_count": len(self.edges),
            "edges": [{"tick": t, "mask": m} for t, m in self.edges],
        }


def _check_range(name: str, value: int, maximum: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= maximum:
        raise ValueError(f"{name} must be an integer in 0..{maximum:#x}, got {value!r}")


def encode(image: TableImage) -> bytes:
    """Serialize ``image`` (big-endian header, records, CRC-32 trailer).

    Only field ranges are checked, not the on-board rules: use
    :func:`validate` (or :func:`write_image` with ``limits``) for those.
    """
    n = len(image.edges)
    header_len = HEADER_LEN if image.header_len is None else image.header_len
    image_len = MIN_IMAGE_LEN + RECORD_LEN * n if image.image_len is None else image.image_len
    edge_count = n if image.edge_count is None else image.edge_count
    u32 = [
        ("magic", image.magic), ("spacecraft_id", image.spacecraft_id),
        ("table_id", image.table_id), ("version", image.version),
        ("thruster_config_id", image.thruster_config_id), ("tick_rate_hz", image.tick_rate_hz),
        ("duration_ticks", image.duration_ticks), ("edge_count", edge_count),
        ("reserved", image.reserved), ("image_len", image_len),
    ]
    u16 = [("format_major", image.format_major), ("format_minor", image.format_minor),
           ("header_len", header_len), ("flags", image.flags)]
    for name, value in u32:
        _check_range(name, value, U32_MAX)
    for name, value in u16:
        _check_range(name, value, U16_MAX)
    for i, (tick, mask) in enumerate(image.edges):
        _check_range(f"edges[{i}].tick", tick, U32_MAX)
        _check_range(f"edges[{i}].mask", mask, U32_MAX)

    out = bytearray()
    out += image.magic.to_bytes(4, "big")
    out += image.format_major.to_bytes(2, "big")
    out += image.format_minor.to_bytes(2, "big")
    out += header_len.to_bytes(2, "big")
    out += image.flags.to_bytes(2, "big")
    out += image_len.to_bytes(4, "big")
    out += image.spacecraft_id.to_bytes(4, "big")
    out += image.table_id.to_bytes(4, "big")
    out += image.version.to_bytes(4, "big")
    out += image.thruster_config_id.to_bytes(4, "big")
    out += image.tick_rate_hz.to_bytes(4, "big")
    out += image.duration_ticks.to_bytes(4, "big")
    out += edge_count.to_bytes(4, "big")
    out += image.reserved.to_bytes(4, "big")
    assert len(out) == HEADER_LEN
    for tick, mask in image.edges:
        out += tick.to_bytes(4, "big") + mask.to_bytes(4, "big")
    crc = crc32(bytes(out)) if image.crc is None else image.crc
    _check_range("crc", crc, U32_MAX)
    out += crc.to_bytes(4, "big")
    return bytes(out)


def _u16(data: bytes, off: int) -> int:
    return int.from_bytes(data[off:off + 2], "big")


def _u32(data: bytes, off: int) -> int:
    return int.from_bytes(data[off:off + 4], "big")


def _format_status(data: bytes) -> tuple[str, str]:
    """Rules 1-8 (the format rules, which need no on-board limits).

    Returns (status, message); status "OK" when all hold. Reads only
    ``data[0:len(data)]``, and the records only after the edge count has
    been proved consistent with the length (rule 6).
    """
    n = len(data)
    if n < MIN_IMAGE_LEN:  # rule 1
        return "E_TOO_SHORT", f"{n} bytes, a v1 image has at least {MIN_IMAGE_LEN}"
    magic = _u32(data, OFF_MAGIC)
    if magic != MAGIC:  # rule 2
        return "E_MAGIC", f"magic {magic:#010x}, expected {MAGIC:#010x} ('JETS')"
    major, minor = _u16(data, OFF_MAJOR), _u16(data, OFF_MINOR)
    if major != FORMAT_MAJOR or minor > FORMAT_MINOR:  # rule 3
        return "E_FORMAT_VERSION", (f"format {major}.{minor}, this reader supports "
                                    f"{FORMAT_MAJOR}.0..{FORMAT_MAJOR}.{FORMAT_MINOR}")
    header_len = _u16(data, OFF_HEADER_LEN)
    if header_len != HEADER_LEN:  # rule 4
        return "E_HEADER_LENGTH", f"header length {header_len}, expected {HEADER_LEN}"
    image_len = _u32(data, OFF_IMAGE_LEN)
    if image_len != n:  # rule 5
        return "E_IMAGE_LENGTH", f"image length field {image_len}, {n} bytes received"
    edge_count = _u32(data, OFF_EDGE_COUNT)
    body = n - MIN_IMAGE_LEN
    if body % RECORD_LEN != 0 or body // RECORD_LEN != edge_count:  # rule 6
        return "E_EDGE_COUNT", (f"edge count {edge_count} needs {MIN_IMAGE_LEN + RECORD_LEN * edge_count}"
                                f" bytes, the image has {n}")
    stored = _u32(data, n - CRC_LEN)
    computed = crc32(data[:n - CRC_LEN])
    if stored != computed:  # rule 7
        return "E_CRC", f"CRC trailer {stored:#010x}, computed {computed:#010x}"
    flags, reserved = _u16(data, OFF_FLAGS), _u32(data, OFF_RESERVED)
    if flags != 0 or reserved != 0:  # rule 8
        return "E_RESERVED", f"flags {flags:#06x} and reserved {reserved:#010x} must be zero"
    return "OK", "format valid"


def decode(data: bytes) -> TableImage:
    """Decode an image, checking the format rules 1-8 in order.

    Raises :class:`TableImageError` (with ``.status``) for the first rule
    broken. The on-board rules that need limits (9 on) are :func:`validate`'s.
    """
    data = bytes(data)
    status, message = _format_status(data)
    if status != "OK":
        raise TableImageError(status, message)
    count = _u32(data, OFF_EDGE_COUNT)
    edges = tuple(
        (_u32(data, HEADER_LEN + RECORD_LEN * i), _u32(data, HEADER_LEN + RECORD_LEN * i + 4))
        for i in range(count)
    )
    return TableImage(
        spacecraft_id=_u32(data, OFF_SPACECRAFT),
        table_id=_u32(data, OFF_TABLE_ID),
        version=_u32(data, OFF_VERSION),
        thruster_config_id=_u32(data, OFF_THRUSTER_CONFIG),
        tick_rate_hz=_u32(data, OFF_TICK_RATE),
        edges=edges,
        duration_ticks=_u32(data, OFF_DURATION),
    )


# --------------------------------------------------------------------------
# On-board limits and validation
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class OnboardLimits:
    """What the spacecraft accepts; mirrors ``jet_table_limits_t``.

    ``allowed_masks``: the non-zero jet masks a table may use (mask 0, all
    jets closed, is always allowed). ``forbidden_pairs``: pairs of jet
    indices that must never be open together (opposing jets).
    """

    spacecraft_id: int
    table_id: int
    thruster_config_id: int
    tick_rate_hz: int
    max_edges: int
    jet_count: int
    allowed_masks: tuple[int, ...]
    forbidden_pairs: tuple[tuple[int, int], ...] = ()
    min_on_ticks: int = 0
    min_off_ticks: int = 0
    max_duration_ticks: int = CAP_MAX_DURATION

    def __post_init__(self) -> None:
        object.__setattr__(self, "allowed_masks", tuple(int(m) for m in self.allowed_masks))
        object.__setattr__(self, "forbidden_pairs",
                           tuple((int(a), int(b)) for a, b in self.forbidden_pairs))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["allowed_masks"] = list(self.allowed_masks)
        d["forbidden_pairs"] = [list(p) for p in self.forbidden_pairs]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "OnboardLimits":
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown on-board limit keys: {', '.join(sorted(unknown))}")
        return cls(**d)

    def problems(self) -> list[str]:
        """Why these limits are invalid (rule 0, E_LIMITS); empty when valid."""
        p = []
        for name in ("spacecraft_id", "table_id", "thruster_config_id", "tick_rate_hz",
                     "max_edges", "jet_count", "min_on_ticks", "min_off_ticks",
                     "max_duration_ticks"):
            v = getattr(self, name)
            if not isinstance(v, int) or not 0 <= v <= U32_MAX:
                p.append(f"{name} must be a u32")
        if p:
            return p
        if self.tick_rate_hz == 0:
            p.append("tick_rate_hz must be > 0")
        if not 1 <= self.max_edges <= CAP_MAX_EDGES:
            p.append(f"max_edges must be in 1..{CAP_MAX_EDGES}")
        if not 1 <= self.jet_count <= CAP_MAX_JETS:
            p.append(f"jet_count must be in 1..{CAP_MAX_JETS}")
        if self.max_duration_ticks > CAP_MAX_DURATION:
            p.append(f"max_duration_ticks must be at most {CAP_MAX_DURATION:#x}")
        if len(self.allowed_masks) > CAP_MAX_MASKS:
            p.append(f"at most {CAP_MAX_MASKS} allowed masks")
        if len(self.forbidden_pairs) > CAP_MAX_PAIRS:
            p.append(f"at most {CAP_MAX_PAIRS} forbidden pairs")
        jets = (1 << self.jet_count) - 1 if 1 <= self.jet_count <= 32 else U32_MAX
        for m in self.allowed_masks:
            if not 0 <= m <= U32_MAX or m & ~jets:
                p.append(f"allowed mask {m:#x} names a jet outside jet_count")
        for a, b in self.forbidden_pairs:
            if not (0 <= a < self.jet_count and 0 <= b < self.jet_count) or a == b:
                p.append(f"forbidden pair ({a}, {b}) must be two distinct jets below jet_count")
        return p


def validation_result(data: bytes, limits: OnboardLimits, active_version: int) -> tuple[str, str]:
    """Like :func:`validate` but returns (status, human-readable reason)."""
    data = bytes(data)
    problems = limits.problems()
    if problems:  # rule 0
        return "E_LIMITS", "; ".join(problems)
    status, message = _format_status(data)  # rules 1-8
    if status != "OK":
        return status, message
    img = decode(data)
    if img.spacecraft_id != limits.spacecraft_id:  # rule 9
        return "E_SPACECRAFT", f"spacecraft id {img.spacecraft_id}, this is {limits.spacecraft_id}"
    if img.table_id != limits.table_id:  # rule 10
        return "E_TABLE_ID", f"table id {img.table_id}, expected {limits.table_id}"
    if img.thruster_config_id != limits.thruster_config_id:  # rule 11
        return "E_THRUSTER_CONFIG", (f"thruster configuration {img.thruster_config_id}, on board "
                                     f"{limits.thruster_config_id}")
    if img.tick_rate_hz != limits.tick_rate_hz:  # rule 12
        return "E_TICK_RATE", f"tick rate {img.tick_rate_hz} Hz, on board {limits.tick_rate_hz} Hz"
    if img.version <= active_version:  # rule 13
        return "E_VERSION_REPLAY", f"version {img.version} is not newer than {active_version}"
    n = len(img.edges)
    if n == 0:  # rule 14
        return "E_NO_EDGES", "no edge"
    if n > limits.max_edges:  # rule 15
        return "E_TOO_MANY_EDGES", f"{n} edges, at most {limits.max_edges}"
    if img.duration_ticks > limits.max_duration_ticks:  # rule 16
        return "E_DURATION", f"duration {img.duration_ticks} ticks, at most {limits.max_duration_ticks}"
    jets = (1 << limits.jet_count) - 1
    allowed = set(limits.allowed_masks)
    on_since = [0] * limits.jet_count
    off_since = [0] * limits.jet_count
    ever_on = 0
    prev_tick, prev_mask = 0, 0
    for i, (tick, mask) in enumerate(img.edges):  # rule 17, edge by edge
        if i > 0 and tick <= prev_tick:  # 17a
            return "E_TICK_ORDER", f"edge {i}: tick {tick} not after tick {prev_tick}"
        if mask & ~jets:  # 17b
            return "E_JET_INDEX", f"edge {i}: mask {mask:#x} names a jet >= {limits.jet_count}"
        for a, b in limits.forbidden_pairs:  # 17c
            if mask >> a & 1 and mask >> b & 1:
                return "E_OPPOSING_JETS", f"edge {i}: mask {mask:#x} opens jets {a} and {b} together"
        if mask != 0 and mask not in allowed:  # 17d
            return "E_MASK", f"edge {i}: mask {mask:#x} not in the allowed set"
        turned_off = prev_mask & ~mask
        turned_on = mask & ~prev_mask
        for j in range(limits.jet_count):  # 17e
            if turned_off >> j & 1 and tick - on_since[j] < limits.min_on_ticks:
                return "E_MIN_ON", (f"edge {i}: jet {j} on for {tick - on_since[j]} ticks, "
                                    f"minimum {limits.min_on_ticks}")
        for j in range(limits.jet_count):  # 17f
            if turned_on >> j & 1 and ever_on >> j & 1 and tick - off_since[j] < limits.min_off_ticks:
                return "E_MIN_OFF", (f"edge {i}: jet {j} off for {tick - off_since[j]} ticks, "
                                     f"minimum {limits.min_off_ticks}")
        for j in range(limits.jet_count):
            if turned_on >> j & 1:
                on_since[j] = tick
            if turned_off >> j & 1:
                off_since[j] = tick
        ever_on |= mask
        prev_tick, prev_mask = tick, mask
    if prev_mask != 0:  # rule 18
        return "E_JETS_ON_AT_END", f"last edge (tick {prev_tick}) leaves mask {prev_mask:#x} open"
    if prev_tick != img.duration_ticks:  # rule 19
        return "E_DURATION_MISMATCH", (f"last edge at tick {prev_tick}, duration field "
                                       f"{img.duration_ticks}")
    return "OK", "valid"


def validate(data: bytes, limits: OnboardLimits, active_version: int) -> str:
    """Apply every on-board rule, in the on-board order; return the status name.

    ``active_version`` is the version floor: the image's version must be
    greater. On board that is the newest version ever activated in the store
    (the active table's, except after a revert); 0 when none.
    """
    return validation_result(data, limits, active_version)[0]


# --------------------------------------------------------------------------
# Ground tools: uplink writer and inspector
# --------------------------------------------------------------------------


def build_image(
    edges: Iterable[tuple[int, int]],
    *,
    spacecraft_id: int,
    table_id: int,
    version: int,
    thruster_config_id: int,
    tick_rate_hz: int,
    duration_ticks: int | None = None,
    limits: OnboardLimits | None = None,
    active_version: int = 0,
) -> bytes:
    """Encode a table, check that it decodes to itself and, with ``limits``,
    that it passes :func:`validate` (else :class:`TableImageError`); return the bytes."""
    image = TableImage(spacecraft_id=spacecraft_id, table_id=table_id, version=version,
                       thruster_config_id=thruster_config_id, tick_rate_hz=tick_rate_hz,
                       edges=tuple(edges), duration_ticks=duration_ticks)
    data = encode(image)
    if decode(data) != image:  # self-check: what we write is what was meant
        raise RuntimeError("internal error: encoded image does not decode to its table")
    if limits is not None:
        status, reason = validation_result(data, limits, active_version)
        if status != "OK":
            raise TableImageError(status, reason)
    return data


def write_image(path: str | os.PathLike, edges: Iterable[tuple[int, int]], **fields) -> bytes:
    """:func:`build_image`, written to ``path`` atomically; return the bytes.

    The file is written to a temporary file in the same directory, flushed
    to disk and renamed over ``path``, so ``path`` is either the old file or
    the complete new image, never a partial one; nothing is written when
    :func:`build_image` fails.
    """
    data = build_image(edges, **fields)
    write_atomic(path, data)
    return data


def load_limits(path: str | os.PathLike) -> OnboardLimits:
    """Read on-board limits from JSON or TOML (keys: OnboardLimits fields)."""
    path = Path(path)
    raw = path.read_bytes()
    if path.suffix == ".toml":
        import tomllib
        d = tomllib.loads(raw.decode("utf-8"))
        d = d.get("onboard_limits", d)
    else:
        d = json.loads(raw)
    return OnboardLimits.from_dict(d)


@dataclass(frozen=True)
class Inspection:
    """What ``jetshape inspect`` reports about an image."""

    status: str  # "OK" or the first rule broken
    reason: str
    all_rules: bool  # False: only the format rules 1-8 were checked (no limits)
    image: TableImage | None  # the decoded content when the format rules hold
    crc_trailer: int | None  # the CRC as stored, when there are at least 4 bytes


def inspect(data: bytes, limits: OnboardLimits | None = None, active_version: int = 0) -> Inspection:
    """Apply every on-board rule with ``limits``, the format rules 1-8 without."""
    data = bytes(data)
    if limits is not None:
        status, reason = validation_result(data, limits, active_version)
    else:
        status, reason = _format_status(data)
    image = decode(data) if _format_status(data)[0] == "OK" else None
    crc = _u32(data, len(data) - CRC_LEN) if len(data) >= CRC_LEN else None
    return Inspection(status, reason, limits is not None, image, crc)

"""Table image: the binary, versioned, CRC-protected encoding of a Schedule.

This module is the ground-side half of the table image format
(``docs/table-format.md``): v1 (unauthenticated) and v2 (authenticated with
HMAC-SHA-256); ``firmware/jet_table_image.c`` is the on-board half. Both apply the
same validation rules in the same order and return the same status names,
and both encode a table to the same bytes. The shared test vectors
(``PYTHONPATH=testing python -m jetshape_testing.vectors OUTDIR``) hold them to that. The format's
numbers and status names are defined in :mod:`jetshape.model.constants`.

Public API:

* :class:`TableImage` -- the decoded content of an image (header + edges).
* :class:`TableKey`, :func:`load_key`, :func:`write_key`, :func:`generate_key`
  -- the HMAC key of authenticated images and its key file.
* :func:`encode` -- ``TableImage`` (and, for v2, a key) to bytes (a
  serializer: it checks field ranges only, so it can also build the faulty
  images the tests need).
* :func:`decode` -- bytes to ``TableImage``; checks the format rules 1-8 and
  raises :class:`TableImageError` naming the first one broken.
* :class:`OnboardLimits`, :func:`load_limits` and :func:`validate` -- every
  on-board rule, in the on-board order; returns a status name (``"OK"``,
  ``"E_CRC"``, ...).
* :func:`write_image` -- encode and write atomically (``jetshape uplink``).
* :func:`inspect` -- what ``jetshape inspect`` reports about an image.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
import tomllib
import zlib
from dataclasses import MISSING, asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Iterable

from ..model import constants as C
from ..util import inputs
from ..util.atomic import write_atomic, write_new
from ..schedule.pulses import PulseTracker

# --------------------------------------------------------------------------
# Format constants (docs/table-format.md, "Layout"), from jetshape.model.constants
# --------------------------------------------------------------------------

MAGIC = C.MAGIC
FORMAT_V1 = C.FORMAT_V1
FORMAT_V2 = C.FORMAT_V2
FORMAT_MAJOR = FORMAT_V1  # what an image without a key is written as
FORMAT_MINOR = C.FORMAT_MINOR
HEADER_LEN = C.HEADER_LEN
RECORD_LEN = C.RECORD_LEN
MAC_LEN = C.MAC_LEN
CRC_LEN = C.CRC_LEN
MIN_IMAGE_LEN = C.MIN_IMAGE_LEN
U32_MAX = 0xFFFFFFFF
U16_MAX = 0xFFFF

# Capacities of the on-board store: the defaults of the C macros
# JET_TABLE_MAX_EDGES, _MAX_MASKS, _MAX_PAIRS and the scheduler's duration
# bound; rule 0 (E_LIMITS) checks limits against them.
CAP_MAX_EDGES = C.CAP_MAX_EDGES
CAP_MAX_MASKS = C.CAP_MAX_MASKS
CAP_MAX_PAIRS = C.CAP_MAX_PAIRS
CAP_MAX_JETS = C.CAP_MAX_JETS
CAP_MAX_DURATION = C.MAX_TICK

OFF_MAGIC = C.OFFSET["magic"]
OFF_MAJOR = C.OFFSET["format_major"]
OFF_MINOR = C.OFFSET["format_minor"]
OFF_HEADER_LEN = C.OFFSET["header_len"]
OFF_FLAGS = C.OFFSET["flags"]
OFF_IMAGE_LEN = C.OFFSET["image_len"]
OFF_SPACECRAFT = C.OFFSET["spacecraft_id"]
OFF_TABLE_ID = C.OFFSET["table_id"]
OFF_VERSION = C.OFFSET["version"]
OFF_THRUSTER_CONFIG = C.OFFSET["thruster_config_id"]
OFF_TICK_RATE = C.OFFSET["tick_rate_hz"]
OFF_DURATION = C.OFFSET["duration_ticks"]
OFF_EDGE_COUNT = C.OFFSET["edge_count"]
OFF_RESERVED = C.OFFSET["reserved"]
OFF_KEY_ID = C.OFFSET["key_id"]

STATUS_DESCRIPTIONS = {name: C.STATUS_DESCRIPTIONS[name] for name in C.VALIDATION_STATUSES}
# Statuses only the on-board store returns (staging/activation), never validate().
STORE_STATUSES = C.STORE_STATUSES
VALIDATION_STATUSES = C.VALIDATION_STATUSES

KEY_MIN_BYTES = C.KEY_MIN_BYTES
KEY_MAX_BYTES = C.KEY_MAX_BYTES

# The most bytes each input can need (inputs.read refuses a longer file before
# reading it): a key file is two short entries, limits list at most
# CAP_MAX_MASKS masks and CAP_MAX_PAIRS pairs, and no store holds an image of
# more than a million edges (the default holds CAP_MAX_EDGES).
MAX_KEY_FILE_BYTES = 4 << 10
MAX_LIMITS_FILE_BYTES = 1 << 20
MAX_IMAGE_BYTES = HEADER_LEN + RECORD_LEN * (1 << 20) + MAC_LEN + CRC_LEN

class TableImageError(ValueError):
    """An image broke a rule; ``status`` is the rule's status name."""

    def __init__(self, status: str, message: str):
        super().__init__(f"{status}: {message}")
        self.status = status
        self.message = message


class LimitsError(ValueError):
    """On-board limits jetshape cannot use: ``field`` names the entry, the message the allowed range."""

    def __init__(self, field_name: str, message: str):
        super().__init__(message)
        self.field = field_name
        self.message = message


class KeyFileError(ValueError):
    """A key file jetshape cannot use: ``field`` names the entry, the message what is allowed."""

    def __init__(self, field_name: str, message: str):
        super().__init__(f"{field_name}: {message}")
        self.field = field_name
        self.message = message


# --------------------------------------------------------------------------
# CRC and MAC
# --------------------------------------------------------------------------


def crc32(data: bytes) -> int:
    """CRC-32/ISO-HDLC (zlib's crc32): crc32(b"123456789") == 0xCBF43926."""
    return zlib.crc32(data) & U32_MAX


@dataclass(frozen=True)
class TableKey:
    """The HMAC-SHA-256 key of authenticated (v2) images and the id the header names it by."""

    key_id: int
    secret: bytes = field(repr=False)

    def __post_init__(self) -> None:
        _check_range("key_id", self.key_id, U32_MAX)
        if not isinstance(self.secret, bytes) or not KEY_MIN_BYTES <= len(self.secret) <= KEY_MAX_BYTES:
            raise KeyFileError("secret", f"must be {KEY_MIN_BYTES} to {KEY_MAX_BYTES} bytes")

    def mac(self, data) -> bytes:
        """HMAC-SHA-256 of ``data`` (the image's header and records) with this key."""
        return hmac.new(self.secret, data, hashlib.sha256).digest()


def generate_key(key_id: int) -> TableKey:
    """A new random key (from the operating system's CSPRNG)."""
    return TableKey(key_id, secrets.token_bytes(KEY_MIN_BYTES))


def write_key(path: str | os.PathLike, key: TableKey) -> None:
    """Write a new key file (format: docs/table-format.md, "Key files"), readable by its owner only.

    FileExistsError when `path` exists: a key is never overwritten, not even
    by a keygen running at the same moment.
    """
    text = ("# jetshape table key (HMAC-SHA-256). Secret: keep it out of version control.\n"
            f"key_id = {key.key_id}\nsecret = \"{key.secret.hex()}\"\n")
    write_new(path, text, 0o600)  # FileExistsError rather than replace a key


def load_key(path: str | os.PathLike) -> TableKey:
    """Read a key file; :class:`KeyFileError` names what is wrong (CLI exit 2).

    Refused: a file readable or writable by group or others (like ssh's
    private keys), unknown entries, a key id outside 0..2^32-1, a secret that
    is not 32 to 64 bytes of hex digits.
    """
    path = Path(path)
    try:
        loaded = inputs.read(path, MAX_KEY_FILE_BYTES)
    except inputs.InputError as e:
        raise KeyFileError("file", f"{path} {e}") from None
    raw, mode = loaded.data, loaded.mode
    if os.name == "posix" and mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeyFileError("file", f"{path} is accessible by group or others (mode {stat.S_IMODE(mode):04o}); "
                                   "a key file must be readable by its owner only: chmod 600")
    try:
        doc = tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise KeyFileError("file", f"{path} is not a TOML key file: {e}") from None
    except RecursionError:
        raise KeyFileError("file", f"{path} is not a TOML key file: nested too deeply to parse") from None
    unknown = sorted(set(doc) - {"key_id", "secret"})
    if unknown:
        raise KeyFileError(unknown[0], "unknown key file entry; allowed: key_id, secret")
    for name in ("key_id", "secret"):
        if name not in doc:
            raise KeyFileError(name, "is required")
    key_id, text = doc["key_id"], doc["secret"]
    if not isinstance(key_id, int) or isinstance(key_id, bool) or not 0 <= key_id <= U32_MAX:
        raise KeyFileError("key_id", f"must be an integer in 0..{U32_MAX} (got {key_id!r})")
    try:
        secret = bytes.fromhex(text) if isinstance(text, str) else None
    except ValueError:
        secret = None
    if secret is None or not KEY_MIN_BYTES <= len(secret) <= KEY_MAX_BYTES:
        raise KeyFileError("secret", f"must be a string of {2 * KEY_MIN_BYTES} to {2 * KEY_MAX_BYTES} hex digits "
                                     f"({KEY_MIN_BYTES} to {KEY_MAX_BYTES} bytes)")
    return TableKey(key_id, secret)


# --------------------------------------------------------------------------
# Image content
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class TableImage:
    """Everything an image holds. ``edges`` are (tick, jet mask) pairs.

    ``format_major`` 1: unauthenticated; 2: authenticated, ``key_id`` names
    the key and :func:`encode` needs it. ``duration_ticks`` defaults to the
    last edge's tick. The fields the encoder derives (lengths, edge count,
    MAC, CRC) are not here: the test vectors overwrite them in the bytes.
    """

    spacecraft_id: int
    table_id: int
    version: int
    thruster_config_id: int
    tick_rate_hz: int
    edges: tuple[tuple[int, int], ...]
    duration_ticks: int | None = None
    format_major: int = FORMAT_V1
    format_minor: int = FORMAT_MINOR
    key_id: int | None = None  # v2 only

    def __post_init__(self) -> None:
        object.__setattr__(self, "edges", tuple((int(t), int(m)) for t, m in self.edges))
        if self.duration_ticks is None:
            object.__setattr__(self, "duration_ticks", self.edges[-1][0] if self.edges else 0)

    @property
    def authenticated(self) -> bool:
        return self.format_major == FORMAT_V2

    @property
    def duration_s(self) -> float:
        return self.duration_ticks / self.tick_rate_hz if self.tick_rate_hz else float("nan")

    def summary_dict(self) -> dict:
        return {
            "format": f"{self.format_major}.{self.format_minor}",
            "key_id": self.key_id,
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


def _trailer_len(major: int) -> int:
    """Bytes after the records: the MAC (v2) and the CRC."""
    return (MAC_LEN if major == FORMAT_V2 else 0) + CRC_LEN


def encode(image: TableImage, key: TableKey | None = None) -> bytes:
    """Serialize ``image``: big-endian header, records, (v2) MAC, CRC-32 trailer.

    A v2 image (``format_major`` 2) is authenticated with ``key``, whose id
    must be ``image.key_id``. Only field ranges are checked, not the on-board
    rules: use :func:`validate` (or :func:`write_image` with ``limits``).
    """
    n = len(image.edges)
    v2 = image.format_major == FORMAT_V2
    image_len = HEADER_LEN + RECORD_LEN * n + _trailer_len(image.format_major)
    word44 = image.key_id if v2 else 0
    if v2 and (key is None or key.key_id != image.key_id):
        raise ValueError(f"an authenticated (v2) image with key id {image.key_id} needs that key")
    u32 = [
        ("spacecraft_id", image.spacecraft_id),
        ("table_id", image.table_id), ("version", image.version),
        ("thruster_config_id", image.thruster_config_id), ("tick_rate_hz", image.tick_rate_hz),
        ("duration_ticks", image.duration_ticks), ("edge_count", n),
        ("key_id" if v2 else "reserved", word44), ("image_len", image_len),
    ]
    u16 = [("format_major", image.format_major), ("format_minor", image.format_minor)]
    for name, value in u32:
        _check_range(name, value, U32_MAX)
    for name, value in u16:
        _check_range(name, value, U16_MAX)
    for i, (tick, mask) in enumerate(image.edges):
        _check_range(f"edges[{i}].tick", tick, U32_MAX)
        _check_range(f"edges[{i}].mask", mask, U32_MAX)

    out = bytearray()
    out += MAGIC.to_bytes(4, "big")
    out += image.format_major.to_bytes(2, "big")
    out += image.format_minor.to_bytes(2, "big")
    out += HEADER_LEN.to_bytes(2, "big")
    out += (0).to_bytes(2, "big")  # flags
    out += image_len.to_bytes(4, "big")
    out += image.spacecraft_id.to_bytes(4, "big")
    out += image.table_id.to_bytes(4, "big")
    out += image.version.to_bytes(4, "big")
    out += image.thruster_config_id.to_bytes(4, "big")
    out += image.tick_rate_hz.to_bytes(4, "big")
    out += image.duration_ticks.to_bytes(4, "big")
    out += n.to_bytes(4, "big")
    out += word44.to_bytes(4, "big")
    assert len(out) == HEADER_LEN
    for tick, mask in image.edges:
        out += tick.to_bytes(4, "big") + mask.to_bytes(4, "big")
    if v2:
        out += key.mac(bytes(out))
    out += crc32(bytes(out)).to_bytes(4, "big")
    return bytes(out)


def _u16(data, off: int) -> int:
    return int.from_bytes(data[off:off + 2], "big")


def _u32(data, off: int) -> int:
    return int.from_bytes(data[off:off + 4], "big")


@dataclass(frozen=True)
class _Header:
    """The header of an image that passed the format rules (records not read)."""

    major: int
    minor: int
    spacecraft_id: int
    table_id: int
    version: int
    thruster_config_id: int
    tick_rate_hz: int
    duration_ticks: int
    edge_count: int
    key_id: int | None  # v2


def check_format(data) -> tuple[str, str, _Header | None]:
    """Rules 1-8 (the format rules, which need no on-board limits).

    Returns (status, message, header); status "OK" (and a header) when all
    hold. Reads only ``data[0:len(data)]``, none of the records, and nothing
    whose size depends on the edge count.
    """
    n = len(data)
    if n < MIN_IMAGE_LEN:  # rule 1
        return "E_TOO_SHORT", f"{n} bytes, an image has at least {MIN_IMAGE_LEN}", None
    magic = _u32(data, OFF_MAGIC)
    if magic != MAGIC:  # rule 2
        return "E_MAGIC", f"magic {magic:#010x}, expected {MAGIC:#010x} ('JETS')", None
    major, minor = _u16(data, OFF_MAJOR), _u16(data, OFF_MINOR)
    if major not in (FORMAT_V1, FORMAT_V2) or minor > FORMAT_MINOR:  # rule 3
        return "E_FORMAT_VERSION", (f"format {major}.{minor}, this reader supports "
                                    f"{FORMAT_V1}.0..{FORMAT_V1}.{FORMAT_MINOR} and "
                                    f"{FORMAT_V2}.0..{FORMAT_V2}.{FORMAT_MINOR}"), None
    header_len = _u16(data, OFF_HEADER_LEN)
    if header_len != HEADER_LEN:  # rule 4
        return "E_HEADER_LENGTH", f"header length {header_len}, expected {HEADER_LEN}", None
    image_len = _u32(data, OFF_IMAGE_LEN)
    if image_len != n:  # rule 5
        return "E_IMAGE_LENGTH", f"image length field {image_len}, {n} bytes received", None
    edge_count = _u32(data, OFF_EDGE_COUNT)
    trailer = _trailer_len(major)
    body = n - HEADER_LEN - trailer
    if body < 0 or body % RECORD_LEN != 0 or body // RECORD_LEN != edge_count:  # rule 6
        return "E_EDGE_COUNT", (f"edge count {edge_count} needs {HEADER_LEN + trailer + RECORD_LEN * edge_count}"
                                f" bytes in format {major}, the image has {n}"), None
    stored = _u32(data, n - CRC_LEN)
    computed = crc32(memoryview(data)[:n - CRC_LEN])
    if stored != computed:  # rule 7
        return "E_CRC", f"CRC trailer {stored:#010x}, computed {computed:#010x}", None
    flags, word44 = _u16(data, OFF_FLAGS), _u32(data, OFF_RESERVED)
    if flags != 0 or (major == FORMAT_V1 and word44 != 0):  # rule 8
        return "E_RESERVED", f"flags {flags:#06x} and (v1) reserved {word44:#010x} must be zero", None
    header = _Header(major=major, minor=minor, spacecraft_id=_u32(data, OFF_SPACECRAFT),
                     table_id=_u32(data, OFF_TABLE_ID), version=_u32(data, OFF_VERSION),
                     thruster_config_id=_u32(data, OFF_THRUSTER_CONFIG),
                     tick_rate_hz=_u32(data, OFF_TICK_RATE), duration_ticks=_u32(data, OFF_DURATION),
                     edge_count=edge_count, key_id=word44 if major == FORMAT_V2 else None)
    return "OK", "format valid", header


def _format_status(data: bytes) -> tuple[str, str]:
    """Rules 1-8: (status, message); status "OK" when all hold."""
    status, message, _ = check_format(data)
    return status, message


def _records(data, count: int):
    """The (tick, mask) records, read one at a time."""
    for i in range(count):
        off = HEADER_LEN + RECORD_LEN * i
        yield _u32(data, off), _u32(data, off + 4)


def decode(data: bytes) -> TableImage:
    """Decode an image, checking the format rules 1-8 in order.

    Raises :class:`TableImageError` (with ``.status``) for the first rule
    broken. The MAC of a v2 image is not checked here: that and the rules
    that need limits (9 on) are :func:`validate`'s.
    """
    data = bytes(data)
    status, message, h = check_format(data)
    if status != "OK":
        raise TableImageError(status, message)
    return TableImage(
        spacecraft_id=h.spacecraft_id,
        table_id=h.table_id,
        version=h.version,
        thruster_config_id=h.thruster_config_id,
        tick_rate_hz=h.tick_rate_hz,
        edges=tuple(_records(data, h.edge_count)),
        duration_ticks=h.duration_ticks,
        format_major=h.major,
        key_id=h.key_id,
    )


# --------------------------------------------------------------------------
# On-board limits and validation
# --------------------------------------------------------------------------

_U32_FIELDS = ("spacecraft_id", "table_id", "thruster_config_id", "tick_rate_hz", "max_edges",
               "jet_count", "min_on_ticks", "min_off_ticks", "max_duration_ticks")


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


@dataclass(frozen=True)
class OnboardLimits:
    """What the spacecraft accepts; mirrors ``jet_table_limits_t``.

    ``allowed_masks``: the non-zero jet masks a table may use (mask 0, all
    jets closed, is always allowed). ``forbidden_pairs``: pairs of jet
    indices that must never be open together (opposing jets).
    ``require_authentication``: only authenticated (v2) images are valid.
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
    require_authentication: bool = False

    def __post_init__(self) -> None:
        # Containers only: the values are checked, never converted (1.5 is not 1).
        object.__setattr__(self, "allowed_masks", tuple(self.allowed_masks))
        object.__setattr__(self, "forbidden_pairs", tuple(tuple(p) if isinstance(p, (list, tuple)) else p
                                                          for p in self.forbidden_pairs))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["allowed_masks"] = list(self.allowed_masks)
        d["forbidden_pairs"] = [list(p) for p in self.forbidden_pairs]
        return d

    @classmethod
    def from_dict(cls, d) -> "OnboardLimits":
        """Limits from parsed JSON or TOML; :class:`LimitsError` names the first bad field."""
        if not isinstance(d, dict):
            raise LimitsError("limits", f"must be a table of on-board limit fields (got {type(d).__name__})")
        known = [f.name for f in fields(cls)]
        unknown = sorted(set(d) - set(known))
        if unknown:
            raise LimitsError(unknown[0], f"{unknown[0]}: unknown on-board limit key; allowed: {', '.join(known)}")
        for f in fields(cls):
            if f.name not in d and f.default is MISSING:
                raise LimitsError(f.name, f"{f.name} is required")
        for name in ("allowed_masks", "forbidden_pairs"):
            if name in d and not isinstance(d[name], list):
                raise LimitsError(name, f"{name} must be a list (got {d[name]!r})")
        limits = cls(**d)
        problems = limits._problems()
        if problems:
            raise LimitsError(*problems[0])
        return limits

    def _problems(self) -> list[tuple[str, str]]:
        """(field, message) for every reason these limits are invalid (rule 0)."""
        p = [(name, f"{name} must be an integer in 0..{U32_MAX} (got {getattr(self, name)!r})")
             for name in _U32_FIELDS if not (_is_int(getattr(self, name)) and 0 <= getattr(self, name) <= U32_MAX)]
        if not isinstance(self.require_authentication, bool):
            p.append(("require_authentication", f"require_authentication must be true or false "
                                                f"(got {self.require_authentication!r})"))
        if p:
            return p
        if self.tick_rate_hz == 0:
            p.append(("tick_rate_hz", f"tick_rate_hz must be in 1..{U32_MAX} (got 0)"))
        if not 1 <= self.max_edges <= CAP_MAX_EDGES:
            p.append(("max_edges", f"max_edges must be in 1..{CAP_MAX_EDGES} (got {self.max_edges})"))
        if not 1 <= self.jet_count <= CAP_MAX_JETS:
            p.append(("jet_count", f"jet_count must be in 1..{CAP_MAX_JETS} (got {self.jet_count})"))
        if self.max_duration_ticks > CAP_MAX_DURATION:
            p.append(("max_duration_ticks", f"max_duration_ticks must be in 0..{CAP_MAX_DURATION} "
                                            f"(got {self.max_duration_ticks})"))
        if len(self.allowed_masks) > CAP_MAX_MASKS:
            p.append(("allowed_masks", f"allowed_masks must have at most {CAP_MAX_MASKS} entries "
                                       f"(got {len(self.allowed_masks)})"))
        if len(self.forbidden_pairs) > CAP_MAX_PAIRS:
            p.append(("forbidden_pairs", f"forbidden_pairs must have at most {CAP_MAX_PAIRS} entries "
                                         f"(got {len(self.forbidden_pairs)})"))
        jets = (1 << self.jet_count) - 1 if 1 <= self.jet_count <= CAP_MAX_JETS else U32_MAX
        for i, m in enumerate(self.allowed_masks):
            if not _is_int(m) or not 0 <= m <= U32_MAX:
                p.append((f"allowed_masks[{i}]", f"allowed_masks[{i}] must be an integer in 0..{U32_MAX} (got {m!r})"))
            elif m & ~jets:
                p.append((f"allowed_masks[{i}]", f"allowed_masks[{i}] = {m:#x} names a jet outside jet_count "
                                                 f"(allowed: bits 0..{self.jet_count - 1})"))
        for i, pair in enumerate(self.forbidden_pairs):
            ok = isinstance(pair, tuple) and len(pair) == 2 and all(_is_int(j) for j in pair)
            if not ok or not (0 <= pair[0] < self.jet_count and 0 <= pair[1] < self.jet_count) or pair[0] == pair[1]:
                p.append((f"forbidden_pairs[{i}]", f"forbidden_pairs[{i}] must be two distinct jet indices in "
                                                   f"0..{self.jet_count - 1} (got {pair!r})"))
        return p

    def problems(self) -> list[str]:
        """Why these limits are invalid (rule 0, E_LIMITS); empty when valid."""
        return [message for _, message in self._problems()]


def _mac_status(data, h: _Header, require_authentication: bool, key: TableKey | None) -> tuple[str, str]:
    """Rules 9a-9c: the authentication policy and the MAC."""
    if h.major == FORMAT_V1:
        if require_authentication:  # 9a
            return "E_UNAUTHENTICATED", "an unauthenticated (v1) image where authentication is required"
        return "OK", ""
    if key is None or key.key_id != h.key_id:  # 9b
        return "E_KEY_UNKNOWN", (f"authenticated with key id {h.key_id}, "
                                 + ("no key given" if key is None else f"the key given is key id {key.key_id}"))
    n = len(data)
    body = memoryview(data)[:n - MAC_LEN - CRC_LEN]
    if not hmac.compare_digest(key.mac(body), bytes(data[n - MAC_LEN - CRC_LEN:n - CRC_LEN])):  # 9c
        return "E_MAC", f"the HMAC-SHA-256 with key id {h.key_id} does not match the image's MAC"
    return "OK", ""


def validation_result(data: bytes, limits: OnboardLimits, active_version: int,
                      key: TableKey | None = None) -> tuple[str, str]:
    """Like :func:`validate` but returns (status, human-readable reason)."""
    data = bytes(data)
    problems = limits.problems()
    if problems:  # rule 0
        return "E_LIMITS", "; ".join(problems)
    status, message, h = check_format(data)  # rules 1-8
    if status != "OK":
        return status, message
    status, message = _mac_status(data, h, limits.require_authentication, key)  # rules 9a-9c
    if status != "OK":
        return status, message
    if h.spacecraft_id != limits.spacecraft_id:  # rule 10
        return "E_SPACECRAFT", f"spacecraft id {h.spacecraft_id}, this is {limits.spacecraft_id}"
    if h.table_id != limits.table_id:  # rule 11
        return "E_TABLE_ID", f"table id {h.table_id}, expected {limits.table_id}"
    if h.thruster_config_id != limits.thruster_config_id:  # rule 12
        return "E_THRUSTER_CONFIG", (f"thruster configuration {h.thruster_config_id}, on board "
                                     f"{limits.thruster_config_id}")
    if h.tick_rate_hz != limits.tick_rate_hz:  # rule 13
        return "E_TICK_RATE", f"tick rate {h.tick_rate_hz} Hz, on board {limits.tick_rate_hz} Hz"
    if h.version <= active_version:  # rule 14
        return "E_VERSION_REPLAY", f"version {h.version} is not newer than {active_version}"
    n = h.edge_count
    if n == 0:  # rule 15
        return "E_NO_EDGES", "no edge"
    if n > limits.max_edges:  # rule 16: before any record is read, as on board
        return "E_TOO_MANY_EDGES", f"{n} edges, at most {limits.max_edges}"
    if h.duration_ticks > limits.max_duration_ticks:  # rule 17
        return "E_DURATION", f"duration {h.duration_ticks} ticks, at most {limits.max_duration_ticks}"
    jets = (1 << limits.jet_count) - 1
    allowed = set(limits.allowed_masks)
    pulses = PulseTracker(limits.jet_count, limits.min_on_ticks, limits.min_off_ticks)
    prev_tick, prev_mask = 0, 0
    for i, (tick, mask) in enumerate(_records(data, n)):  # rule 18, edge by edge
        if i > 0 and tick <= prev_tick:  # 18a
            return "E_TICK_ORDER", f"edge {i}: tick {tick} not after tick {prev_tick}"
        if mask & ~jets:  # 18b
            return "E_JET_INDEX", f"edge {i}: mask {mask:#x} names a jet >= {limits.jet_count}"
        for a, b in limits.forbidden_pairs:  # 18c
            if mask >> a & 1 and mask >> b & 1:
                return "E_OPPOSING_JETS", f"edge {i}: mask {mask:#x} opens jets {a} and {b} together"
        if mask != 0 and mask not in allowed:  # 18d
            return "E_MASK", f"edge {i}: mask {mask:#x} not in the allowed set"
        fault = pulses.step(tick, mask)  # 18e, 18f
        if fault is not None:
            state = "on" if fault.rule == "E_MIN_ON" else "off"
            return fault.rule, (f"edge {i}: jet {fault.jet} {state} for {fault.ticks} ticks, "
                                f"minimum {fault.minimum}")
        prev_tick, prev_mask = tick, mask
    if prev_mask != 0:  # rule 19
        return "E_JETS_ON_AT_END", f"last edge (tick {prev_tick}) leaves mask {prev_mask:#x} open"
    if prev_tick != h.duration_ticks:  # rule 20
        return "E_DURATION_MISMATCH", (f"last edge at tick {prev_tick}, duration field "
                                       f"{h.duration_ticks}")
    return "OK", "valid"


def validate(data: bytes, limits: OnboardLimits, active_version: int, key: TableKey | None = None) -> str:
    """Apply every on-board rule, in the on-board order; return the status name.

    ``active_version`` is the version floor: the image's version must be
    greater. On board that is the newest version ever activated in the store
    (the active table's, except after a revert); 0 when none. ``key`` is the
    key a v2 image must be authenticated with (the spacecraft's key of that id).
    """
    return validation_result(data, limits, active_version, key)[0]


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
    key: TableKey | None = None,
) -> bytes:
    """Encode a table, check that it decodes to itself and, with ``limits``,
    that it passes :func:`validate` (else :class:`TableImageError`); return the bytes.

    With ``key`` the image is authenticated (format v2, the key's id in the
    header).
    """
    image = TableImage(spacecraft_id=spacecraft_id, table_id=table_id, version=version,
                       thruster_config_id=thruster_config_id, tick_rate_hz=tick_rate_hz,
                       edges=tuple(edges), duration_ticks=duration_ticks,
                       format_major=FORMAT_V1 if key is None else FORMAT_V2,
                       key_id=None if key is None else key.key_id)
    data = encode(image, key)
    if decode(data) != image:  # self-check: what we write is what was meant
        raise RuntimeError("internal error: encoded image does not decode to its table")
    if limits is not None:
        status, reason = validation_result(data, limits, active_version, key)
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
    """Read on-board limits from JSON or TOML (keys: OnboardLimits fields).

    In TOML they may sit under ``[onboard_limits]``. :class:`LimitsError`
    (a ValueError) names the field and what is allowed; OSError when the
    file cannot be read.
    """
    path = Path(path)
    try:
        raw = inputs.read(path, MAX_LIMITS_FILE_BYTES).data
    except inputs.InputError as e:
        raise LimitsError("file", f"{path} {e}") from None
    try:
        text = raw.decode("utf-8")
        if path.suffix == ".toml":
            d = tomllib.loads(text)
            d = d.get("onboard_limits", d)
        else:
            d = inputs.parse_json(text)
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        kind = "TOML" if path.suffix == ".toml" else "JSON"
        raise LimitsError("file", f"{path} is not a {kind} limits file: {e}") from None
    return OnboardLimits.from_dict(d)


@dataclass(frozen=True)
class Inspection:
    """What ``jetshape inspect`` reports about an image."""

    status: str  # "OK" or the first rule broken
    reason: str
    all_rules: bool  # False: only the format rules 1-8 were checked (no limits)
    image: TableImage | None  # the decoded content when the format rules hold and a store could hold it
    crc_trailer: int | None  # the CRC as stored, when there are at least 4 bytes
    edge_count: int | None  # the header's, when the format rules hold
    key_used: bool = False  # a key was given: the authentication rules 9a-9c were applied too


def inspect(data: bytes, limits: OnboardLimits | None = None, active_version: int = 0,
            key: TableKey | None = None) -> Inspection:
    """Apply every on-board rule with ``limits``, the format rules without.

    A ``key`` (the spacecraft's) is always used: the image must then be
    authenticated with it, with or without limits, so a v1 image is
    E_UNAUTHENTICATED and a v2 image's MAC is checked.
    """
    data = bytes(data)
    if limits is not None:
        if key is not None:
            limits = replace(limits, require_authentication=True)
        status, reason = validation_result(data, limits, active_version, key=key)
    else:
        status, reason = _format_status(data)
    fmt, _, header = check_format(data)
    if limits is None and key is not None and fmt == "OK":
        status, reason = _mac_status(data, header, True, key)  # rules 9a-9c
        reason = reason or "format valid, authenticated with the key given"
    # More records than any store holds are never decoded (a 5 M-edge image would
    # take a gigabyte): the status and its reason are all there is to show.
    listed = fmt == "OK" and header.edge_count <= CAP_MAX_EDGES
    image = decode(data) if listed else None
    crc = _u32(data, len(data) - CRC_LEN) if len(data) >= CRC_LEN else None
    return Inspection(status, reason, limits is not None, image, crc, None if header is None else header.edge_count,
                      key is not None)

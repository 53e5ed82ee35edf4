"""Shared table-image test vectors: ``PYTHONPATH=testing python -m jetshape_testing.vectors OUTDIR``.

Writes into OUTDIR:

* ``<name>.bin``       -- one image per vector: the valid ones and one per
                          kind of fault, each built by :mod:`jetshape.image.table`;
* ``index.txt``        -- one line per vector: name, expected status,
                          version floor, limits file, file, description
                          (``#`` comments);
* ``limits.json``      -- the on-board limits most vectors are checked against
                          (usable with ``jetshape inspect --limits``);
* ``limits_auth.json`` -- the same, requiring authentication (the vectors of
                          the policy rule 9a);
* ``key.toml``         -- the key file of :data:`KEY`, the public test key the
                          authenticated (v2) vectors are signed with;
* ``jet_table_vectors.h`` -- the same vectors as C data (bytes, expected
                          status enum and name, floor, and for the images the
                          C encoder (and signer) can produce, the table
                          content), included by the C table tests and
                          ``fuzz/fuzz_table.c``.

Every vector's expected status is what :func:`jetshape.image.table.validate`
returns for it with :data:`KEY` as the on-board key; :func:`build_vectors`
asserts that, so Python and C are held to one list. The output is
deterministic (no timestamps).
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path

from jetshape.image import table as T

from .faults import encode_faulty

# The limits the vectors are checked against: a 4-jet configuration, jets
# 0/1 and 2/3 opposing, single jets and two same-sense couples allowed.
LIMITS = T.OnboardLimits(
    spacecraft_id=42,
    table_id=7,
    thruster_config_id=3,
    tick_rate_hz=1000,
    max_edges=16,
    jet_count=4,
    allowed_masks=(0x1, 0x2, 0x4, 0x8, 0x5, 0xA),
    forbidden_pairs=((0, 1), (2, 3)),
    min_on_ticks=5,
    min_off_ticks=5,
    max_duration_ticks=60000,
)
LIMITS_AUTH = replace(LIMITS, require_authentication=True)

# The key the authenticated vectors are signed with. Derived from a public
# phrase and published here on purpose, like the keys of RFC 4231: a test
# key, never a flight key (those live in key files outside any repository).
KEY = T.TableKey(9, hashlib.sha256(b"jetshape public test key - never a flight key").digest())
# A key the spacecraft does not hold, and the right id with the wrong secret.
OTHER_KEY = T.TableKey(10, hashlib.sha256(b"jetshape public test key 10").digest())
WRONG_SECRET = T.TableKey(KEY.key_id, hashlib.sha256(b"jetshape wrong secret").digest())

BASE_VERSION = 4  # the table the C tests make active before checking the others
FLOOR = BASE_VERSION  # the version floor most vectors are checked against

VALID_EDGES = ((0, 0x5), (40, 0x1), (100, 0x0), (110, 0xA), (150, 0x2), (310, 0x0),
               (320, 0x5), (360, 0x1), (420, 0x0))


def _table(version: int = BASE_VERSION + 1, edges=VALID_EDGES, **kw) -> T.TableImage:
    base = dict(spacecraft_id=LIMITS.spacecraft_id, table_id=LIMITS.table_id, version=version,
                thruster_config_id=LIMITS.thruster_config_id, tick_rate_hz=LIMITS.tick_rate_hz,
                edges=edges)
    base.update(kw)
    return T.TableImage(**base)


def _recrc(data: bytes) -> bytes:
    """Replace the trailer with the CRC of everything before it."""
    return data[:-4] + T.crc32(data[:-4]).to_bytes(4, "big")


def _signed(key: T.TableKey = KEY, **kw) -> T.TableImage:
    return replace(_table(**kw), format_major=T.FORMAT_V2, key_id=key.key_id)


def _flip(data: bytes, byte: int, bit: int = 0) -> bytes:
    b = bytearray(data)
    b[byte] ^= 1 << bit
    return bytes(b)


@dataclass(frozen=True)
class Vector:
    name: str
    status: str
    data: bytes
    description: str
    floor: int = FLOOR
    table: T.TableImage | None = None  # set when the C encoder (and signer) produce exactly `data`
    require_auth: bool = False  # checked against LIMITS_AUTH instead of LIMITS

    @property
    def limits(self) -> T.OnboardLimits:
        return LIMITS_AUTH if self.require_auth else LIMITS

    @property
    def needs_key(self) -> bool:
        """The validator reaches the MAC: without the key the status is E_KEY_UNKNOWN."""
        status, _, header = T.check_format(self.data)
        return status == "OK" and header.major == T.FORMAT_V2


def build_vectors() -> list[Vector]:
    valid = _table()
    valid_bytes = T.encode(valid)
    v: list[Vector] = []

    def add(name, status, data, description, floor=FLOOR, table=None, require_auth=False):
        v.append(Vector(name, status, bytes(data), description, floor, table, require_auth))

    def canon(name, status, tbl, description, floor=FLOOR, require_auth=False):
        add(name, status, T.encode(tbl, KEY), description, floor, tbl, require_auth)

    def fault(name, status, tbl, description, floor=FLOOR, key=KEY, **header):
        # header fields written over (faults.FIELDS), or a key the C signer does not hold
        add(name, status, encode_faulty(tbl, key, **header), description, floor)

    canon("base_v4", "OK", _table(version=BASE_VERSION), "the table made active first (version 4)", 0)
    canon("valid", "OK", valid, "a valid two-axis bang-bang table, version 5")
    canon("valid_single_edge", "OK", _table(edges=((0, 0),)), "one edge, all jets closed")
    canon("valid_max_edges", "OK",
          _table(edges=tuple((10 * i, 0x1 if i % 2 == 0 else 0) for i in range(16))),
          "exactly max_edges (16) edges")
    canon("valid_min_pulse", "OK", _table(edges=((0, 0x1), (5, 0), (10, 0x1), (15, 0))),
          "pulses and gaps of exactly the minimum on/off time")

    # format rules 1-8
    add("empty", "E_TOO_SHORT", b"", "zero bytes")
    add("header_only", "E_TOO_SHORT", valid_bytes[:T.HEADER_LEN], "a header without CRC")
    add("short_of_minimum", "E_TOO_SHORT", valid_bytes[:T.MIN_IMAGE_LEN - 1], "51 bytes")
    add("one_byte_short", "E_IMAGE_LENGTH", valid_bytes[:-1], "the valid image less its last byte")
    add("one_byte_long", "E_IMAGE_LENGTH", valid_bytes + b"\x00", "the valid image plus a zero byte")
    fault("bad_magic", "E_MAGIC", valid, "magic 'JETT'", magic=0x4A455454)
    fault("magic_byte_swapped", "E_MAGIC", valid, "magic written little-endian", magic=0x5354454A)
    fault("format_major_3", "E_FORMAT_VERSION", replace(valid, format_major=3),
          "unsupported major version 3")
    fault("format_major_0", "E_FORMAT_VERSION", replace(valid, format_major=0), "major version 0")
    fault("format_minor_1", "E_FORMAT_VERSION", replace(valid, format_minor=1),
          "minor version newer than the reader")
    fault("header_len_52", "E_HEADER_LENGTH", valid, "header length 52", header_len=52)
    fault("header_len_0", "E_HEADER_LENGTH", valid, "header length 0", header_len=0)
    fault("image_len_field_long", "E_IMAGE_LENGTH",
          valid, "image length field 8 too large", image_len=len(valid_bytes) + 8)
    fault("image_len_field_short", "E_IMAGE_LENGTH",
          valid, "image length field 8 too small", image_len=len(valid_bytes) - 8)
    fault("edge_count_ffffffff", "E_EDGE_COUNT", valid,
          "edge count 0xFFFFFFFF with 9 records (must not read past the image)", edge_count=0xFFFFFFFF)
    fault("edge_count_ffffffff_no_records", "E_EDGE_COUNT",
          replace(valid, edges=(), duration_ticks=0),
          "edge count 0xFFFFFFFF in a 52-byte image", edge_count=0xFFFFFFFF)
    fault("edge_count_plus_one", "E_EDGE_COUNT",
          valid, "edge count one more than the records", edge_count=len(VALID_EDGES) + 1)
    fault("edge_count_minus_one", "E_EDGE_COUNT",
          valid, "edge count one less than the records", edge_count=len(VALID_EDGES) - 1)
    padded = valid_bytes[:-4] + b"\x00\x00\x00\x00" + valid_bytes[-4:]
    padded = padded[:T.OFF_IMAGE_LEN] + len(padded).to_bytes(4, "big") + padded[T.OFF_IMAGE_LEN + 4:]
    add("partial_record", "E_EDGE_COUNT", _recrc(padded),
        "4 stray bytes after the records, lengths and CRC consistent")
    add("crc_flipped", "E_CRC", _flip(valid_bytes, len(valid_bytes) - 1), "CRC trailer bit 0 flipped")
    add("record_corrupted", "E_CRC", _flip(valid_bytes, T.HEADER_LEN + 7, 3),
        "a mask bit flipped, CRC not updated")
    add("crc_zero", "E_CRC", valid_bytes[:-4] + b"\x00\x00\x00\x00", "CRC trailer zero")
    fault("flags_nonzero", "E_RESERVED", valid, "flags 0x0001", flags=0x0001)
    fault("reserved_nonzero", "E_RESERVED", valid, "reserved 0x80000000", reserved=0x80000000)

    # identity and version rules 9-13
    canon("wrong_spacecraft", "E_SPACECRAFT", replace(valid, spacecraft_id=43), "spacecraft 43")
    canon("wrong_table_id", "E_TABLE_ID", replace(valid, table_id=8), "table id 8")
    canon("wrong_thruster_config", "E_THRUSTER_CONFIG", replace(valid, thruster_config_id=4),
          "thruster configuration 4")
    canon("wrong_tick_rate", "E_TICK_RATE", replace(valid, tick_rate_hz=100), "100 Hz")
    canon("version_equal", "E_VERSION_REPLAY", _table(version=BASE_VERSION),
          "replay of the active version")
    canon("version_older", "E_VERSION_REPLAY", _table(version=BASE_VERSION - 1), "older version")
    canon("version_zero", "E_VERSION_REPLAY", _table(version=0), "version 0, no table active", 0)

    # content rules 14-19
    canon("no_edges", "E_NO_EDGES", _table(edges=()), "zero edges")
    canon("too_many_edges", "E_TOO_MANY_EDGES",
          _table(edges=tuple((10 * i, 0x1 if i % 2 == 0 else 0) for i in range(18))),
          "18 edges, at most 16")
    canon("duration_over_max", "E_DURATION", _table(edges=((0, 0x1), (100, 0), (60001, 0))),
          "duration 60001 ticks, at most 60000")
    canon("tick_equal", "E_TICK_ORDER", _table(edges=((0, 0x1), (100, 0), (100, 0x2), (200, 0))),
          "two edges at tick 100")
    canon("tick_decreasing", "E_TICK_ORDER",
          _table(edges=((0, 0x1), (100, 0), (90, 0x2), (200, 0))), "tick 90 after tick 100")
    canon("jet_index_4", "E_JET_INDEX", _table(edges=((0, 0x10), (100, 0))),
          "jet 4 of a 4-jet configuration")
    canon("jet_index_31", "E_JET_INDEX", _table(edges=((0, 0x1), (100, 0x80000000), (200, 0))),
          "jet 31")
    canon("opposing_jets", "E_OPPOSING_JETS", _table(edges=((0, 0x1), (100, 0x3), (200, 0))),
          "jets 0 and 1 (opposing) open together")
    canon("opposing_jets_23", "E_OPPOSING_JETS", _table(edges=((0, 0xC), (100, 0))),
          "jets 2 and 3 (opposing) open together")
    canon("mask_not_allowed", "E_MASK", _table(edges=((0, 0x9), (100, 0))),
          "jets 0 and 3: not opposing, not an allowed mask")
    canon("pulse_too_short", "E_MIN_ON", _table(edges=((0, 0x1), (4, 0), (100, 0x2), (200, 0))),
          "a 4-tick pulse, minimum 5")
    canon("pulse_too_short_at_end", "E_MIN_ON",
          _table(edges=((0, 0x1), (100, 0x5), (104, 0))), "jet 2 on for 4 ticks at the end")
    canon("gap_too_short", "E_MIN_OFF", _table(edges=((0, 0x1), (100, 0), (104, 0x1), (200, 0))),
          "jet 0 off for 4 ticks, minimum 5")
    canon("jet_on_at_end", "E_JETS_ON_AT_END", _table(edges=((0, 0x1), (100, 0), (110, 0x2))),
          "the last edge opens jet 1")
    canon("duration_too_long", "E_DURATION_MISMATCH", replace(valid, duration_ticks=421),
          "duration field 421, last edge at 420")
    canon("duration_too_short", "E_DURATION_MISMATCH", replace(valid, duration_ticks=419),
          "duration field 419, last edge at 420")

    # authentication: format v2 (rules 3-9)
    signed = _signed()
    signed_bytes = T.encode(signed, KEY)
    mac_at = len(signed_bytes) - T.MAC_LEN - T.CRC_LEN
    canon("auth_valid", "OK", signed, "the valid table, authenticated with the test key (v2)")
    canon("auth_valid_required", "OK", signed, "the same where authentication is required, empty store",
          0, require_auth=True)
    add("unauthenticated_refused", "E_UNAUTHENTICATED", valid_bytes,
        "the valid v1 table where authentication is required, empty store", 0, require_auth=True)
    canon("auth_single_edge", "OK", _signed(edges=((0, 0),)), "v2 with one edge")
    add("auth_mac_flipped", "E_MAC", _recrc(_flip(signed_bytes, mac_at + 31, 7)),
        "one MAC bit flipped, CRC made consistent")
    add("auth_record_tampered", "E_MAC", _recrc(_flip(signed_bytes, T.HEADER_LEN + 7, 3)),
        "a mask bit flipped after signing, CRC made consistent")
    add("auth_version_tampered", "E_MAC", _recrc(_flip(signed_bytes, T.OFF_VERSION + 3, 1)),
        "the version raised after signing, CRC made consistent")
    fault("auth_unknown_key", "E_KEY_UNKNOWN", _signed(key=OTHER_KEY),
          "signed with key id 10, which the spacecraft does not hold", key=OTHER_KEY)
    fault("auth_wrong_secret", "E_MAC", signed, "key id 9 with another secret", key=WRONG_SECRET)
    add("auth_crc_flipped", "E_CRC", _flip(signed_bytes, len(signed_bytes) - 1),
        "CRC trailer bit 0 flipped (the CRC is checked before the MAC)")
    no_mac = signed_bytes[:mac_at] + signed_bytes[-T.CRC_LEN:]
    no_mac = no_mac[:T.OFF_IMAGE_LEN] + len(no_mac).to_bytes(4, "big") + no_mac[T.OFF_IMAGE_LEN + 4:]
    add("auth_mac_missing", "E_EDGE_COUNT", _recrc(no_mac),
        "v2 header, the MAC cut out, lengths and CRC consistent")
    v1_as_v2 = valid_bytes[:T.OFF_MAJOR] + b"\x00\x02" + valid_bytes[T.OFF_MAJOR + 2:]
    add("v1_labelled_v2", "E_EDGE_COUNT", _recrc(v1_as_v2), "a v1 image relabelled format 2")
    stripped = no_mac[:T.OFF_MAJOR] + b"\x00\x01" + no_mac[T.OFF_MAJOR + 2:]
    add("auth_stripped_to_v1", "E_RESERVED", _recrc(stripped),
        "MAC removed and relabelled v1: the key id is left in the reserved field")
    fault("auth_flags_nonzero", "E_RESERVED", signed, "v2 with flags 0x0001", flags=0x0001)
    fault("auth_format_minor_1", "E_FORMAT_VERSION", replace(signed, format_minor=1), "format 2.1")
    canon("auth_wrong_spacecraft", "E_SPACECRAFT", replace(signed, spacecraft_id=43),
          "authentic, but for spacecraft 43")
    canon("auth_opposing_jets", "E_OPPOSING_JETS", _signed(edges=((0, 0x1), (100, 0x3), (200, 0))),
          "authentic, but opens jets 0 and 1 together")
    canon("auth_replay", "E_VERSION_REPLAY", _signed(version=BASE_VERSION),
          "authentic, but the active version again")

    for vec in v:
        got = T.validate(vec.data, vec.limits, vec.floor, KEY)
        assert got == vec.status, f"vector {vec.name}: validate() gives {got}, listed {vec.status}"
        assert len({x.name for x in v}) == len(v)
    return v


@dataclass(frozen=True)
class Stricter:
    """Limits a store may be recovered with after base_v4 was activated under
    LIMITS: the stored table must then be refused with ``status``."""

    name: str
    limits: T.OnboardLimits
    status: str


def build_stricter() -> list[Stricter]:
    """One set of stricter limits per rule a stored table is re-checked against
    (at recovery and at every start); each status is what validate() gives
    the base_v4 image under those limits."""
    s = [
        Stricter("forbidden_pair_0_2", replace(LIMITS, forbidden_pairs=LIMITS.forbidden_pairs + ((0, 2),)),
                 "E_OPPOSING_JETS"),
        Stricter("jet_count_1", replace(LIMITS, jet_count=1, allowed_masks=(0x1,), forbidden_pairs=()),
                 "E_JET_INDEX"),
        Stricter("thruster_config_4", replace(LIMITS, thruster_config_id=4), "E_THRUSTER_CONFIG"),
        Stricter("spacecraft_43", replace(LIMITS, spacecraft_id=43), "E_SPACECRAFT"),
        Stricter("table_id_8", replace(LIMITS, table_id=8), "E_TABLE_ID"),
        Stricter("tick_rate_100", replace(LIMITS, tick_rate_hz=100), "E_TICK_RATE"),
        Stricter("max_edges_8", replace(LIMITS, max_edges=8), "E_TOO_MANY_EDGES"),
        Stricter("max_duration_5", replace(LIMITS, max_duration_ticks=5), "E_DURATION"),
        Stricter("mask_0xa_not_allowed", replace(LIMITS, allowed_masks=(0x1, 0x2, 0x4, 0x8, 0x5)), "E_MASK"),
        Stricter("min_on_50", replace(LIMITS, min_on_ticks=50), "E_MIN_ON"),
        Stricter("min_off_250", replace(LIMITS, min_off_ticks=250), "E_MIN_OFF"),
        Stricter("require_authentication", LIMITS_AUTH, "E_UNAUTHENTICATED"),
    ]
    base = T.encode(_table(version=BASE_VERSION))
    for x in s:
        got = T.validate(base, x.limits, 0, KEY)
        assert got == x.status, f"stricter limits {x.name}: validate() gives {got}, listed {x.status}"
    return s


# --------------------------------------------------------------------------
# Writers
# --------------------------------------------------------------------------

_BANNER = "generated by `python -m jetshape_testing.vectors`; do not edit"


def _c_bytes(data: bytes, indent: str = "    ") -> str:
    if not data:
        return indent + "0x00 /* placeholder: this vector is empty (len 0) */"
    lines = []
    for i in range(0, len(data), 12):
        lines.append(indent + ", ".join(f"0x{b:02X}" for b in data[i:i + 12]) + ",")
    return "\n".join(lines)


def _c_u32(x: int) -> str:
    return f"0x{x:08X}u"


def _c_limits(name: str, L: T.OnboardLimits) -> list[str]:
    return [
        f"static const jet_table_limits_t {name} = {{",
        f"    {_c_u32(L.spacecraft_id)}, /* spacecraft_id */",
        f"    {_c_u32(L.table_id)}, /* table_id */",
        f"    {_c_u32(L.thruster_config_id)}, /* thruster_config_id */",
        f"    {_c_u32(L.tick_rate_hz)}, /* tick_rate_hz */",
        f"    {L.max_edges}u, /* max_edges */",
        f"    {L.jet_count}u, /* jet_count */",
        "    { " + ", ".join(_c_u32(m) for m in L.allowed_masks) + " }, /* allowed_mask */",
        f"    {len(L.allowed_masks)}u, /* allowed_mask_count */",
        # C99 has no empty initializer: no pair is one zero pair, not counted
        "    { " + (", ".join(f"{{ {a}u, {b}u }}" for a, b in L.forbidden_pairs) or "{ 0u, 0u }") + " }, /* forbidden_pair */",
        f"    {len(L.forbidden_pairs)}u, /* forbidden_pair_count */",
        f"    {L.min_on_ticks}u, /* min_on_ticks */",
        f"    {L.min_off_ticks}u, /* min_off_ticks */",
        f"    {L.max_duration_ticks}u, /* max_duration_ticks */",
        f"    {int(L.require_authentication)}u /* require_authentication */",
        "};",
    ]


def _c_stricter(x: Stricter) -> list[str]:
    body = _c_limits("", x.limits)[1:-1]
    return [f'    {{ "{x.name}", {{', *["    " + line for line in body], f"    }}, JET_TABLE_{x.status} }},"]


def render_c_header(vectors: list[Vector], stricter: list[Stricter]) -> str:
    out = [
        f"/* jet_table_vectors.h - {_BANNER}. */",
        "#ifndef JET_TABLE_VECTORS_H",
        "#define JET_TABLE_VECTORS_H",
        "",
        "#include <stddef.h>",
        "#include <stdint.h>",
        "#include <string.h>",
        '#include "jet_edge.h"',
        '#include "jet_table.h"',
        "",
        f"#define JET_VECTOR_COUNT {len(vectors)}u",
        f"#define JET_VECTOR_BASE_VERSION {BASE_VERSION}u",
        "",
        "typedef struct {",
        "    const char *name;",
        "    const char *status_name;   /* jet_table_status_name() of the expected status */",
        "    jet_table_status_t status; /* what jet_table_validate_auth() must return with the test key */",
        "    uint32_t floor;            /* version floor passed to the validator */",
        "    int require_auth;          /* 1: checked against jet_vector_limits_auth */",
        "    int needs_key;             /* 1: without the key the validator returns E_KEY_UNKNOWN */",
        "    const uint8_t *bytes;",
        "    uint32_t len;",
        "    int has_table;             /* 1: jet_table_encode(info, edges) gives exactly bytes ... */",
        "    int sign;                  /* ... then jet_table_sign() with the test key */",
        "    jet_table_info_t info;",
        "    const jet_edge_t *edges;",
        "    uint32_t edge_count;",
        "    const char *description;",
        "} jet_vector_t;",
        "",
        "/* jetshape.image.table's status names, in enum order: the C enum must match. */",
        f"#define JET_VECTOR_STATUS_NAME_COUNT {len(T.VALIDATION_STATUSES) + len(T.STORE_STATUSES)}u",
        "static const char *const jet_vector_status_names[JET_VECTOR_STATUS_NAME_COUNT] = {",
        *[f'    "{n}",' for n in (*T.VALIDATION_STATUSES, *T.STORE_STATUSES)],
        "};",
        "",
        "/* The public test key the authenticated vectors are signed with (never a flight key). */",
        f"#define JET_VECTOR_KEY_ID {KEY.key_id}u",
        f"static const uint8_t jet_vector_key_secret[{len(KEY.secret)}] = {{",
        _c_bytes(KEY.secret),
        "};",
        "",
        "/* The on-board limits the vectors are checked against. */",
        *_c_limits("jet_vector_limits", LIMITS),
        *_c_limits("jet_vector_limits_auth", LIMITS_AUTH),
        "",
    ]
    for i, vec in enumerate(vectors):
        out.append(f"/* {vec.name}: {vec.description} -> {vec.status} */")
        out.append(f"static const uint8_t jet_vector_{i}_bytes[] = {{")
        out.append(_c_bytes(vec.data))
        out.append("};")
        if vec.table is not None and vec.table.edges:
            out.append(f"static const jet_edge_t jet_vector_{i}_edges[] = {{")
            for t, m in vec.table.edges:
                out.append(f"    {{ {_c_u32(t)}, {_c_u32(m)} }},")
            out.append("};")
        out.append("")
    out.append("static const jet_vector_t jet_vectors[JET_VECTOR_COUNT] = {")
    for i, vec in enumerate(vectors):
        t = vec.table
        if t is not None:
            info = (f"{{ {_c_u32(t.spacecraft_id)}, {_c_u32(t.table_id)}, {_c_u32(t.version)}, "
                    f"{_c_u32(t.thruster_config_id)}, {_c_u32(t.tick_rate_hz)}, "
                    f"{_c_u32(t.duration_ticks)} }}")
            edges = f"jet_vector_{i}_edges" if t.edges else "(const jet_edge_t *)0"
            n = len(t.edges)
        else:
            info, edges, n = "{ 0u, 0u, 0u, 0u, 0u, 0u }", "(const jet_edge_t *)0", 0
        sign = int(t is not None and t.format_major == T.FORMAT_V2)
        desc = vec.description.replace("\\", "\\\\").replace('"', '\\"')
        out.append(f'    {{ "{vec.name}", "{vec.status}", JET_TABLE_{vec.status}, {vec.floor}u, '
                   f"{int(vec.require_auth)}, {int(vec.needs_key)},")
        out.append(f"      jet_vector_{i}_bytes, {len(vec.data)}u, {1 if t is not None else 0}, {sign}, {info},")
        out.append(f'      {edges}, {n}u, "{desc}" }},')
    out.append("};")
    out += [
        "",
        "/* The vector called `name`, or NULL. */",
        "static inline const jet_vector_t *jet_vector_named(const char *name)",
        "{",
        "    uint32_t i;",
        "    for (i = 0u; i < JET_VECTOR_COUNT; ++i) {",
        "        if (strcmp(jet_vectors[i].name, name) == 0) {",
        "            return &jet_vectors[i];",
        "        }",
        "    }",
        "    return NULL;",
        "}",
        "",
        "/* Stricter limits than jet_vector_limits, and the status with which a store",
        " * recovered with them must refuse base_v4 (activated under jet_vector_limits). */",
        "typedef struct {",
        "    const char *name;",
        "    jet_table_limits_t limits;",
        "    jet_table_status_t status;",
        "} jet_vector_stricter_t;",
        f"#define JET_VECTOR_STRICTER_COUNT {len(stricter)}u",
        "static const jet_vector_stricter_t jet_vector_stricter[JET_VECTOR_STRICTER_COUNT] = {",
        *[line for x in stricter for line in _c_stricter(x)],
        "};",
        "",
        "/* The limits a vector is checked against. */",
        "static inline const jet_table_limits_t *jet_vector_limits_of(const jet_vector_t *v)",
        "{",
        "    return v->require_auth ? &jet_vector_limits_auth : &jet_vector_limits;",
        "}",
        "",
        "/* The table of the `valid` vector under another version, as a v1 image in",
        " * out[0 .. cap-1]: its length, or 0 if it does not fit. */",
        "static inline size_t jet_vector_valid_as(uint32_t version, uint8_t *out, size_t cap)",
        "{",
        "    const jet_vector_t *v = jet_vector_named(\"valid\");",
        "    jet_table_info_t info;",
        "    jet_edges_t e;",
        "    size_t n = 0u;",
        "    if (v == NULL) {",
        "        return 0u;",
        "    }",
        "    info = v->info;",
        "    info.version = version;",
        "    e.edge = v->edges;",
        "    e.count = v->edge_count;",
        "    return jet_table_encode(&info, e, out, cap, &n) == JET_TABLE_OK ? n : 0u;",
        "}",
        "",
    ]
    out.append("#endif /* JET_TABLE_VECTORS_H */")
    return "\n".join(out) + "\n"


def _limits_file(vec: Vector) -> str:
    return "limits_auth.json" if vec.require_auth else "limits.json"


def render_index(vectors: list[Vector]) -> str:
    lines = [f"# jetshape table-image test vectors; {_BANNER}.",
             "# Authenticated (v2) vectors are checked with the key of key.toml. Columns (tab-separated):",
             "# name\texpected_status\tversion_floor\tlimits\tfile\tdescription"]
    for vec in vectors:
        lines.append(f"{vec.name}\t{vec.status}\t{vec.floor}\t{_limits_file(vec)}\t{vec.name}.bin\t{vec.description}")
    return "\n".join(lines) + "\n"


def _write_if_changed(path: Path, data: bytes) -> None:
    # Leave unchanged files alone so build systems do not rebuild for nothing.
    if path.exists() and path.read_bytes() == data:
        return
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


def write_vectors(outdir: str | Path) -> list[Vector]:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    vectors = build_vectors()
    for vec in vectors:
        _write_if_changed(outdir / f"{vec.name}.bin", vec.data)
    _write_if_changed(outdir / "index.txt", render_index(vectors).encode())
    for name, limits in (("limits.json", LIMITS), ("limits_auth.json", LIMITS_AUTH)):
        _write_if_changed(outdir / name, (json.dumps(limits.to_dict(), indent=2) + "\n").encode())
    key_file = outdir / "key.toml"
    if not key_file.exists() or T.load_key(key_file) != KEY:
        T.write_key(key_file, KEY)
    _write_if_changed(outdir / "jet_table_vectors.h", render_c_header(vectors, build_stricter()).encode())
    return vectors


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: python -m jetshape_testing.vectors OUTDIR", file=sys.stderr)
        return 2
    vectors = write_vectors(argv[0])
    print(f"wrote {len(vectors)} table-image vectors to {argv[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

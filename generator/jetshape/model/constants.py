"""The numbers the generator and the C runtime must agree on, defined once.

The table image format (docs/table-format.md): magic, versions, lengths,
header offsets, the on-board store's default capacities; the scheduler's
tick bound; the table statuses, their order and their meaning.

``firmware/jet_constants.h`` is rendered from this module by
templates/jet_constants.h.j2 (``python -m jetshape.emit.jet_constants
firmware/jet_constants.h``, codegen.render_constants_h) and committed, so
a firmware build needs no Python; ``generator/tests/test_constants.py`` fails
when the committed header is not what this module renders.
"""
from __future__ import annotations

# Longest schedule (its last edge's tick) the scheduler accepts: 2^30 - 1.
# The scheduler reads an elapsed time below 2^31 as "now or later" and one of
# 2^31 or more as "before the start", so a call reaching the last edge up to
# 2^31 - 1 - MAX_TICK >= 2^30 ticks late still ends the maneuver
# (docs/c-api.md, "Time, wrap-around and missed ticks").
MAX_TICK = 2**30 - 1
LATE_SLACK = 2**31 - 1 - MAX_TICK  # ticks a call may reach the last edge late

MAGIC = 0x4A455453  # "JETS" in ASCII
FORMAT_V1 = 1  # unauthenticated: header, records, CRC
FORMAT_V2 = 2  # authenticated: header, records, HMAC-SHA-256, CRC
FORMAT_MINOR = 0  # newest minor this reader accepts, for each major
HEADER_LEN = 48
RECORD_LEN = 8
MAC_LEN = 32  # HMAC-SHA-256
CRC_LEN = 4
MIN_IMAGE_LEN = HEADER_LEN + CRC_LEN  # 52: a v1 image with no record
# HMAC keys: at least the hash's output (RFC 2104 section 3), at most its block.
KEY_MIN_BYTES = 32
KEY_MAX_BYTES = 64

# Header fields: (name, offset, size in bytes), big-endian. Offset 44 is
# `reserved` (must be 0) in v1 and `key_id` in v2.
HEADER_FIELDS = (
    ("magic", 0, 4),
    ("format_major", 4, 2),
    ("format_minor", 6, 2),
    ("header_len", 8, 2),
    ("flags", 10, 2),
    ("image_len", 12, 4),
    ("spacecraft_id", 16, 4),
    ("table_id", 20, 4),
    ("version", 24, 4),
    ("thruster_config_id", 28, 4),
    ("tick_rate_hz", 32, 4),
    ("duration_ticks", 36, 4),
    ("edge_count", 40, 4),
    ("reserved", 44, 4),
)
OFFSET = {name: off for name, off, _ in HEADER_FIELDS}
OFFSET["key_id"] = OFFSET["reserved"]

# Default capacities of the on-board store (C: JET_TABLE_MAX_EDGES, ...,
# which a firmware may override with -D; the Python mirror uses these).
CAP_MAX_EDGES = 256
CAP_MAX_MASKS = 32
CAP_MAX_JETS = 32
# The most opposing pairs two disjoint sides of 32 jets can form (16 x 16),
# so every two-sided thruster configuration fits.
CAP_MAX_PAIRS = (CAP_MAX_JETS // 2) ** 2

# Table statuses in C enum order (JET_TABLE_<name> = index), each with the
# rule that returns it (docs/table-format.md, "Validation") and its meaning.
STATUSES: tuple[tuple[str, str, str], ...] = (
    ("OK", "", "the image is valid"),
    ("E_NULL", "", "a pointer argument was NULL (C only)"),
    ("E_LIMITS", "0", "the on-board limits themselves are invalid"),
    ("E_TOO_SHORT", "1", "fewer bytes than a header and a CRC (52)"),
    ("E_MAGIC", "2", "magic is not 'JETS' (0x4A455453)"),
    ("E_FORMAT_VERSION", "3", "unsupported format version (major must be 1 or 2, minor 0)"),
    ("E_HEADER_LENGTH", "4", "header length field is not 48"),
    ("E_IMAGE_LENGTH", "5", "image length field differs from the number of bytes received"),
    ("E_EDGE_COUNT", "6", "edge count does not match the image length"),
    ("E_CRC", "7", "CRC-32 of the image does not match its trailer"),
    ("E_RESERVED", "8", "flags (or, in v1, the reserved field) not zero"),
    ("E_UNAUTHENTICATED", "9a", "an unauthenticated (v1) image where the limits require authentication"),
    ("E_KEY_UNKNOWN", "9b", "no key with the image's key id on board"),
    ("E_MAC", "9c", "the HMAC-SHA-256 of the image does not match its MAC"),
    ("E_SPACECRAFT", "10", "built for another spacecraft"),
    ("E_TABLE_ID", "11", "built for another table"),
    ("E_THRUSTER_CONFIG", "12", "built for another thruster configuration"),
    ("E_TICK_RATE", "13", "built for another tick rate"),
    ("E_VERSION_REPLAY", "14", "table version not newer than the version floor"),
    ("E_NO_EDGES", "15", "the table has no edge"),
    ("E_TOO_MANY_EDGES", "16", "more edges than the on-board maximum"),
    ("E_DURATION", "17", "duration longer than the on-board maximum"),
    ("E_TICK_ORDER", "18a", "edge ticks not strictly increasing"),
    ("E_JET_INDEX", "18b", "a mask names a jet outside the thruster configuration"),
    ("E_OPPOSING_JETS", "18c", "a mask opens both jets of a forbidden pair"),
    ("E_MASK", "18d", "a mask not in the allowed set"),
    ("E_MIN_ON", "18e", "a pulse shorter than the minimum on-time"),
    ("E_MIN_OFF", "18f", "a gap between two pulses of one jet shorter than the minimum off-time"),
    ("E_JETS_ON_AT_END", "19", "the last edge leaves a jet open"),
    ("E_DURATION_MISMATCH", "20", "the last edge's tick differs from the duration field"),
    # the store and the encoder, never the validator
    ("E_NOT_STAGED", "", "no validated table staged (activate)"),
    ("E_BUSY", "", "the scheduler is RUNNING"),
    ("E_CORRUPT", "", "a stored table no longer matches its CRC"),
    ("E_NO_PREVIOUS", "", "revert with no previous table"),
    ("E_SCHEDULER", "", "the scheduler refused the edges"),
    ("E_BUFFER", "", "output buffer too small"),
    ("E_PERSIST", "", "the version floor could not be read or written"),
    # appended after the others so that no status number changes
    ("E_NO_ACTIVE", "", "no active table (start, scrub, check_active)"),
)
STATUS_NAMES = tuple(name for name, _, _ in STATUSES)
# What validate() can return: every status up to the last rule's.
VALIDATION_STATUSES = STATUS_NAMES[: STATUS_NAMES.index("E_DURATION_MISMATCH") + 1]
STORE_STATUSES = STATUS_NAMES[len(VALIDATION_STATUSES):]
STATUS_DESCRIPTIONS = {name: meaning for name, _, meaning in STATUSES}

# Re-solver statuses in C enum order (JET_RESOLVE_<name> = index) with their
# meaning (docs/resolve.md, "Statuses"); numbers are an interface, so new
# ones are appended.
RESOLVE_STATUSES: tuple[tuple[str, str], ...] = (
    ("OK", "converged; times ordered and positive"),
    ("E_NULL", "a pointer argument was NULL"),
    ("E_NOT_FINITE", "an input (scale) is NaN or infinite"),
    ("E_ENVELOPE", "an input is outside the spec's [onboard] envelope"),
    ("E_ITERATIONS", "iteration cap of a sub-step reached"),
    ("E_NO_DESCENT", "line search found no step lowering the residual"),
    ("E_SINGULAR", "Jacobian singular (LU pivot too small)"),
    ("E_ORDERING", "switch times out of order / not positive, or active set changed"),
    ("E_DIVERGED", "residual or iterate not finite during the solve"),
    ("E_QUANTIZE", "ticks break a valve rule (min on/off, two switches in a tick, range)"),
    ("E_TABLE", "the encoded image failed jet_table_validate (see table_status)"),
    ("E_SIZE", "a size argument of the solver core is 0 or above its bound"),
)
RESOLVE_STATUS_NAMES = tuple(name for name, _ in RESOLVE_STATUSES)


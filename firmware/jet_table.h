/*
 * jet_table.h - table images: on-board validation, staging and activation.
 *
 * A table image (format v1, docs/table-format.md) is the uplinked, CRC-
 * protected encoding of a schedule. This module
 *
 *   - validates an image against the on-board limits, applying the rules of
 *     docs/table-format.md in their documented order and stopping at the
 *     first one broken, whose status it returns (jet_table_validate);
 *   - keeps tables in a caller-provided store (no dynamic memory): one
 *     ACTIVE table (the one the scheduler plays), one STAGED table waiting
 *     for activation and the PREVIOUS table kept for revert; the staged
 *     table is decoded into a slot the scheduler does not use (a double
 *     buffer), with a third slot holding the previous table;
 *   - activates the staged table only while the scheduler is not RUNNING
 *     (or, explicitly, aborting the maneuver first), after re-checking its
 *     CRC over the decoded copy and that its version is newer than every
 *     version activated before (jet_table_activate, _activate_abort);
 *   - reverts to the previous table (jet_table_revert).
 *
 * No failing call changes the active table or what the scheduler plays.
 *
 * The ground-side mirror of the validator is generator/jetshape/table.py
 * (validate()); both are held to the shared vectors of jetshape.testing.vectors.
 *
 * All functions are reentrant for distinct stores; a store must not be used
 * from two contexts at once (e.g. stage from a task while the tick ISR only
 * calls jet_scheduler_tick is fine: this module never runs in the ISR).
 */
#ifndef JET_TABLE_H
#define JET_TABLE_H

#include <stddef.h>
#include <stdint.h>
#include "jet_edge.h"
#include "jet_scheduler.h"

/* ---- format v1 constants (docs/table-format.md) ------------------------- */
#define JET_TABLE_MAGIC 0x4A455453u /* "JETS" */
#define JET_TABLE_FORMAT_MAJOR 1u
#define JET_TABLE_FORMAT_MINOR 0u /* newest minor accepted: 1.0 .. 1.MINOR */
#define JET_TABLE_HEADER_LEN 48u
#define JET_TABLE_RECORD_LEN 8u
#define JET_TABLE_CRC_LEN 4u
#define JET_TABLE_MIN_IMAGE_LEN (JET_TABLE_HEADER_LEN + JET_TABLE_CRC_LEN)

/* ---- capacities (override with -D; the Python mirror uses the defaults) -- */
#ifndef JET_TABLE_MAX_EDGES
#define JET_TABLE_MAX_EDGES 256u /* edges one stored table can hold */
#endif
#ifndef JET_TABLE_MAX_MASKS
#define JET_TABLE_MAX_MASKS 32u /* entries of jet_table_limits_t.allowed_mask */
#endif
#ifndef JET_TABLE_MAX_PAIRS
#define JET_TABLE_MAX_PAIRS 16u /* entries of jet_table_limits_t.forbidden_pair */
#endif
#define JET_TABLE_MAX_JETS 32u           /* bits of a jet mask */
#define JET_TABLE_MAX_DURATION 0x7FFFFFFFu /* = JET_SCHED_MAX_TICK */
/* Bytes of the largest image a store accepts. */
#define JET_TABLE_IMAGE_MAX (JET_TABLE_MIN_IMAGE_LEN + JET_TABLE_RECORD_LEN * JET_TABLE_MAX_EDGES)
#define JET_TABLE_SLOTS 3u   /* active, previous, staged */
#define JET_TABLE_NO_SLOT 0xFFu

/*
 * Statuses. JET_TABLE_OK .. JET_TABLE_E_DURATION_MISMATCH are the validator's,
 * in the order of the rules that return them; the rest come from the store
 * and the encoder. jet_table_status_name() gives the name without the
 * "JET_TABLE_" prefix ("OK", "E_CRC", ...), the same as Python's validate().
 */
typedef enum {
    JET_TABLE_OK = 0,
    JET_TABLE_E_NULL,            /* a pointer argument was NULL */
    JET_TABLE_E_LIMITS,          /* rule 0: the limits themselves are invalid */
    JET_TABLE_E_TOO_SHORT,       /* rule 1: fewer than 52 bytes */
    JET_TABLE_E_MAGIC,           /* rule 2 */
    JET_TABLE_E_FORMAT_VERSION,  /* rule 3: major != 1 or minor > JET_TABLE_FORMAT_MINOR */
    JET_TABLE_E_HEADER_LENGTH,   /* rule 4: header length field != 48 */
    JET_TABLE_E_IMAGE_LENGTH,    /* rule 5: image length field != bytes given */
    JET_TABLE_E_EDGE_COUNT,      /* rule 6: edge count inconsistent with the length */
    JET_TABLE_E_CRC,             /* rule 7 */
    JET_TABLE_E_RESERVED,        /* rule 8: flags or reserved field not zero */
    JET_TABLE_E_SPACECRAFT,      /* rule 9 */
    JET_TABLE_E_TABLE_ID,        /* rule 10 */
    JET_TABLE_E_THRUSTER_CONFIG, /* rule 11 */
    JET_TABLE_E_TICK_RATE,       /* rule 12 */
    JET_TABLE_E_VERSION_REPLAY,  /* rule 13: version not above the version floor */
    JET_TABLE_E_NO_EDGES,        /* rule 14 */
    JET_TABLE_E_TOO_MANY_EDGES,  /* rule 15: edge count > limits.max_edges */
    JET_TABLE_E_DURATION,        /* rule 16: duration > limits.max_duration_ticks */
    JET_TABLE_E_TICK_ORDER,      /* rule 17a: ticks not strictly increasing */
    JET_TABLE_E_JET_INDEX,       /* rule 17b: mask bit >= jet_count */
    JET_TABLE_E_OPPOSING_JETS,   /* rule 17c: both jets of a forbidden pair open */
    JET_TABLE_E_MASK,            /* rule 17d: non-zero mask not in the allowed set */
    JET_TABLE_E_MIN_ON,          /* rule 17e: pulse shorter than min_on_ticks */
    JET_TABLE_E_MIN_OFF,         /* rule 17f: gap shorter than min_off_ticks */
    JET_TABLE_E_JETS_ON_AT_END,  /* rule 18: last edge's mask not 0 */
    JET_TABLE_E_DURATION_MISMATCH, /* rule 19: last edge's tick != duration */
    /* store and encoder */
    JET_TABLE_E_NOT_STAGED,      /* activate with no validated table staged */
    JET_TABLE_E_BUSY,            /* the scheduler is RUNNING */
    JET_TABLE_E_CORRUPT,         /* a stored table no longer matches its CRC */
    JET_TABLE_E_NO_PREVIOUS,     /* revert with no previous table */
    JET_TABLE_E_SCHEDULER,       /* the scheduler refused the edges */
    JET_TABLE_E_BUFFER,          /* encode: output buffer too small */
    JET_TABLE_STATUS_COUNT       /* not a status: the number of statuses */
} jet_table_status_t;

/* Two jets that must never be open together (e.g. opposing thrusters). */
typedef struct {
    uint8_t a;
    uint8_t b;
} jet_table_pair_t;

/* What this spacecraft accepts. Mirrors jetshape.table.OnboardLimits. */
typedef struct {
    uint32_t spacecraft_id;
    uint32_t table_id;           /* the table this store holds */
    uint32_t thruster_config_id; /* the thruster configuration on board */
    uint32_t tick_rate_hz;       /* the scheduler's tick rate */
    uint32_t max_edges;          /* 1 .. JET_TABLE_MAX_EDGES */
    uint32_t jet_count;          /* 1 .. 32: jets 0 .. jet_count-1 exist */
    uint32_t allowed_mask[JET_TABLE_MAX_MASKS]; /* allowed non-zero masks (0 always is) */
    uint32_t allowed_mask_count;
    jet_table_pair_t forbidden_pair[JET_TABLE_MAX_PAIRS];
    uint32_t forbidden_pair_count;
    uint32_t min_on_ticks;       /* shortest pulse of one jet */
    uint32_t min_off_ticks;      /* shortest gap between two pulses of one jet */
    uint32_t max_duration_ticks; /* at most JET_TABLE_MAX_DURATION */
} jet_table_limits_t;

/* Every header field of an image, plus its CRC trailer. */
typedef struct {
    uint32_t magic;
    uint16_t format_major;
    uint16_t format_minor;
    uint16_t header_len;
    uint16_t flags;
    uint32_t image_len;
    uint32_t spacecraft_id;
    uint32_t table_id;
    uint32_t version;
    uint32_t thruster_config_id;
    uint32_t tick_rate_hz;
    uint32_t duration_ticks;
    uint32_t edge_count;
    uint32_t reserved;
    uint32_t crc;
} jet_table_header_t;

/* What the encoder needs beyond the edges. */
typedef struct {
    uint32_t spacecraft_id;
    uint32_t table_id;
    uint32_t version;
    uint32_t thruster_config_id;
    uint32_t tick_rate_hz;
    uint32_t duration_ticks; /* normally the last edge's tick */
} jet_table_info_t;

typedef enum {
    JET_TABLE_SLOT_FREE = 0,
    JET_TABLE_SLOT_STAGED,
    JET_TABLE_SLOT_ACTIVE,
    JET_TABLE_SLOT_PREVIOUS
} jet_table_slot_role_t;

/* One decoded table. Caller-allocated as part of the store; treat as opaque. */
typedef struct {
    jet_table_header_t header;
    jet_edge_t edge[JET_TABLE_MAX_EDGES];
    jet_table_slot_role_t role;
} jet_table_slot_t;

/*
 * The store: caller-allocated (static storage on board), set up with
 * jet_table_store_init(). Treat as opaque; read it through the accessors.
 */
typedef struct {
    jet_table_limits_t limits;
    jet_table_slot_t slot[JET_TABLE_SLOTS];
    uint32_t version_floor; /* newest version ever activated here; 0 if none */
    uint8_t active;         /* slot index or JET_TABLE_NO_SLOT */
    uint8_t previous;
    uint8_t staged;
} jet_table_store_t;

/* "OK", "E_CRC", ...; "E_UNKNOWN" for a value outside the enum. */
const char *jet_table_status_name(jet_table_status_t status);

/* Rule 0 alone: JET_TABLE_OK when the limits are usable, else E_LIMITS. */
jet_table_status_t jet_table_check_limits(const jet_table_limits_t *limits);

/*
 * Apply every rule (docs/table-format.md, "Validation") to the `len` bytes
 * at `image`. The image must be newer than `version_floor`. Reads nothing
 * outside image[0 .. len-1] whatever the header says. image == NULL or
 * limits == NULL gives E_NULL.
 */
jet_table_status_t jet_table_validate(const uint8_t *image, size_t len,
                                      const jet_table_limits_t *limits,
                                      uint32_t version_floor);

/*
 * Format rules 1-8 only (no limits needed); fills *header when they hold.
 * For telemetry and ground tools; staging always applies every rule.
 */
jet_table_status_t jet_table_read_header(const uint8_t *image, size_t len,
                                         jet_table_header_t *header);

/*
 * Encode a table: header from `info` (format 1.0, flags and reserved 0),
 * the edges, the CRC. Writes *out_len bytes (52 + 8 * edges.count) to `out`,
 * or returns E_BUFFER if `cap` is too small. Checks no rule: validate the
 * result before trusting it. Byte-identical to jetshape.table.encode().
 */
jet_table_status_t jet_table_encode(const jet_table_info_t *info, jet_edges_t edges,
                                    uint8_t *out, size_t cap, size_t *out_len);

/* Empty store (no table) for these limits; E_LIMITS if they are invalid. */
jet_table_status_t jet_table_store_init(jet_table_store_t *store,
                                        const jet_table_limits_t *limits);

/*
 * Validate an image (version floor: the store's) and, when valid, decode it
 * into the staging slot, replacing any table staged before. A failing call
 * changes nothing. The decoded copy is checked against the image's CRC
 * (E_CORRUPT if the image changed while being read; then nothing is staged).
 */
jet_table_status_t jet_table_stage(jet_table_store_t *store, const uint8_t *image, size_t len);

/* Drop the staged table, if any. */
void jet_table_discard_staged(jet_table_store_t *store);

/*
 * Make the staged table active, in this order of checks:
 *   E_NULL, E_NOT_STAGED, E_BUSY (scheduler RUNNING), E_CORRUPT (staged copy
 *   fails its CRC re-check; it is dropped), E_VERSION_REPLAY (not newer than
 *   the floor; dropped), E_SCHEDULER (jet_scheduler_load refused it; the
 *   active table is reloaded, the staged one kept).
 * On success the scheduler is loaded (IDLE) with the new table, the old
 * active table becomes the previous one and the version floor rises.
 */
jet_table_status_t jet_table_activate(jet_table_store_t *store, jet_scheduler_t *sched);

/*
 * As jet_table_activate, but a RUNNING maneuver is aborted (jets closed)
 * instead of refused, after every other check has passed: a failing call
 * leaves the running maneuver alone.
 */
jet_table_status_t jet_table_activate_abort(jet_table_store_t *store, jet_scheduler_t *sched);

/*
 * Swap the active and previous tables (scheduler not RUNNING): E_NULL,
 * E_NO_PREVIOUS, E_BUSY, E_CORRUPT (previous copy fails its CRC re-check; it
 * is dropped), E_SCHEDULER. The version floor does not go down: a table
 * re-uplinked after a revert must still be newer than any ever activated.
 */
jet_table_status_t jet_table_revert(jet_table_store_t *store, jet_scheduler_t *sched);

/* Re-check the active table's CRC (for periodic scrubbing): OK or E_CORRUPT
 * (or E_NOT_STAGED when none is active). Changes nothing. */
jet_table_status_t jet_table_check_active(const jet_table_store_t *store);

/* Accessors. Version 0 / count 0 / NULL when the slot is empty. */
jet_edges_t jet_table_active_edges(const jet_table_store_t *store);
const jet_table_header_t *jet_table_active_header(const jet_table_store_t *store);
uint32_t jet_table_active_version(const jet_table_store_t *store);
uint32_t jet_table_previous_version(const jet_table_store_t *store);
uint32_t jet_table_staged_version(const jet_table_store_t *store);
uint32_t jet_table_version_floor(const jet_table_store_t *store);

#endif /* JET_TABLE_H */

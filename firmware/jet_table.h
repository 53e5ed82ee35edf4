/*
 * jet_table.h - table images: on-board validation, staging and activation.
 *
 * A table image (docs/table-format.md) is the uplinked, CRC-protected
 * encoding of a schedule: format v1, or v2 authenticated with an
 * HMAC-SHA-256. This module
 *
 *   - validates an image against the on-board limits, applying the rules of
 *     docs/table-format.md in their documented order and stopping at the
 *     first one broken, whose status it returns (jet_table_validate,
 *     jet_table_validate_auth);
 *   - keeps tables in a caller-provided store (no dynamic memory): one
 *     ACTIVE table (the one the scheduler plays), one STAGED table waiting
 *     for activation and the PREVIOUS table kept for revert, in three slots;
 *   - activates the staged table only while the scheduler is not RUNNING
 *     (or, explicitly, aborting the maneuver first), after re-checking its
 *     CRC over the decoded copy and that its version is newer than every
 *     version activated before (jet_table_activate, _activate_abort);
 *   - starts a maneuver only on an active table that still matches its CRC
 *     and passes the limits in force (jet_table_start), and aborts one whose
 *     table has been corrupted (jet_table_scrub);
 *   - reverts to the previous table (jet_table_revert).
 *
 * No failing call changes the active table or what the scheduler plays,
 * except that a failed check of a stored table stops it from being played.
 *
 * Re-validation. A stored table is checked again, against the limits in
 * force, at every activation, start, scrub, revert and recovery: its CRC
 * (E_CORRUPT), then rules 0, 9a, 10-13 and 15-20 (their statuses). The MAC
 * is not recomputed (it was checked at staging and the CRC covers it).
 *
 * Only a validated table is played. The store loads the scheduler with a
 * grant (jet_scheduler.h, "Grants"): jet_scheduler_start() refuses such a
 * schedule, so a maneuver starts only through jet_table_start(), right after
 * it has re-validated the table. Every failed check of the active table (at
 * start or scrub) and every recovery revokes the grant: a RUNNING maneuver
 * stops at its next tick with all jets closed, and what the scheduler held
 * can never be started again. Firmware that ignores a status cannot fire a
 * refused table.
 *
 * Persistence. The store may live in memory that survives a reset (retained
 * RAM, FRAM, MRAM): then jet_table_store_recover() after the reset finds the
 * tables as they were, and a reset at any point of stage / activate / revert
 * leaves the old or the new table active, never neither. Activation and
 * revert commit with one aligned 32-bit write (the store's commit word, which
 * names the active and previous slots and carries a check code); every
 * other write before it touches only memory that the committed state does
 * not use. The version floor (anti-replay) can be kept in non-volatile
 * memory through the caller's hooks: read at init and recovery, written
 * (and durable) before a new version becomes active.
 *
 * Compile-time switches (define with -D):
 *   JET_TABLE_MAX_EDGES, JET_TABLE_MAX_MASKS, JET_TABLE_MAX_PAIRS
 *       capacities (defaults in jet_constants.h; the Python mirror uses them)
 *   JET_TABLE_FAULT_INJECTION
 *       tests only: the module calls void jet_table_fault_point(void), which
 *       the test defines, after each write to the store, so a test can cut
 *       the power (longjmp) at every one (host_tests/test_store_faults.c)
 *
 * The ground-side mirror of the validator is generator/jetshape/table.py
 * (validate()); both are held to the shared vectors of testing/jetshape_testing/vectors.py.
 *
 * All functions are reentrant for distinct stores; a store must not be used
 * from two contexts at once (e.g. stage from a task while the tick ISR only
 * calls jet_scheduler_tick is fine: this module never runs in the ISR).
 */
#ifndef JET_TABLE_H
#define JET_TABLE_H

#include <stddef.h>
#include <stdint.h>
#include "jet_auth.h"
#include "jet_constants.h"
#include "jet_edge.h"
#include "jet_scheduler.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- format constants: jet_constants.h (generated) ------------------------ */
#define JET_TABLE_MIN_IMAGE_LEN (JET_TABLE_HEADER_LEN + JET_TABLE_CRC_LEN) /* v1, no record */

/* ---- capacities (override with -D; the Python mirror uses the defaults) -- */
#ifndef JET_TABLE_MAX_EDGES
#define JET_TABLE_MAX_EDGES JET_TABLE_DEFAULT_MAX_EDGES /* edges one stored table can hold */
#endif
#ifndef JET_TABLE_MAX_MASKS
#define JET_TABLE_MAX_MASKS JET_TABLE_DEFAULT_MAX_MASKS /* entries of jet_table_limits_t.allowed_mask */
#endif
#ifndef JET_TABLE_MAX_PAIRS
#define JET_TABLE_MAX_PAIRS JET_TABLE_DEFAULT_MAX_PAIRS /* entries of jet_table_limits_t.forbidden_pair */
#endif
#define JET_TABLE_MAX_DURATION JET_MAX_TICK /* = JET_SCHED_MAX_TICK */
/* Bytes of the image of a table of n_edges edges: v1 (jet_table_encode), and
 * authenticated v2 (jet_table_sign). Constant expressions, for buffer sizes. */
#define JET_TABLE_IMAGE_SIZE(n_edges) \
    (JET_TABLE_MIN_IMAGE_LEN + JET_TABLE_RECORD_LEN * (n_edges))
#define JET_TABLE_AUTH_IMAGE_SIZE(n_edges) (JET_TABLE_IMAGE_SIZE(n_edges) + JET_TABLE_MAC_LEN)
/* Bytes of the largest image a store accepts (authenticated). */
#define JET_TABLE_IMAGE_MAX JET_TABLE_AUTH_IMAGE_SIZE(JET_TABLE_MAX_EDGES)
#define JET_TABLE_SLOTS 3u   /* active, previous, staged */
#define JET_TABLE_NO_SLOT 0xFFu

/*
 * Statuses, from jet_constants.h: JET_TABLE_OK .. JET_TABLE_E_DURATION_MISMATCH
 * are the validator's, in the order of the rules that return them; the rest
 * come from the store and the encoder. jet_table_status_name() gives the name
 * without the "JET_TABLE_" prefix ("OK", "E_CRC", ...), as Python's validate().
 */
#define JET_TABLE_ENUM_ENTRY_(name) JET_TABLE_##name,
typedef enum {
    JET_TABLE_STATUS_LIST(JET_TABLE_ENUM_ENTRY_)
    JET_TABLE_STATUS_COUNT /* not a status: the number of statuses */
} jet_table_status_t;
#undef JET_TABLE_ENUM_ENTRY_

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
    uint32_t require_authentication; /* 1: only authenticated (v2) images; 0: v1 too */
} jet_table_limits_t;

/* Every header field of an image, plus its MAC (v2) and CRC trailer. */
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
    uint32_t reserved; /* v1: offset 44 (0 in a valid image) */
    uint32_t key_id;   /* v2: offset 44 */
    uint8_t mac[JET_TABLE_MAC_LEN]; /* v2; zero in v1 */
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

/*
 * The version floor in non-volatile memory: read returns 0 and sets *floor,
 * write returns 0 once `floor` is durable. Non-zero means it failed.
 */
typedef int (*jet_table_floor_read_fn)(void *ctx, uint32_t *floor);
typedef int (*jet_table_floor_write_fn)(void *ctx, uint32_t floor);

/* What a store calls out to; every member may be NULL (floor hooks both or neither). */
typedef struct {
    jet_auth_t auth;                       /* MAC of authenticated images */
    jet_table_floor_read_fn floor_read;    /* NULL: the floor lives in the store only */
    jet_table_floor_write_fn floor_write;
    void *floor_ctx;
} jet_table_hooks_t;

/* One decoded table. Caller-allocated as part of the store; treat as opaque. */
typedef struct {
    jet_table_header_t header;
    jet_edge_t edge[JET_TABLE_MAX_EDGES];
} jet_table_slot_t;

/*
 * The commit word: active slot (bits 0-7), previous slot (bits 8-15), and
 * the complement of those 16 bits (bits 16-31) as a check code. A word that
 * fails the check (memory corruption) names no table.
 */
#define JET_TABLE_COMMIT(active, previous)                                        \
    (((uint32_t)(active) & 0xFFu) | (((uint32_t)(previous) & 0xFFu) << 8) |       \
     ((~(((uint32_t)(active) & 0xFFu) | (((uint32_t)(previous) & 0xFFu) << 8)) & 0xFFFFu) << 16))
#define JET_TABLE_COMMIT_ACTIVE(c) ((uint8_t)((c) & 0xFFu))
#define JET_TABLE_COMMIT_PREVIOUS(c) ((uint8_t)(((c) >> 8) & 0xFFu))

/*
 * The store: caller-allocated (static storage on board; retained memory to
 * survive resets), set up with jet_table_store_init() or, after a reset,
 * jet_table_store_recover(). Treat as opaque; read it through the accessors.
 */
typedef struct {
    jet_table_limits_t limits;
    jet_table_hooks_t hooks;
    jet_table_slot_t slot[JET_TABLE_SLOTS];
    uint32_t version_floor; /* newest version ever activated here; 0 if none */
    uint32_t commit;        /* JET_TABLE_COMMIT(active, previous): the one word that commits */
    uint32_t grant;         /* the scheduler's grant word (jet_scheduler.h, "Grants") */
    uint8_t staged;         /* slot index or JET_TABLE_NO_SLOT */
} jet_table_store_t;

/* "OK", "E_CRC", ...; "E_UNKNOWN" for a value outside the enum. */
const char *jet_table_status_name(jet_table_status_t status);

/* Rule 0 alone: JET_TABLE_OK when the limits are usable, else E_LIMITS. */
jet_table_status_t jet_table_check_limits(const jet_table_limits_t *limits);

/*
 * Apply every rule (docs/table-format.md, "Validation") to the `len` bytes
 * at `image`. The image must be newer than `version_floor`. Reads nothing
 * outside image[0 .. len-1] whatever the header says. image == NULL or
 * limits == NULL gives E_NULL. `auth` (may be NULL: no key on board) computes
 * the MAC of authenticated images; jet_table_validate() is this with NULL.
 */
jet_table_status_t jet_table_validate_auth(const uint8_t *image, size_t len,
                                           const jet_table_limits_t *limits,
                                           uint32_t version_floor, const jet_auth_t *auth);
jet_table_status_t jet_table_validate(const uint8_t *image, size_t len,
                                      const jet_table_limits_t *limits,
                                      uint32_t version_floor);

/*
 * Format rules 1-8 only (no limits, no key needed); fills *header when they
 * hold (the MAC of a v2 image is copied, not checked). For telemetry and
 * ground tools; staging always applies every rule.
 */
jet_table_status_t jet_table_read_header(const uint8_t *image, size_t len,
                                         jet_table_header_t *header);

/*
 * Encode a table: header from `info` (format 1.0, flags and reserved 0),
 * the edges, the CRC. Writes *out_len = JET_TABLE_IMAGE_SIZE(edges.count)
 * bytes (52 + 8 * edges.count) to `out`,
 * or returns E_BUFFER if `cap` is too small. Checks no rule: validate the
 * result before trusting it. Byte-identical to jetshape.table.encode().
 */
jet_table_status_t jet_table_encode(const jet_table_info_t *info, jet_edges_t edges,
                                    uint8_t *out, size_t cap, size_t *out_len);

/*
 * Turn the v1 image image[0 .. len-1] (it must pass the format rules) into
 * a v2 image authenticated with key `key_id`, in place: format 2.0, the key
 * id at offset 44, the MAC from auth->mac after the records, a new CRC.
 * *out_len = len + 32 (cap must allow it: else E_BUFFER). E_KEY_UNKNOWN or
 * E_MAC when the hook refuses or fails; on any failure the buffer's content
 * is unspecified and *out_len is 0. Byte-identical to jetshape.table.encode()
 * with a key.
 */
jet_table_status_t jet_table_sign(const jet_auth_t *auth, uint32_t key_id, uint8_t *image,
                                  size_t len, size_t cap, size_t *out_len);

/* Empty store (no table), floor 0, no hooks; E_LIMITS if the limits are invalid. */
jet_table_status_t jet_table_store_init(jet_table_store_t *store,
                                        const jet_table_limits_t *limits);

/*
 * Empty store with hooks (NULL: none). With floor hooks the floor is read
 * now; if the read fails the floor is set to 0xFFFFFFFF, so nothing can be
 * staged (fail closed), and E_PERSIST is returned. E_NULL if only one of
 * the two floor hooks is given.
 */
jet_table_status_t jet_table_store_init_hooks(jet_table_store_t *store,
                                              const jet_table_limits_t *limits,
                                              const jet_table_hooks_t *hooks);

/*
 * After a reset, for a store in retained memory: keep the committed active
 * and previous tables, drop any staged one, take the limits and hooks
 * anew (function pointers from before a reset are not trusted), re-read the
 * floor (as _init_hooks; the floor never ends below a kept table's version).
 * A commit word that fails its check, or a kept table that fails its CRC, is
 * dropped (E_CORRUPT; the rest is kept); so is a kept table that breaks the
 * new limits (the status of the rule it breaks, e.g. E_UNAUTHENTICATED for a
 * v1 table where authentication is now required). The first such status is
 * returned. Revokes the scheduler's grant. Running it again gives the same
 * tables, also after a reset during the first run.
 */
jet_table_status_t jet_table_store_recover(jet_table_store_t *store,
                                           const jet_table_limits_t *limits,
                                           const jet_table_hooks_t *hooks);

/*
 * Validate an image (version floor and hooks: the store's) and, when valid,
 * decode it into the staging slot, replacing any table staged before. A
 * failing validation changes nothing. The decoded copy is checked against
 * the image's CRC (E_CORRUPT if the image changed while being read; then
 * nothing is staged).
 */
jet_table_status_t jet_table_stage(jet_table_store_t *store, const uint8_t *image, size_t len);

/* Drop the staged table, if any. */
void jet_table_discard_staged(jet_table_store_t *store);

/*
 * Make the staged table active, in this order of checks:
 *   E_NULL, E_NOT_STAGED, E_BUSY (scheduler RUNNING), E_CORRUPT or a rule's
 *   status (the staged copy fails its re-check; it is dropped), E_VERSION_REPLAY (not newer than
 *   the floor; dropped), E_PERSIST (the floor write hook failed; nothing
 *   changed), E_SCHEDULER (jet_scheduler_load refused it; the active table is
 *   reloaded, the staged one kept, the floor stays raised).
 * The new floor is written through the hook before anything else changes.
 * On success the scheduler is loaded (IDLE, granted: start it with
 * jet_table_start) with the new table, the old active table becomes the
 * previous one and the version floor rises.
 */
jet_table_status_t jet_table_activate(jet_table_store_t *store, jet_scheduler_t *sched);

/*
 * As jet_table_activate, but a RUNNING maneuver is aborted (jets closed)
 * instead of refused, after every other check has passed: a failing call
 * leaves the running maneuver alone.
 */
jet_table_status_t jet_table_activate_abort(jet_table_store_t *store, jet_scheduler_t *sched);

/*
 * Start a maneuver on the active table at absolute tick `now`: E_NULL;
 * E_BUSY if the scheduler is RUNNING (which, as jet_scheduler_start, aborts
 * it); E_NO_ACTIVE if no table is active; E_CORRUPT if the active copy no
 * longer matches its CRC, or the status of the rule it breaks under the
 * limits in force; E_SCHEDULER if the scheduler refuses it. On any of the
 * last three the grant is revoked and the scheduler unloaded (jets closed,
 * nothing left to start). Loads the scheduler with the active table first,
 * so it plays exactly what was checked.
 */
jet_table_status_t jet_table_start(jet_table_store_t *store, jet_scheduler_t *sched, uint32_t now);

/*
 * Periodic scrubbing: re-check the active table (CRC and limits). OK;
 * E_NO_ACTIVE when none is active; E_CORRUPT when it no longer matches, or
 * the rule it breaks. On anything but OK (and E_NULL) the grant is revoked
 * and the scheduler unloaded: a RUNNING maneuver is aborted (all jets
 * closed) and cannot be restarted. Changes no table in the store.
 */
jet_table_status_t jet_table_scrub(jet_table_store_t *store, jet_scheduler_t *sched);

/*
 * Swap the active and previous tables (scheduler not RUNNING): E_NULL,
 * E_NO_PREVIOUS, E_BUSY, E_CORRUPT or a rule's status (the previous copy
 * fails its re-check; it is dropped), E_SCHEDULER. The version floor does not go down: a table
 * re-uplinked after a revert must still be newer than any ever activated.
 */
jet_table_status_t jet_table_revert(jet_table_store_t *store, jet_scheduler_t *sched);

/* Re-check the active table (CRC and limits): OK, E_CORRUPT or a rule's status
 * (E_NO_ACTIVE when none is active). Changes nothing; jet_table_scrub()
 * also revokes and stops a maneuver. */
jet_table_status_t jet_table_check_active(const jet_table_store_t *store);

/* Accessors. Version 0 / count 0 / NULL when the slot is empty. */
jet_edges_t jet_table_active_edges(const jet_table_store_t *store);
const jet_table_header_t *jet_table_active_header(const jet_table_store_t *store);
uint32_t jet_table_active_version(const jet_table_store_t *store);
uint32_t jet_table_previous_version(const jet_table_store_t *store);
uint32_t jet_table_staged_version(const jet_table_store_t *store);
uint32_t jet_table_version_floor(const jet_table_store_t *store);

#ifdef __cplusplus
}
#endif

#endif /* JET_TABLE_H */

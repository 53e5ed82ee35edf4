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
 * (E_CORRUPT), then rules 0, 9a, 10-13 and 15-20 (their statuses: E_LIMITS,
 * E_UNAUTHENTICATED, E_SPACECRAFT, E_TABLE_ID, E_THRUSTER_CONFIG, E_TICK_RATE,
 * E_NO_EDGES, E_TOO_MANY_EDGES, E_DURATION, E_TICK_ORDER, E_JET_INDEX,
 * E_OPPOSING_JETS, E_MASK, E_MIN_ON, E_MIN_OFF, E_JETS_ON_AT_END,
 * E_DURATION_MISMATCH; the blocks below call them "re-validation rule's
 * statuses"). The MAC is not recomputed (it was checked at staging and the
 * CRC covers it).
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
 * The ground-side mirror of the validator is generator/jetshape/image/table.py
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

/* What this spacecraft accepts. Mirrors jetshape.image.table.OnboardLimits. */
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

/**
 * @brief The name of a table status without its "JET_TABLE_" prefix, as Python's validate() gives it.
 *
 * @param[in] status  Any value; one outside the enum is allowed.
 * @return "OK", "E_CRC", ...; "E_UNKNOWN" for a value outside the enum. A static string.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(1), no state; reentrant and ISR-safe.
 */
const char *jet_table_status_name(jet_table_status_t status);

/**
 * @brief Rule 0 alone: are the on-board limits usable?
 *
 * @param[in] limits  The limits; NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK        the limits are usable.
 * @retval JET_TABLE_E_NULL    limits is NULL.
 * @retval JET_TABLE_E_LIMITS  a count or bound outside its range, a mask naming a jet beyond
 *                             jet_count, or a pair of one jet or of a jet beyond jet_count.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     Reentrant (reads only *limits); O(allowed_mask_count + forbidden_pair_count).
 */
jet_table_status_t jet_table_check_limits(const jet_table_limits_t *limits);

/**
 * @brief Apply every rule (docs/table-format.md, "Validation") to an image, MAC through `auth`.
 *
 * The image must be newer than `version_floor`. Reads nothing outside
 * image[0 .. len-1] whatever the header says; stops at the first rule broken.
 * jet_table_validate() is this with auth NULL.
 *
 * @param[in] image          The image bytes; NULL gives JET_TABLE_E_NULL.
 * @param[in] len            Bytes at image.
 * @param[in] limits         What this spacecraft accepts; NULL gives JET_TABLE_E_NULL.
 * @param[in] version_floor  The image's version must exceed it (rule 14).
 * @param[in] auth           The MAC hook of authenticated images; NULL (or a NULL auth->mac) allowed:
 *                           no key on board, a v2 image stops at JET_TABLE_E_KEY_UNKNOWN.
 * @retval JET_TABLE_OK                the image passes every rule.
 * @retval JET_TABLE_E_NULL            image or limits is NULL.
 * @retval JET_TABLE_E_LIMITS          the limits themselves are invalid (rule 0).
 * @retval JET_TABLE_E_TOO_SHORT       or any later rule's status up to JET_TABLE_E_DURATION_MISMATCH:
 *                                     the first of rules 1-20 the image breaks (their order is the
 *                                     enum's; JET_TABLE_E_MAC when the hook fails or the MAC differs).
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     Reentrant if auth->mac is; O(len) (CRC, one pass over the records, the MAC). Not for the
 *     tick ISR.
 */
jet_table_status_t jet_table_validate_auth(const uint8_t *image, size_t len,
                                           const jet_table_limits_t *limits,
                                           uint32_t version_floor, const jet_auth_t *auth);

/**
 * @brief Apply every rule to an image with no key on board: jet_table_validate_auth with auth NULL.
 *
 * @param[in] image          The image bytes; NULL gives JET_TABLE_E_NULL.
 * @param[in] len            Bytes at image.
 * @param[in] limits         What this spacecraft accepts; NULL gives JET_TABLE_E_NULL.
 * @param[in] version_floor  The image's version must exceed it (rule 14).
 * @retval JET_TABLE_OK           the image passes every rule.
 * @retval JET_TABLE_E_NULL       image or limits is NULL.
 * @retval JET_TABLE_E_LIMITS     the limits themselves are invalid (rule 0).
 * @retval JET_TABLE_E_KEY_UNKNOWN  an authenticated (v2) image that passes rules 1-8.
 * @retval JET_TABLE_E_TOO_SHORT  or another rule's status up to JET_TABLE_E_DURATION_MISMATCH
 *                                (never JET_TABLE_E_MAC): the first rule the image breaks.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     Reentrant; O(len). Not for the tick ISR.
 */
jet_table_status_t jet_table_validate(const uint8_t *image, size_t len,
                                      const jet_table_limits_t *limits,
                                      uint32_t version_floor);

/**
 * @brief Format rules 1-8 only (no limits, no key needed), and the header they describe.
 *
 * Fills *header when they hold (the MAC of a v2 image is copied, not
 * checked). For telemetry and ground tools; staging always applies every rule.
 *
 * @param[in]  image   The image bytes; NULL gives JET_TABLE_E_NULL.
 * @param[in]  len     Bytes at image.
 * @param[out] header  Every header field, the MAC (v2) and the CRC; written only on JET_TABLE_OK.
 *                     NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK      rules 1-8 hold; *header filled.
 * @retval JET_TABLE_E_NULL  image or header is NULL.
 * @retval JET_TABLE_E_TOO_SHORT, JET_TABLE_E_MAGIC, JET_TABLE_E_FORMAT_VERSION, JET_TABLE_E_HEADER_LENGTH,
 *         JET_TABLE_E_IMAGE_LENGTH, JET_TABLE_E_EDGE_COUNT, JET_TABLE_E_CRC, JET_TABLE_E_RESERVED
 *         the first format rule (1-8) broken.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     Reentrant; O(len) (the CRC). Not for the tick ISR.
 */
jet_table_status_t jet_table_read_header(const uint8_t *image, size_t len,
                                         jet_table_header_t *header);

/**
 * @brief Encode a table as a v1 image: header from `info` (format 1.0, flags and reserved 0), edges, CRC.
 *
 * Writes *out_len = JET_TABLE_IMAGE_SIZE(edges.count) bytes (52 + 8 *
 * edges.count) to `out`. Checks no rule: validate the result before
 * trusting it. Byte-identical to jetshape.image.table.encode().
 *
 * @param[in]  info     Header fields (ids, version, tick rate in Hz, duration in ticks); NULL gives E_NULL.
 * @param[in]  edges    The schedule; edges.edge NULL only with count 0.
 * @param[out] out      The image buffer, cap bytes; NULL gives JET_TABLE_E_NULL.
 * @param[in]  cap      Bytes at out.
 * @param[out] out_len  Bytes written; set only on JET_TABLE_OK. NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK        *out_len bytes of image at out.
 * @retval JET_TABLE_E_NULL    info, out or out_len is NULL, or edges.edge NULL with a count above 0.
 * @retval JET_TABLE_E_BUFFER  cap is smaller than the image (or the image would exceed 2^32 - 1
 *                             bytes); nothing written.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     Reentrant; O(edges.count). Not for the tick ISR.
 */
jet_table_status_t jet_table_encode(const jet_table_info_t *info, jet_edges_t edges,
                                    uint8_t *out, size_t cap, size_t *out_len);

/**
 * @brief Authenticate a v1 image in place: format 2.0, key id at offset 44, MAC after the records, new CRC.
 *
 * The MAC comes from auth->mac with key `key_id`. *out_len = len + 32.
 * Byte-identical to jetshape.image.table.encode() with a key.
 *
 * @param[in]     auth     The MAC hook; NULL, or a NULL auth->mac, gives JET_TABLE_E_NULL.
 * @param[in]     key_id   The key to sign with (recorded at offset 44).
 * @param[in,out] image    A v1 image of len bytes in a buffer of cap bytes; NULL gives E_NULL.
 * @param[in]     len      Bytes of the v1 image.
 * @param[in]     cap      Bytes of the buffer at image: at least len + 32.
 * @param[out]    out_len  Bytes of the signed image; 0 on every failure after the NULL checks.
 *                         NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK            image holds the v2 image of *out_len bytes.
 * @retval JET_TABLE_E_NULL        auth, auth->mac, image or out_len is NULL.
 * @retval JET_TABLE_E_TOO_SHORT, JET_TABLE_E_MAGIC, JET_TABLE_E_HEADER_LENGTH, JET_TABLE_E_IMAGE_LENGTH,
 *         JET_TABLE_E_EDGE_COUNT, JET_TABLE_E_CRC, JET_TABLE_E_RESERVED
 *         the image breaks that format rule; the buffer is unchanged.
 * @retval JET_TABLE_E_FORMAT_VERSION  an unsupported format, or the image is already v2.
 * @retval JET_TABLE_E_BUFFER      cap is below len + 32; the buffer is unchanged.
 * @retval JET_TABLE_E_KEY_UNKNOWN the hook has no key `key_id`; the buffer's content is unspecified.
 * @retval JET_TABLE_E_MAC         the hook failed; the buffer's content is unspecified.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     Reentrant if auth->mac is; O(len). Not for the tick ISR.
 */
jet_table_status_t jet_table_sign(const jet_auth_t *auth, uint32_t key_id, uint8_t *image,
                                  size_t len, size_t cap, size_t *out_len);

/**
 * @brief Set up an empty store (no table), floor 0, no hooks: jet_table_store_init_hooks with hooks NULL.
 *
 * @param[out] store   The store (caller-allocated); NULL gives JET_TABLE_E_NULL.
 * @param[in]  limits  What this spacecraft accepts, copied; NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK        the store is empty and usable.
 * @retval JET_TABLE_E_NULL    store or limits is NULL; nothing written.
 * @retval JET_TABLE_E_LIMITS  the limits are invalid (rule 0); nothing written.
 * @par Assumptions
 *     At cold boot only: it forgets every table of a store in retained memory (after a reset,
 *     jet_table_store_recover).
 * @par ISR and reentrancy
 *     Not reentrant for one store; O(1) but not for an ISR. Revokes every grant of the store.
 */
jet_table_status_t jet_table_store_init(jet_table_store_t *store,
                                        const jet_table_limits_t *limits);

/**
 * @brief Set up an empty store with hooks.
 *
 * With floor hooks the floor is read now; if the read fails the floor is
 * set to 0xFFFFFFFF, so nothing can be staged (fail closed).
 *
 * @param[out] store   The store (caller-allocated); NULL gives JET_TABLE_E_NULL.
 * @param[in]  limits  What this spacecraft accepts, copied; NULL gives JET_TABLE_E_NULL.
 * @param[in]  hooks   MAC and floor hooks, copied; NULL allowed (none). Floor hooks both or neither.
 * @retval JET_TABLE_OK         the store is empty and usable; floor from the hook (or 0).
 * @retval JET_TABLE_E_NULL     store or limits is NULL, or only one of the two floor hooks is given;
 *                              nothing written.
 * @retval JET_TABLE_E_LIMITS   the limits are invalid (rule 0); nothing written.
 * @retval JET_TABLE_E_PERSIST  the floor read hook failed: the store is set up, floor 0xFFFFFFFF.
 * @par Assumptions
 *     At cold boot only (after a reset, jet_table_store_recover).
 * @par ISR and reentrancy
 *     Not reentrant for one store; calls floor_read (may block on NVM): never from an ISR.
 */
jet_table_status_t jet_table_store_init_hooks(jet_table_store_t *store,
                                              const jet_table_limits_t *limits,
                                              const jet_table_hooks_t *hooks);

/**
 * @brief After a reset, for a store in retained memory: keep the committed tables the limits accept.
 *
 * Keeps the committed active and previous tables, drops any staged one,
 * takes the limits and hooks anew (function pointers from before a reset
 * are not trusted), re-reads the floor (as _init_hooks; the floor never ends
 * below a kept table's version). A commit word that fails its check, or a
 * kept table that fails its CRC, is dropped; so is a kept table that breaks
 * the new limits. The first such status is returned, the rest is still
 * done. Revokes the scheduler's grant. Running it again gives the same
 * tables, also after a reset during the first run.
 *
 * @param[in,out] store   The store as the reset left it; NULL gives JET_TABLE_E_NULL.
 * @param[in]     limits  The limits in force now, copied; NULL gives JET_TABLE_E_NULL.
 * @param[in]     hooks   MAC and floor hooks, copied; NULL allowed. Floor hooks both or neither.
 * @retval JET_TABLE_OK        every committed table kept.
 * @retval JET_TABLE_E_NULL    store or limits is NULL, or only one floor hook; nothing changed.
 * @retval JET_TABLE_E_LIMITS  the new limits are invalid (rule 0); nothing changed.
 * @retval JET_TABLE_E_CORRUPT the commit word failed its check (no table kept) or a kept table
 *                             failed its CRC (that one dropped).
 * @retval JET_TABLE_E_UNAUTHENTICATED  or another re-validation rule's status (see "Re-validation"
 *                             above): a kept table breaks the new limits and is dropped.
 * @retval JET_TABLE_E_PERSIST the floor read hook failed: floor 0xFFFFFFFF, nothing can be staged.
 * @par Assumptions
 *     store was set up by jet_table_store_init* before the reset and lies in retained memory.
 * @par ISR and reentrancy
 *     Not reentrant for one store; O(JET_TABLE_MAX_EDGES) per kept table and calls floor_read:
 *     never from an ISR.
 */
jet_table_status_t jet_table_store_recover(jet_table_store_t *store,
                                           const jet_table_limits_t *limits,
                                           const jet_table_hooks_t *hooks);

/**
 * @brief Validate an image and, when valid, decode it into the staging slot.
 *
 * Version floor, limits and MAC hook are the store's. Replaces any table
 * staged before. A failing validation changes nothing. The decoded copy is
 * checked against the image's CRC (E_CORRUPT if the image changed while
 * being read; then nothing is staged).
 *
 * @param[in,out] store  The store; NULL gives JET_TABLE_E_NULL.
 * @param[in]     image  The image bytes (read only during the call); NULL gives JET_TABLE_E_NULL.
 * @param[in]     len    Bytes at image.
 * @retval JET_TABLE_OK          staged (jet_table_staged_version gives its version).
 * @retval JET_TABLE_E_NULL      store or image is NULL.
 * @retval JET_TABLE_E_LIMITS    or any rule's status up to JET_TABLE_E_DURATION_MISMATCH, as
 *                               jet_table_validate_auth gives it; nothing changed.
 * @retval JET_TABLE_E_CORRUPT   the decoded copy does not match the CRC validated, or the store's
 *                               bookkeeping is damaged; nothing staged.
 * @par Assumptions
 *     store set up (jet_table_store_init* or _recover).
 * @par ISR and reentrancy
 *     Not reentrant for one store; O(len) plus the MAC hook: from a task, never an ISR. It does
 *     not touch the scheduler, so the tick ISR may run meanwhile.
 */
jet_table_status_t jet_table_stage(jet_table_store_t *store, const uint8_t *image, size_t len);

/**
 * @brief Drop the staged table, if any.
 *
 * @param[in,out] store  The store; NULL allowed (no effect).
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     O(1); not reentrant for one store.
 */
void jet_table_discard_staged(jet_table_store_t *store);

/**
 * @brief Make the staged table active and load the scheduler with it (granted, IDLE).
 *
 * Checks in this order; the new floor is written through the hook before
 * anything else changes. On success start it with jet_table_start; the old
 * active table becomes the previous one and the version floor rises.
 *
 * @param[in,out] store  The store; NULL gives JET_TABLE_E_NULL.
 * @param[in,out] sched  The scheduler the store drives; NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK              active, scheduler loaded (IDLE).
 * @retval JET_TABLE_E_NULL          store or sched is NULL.
 * @retval JET_TABLE_E_NOT_STAGED    no validated table staged.
 * @retval JET_TABLE_E_BUSY          the scheduler is RUNNING; nothing changed (see _activate_abort).
 * @retval JET_TABLE_E_CORRUPT       the staged copy no longer matches its CRC; it is dropped.
 * @retval JET_TABLE_E_LIMITS        or another re-validation rule's status ("Re-validation" above):
 *                                   the staged copy breaks it; it is dropped.
 * @retval JET_TABLE_E_VERSION_REPLAY  not newer than the floor; dropped.
 * @retval JET_TABLE_E_PERSIST       the floor write hook failed; nothing changed.
 * @retval JET_TABLE_E_SCHEDULER     jet_scheduler_load refused it: the active table is reloaded,
 *                                   the staged one kept, the floor stays raised.
 * @par Assumptions
 *     store set up; a table staged by jet_table_stage.
 * @par ISR and reentrancy
 *     From a task, never an ISR: O(edges) re-check and the floor write hook (NVM). Not reentrant
 *     for one store or one scheduler; it writes *sched with plain (non-atomic) stores.
 */
jet_table_status_t jet_table_activate(jet_table_store_t *store, jet_scheduler_t *sched);

/**
 * @brief As jet_table_activate, but a RUNNING maneuver is aborted (jets closed) instead of refused.
 *
 * The abort comes after every other check has passed: a failing call leaves
 * the running maneuver alone (except E_SCHEDULER, after the abort).
 *
 * @param[in,out] store  The store; NULL gives JET_TABLE_E_NULL.
 * @param[in,out] sched  The scheduler the store drives; NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK              active, scheduler loaded (IDLE).
 * @retval JET_TABLE_E_NULL          store or sched is NULL.
 * @retval JET_TABLE_E_NOT_STAGED    no validated table staged.
 * @retval JET_TABLE_E_CORRUPT       the staged copy no longer matches its CRC; it is dropped.
 * @retval JET_TABLE_E_LIMITS        or another re-validation rule's status: the staged copy breaks
 *                                   it; it is dropped.
 * @retval JET_TABLE_E_VERSION_REPLAY  not newer than the floor; dropped.
 * @retval JET_TABLE_E_PERSIST       the floor write hook failed; nothing changed.
 * @retval JET_TABLE_E_SCHEDULER     jet_scheduler_load refused it (as jet_table_activate).
 * @par Assumptions
 *     store set up; a table staged.
 * @par ISR and reentrancy
 *     As jet_table_activate.
 */
jet_table_status_t jet_table_activate_abort(jet_table_store_t *store, jet_scheduler_t *sched);

/**
 * @brief Start a maneuver on the active table at absolute tick `now`, after re-validating it.
 *
 * Loads the scheduler with the active table first, so it plays exactly what
 * was checked. On E_NO_ACTIVE, a failed re-check or E_SCHEDULER the grant is
 * revoked and the scheduler unloaded (jets closed, nothing left to start).
 *
 * @param[in,out] store  The store; NULL gives JET_TABLE_E_NULL.
 * @param[in,out] sched  The scheduler the store drives; NULL gives JET_TABLE_E_NULL.
 * @param[in]     now    Absolute tick the maneuver starts at (the scheduler's counter).
 * @retval JET_TABLE_OK           RUNNING from `now`.
 * @retval JET_TABLE_E_NULL       store or sched is NULL.
 * @retval JET_TABLE_E_BUSY       the scheduler is RUNNING: refused and, as jet_scheduler_start,
 *                                the maneuver is aborted.
 * @retval JET_TABLE_E_NO_ACTIVE  no table is active.
 * @retval JET_TABLE_E_CORRUPT    the active copy no longer matches its CRC.
 * @retval JET_TABLE_E_LIMITS     or another re-validation rule's status: the active table breaks
 *                                the limits in force.
 * @retval JET_TABLE_E_SCHEDULER  the scheduler refused to load or start it.
 * @par Assumptions
 *     store set up with an active table (jet_table_activate, _revert or _recover).
 * @par ISR and reentrancy
 *     From a task, never an ISR: O(edges) re-check. Not reentrant for one store or one scheduler;
 *     it writes *sched with plain (non-atomic) stores.
 */
jet_table_status_t jet_table_start(jet_table_store_t *store, jet_scheduler_t *sched, uint32_t now);

/**
 * @brief Periodic scrubbing: re-check the active table (CRC and limits); stop it if it fails.
 *
 * On anything but OK (and E_NULL) the grant is revoked and the scheduler
 * unloaded: a RUNNING maneuver is aborted (all jets closed) and cannot be
 * restarted. Changes no table in the store.
 *
 * @param[in,out] store  The store; NULL gives JET_TABLE_E_NULL (nothing done).
 * @param[in,out] sched  The scheduler the store drives; NULL allowed (only the grant is revoked).
 * @retval JET_TABLE_OK           the active table passes.
 * @retval JET_TABLE_E_NULL       store is NULL.
 * @retval JET_TABLE_E_NO_ACTIVE  no table is active.
 * @retval JET_TABLE_E_CORRUPT    the active copy no longer matches its CRC.
 * @retval JET_TABLE_E_LIMITS     or another re-validation rule's status: it breaks the limits.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     In a periodic task, not the tick ISR: O(edges). Not reentrant for one store; on failure it
 *     writes *sched with plain (non-atomic) stores.
 */
jet_table_status_t jet_table_scrub(jet_table_store_t *store, jet_scheduler_t *sched);

/**
 * @brief Swap the active and previous tables (scheduler not RUNNING).
 *
 * The version floor does not go down: a table re-uplinked after a revert
 * must still be newer than any ever activated.
 *
 * @param[in,out] store  The store; NULL gives JET_TABLE_E_NULL.
 * @param[in,out] sched  The scheduler the store drives; NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK            the previous table is active, the scheduler loaded with it (IDLE).
 * @retval JET_TABLE_E_NULL        store or sched is NULL.
 * @retval JET_TABLE_E_NO_PREVIOUS no previous table.
 * @retval JET_TABLE_E_BUSY        the scheduler is RUNNING; nothing changed.
 * @retval JET_TABLE_E_CORRUPT     the previous copy no longer matches its CRC; it is dropped.
 * @retval JET_TABLE_E_LIMITS      or another re-validation rule's status: the previous copy breaks
 *                                 the limits; it is dropped.
 * @retval JET_TABLE_E_SCHEDULER   the scheduler refused it; the active table is reloaded.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     As jet_table_activate (no hook call).
 */
jet_table_status_t jet_table_revert(jet_table_store_t *store, jet_scheduler_t *sched);

/**
 * @brief Re-check the active table (CRC and limits); changes nothing.
 *
 * jet_table_scrub() also revokes and stops a maneuver.
 *
 * @param[in] store  The store; NULL gives JET_TABLE_E_NULL.
 * @retval JET_TABLE_OK           the active table passes.
 * @retval JET_TABLE_E_NULL       store is NULL.
 * @retval JET_TABLE_E_NO_ACTIVE  no table is active.
 * @retval JET_TABLE_E_CORRUPT    the active copy no longer matches its CRC.
 * @retval JET_TABLE_E_LIMITS     or another re-validation rule's status: it breaks the limits.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     Read-only, O(edges): reentrant, but not for the tick ISR.
 */
jet_table_status_t jet_table_check_active(const jet_table_store_t *store);

/**
 * @brief The edges of the active table (accessors: read-only, O(1), reentrant).
 *
 * @param[in] store  The store; NULL allowed (as no active table).
 * @return A view into the store; count 0 and edge NULL when no table is active or store is NULL.
 *     Do not load it into a scheduler yourself: jet_table_start does, after re-validating.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     O(1), read-only; reentrant.
 */
jet_edges_t jet_table_active_edges(const jet_table_store_t *store);
/**
 * @brief The header of the active table (every field, the MAC of v2, the CRC).
 *
 * @param[in] store  The store; NULL allowed.
 * @return The header inside the store; NULL when no table is active or store is NULL.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     O(1), read-only; reentrant.
 */
const jet_table_header_t *jet_table_active_header(const jet_table_store_t *store);
/**
 * @brief The version of the active table.
 *
 * @param[in] store  The store; NULL allowed.
 * @return Its version; 0 when none is active or store is NULL.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     O(1), read-only; reentrant.
 */
uint32_t jet_table_active_version(const jet_table_store_t *store);
/**
 * @brief The version of the previous table (the one jet_table_revert goes back to).
 *
 * @param[in] store  The store; NULL allowed.
 * @return Its version; 0 when there is none or store is NULL.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     O(1), read-only; reentrant.
 */
uint32_t jet_table_previous_version(const jet_table_store_t *store);
/**
 * @brief The version of the staged table.
 *
 * @param[in] store  The store; NULL allowed.
 * @return Its version; 0 when none is staged or store is NULL.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     O(1), read-only; reentrant.
 */
uint32_t jet_table_staged_version(const jet_table_store_t *store);
/**
 * @brief The version floor: a new table must be newer (anti-replay).
 *
 * @param[in] store  The store; NULL allowed.
 * @return The newest version ever activated here, or the floor hook's if higher; 0 if store is NULL.
 * @par Assumptions
 *     store set up.
 * @par ISR and reentrancy
 *     O(1), read-only; reentrant.
 */
uint32_t jet_table_version_floor(const jet_table_store_t *store);

#ifdef __cplusplus
}
#endif

#endif /* JET_TABLE_H */

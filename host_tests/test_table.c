/*
 * test_table.c - the table module (firmware/jet_table_image.c, jet_table_store.c, jet_crc32.c)
 * against the shared vectors written by `PYTHONPATH=testing python -m jetshape_testing.vectors`
 * (jet_table_vectors.h, generated into the build tree).
 *
 * Every vector is checked twice: by jet_table_validate() alone and through
 * a store with a table already active, where a rejected image must leave
 * the active table, the previous table and the scheduler exactly as they
 * were. The vectors' byte arrays are exactly as long as the images, so an
 * out-of-bounds read (edge count 0xFFFFFFFF...) is caught by AddressSanitizer
 * in the sanitizer build.
 */
#include <stdio.h>
#include <string.h>

#include "unity.h"
#include "jet_crc32.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "jet_table_vectors.h"

static jet_table_store_t store;
static jet_scheduler_t sched;
static uint8_t buf[JET_TABLE_IMAGE_MAX + 16u];

/* Compare statuses; a failure names both, e.g. "expected E_CRC, got OK: valid". */
static char status_text[160];

static const char *status_msg(jet_table_status_t expected, jet_table_status_t actual,
                              const char *what)
{
    (void)snprintf(status_text, sizeof status_text, "expected %s, got %s: %s",
                   jet_table_status_name(expected), jet_table_status_name(actual), what);
    return status_text;
}

#define ASSERT_STATUS_MSG(expected, actual, what)                                  \
    do {                                                                           \
        const jet_table_status_t exp_st_ = (expected);                             \
        const jet_table_status_t act_st_ = (actual);                               \
        TEST_ASSERT_EQUAL_INT_MESSAGE((int)exp_st_, (int)act_st_,                  \
                                      status_msg(exp_st_, act_st_, what));         \
    } while (0)
#define ASSERT_STATUS(expected, actual) ASSERT_STATUS_MSG(expected, actual, #actual)
#define ASSERT_SAME_PTR(expected, actual, what) \
    TEST_ASSERT_TRUE_MESSAGE((const void *)(expected) == (const void *)(actual), what)
#define ASSERT_SAME_STRING(expected, actual, what) \
    TEST_ASSERT_TRUE_MESSAGE(strcmp((expected), (actual)) == 0, what)

/* What validation without a key gives. */
static jet_table_status_t keyless_status(const jet_vector_t *v)
{
    return v->needs_key ? JET_TABLE_E_KEY_UNKNOWN : v->status;
}

/* A slot of the store, for simulating RAM upsets. */
static jet_table_slot_t *active_slot(void)
{
    return &store.slot[JET_TABLE_COMMIT_ACTIVE(store.commit)];
}

static jet_table_slot_t *previous_slot(void)
{
    return &store.slot[JET_TABLE_COMMIT_PREVIOUS(store.commit)];
}

static const jet_vector_t *vector(const char *name)
{
    const jet_vector_t *v = jet_vector_named(name);
    TEST_ASSERT_NOT_NULL_MESSAGE(v, name);
    return v;
}

/* A deep copy of what must not change when an operation fails. */
typedef struct {
    uint32_t active_version;
    uint32_t previous_version;
    uint32_t floor;
    jet_edges_t active_edges;
    jet_edge_t edge[JET_TABLE_MAX_EDGES];
    jet_table_header_t header;
    jet_scheduler_t sched;
} snapshot_t;

static snapshot_t snap;

static void take_snapshot(void)
{
    const jet_table_header_t *h = jet_table_active_header(&store);
    memset(&snap, 0, sizeof snap);
    snap.active_version = jet_table_active_version(&store);
    snap.previous_version = jet_table_previous_version(&store);
    snap.floor = jet_table_version_floor(&store);
    snap.active_edges = jet_table_active_edges(&store);
    if (snap.active_edges.count > 0u) {
        memcpy(snap.edge, snap.active_edges.edge, snap.active_edges.count * sizeof(jet_edge_t));
    }
    if (h != NULL) {
        snap.header = *h;
    }
    snap.sched = sched;
}

static void assert_unchanged(const char *msg)
{
    jet_edges_t e = jet_table_active_edges(&store);
    const jet_table_header_t *h = jet_table_active_header(&store);

    TEST_ASSERT_EQUAL_UINT32_MESSAGE(snap.active_version, jet_table_active_version(&store), msg);
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(snap.previous_version, jet_table_previous_version(&store), msg);
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(snap.floor, jet_table_version_floor(&store), msg);
    ASSERT_SAME_PTR(snap.active_edges.edge, e.edge, msg);
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(snap.active_edges.count, e.count, msg);
    if (e.count > 0u) {
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(snap.edge, e.edge, e.count * sizeof(jet_edge_t), msg);
    }
    if (h != NULL) {
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(&snap.header, h, sizeof *h, msg);
    }
    TEST_ASSERT_EQUAL_MEMORY_MESSAGE(&snap.sched, &sched, sizeof sched, msg);
    ASSERT_STATUS_MSG(snap.active_version != 0u ? JET_TABLE_OK : JET_TABLE_E_NO_ACTIVE,
                      jet_table_check_active(&store), msg);
}

static void stage_ok(const char *name)
{
    const jet_vector_t *v = vector(name);
    ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_stage(&store, v->bytes, v->len), name);
}

/* Store with base_v4 active (and the scheduler loaded with it). */
static void activate_base(void)
{
    stage_ok("base_v4");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(JET_VECTOR_BASE_VERSION, jet_table_active_version(&store));
}

void setUp(void)
{
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init(&store, &jet_vector_limits));
}

void tearDown(void)
{
}

/* ---- CRC ---------------------------------------------------------------- */

static void test_crc32_check_value(void)
{
    const uint8_t check[9] = { '1', '2', '3', '4', '5', '6', '7', '8', '9' };
    const uint8_t zero = 0u;
    TEST_ASSERT_EQUAL_HEX32(JET_CRC32_CHECK, jet_crc32(check, sizeof check));
    TEST_ASSERT_EQUAL_HEX32(0xCBF43926u, jet_crc32(check, sizeof check));
    TEST_ASSERT_EQUAL_HEX32(0x00000000u, jet_crc32(check, 0u));
    TEST_ASSERT_EQUAL_HEX32(0xD202EF8Du, jet_crc32(&zero, 1u)); /* zlib.crc32(b"\0") */
}

static void test_crc32_incremental_equals_one_shot(void)
{
    const jet_vector_t *v = vector("valid");
    uint32_t split;
    for (split = 0u; split <= v->len; ++split) {
        uint32_t c = jet_crc32_init();
        c = jet_crc32_update(c, v->bytes, split);
        c = jet_crc32_update(c, v->bytes + split, v->len - split);
        TEST_ASSERT_EQUAL_HEX32(jet_crc32(v->bytes, v->len), jet_crc32_final(c));
    }
}

static void test_crc32_trailer_of_valid_image(void)
{
    const jet_vector_t *v = vector("valid");
    const uint8_t *t = v->bytes + v->len - 4u;
    uint32_t trailer = ((uint32_t)t[0] << 24) | ((uint32_t)t[1] << 16) | ((uint32_t)t[2] << 8) | t[3];
    TEST_ASSERT_EQUAL_HEX32(trailer, jet_crc32(v->bytes, v->len - 4u));
}

/* ---- status names ------------------------------------------------------ */

static void test_status_names_match_python(void)
{
    uint32_t i;
    TEST_ASSERT_EQUAL_UINT32(JET_VECTOR_STATUS_NAME_COUNT, (uint32_t)JET_TABLE_STATUS_COUNT);
    for (i = 0u; i < JET_VECTOR_STATUS_NAME_COUNT; ++i) {
        ASSERT_SAME_STRING(jet_vector_status_names[i], jet_table_status_name((jet_table_status_t)i),
                           jet_vector_status_names[i]);
    }
    ASSERT_SAME_STRING("E_UNKNOWN", jet_table_status_name(JET_TABLE_STATUS_COUNT), "out of range");
}

/* ---- the shared vectors ------------------------------------------------ */

static void test_vectors_validate_to_their_status(void)
{
    uint32_t i;
    for (i = 0u; i < JET_VECTOR_COUNT; ++i) {
        const jet_vector_t *v = &jet_vectors[i];
        jet_table_status_t st = jet_table_validate(v->bytes, v->len, jet_vector_limits_of(v), v->floor);
        ASSERT_SAME_STRING(v->status_name, jet_table_status_name(v->status), v->name);
        /* no key on board: an authenticated image goes no further than its key id */
        ASSERT_STATUS_MSG(keyless_status(v), st, v->name);
    }
}

static void test_vectors_cover_every_validator_status(void)
{
    /* every rule has a vector, except E_NULL and E_LIMITS (tested below) */
    int seen[JET_TABLE_STATUS_COUNT];
    uint32_t i;
    memset(seen, 0, sizeof seen);
    for (i = 0u; i < JET_VECTOR_COUNT; ++i) {
        seen[jet_vectors[i].status] = 1;
    }
    for (i = (uint32_t)JET_TABLE_E_TOO_SHORT; i <= (uint32_t)JET_TABLE_E_DURATION_MISMATCH; ++i) {
        TEST_ASSERT_TRUE_MESSAGE(seen[i], jet_table_status_name((jet_table_status_t)i));
    }
    TEST_ASSERT_TRUE(seen[JET_TABLE_OK]);
}

static void test_vectors_through_store_leave_active_unchanged(void)
{
    uint32_t i;
    for (i = 0u; i < JET_VECTOR_COUNT; ++i) {
        const jet_vector_t *v = &jet_vectors[i];
        jet_table_status_t st;
        setUp();
        ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init(&store, jet_vector_limits_of(v)));
        if (v->floor == JET_VECTOR_BASE_VERSION) {
            TEST_ASSERT_FALSE_MESSAGE(v->require_auth, v->name); /* base_v4 is unauthenticated */
            activate_base();
        } else {
            TEST_ASSERT_EQUAL_UINT32_MESSAGE(0u, v->floor, v->name);
        }
        take_snapshot();
        st = jet_table_stage(&store, v->bytes, v->len);
        ASSERT_STATUS_MSG(keyless_status(v), st, v->name);
        if (st != JET_TABLE_OK) {
            assert_unchanged(v->name);
            TEST_ASSERT_EQUAL_UINT32_MESSAGE(0u, jet_table_staged_version(&store), v->name);
            ASSERT_STATUS_MSG(JET_TABLE_E_NOT_STAGED, jet_table_activate(&store, &sched), v->name);
            assert_unchanged(v->name);
        } else {
            const jet_table_header_t *h;
            ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_activate(&store, &sched), v->name);
            h = jet_table_active_header(&store);
            TEST_ASSERT_NOT_NULL(h);
            TEST_ASSERT_EQUAL_UINT32_MESSAGE(h->version, jet_table_version_floor(&store), v->name);
            TEST_ASSERT_EQUAL_UINT32_MESSAGE(snap.active_version, jet_table_previous_version(&store),
                                             v->name);
        }
    }
}

static void test_c_encoder_matches_python_bytes(void)
{
    uint32_t i;
    uint32_t compared = 0u;
    for (i = 0u; i < JET_VECTOR_COUNT; ++i) {
        const jet_vector_t *v = &jet_vectors[i];
        jet_edges_t e;
        size_t n = 0u;
        if (!v->has_table || v->sign) { /* signed ones: test_auth.c */
            continue;
        }
        e.edge = v->edges;
        e.count = v->edge_count;
        memset(buf, 0xA5, sizeof buf);
        ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_encode(&v->info, e, buf, sizeof buf, &n), v->name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(v->len, (uint32_t)n, v->name);
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(v->bytes, buf, v->len, v->name);
        TEST_ASSERT_EQUAL_HEX8_MESSAGE(0xA5u, buf[n], v->name); /* nothing written past the end */
        ++compared;
    }
    TEST_ASSERT_TRUE(compared >= 20u);
}

static void test_read_header_of_valid_image(void)
{
    const jet_vector_t *v = vector("valid");
    jet_table_header_t h;
    ASSERT_STATUS(JET_TABLE_OK, jet_table_read_header(v->bytes, v->len, &h));
    TEST_ASSERT_EQUAL_HEX32(JET_TABLE_MAGIC, h.magic);
    TEST_ASSERT_EQUAL_UINT32(v->info.spacecraft_id, h.spacecraft_id);
    TEST_ASSERT_EQUAL_UINT32(v->info.table_id, h.table_id);
    TEST_ASSERT_EQUAL_UINT32(v->info.version, h.version);
    TEST_ASSERT_EQUAL_UINT32(v->info.thruster_config_id, h.thruster_config_id);
    TEST_ASSERT_EQUAL_UINT32(v->info.tick_rate_hz, h.tick_rate_hz);
    TEST_ASSERT_EQUAL_UINT32(v->info.duration_ticks, h.duration_ticks);
    TEST_ASSERT_EQUAL_UINT32(v->edge_count, h.edge_count);
    TEST_ASSERT_EQUAL_UINT32(v->len, h.image_len);
    ASSERT_STATUS(JET_TABLE_E_EDGE_COUNT,
                  jet_table_read_header(vector("edge_count_ffffffff")->bytes,
                                        vector("edge_count_ffffffff")->len, &h));
}

/* ---- robustness: every bit flip, every truncation ---------------------- */

static void test_every_single_bit_flip_is_rejected(void)
{
    const jet_vector_t *v = vector("valid");
    uint32_t byte;
    uint32_t flips = 0u;
    activate_base();
    take_snapshot();
    for (byte = 0u; byte < v->len; ++byte) {
        unsigned bit;
        for (bit = 0u; bit < 8u; ++bit) {
            jet_table_status_t st;
            memcpy(buf, v->bytes, v->len);
            buf[byte] = (uint8_t)(buf[byte] ^ (1u << bit));
            st = jet_table_validate(buf, v->len, &jet_vector_limits, JET_VECTOR_BASE_VERSION);
            TEST_ASSERT_TRUE_MESSAGE(st != JET_TABLE_OK, "a bit flip was accepted by validate");
            st = jet_table_stage(&store, buf, v->len);
            TEST_ASSERT_TRUE_MESSAGE(st != JET_TABLE_OK, "a bit flip was accepted by stage");
            ++flips;
        }
    }
    assert_unchanged("after every bit flip");
    TEST_ASSERT_EQUAL_UINT32(v->len * 8u, flips);
    /* the unflipped image is still accepted: the rejections were the flips' doing */
    stage_ok("valid");
}

static void test_every_truncation_is_rejected(void)
{
    const jet_vector_t *v = vector("valid");
    uint32_t n;
    activate_base();
    take_snapshot();
    for (n = 0u; n < v->len; ++n) {
        /* the bytes after n are zero here and the real ones in v->bytes */
        memset(buf, 0, sizeof buf);
        memcpy(buf, v->bytes, n);
        TEST_ASSERT_TRUE(jet_table_validate(buf, n, &jet_vector_limits, 0u) != JET_TABLE_OK);
        TEST_ASSERT_TRUE(jet_table_stage(&store, v->bytes, n) != JET_TABLE_OK);
    }
    assert_unchanged("after every truncation");
}

static void test_huge_edge_count_is_bounded_by_length(void)
{
    /* edge count 0xFFFFFFFF, image length and CRC consistent with 9 records */
    const jet_vector_t *v = vector("edge_count_ffffffff");
    const jet_vector_t *w = vector("edge_count_ffffffff_no_records");
    activate_base();
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_EDGE_COUNT, jet_table_stage(&store, v->bytes, v->len));
    ASSERT_STATUS(JET_TABLE_E_EDGE_COUNT, jet_table_stage(&store, w->bytes, w->len));
    TEST_ASSERT_EQUAL_UINT32(JET_TABLE_MIN_IMAGE_LEN, w->len);
    assert_unchanged("edge count 0xFFFFFFFF");
}

/* ---- limits ------------------------------------------------------------ */

static void test_invalid_limits_are_refused(void)
{
    const jet_vector_t *v = vector("valid");
    jet_table_limits_t bad;
    uint32_t k;
    for (k = 0u; k < 11u; ++k) {
        bad = jet_vector_limits;
        switch (k) {
        case 0u: bad.max_edges = 0u; break;
        case 1u: bad.max_edges = JET_TABLE_MAX_EDGES + 1u; break;
        case 2u: bad.jet_count = 0u; break;
        case 3u: bad.jet_count = 33u; break;
        case 4u: bad.allowed_mask[0] = 0x10u; break;
        case 5u: bad.forbidden_pair[0].b = 4u; break;
        case 6u: bad.forbidden_pair[0].b = bad.forbidden_pair[0].a; break;
        case 7u: bad.max_duration_ticks = 0x80000000u; break;
        case 8u: bad.tick_rate_hz = 0u; break;
        case 9u: bad.allowed_mask_count = JET_TABLE_MAX_MASKS + 1u; break;
        default: bad.forbidden_pair_count = JET_TABLE_MAX_PAIRS + 1u; break;
        }
        ASSERT_STATUS(JET_TABLE_E_LIMITS, jet_table_check_limits(&bad));
        ASSERT_STATUS(JET_TABLE_E_LIMITS, jet_table_validate(v->bytes, v->len, &bad, 0u));
        ASSERT_STATUS(JET_TABLE_E_LIMITS, jet_table_store_init(&store, &bad));
    }
    ASSERT_STATUS(JET_TABLE_OK, jet_table_check_limits(&jet_vector_limits));
}

static void test_null_arguments(void)
{
    const jet_vector_t *v = vector("valid");
    jet_table_header_t h;
    size_t n;
    jet_edges_t e;
    e.edge = v->edges;
    e.count = v->edge_count;
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_validate(NULL, 0u, &jet_vector_limits, 0u));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_validate(v->bytes, v->len, NULL, 0u));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_read_header(NULL, v->len, &h));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_store_init(NULL, &jet_vector_limits));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_stage(&store, NULL, 0u));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_activate(&store, NULL));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_activate(NULL, &sched));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_revert(&store, NULL));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_encode(NULL, e, buf, sizeof buf, &n));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_encode(&v->info, e, NULL, sizeof buf, &n));
    e.edge = NULL;
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_encode(&v->info, e, buf, sizeof buf, &n));
}

static void test_encode_refuses_a_small_buffer(void)
{
    const jet_vector_t *v = vector("valid");
    jet_edges_t e;
    size_t n = 0u;
    e.edge = v->edges;
    e.count = v->edge_count;
    memset(buf, 0x5A, sizeof buf);
    ASSERT_STATUS(JET_TABLE_E_BUFFER, jet_table_encode(&v->info, e, buf, v->len - 1u, &n));
    ASSERT_STATUS(JET_TABLE_E_BUFFER, jet_table_encode(&v->info, e, buf, 3u, &n));
    TEST_ASSERT_EQUAL_HEX8(0x5Au, buf[0]); /* nothing written */
    ASSERT_STATUS(JET_TABLE_OK, jet_table_encode(&v->info, e, buf, v->len, &n));
    TEST_ASSERT_EQUAL_UINT32(v->len, (uint32_t)n);
    TEST_ASSERT_EQUAL_MEMORY(v->bytes, buf, v->len);
}

/* ---- activation -------------------------------------------------------- */

static void test_activate_without_validation_is_refused(void)
{
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_NOT_STAGED, jet_table_activate(&store, &sched));
    ASSERT_STATUS(JET_TABLE_E_NOT_STAGED, jet_table_activate_abort(&store, &sched));
    assert_unchanged("empty store");
    activate_base();
    take_snapshot();
    /* a rejected image is not staged */
    ASSERT_STATUS(JET_TABLE_E_CRC, jet_table_stage(&store, vector("crc_flipped")->bytes,
                                                   vector("crc_flipped")->len));
    ASSERT_STATUS(JET_TABLE_E_NOT_STAGED, jet_table_activate(&store, &sched));
    /* the same table cannot be activated twice */
    ASSERT_STATUS(JET_TABLE_E_NOT_STAGED, jet_table_activate(&store, &sched));
    assert_unchanged("not staged");
}

static void test_activated_table_is_what_the_scheduler_plays(void)
{
    const jet_vector_t *v = vector("valid");
    uint32_t i;
    const uint32_t t0 = 0xFFFFFF00u; /* across the counter wrap */
    activate_base();
    stage_ok("valid");
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_staged_version(&store));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_previous_version(&store));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_version_floor(&store));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, t0));
    for (i = 0u; i + 1u < v->edge_count; ++i) {
        TEST_ASSERT_EQUAL_HEX32(v->edges[i].mask, jet_scheduler_tick(&sched, t0 + v->edges[i].tick));
    }
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, t0 + v->info.duration_ticks));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
}

static void test_activate_during_a_run_is_refused(void)
{
    uint32_t mask;
    activate_base();
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 1000u));
    mask = jet_scheduler_tick(&sched, 1000u);
    TEST_ASSERT_EQUAL_HEX32(0x5u, mask);
    stage_ok("valid");
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_BUSY, jet_table_activate(&store, &sched));
    assert_unchanged("activate while running");
    TEST_ASSERT_EQUAL_INT(JET_SCHED_RUNNING, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0x5u, jet_scheduler_tick(&sched, 1001u));
    ASSERT_STATUS(JET_TABLE_E_NO_PREVIOUS, jet_table_revert(&store, &sched));
    assert_unchanged("revert without previous while running");
    /* still staged: once the maneuver is done the activation goes through */
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_staged_version(&store));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 1000u + 420u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_active_version(&store));
}

static void test_abort_and_replace_during_a_run(void)
{
    activate_base();
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(0x5u, jet_scheduler_tick(&sched, 10u));
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate_abort(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(&sched));
    ASSERT_SAME_PTR(jet_table_active_edges(&store).edge, sched.edges.edge, "scheduler plays the active table");
}

static void test_abort_and_replace_with_corrupt_staged_keeps_running(void)
{
    activate_base();
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(0x5u, jet_scheduler_tick(&sched, 10u));
    store.slot[store.staged].edge[3].mask ^= 0x1u; /* a RAM upset in the staged copy */
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_activate_abort(&store, &sched));
    assert_unchanged("corrupt staged, abort-and-replace");
    TEST_ASSERT_EQUAL_INT(JET_SCHED_RUNNING, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store)); /* dropped */
}

static void test_activate_after_staged_copy_corrupted(void)
{
    uint32_t what;
    for (what = 0u; what < 4u; ++what) {
        jet_table_slot_t *sl;
        setUp();
        activate_base();
        stage_ok("valid");
        sl = &store.slot[store.staged];
        switch (what) {
        case 0u: sl->edge[0].tick ^= 0x80u; break;
        case 1u: sl->edge[8].mask ^= 0x2u; break;
        case 2u: sl->header.version += 1u; break;
        default: sl->header.duration_ticks ^= 1u; break;
        }
        take_snapshot();
        ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_activate(&store, &sched));
        assert_unchanged("corrupt staged");
        ASSERT_STATUS(JET_TABLE_E_NOT_STAGED, jet_table_activate(&store, &sched));
    }
}

static void test_version_replay_at_activation(void)
{
    activate_base();
    stage_ok("valid");
    store.version_floor = 5u; /* as if v5 had been activated meanwhile */
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_VERSION_REPLAY, jet_table_activate(&store, &sched));
    assert_unchanged("replay at activation");
}

static void test_restaging_replaces_the_staged_table(void)
{
    activate_base();
    stage_ok("valid_single_edge");
    stage_ok("valid_min_pulse");
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_staged_version(&store));
    /* a failing stage leaves the staged table alone */
    ASSERT_STATUS(JET_TABLE_E_MIN_ON, jet_table_stage(&store, vector("pulse_too_short")->bytes,
                                                      vector("pulse_too_short")->len));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_active_edges(&store).count); /* valid_min_pulse */
    jet_table_discard_staged(&store);
    ASSERT_STATUS(JET_TABLE_E_NOT_STAGED, jet_table_activate(&store, &sched));
}

/* ---- revert ------------------------------------------------------------ */

static void test_revert_to_previous_and_back(void)
{
    jet_edges_t base_edges;
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_NO_PREVIOUS, jet_table_revert(&store, &sched));
    activate_base();
    base_edges = jet_table_active_edges(&store);
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_NO_PREVIOUS, jet_table_revert(&store, &sched));
    assert_unchanged("no previous");
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    /* not during a run */
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_BUSY, jet_table_revert(&store, &sched));
    assert_unchanged("revert while running");
    jet_scheduler_abort(&sched);
    ASSERT_STATUS(JET_TABLE_OK, jet_table_revert(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_previous_version(&store));
    ASSERT_SAME_PTR(base_edges.edge, jet_table_active_edges(&store).edge, "active is v4 again");
    ASSERT_SAME_PTR(base_edges.edge, sched.edges.edge, "scheduler plays v4 again");
    /* the floor does not go down: v5 cannot be re-uplinked over the reverted v4 */
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_version_floor(&store));
    ASSERT_STATUS(JET_TABLE_E_VERSION_REPLAY,
                  jet_table_stage(&store, vector("valid")->bytes, vector("valid")->len));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_revert(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_previous_version(&store));
}

static void test_staging_keeps_the_previous_table(void)
{
    uint8_t img[JET_TABLE_IMAGE_MAX];
    const size_t n = jet_vector_valid_as(6u, img, sizeof img);
    activate_base();
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_stage(&store, img, n));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_previous_version(&store));
    TEST_ASSERT_EQUAL_UINT32(6u, jet_table_staged_version(&store));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_revert(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(6u, jet_table_staged_version(&store));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(6u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_previous_version(&store));
}

static void test_revert_with_corrupt_previous_is_refused(void)
{
    activate_base();
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    previous_slot()->edge[1].tick += 1u;
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_revert(&store, &sched));
    snap.previous_version = 0u; /* the corrupt previous table is dropped */
    assert_unchanged("corrupt previous");
    ASSERT_STATUS(JET_TABLE_E_NO_PREVIOUS, jet_table_revert(&store, &sched));
}

static void test_check_active_detects_corruption(void)
{
    ASSERT_STATUS(JET_TABLE_E_NO_ACTIVE, jet_table_check_active(&store));
    activate_base();
    ASSERT_STATUS(JET_TABLE_OK, jet_table_check_active(&store));
    active_slot()->edge[2].mask ^= 0x8u;
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_check_active(&store));
}

/* ---- starting and scrubbing ------------------------------------------- */

static void test_start_plays_the_checked_active_table(void)
{
    const jet_vector_t *v = vector("base_v4");
    ASSERT_STATUS(JET_TABLE_E_NO_ACTIVE, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    activate_base();
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 100u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_RUNNING, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(v->edges[0].mask, jet_scheduler_tick(&sched, 100u));
    /* a start while running is refused and, as jet_scheduler_start, aborts */
    ASSERT_STATUS(JET_TABLE_E_BUSY, jet_table_start(&store, &sched, 101u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(&sched));
    /* and a restart replays it from its first edge */
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 500u));
    TEST_ASSERT_EQUAL_HEX32(v->edges[0].mask, jet_scheduler_tick(&sched, 500u));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_start(NULL, &sched, 0u));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_start(&store, NULL, 0u));
}

/* A RAM upset turns the active table's first mask into 0xF: all four jets,
 * both opposing pairs. Starting must refuse it and command every jet closed. */
static void test_start_refuses_a_corrupted_active_table(void)
{
    uint32_t t;
    activate_base();
    active_slot()->edge[0].mask = 0xFu;
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_check_active(&store));
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_TRUE(jet_scheduler_state(&sched) != JET_SCHED_RUNNING);
    for (t = 0u; t < 500u; t += 7u) {
        TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, t));
    }
    /* the previous table is still there to revert to */
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
}

static void test_scrub_aborts_a_maneuver_whose_table_is_corrupted(void)
{
    activate_base();
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(0x5u, jet_scheduler_tick(&sched, 10u));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_scrub(&store, &sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_RUNNING, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0x5u, jet_scheduler_tick(&sched, 11u));
    active_slot()->edge[1].mask = 0xFu; /* the edge the scheduler plays next */
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_scrub(&store, &sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 200u));
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_start(&store, &sched, 300u));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 300u));
    setUp();
    ASSERT_STATUS(JET_TABLE_E_NO_ACTIVE, jet_table_scrub(&store, &sched));
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_scrub(NULL, &sched));
}

/* ---- a table that failed validation never plays ----------------------- */

/* Firmware that ignores a status and starts the scheduler itself: nothing
 * may fire, now or on any later tick. */
static void assert_scheduler_start_fires_nothing(const char *what)
{
    uint32_t t;
    (void)jet_scheduler_start(&sched, 1000u);
    for (t = 1000u; t < 1500u; t += 5u) {
        TEST_ASSERT_EQUAL_HEX32_MESSAGE(0u, jet_scheduler_tick(&sched, t), what);
    }
    TEST_ASSERT_TRUE_MESSAGE(jet_scheduler_state(&sched) != JET_SCHED_RUNNING, what);
}

static void test_refused_start_leaves_nothing_to_start(void)
{
    activate_base();
    active_slot()->edge[0].mask = 0x3u; /* opposing jets 0 and 1 */
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_start(&store, &sched, 0u));
    assert_scheduler_start_fires_nothing("jet_scheduler_start after a refused jet_table_start");
}

static void test_scrubbed_table_cannot_be_restarted(void)
{
    activate_base();
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(0x5u, jet_scheduler_tick(&sched, 10u));
    active_slot()->edge[0].mask = 0x3u;
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_scrub(&store, &sched));
    assert_scheduler_start_fires_nothing("jet_scheduler_start after a scrub found E_CORRUPT");
}

/* The store loads the scheduler on activation; a RAM upset after it, with
 * no check in between, must not be played by a direct start. */
static void test_only_the_store_starts_what_it_loaded(void)
{
    activate_base();
    active_slot()->edge[0].mask = 0x3u;
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_GRANTED, jet_scheduler_start(&sched, 0u));
    assert_scheduler_start_fires_nothing("jet_scheduler_start of a table the store loaded");
}

/* Recovery, at run time: a maneuver still running on the old limits' table stops. */
static void test_recovery_revokes_a_running_maneuver(void)
{
    const jet_vector_stricter_t *x = &jet_vector_stricter[0];
    activate_base();
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(0x5u, jet_scheduler_tick(&sched, 10u));
    ASSERT_STATUS_MSG(x->status, jet_table_store_recover(&store, &x->limits, NULL), x->name);
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 11u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
    assert_scheduler_start_fires_nothing(x->name);
}

/* Each set of stricter limits refuses the stored table at recovery (it is
 * dropped) and at start (limits changed in place, e.g. by an upset). */
static void test_stored_table_is_rechecked_against_the_limits_in_force(void)
{
    uint32_t i;
    for (i = 0u; i < JET_VECTOR_STRICTER_COUNT; ++i) {
        const jet_vector_stricter_t *x = &jet_vector_stricter[i];
        setUp();
        activate_base();
        ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_check_limits(&x->limits), x->name);
        ASSERT_STATUS_MSG(x->status, jet_table_store_recover(&store, &x->limits, NULL), x->name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(0u, jet_table_active_version(&store), x->name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(4u, jet_table_version_floor(&store), x->name);
        ASSERT_STATUS_MSG(JET_TABLE_E_NO_ACTIVE, jet_table_start(&store, &sched, 0u), x->name);
        assert_scheduler_start_fires_nothing(x->name);

        setUp();
        activate_base();
        store.limits = x->limits;
        ASSERT_STATUS_MSG(x->status, jet_table_start(&store, &sched, 0u), x->name);
        assert_scheduler_start_fires_nothing(x->name);
        ASSERT_STATUS_MSG(x->status, jet_table_scrub(&store, &sched), x->name);
        store.limits = jet_vector_limits;
        ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_start(&store, &sched, 0u), x->name);
        TEST_ASSERT_EQUAL_HEX32_MESSAGE(0x5u, jet_scheduler_tick(&sched, 0u), x->name);
    }
}

/* The previous table is re-checked too: it is dropped at recovery and a
 * revert to it is refused. */
static void test_revert_rechecks_the_previous_table(void)
{
    const jet_vector_stricter_t *x = &jet_vector_stricter[0]; /* base_v4 breaks it, `valid` too */
    jet_table_limits_t lim = jet_vector_limits;
    activate_base();
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    ASSERT_STATUS(x->status, jet_table_store_recover(&store, &x->limits, NULL));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_previous_version(&store));
    ASSERT_STATUS(JET_TABLE_E_NO_PREVIOUS, jet_table_revert(&store, &sched));
    /* the same with the limits changed in place */
    setUp();
    activate_base();
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    lim.spacecraft_id = 43u;
    store.limits = lim;
    ASSERT_STATUS(JET_TABLE_E_SPACECRAFT, jet_table_revert(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_previous_version(&store));
    assert_scheduler_start_fires_nothing("revert to a table the limits refuse");
}

/* ---- limits that fit every thruster configuration --------------------- */

static void test_twenty_opposing_pairs_fit(void)
{
    /* 5 positive jets (bits 0, 2, 4, 6, 8) against 4 negative (1, 3, 5, 7) */
    jet_table_limits_t lim = jet_vector_limits;
    uint8_t img[JET_TABLE_IMAGE_MAX];
    jet_edge_t e[3];
    jet_edges_t view;
    jet_table_info_t info = vector("valid")->info;
    size_t n = 0u;
    uint32_t a;
    uint32_t b;

    TEST_ASSERT_TRUE(JET_TABLE_MAX_PAIRS >= 256u);
    lim.jet_count = 9u;
    lim.allowed_mask[0] = 0x155u;
    lim.allowed_mask[1] = 0x0AAu;
    lim.allowed_mask_count = 2u;
    lim.forbidden_pair_count = 0u;
    for (a = 0u; a <= 8u; a += 2u) {
        for (b = 1u; b <= 7u; b += 2u) {
            lim.forbidden_pair[lim.forbidden_pair_count].a = (uint8_t)a;
            lim.forbidden_pair[lim.forbidden_pair_count].b = (uint8_t)b;
            ++lim.forbidden_pair_count;
        }
    }
    TEST_ASSERT_EQUAL_UINT32(20u, lim.forbidden_pair_count);
    ASSERT_STATUS(JET_TABLE_OK, jet_table_check_limits(&lim));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init(&store, &lim));
    e[0].tick = 0u;   e[0].mask = 0x155u;
    e[1].tick = 50u;  e[1].mask = 0x0AAu;
    e[2].tick = 100u; e[2].mask = 0u;
    view.edge = e;
    view.count = 3u;
    info.duration_ticks = 100u;
    ASSERT_STATUS(JET_TABLE_OK, jet_table_encode(&info, view, img, sizeof img, &n));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_stage(&store, img, n));
    e[1].mask = 0x0ABu | 0x100u; /* jet 8 with jet 7: the last pair */
    jet_table_discard_staged(&store);
    ASSERT_STATUS(JET_TABLE_OK, jet_table_encode(&info, view, img, sizeof img, &n));
    ASSERT_STATUS(JET_TABLE_E_OPPOSING_JETS, jet_table_validate(img, n, &lim, 0u));
}

/* ---- the version floor in non-volatile memory ------------------------- */

typedef struct {
    uint32_t nvm;        /* the persisted floor */
    int fail_read;
    int fail_write;
    uint32_t writes;
    uint32_t active_at_write; /* the active version when the floor was written */
} floor_nvm_t;

static floor_nvm_t nvm;

static int nvm_read(void *ctx, uint32_t *floor)
{
    floor_nvm_t *m = (floor_nvm_t *)ctx;
    if (m->fail_read) {
        return -1;
    }
    *floor = m->nvm;
    return 0;
}

static int nvm_write(void *ctx, uint32_t floor)
{
    floor_nvm_t *m = (floor_nvm_t *)ctx;
    if (m->fail_write) {
        return -1;
    }
    m->active_at_write = jet_table_active_version(&store);
    m->nvm = floor;
    ++m->writes;
    return 0;
}

static jet_table_hooks_t nvm_hooks(void)
{
    jet_table_hooks_t h;
    memset(&h, 0, sizeof h);
    h.floor_read = nvm_read;
    h.floor_write = nvm_write;
    h.floor_ctx = &nvm;
    return h;
}

static void test_floor_is_written_before_activation_and_survives_reset(void)
{
    const jet_table_hooks_t hooks = nvm_hooks();
    memset(&nvm, 0, sizeof nvm);
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init_hooks(&store, &jet_vector_limits, &hooks));
    activate_base();
    TEST_ASSERT_EQUAL_UINT32(4u, nvm.nvm);
    TEST_ASSERT_EQUAL_UINT32(0u, nvm.active_at_write); /* written before v4 was active */
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(5u, nvm.nvm);
    TEST_ASSERT_EQUAL_UINT32(4u, nvm.active_at_write);
    ASSERT_STATUS(JET_TABLE_OK, jet_table_revert(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(2u, nvm.writes); /* a revert writes nothing */

    /* A reset that loses the store (volatile RAM): the floor comes back from NVM. */
    memset(&store, 0xA5, sizeof store);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init_hooks(&store, &jet_vector_limits, &hooks));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_version_floor(&store));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    ASSERT_STATUS(JET_TABLE_E_VERSION_REPLAY,
                  jet_table_stage(&store, vector("base_v4")->bytes, vector("base_v4")->len));
    ASSERT_STATUS(JET_TABLE_E_VERSION_REPLAY,
                  jet_table_stage(&store, vector("valid")->bytes, vector("valid")->len));
    /* Without the hooks the same reset would have rolled the floor back to 0. */
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init(&store, &jet_vector_limits));
    stage_ok("base_v4");
}

static void test_floor_write_failure_refuses_activation(void)
{
    const jet_table_hooks_t hooks = nvm_hooks();
    memset(&nvm, 0, sizeof nvm);
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init_hooks(&store, &jet_vector_limits, &hooks));
    activate_base();
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    stage_ok("valid");
    nvm.fail_write = 1;
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_PERSIST, jet_table_activate_abort(&store, &sched));
    assert_unchanged("floor write failed"); /* the maneuver runs on */
    TEST_ASSERT_EQUAL_INT(JET_SCHED_RUNNING, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_staged_version(&store));
    nvm.fail_write = 0;
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate_abort(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(5u, nvm.nvm);
}

static void test_floor_read_failure_fails_closed(void)
{
    const jet_table_hooks_t hooks = nvm_hooks();
    jet_table_hooks_t half = hooks;
    memset(&nvm, 0, sizeof nvm);
    nvm.fail_read = 1;
    ASSERT_STATUS(JET_TABLE_E_PERSIST, jet_table_store_init_hooks(&store, &jet_vector_limits, &hooks));
    TEST_ASSERT_EQUAL_UINT32(0xFFFFFFFFu, jet_table_version_floor(&store));
    ASSERT_STATUS(JET_TABLE_E_VERSION_REPLAY,
                  jet_table_stage(&store, vector("valid")->bytes, vector("valid")->len));
    half.floor_write = NULL;
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_store_init_hooks(&store, &jet_vector_limits, &half));
}

/* ---- recovery of a store in retained memory --------------------------- */

static void test_recover_keeps_the_committed_tables(void)
{
    const jet_table_hooks_t hooks = nvm_hooks();
    memset(&nvm, 0, sizeof nvm);
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init_hooks(&store, &jet_vector_limits, &hooks));
    activate_base();
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    {
        /* version 6, staged only: a reset drops it */
        uint8_t img[JET_TABLE_IMAGE_MAX];
        ASSERT_STATUS(JET_TABLE_OK, jet_table_stage(&store, img, jet_vector_valid_as(6u, img, sizeof img)));
        TEST_ASSERT_EQUAL_UINT32(6u, jet_table_staged_version(&store));
    }
    /* reset: the scheduler (ordinary RAM) is lost, the store is retained */
    memset(&sched, 0xA5, sizeof sched);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_recover(&store, &jet_vector_limits, &hooks));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_previous_version(&store));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_version_floor(&store));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(vector("valid")->edges[0].mask, jet_scheduler_tick(&sched, 0u));
    jet_scheduler_abort(&sched);
    ASSERT_STATUS(JET_TABLE_OK, jet_table_revert(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_active_version(&store));
    /* recovering twice gives the same */
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_recover(&store, &jet_vector_limits, &hooks));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_previous_version(&store));
}

static void test_recover_drops_what_is_corrupted(void)
{
    activate_base();
    stage_ok("valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    active_slot()->edge[0].tick ^= 0x40u;
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_store_recover(&store, &jet_vector_limits, NULL));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_previous_version(&store));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_version_floor(&store)); /* kept: no replay of v5 */
    ASSERT_STATUS(JET_TABLE_E_NO_ACTIVE, jet_table_start(&store, &sched, 0u));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_revert(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_table_active_version(&store));
    /* a damaged commit word names no table at all */
    store.commit ^= 0x00010000u;
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_store_recover(&store, &jet_vector_limits, NULL));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_previous_version(&store));
}

static void test_recover_refuses_bad_limits(void)
{
    jet_table_limits_t bad = jet_vector_limits;
    activate_base();
    bad.jet_count = 0u;
    take_snapshot();
    ASSERT_STATUS(JET_TABLE_E_LIMITS, jet_table_store_recover(&store, &bad, NULL));
    assert_unchanged("recover with bad limits");
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_crc32_check_value);
    RUN_TEST(test_crc32_incremental_equals_one_shot);
    RUN_TEST(test_crc32_trailer_of_valid_image);
    RUN_TEST(test_status_names_match_python);
    RUN_TEST(test_vectors_validate_to_their_status);
    RUN_TEST(test_vectors_cover_every_validator_status);
    RUN_TEST(test_vectors_through_store_leave_active_unchanged);
    RUN_TEST(test_c_encoder_matches_python_bytes);
    RUN_TEST(test_read_header_of_valid_image);
    RUN_TEST(test_every_single_bit_flip_is_rejected);
    RUN_TEST(test_every_truncation_is_rejected);
    RUN_TEST(test_huge_edge_count_is_bounded_by_length);
    RUN_TEST(test_invalid_limits_are_refused);
    RUN_TEST(test_null_arguments);
    RUN_TEST(test_encode_refuses_a_small_buffer);
    RUN_TEST(test_activate_without_validation_is_refused);
    RUN_TEST(test_activated_table_is_what_the_scheduler_plays);
    RUN_TEST(test_activate_during_a_run_is_refused);
    RUN_TEST(test_abort_and_replace_during_a_run);
    RUN_TEST(test_abort_and_replace_with_corrupt_staged_keeps_running);
    RUN_TEST(test_activate_after_staged_copy_corrupted);
    RUN_TEST(test_version_replay_at_activation);
    RUN_TEST(test_restaging_replaces_the_staged_table);
    RUN_TEST(test_revert_to_previous_and_back);
    RUN_TEST(test_staging_keeps_the_previous_table);
    RUN_TEST(test_revert_with_corrupt_previous_is_refused);
    RUN_TEST(test_check_active_detects_corruption);
    RUN_TEST(test_start_plays_the_checked_active_table);
    RUN_TEST(test_start_refuses_a_corrupted_active_table);
    RUN_TEST(test_scrub_aborts_a_maneuver_whose_table_is_corrupted);
    RUN_TEST(test_refused_start_leaves_nothing_to_start);
    RUN_TEST(test_scrubbed_table_cannot_be_restarted);
    RUN_TEST(test_only_the_store_starts_what_it_loaded);
    RUN_TEST(test_recovery_revokes_a_running_maneuver);
    RUN_TEST(test_stored_table_is_rechecked_against_the_limits_in_force);
    RUN_TEST(test_revert_rechecks_the_previous_table);
    RUN_TEST(test_twenty_opposing_pairs_fit);
    RUN_TEST(test_floor_is_written_before_activation_and_survives_reset);
    RUN_TEST(test_floor_write_failure_refuses_activation);
    RUN_TEST(test_floor_read_failure_fails_closed);
    RUN_TEST(test_recover_keeps_the_committed_tables);
    RUN_TEST(test_recover_drops_what_is_corrupted);
    RUN_TEST(test_recover_refuses_bad_limits);
    return UNITY_END();
}

/*
 * store_sequence.c - see store_sequence.h.
 *
 * The images: the valid tables of the shared vectors (base_v4, valid,
 * valid_single_edge, valid_max_edges, valid_min_pulse) re-encoded as v1
 * versions 4-8 and signed as v2 versions 9-13, every shared vector as it
 * is, and copies of the pool with one bit flipped. The MAC hook is a keyed
 * checksum, not a MAC: the property is about which table plays, not about
 * HMAC (host_tests/test_auth.c), and it needs no crypto library on the target.
 */
#include <setjmp.h>
#include <stdio.h>
#include <string.h>

#include "jet_crc32.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "jet_table_vectors.h"
#include "store_sequence.h"

#define POOL_TABLES 5u
#define POOL_COUNT (2u * POOL_TABLES)
#define KEY_ID 21u
#define LIMIT_CHOICES (2u + JET_VECTOR_STRICTER_COUNT)

typedef struct {
    uint8_t bytes[JET_TABLE_IMAGE_MAX];
    size_t len;
} pool_image_t;

/* A table as the model reads it from the image bytes, apart from the store. */
typedef struct {
    uint32_t version;
    uint32_t major;
    uint32_t count;
    jet_edge_t edge[JET_TABLE_MAX_EDGES];
} model_table_t;

static const char *const pool_names[POOL_TABLES] = {
    "base_v4", "valid", "valid_single_edge", "valid_max_edges", "valid_min_pulse" };

static pool_image_t pool[POOL_COUNT];
static int pool_ready;
static uint8_t flipped[JET_TABLE_IMAGE_MAX];

static jet_table_store_t store;
static jet_scheduler_t sched;
static jet_table_hooks_t hooks;
static jet_table_limits_t limits; /* the limits in force, as the model knows them */

/* Images offered to the store (accepted or not, cut short or not):
 * pool[0 .. POOL_COUNT-1], then jet_vectors[]. */
static int offered[POOL_COUNT + JET_VECTOR_COUNT];

static model_table_t playing; /* the table last started, while `armed` */
static int armed;             /* 0: nothing may fire */
static uint32_t started_at;
static uint32_t now;

static jmp_buf power_cut;
static long budget = -1; /* store writes left before the power is cut; negative: none */

static const uint8_t *cursor;
static size_t left;
static char *why_text;
static size_t why_cap;
static int failed;

void jet_table_fault_point(void);

void jet_table_fault_point(void)
{
    if (budget >= 0 && budget-- == 0) {
        longjmp(power_cut, 1);
    }
}

static void violation(const char *what, uint32_t a, uint32_t b)
{
    if (!failed && why_text != NULL && why_cap > 0u) {
        (void)snprintf(why_text, why_cap, "%s (0x%lx, 0x%lx; tick %lu)", what, (unsigned long)a,
                       (unsigned long)b, (unsigned long)now);
    }
    failed = 1;
}

static uint32_t next(void)
{
    if (left == 0u) {
        return 0u;
    }
    --left;
    return *cursor++;
}

static jet_auth_status_t keyed_sum(void *ctx, uint32_t key_id, const uint8_t *data, size_t len,
                                   uint8_t mac[JET_AUTH_MAC_LEN])
{
    const uint32_t c = jet_crc32(data, len) ^ 0x5A5A5A5Au;
    uint32_t i;

    (void)ctx;
    if (key_id != KEY_ID) {
        return JET_AUTH_E_UNKNOWN_KEY;
    }
    for (i = 0u; i < JET_AUTH_MAC_LEN; ++i) {
        mac[i] = (uint8_t)(((c >> (8u * (i % 4u))) ^ i) & 0xFFu);
    }
    return JET_AUTH_OK;
}

static uint32_t get_u32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

/* The model's own reading of an image (what it would decode to if valid). */
static void model_decode(const uint8_t *img, size_t len, model_table_t *t)
{
    uint32_t i;

    t->version = 0u;
    t->major = 0u;
    t->count = 0u;
    if (len < JET_TABLE_MIN_IMAGE_LEN) { /* too short to name a table (the offered vectors include such) */
        return;
    }
    t->version = get_u32(img + JET_TABLE_OFF_VERSION);
    t->major = (uint32_t)img[JET_TABLE_OFF_FORMAT_MAJOR + 1u];
    t->count = get_u32(img + JET_TABLE_OFF_EDGE_COUNT);
    if (t->count > JET_TABLE_MAX_EDGES || len < JET_TABLE_HEADER_LEN + 8u * (size_t)t->count) {
        t->count = 0u;
    }
    for (i = 0u; i < t->count; ++i) {
        t->edge[i].tick = get_u32(img + JET_TABLE_HEADER_LEN + 8u * i);
        t->edge[i].mask = get_u32(img + JET_TABLE_HEADER_LEN + 8u * i + 4u);
    }
}

static int build_pool(void)
{
    uint32_t k;

    for (k = 0u; k < POOL_COUNT; ++k) {
        const jet_vector_t *v = jet_vector_named(pool_names[k % POOL_TABLES]);
        jet_table_info_t info;
        jet_edges_t e;
        size_t n = 0u;

        if (v == NULL) {
            return 0;
        }
        info = v->info;
        info.version = 4u + k;
        e.edge = v->edges;
        e.count = v->edge_count;
        if (jet_table_encode(&info, e, pool[k].bytes, sizeof pool[k].bytes, &n) != JET_TABLE_OK) {
            return 0;
        }
        if (k >= POOL_TABLES &&
            jet_table_sign(&hooks.auth, KEY_ID, pool[k].bytes, n, sizeof pool[k].bytes, &n) != JET_TABLE_OK) {
            return 0;
        }
        pool[k].len = n;
    }
    return 1;
}

static const jet_table_limits_t *limits_choice(uint32_t c)
{
    c %= LIMIT_CHOICES;
    if (c == 0u) {
        return &jet_vector_limits;
    }
    if (c == 1u) {
        return &jet_vector_limits_auth;
    }
    return &jet_vector_stricter[c - 2u].limits;
}

/* The table the store started is an image offered to it, intact, valid now. */
static int started_table_is_validated(void)
{
    const jet_edges_t e = jet_table_active_edges(&store);
    const jet_table_header_t *h = jet_table_active_header(&store);
    static model_table_t t;
    uint32_t i;

    if (h == NULL) {
        return 0;
    }
    for (i = 0u; i < POOL_COUNT + JET_VECTOR_COUNT; ++i) {
        const uint8_t *img = i < POOL_COUNT ? pool[i].bytes : jet_vectors[i - POOL_COUNT].bytes;
        const size_t len = i < POOL_COUNT ? pool[i].len : jet_vectors[i - POOL_COUNT].len;
        if (!offered[i]) {
            continue;
        }
        model_decode(img, len, &t);
        if (t.version == h->version && t.major == h->format_major && t.count == e.count &&
            memcmp(t.edge, e.edge, e.count * sizeof(jet_edge_t)) == 0 &&
            jet_table_validate_auth(img, len, &limits, 0u, &hooks.auth) == JET_TABLE_OK) {
            playing = t;
            return 1;
        }
    }
    return 0;
}

/* What the started table has in force at `elapsed` ticks. */
static uint32_t model_mask(uint32_t elapsed)
{
    uint32_t mask = 0u;
    uint32_t i;

    for (i = 0u; i < playing.count && playing.edge[i].tick <= elapsed; ++i) {
        mask = playing.edge[i].mask;
    }
    return mask;
}

static void op_stage(void)
{
    const uint32_t pick = next();
    const uint8_t *img;
    size_t len;
    uint32_t index;

    if (pick < 0x80u) {
        index = pick % POOL_COUNT;
        img = pool[index].bytes;
        len = pool[index].len;
    } else if (pick < 0xC0u) {
        index = POOL_COUNT + pick % JET_VECTOR_COUNT;
        img = jet_vectors[index - POOL_COUNT].bytes;
        len = jet_vectors[index - POOL_COUNT].len;
    } else {
        const pool_image_t *p = &pool[pick % POOL_COUNT];
        const uint32_t bit = ((next() << 8) | next()) % (8u * (uint32_t)p->len);
        memcpy(flipped, p->bytes, p->len);
        flipped[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        if (jet_table_stage(&store, flipped, p->len) == JET_TABLE_OK) {
            violation("an image with one bit flipped was staged", bit, (uint32_t)p->len);
        }
        return;
    }
    /* before the call: a power cut may leave its copy in a slot that an
     * upset of the staged index later names again */
    offered[index] = 1;
    (void)jet_table_stage(&store, img, len);
}

static void op_start(void)
{
    if (jet_table_start(&store, &sched, now) != JET_TABLE_OK) {
        armed = 0;
        return;
    }
    if (!started_table_is_validated()) {
        violation("jet_table_start started a table that does not pass the limits in force",
                  jet_table_active_version(&store), limits.spacecraft_id);
        armed = 0;
        return;
    }
    armed = 1;
    started_at = now;
}

static void op_scheduler_start(void)
{
    const jet_sched_status_t st = jet_scheduler_start(&sched, now);
    if (st == JET_SCHED_OK) {
        violation("jet_scheduler_start started a table the store loaded", (uint32_t)st, 0u);
    }
    if (st == JET_SCHED_E_BUSY) {
        armed = 0; /* it aborted the maneuver */
    }
}

static void op_scrub(void)
{
    if (jet_table_scrub(&store, &sched) != JET_TABLE_OK) {
        armed = 0;
    }
}

static void op_recover(int reset)
{
    limits = *limits_choice(next());
    armed = 0;
    if (reset) {
        (void)jet_scheduler_init(&sched);
    }
    (void)jet_table_store_recover(&store, &limits, &hooks);
}

/* A RAM upset in the store; a running maneuver is scrubbed at once. */
static void op_corrupt(void)
{
    const uint32_t where = next() % 3u;
    const uint8_t x = (uint8_t)(next() | 1u);

    if (where == 0u) {
        uint8_t *slot = (uint8_t *)&store.slot[next() % JET_TABLE_SLOTS];
        slot[((next() << 8) | next()) % sizeof(jet_table_slot_t)] ^= x;
    } else if (where == 1u) {
        store.commit ^= (uint32_t)x << (8u * (next() % 4u));
    } else {
        store.staged ^= x;
    }
    if (jet_scheduler_state(&sched) == JET_SCHED_RUNNING) {
        op_scrub();
    }
}

static void op_ticks(void)
{
    const uint32_t count = 1u + next() % 16u;
    const uint32_t step = 1u + next() % 64u;
    uint32_t i;

    for (i = 0u; i < count && !failed; ++i) {
        uint32_t mask;
        now += step;
        mask = jet_scheduler_tick(&sched, now);
        if (mask != 0u && (!armed || mask != model_mask(now - started_at))) {
            violation("a mask no validated table has in force was played", mask,
                      armed ? model_mask(now - started_at) : 0u);
        }
    }
}

static void step(void)
{
    jet_table_status_t st;

    switch (next() % 13u) {
    case 0u:
    case 1u:
        op_stage();
        break;
    case 2u:
        (void)jet_table_activate(&store, &sched); /* never while RUNNING */
        break;
    case 3u:
        st = jet_table_activate_abort(&store, &sched);
        if (st == JET_TABLE_OK || st == JET_TABLE_E_SCHEDULER) {
            armed = 0;
        }
        break;
    case 4u:
        op_start();
        break;
    case 5u:
        op_scheduler_start();
        break;
    case 6u:
        op_scrub();
        break;
    case 7u:
        (void)jet_table_revert(&store, &sched); /* never while RUNNING */
        break;
    case 8u:
        op_recover((int)(next() & 1u));
        break;
    case 9u:
        op_corrupt();
        break;
    case 10u:
        budget = (long)(next() % 48u); /* cut at that write of the calls that follow */
        break;
    case 11u:
        (void)jet_table_check_active(&store);
        jet_table_discard_staged(&store);
        break;
    default:
        op_ticks();
        break;
    }
}

int store_sequence_run(const uint8_t *ops, size_t len, char *why, size_t cap)
{
    why_text = why;
    why_cap = cap;
    failed = 0;
    budget = -1;
    memset(&hooks, 0, sizeof hooks);
    hooks.auth.mac = keyed_sum;
    hooks.auth.sign_key_id = KEY_ID;
    if (!pool_ready) {
        if (!build_pool()) {
            violation("the image pool could not be built", 0u, 0u);
            return 1;
        }
        pool_ready = 1;
    }
    memset(offered, 0, sizeof offered);
    limits = jet_vector_limits;
    armed = 0;
    now = 0xFFFFF000u; /* sequences cross the counter's wrap */
    memset(&store, 0, sizeof store);
    (void)jet_scheduler_init(&sched);
    if (jet_table_store_init_hooks(&store, &limits, &hooks) != JET_TABLE_OK) {
        violation("the store could not be set up", 0u, 0u);
        return 1;
    }
    cursor = ops;
    left = ops != NULL ? len : 0u;
    while (left > 0u && !failed) {
        if (setjmp(power_cut) != 0) {
            /* the reset: the scheduler is lost, the store retained */
            budget = -1;
            armed = 0;
            (void)jet_scheduler_init(&sched);
            (void)jet_table_store_recover(&store, &limits, &hooks);
            continue;
        }
        step();
    }
    budget = -1;
    return failed;
}

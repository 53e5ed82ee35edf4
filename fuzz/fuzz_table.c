/*
 * fuzz_table.c - libFuzzer harness for the table-image validator and store.
 *
 * Built and run by fuzz/run (clang -fsanitize=fuzzer,address,undefined),
 * seeded with the shared vectors of `PYTHONPATH=testing python -m jetshape_testing.vectors`; the
 * limits and the (public) test key are the vectors' (jet_table_vectors.h),
 * the MAC is computed through the mbed TLS adapter (firmware/auth).
 *
 * Each input is used as is and "repaired": an exact-size copy whose
 * image-length field is rewritten to its size and, for a format-2 header,
 * its MAC recomputed with the test key, then its CRC trailer, so that
 * mutations reach the rules behind the CRC and the MAC (identity, version,
 * edges, pulses). Each is checked against the plain limits and against the
 * limits that require authentication. Properties, any failure aborts (a
 * finding):
 *   - the validator returns one of its own statuses; the header-only reader
 *     agrees with it on the format rules; without a key an image that passes
 *     them is refused at its key id (v2) or judged as with the key (v1);
 *   - staging returns what the validator returns, and a rejected image
 *     leaves the active table, the previous table and the scheduler as
 *     they were;
 *   - an accepted image re-encodes (jet_table_encode, and jet_table_sign
 *     for v2) to exactly its bytes, activates, starts, and the scheduler
 *     then plays exactly its edges; revert then brings back the base table.
 * Every buffer handed to the module is exactly as long as the image, so
 * AddressSanitizer reports any read past it.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "jet_auth_mbedtls.h"
#include "jet_crc32.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "jet_table_vectors.h"

#define FUZZ_MAX_LEN (JET_TABLE_IMAGE_MAX + 64u)

static jet_table_store_t store;
static jet_scheduler_t sched;
static uint8_t reencoded[JET_TABLE_IMAGE_MAX];

static const jet_auth_key_t keys[1] = {
    { JET_VECTOR_KEY_ID, jet_vector_key_secret, sizeof jet_vector_key_secret } };
static const jet_auth_keyring_t ring = { keys, 1u };

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check(int ok)
{
    if (!ok) {
        abort();
    }
}

static jet_table_hooks_t hooks(void)
{
    jet_table_hooks_t h;
    memset(&h, 0, sizeof h);
    h.auth.mac = jet_auth_mbedtls_hmac;
    h.auth.ctx = (void *)&ring;
    h.auth.sign_key_id = JET_VECTOR_KEY_ID;
    return h;
}

static const jet_vector_t *vector(const char *name)
{
    const jet_vector_t *v = jet_vector_named(name);
    check(v != NULL);
    return v;
}

/* A store for `limits` holding the key; with a base table active unless floor is 0. */
static void fresh_store(const jet_table_limits_t *limits, uint32_t floor)
{
    const jet_table_hooks_t h = hooks();
    const jet_vector_t *b = vector(limits->require_authentication ? "auth_valid" : "base_v4");

    check(jet_scheduler_init(&sched) == JET_SCHED_OK);
    check(jet_table_store_init_hooks(&store, limits, &h) == JET_TABLE_OK);
    if (floor != 0u) {
        /* the base table sets the floor: base_v4 (v1) or, where v1 is refused, auth_valid (v5) */
        check(jet_table_stage(&store, b->bytes, b->len) == JET_TABLE_OK);
        check(jet_table_activate(&store, &sched) == JET_TABLE_OK);
        check(jet_table_version_floor(&store) == floor);
    }
}

static uint32_t get_u32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

static void exercise(const uint8_t *img, size_t len, const jet_table_limits_t *limits, uint32_t floor)
{
    const jet_table_hooks_t h = hooks();
    const jet_table_status_t st = jet_table_validate_auth(img, len, limits, floor, &h.auth);
    const jet_table_status_t keyless = jet_table_validate(img, len, limits, floor);
    jet_table_header_t hd;
    const jet_table_status_t hs = jet_table_read_header(img, len, &hd);
    jet_edges_t before;
    jet_scheduler_t sched_before;
    uint32_t active_before;

    check((unsigned)st <= (unsigned)JET_TABLE_E_DURATION_MISMATCH && st != JET_TABLE_E_NULL &&
          st != JET_TABLE_E_LIMITS);
    /* the format rules come first: both readers agree up to rule 8 */
    if (hs != JET_TABLE_OK) {
        check((unsigned)hs <= (unsigned)JET_TABLE_E_RESERVED && st == hs && keyless == hs);
    } else {
        check((unsigned)st == 0u || (unsigned)st > (unsigned)JET_TABLE_E_RESERVED);
        check(hd.image_len == len);
        if (hd.format_major == JET_TABLE_FORMAT_V2) {
            check(hd.edge_count == (len - JET_TABLE_MIN_IMAGE_LEN - JET_TABLE_MAC_LEN) / 8u);
            check(keyless == JET_TABLE_E_KEY_UNKNOWN); /* nothing behind the MAC without the key */
        } else {
            check(hd.edge_count == (len - JET_TABLE_MIN_IMAGE_LEN) / 8u);
            check(keyless == st);
        }
    }

    fresh_store(limits, floor);
    before = jet_table_active_edges(&store);
    active_before = jet_table_active_version(&store);
    sched_before = sched;
    check(jet_table_stage(&store, img, len) == st);
    if (st != JET_TABLE_OK) {
        jet_edges_t after = jet_table_active_edges(&store);
        check(after.edge == before.edge && after.count == before.count);
        check(jet_table_active_version(&store) == active_before);
        check(jet_table_staged_version(&store) == 0u);
        check(memcmp(&sched, &sched_before, sizeof sched) == 0);
        check(jet_table_activate(&store, &sched) == JET_TABLE_E_NOT_STAGED);
        check(jet_table_check_active(&store) == (floor == 0u ? JET_TABLE_E_NO_ACTIVE : JET_TABLE_OK));
        return;
    }

    /* accepted: the image is canonical */
    {
        jet_table_info_t info;
        jet_edges_t e;
        size_t n = 0u;
        uint32_t i;
        const uint32_t t0 = get_u32(img + len - 4u); /* any start tick: use the CRC */

        info.spacecraft_id = hd.spacecraft_id;
        info.table_id = hd.table_id;
        info.version = hd.version;
        info.thruster_config_id = hd.thruster_config_id;
        info.tick_rate_hz = hd.tick_rate_hz;
        info.duration_ticks = hd.duration_ticks;
        check(jet_table_activate(&store, &sched) == JET_TABLE_OK);
        e = jet_table_active_edges(&store);
        check(e.count == hd.edge_count);
        check(jet_table_encode(&info, e, reencoded, sizeof reencoded, &n) == JET_TABLE_OK);
        if (hd.format_major == JET_TABLE_FORMAT_V2) {
            check(jet_table_sign(&h.auth, hd.key_id, reencoded, n, sizeof reencoded, &n) == JET_TABLE_OK);
        }
        check(n == len && memcmp(reencoded, img, len) == 0);
        check(jet_table_version_floor(&store) == hd.version);

        /* the scheduler plays exactly these edges */
        check(jet_table_start(&store, &sched, t0) == JET_TABLE_OK);
        for (i = 0u; i + 1u < e.count; ++i) {
            check(jet_scheduler_tick(&sched, t0 + e.edge[i].tick) == e.edge[i].mask);
        }
        check(jet_scheduler_tick(&sched, t0 + hd.duration_ticks) == 0u);
        check(jet_scheduler_state(&sched) == JET_SCHED_DONE);

        /* the same image cannot be staged again (replay) */
        check(jet_table_stage(&store, img, len) == JET_TABLE_E_VERSION_REPLAY);
        if (floor != 0u) {
            check(jet_table_revert(&store, &sched) == JET_TABLE_OK);
            check(jet_table_active_version(&store) == floor);
        } else {
            check(jet_table_revert(&store, &sched) == JET_TABLE_E_NO_PREVIOUS);
        }
    }
}

/* Lengths, MAC (format-2 header) and CRC made consistent with the bytes. */
static void repair(uint8_t *copy, size_t size)
{
    const int v2 = copy[4] == 0u && copy[5] == JET_TABLE_FORMAT_V2;
    put_u32(copy + JET_TABLE_OFF_IMAGE_LEN, (uint32_t)size);
    if (v2 && size >= (size_t)JET_TABLE_MIN_IMAGE_LEN + JET_TABLE_MAC_LEN) {
        const size_t body = size - JET_TABLE_MAC_LEN - JET_TABLE_CRC_LEN;
        /* the key id may be one the ring lacks: then the old MAC bytes stay */
        (void)jet_auth_mbedtls_hmac((void *)&ring, get_u32(copy + JET_TABLE_OFF_KEY_ID), copy, body,
                                    copy + body);
    }
    put_u32(copy + size - JET_TABLE_CRC_LEN, jet_crc32(copy, size - JET_TABLE_CRC_LEN));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *copy;

    if (size > FUZZ_MAX_LEN) {
        return 0;
    }
    /* libFuzzer's buffer is exactly `size` bytes */
    exercise(data, size, &jet_vector_limits, JET_VECTOR_BASE_VERSION);
    exercise(data, size, &jet_vector_limits_auth, vector("auth_valid")->info.version);

    if (size < JET_TABLE_MIN_IMAGE_LEN) {
        return 0;
    }
    copy = (uint8_t *)malloc(size); /* exact size, so ASan sees overreads */
    if (copy == NULL) {
        return 0;
    }
    memcpy(copy, data, size);
    repair(copy, size);
    /* into an empty store and into one with a base table active */
    exercise(copy, size, &jet_vector_limits, 0u);
    exercise(copy, size, &jet_vector_limits, JET_VECTOR_BASE_VERSION);
    exercise(copy, size, &jet_vector_limits_auth, 0u);
    free(copy);
    return 0;
}

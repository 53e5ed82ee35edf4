/*
 * fuzz_table.c - libFuzzer harness for the table-image validator and store.
 *
 * Built and run by fuzz/run (clang -fsanitize=fuzzer,address,undefined),
 * seeded with the shared vectors of `python -m jetshape.testing.vectors`; the
 * limits are the vectors' (jet_table_vectors.h).
 *
 * Each input is used twice:
 *   1. as is: exercises the format rules (most random bytes fail the CRC);
 *   2. "repaired": an exact-size copy whose image-length field and CRC
 *      trailer are rewritten to be consistent, so that mutations reach the
 *      rules behind the CRC (identity, version, edges, pulses).
 * For both, it checks properties and aborts (a finding) when one fails:
 *   - the validator returns one of its own statuses, the same with the
 *     header-only reader for the format rules;
 *   - staging returns what the validator returns, and a rejected image
 *     leaves the active table, the previous table and the scheduler as
 *     they were;
 *   - an accepted image re-encodes (jet_table_encode) to exactly its bytes,
 *     activates, and the scheduler then plays exactly its edges; revert
 *     then brings back the base table.
 * Every buffer handed to the module is exactly as long as the image, so
 * AddressSanitizer reports any read past it.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "jet_crc32.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "jet_table_vectors.h"

#define FUZZ_MAX_LEN (JET_TABLE_IMAGE_MAX + 64u)

static jet_table_store_t store;
static jet_scheduler_t sched;
static uint8_t reencoded[JET_TABLE_IMAGE_MAX];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check(int ok)
{
    if (!ok) {
        abort();
    }
}

static const jet_vector_t *base_vector(void)
{
    uint32_t i;
    for (i = 0u; i < JET_VECTOR_COUNT; ++i) {
        if (strcmp(jet_vectors[i].name, "base_v4") == 0) {
            return &jet_vectors[i];
        }
    }
    abort();
}

/* A store with base_v4 active and the scheduler loaded with it. */
static void fresh_store(void)
{
    const jet_vector_t *b = base_vector();
    check(jet_scheduler_init(&sched) == JET_SCHED_OK);
    check(jet_table_store_init(&store, &jet_vector_limits) == JET_TABLE_OK);
    check(jet_table_stage(&store, b->bytes, b->len) == JET_TABLE_OK);
    check(jet_table_activate(&store, &sched) == JET_TABLE_OK);
}

static uint32_t get_u32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

static void exercise(const uint8_t *img, size_t len, uint32_t floor)
{
    const jet_table_status_t st = jet_table_validate(img, len, &jet_vector_limits, floor);
    jet_table_header_t h;
    const jet_table_status_t hs = jet_table_read_header(img, len, &h);
    jet_edges_t before;
    jet_scheduler_t sched_before;
    jet_table_status_t staged;

    check((unsigned)st <= (unsigned)JET_TABLE_E_DURATION_MISMATCH && st != JET_TABLE_E_NULL &&
          st != JET_TABLE_E_LIMITS);
    /* the format rules come first: both readers agree up to rule 8 */
    if ((unsigned)hs <= (unsigned)JET_TABLE_E_RESERVED && hs != JET_TABLE_OK) {
        check(st == hs);
    } else {
        check(hs == JET_TABLE_OK);
        check((unsigned)st == 0u || (unsigned)st > (unsigned)JET_TABLE_E_RESERVED);
        check(h.image_len == len && h.edge_count == (len - JET_TABLE_MIN_IMAGE_LEN) / 8u);
    }

    if (floor == 0u) {
        /* an empty store: the floor is 0 */
        check(jet_scheduler_init(&sched) == JET_SCHED_OK);
        check(jet_table_store_init(&store, &jet_vector_limits) == JET_TABLE_OK);
    } else {
        fresh_store();
    }
    before = jet_table_active_edges(&store);
    sched_before = sched;
    staged = jet_table_stage(&store, img, len);
    check(staged == st);
    if (st != JET_TABLE_OK) {
        jet_edges_t after = jet_table_active_edges(&store);
        check(after.edge == before.edge && after.count == before.count);
        check(jet_table_active_version(&store) == (floor == 0u ? 0u : JET_VECTOR_BASE_VERSION));
        check(jet_table_staged_version(&store) == 0u);
        check(memcmp(&sched, &sched_before, sizeof sched) == 0);
        check(jet_table_activate(&store, &sched) == JET_TABLE_E_NOT_STAGED);
        check(jet_table_check_active(&store) ==
              (floor == 0u ? JET_TABLE_E_NOT_STAGED : JET_TABLE_OK));
        return;
    }

    /* accepted: the image is canonical */
    {
        jet_table_info_t info;
        jet_edges_t e;
        size_t n = 0u;
        uint32_t i;
        const uint32_t t0 = get_u32(img + len - 4u); /* any start tick: use the CRC */

        check(hs == JET_TABLE_OK);
        info.spacecraft_id = h.spacecraft_id;
        info.table_id = h.table_id;
        info.version = h.version;
        info.thruster_config_id = h.thruster_config_id;
        info.tick_rate_hz = h.tick_rate_hz;
        info.duration_ticks = h.duration_ticks;
        check(jet_table_activate(&store, &sched) == JET_TABLE_OK);
        e = jet_table_active_edges(&store);
        check(e.count == h.edge_count);
        check(jet_table_encode(&info, e, reencoded, sizeof reencoded, &n) == JET_TABLE_OK);
        check(n == len && memcmp(reencoded, img, len) == 0);
        check(jet_table_version_floor(&store) == h.version);

        /* the scheduler plays exactly these edges */
        check(jet_scheduler_start(&sched, t0) == JET_SCHED_OK);
        for (i = 0u; i + 1u < e.count; ++i) {
            check(jet_scheduler_tick(&sched, t0 + e.edge[i].tick) == e.edge[i].mask);
        }
        check(jet_scheduler_tick(&sched, t0 + h.duration_ticks) == 0u);
        check(jet_scheduler_state(&sched) == JET_SCHED_DONE);

        /* the same image cannot be staged again (replay) */
        check(jet_table_stage(&store, img, len) == JET_TABLE_E_VERSION_REPLAY);
        if (floor != 0u) {
            check(jet_table_revert(&store, &sched) == JET_TABLE_OK);
            check(jet_table_active_version(&store) == JET_VECTOR_BASE_VERSION);
        } else {
            check(jet_table_revert(&store, &sched) == JET_TABLE_E_NO_PREVIOUS);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *copy;

    if (size > FUZZ_MAX_LEN) {
        return 0;
    }
    /* libFuzzer's buffer is exactly `size` bytes */
    exercise(data, size, JET_VECTOR_BASE_VERSION);

    if (size < JET_TABLE_MIN_IMAGE_LEN) {
        return 0;
    }
    copy = (uint8_t *)malloc(size); /* exact size, so ASan sees overreads */
    if (copy == NULL) {
        return 0;
    }
    memcpy(copy, data, size);
    copy[12] = (uint8_t)(size >> 24);
    copy[13] = (uint8_t)(size >> 16);
    copy[14] = (uint8_t)(size >> 8);
    copy[15] = (uint8_t)size;
    {
        const uint32_t crc = jet_crc32(copy, size - 4u);
        copy[size - 4u] = (uint8_t)(crc >> 24);
        copy[size - 3u] = (uint8_t)(crc >> 16);
        copy[size - 2u] = (uint8_t)(crc >> 8);
        copy[size - 1u] = (uint8_t)crc;
    }
    /* into an empty store and into one with base_v4 active */
    exercise(copy, size, 0u);
    exercise(copy, size, JET_VECTOR_BASE_VERSION);
    free(copy);
    return 0;
}

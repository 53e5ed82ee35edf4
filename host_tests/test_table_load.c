/*
 * test_table_load.c - jet_table_load (encode -> sign -> stage -> activate)
 * and the image-size macros of jet_table.h.
 *
 * The sizes expected here come from docs/table-format.md: a 48-byte header,
 * 8 bytes per edge record, a 32-byte MAC in v2, a 4-byte CRC trailer.
 */
#include <string.h>

#include "unity.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "jet_table_load.h"

#define N_EDGES 4u

static const jet_edge_t edge[N_EDGES] = { { 0u, 0x1u }, { 100u, 0x0u }, { 200u, 0x2u }, { 300u, 0x0u } };
static const jet_edges_t edges = { edge, N_EDGES };

/* Sized by the macro at compile time: exactly one v1 and one v2 image of N_EDGES edges. */
static uint8_t exact_v1[JET_TABLE_IMAGE_SIZE(N_EDGES)];
static uint8_t exact_v2[JET_TABLE_AUTH_IMAGE_SIZE(N_EDGES)];
static uint8_t image[JET_TABLE_IMAGE_MAX];

static jet_table_store_t store;
static jet_scheduler_t sched;
static jet_table_limits_t limits;
static jet_table_info_t info;

/* A stand-in MAC for key 7 (the store only needs the same hook to sign and to check). */
static jet_auth_status_t fake_mac(void *ctx, uint32_t key_id, const uint8_t *data, size_t len,
                                  uint8_t mac[JET_AUTH_MAC_LEN])
{
    size_t i;
    (void)ctx;
    if (key_id != 7u) {
        return JET_AUTH_E_UNKNOWN_KEY;
    }
    memset(mac, 0, JET_AUTH_MAC_LEN);
    for (i = 0u; i < len; i++) {
        mac[i % JET_AUTH_MAC_LEN] = (uint8_t)(mac[i % JET_AUTH_MAC_LEN] ^ (uint8_t)(data[i] + i));
    }
    return JET_AUTH_OK;
}

void setUp(void)
{
    memset(&limits, 0, sizeof limits);
    limits.spacecraft_id = 11u;
    limits.table_id = 3u;
    limits.thruster_config_id = 2u;
    limits.tick_rate_hz = 1000u;
    limits.max_edges = 16u;
    limits.jet_count = 2u;
    limits.allowed_mask[0] = 0x1u;
    limits.allowed_mask[1] = 0x2u;
    limits.allowed_mask_count = 2u;
    limits.forbidden_pair[0].a = 0u;
    limits.forbidden_pair[0].b = 1u;
    limits.forbidden_pair_count = 1u;
    limits.min_on_ticks = 20u;
    limits.min_off_ticks = 20u;
    limits.max_duration_ticks = 10000u;
    info.spacecraft_id = 11u;
    info.table_id = 3u;
    info.version = 5u;
    info.thruster_config_id = 2u;
    info.tick_rate_hz = 1000u;
    info.duration_ticks = 300u;
    jet_scheduler_init(&sched);
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_store_init(&store, &limits));
}

void tearDown(void)
{
}

static void test_image_size_macros_give_the_documented_sizes(void)
{
    size_t len = 0u;
    jet_table_status_t st;
    uint32_t n;

    TEST_ASSERT_EQUAL_UINT32(48u + 4u, JET_TABLE_IMAGE_SIZE(0u));
    TEST_ASSERT_EQUAL_UINT32(48u + 8u * N_EDGES + 4u, sizeof exact_v1);
    TEST_ASSERT_EQUAL_UINT32(48u + 8u * N_EDGES + 32u + 4u, sizeof exact_v2);
    TEST_ASSERT_EQUAL_UINT32(48u + 8u * JET_TABLE_MAX_EDGES + 32u + 4u, JET_TABLE_IMAGE_MAX);
    /* what the encoder writes, for every length the store holds */
    for (n = 1u; n <= N_EDGES; n++) {
        jet_edge_t e[N_EDGES];
        jet_edges_t some = { e, n };
        memcpy(e, edge, sizeof e);
        e[n - 1u].mask = 0u;
        st = jet_table_encode(&info, some, image, sizeof image, &len);
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, st);
        TEST_ASSERT_EQUAL_UINT32(JET_TABLE_IMAGE_SIZE(n), len);
    }
}

static void test_load_activates_the_table_the_scheduler_then_plays(void)
{
    jet_edges_t active;
    uint32_t i;

    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_load(&store, &sched, &info, edges, exact_v1, sizeof exact_v1));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    active = jet_table_active_edges(&store);
    TEST_ASSERT_EQUAL_UINT32(N_EDGES, active.count);
    for (i = 0u; i < N_EDGES; i++) {
        TEST_ASSERT_EQUAL_UINT32(edge[i].tick, active.edge[i].tick);
        TEST_ASSERT_EQUAL_UINT32(edge[i].mask, active.edge[i].mask);
    }
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_start(&store, &sched, 1000u));
    TEST_ASSERT_EQUAL_UINT32(0x1u, jet_scheduler_tick(&sched, 1000u));
    TEST_ASSERT_EQUAL_UINT32(0x2u, jet_scheduler_tick(&sched, 1200u));
}

static void test_a_buffer_one_byte_short_is_refused_and_nothing_changes(void)
{
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_BUFFER, jet_table_load(&store, &sched, &info, edges, exact_v1, sizeof exact_v1 - 1u));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));
}

static void test_a_table_the_limits_refuse_is_never_activated(void)
{
    static const jet_edge_t both[2] = { { 0u, 0x3u }, { 100u, 0x0u } }; /* opposing jets together */
    const jet_edges_t bad = { both, 2u };

    info.duration_ticks = 100u;
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_OPPOSING_JETS, jet_table_load(&store, &sched, &info, bad, image, sizeof image));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    info.duration_ticks = 300u;
    info.spacecraft_id = 12u;
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_SPACECRAFT, jet_table_load(&store, &sched, &info, edges, image, sizeof image));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_LOADED, jet_scheduler_start(&sched, 0u));
}

static void test_a_store_that_requires_authentication_gets_a_signed_image(void)
{
    jet_table_hooks_t hooks;
    const jet_table_header_t *h;

    memset(&hooks, 0, sizeof hooks);
    hooks.auth.mac = fake_mac;
    hooks.auth.sign_key_id = 7u;
    limits.require_authentication = 1u;
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_store_init_hooks(&store, &limits, &hooks));
    /* room for v1 only: signing needs 32 bytes more */
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_BUFFER, jet_table_load(&store, &sched, &info, edges, image, sizeof exact_v1));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_load(&store, &sched, &info, edges, exact_v2, sizeof exact_v2));
    h = jet_table_active_header(&store);
    TEST_ASSERT_NOT_NULL(h);
    TEST_ASSERT_EQUAL_UINT16(2u, h->format_major);
    TEST_ASSERT_EQUAL_UINT32(7u, h->key_id);
    TEST_ASSERT_EQUAL_UINT32(sizeof exact_v2, h->image_len);
    /* a key the hook does not hold */
    store.hooks.auth.sign_key_id = 8u;
    info.version = 6u;
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_KEY_UNKNOWN, jet_table_load(&store, &sched, &info, edges, image, sizeof image));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_active_version(&store));
}

static void test_loading_while_a_maneuver_runs_leaves_it_running(void)
{
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_load(&store, &sched, &info, edges, image, sizeof image));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    info.version = 6u;
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_BUSY, jet_table_load(&store, &sched, &info, edges, image, sizeof image));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_RUNNING, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_UINT32(5u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(6u, jet_table_staged_version(&store)); /* activate it once the maneuver ends */
}

static void test_null_arguments(void)
{
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_NULL, jet_table_load(NULL, &sched, &info, edges, image, sizeof image));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_NULL, jet_table_load(&store, NULL, &info, edges, image, sizeof image));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_NULL, jet_table_load(&store, &sched, NULL, edges, image, sizeof image));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_E_NULL, jet_table_load(&store, &sched, &info, edges, NULL, sizeof image));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_image_size_macros_give_the_documented_sizes);
    RUN_TEST(test_load_activates_the_table_the_scheduler_then_plays);
    RUN_TEST(test_a_buffer_one_byte_short_is_refused_and_nothing_changes);
    RUN_TEST(test_a_table_the_limits_refuse_is_never_activated);
    RUN_TEST(test_a_store_that_requires_authentication_gets_a_signed_image);
    RUN_TEST(test_loading_while_a_maneuver_runs_leaves_it_running);
    RUN_TEST(test_null_arguments);
    return UNITY_END();
}

/*
 * test_resolve.c - the generated on-board re-solver against the Python solver
 * (expected.h, written by make_resolve.py at build time).
 *
 * Compiled once per example spec and precision (host_tests/resolve/CMakeLists.txt):
 *   1. at every grid point across the envelope the solver converges, in at
 *      most the 4 Newton iterations the envelope check allows, and its
 *      times agree with Python's within RS_TOL (1e-9 s double, 1e-4 s float);
 *   2. fed the same times, the on-board quantizer gives the same ticks and
 *      edges as the Python mirror of the nearest rule, at every grid point;
 *   3. inputs outside the envelope or not finite get their status;
 *   4. with a table store: a refused re-solve leaves the active table and
 *      stages nothing; an accepted one stages an image that validates and
 *      activates, and the scheduler then plays the re-solved edges;
 *   5. into a store that requires authenticated images, the re-solved image
 *      is signed with the store's on-board key id before it is staged.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "unity.h"
#include "jet_crc32.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "expected.h"

static rs_work_t work;
static jet_table_store_t store;
static uint8_t image[JET_TABLE_IMAGE_MAX];

void setUp(void) {}
void tearDown(void) {}

static void load_point(const double *freq, rs_real_t *out)
{
    uint32_t i;
    for (i = 0u; i < RS_N_FLEX; ++i) {
        out[i] = (rs_real_t)freq[i];
    }
}

static void test_grid_converges_and_matches_python(void)
{
    uint32_t k, i;
    uint64_t iterations = 0u;
    double worst = 0.0;
    for (k = 0u; k < EXP_POINTS; ++k) {
        rs_real_t freq[RS_N_FLEX];
        rs_result_t res;
        jet_resolve_status_t st;
        load_point(exp_point[k].freq, freq);
        st = RS(solve)(freq, (rs_real_t)exp_point[k].disp, &work, &res);
        TEST_ASSERT_EQUAL_INT_MESSAGE(JET_RESOLVE_OK, st, jet_resolve_status_name(st));
        /* these examples' optimum keeps one switch structure over the envelope */
        TEST_ASSERT_EQUAL_UINT32(0u, res.structure);
        TEST_ASSERT_EQUAL_UINT32(RS_N_X, res.n_x);
        TEST_ASSERT_TRUE(res.solves >= 1u && res.iterations_total >= res.iterations);
        for (i = 0u; i < RS_N_X; ++i) {
            const double err = fabs((double)res.x[i] - exp_point[k].x[i]);
            if (err > worst) {
                worst = err;
            }
            TEST_ASSERT_DOUBLE_WITHIN(RS_TOL, exp_point[k].x[i], (double)res.x[i]);
        }
        iterations += res.iterations;
        /* the envelope check verifies at most this many; the test grid is denser than its grid */
        TEST_ASSERT_TRUE(res.iterations <= RS_MAX_ITERATIONS_VERIFIED);
    }
    TEST_ASSERT_TRUE(worst <= RS_TOL);
    TEST_ASSERT_TRUE(iterations > 0u);
}

static void test_ticks_bit_identical_to_python_rule(void)
{
    uint32_t k, i;
    for (k = 0u; k < EXP_POINTS; ++k) {
        rs_real_t x[RS_N_X];
        int64_t tick[RS_N_TRANSITIONS];
        jet_edge_t edge[RS_MAX_EDGES];
        uint32_t count = 0u;
        jet_resolve_status_t st;
        for (i = 0u; i < RS_N_X; ++i) {
            x[i] = (rs_real_t)exp_point[k].x[i];
        }
        TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, RS(ticks)(0u, x, tick, &count));
        TEST_ASSERT_EQUAL_UINT32(RS_N_TRANSITIONS, count);
        for (i = 0u; i < RS_N_TRANSITIONS; ++i) {
            TEST_ASSERT_TRUE(tick[i] == exp_point[k].tick[i]);
        }
        /* a structure the table does not have is refused */
        TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_SIZE, RS(ticks)(RS_N_STRUCTURES, x, tick, &count));
        TEST_ASSERT_EQUAL_UINT32(0u, count);
        st = RS(quantize)(0u, x, &work, edge, &count);
        if (exp_point[k].edges_ok) {
            TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, st);
            TEST_ASSERT_EQUAL_UINT32(exp_point[k].edge_count, count);
            for (i = 0u; i < count; ++i) {
                TEST_ASSERT_EQUAL_UINT32(exp_point[k].edge[i].tick, edge[i].tick);
                TEST_ASSERT_EQUAL_HEX32(exp_point[k].edge[i].mask, edge[i].mask);
            }
        } else {
            TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_QUANTIZE, st);
        }
    }
}

static void test_outside_envelope_refused(void)
{
    uint32_t k;
    for (k = 0u; k < EXP_OUTSIDE; ++k) {
        rs_real_t freq[RS_N_FLEX];
        rs_result_t res;
        load_point(exp_outside[k].freq, freq);
        TEST_ASSERT_EQUAL_INT(exp_outside[k].status, RS(solve)(freq, (rs_real_t)exp_outside[k].disp, &work, &res));
        TEST_ASSERT_EQUAL_UINT32(0u, res.iterations);
    }
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NULL, RS(solve)(NULL, (rs_real_t)1, &work, NULL));
}

/* The store's limits: the config header's initializer, as `uplink --limits-out` writes them. */
static const jet_table_limits_t spec_limits = RS_TABLE_LIMITS(7u, 1u, 3u);

static void info_for(jet_table_info_t *info, uint32_t version)
{
    memset(info, 0, sizeof(*info));
    info->spacecraft_id = 7u;
    info->table_id = 1u;
    info->version = version;
    info->thruster_config_id = 3u;
}

static void test_store_refusal_keeps_active_and_success_stages(void)
{
    jet_table_limits_t limits;
    jet_table_info_t info;
    jet_scheduler_t sched;
    size_t len = 0u;
    rs_result_t res;
    rs_real_t freq[RS_N_FLEX];
    jet_edges_t active;
    uint32_t i;
    const uint32_t mid = EXP_POINTS / 2u;

    limits = spec_limits;
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_store_init(&store, &limits));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
    /* The generated table as the active one (version 1). */
    info_for(&info, 1u);
    info.tick_rate_hz = RS_TICK_RATE;
    info.duration_ticks = RS_TABLE.edge[RS_TABLE.count - 1u].tick;
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_encode(&info, RS_TABLE, image, sizeof(image), &len));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_stage(&store, image, len));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(1u, jet_table_active_version(&store));

    /* Outside the envelope and not finite: refused, nothing staged, active unchanged. */
    for (i = 0u; i < EXP_OUTSIDE; ++i) {
        info_for(&info, 2u);
        load_point(exp_outside[i].freq, freq);
        TEST_ASSERT_EQUAL_INT(exp_outside[i].status,
                              RS(stage)(&store, freq, (rs_real_t)exp_outside[i].disp, &info, &work,
                                        image, sizeof(image), &len, &res));
        TEST_ASSERT_EQUAL_UINT32(0u, (uint32_t)len);
        TEST_ASSERT_EQUAL_UINT32(1u, jet_table_active_version(&store));
        TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_check_active(&store));
    }
    /* A stale version: the image fails validation (replay), nothing staged. */
    info_for(&info, 1u);
    load_point(exp_point[mid].freq, freq);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_TABLE,
                          RS(stage)(&store, freq, (rs_real_t)exp_point[mid].disp, &info, &work,
                                    image, sizeof(image), &len, &res));
    TEST_ASSERT_TRUE(strcmp("E_VERSION_REPLAY", jet_table_status_name(res.table_status)) == 0);
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));

    /* Inside: staged, validated, activated; the scheduler plays the new edges. */
    info_for(&info, 2u);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK,
                          RS(stage)(&store, freq, (rs_real_t)exp_point[mid].disp, &info, &work,
                                    image, sizeof(image), &len, &res));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_validate(image, len, &limits, 1u));
    TEST_ASSERT_EQUAL_UINT32(2u, jet_table_staged_version(&store));
    TEST_ASSERT_EQUAL_UINT32(1u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(2u, jet_table_active_version(&store));
    active = jet_table_active_edges(&store);
    if (exp_point[mid].edges_ok) {
        TEST_ASSERT_EQUAL_UINT32(exp_point[mid].edge_count, active.count);
    }
    TEST_ASSERT_EQUAL_HEX32(0u, active.edge[active.count - 1u].mask);
}

/* Not a MAC: a keyed checksum that lets the test follow the image through
 * signing and staging (the HMAC itself is tested in host_tests/test_auth.c). */
#define RS_KEY_ID 77u
static jet_auth_status_t stand_in_mac(void *ctx, uint32_t key_id, const uint8_t *data, size_t len,
                                      uint8_t mac[JET_AUTH_MAC_LEN])
{
    const uint32_t c = jet_crc32(data, len) ^ key_id;
    uint32_t i;
    (void)ctx;
    if (key_id != RS_KEY_ID) {
        return JET_AUTH_E_UNKNOWN_KEY;
    }
    for (i = 0u; i < JET_AUTH_MAC_LEN; ++i) {
        mac[i] = (uint8_t)((c >> ((i % 4u) * 8u)) + i);
    }
    return JET_AUTH_OK;
}

static void test_stage_into_a_store_requiring_authentication_signs(void)
{
    jet_table_limits_t limits;
    jet_table_hooks_t hooks;
    jet_table_info_t info;
    jet_scheduler_t sched;
    size_t len = 0u;
    rs_result_t res;
    rs_real_t freq[RS_N_FLEX];
    const uint32_t mid = EXP_POINTS / 2u;

    limits = spec_limits;
    limits.require_authentication = 1u;
    memset(&hooks, 0, sizeof hooks);
    hooks.auth.mac = stand_in_mac;
    hooks.auth.sign_key_id = RS_KEY_ID;
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_store_init_hooks(&store, &limits, &hooks));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
    load_point(exp_point[mid].freq, freq);

    /* the unsigned image: valid content, refused by the policy */
    info_for(&info, 2u);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_TABLE,
                          RS(image)(freq, (rs_real_t)exp_point[mid].disp, &info, &limits, 1u, &work,
                                    image, sizeof(image), &len, &res));
    TEST_ASSERT_TRUE(strcmp("E_UNAUTHENTICATED", jet_table_status_name(res.table_status)) == 0);
    /* staged: signed with the on-board key, so it passes every rule */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK,
                          RS(stage)(&store, freq, (rs_real_t)exp_point[mid].disp, &info, &work,
                                    image, sizeof(image), &len, &res));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_validate_auth(image, len, &limits, 1u, &hooks.auth));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_activate(&store, &sched));
    TEST_ASSERT_EQUAL_UINT32(2u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(JET_TABLE_FORMAT_V2, jet_table_active_header(&store)->format_major);
    TEST_ASSERT_EQUAL_UINT32(RS_KEY_ID, jet_table_active_header(&store)->key_id);
    TEST_ASSERT_TRUE(len <= RS_IMAGE_MAX);
    /* an on-board key id the hook does not know: nothing staged */
    store.hooks.auth.sign_key_id = RS_KEY_ID + 1u;
    info_for(&info, 3u);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_TABLE,
                          RS(stage)(&store, freq, (rs_real_t)exp_point[mid].disp, &info, &work,
                                    image, sizeof(image), &len, &res));
    TEST_ASSERT_TRUE(strcmp("E_KEY_UNKNOWN", jet_table_status_name(res.table_status)) == 0);
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));
    TEST_ASSERT_EQUAL_UINT32(2u, jet_table_active_version(&store));
}

static void test_status_names(void)
{
    TEST_ASSERT_TRUE(strcmp("OK", jet_resolve_status_name(JET_RESOLVE_OK)) == 0);
    TEST_ASSERT_TRUE(strcmp("E_ENVELOPE", jet_resolve_status_name(JET_RESOLVE_E_ENVELOPE)) == 0);
    TEST_ASSERT_TRUE(strcmp("E_TABLE", jet_resolve_status_name(JET_RESOLVE_E_TABLE)) == 0);
    TEST_ASSERT_TRUE(strcmp("E_UNKNOWN", jet_resolve_status_name(JET_RESOLVE_STATUS_COUNT)) == 0);
}

static void test_edge_builder_rejects_rule_breaks(void)
{
    jet_resolve_transition_t tr[4];
    jet_edge_t edge[5];
    uint32_t count = 0u;
    /* pulse of 1 tick, shorter than min_on = 5 */
    tr[0].tick = 0; tr[0].side = 0u; tr[0].opens = 1u;
    tr[1].tick = 1; tr[1].side = 0u; tr[1].opens = 0u;
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_QUANTIZE,
                          jet_resolve_build_edges(tr, 2u, 1u, 2u, 5u, 5u, edge, 5u, &count));
    /* a side switching twice in one tick */
    tr[0].tick = 0; tr[0].side = 0u; tr[0].opens = 1u;
    tr[1].tick = 10; tr[1].side = 0u; tr[1].opens = 0u;
    tr[2].tick = 10; tr[2].side = 0u; tr[2].opens = 1u;
    tr[3].tick = 20; tr[3].side = 0u; tr[3].opens = 0u;
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_QUANTIZE,
                          jet_resolve_build_edges(tr, 4u, 1u, 2u, 1u, 0u, edge, 5u, &count));
    /* negative tick */
    tr[0].tick = -1;
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_QUANTIZE,
                          jet_resolve_build_edges(tr, 2u, 1u, 2u, 1u, 0u, edge, 5u, &count));
    /* a good one: open 0, close 10 */
    tr[0].tick = 0; tr[1].tick = 10; tr[1].opens = 0u;
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, jet_resolve_build_edges(tr, 2u, 1u, 2u, 5u, 5u, edge, 5u, &count));
    TEST_ASSERT_EQUAL_UINT32(2u, count);
    TEST_ASSERT_EQUAL_HEX32(1u, edge[0].mask);
    TEST_ASSERT_EQUAL_HEX32(0u, edge[1].mask);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_grid_converges_and_matches_python);
    RUN_TEST(test_ticks_bit_identical_to_python_rule);
    RUN_TEST(test_outside_envelope_refused);
    RUN_TEST(test_store_refusal_keeps_active_and_success_stages);
    RUN_TEST(test_stage_into_a_store_requiring_authentication_signs);
    RUN_TEST(test_status_names);
    RUN_TEST(test_edge_builder_rejects_rule_breaks);
    return UNITY_END();
}

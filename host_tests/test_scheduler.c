/*
 * test_scheduler.c - Unity tests of the pulse scheduler on hand-built tables.
 *
 * Only the public API is used; every expectation is behaviour (masks, states,
 * counts, statuses), never time. Builds unchanged against the real Unity and
 * against host_tests/unity_compat.
 */
#include <stdio.h>
#include "unity.h"
#include "jet_scheduler.h"

#define ARRAY_LEN(a) ((uint32_t)(sizeof(a) / sizeof((a)[0])))

static jet_scheduler_t sched;

void setUp(void)
{
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
}

void tearDown(void)
{
}

static jet_edges_t view(const jet_edge_t *edge, uint32_t count)
{
    jet_edges_t v;
    v.edge = edge;
    v.count = count;
    return v;
}

static void load_and_start(const jet_edge_t *edge, uint32_t count, uint32_t now)
{
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load(&sched, view(edge, count)));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&sched, now));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_RUNNING, jet_scheduler_state(&sched));
}

/* A two-sided pulse pattern: +jets (0x1), coast, -jets (0x2), two jets, off. */
static const jet_edge_t pattern[] = {
    {0u, 0x1u}, {3u, 0x0u}, {5u, 0x2u}, {9u, 0x3u}, {10u, 0x2u}, {12u, 0x0u}
};
/* The mask that must be in force at each elapsed tick 0..15 of `pattern`. */
static const uint32_t pattern_wave[16] = {
    0x1u, 0x1u, 0x1u, 0x0u, 0x0u, 0x2u, 0x2u, 0x2u,
    0x2u, 0x3u, 0x2u, 0x2u, 0x0u, 0x0u, 0x0u, 0x0u
};

static void check_pattern_from(uint32_t start)
{
    uint32_t t;

    load_and_start(pattern, ARRAY_LEN(pattern), start);
    for (t = 0u; t < ARRAY_LEN(pattern_wave); ++t) {
        TEST_ASSERT_EQUAL_HEX32(pattern_wave[t], jet_scheduler_tick(&sched, start + t));
        TEST_ASSERT_EQUAL_HEX32(pattern_wave[t], jet_scheduler_mask(&sched));
        TEST_ASSERT_EQUAL_INT(t < 12u ? JET_SCHED_RUNNING : JET_SCHED_DONE,
                              jet_scheduler_state(&sched));
    }
    TEST_ASSERT_EQUAL_UINT32(0u, jet_scheduler_missed(&sched));
}

static void test_tick_by_tick_reproduces_edges(void)
{
    check_pattern_from(1000u);
}

static void test_mask_is_zero_before_a_late_first_edge(void)
{
    static const jet_edge_t late[] = {{4u, 0x5u}, {6u, 0x0u}};
    static const uint32_t wave[] = {0u, 0u, 0u, 0u, 0x5u, 0x5u, 0u, 0u};
    uint32_t t;

    load_and_start(late, ARRAY_LEN(late), 0u);
    for (t = 0u; t < ARRAY_LEN(wave); ++t) {
        TEST_ASSERT_EQUAL_HEX32(wave[t], jet_scheduler_tick(&sched, t));
    }
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_scheduler_missed(&sched));
}

static void test_single_closing_edge_finishes_at_once(void)
{
    static const jet_edge_t only_off[] = {{0u, 0x0u}};

    load_and_start(only_off, 1u, 77u);
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 77u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
}

/* A longer maneuver: a symmetric bang-bang with uneven switch ticks. */
static const jet_edge_t maneuver[] = {
    {0u, 0x1u}, {37u, 0x0u}, {52u, 0x2u}, {131u, 0x0u}, {140u, 0x1u},
    {141u, 0x0u}, {150u, 0x2u}, {229u, 0x0u}, {244u, 0x1u}, {281u, 0x0u}
};
#define MANEUVER_SPAN 300u

/* Periodic mode: call tick at every tick, record the output. */
static void record_periodic(uint32_t start, uint32_t *wave)
{
    uint32_t t;

    load_and_start(maneuver, ARRAY_LEN(maneuver), start);
    for (t = 0u; t < MANEUVER_SPAN; ++t) {
        wave[t] = jet_scheduler_tick(&sched, start + t);
    }
}

/*
 * Timer-compare mode: tick is only called when the compare fires; between
 * fires the valves hold the last commanded mask. Returns the number of fires.
 */
static uint32_t record_timer_compare(uint32_t start, uint32_t *wave)
{
    uint32_t t;
    uint32_t at = 0u;
    uint32_t valves = 0u;
    uint32_t fires = 0u;

    load_and_start(maneuver, ARRAY_LEN(maneuver), start);
    for (t = 0u; t < MANEUVER_SPAN; ++t) {
        if (jet_scheduler_next_edge(&sched, &at) == JET_SCHED_OK && at == start + t) {
            valves = jet_scheduler_tick(&sched, at);
            ++fires;
        }
        wave[t] = valves;
    }
    return fires;
}

static void check_modes_agree(uint32_t start)
{
    uint32_t periodic[MANEUVER_SPAN];
    uint32_t compare[MANEUVER_SPAN];
    uint32_t fires;

    record_periodic(start, periodic);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
    fires = record_timer_compare(start, compare);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_UINT32(ARRAY_LEN(maneuver), fires);
    TEST_ASSERT_EQUAL_UINT32(0u, jet_scheduler_missed(&sched));
    TEST_ASSERT_EQUAL_UINT32_ARRAY(periodic, compare, MANEUVER_SPAN);
    /* Spot checks that the shared waveform is the table's. */
    TEST_ASSERT_EQUAL_HEX32(0x1u, periodic[36]);
    TEST_ASSERT_EQUAL_HEX32(0x0u, periodic[37]);
    TEST_ASSERT_EQUAL_HEX32(0x1u, periodic[140]);
    TEST_ASSERT_EQUAL_HEX32(0x0u, periodic[141]);
    TEST_ASSERT_EQUAL_HEX32(0x1u, periodic[280]);
    TEST_ASSERT_EQUAL_HEX32(0x0u, periodic[281]);
}

static void test_periodic_and_timer_compare_give_same_waveform(void)
{
    check_modes_agree(5000u);
}

static void test_periodic_and_timer_compare_agree_across_wrap(void)
{
    check_modes_agree(0xFFFFFF80u);
}

static void test_wrap_around_tick_by_tick(void)
{
    check_pattern_from(0xFFFFFFF0u + 0x8u); /* edges at 0xFFFFFFF8 .. 0x00000004 */
    check_pattern_from(0xFFFFFFF0u);
    check_pattern_from(0xFFFFFFFFu);
}

static void test_next_edge_wraps(void)
{
    /* Edges land at 0xFFFFFFFC, 0xFFFFFFFF, 0x00000001, 0x00000005, ... */
    static const uint32_t expect_at[] = {0xFFFFFFFCu, 0xFFFFFFFFu, 0x1u, 0x5u, 0x6u, 0x8u};
    uint32_t at = 0u;
    uint32_t i;

    load_and_start(pattern, ARRAY_LEN(pattern), 0xFFFFFFFCu);
    for (i = 0u; i < ARRAY_LEN(pattern); ++i) {
        TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_next_edge(&sched, &at));
        TEST_ASSERT_EQUAL_HEX32(expect_at[i], at);
        TEST_ASSERT_EQUAL_HEX32(pattern[i].mask, jet_scheduler_tick(&sched, at));
    }
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_RUNNING, jet_scheduler_next_edge(&sched, &at));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
}

static void test_abort_mid_pulse_closes_jets_at_once(void)
{
    uint32_t at = 0u;

    load_and_start(pattern, ARRAY_LEN(pattern), 100u);
    TEST_ASSERT_EQUAL_HEX32(0x3u, jet_scheduler_tick(&sched, 109u));
    jet_scheduler_abort(&sched);
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 110u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_RUNNING, jet_scheduler_next_edge(&sched, &at));
}

static void test_abort_when_not_running_keeps_state(void)
{
    jet_scheduler_abort(&sched);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    load_and_start(pattern, ARRAY_LEN(pattern), 0u);
    (void)jet_scheduler_tick(&sched, 20u);
    jet_scheduler_abort(&sched);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(&sched));
}

static void test_restart_after_done(void)
{
    check_pattern_from(0u);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&sched, 500u));
    TEST_ASSERT_EQUAL_HEX32(0x2u, jet_scheduler_tick(&sched, 500u + 11u)); /* skips 0, 3, 5, 9 */
    TEST_ASSERT_EQUAL_UINT32(4u, jet_scheduler_missed(&sched));
    TEST_ASSERT_EQUAL_HEX32(0x0u, jet_scheduler_tick(&sched, 500u + 20u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_UINT32(4u, jet_scheduler_missed(&sched));
    /* A restart replays the whole schedule and forgets the previous run. */
    check_pattern_from(0x12345678u);
}

static void test_restart_after_abort(void)
{
    uint32_t t;

    load_and_start(pattern, ARRAY_LEN(pattern), 40u);
    TEST_ASSERT_EQUAL_HEX32(0x2u, jet_scheduler_tick(&sched, 46u)); /* 0 and 3 skipped */
    TEST_ASSERT_EQUAL_UINT32(2u, jet_scheduler_missed(&sched));
    jet_scheduler_abort(&sched);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&sched, 60u));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_scheduler_missed(&sched));
    for (t = 0u; t < ARRAY_LEN(pattern_wave); ++t) {
        TEST_ASSERT_EQUAL_HEX32(pattern_wave[t], jet_scheduler_tick(&sched, 60u + t));
    }
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
}

static void test_missed_ticks_output_what_is_in_force_now(void)
{
    load_and_start(pattern, ARRAY_LEN(pattern), 0u);
    TEST_ASSERT_EQUAL_HEX32(0x1u, jet_scheduler_tick(&sched, 0u));
    /* 0 -> 6: edge 3 (off) was never seen, edge 5 is now in force. */
    TEST_ASSERT_EQUAL_HEX32(0x2u, jet_scheduler_tick(&sched, 6u));
    TEST_ASSERT_EQUAL_UINT32(1u, jet_scheduler_missed(&sched));
    /* Landing exactly on an edge puts it in force: not missed. */
    TEST_ASSERT_EQUAL_HEX32(0x3u, jet_scheduler_tick(&sched, 9u));
    TEST_ASSERT_EQUAL_UINT32(1u, jet_scheduler_missed(&sched));
    /* 9 -> 40: edge 10 never seen; the closing edge 12 ends the run. */
    TEST_ASSERT_EQUAL_HEX32(0x0u, jet_scheduler_tick(&sched, 40u));
    TEST_ASSERT_EQUAL_UINT32(2u, jet_scheduler_missed(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
}

static void test_whole_maneuver_missed_in_one_call(void)
{
    load_and_start(pattern, ARRAY_LEN(pattern), 0xFFFFFFFAu);
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 0xFFFFFFFAu + 1000u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_UINT32(ARRAY_LEN(pattern) - 1u, jet_scheduler_missed(&sched));
}

static void test_stale_now_changes_nothing(void)
{
    load_and_start(pattern, ARRAY_LEN(pattern), 1000u);
    /* Before the start (elapsed wraps to >= 2^31): nothing yet in force. */
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 999u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_RUNNING, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0x2u, jet_scheduler_tick(&sched, 1006u));
    /* Back in time: the scheduler never moves backwards. */
    TEST_ASSERT_EQUAL_HEX32(0x2u, jet_scheduler_tick(&sched, 1001u));
    TEST_ASSERT_EQUAL_HEX32(0x2u, jet_scheduler_tick(&sched, 500u));
    TEST_ASSERT_EQUAL_HEX32(0x3u, jet_scheduler_tick(&sched, 1009u));
    TEST_ASSERT_EQUAL_UINT32(2u, jet_scheduler_missed(&sched));
}

/*
 * The last edge reached late: a schedule of the longest duration, whose end
 * is passed by one call 1, 256, ... ticks late, up to the documented slack
 * (2^30), and from a start just before the counter wraps. Every such call
 * ends the maneuver: DONE, jets closed, never RUNNING with jets open.
 */
static void test_last_edge_reached_late_ends_the_maneuver(void)
{
    static const jet_edge_t longest[] = {{0u, 0x1u}, {JET_SCHED_MAX_TICK, 0u}};
    static const uint32_t late[] = {0u, 1u, 256u, 65536u, 0x10000000u, JET_SCHED_LATE_SLACK};
    static const uint32_t starts[] = {0u, 1000u, 0xFFFFFF00u, 0x80000000u};
    uint32_t i;
    uint32_t k;

    TEST_ASSERT_EQUAL_UINT32(0x3FFFFFFFu, JET_SCHED_MAX_TICK); /* 2^30 - 1 */
    TEST_ASSERT_EQUAL_UINT32(0x40000000u, JET_SCHED_LATE_SLACK);
    for (k = 0u; k < ARRAY_LEN(starts); ++k) {
        for (i = 0u; i < ARRAY_LEN(late); ++i) {
            char msg[64];
            snprintf(msg, sizeof msg, "start %lu, %lu ticks late", (unsigned long)starts[k],
                     (unsigned long)late[i]);
            load_and_start(longest, ARRAY_LEN(longest), starts[k]);
            TEST_ASSERT_EQUAL_HEX32_MESSAGE(0x1u, jet_scheduler_tick(&sched, starts[k]), msg);
            TEST_ASSERT_EQUAL_HEX32_MESSAGE(0u, jet_scheduler_tick(&sched, starts[k] + JET_SCHED_MAX_TICK + late[i]), msg);
            TEST_ASSERT_EQUAL_INT_MESSAGE(JET_SCHED_DONE, jet_scheduler_state(&sched), msg);
            TEST_ASSERT_EQUAL_HEX32_MESSAGE(0u, jet_scheduler_tick(&sched, starts[k] + 5u), msg);
        }
    }
}

/* A duration that leaves no slack for lateness (here 0x7FFFFF00) is refused. */
static void test_schedule_without_slack_for_lateness_is_refused(void)
{
    static const jet_edge_t no_slack[] = {{0u, 0x1u}, {0x7FFFFF00u, 0u}};
    static const jet_edge_t just_over[] = {{0u, 0x1u}, {JET_SCHED_MAX_TICK + 1u, 0u}};

    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES, jet_scheduler_load(&sched, view(no_slack, 2u)));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES, jet_scheduler_load(&sched, view(just_over, 2u)));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_LOADED, jet_scheduler_start(&sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 0x7FFFFF00u + 256u));
}

static void test_bad_edge_lists_rejected(void)
{
    static const jet_edge_t equal_ticks[] = {{0u, 1u}, {4u, 2u}, {4u, 0u}};
    static const jet_edge_t decreasing[] = {{5u, 1u}, {2u, 0u}};
    static const jet_edge_t last_open[] = {{0u, 1u}, {4u, 0u}, {9u, 2u}};
    static const jet_edge_t too_long[] = {{0u, 1u}, {JET_SCHED_MAX_TICK + 1u, 0u}};
    static const jet_edge_t longest[] = {{0u, 1u}, {JET_SCHED_MAX_TICK, 0u}};

    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES, jet_scheduler_load(&sched, view(pattern, 0u)));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES, jet_scheduler_load(&sched, view(NULL, 0u)));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES,
                          jet_scheduler_load(&sched, view(equal_ticks, ARRAY_LEN(equal_ticks))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES,
                          jet_scheduler_load(&sched, view(decreasing, ARRAY_LEN(decreasing))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES,
                          jet_scheduler_load(&sched, view(last_open, ARRAY_LEN(last_open))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES,
                          jet_scheduler_load(&sched, view(too_long, ARRAY_LEN(too_long))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK,
                          jet_scheduler_load(&sched, view(longest, ARRAY_LEN(longest))));
}

static void test_rejected_load_leaves_nothing_loaded(void)
{
    static const jet_edge_t last_open[] = {{0u, 1u}, {9u, 2u}};

    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load(&sched, view(pattern, ARRAY_LEN(pattern))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BAD_EDGES,
                          jet_scheduler_load(&sched, view(last_open, ARRAY_LEN(last_open))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_LOADED, jet_scheduler_start(&sched, 0u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 0u));
}

static void test_start_without_load_refused(void)
{
    uint32_t at = 0u;

    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_LOADED, jet_scheduler_start(&sched, 0u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_RUNNING, jet_scheduler_next_edge(&sched, &at));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 0u));
}

static void test_load_or_start_while_running_refused_and_jets_closed(void)
{
    load_and_start(pattern, ARRAY_LEN(pattern), 0u);
    TEST_ASSERT_EQUAL_HEX32(0x1u, jet_scheduler_tick(&sched, 1u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BUSY, jet_scheduler_load(&sched, view(maneuver, ARRAY_LEN(maneuver))));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));

    /* The refused load did not replace the schedule: a restart plays `pattern`. */
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(0x2u, jet_scheduler_tick(&sched, 5u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_BUSY, jet_scheduler_start(&sched, 5u));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
}

static void test_load_after_done_or_abort_goes_idle(void)
{
    check_pattern_from(0u);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load(&sched, view(maneuver, ARRAY_LEN(maneuver))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    load_and_start(pattern, ARRAY_LEN(pattern), 0u);
    jet_scheduler_abort(&sched);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load(&sched, view(pattern, ARRAY_LEN(pattern))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
}

static void test_null_arguments(void)
{
    uint32_t at = 0xABCDu;

    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NULL, jet_scheduler_init(NULL));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NULL, jet_scheduler_load(NULL, view(pattern, ARRAY_LEN(pattern))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NULL, jet_scheduler_load(&sched, view(NULL, 3u)));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NULL, jet_scheduler_start(NULL, 0u));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(NULL, 0u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NULL, jet_scheduler_next_edge(NULL, &at));
    TEST_ASSERT_EQUAL_HEX32(0xABCDu, at);
    jet_scheduler_abort(NULL);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(NULL));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(NULL));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_scheduler_missed(NULL));

    load_and_start(pattern, ARRAY_LEN(pattern), 0u);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NULL, jet_scheduler_next_edge(&sched, NULL));
}

/* A granted schedule starts only with its grant, and not once revoked. */
static void test_granted_schedule_starts_only_with_its_grant(void)
{
    uint32_t grant = 7u;
    uint32_t other = 7u;
    uint32_t at = 0u;

    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load_granted(&sched, view(pattern, ARRAY_LEN(pattern)), &grant));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_GRANTED, jet_scheduler_start(&sched, 0u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_GRANTED, jet_scheduler_start_granted(&sched, 0u, &other));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NULL, jet_scheduler_start_granted(&sched, 0u, NULL));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 0u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start_granted(&sched, 100u, &grant));
    TEST_ASSERT_EQUAL_HEX32(0x1u, jet_scheduler_tick(&sched, 100u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_next_edge(&sched, &at));
    /* revoked mid-pulse: the next tick closes the jets and aborts */
    grant = 8u;
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_GRANTED, jet_scheduler_next_edge(&sched, &at));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 101u));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_GRANTED, jet_scheduler_start_granted(&sched, 200u, &grant));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 205u));
    /* a plain load has no grant */
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load(&sched, view(pattern, ARRAY_LEN(pattern))));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_GRANTED, jet_scheduler_start_granted(&sched, 0u, &grant));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&sched, 0u));
}

static void test_unload_closes_jets_and_leaves_nothing_to_start(void)
{
    load_and_start(pattern, ARRAY_LEN(pattern), 0u);
    TEST_ASSERT_EQUAL_HEX32(0x1u, jet_scheduler_tick(&sched, 0u));
    jet_scheduler_unload(&sched);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_mask(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_E_NOT_LOADED, jet_scheduler_start(&sched, 10u));
    TEST_ASSERT_EQUAL_HEX32(0u, jet_scheduler_tick(&sched, 10u));
    setUp();
    jet_scheduler_unload(&sched);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_IDLE, jet_scheduler_state(&sched));
    jet_scheduler_unload(NULL);
}

/* ------------------------------------------------------------------------ */
/* Randomized check against a reference model.                              */
/* ------------------------------------------------------------------------ */

#define RAND_SCHEDULES 4000u
#define RAND_MAX_EDGES 16u
#define RAND_MAX_CALLS 400u

static uint32_t rng_state;

/* What the random runs exercised; checked so the test cannot go hollow. */
static struct {
    uint32_t missed_edges;
    uint32_t aborts;
    uint32_t restarts;
    uint32_t stale_calls;
    uint32_t timer_calls;
    uint32_t wrapped_runs;
} seen_cases;

/* xorshift32: deterministic, so a failure reproduces from the printed case. */
static uint32_t rng(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

static uint32_t rng_below(uint32_t n)
{
    return rng() % n;
}

/*
 * The reference: the contract of jet_scheduler.h restated as simply as
 * possible, with a linear scan from the first edge on every call and a flag
 * per edge recording whether any call saw it in force.
 */
typedef struct {
    const jet_edge_t *edge;
    uint32_t count;
    uint32_t start;
    uint32_t reached; /* edges come due so far; the one in force is reached - 1 */
    int running;
    int aborted;
    uint8_t seen[RAND_MAX_EDGES];
} ref_model_t;

static void ref_start(ref_model_t *m, uint32_t now)
{
    uint32_t i;

    m->start = now;
    m->reached = 0u;
    m->running = 1;
    m->aborted = 0;
    for (i = 0u; i < m->count; ++i) {
        m->seen[i] = 0u;
    }
}

static void ref_tick(ref_model_t *m, uint32_t now)
{
    uint32_t elapsed = now - m->start;
    uint32_t due = 0u;
    uint32_t i;

    if (!m->running || elapsed >= 0x80000000u) {
        return;
    }
    for (i = 0u; i < m->count; ++i) {
        if (m->edge[i].tick <= elapsed) {
            due = i + 1u;
        }
    }
    if (due > m->reached) {
        m->reached = due;
        m->seen[due - 1u] = 1u;
        if (due == m->count) {
            m->running = 0;
        }
    }
}

static uint32_t ref_mask(const ref_model_t *m)
{
    return (m->running && m->reached > 0u) ? m->edge[m->reached - 1u].mask : 0u;
}

static uint32_t ref_missed(const ref_model_t *m)
{
    uint32_t n = 0u;
    uint32_t i;

    for (i = 0u; i + 1u < m->reached; ++i) {
        if (!m->seen[i]) {
            ++n;
        }
    }
    return n;
}

static jet_sched_state_t ref_state(const ref_model_t *m)
{
    if (m->running) {
        return JET_SCHED_RUNNING;
    }
    return m->aborted ? JET_SCHED_ABORTED : JET_SCHED_DONE;
}

static uint32_t random_schedule(jet_edge_t *edge)
{
    uint32_t n = 1u + rng_below(RAND_MAX_EDGES);
    uint32_t tick = rng_below(4u) == 0u ? rng_below(6u) : 0u;
    uint32_t i;

    for (i = 0u; i < n; ++i) {
        edge[i].tick = tick;
        /* Sparse masks, with repeats and zeros, as real schedules have. */
        edge[i].mask = rng_below(3u) == 0u ? 0u : (rng() & 0xFu);
        tick += rng_below(8u) == 0u ? 1u + rng_below(5000u) : 1u + rng_below(6u);
    }
    edge[n - 1u].mask = 0u;
    return n;
}

static uint32_t random_start(void)
{
    /* Half the runs start just before the counter wraps. */
    return rng_below(2u) == 0u ? 0xFFFFFFFFu - rng_below(64u) : rng();
}

static uint32_t random_step(void)
{
    switch (rng_below(6u)) {
    case 0: return 0u;                      /* the same tick again */
    case 1: return 1u + rng_below(40u);     /* missed a few */
    case 2: return rng_below(3000u);        /* missed many */
    default: return 1u;                     /* the ordinary periodic tick */
    }
}

static void describe(char *buf, size_t len, uint32_t schedule, uint32_t call, const char *what)
{
    snprintf(buf, len, "schedule %lu call %lu: %s",
             (unsigned long)schedule, (unsigned long)call, what);
}

static void check_against_model(const ref_model_t *m, uint32_t schedule, uint32_t call)
{
    char msg[96];
    uint32_t at = 0u;
    jet_sched_status_t st = jet_scheduler_next_edge(&sched, &at);

    describe(msg, sizeof msg, schedule, call, "mask");
    TEST_ASSERT_EQUAL_HEX32_MESSAGE(ref_mask(m), jet_scheduler_mask(&sched), msg);
    describe(msg, sizeof msg, schedule, call, "state");
    TEST_ASSERT_EQUAL_INT_MESSAGE(ref_state(m), jet_scheduler_state(&sched), msg);
    describe(msg, sizeof msg, schedule, call, "missed");
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(ref_missed(m), jet_scheduler_missed(&sched), msg);
    describe(msg, sizeof msg, schedule, call, "next edge");
    if (m->running) {
        TEST_ASSERT_EQUAL_INT_MESSAGE(JET_SCHED_OK, st, msg);
        TEST_ASSERT_EQUAL_HEX32_MESSAGE(m->start + m->edge[m->reached].tick, at, msg);
    } else {
        TEST_ASSERT_EQUAL_INT_MESSAGE(JET_SCHED_E_NOT_RUNNING, st, msg);
    }
}

/* One random call: mostly ticks forward, sometimes stale, timer-driven, abort or restart. */
static void random_call(ref_model_t *m, uint32_t *now)
{
    uint32_t r = rng_below(100u);
    uint32_t at = 0u;
    uint32_t mask;

    if (r < 70u) {
        *now += random_step();
    } else if (r < 78u) {
        *now -= rng_below(50u); /* stale: a late or reordered call */
        ++seen_cases.stale_calls;
    } else if (r < 93u) {
        if (jet_scheduler_next_edge(&sched, &at) == JET_SCHED_OK) {
            *now = at;
            ++seen_cases.timer_calls;
        }
    } else if (r < 96u) {
        jet_scheduler_abort(&sched);
        if (m->running) {
            m->running = 0;
            m->aborted = 1;
            ++seen_cases.aborts;
        }
        return;
    } else {
        if (!m->running) {
            ++seen_cases.restarts;
            *now += rng_below(10u);
            TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&sched, *now));
            ref_start(m, *now);
        }
        return;
    }
    mask = jet_scheduler_tick(&sched, *now);
    ref_tick(m, *now);
    TEST_ASSERT_EQUAL_HEX32(ref_mask(m), mask);
}

static void test_random_schedules_match_reference_model(void)
{
    jet_edge_t edge[RAND_MAX_EDGES];
    ref_model_t m;
    uint32_t k;
    uint32_t call;
    uint32_t now;

    rng_state = 0x6A657473u; /* "jets" */
    for (k = 0u; k < RAND_SCHEDULES; ++k) {
        m.count = random_schedule(edge);
        m.edge = edge;
        now = random_start();
        if (now > 0xFFFFFFFFu - edge[m.count - 1u].tick) {
            ++seen_cases.wrapped_runs;
        }
        load_and_start(edge, m.count, now);
        ref_start(&m, now);
        check_against_model(&m, k, 0u);
        for (call = 1u; call <= RAND_MAX_CALLS; ++call) {
            random_call(&m, &now);
            check_against_model(&m, k, call);
        }
        /* Make sure every run is also followed to its end. */
        if (jet_scheduler_state(&sched) == JET_SCHED_RUNNING) {
            now = m.start + edge[m.count - 1u].tick;
            (void)jet_scheduler_tick(&sched, now);
            ref_tick(&m, now);
            check_against_model(&m, k, call);
            TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&sched));
        }
        seen_cases.missed_edges += jet_scheduler_missed(&sched);
    }
    TEST_ASSERT_TRUE(seen_cases.missed_edges > 1000u);
    TEST_ASSERT_TRUE(seen_cases.aborts > 1000u);
    TEST_ASSERT_TRUE(seen_cases.restarts > 1000u);
    TEST_ASSERT_TRUE(seen_cases.stale_calls > 1000u);
    TEST_ASSERT_TRUE(seen_cases.timer_calls > 1000u);
    TEST_ASSERT_TRUE(seen_cases.wrapped_runs > 500u);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_tick_by_tick_reproduces_edges);
    RUN_TEST(test_mask_is_zero_before_a_late_first_edge);
    RUN_TEST(test_single_closing_edge_finishes_at_once);
    RUN_TEST(test_periodic_and_timer_compare_give_same_waveform);
    RUN_TEST(test_periodic_and_timer_compare_agree_across_wrap);
    RUN_TEST(test_wrap_around_tick_by_tick);
    RUN_TEST(test_next_edge_wraps);
    RUN_TEST(test_abort_mid_pulse_closes_jets_at_once);
    RUN_TEST(test_abort_when_not_running_keeps_state);
    RUN_TEST(test_restart_after_done);
    RUN_TEST(test_restart_after_abort);
    RUN_TEST(test_missed_ticks_output_what_is_in_force_now);
    RUN_TEST(test_whole_maneuver_missed_in_one_call);
    RUN_TEST(test_stale_now_changes_nothing);
    RUN_TEST(test_last_edge_reached_late_ends_the_maneuver);
    RUN_TEST(test_schedule_without_slack_for_lateness_is_refused);
    RUN_TEST(test_bad_edge_lists_rejected);
    RUN_TEST(test_rejected_load_leaves_nothing_loaded);
    RUN_TEST(test_start_without_load_refused);
    RUN_TEST(test_load_or_start_while_running_refused_and_jets_closed);
    RUN_TEST(test_load_after_done_or_abort_goes_idle);
    RUN_TEST(test_null_arguments);
    RUN_TEST(test_granted_schedule_starts_only_with_its_grant);
    RUN_TEST(test_unload_closes_jets_and_leaves_nothing_to_start);
    RUN_TEST(test_random_schedules_match_reference_model);
    return UNITY_END();
}

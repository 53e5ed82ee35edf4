/*
 * test_store_faults.c - power loss at every write of the table store.
 *
 * firmware/jet_table_store.c is compiled into this test with
 * JET_TABLE_FAULT_INJECTION: after every write to the store it calls
 * jet_table_fault_point(), defined here. A run with a budget of k cuts the
 * power (longjmp) at the k-th such point, as a reset would stop the
 * processor between two writes. The store is the retained memory: what it
 * holds then is what the next boot finds. The scheduler is ordinary RAM:
 * lost. The floor's non-volatile copy is a variable written by the test's
 * hook, with a fault point before and after its one write.
 *
 * For every k, from the first write until the sequence completes:
 *   stage -> (validate) -> activate, revert, and abort-and-replace during a
 *   maneuver; then the reset: jet_scheduler_init, jet_table_store_recover.
 * Checked each time: exactly the old or the new table is active, intact,
 * and plays from jet_table_start; the floor (in the store and in NVM) is at
 * least the active version; a new uplink (a higher version) goes through.
 * A second power cut during the recovery itself, at each of its points,
 * must leave the same choice.
 */
#include <setjmp.h>
#include <stdio.h>
#include <string.h>

#include "unity.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "jet_table_vectors.h"

static jet_table_store_t store; /* "retained memory" */
static jet_scheduler_t sched;   /* ordinary RAM */
static uint32_t nvm_floor;      /* the floor's non-volatile copy */

static jmp_buf power_cut;
static long budget = -1; /* fault points left before the cut; negative: no cut */
static unsigned long points; /* fault points passed since the budget was set */

void jet_table_fault_point(void);

void jet_table_fault_point(void)
{
    ++points;
    if (budget >= 0 && budget-- == 0) {
        longjmp(power_cut, 1);
    }
}

static int nvm_read(void *ctx, uint32_t *floor)
{
    (void)ctx;
    *floor = nvm_floor;
    return 0;
}

static int nvm_write(void *ctx, uint32_t floor)
{
    (void)ctx;
    jet_table_fault_point(); /* cut before the NVM write */
    nvm_floor = floor;
    jet_table_fault_point(); /* cut after it, before the store has heard back */
    return 0;
}

static jet_table_hooks_t hooks;

static const jet_vector_t *vector(const char *name)
{
    const jet_vector_t *v = jet_vector_named(name);
    TEST_ASSERT_NOT_NULL_MESSAGE(v, name);
    return v;
}

static uint8_t img_new[JET_TABLE_IMAGE_MAX];
static uint8_t img_next[JET_TABLE_IMAGE_MAX];

void setUp(void)
{
    budget = -1;
    memset(&hooks, 0, sizeof hooks);
    hooks.floor_read = nvm_read;
    hooks.floor_write = nvm_write;
    nvm_floor = 0u;
    memset(&store, 0, sizeof store);
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_store_init_hooks(&store, &jet_vector_limits, &hooks));
}

void tearDown(void)
{
    budget = -1;
}

/* Base_v4 active (no cuts). */
static void old_table_active(void)
{
    const jet_vector_t *b = vector("base_v4");
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_stage(&store, b->bytes, b->len));
    TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_activate(&store, &sched));
}

typedef enum { SEQ_STAGE_ACTIVATE, SEQ_ABORT_AND_REPLACE, SEQ_REVERT } sequence_t;

/* The operations a cut interrupts; returns only if no cut came. */
static void run_sequence(sequence_t seq, size_t n_new)
{
    switch (seq) {
    case SEQ_STAGE_ACTIVATE:
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_stage(&store, img_new, n_new));
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_activate(&store, &sched));
        break;
    case SEQ_ABORT_AND_REPLACE:
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_stage(&store, img_new, n_new));
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_activate_abort(&store, &sched));
        break;
    default:
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_revert(&store, &sched));
        break;
    }
}

/* After the reset and recovery: old or new active, playable, floor sound. */
static uint32_t check_after_reset(uint32_t old_version, uint32_t new_version, const char *msg)
{
    const uint32_t active = jet_table_active_version(&store);
    const jet_edges_t e = jet_table_active_edges(&store);

    TEST_ASSERT_TRUE_MESSAGE(active == old_version || active == new_version, msg);
    TEST_ASSERT_EQUAL_INT_MESSAGE(JET_TABLE_OK, jet_table_check_active(&store), msg);
    TEST_ASSERT_TRUE_MESSAGE(jet_table_version_floor(&store) >= active, msg);
    TEST_ASSERT_TRUE_MESSAGE(nvm_floor >= active, msg);
    TEST_ASSERT_TRUE_MESSAGE(jet_table_version_floor(&store) >= nvm_floor, msg);
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(0u, jet_table_staged_version(&store), msg);
    TEST_ASSERT_EQUAL_INT_MESSAGE(JET_TABLE_OK, jet_table_start(&store, &sched, 7u), msg);
    TEST_ASSERT_EQUAL_HEX32_MESSAGE(e.edge[0].mask, jet_scheduler_tick(&sched, 7u + e.edge[0].tick), msg);
    jet_scheduler_abort(&sched);
    return active;
}

/* Power cut at the k-th write of `seq`, for every k; optionally a second cut in the recovery. */
static void cut_everywhere(sequence_t seq, int cut_recovery_too)
{
    const size_t n_new = jet_vector_valid_as(5u, img_new, sizeof img_new);
    const size_t n_next = jet_vector_valid_as(9u, img_next, sizeof img_next);
    uint32_t old_version = 4u;
    uint32_t new_version = 5u;
    volatile long k;
    volatile int outcomes_old = 0;
    volatile int outcomes_new = 0;
    volatile int flips = 0; /* changes of outcome from one k to the next */
    volatile uint32_t last = 0u;
    volatile long cuts = 0;

    for (k = 0;; ++k) {
        volatile int completed = 0;
        volatile long k2;
        char msg[96];

        setUp();
        old_table_active();
        if (seq == SEQ_REVERT) {
            /* v5 active, v4 previous: the revert brings v4 back */
            TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_stage(&store, img_new, n_new));
            TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_activate(&store, &sched));
            old_version = 5u;
            new_version = 4u;
        }
        if (seq == SEQ_ABORT_AND_REPLACE) {
            TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
            (void)jet_scheduler_tick(&sched, 3u);
        }
        budget = k;
        points = 0u;
        if (setjmp(power_cut) == 0) {
            run_sequence(seq, n_new);
            completed = 1;
        }
        budget = -1;
        if (completed) {
            TEST_ASSERT_TRUE(k > 0);
            TEST_ASSERT_EQUAL_UINT32(new_version, jet_table_active_version(&store));
            break;
        }
        ++cuts;
        /* The reset. Optionally the power fails again during the recovery, at each of its points. */
        for (k2 = cut_recovery_too ? 0 : -1;; ++k2) {
            jet_table_store_t before;
            volatile int recovered = 0;
            memcpy(&before, &store, sizeof store);
            TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
            budget = k2;
            if (setjmp(power_cut) == 0) {
                TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_store_recover(&store, &jet_vector_limits, &hooks));
                recovered = 1;
            }
            budget = -1;
            if (!recovered) {
                /* cut during recovery: boot again and recover (the store is as the cut left it) */
                TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_store_recover(&store, &jet_vector_limits, &hooks));
            }
            (void)snprintf(msg, sizeof msg, "sequence %d, cut at write %ld, recovery cut %ld", (int)seq,
                           (long)k, (long)k2);
            {
                const uint32_t survived = check_after_reset(old_version, new_version, msg);
                if (survived == old_version) {
                    ++outcomes_old;
                } else {
                    ++outcomes_new;
                }
                if (k2 <= 0 && last != 0u && survived != last) {
                    ++flips;
                }
                if (k2 <= 0) {
                    last = survived;
                }
            }
            if (recovered || k2 < 0) {
                break;
            }
            memcpy(&store, &before, sizeof store); /* the same first cut, the next recovery cut */
        }
        /* Whatever survived, ground's next uplink (a higher version) is accepted. */
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_stage(&store, img_next, n_next));
        TEST_ASSERT_EQUAL_INT(JET_TABLE_OK, jet_table_activate(&store, &sched));
        TEST_ASSERT_EQUAL_UINT32(9u, jet_table_active_version(&store));
    }
    /* Every write was cut at. Before the commit the old table survives, after
     * it the new one: one change of outcome, at the one word that commits
     * (a revert writes only the grant word before it, so it has two cuts). */
    TEST_ASSERT_TRUE(outcomes_new > 0);
    TEST_ASSERT_TRUE(outcomes_old > 0);
    TEST_ASSERT_EQUAL_INT(1, flips);
    if (seq != SEQ_REVERT) {
        TEST_ASSERT_TRUE(cuts >= (long)vector("valid")->edge_count + 3);
    } else {
        TEST_ASSERT_EQUAL_INT(2, (int)cuts);
    }
}

static void test_power_cut_at_every_write_of_stage_and_activate(void)
{
    cut_everywhere(SEQ_STAGE_ACTIVATE, 0);
}

static void test_power_cut_at_every_write_of_abort_and_replace(void)
{
    cut_everywhere(SEQ_ABORT_AND_REPLACE, 0);
}

static void test_power_cut_at_every_write_of_revert(void)
{
    cut_everywhere(SEQ_REVERT, 0);
}

static void test_power_cut_again_during_recovery(void)
{
    cut_everywhere(SEQ_STAGE_ACTIVATE, 1);
    cut_everywhere(SEQ_REVERT, 1);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_power_cut_at_every_write_of_stage_and_activate);
    RUN_TEST(test_power_cut_at_every_write_of_abort_and_replace);
    RUN_TEST(test_power_cut_at_every_write_of_revert);
    RUN_TEST(test_power_cut_again_during_recovery);
    return UNITY_END();
}

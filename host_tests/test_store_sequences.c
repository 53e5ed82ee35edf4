/*
 * test_store_sequences.c - the property of fuzz/store_sequence.h on a fixed
 * set of pseudo-random sequences: no edge of a table that failed validation
 * is ever played, whatever the calls, upsets and power cuts. The same driver
 * runs as a libFuzzer target (fuzz/fuzz_store.c, many more sequences).
 */
#include <stdio.h>

#include "unity.h"
#include "store_sequence.h"

#define SEQUENCES 3000u
#define MAX_OPS 400u

static uint32_t rng = 0x2545F491u;

static uint32_t xorshift32(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

void setUp(void)
{
}

void tearDown(void)
{
}

static void test_random_sequences_never_play_a_refused_table(void)
{
    static uint8_t ops[MAX_OPS];
    char why[200];
    char msg[260];
    uint32_t n;

    for (n = 0u; n < SEQUENCES; ++n) {
        const uint32_t len = 1u + xorshift32() % MAX_OPS;
        uint32_t i;
        for (i = 0u; i < len; ++i) {
            ops[i] = (uint8_t)(xorshift32() >> 24);
        }
        if (store_sequence_run(ops, len, why, sizeof why) != 0) {
            (void)snprintf(msg, sizeof msg, "sequence %lu: %s", (unsigned long)n, why);
            TEST_FAIL_MESSAGE(msg);
        }
    }
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_random_sequences_never_play_a_refused_table);
    return UNITY_END();
}

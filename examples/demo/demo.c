/*
 * demo.c - play the schedule generated for examples/paper_case1_robust.toml
 * through the jetshape scheduler, one call per tick as a periodic ISR would,
 * and print the jet timeline: every tick at which the valve mask changes.
 *
 * Built by `make demo` against build/demo/pc1r_table.c (prefix "pc1r" is
 * [output].prefix of that spec).
 */
#include <stdint.h>
#include <stdio.h>
#include "jet_scheduler.h"
#include "pc1r_config.h"
#include "pc1r_table.h"

static void print_jets(uint32_t mask)
{
    int any = 0;
#define PRINT_JET(name, bit, side)                          \
    if ((mask >> (bit)) & 1u) {                             \
        printf("%s%s(%s)", any ? " " : "", #name, #side);   \
        any = 1;                                            \
    }
    PC1R_JET_LIST(PRINT_JET)
#undef PRINT_JET
    printf("%s\n", any ? "" : "all closed");
}

int main(void)
{
    jet_scheduler_t s;
    uint32_t k;
    uint32_t last = 0xFFFFFFFFu;

    if (jet_scheduler_init(&s) != JET_SCHED_OK || jet_scheduler_load(&s, pc1r_edges) != JET_SCHED_OK ||
        jet_scheduler_start(&s, 0u) != JET_SCHED_OK) {
        fprintf(stderr, "demo: the scheduler refused the table\n");
        return 1;
    }
    printf("jet timeline at %u Hz (tick 0 = first valve command)\n", (unsigned)PC1R_TICK_RATE_HZ);
    printf("    tick    time (s)  open jets\n");
    for (k = 0u; k <= PC1R_DURATION_TICKS; ++k) {
        const uint32_t mask = jet_scheduler_tick(&s, k);
        if (mask != last) {
            printf("%8lu  %10.3f  ", (unsigned long)k, (double)k / (double)PC1R_TICK_RATE_HZ);
            print_jets(mask);
            last = mask;
        }
    }
    printf("state %s after %lu ticks, %lu edges missed\n",
           jet_scheduler_state(&s) == JET_SCHED_DONE ? "DONE" : "NOT DONE",
           (unsigned long)PC1R_DURATION_TICKS, (unsigned long)jet_scheduler_missed(&s));
    return jet_scheduler_state(&s) == JET_SCHED_DONE ? 0 : 1;
}

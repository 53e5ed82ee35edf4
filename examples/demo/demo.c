/*
 * demo.c - play the schedule generated for examples/paper_case1_robust.toml
 * through the jetshape table store and scheduler, one call per tick as a
 * periodic ISR would, and print the jet timeline: every tick at which the
 * valve mask changes.
 *
 * Built by `make demo` against build/demo/pc1r_table.c (prefix "pc1r" is
 * [output].prefix of that spec). The table goes through the store first
 * (examples/firmware/example_store.h): validated, activated, and started with
 * jet_table_start(), which refuses a table whose CRC no longer matches.
 */
#include <stdint.h>
#include <stdio.h>
#include "example_store.h"
#include "jet_scheduler.h"
#include "jet_table.h"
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
    static jet_table_store_t store;
    jet_scheduler_t s;
    jet_table_status_t st = JET_TABLE_E_SCHEDULER;
    uint32_t k;
    uint32_t last = 0xFFFFFFFFu;

    if (jet_scheduler_init(&s) == JET_SCHED_OK) {
        st = example_store_load(&store, &s);
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_start(&store, &s, 0u);
    }
    if (st != JET_TABLE_OK) {
        fprintf(stderr, "demo: the table was refused: %s\n", jet_table_status_name(st));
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

/*
 * tick_driver.c - play one generated schedule through the scheduler, one
 * jet_scheduler_tick() call per tick from tick 0 to two ticks past the last
 * edge, as a periodic ISR would. bench/scheduler.py runs it under callgrind
 * and attributes the instructions of call k to tick k.
 *
 * The generated table is chosen at compile time (its prefix differs per spec):
 *   -DTABLE_H='"pc1r_table.h"' -DTABLE_EDGES=pc1r_edges
 * Prints the edge ticks, one per line, so the caller can tell edge ticks
 * from the ticks between edges.
 */
#include <stdint.h>
#include <stdio.h>
#include "jet_scheduler.h"
#include TABLE_H

int main(void)
{
    jet_scheduler_t s;
    uint32_t k;
    uint32_t i;
    uint32_t masks = 0u;
    const uint32_t last = TABLE_EDGES.edge[TABLE_EDGES.count - 1u].tick;

    if (jet_scheduler_init(&s) != JET_SCHED_OK || jet_scheduler_load(&s, TABLE_EDGES) != JET_SCHED_OK ||
        jet_scheduler_start(&s, 0u) != JET_SCHED_OK) {
        fprintf(stderr, "tick_driver: the scheduler refused the table\n");
        return 1;
    }
    for (k = 0u; k <= last + 2u; ++k) {
        masks ^= jet_scheduler_tick(&s, k); /* used, so the calls cannot be dropped */
    }
    for (i = 0u; i < TABLE_EDGES.count; ++i) {
        printf("%lu\n", (unsigned long)TABLE_EDGES.edge[i].tick);
    }
    return (jet_scheduler_state(&s) == JET_SCHED_DONE && jet_scheduler_missed(&s) == 0u && masks != 0xFFFFFFFFu) ? 0 : 1;
}

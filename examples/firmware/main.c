/*
 * main.c - jetshape example firmware: plays the schedule that
 * jetshape_add_table() generates at build time from
 * examples/paper_case1_robust.toml (prefix "pc1r", its [output] prefix), then
 * re-solves it on board for a changed plant. Built for the Arm MPS2 board with
 * the AN386 image (Cortex-M4F, run under qemu-system-arm -M mps2-an386) or for
 * the host (fw_board.h says how the two boards differ).
 *
 *   - the table goes through the table store first (examples/firmware/example_store.h):
 *     encoded, validated against the on-board limits, activated, and started
 *     with jet_table_start(), which refuses a table whose CRC no longer
 *     matches; main() scrubs it (jet_table_scrub) after every tick, which
 *     would abort the maneuver, jets closed, if its RAM were corrupted;
 *   - the board ticks at the table's rate (PC1R_TICK_RATE_HZ); each tick,
 *     fw_tick() calls jet_scheduler_tick() with a tick counter, drives the
 *     "valves" with the mask it returns, and queues every edge the scheduler
 *     passes (tick since the maneuver start, mask);
 *   - main() waits for ticks and prints each queued edge right after its
 *     tick (on the board through semihosting), as
 *         edge tick=<ticks since start> mask=0x<8 hex digits>
 *     (I/O stays out of the interrupt handler), then a summary line;
 *   - then it re-solves the switch times on board (pc1r_resolve.h) for the
 *     flexible frequency 25 % higher and the move scaled by 1/1.25^2, and
 *     prints them as
 *         resolve x<i>=<value, %.17g>
 *     For this undamped plant that change is time scaled by 1/1.25 (t -> t/s
 *     multiplies every frequency by s and the rigid move by 1/s^2), so the
 *     times must be the spec's own switch times divided by 1.25: run-example
 *     checks them against manifest.json;
 *   - main()'s return value is the exit status (on the board, QEMU's):
 *         0  maneuver DONE, no missed edge, every edge reported, re-solve OK
 *         1  the store or the scheduler refused the table, or the board cannot make the rate
 *         2  edges missed (jet_scheduler_missed() > 0)
 *         3  not DONE within one second (of ticks) after the duration
 *         4  the edge queue overflowed, or the edge count is not the table's
 *         5  the scrub found the active table corrupted (maneuver aborted)
 *         6  the re-solve failed
 *
 * The tick path is integer-only; no heap (printf's own buffer aside).
 */
#include <stdint.h>
#include <stdio.h>

#include "example_store.h"
#include "fw_board.h"
#include "jet_resolve.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "pc1r_config.h"
#include "pc1r_resolve.h"
#include "pc1r_table.h"

/* Give up this many ticks (one second) after the maneuver should have ended. */
#define FW_TIMEOUT_TICKS (PC1R_DURATION_TICKS + PC1R_TICK_RATE_HZ)

/* Edges queued by the tick handler for main() to print. Single producer
 * (the handler writes `head`), single consumer (main writes `tail`). */
#define FW_QUEUE_SIZE 64u /* power of two */

typedef struct {
    uint32_t tick;
    uint32_t mask;
} fw_event_t;

static jet_scheduler_t fw_sched;
/* On a real board the store sits in memory that survives a reset, and the
 * boot calls jet_table_store_recover() on it (docs/table-format.md). */
static jet_table_store_t fw_store;
static volatile fw_event_t fw_queue[FW_QUEUE_SIZE];
static volatile uint32_t fw_head;     /* events written (handler) */
static volatile uint32_t fw_tail;     /* events printed (main) */
static volatile uint32_t fw_overflow; /* events dropped: queue full */
static volatile uint32_t fw_now;      /* tick the next interrupt processes */
static volatile uint32_t fw_start;    /* absolute tick of the maneuver start */

/* The valve command register of a real board; here only a variable. */
static volatile uint32_t fw_valves;

/* The on-board re-solve (see the top of this file): frequency scale of the
 * flexible mode and displacement scale 1/FW_RESOLVE_SCALE^2. */
#define FW_RESOLVE_SCALE 1.25
static pc1r_resolve_work_t fw_resolve_work; /* static: no heap, no big stack frame */

/* Called by the board once per tick (fw_board.h). */
void fw_tick(void)
{
    const uint32_t now = fw_now;
    uint32_t at = 0u;
    /* the edge is due when `now` is at or after it: within the scheduler's
     * "now or later" window (JET_SCHED_MAX_TICK + JET_SCHED_LATE_SLACK) */
    const int edge_due = jet_scheduler_next_edge(&fw_sched, &at) == JET_SCHED_OK &&
                         (uint32_t)(now - at) <= JET_SCHED_MAX_TICK + JET_SCHED_LATE_SLACK;

    fw_valves = jet_scheduler_tick(&fw_sched, now);
    if (edge_due) {
        /* The edge at `at` has been passed (if calls had skipped ticks, the
         * later ones too: jet_scheduler_missed() counts those). */
        const uint32_t head = fw_head;
        if (head - fw_tail < FW_QUEUE_SIZE) {
            fw_queue[head % FW_QUEUE_SIZE].tick = at - fw_start;
            fw_queue[head % FW_QUEUE_SIZE].mask = fw_valves;
            fw_head = head + 1u;
        } else {
            fw_overflow = fw_overflow + 1u;
        }
    }
    fw_now = now + 1u;
}

/* Print the queued edges; returns how many. */
static uint32_t drain(void)
{
    uint32_t n = 0u;

    while (fw_tail != fw_head) {
        const uint32_t tail = fw_tail;
        printf("edge tick=%lu mask=0x%08lx\n", (unsigned long)fw_queue[tail % FW_QUEUE_SIZE].tick,
               (unsigned long)fw_queue[tail % FW_QUEUE_SIZE].mask);
        fw_tail = tail + 1u;
        ++n;
    }
    return n;
}

/* Re-solve for the changed plant and print the new switch times; 0 on success. */
static int resolve(void)
{
    const pc1r_real_t freq_scale[PC1R_RESOLVE_N_FLEX] = { FW_RESOLVE_SCALE };
    pc1r_resolve_result_t result;
    jet_resolve_status_t st;
    uint32_t i;

    st = pc1r_resolve_solve(freq_scale, 1.0 / (FW_RESOLVE_SCALE * FW_RESOLVE_SCALE), &fw_resolve_work, &result);
    printf("resolve: frequency x%.2f, move x%.4f: %s after %lu iterations, residual %.3g\n", FW_RESOLVE_SCALE,
           1.0 / (FW_RESOLVE_SCALE * FW_RESOLVE_SCALE), jet_resolve_status_name(st),
           (unsigned long)result.iterations, (double)result.residual);
    if (st != JET_RESOLVE_OK) {
        return 1;
    }
    for (i = 0u; i < result.n_x; ++i) {
        printf("resolve x%lu=%.17g\n", (unsigned long)i, (double)result.x[i]);
    }
    return 0;
}

int main(void)
{
    uint32_t reported = 0u;
    uint32_t missed;
    jet_sched_state_t state;
    jet_table_status_t st = JET_TABLE_E_SCHEDULER;
    int corrupted = 0;
    int status;

    printf("jetshape example firmware: pc1r, %lu edges, %lu ticks at %lu Hz\n", (unsigned long)PC1R_EDGE_COUNT,
           (unsigned long)PC1R_DURATION_TICKS, (unsigned long)PC1R_TICK_RATE_HZ);

    /* The maneuver starts at tick 0, the first tick: its edge at tick 0
     * takes effect one tick period after the ticks start. */
    fw_now = 0u;
    fw_start = 0u;
    if (jet_scheduler_init(&fw_sched) == JET_SCHED_OK) {
        st = example_store_load(&fw_store, &fw_sched);
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_start(&fw_store, &fw_sched, fw_start);
    }
    if (st != JET_TABLE_OK) {
        printf("error: the table was refused: %s\n", jet_table_status_name(st));
        return 1;
    }
    if (fw_board_start_ticks(PC1R_TICK_RATE_HZ) != 0) {
        printf("error: the board cannot tick at %lu Hz\n", (unsigned long)PC1R_TICK_RATE_HZ);
        return 1;
    }

    /* Bounded: every tick advances fw_now, and the loop ends at
     * FW_TIMEOUT_TICKS at the latest. A wait after the last check only waits
     * for the next tick, which comes. */
    while (jet_scheduler_state(&fw_sched) == JET_SCHED_RUNNING && fw_now <= FW_TIMEOUT_TICKS) {
        fw_board_wait();
        reported += drain();
        /* Outside the tick handler: a corrupted table is never played on. The
         * handler may preempt this; its tick then sees ABORTED at the latest
         * on its next call, and commands the jets closed. */
        if (jet_table_scrub(&fw_store, &fw_sched) != JET_TABLE_OK) {
            corrupted = 1;
        }
    }
    fw_board_stop_ticks();
    if (jet_scheduler_state(&fw_sched) == JET_SCHED_RUNNING) {
        jet_scheduler_abort(&fw_sched); /* jets closed */
        fw_valves = 0u;
    }
    reported += drain();

    state = jet_scheduler_state(&fw_sched);
    missed = jet_scheduler_missed(&fw_sched);
    if (corrupted) {
        status = 5;
    } else if (state != JET_SCHED_DONE) {
        status = 3;
    } else if (missed != 0u) {
        status = 2;
    } else if (fw_overflow != 0u || reported != PC1R_EDGE_COUNT) {
        status = 4;
    } else {
        status = 0;
    }
    if (status == 0 && resolve() != 0) {
        status = 6;
    }
    printf("done: state %s after %lu ticks, %lu edges reported, %lu missed, %lu dropped; exit %d\n",
           state == JET_SCHED_DONE ? "DONE" : "NOT DONE", (unsigned long)fw_now,
           (unsigned long)reported, (unsigned long)missed, (unsigned long)fw_overflow, status);
    return status;
}

/*
 * main.c - jetshape example firmware for the Arm MPS2 board with the AN386
 * image (Cortex-M4F), run under qemu-system-arm -M mps2-an386.
 *
 * Plays the schedule that jetshape_add_table() generates at build time from
 * examples/paper_case1_robust.toml (prefix "pc1r", its [output] prefix):
 *
 *   - the table goes through the table store first (examples/example_store.h):
 *     encoded, validated against the on-board limits, activated, and started
 *     with jet_table_start(), which refuses a table whose CRC no longer
 *     matches; main() scrubs it (jet_table_scrub) after every interrupt,
 *     which would abort the maneuver, jets closed, if its RAM were corrupted;
 *   - SysTick interrupts at the table's tick rate (PC1R_TICK_RATE_HZ), clocked
 *     from the core clock (fw_board.h);
 *   - its handler calls jet_scheduler_tick() once per interrupt with a tick
 *     counter, drives the "valves" with the mask it returns, and queues every
 *     edge the scheduler passes (tick since the maneuver start, mask);
 *   - main() waits for interrupts (wfi) and prints each queued edge through
 *     semihosting right after its tick, as
 *         edge tick=<ticks since start> mask=0x<8 hex digits>
 *     (I/O stays out of the interrupt handler), then a summary line;
 *   - main()'s return value is QEMU's exit status (firmware/target):
 *         0  maneuver DONE, no missed edge, every edge reported
 *         1  the store or the scheduler refused the table
 *         2  edges missed (jet_scheduler_missed() > 0)
 *         3  not DONE within one second (of ticks) after the duration
 *         4  the edge queue overflowed, or the edge count is not the table's
 *         5  the scrub found the active table corrupted (maneuver aborted)
 *
 * The tick path is integer-only; no heap (printf's own buffer aside, newlib).
 */
#include <stdint.h>
#include <stdio.h>

#include "example_store.h"
#include "fw_board.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "pc1r_config.h"
#include "pc1r_table.h"

/* SysTick: count the core clock, one interrupt per scheduler tick. */
#define FW_SYSTICK_RELOAD (FW_CPU_CLOCK_HZ / PC1R_TICK_RATE_HZ - 1u)

#if (FW_CPU_CLOCK_HZ % PC1R_TICK_RATE_HZ) != 0u
#error "the tick rate does not divide the core clock: SysTick would drift"
#endif
#if (FW_CPU_CLOCK_HZ / PC1R_TICK_RATE_HZ) < 2u || (FW_CPU_CLOCK_HZ / PC1R_TICK_RATE_HZ - 1u) > FW_SYST_RVR_MAX
#error "SysTick's 24-bit reload cannot make the table's tick rate from this core clock"
#endif

/* Give up this many ticks (one second) after the maneuver should have ended. */
#define FW_TIMEOUT_TICKS (PC1R_DURATION_TICKS + PC1R_TICK_RATE_HZ)

/* Edges queued by the SysTick handler for main() to print. Single producer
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

/* Replaces the weak default of firmware/target/jet_startup.c. */
void jet_target_systick_handler(void)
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

static void systick_start(void)
{
    FW_SYST_CSR = 0u;
    FW_SYST_RVR = FW_SYSTICK_RELOAD;
    FW_SYST_CVR = 0u; /* any write clears the counter */
    FW_SYST_CSR = FW_SYST_CSR_CLKSOURCE | FW_SYST_CSR_TICKINT | FW_SYST_CSR_ENABLE;
}

static void systick_stop(void)
{
    FW_SYST_CSR = 0u;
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

int main(void)
{
    uint32_t reported = 0u;
    uint32_t missed;
    jet_sched_state_t state;
    jet_table_status_t st = JET_TABLE_E_SCHEDULER;
    int corrupted = 0;
    int status;

    printf("jetshape example firmware: pc1r, %lu edges, %lu ticks at %lu Hz; "
           "SysTick from the %lu Hz core clock, reload %lu\n",
           (unsigned long)PC1R_EDGE_COUNT, (unsigned long)PC1R_DURATION_TICKS,
           (unsigned long)PC1R_TICK_RATE_HZ, (unsigned long)FW_CPU_CLOCK_HZ,
           (unsigned long)FW_SYSTICK_RELOAD);

    /* The maneuver starts at tick 0, the first interrupt: its edge at tick 0
     * takes effect one tick period after SysTick is enabled. */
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
    systick_start();

    /* Bounded: the handler advances fw_now every tick, and the loop ends at
     * FW_TIMEOUT_TICKS at the latest. A wfi after the last check only waits
     * for the next SysTick interrupt, which comes. */
    while (jet_scheduler_state(&fw_sched) == JET_SCHED_RUNNING && fw_now <= FW_TIMEOUT_TICKS) {
        __asm__ volatile("wfi" ::: "memory");
        reported += drain();
        /* Outside the interrupt: a corrupted table is never played on. The
         * handler may preempt this; its tick then sees ABORTED at the latest
         * on its next call, and commands the jets closed. */
        if (jet_table_scrub(&fw_store, &fw_sched) == JET_TABLE_E_CORRUPT) {
            corrupted = 1;
        }
    }
    systick_stop();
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
    printf("done: state %s after %lu ticks, %lu edges reported, %lu missed, %lu dropped; exit %d\n",
           state == JET_SCHED_DONE ? "DONE" : "NOT DONE", (unsigned long)fw_now,
           (unsigned long)reported, (unsigned long)missed, (unsigned long)fw_overflow, status);
    return status;
}

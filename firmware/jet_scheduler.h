/*
 * jet_scheduler.h - integer-only pulse scheduler.
 *
 * The scheduler plays one schedule (a list of jet edges, see jet_edge.h)
 * against a free-running 32-bit tick counter. It never owns the edges: the
 * caller (normally the table module, jet_table.h) keeps them alive and
 * unchanged while the scheduler is RUNNING.
 *
 * Two ways to drive it, giving the same valve waveform:
 *   periodic:      call jet_scheduler_tick(s, now) every tick; it returns the
 *                  jet mask in force at `now`.
 *   timer-compare: call jet_scheduler_next_edge(s, &at) and program a timer
 *                  compare for `at`; in its ISR call jet_scheduler_tick(s, at)
 *                  and drive the valves with the mask it returns.
 * jet_scheduler_start() fires nothing itself: the first edge (at `now` itself
 * when its tick is 0) takes effect at the first jet_scheduler_tick() call at
 * or after it. In timer-compare mode, call jet_scheduler_next_edge() right
 * after starting; if `at` is not in the future, call jet_scheduler_tick()
 * at once.
 *
 * Time: `now` is an absolute tick of a counter that wraps at 2^32; elapsed
 * time is (now - start) modulo 2^32, so a maneuver may span the wrap. An
 * elapsed time of 2^31 or more is read as a `now` from before the start (a
 * reordered call), and so is any `now` before the edge in force: such a
 * call changes nothing and returns the mask in force. The scheduler never
 * moves backwards. A schedule's duration (its last edge's tick) is at most
 * JET_SCHED_MAX_TICK = 2^30 - 1, half of that window, so the rest of it is
 * slack for lateness: a call that reaches the last edge up to
 * JET_SCHED_LATE_SLACK (2^30) ticks late still ends the maneuver (DONE, jets
 * closed). Call it at least once every 2^30 ticks while RUNNING.
 *
 * Missed ticks: if calls skip ticks, jet_scheduler_tick still returns what
 * should be in force at `now`, and every edge passed over without having been
 * in force at any call is counted in jet_scheduler_missed(). The count is
 * reset by jet_scheduler_start() and jet_scheduler_load(). Cost: one call
 * passes at most the remaining edges; over a maneuver each edge is passed
 * once, so the tick path is amortized O(1).
 *
 * Errors: every failing call returns a status other than JET_SCHED_OK and
 * leaves the output mask at 0 (all jets closed):
 *   - a load or start attempted while RUNNING is refused (JET_SCHED_E_BUSY)
 *     and aborts the running maneuver, because it means the caller has lost
 *     track of what the jets are doing;
 *   - a rejected load leaves no schedule loaded, so a caller that ignores
 *     the status cannot start the previous schedule by mistake;
 *   - the read-only queries (next_edge, state, mask, missed) change nothing;
 *     with a NULL scheduler they report IDLE and 0.
 *
 * Grants. The table store (jet_table.h) loads the scheduler with
 * jet_scheduler_load_granted(), naming a grant word it owns, and starts it
 * only after re-validating the table (jet_table_start). Such a schedule:
 *   - is never started by jet_scheduler_start() (JET_SCHED_E_NOT_GRANTED,
 *     jets closed): only jet_scheduler_start_granted() with the same grant
 *     word starts it, which the store calls right after validating;
 *   - is revoked when the store changes its grant word (it does on every
 *     failed check of its active table, on recovery and on every load): the
 *     next tick of a RUNNING revoked schedule closes the jets and aborts it,
 *     and it can never be started again.
 * So firmware that ignores a store's status cannot play the table that was
 * refused. A schedule loaded with jet_scheduler_load() has no grant and is
 * the caller's own responsibility.
 */
#ifndef JET_SCHEDULER_H
#define JET_SCHEDULER_H

#include <stdint.h>
#include "jet_constants.h"
#include "jet_edge.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest tick a valid schedule's last edge may have (2^30 - 1), and how
 * late a call may reach it (2^30 ticks): both from jet_constants.h. */
#define JET_SCHED_MAX_TICK JET_MAX_TICK
#define JET_SCHED_LATE_SLACK JET_LATE_SLACK

typedef enum {
    JET_SCHED_IDLE = 0, /* no maneuver running: a schedule may be loaded */
    JET_SCHED_RUNNING,  /* started, last edge not yet reached */
    JET_SCHED_DONE,     /* last edge reached: all jets closed */
    JET_SCHED_ABORTED   /* jet_scheduler_abort() or a BUSY error: all jets closed */
} jet_sched_state_t;

typedef enum {
    JET_SCHED_OK = 0,
    JET_SCHED_E_NULL,        /* a pointer argument (or edges.edge with count > 0) was NULL */
    JET_SCHED_E_BAD_EDGES,   /* empty, not strictly increasing, last mask not 0, or last tick > JET_SCHED_MAX_TICK */
    JET_SCHED_E_BUSY,        /* load or start while RUNNING (the maneuver is aborted) */
    JET_SCHED_E_NOT_LOADED,  /* start without a loaded schedule */
    JET_SCHED_E_NOT_RUNNING, /* next-edge query when nothing is running */
    JET_SCHED_E_NOT_GRANTED  /* start of a granted schedule without its grant, or revoked */
} jet_sched_status_t;

/* Caller-allocated; treat as opaque. */
typedef struct {
    jet_edges_t edges;  /* count 0: nothing loaded */
    uint32_t start;     /* absolute tick of maneuver start */
    uint32_t next;      /* index of the next edge not yet in force */
    uint32_t mask;      /* jet mask in force */
    uint32_t missed;    /* edges skipped without ever being in force */
    const uint32_t *grant; /* the grant word of the store that loaded it, or NULL */
    uint32_t granted;      /* the grant word's value at the load */
    jet_sched_state_t state;
} jet_scheduler_t;

/* IDLE, nothing loaded, mask 0. */
jet_sched_status_t jet_scheduler_init(jet_scheduler_t *s);
/* Only when not RUNNING; validates structure (see JET_SCHED_E_BAD_EDGES).
 * State becomes IDLE, mask 0, missed 0; on failure nothing stays loaded. */
jet_sched_status_t jet_scheduler_load(jet_scheduler_t *s, jet_edges_t edges);
/* As jet_scheduler_load, and the schedule is granted by the word at `grant`
 * (its current value): for the table store. */
jet_sched_status_t jet_scheduler_load_granted(jet_scheduler_t *s, jet_edges_t edges,
                                              const uint32_t *grant);
/* Start the loaded schedule at absolute tick `now` (from IDLE, DONE or
 * ABORTED); a granted schedule gives JET_SCHED_E_NOT_GRANTED. */
jet_sched_status_t jet_scheduler_start(jet_scheduler_t *s, uint32_t now);
/* Start a schedule granted by `grant` and not revoked since: for the table store. */
jet_sched_status_t jet_scheduler_start_granted(jet_scheduler_t *s, uint32_t now,
                                               const uint32_t *grant);
/* Close all jets and forget the schedule: RUNNING becomes ABORTED, other
 * states stay; nothing can be started until a new load. */
void jet_scheduler_unload(jet_scheduler_t *s);
/* Advance to `now`; returns the jet mask in force (0 unless RUNNING). */
uint32_t jet_scheduler_tick(jet_scheduler_t *s, uint32_t now);
/* Absolute tick (start + edge tick, mod 2^32) of the next edge to fire; only while RUNNING. */
jet_sched_status_t jet_scheduler_next_edge(const jet_scheduler_t *s, uint32_t *at);
/* Close all jets at once; state becomes ABORTED (no-op when not RUNNING except mask 0). */
void jet_scheduler_abort(jet_scheduler_t *s);
jet_sched_state_t jet_scheduler_state(const jet_scheduler_t *s);
uint32_t jet_scheduler_mask(const jet_scheduler_t *s);
uint32_t jet_scheduler_missed(const jet_scheduler_t *s);

#ifdef __cplusplus
}
#endif

#endif /* JET_SCHEDULER_H */

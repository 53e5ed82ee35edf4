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

/**
 * @brief Set a scheduler up: IDLE, nothing loaded, mask 0.
 *
 * @param[out] s  The scheduler (caller-allocated); NULL gives JET_SCHED_E_NULL.
 * @retval JET_SCHED_OK      s is IDLE with nothing loaded.
 * @retval JET_SCHED_E_NULL  s is NULL.
 * @par Assumptions
 *     None: this is the first call on a scheduler. It forgets a loaded schedule and any grant.
 * @par ISR and reentrancy
 *     O(1), no loop. Writes *s: not while another context (e.g. the tick ISR) uses s.
 */
jet_sched_status_t jet_scheduler_init(jet_scheduler_t *s);

/**
 * @brief Load a schedule the caller owns (no grant).
 *
 * Only when not RUNNING; validates structure (see JET_SCHED_E_BAD_EDGES).
 * State becomes IDLE, mask 0, missed 0; on failure nothing stays loaded.
 * Do not load a table store's edges this way: jet_table_activate does.
 *
 * @param[in,out] s      The scheduler; NULL gives JET_SCHED_E_NULL.
 * @param[in]     edges  The schedule (ticks since the start); edges.edge NULL only with count 0
 *                       (which is refused as empty). Not copied: kept alive and unchanged while loaded.
 * @retval JET_SCHED_OK           loaded, IDLE.
 * @retval JET_SCHED_E_NULL       s is NULL, or edges.edge is NULL with a count above 0.
 * @retval JET_SCHED_E_BAD_EDGES  empty, ticks not strictly increasing, last tick above
 *                                JET_SCHED_MAX_TICK or last mask not 0; nothing loaded.
 * @retval JET_SCHED_E_BUSY       s is RUNNING: refused, and the maneuver is aborted (jets closed).
 * @par Assumptions
 *     jet_scheduler_init(s) was called.
 * @par ISR and reentrancy
 *     O(edges.count) validation: call from a task, not the tick ISR. Writes *s: not while another
 *     context uses s.
 */
jet_sched_status_t jet_scheduler_load(jet_scheduler_t *s, jet_edges_t edges);

/**
 * @brief Load a schedule granted by a store's grant word (for the table store).
 *
 * As jet_scheduler_load, and the schedule is granted by the word at `grant`
 * (its current value is remembered): only jet_scheduler_start_granted() with
 * that word starts it, and a change of the word revokes it.
 *
 * @param[in,out] s      The scheduler; NULL gives JET_SCHED_E_NULL.
 * @param[in]     edges  As for jet_scheduler_load.
 * @param[in]     grant  The grant word; must outlive the load. NULL: no grant (as jet_scheduler_load).
 * @retval JET_SCHED_OK           loaded, IDLE, granted.
 * @retval JET_SCHED_E_NULL       s is NULL, or edges.edge is NULL with a count above 0.
 * @retval JET_SCHED_E_BAD_EDGES  the schedule fails validation (as jet_scheduler_load); nothing loaded.
 * @retval JET_SCHED_E_BUSY       s is RUNNING: refused, and the maneuver is aborted (jets closed).
 * @par Assumptions
 *     jet_scheduler_init(s) was called. Firmware calls the table store, which calls this.
 * @par ISR and reentrancy
 *     As jet_scheduler_load: O(edges.count), not from the tick ISR, not concurrently on one s.
 */
jet_sched_status_t jet_scheduler_load_granted(jet_scheduler_t *s, jet_edges_t edges,
                                              const uint32_t *grant);

/**
 * @brief Start the loaded (ungranted) schedule at absolute tick `now`.
 *
 * From IDLE, DONE or ABORTED (from DONE or ABORTED it replays from the first
 * edge); resets the missed count. Fires nothing itself: the first edge takes
 * effect at the first jet_scheduler_tick() at or after `now`.
 *
 * @param[in,out] s    The scheduler; NULL gives JET_SCHED_E_NULL.
 * @param[in]     now  Absolute tick (free-running 32-bit counter, wraps) the maneuver starts at.
 * @retval JET_SCHED_OK            RUNNING from `now`.
 * @retval JET_SCHED_E_NULL        s is NULL.
 * @retval JET_SCHED_E_BUSY        s is RUNNING: refused, and the maneuver is aborted (jets closed).
 * @retval JET_SCHED_E_NOT_LOADED  no valid schedule is loaded (mask 0).
 * @retval JET_SCHED_E_NOT_GRANTED the schedule is a store's (granted): start it with
 *                                 jet_table_start (mask 0).
 * @par Assumptions
 *     A schedule was loaded with jet_scheduler_load().
 * @par ISR and reentrancy
 *     O(1), no loop; may be called from an ISR, but not concurrently with another call on s.
 */
jet_sched_status_t jet_scheduler_start(jet_scheduler_t *s, uint32_t now);

/**
 * @brief Start a schedule granted by `grant` and not revoked since (for the table store).
 *
 * @param[in,out] s      The scheduler; NULL gives JET_SCHED_E_NULL.
 * @param[in]     now    Absolute tick the maneuver starts at.
 * @param[in]     grant  The grant word the schedule was loaded with; NULL gives JET_SCHED_E_NULL.
 * @retval JET_SCHED_OK            RUNNING from `now`.
 * @retval JET_SCHED_E_NULL        s or grant is NULL.
 * @retval JET_SCHED_E_BUSY        s is RUNNING: refused, and the maneuver is aborted (jets closed).
 * @retval JET_SCHED_E_NOT_LOADED  no valid schedule is loaded (mask 0).
 * @retval JET_SCHED_E_NOT_GRANTED the schedule was not loaded with this word, or the word has
 *                                 changed since (revoked; mask 0).
 * @par Assumptions
 *     Loaded with jet_scheduler_load_granted(s, edges, grant). Firmware calls jet_table_start.
 * @par ISR and reentrancy
 *     O(1), no loop; not concurrently with another call on s.
 */
jet_sched_status_t jet_scheduler_start_granted(jet_scheduler_t *s, uint32_t now,
                                               const uint32_t *grant);

/**
 * @brief Close all jets and forget the schedule.
 *
 * RUNNING becomes ABORTED, other states stay; nothing can be started until a
 * new load. Does nothing with a NULL s.
 *
 * @param[in,out] s  The scheduler; NULL allowed (no effect).
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(1), no loop; ISR-safe, but not concurrently with another call on s.
 */
void jet_scheduler_unload(jet_scheduler_t *s);

/**
 * @brief Advance to `now` and say which jets must be open.
 *
 * Applies every edge due at `now` (the elapsed time is (now - start) mod
 * 2^32; a `now` from before the start or before the edge in force changes
 * nothing); edges passed over without being in force are counted in
 * jet_scheduler_missed(). Reaching the last edge ends the maneuver (DONE).
 * A revoked granted schedule is aborted here (jets closed).
 *
 * @param[in,out] s    The scheduler; NULL allowed (returns 0).
 * @param[in]     now  Absolute tick of the free-running counter (or the timer-compare value).
 * @return The jet mask in force at `now` (bit j set: jet j open); 0 unless RUNNING.
 * @par Assumptions
 *     While RUNNING, called at least once every 2^30 ticks (JET_SCHED_LATE_SLACK).
 * @par ISR and reentrancy
 *     ISR-safe: yes, integers only, no blocking; amortized O(1) (each edge is passed once per
 *     maneuver), one call at most O(edges left). Not reentrant for one s: call it from one
 *     context (the tick or compare ISR) and keep other calls on s out of that ISR's way.
 */
uint32_t jet_scheduler_tick(jet_scheduler_t *s, uint32_t now);

/**
 * @brief Absolute tick of the next edge to fire (for timer-compare driving).
 *
 * @param[in]  s   The scheduler; NULL gives JET_SCHED_E_NULL.
 * @param[out] at  start + the next edge's tick, mod 2^32; written only on JET_SCHED_OK.
 * @retval JET_SCHED_OK            *at holds the next edge's tick.
 * @retval JET_SCHED_E_NULL        s or at is NULL.
 * @retval JET_SCHED_E_NOT_RUNNING s is not RUNNING.
 * @retval JET_SCHED_E_NOT_GRANTED the running schedule's grant was revoked (the next tick aborts it).
 * @par Assumptions
 *     s was started. If `at` is not in the future, call jet_scheduler_tick(s, at) at once.
 * @par ISR and reentrancy
 *     O(1), read-only; ISR-safe.
 */
jet_sched_status_t jet_scheduler_next_edge(const jet_scheduler_t *s, uint32_t *at);

/**
 * @brief Close all jets at once.
 *
 * RUNNING becomes ABORTED; in any other state only the mask is set to 0.
 *
 * @param[in,out] s  The scheduler; NULL allowed (no effect).
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(1), no loop; ISR-safe (e.g. from a fault handler), but not concurrently with another
 *     call on s.
 */
void jet_scheduler_abort(jet_scheduler_t *s);

/**
 * @brief The scheduler's state.
 *
 * @param[in] s  The scheduler; NULL allowed (JET_SCHED_IDLE).
 * @return IDLE, RUNNING, DONE or ABORTED.
 * @par Assumptions
 *     jet_scheduler_init(s) was called.
 * @par ISR and reentrancy
 *     O(1), read-only; ISR-safe.
 */
jet_sched_state_t jet_scheduler_state(const jet_scheduler_t *s);

/**
 * @brief The jet mask in force after the last call.
 *
 * @param[in] s  The scheduler; NULL allowed (0).
 * @return Bit j set: jet j open; 0 unless RUNNING.
 * @par Assumptions
 *     jet_scheduler_init(s) was called.
 * @par ISR and reentrancy
 *     O(1), read-only; ISR-safe.
 */
uint32_t jet_scheduler_mask(const jet_scheduler_t *s);

/**
 * @brief Edges passed over without ever being in force, this maneuver.
 *
 * Reset by jet_scheduler_start() and by a load.
 *
 * @param[in] s  The scheduler; NULL allowed (0).
 * @return The count of missed edges.
 * @par Assumptions
 *     jet_scheduler_init(s) was called.
 * @par ISR and reentrancy
 *     O(1), read-only; ISR-safe.
 */
uint32_t jet_scheduler_missed(const jet_scheduler_t *s);

#ifdef __cplusplus
}
#endif

#endif /* JET_SCHEDULER_H */

/*
 * jet_resolve.h - the precision-independent half of the on-board re-solver
 * (docs/resolve.md): its statuses, and the integer step from commanded
 * transition ticks to scheduler edges with the valve rules checked.
 *
 * The generated <prefix>_resolve.c (one per spec, float or double as the
 * spec's [onboard] says) solves for the new switch times, rounds them to
 * ticks with the nearest rule of docs/quantization.md and calls
 * jet_resolve_build_edges(); the edges then go through jet_table_encode()
 * and jet_table_validate() before anything can be staged.
 *
 * Nothing here commands a jet or touches a table store: a failing re-solve
 * leaves the active table and what the scheduler plays as they were.
 */
#ifndef JET_RESOLVE_H
#define JET_RESOLVE_H

#include <stdint.h>
#include "jet_constants.h"
#include "jet_edge.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bound on the transitions of one schedule (two per pulse of each side). */
#define JET_RESOLVE_MAX_TRANSITIONS 64u

/*
 * The solver core (jet_lu.h, jet_newton.h; either precision): bounds of its
 * loops, and the workspace it needs for n unknowns, so that a header can
 * size a struct without choosing a real type.
 */
#define JET_RESOLVE_MAX_N 64u              /* unknowns of one square system */
#define JET_NEWTON_MAX_ITERATIONS 200u     /* Newton steps of one solve */
#define JET_NEWTON_WORK_REALS(n) ((n) * (n) + 4u * (n)) /* Jacobian/LU, F, trial z, trial F, step */
#define JET_NEWTON_WORK_INDICES(n) (n)                  /* LU pivots */

/*
 * Statuses, from jet_constants.h (generated from the generator's constants
 * module, so the Python side cannot drift): JET_RESOLVE_OK = 0, then the
 * errors in a fixed order; a new status is appended. jet_resolve_status_name()
 * gives the name without the "JET_RESOLVE_" prefix ("OK", "E_ENVELOPE", ...).
 */
#define JET_RESOLVE_ENUM_ENTRY_(name) JET_RESOLVE_##name,
typedef enum {
    JET_RESOLVE_STATUS_LIST(JET_RESOLVE_ENUM_ENTRY_)
    JET_RESOLVE_STATUS_COUNT /* not a status: the number of statuses */
} jet_resolve_status_t;
#undef JET_RESOLVE_ENUM_ENTRY_

/* One commanded change of a side's jets. side 0: positive jets, 1: negative. */
typedef struct {
    int64_t tick;  /* may be out of range on input; checked */
    uint8_t side;
    uint8_t opens;
} jet_resolve_transition_t;

/**
 * @brief The name of a re-solver status without its "JET_RESOLVE_" prefix.
 *
 * @param[in] status  Any value; one outside the enum is allowed.
 * @return "OK", "E_ENVELOPE", ...; "E_UNKNOWN" outside the enum. A static string.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(1), no state; reentrant and ISR-safe.
 */
const char *jet_resolve_status_name(jet_resolve_status_t status);

/**
 * @brief Scheduler edges from commanded transitions, with the valve rules checked.
 *
 * Rules: 1 <= n <= JET_RESOLVE_MAX_TRANSITIONS; every tick in 0 ..
 * JET_SCHED_MAX_TICK (2^30 - 1); each side's transitions strictly
 * increasing in tick and alternating open, close, ending closed; pulses at
 * least min_on ticks, gaps at least min_off ticks; the first edge at tick
 * 0, the last closing every jet. Transitions of one tick make one edge.
 * Sorts `tr` in place (by tick, stable). Integers only.
 *
 * @param[in,out] tr             n transitions (tick, side 0 positive / 1 negative, opens); sorted
 *                               in place. NULL gives JET_RESOLVE_E_NULL.
 * @param[in]     n              Transitions at tr.
 * @param[in]     positive_mask  Jets opened by side 0.
 * @param[in]     negative_mask  Jets opened by side 1.
 * @param[in]     min_on         Shortest pulse of one jet, ticks.
 * @param[in]     min_off        Shortest gap between two pulses of one jet, ticks.
 * @param[out]    edge           cap edges of room; NULL gives JET_RESOLVE_E_NULL.
 * @param[in]     cap            Edges of room at edge (n + 1 always suffices).
 * @param[out]    count          Edges written; 0 on failure. NULL gives JET_RESOLVE_E_NULL.
 * @retval JET_RESOLVE_OK          *count edges at edge form a valid schedule.
 * @retval JET_RESOLVE_E_NULL      tr, edge or count is NULL.
 * @retval JET_RESOLVE_E_QUANTIZE  a rule above fails, or more edges than cap.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(n^2) sort plus O(32 n), n <= 64, no shared state: reentrant for distinct buffers. Not for
 *     the tick ISR.
 */
jet_resolve_status_t jet_resolve_build_edges(jet_resolve_transition_t *tr, uint32_t n,
                                             uint32_t positive_mask, uint32_t negative_mask,
                                             uint32_t min_on, uint32_t min_off,
                                             jet_edge_t *edge, uint32_t cap, uint32_t *count);

#ifdef __cplusplus
}
#endif

#endif /* JET_RESOLVE_H */

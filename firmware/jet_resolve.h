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

/* "OK", "E_ENVELOPE", ...; "E_UNKNOWN" outside the enum. */
const char *jet_resolve_status_name(jet_resolve_status_t status);

/*
 * Edges from `n` transitions (n <= JET_RESOLVE_MAX_TRANSITIONS): every tick
 * in 0 .. JET_SCHED_MAX_TICK (2^30 - 1), each side's transitions strictly
 * increasing in tick and alternating open, close, pulses at least min_on ticks, gaps at least
 * min_off ticks, the first edge at tick 0, the last closing every jet.
 * Sorts `tr` in place (by tick, stable). Returns E_QUANTIZE when a rule
 * fails, E_NULL for NULL pointers; writes *count edges (<= cap) on success.
 */
jet_resolve_status_t jet_resolve_build_edges(jet_resolve_transition_t *tr, uint32_t n,
                                             uint32_t positive_mask, uint32_t negative_mask,
                                             uint32_t min_on, uint32_t min_off,
                                             jet_edge_t *edge, uint32_t cap, uint32_t *count);

#ifdef __cplusplus
}
#endif

#endif /* JET_RESOLVE_H */

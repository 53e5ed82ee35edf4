/*
 * jet_pulse.h - the minimum on/off rule of the valves, once for the runtime.
 *
 * A jet's pulse (open to close) lasts at least min_on ticks; the gap between
 * two pulses of one jet (close to the next open) at least min_off. A jet's
 * first pulse needs no gap before it; a jet staying open across a mask
 * change is one pulse; pulses and gaps of exactly the minimum are valid.
 *
 * The table validator (rules 18e/18f of docs/table-format.md) and the
 * re-solver's edge builder (jet_resolve.c) both feed their edges through
 * jet_pulse_step(). Its Python twin is generator/jetshape/schedule/pulses.py; the
 * differential validator tests hold the two to each other.
 */
#ifndef JET_PULSE_H
#define JET_PULSE_H

#include <stdint.h>
#include "jet_constants.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    JET_PULSE_OK = 0,
    JET_PULSE_E_MIN_ON,  /* the edge closes a jet opened fewer than min_on ticks before */
    JET_PULSE_E_MIN_OFF  /* the edge reopens a jet closed fewer than min_off ticks before */
} jet_pulse_status_t;

/* Caller-allocated state of one pass over a schedule; treat as opaque. */
typedef struct {
    uint32_t on_since[JET_TABLE_MAX_JETS];  /* tick each jet last opened */
    uint32_t off_since[JET_TABLE_MAX_JETS]; /* tick each jet last closed */
    uint32_t ever_on;                       /* jets that have had a pulse */
    uint32_t mask;                          /* jets open after the last edge */
    uint32_t jet_count;                     /* jets 0 .. jet_count-1 are checked (<= 32) */
    uint32_t min_on;
    uint32_t min_off;
} jet_pulse_t;

/**
 * @brief Start a pass over a schedule: all jets closed, nothing seen yet.
 *
 * @param[out] p          The pass's state (caller-allocated); not NULL (not checked).
 * @param[in]  jet_count  Jets 0 .. jet_count-1 are checked; above 32 is taken as 32.
 * @param[in]  min_on     Shortest pulse of one jet, ticks.
 * @param[in]  min_off    Shortest gap between two pulses of one jet, ticks.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(32), no shared state; reentrant for distinct p.
 */
void jet_pulse_init(jet_pulse_t *p, uint32_t jet_count, uint32_t min_on, uint32_t min_off);

/**
 * @brief Check the next edge (tick, mask) against the minimum on/off rule; in force when it passes.
 *
 * Gives the first rule it breaks for the lowest such jet (every closing is
 * checked before any opening); a refused edge is not taken into the state.
 *
 * @param[in,out] p     From jet_pulse_init(); not NULL (not checked).
 * @param[in]     tick  The edge's tick; strictly increasing from call to call.
 * @param[in]     mask  Jets open from this tick on.
 * @param[out]    jet   Receives the jet at fault on an error; NULL allowed.
 * @retval JET_PULSE_OK         the edge keeps the rule and is in force.
 * @retval JET_PULSE_E_MIN_ON   it closes a jet opened fewer than min_on ticks before.
 * @retval JET_PULSE_E_MIN_OFF  it reopens a jet closed fewer than min_off ticks before.
 * @par Assumptions
 *     jet_pulse_init(p, ...) was called; ticks increase (not checked).
 * @par ISR and reentrancy
 *     O(jet_count) <= 32 per edge, no shared state; reentrant for distinct p.
 */
jet_pulse_status_t jet_pulse_step(jet_pulse_t *p, uint32_t tick, uint32_t mask, uint32_t *jet);

#ifdef __cplusplus
}
#endif

#endif /* JET_PULSE_H */

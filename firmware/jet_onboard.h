/*
 * jet_onboard.h - the on-board re-solver (docs/resolve.md): one reviewed
 * driver, fed by the const model a spec's generated <prefix>_resolve.c holds.
 *
 * The generated file holds only data: the start table of certified roots,
 * the envelope, the switch structures (their CasADi functions and
 * transitions), the tick and valve numbers, and one jet_onboard_model_t_d
 * (or _f) that points at them. This module does the rest: the envelope
 * check, the start-cell pick, Newton from each start of the cell (jet_newton.c),
 * the least t_f among the roots that keep their structure, the nearest
 * quantizer, the image, and staging it.
 *
 * Both precisions are declared here, so one file may include the headers
 * of re-solvers of either: jet_onboard.c is the double build (names end in
 * _d), jet_onboard_f.c the float build (_f), as jet_newton.c and jet_lu.c.
 *
 * Workspace: the caller's, a struct the generated header defines (static
 * storage on board); the model records where its arrays lie (offsetof), so
 * this module never needs its spec-dependent sizes at compile time.
 * Bounded: at most max_starts starts x substeps sub-steps x max_iterations
 * Newton iterations x JET_NEWTON_LINE_SEARCH_STEPS residual evaluations;
 * no recursion, no dynamic memory.
 */
#ifndef JET_ONBOARD_H
#define JET_ONBOARD_H

#include <stddef.h>
#include <stdint.h>
#include "jet_edge.h"
#include "jet_resolve.h"
#include "jet_table.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * One on-board transition: t = c1 * x[i1] + c2 * x[i2] (i1 < 0: t = 0;
 * c1 is 1 or 2, c2 -1, 0 or 1); snap: a pulse end within snap_rtol * t_f
 * of t_f is t_f; side 0 positive jets, 1 negative; the edge it belongs to.
 */
typedef struct {
    int8_t i1;
    int8_t c1;
    int8_t i2;
    int8_t c2;
    uint8_t snap;
    uint8_t side;
    uint8_t opens;
    uint8_t edge;
} jet_onboard_transition_t;

/* Where the arrays of the caller's workspace struct lie (offsetof, bytes). */
typedef struct {
    size_t z;        /* n_z reals: the iterate */
    size_t root;     /* n_z reals: the root of the best answer so far */
    size_t newton;   /* JET_NEWTON_WORK_REALS(n_z) reals: jet_newton_solve's */
    size_t p;        /* n_p reals: the parameters Newton solves at */
    size_t p_target; /* n_p reals: the parameters asked for */
    size_t h;        /* n_check reals: a structure check's values */
    size_t pivot;    /* JET_NEWTON_WORK_INDICES(n_z) uint32_t */
    size_t tick;     /* n_transitions int64_t: commanded ticks */
    size_t tr;       /* n_transitions jet_resolve_transition_t */
    size_t edge;     /* n_transitions + 1 jet_edge_t */
} jet_onboard_layout_t;

/* The valve and tick numbers of the spec ([timing], [jets]). */
typedef struct {
    uint32_t tick_rate_hz;
    uint32_t positive_mask;
    uint32_t negative_mask;
    uint32_t min_on_ticks;
    uint32_t min_off_ticks;
} jet_onboard_valves_t;

#define JET_ONBOARD_REAL double
#define JET_ONBOARD_NAME(name) jet_##name##_d
#include "jet_onboard_real.h"
#undef JET_ONBOARD_REAL
#undef JET_ONBOARD_NAME

#define JET_ONBOARD_REAL float
#define JET_ONBOARD_NAME(name) jet_##name##_f
#include "jet_onboard_real.h"
#undef JET_ONBOARD_REAL
#undef JET_ONBOARD_NAME

#ifdef __cplusplus
}
#endif

#endif /* JET_ONBOARD_H */

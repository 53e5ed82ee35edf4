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
 * Both precisions are declared here (JET_ONBOARD_DECLARE), so one file may include the headers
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

/*
 * The declarations of one precision: real type R, names ending in _S.
 * Declared for double (_d) and float (_f) below.
 */
#define JET_ONBOARD_DECLARE(R, S) \
/* CasADi's generated function: (arg, res, iw, w, mem); the re-solver passes no work arrays. */                        \
typedef int (*jet_onboard_function_t_##S)(const R **arg, R **res, int32_t *iw, R *w, int mem);                        \
/* One switch structure: its square system's CasADi functions, sizes, and its transitions. */                          \
typedef struct {                                                                                                       \
    jet_onboard_function_t_##S residual;          /* F(z, p) */                                                        \
    jet_onboard_function_t_##S residual_jacobian; /* F and dF/dz (column-major), one call */                           \
    jet_onboard_function_t_##S check;             /* h(z): the structure holds while every h > 0 */                    \
    uint8_t n_z;                                                                                                       \
    uint8_t n_x;     /* Solution unknowns: the first n_x of z */                                                       \
    uint8_t n_check;                                                                                                   \
    uint8_t n_transitions;                                                                                             \
    uint16_t first_transition; /* its transitions: model transition[first_transition ..] */                            \
} jet_onboard_structure_t_##S;                                                                                         \
/*                                                                                                                     \
 * A spec's re-solver, fixed at generation (the generated <prefix>_resolve.c).                                         \
 * Start table: the envelope ([onboard]) cut into `cells` per axis (one axis                                           \
 * per flexible mode, then the move; row-major, the move last); cell c has                                             \
 * the starts cell_first[c] .. cell_first[c + 1] - 1, each a root z at its                                             \
 * anchor p with its sensitivity dz/dp, stored in `start` as the row                                                   \
 * p[n_p], z[n_z], dz_dp[n_z][n_p] (entries past its structure's n_z are 0).                                           \
 */                                                                                                                    \
typedef struct {                                                                                                       \
    uint32_t n_flex;         /* frequency scales: one per flexible mode */                                             \
    uint32_t n_p;            /* parameters: omega of each constrained mode, then the rigid target */                   \
    uint32_t n_z;            /* the largest square system's unknowns, <= JET_RESOLVE_MAX_N */                          \
    uint32_t n_structures;                                                                                             \
    uint32_t cells;          /* start-table cells per axis */                                                          \
    uint32_t max_iterations; /* Newton iterations per sub-step */                                                      \
    uint32_t substeps;       /* from a start's anchor to the new parameters, >= 1 */                                   \
    const jet_onboard_structure_t_##S *structure;                                                                      \
    const jet_onboard_transition_t *transition;                                                                        \
    const R *start;    /* one row per start, layout above */                                                           \
    const uint8_t *start_structure;   /* per start, its structure */                                                   \
    const uint16_t *cell_first;       /* cells^(n_flex + 1) + 1 entries */                                             \
    const R *omega_nominal; /* n_p - 1: nominal omega of each constrained mode */                                      \
    const uint8_t *mode_of;                /* n_p - 1: which flexible mode each is */                                  \
    const R *freq_lo;       /* n_flex: the envelope */                                                                 \
    const R *freq_hi;                                                                                                  \
    R target_nominal;                                                                                                  \
    R disp_lo;                                                                                                         \
    R disp_hi;                                                                                                         \
    R tolerance;     /* Newton converged: max|F| <= tolerance */                                                       \
    R snap_rtol;                                                                                                       \
    R tick_rate;     /* tick_rate_hz as a real */                                                                      \
    R closing_shift; /* open_delay - close_delay, s (docs/quantization.md) */                                          \
    uint8_t two_sided;              /* an opening never precedes the opposite closing of its edge */                   \
    jet_onboard_valves_t valves;                                                                                       \
    jet_onboard_layout_t layout;    /* of the generated <prefix>_resolve_work_t */                                     \
} jet_onboard_model_t_##S;                                                                                             \
typedef struct {                                                                                                       \
    const R *x; /* the n_x new Solution unknowns when OK: in the workspace, valid until it is used again */            \
    R residual; /* max-norm of the answer's last residual */                                                           \
    uint32_t structure;        /* the answer's switch structure: how to read x */                                      \
    uint32_t n_x;              /* unknowns of that structure */                                                        \
    uint32_t iterations;       /* Newton iterations to the answer, all sub-steps */                                    \
    uint32_t iterations_total; /* Newton iterations over every start tried */                                          \
    uint32_t solves;           /* starts tried: those of the cell */                                                   \
    uint32_t cell;             /* the start-table cell the scales fall in */                                           \
    jet_table_status_t table_status; /* when E_TABLE: why the image was refused */                                     \
} jet_onboard_result_t_##S;                                                                                            \
/*                                                                                                                     \
 * New switch times for frequency scales freq_scale[i] (omega_i = scale *                                              \
 * nominal omega_i, every flexible mode) and displacement scale disp_scale                                             \
 * (rigid target = scale * nominal target). Refuses inputs that are not                                                \
 * finite (E_NOT_FINITE) or outside the envelope (E_ENVELOPE) before any                                               \
 * work. Every start of the cell is solved; the least t_f among the roots                                              \
 * that keep their structure is the answer; when none does, the status of                                              \
 * the cell's first start.                                                                                             \
 */                                                                                                                    \
jet_resolve_status_t jet_onboard_solve_##S(const jet_onboard_model_t_##S *model,                                       \
                                                     const R *freq_scale, R disp_scale,                                \
                                                     void *work, jet_onboard_result_t_##S *out);                       \
/* Commanded tick of each of the *count transitions of x under `structure` (nearest rule,                              \
 * docs/quantization.md): tick holds the model's most transitions; E_SIZE for a structure                              \
 * index of n_structures or more, E_QUANTIZE for a time out of the scheduler's range. */                               \
jet_resolve_status_t jet_onboard_ticks_##S(const jet_onboard_model_t_##S *model, uint32_t structure,                   \
                                                     const R *x, int64_t *tick, uint32_t *count);                      \
/* Edges of x under `structure`: ticks, then the valve rules (jet_resolve_build_edges); edge                           \
 * holds the model's most transitions + 1. */                                                                          \
jet_resolve_status_t jet_onboard_quantize_##S(const jet_onboard_model_t_##S *model, uint32_t structure,                \
                                                        const R *x, void *work, jet_edge_t *edge,                      \
                                                        uint32_t *count);                                              \
/*                                                                                                                     \
 * Solve, quantize, encode (info's tick_rate_hz and duration_ticks are set                                             \
 * here) and validate against `limits` above `version_floor`: *image_len bytes                                         \
 * of a valid image (format v1, unauthenticated) on OK. E_TABLE (with                                                  \
 * out->table_status) if it fails.                                                                                     \
 */                                                                                                                    \
jet_resolve_status_t jet_onboard_image_##S(const jet_onboard_model_t_##S *model,                                       \
                                                     const R *freq_scale, R disp_scale,                                \
                                                     const jet_table_info_t *info, const jet_table_limits_t *limits,   \
                                                     uint32_t version_floor, void *work, uint8_t *image, size_t cap,   \
                                                     size_t *image_len, jet_onboard_result_t_##S *out);                \
/*                                                                                                                     \
 * Solve, quantize, encode, then jet_table_stage() (every rule, with the                                               \
 * store's limits, floor and key); into a store whose limits require                                                   \
 * authentication the image is first signed with the store's auth hook and                                             \
 * its sign_key_id. E_TABLE (with out->table_status) if encoding, signing or                                           \
 * staging fails; the active table is unchanged.                                                                       \
 */                                                                                                                    \
jet_resolve_status_t jet_onboard_stage_##S(const jet_onboard_model_t_##S *model,                                       \
                                                     jet_table_store_t *store, const R *freq_scale,                    \
                                                     R disp_scale, const jet_table_info_t *info,                       \
                                                     void *work, uint8_t *image, size_t cap, size_t *image_len,        \
                                                     jet_onboard_result_t_##S *out);

JET_ONBOARD_DECLARE(double, d)
JET_ONBOARD_DECLARE(float, f)

#ifdef __cplusplus
}
#endif

#endif /* JET_ONBOARD_H */

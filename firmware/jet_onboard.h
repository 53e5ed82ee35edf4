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

/*
 * A node of a start-table cell's k-d tree: a split halves its box at the
 * midpoint of one axis (the lower half is node child, the upper child + 1);
 * a leaf's starts are those of leaf `child` (cell_first[child] ..).
 */
typedef struct {
    uint16_t child;
    uint8_t split; /* 0: a leaf; else 1 + the axis split (the frequency scales' in order, then the move's) */
} jet_onboard_node_t;

/* The deepest any model's tree may be: the descent's loop bound. */
#define JET_ONBOARD_MAX_DEPTH 12u

/* Where the arrays of the caller's workspace struct lie (offsetof, bytes). */
typedef struct {
    size_t z;        /* n_z reals: the iterate */
    size_t root;     /* n_z reals: the root of the best answer so far */
    size_t newton;   /* JET_NEWTON_WORK_REALS(n_z) reals: jet_newton_solve's */
    size_t p;        /* n_p reals: the parameters Newton solves at */
    size_t p_target; /* n_p reals: the parameters asked for */
    size_t h;        /* n_check reals: a structure check's values */
    size_t frac;     /* n_flex + 1 reals: where the inputs lie in their cell, per axis, during the descent */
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
typedef int (*jet_onboard_function_t_##S)(const R **arg, R **res, int32_t *iw, R *w, int mem);                         \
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
 * per flexible mode, then the move; row-major, the move last); without a                                              \
 * tree (n_nodes 0) cell c is leaf c, else node c is the root of cell c's                                              \
 * k-d tree, at most max_depth splits above its leaves. Leaf l has                                                     \
 * the starts cell_first[l] .. cell_first[l + 1] - 1, each a root z at its                                             \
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
    uint32_t max_depth;      /* splits from a cell to its deepest leaf, <= JET_ONBOARD_MAX_DEPTH */                    \
    uint32_t n_nodes;        /* tree nodes (0: no tree), the first cells^(n_flex + 1) the cells */                     \
    uint32_t n_leaves;       /* leaves: without a tree the cells */                                                    \
    const jet_onboard_structure_t_##S *structure;                                                                      \
    const jet_onboard_transition_t *transition;                                                                        \
    const R *start;    /* one row per start, layout above */                                                           \
    const uint8_t *start_structure;   /* per start, its structure */                                                   \
    const uint16_t *cell_first;       /* n_leaves + 1 entries */                                                       \
    const jet_onboard_node_t *node;   /* n_nodes, NULL without a tree */                                               \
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
    uint32_t cell;             /* the start-table leaf the scales fall in (without a tree, the cell) */                \
    jet_table_status_t table_status; /* when E_TABLE: why the image was refused */                                     \
} jet_onboard_result_t_##S;                                                                                            \
/**                                                                                                                    \
 * @brief New switch times for new flexible frequencies and a new rigid move (family: _d double, _f float).            \
 *                                                                                                                     \
 * omega_i = freq_scale[i] * nominal omega_i (every flexible mode), rigid                                              \
 * target = disp_scale * nominal target. Every start of the inputs' cell is                                            \
 * solved; the least t_f among the roots that keep their structure is the                                              \
 * answer. On a failure other than E_NULL the workspace's root (out->x) is                                             \
 * zeros.                                                                                                              \
 *                                                                                                                     \
 * @param[in]  model       The spec's generated model (<prefix>_resolve_model); NULL gives E_NULL.                     \
 * @param[in]  freq_scale  model->n_flex frequency scales (dimensionless); NULL gives E_NULL.                          \
 * @param[in]  disp_scale  Displacement scale (dimensionless).                                                         \
 * @param[out] work        The caller's workspace (<prefix>_resolve_work_t), scratch; NULL gives                       \
 *                         JET_RESOLVE_E_NULL.                                                                         \
 * @param[out] out         The answer: x (into work), structure, n_x, iteration counts, residual,                      \
 *                         cell; NULL gives JET_RESOLVE_E_NULL.                                                        \
 * @retval JET_RESOLVE_OK            out->x holds out->n_x switch times (s) of out->structure.                         \
 * @retval JET_RESOLVE_E_NULL        model, freq_scale, work or out is NULL.                                           \
 * @retval JET_RESOLVE_E_NOT_FINITE  a scale is NaN or infinite (before any work).                                     \
 * @retval JET_RESOLVE_E_ENVELOPE    a scale is outside the spec's [onboard] envelope (before any work).               \
 * @retval JET_RESOLVE_E_ITERATIONS, JET_RESOLVE_E_NO_DESCENT, JET_RESOLVE_E_SINGULAR,                                 \
 *         JET_RESOLVE_E_DIVERGED, JET_RESOLVE_E_ORDERING, JET_RESOLVE_E_SIZE                                          \
 *         no start's root keeps its structure: the status of the cell's first start (Newton's,                        \
 *         E_ORDERING when its root leaves its structure, E_SIZE for a model sized out of bounds,                      \
 *         a malformed tree (an index out of range, deeper than max_depth) or a leaf without starts).                  \
 * @par Assumptions                                                                                                    \
 *     model is the generated one and work its <prefix>_resolve_work_t. out->x is valid until work                     \
 *     is used again.                                                                                                  \
 * @par ISR and reentrancy                                                                                             \
 *     Floating point, bounded (max_starts x substeps x max_iterations Newton steps; a case-2                          \
 *     re-solve is ~0.5 M instructions in double): never in an ISR. Reentrant for distinct work                        \
 *     and out (model is const).                                                                                       \
 */                                                                                                                    \
jet_resolve_status_t jet_onboard_solve_##S(const jet_onboard_model_t_##S *model,                                       \
                                                     const R *freq_scale, R disp_scale,                                \
                                                     void *work, jet_onboard_result_t_##S *out);                       \
/**                                                                                                                    \
 * @brief Commanded tick of each transition of x under `structure` (nearest rule, docs/quantization.md).               \
 *                                                                                                                     \
 * @param[in]  model      The spec's generated model; NULL gives JET_RESOLVE_E_NULL.                                   \
 * @param[in]  structure  Switch structure index, below model->n_structures.                                           \
 * @param[in]  x          The structure's n_x switch times, s (e.g. out->x of the solve); NULL gives                   \
 *                        JET_RESOLVE_E_NULL.                                                                          \
 * @param[out] tick       Room for the model's most transitions (int64_t ticks); NULL gives E_NULL.                    \
 * @param[out] count      Ticks written (the structure's transitions); 0 on failure. NULL gives                        \
 *                        JET_RESOLVE_E_NULL.                                                                          \
 * @retval JET_RESOLVE_OK          *count ticks at tick.                                                               \
 * @retval JET_RESOLVE_E_NULL      model, x, tick or count is NULL.                                                    \
 * @retval JET_RESOLVE_E_SIZE      structure is n_structures or more.                                                  \
 * @retval JET_RESOLVE_E_QUANTIZE  a time is not finite or out of the scheduler's range.                               \
 * @par Assumptions                                                                                                    \
 *     None beyond a generated model.                                                                                  \
 * @par ISR and reentrancy                                                                                             \
 *     Floating point, O(transitions^2): not in an ISR. No shared state: reentrant.                                    \
 */                                                                                                                    \
jet_resolve_status_t jet_onboard_ticks_##S(const jet_onboard_model_t_##S *model, uint32_t structure,                   \
                                                     const R *x, int64_t *tick, uint32_t *count);                      \
/**                                                                                                                    \
 * @brief Scheduler edges of x under `structure`: ticks, then the valve rules (jet_resolve_build_edges).               \
 *                                                                                                                     \
 * @param[in]     model      The spec's generated model; NULL gives JET_RESOLVE_E_NULL.                                \
 * @param[in]     structure  Switch structure index, below model->n_structures.                                        \
 * @param[in]     x          The structure's n_x switch times, s; NULL gives JET_RESOLVE_E_NULL.                       \
 * @param[in,out] work       The workspace (its tick and tr arrays are scratch); NULL gives E_NULL.                    \
 * @param[out]    edge       Room for the model's most transitions + 1 edges; NULL gives E_NULL.                       \
 * @param[out]    count      Edges written; 0 on failure. NULL gives JET_RESOLVE_E_NULL.                               \
 * @retval JET_RESOLVE_OK          *count edges at edge form a valid schedule.                                         \
 * @retval JET_RESOLVE_E_NULL      model, x, work, edge or count is NULL.                                              \
 * @retval JET_RESOLVE_E_SIZE      structure is n_structures or more.                                                  \
 * @retval JET_RESOLVE_E_QUANTIZE  a time out of range, or the ticks break a valve rule.                               \
 * @par Assumptions                                                                                                    \
 *     x may point into work (out->x of the solve): only work's tick and tr arrays are written.                        \
 * @par ISR and reentrancy                                                                                             \
 *     Floating point: not in an ISR. Reentrant for distinct work and edge.                                            \
 */                                                                                                                    \
jet_resolve_status_t jet_onboard_quantize_##S(const jet_onboard_model_t_##S *model, uint32_t structure,                \
                                                        const R *x, void *work, jet_edge_t *edge,                      \
                                                        uint32_t *count);                                              \
/**                                                                                                                    \
 * @brief Solve, quantize, encode and validate: a valid v1 image for the new inputs.                                   \
 *                                                                                                                     \
 * info's tick_rate_hz and duration_ticks are set here; the image is                                                   \
 * validated against `limits` above `version_floor` (format v1,                                                        \
 * unauthenticated: limits that require authentication refuse it).                                                     \
 *                                                                                                                     \
 * @param[in]  model          The spec's generated model; NULL gives JET_RESOLVE_E_NULL.                               \
 * @param[in]  freq_scale     As for the solve.                                                                        \
 * @param[in]  disp_scale     As for the solve.                                                                        \
 * @param[in]  info           Ids and version of the table; NULL gives JET_RESOLVE_E_NULL.                             \
 * @param[in]  limits         The on-board limits to validate against; NULL gives E_NULL.                              \
 * @param[in]  version_floor  The image's version must exceed it.                                                      \
 * @param[out] work           The workspace, scratch; NULL gives JET_RESOLVE_E_NULL.                                   \
 * @param[out] image          cap bytes for the image; NULL gives JET_RESOLVE_E_NULL.                                  \
 * @param[in]  cap            Bytes at image.                                                                          \
 * @param[out] image_len      Image bytes on OK; 0 on a failure after the NULL checks. NULL gives                      \
 *                            JET_RESOLVE_E_NULL.                                                                      \
 * @param[out] out            As for the solve, and table_status on E_TABLE; NULL gives E_NULL.                        \
 * @retval JET_RESOLVE_OK        *image_len bytes of a valid image at image.                                           \
 * @retval JET_RESOLVE_E_NULL    a pointer argument is NULL.                                                           \
 * @retval JET_RESOLVE_E_NOT_FINITE  a scale is NaN or infinite (before any work).                                     \
 * @retval JET_RESOLVE_E_ENVELOPE    a scale is outside the spec's [onboard] envelope (before any work).               \
 * @retval JET_RESOLVE_E_ITERATIONS, JET_RESOLVE_E_NO_DESCENT, JET_RESOLVE_E_SINGULAR,                                 \
 *         JET_RESOLVE_E_DIVERGED, JET_RESOLVE_E_ORDERING, JET_RESOLVE_E_SIZE                                          \
 *         no start's root keeps its structure: the status of the cell's first start (Newton's,                        \
 *         E_ORDERING when its root leaves its structure, E_SIZE for a model sized out of bounds,                      \
 *         a malformed tree (an index out of range, deeper than max_depth) or a leaf without starts).                  \
 * @retval JET_RESOLVE_E_QUANTIZE  the ticks break a valve rule.                                                       \
 * @retval JET_RESOLVE_E_TABLE   encoding (E_BUFFER) or validation refused the image:                                  \
 *                               out->table_status says why.                                                           \
 * @par Assumptions                                                                                                    \
 *     As the solve. Nothing is staged: pass the image to jet_table_stage, or use the stage call.                      \
 * @par ISR and reentrancy                                                                                             \
 *     As the solve: never in an ISR; reentrant for distinct work, image and out.                                      \
 */                                                                                                                    \
jet_resolve_status_t jet_onboard_image_##S(const jet_onboard_model_t_##S *model,                                       \
                                                     const R *freq_scale, R disp_scale,                                \
                                                     const jet_table_info_t *info, const jet_table_limits_t *limits,   \
                                                     uint32_t version_floor, void *work, uint8_t *image, size_t cap,   \
                                                     size_t *image_len, jet_onboard_result_t_##S *out);                \
/**                                                                                                                    \
 * @brief Solve, quantize, encode, (sign), then jet_table_stage(): the new table staged in a store.                    \
 *                                                                                                                     \
 * Staging applies every rule, with the store's limits, floor and key; into a                                          \
 * store whose limits require authentication the image is first signed with                                            \
 * the store's auth hook and its sign_key_id. The active table is unchanged                                            \
 * in every case: activate the staged one with jet_table_activate.                                                     \
 *                                                                                                                     \
 * @param[in]     model       The spec's generated model; NULL gives JET_RESOLVE_E_NULL.                               \
 * @param[in,out] store       The table store; NULL gives JET_RESOLVE_E_NULL.                                          \
 * @param[in]     freq_scale  As for the solve.                                                                        \
 * @param[in]     disp_scale  As for the solve.                                                                        \
 * @param[in]     info        Ids and version of the table; NULL gives JET_RESOLVE_E_NULL.                             \
 * @param[out]    work        The workspace, scratch; NULL gives JET_RESOLVE_E_NULL.                                   \
 * @param[out]    image       cap bytes for the image (signed: 32 more); NULL gives E_NULL.                            \
 * @param[in]     cap         Bytes at image.                                                                          \
 * @param[out]    image_len   Image bytes on OK; 0 on a failure after the NULL checks. NULL gives                      \
 *                            JET_RESOLVE_E_NULL.                                                                      \
 * @param[out]    out         As for the solve, and table_status on E_TABLE; NULL gives E_NULL.                        \
 * @retval JET_RESOLVE_OK        staged.                                                                               \
 * @retval JET_RESOLVE_E_NULL    a pointer argument is NULL.                                                           \
 * @retval JET_RESOLVE_E_NOT_FINITE  a scale is NaN or infinite (before any work).                                     \
 * @retval JET_RESOLVE_E_ENVELOPE    a scale is outside the spec's [onboard] envelope (before any work).               \
 * @retval JET_RESOLVE_E_ITERATIONS, JET_RESOLVE_E_NO_DESCENT, JET_RESOLVE_E_SINGULAR,                                 \
 *         JET_RESOLVE_E_DIVERGED, JET_RESOLVE_E_ORDERING, JET_RESOLVE_E_SIZE                                          \
 *         no start's root keeps its structure: the status of the cell's first start (Newton's,                        \
 *         E_ORDERING when its root leaves its structure, E_SIZE for a model sized out of bounds,                      \
 *         a malformed tree (an index out of range, deeper than max_depth) or a leaf without starts).                  \
 * @retval JET_RESOLVE_E_QUANTIZE  the ticks break a valve rule.                                                       \
 * @retval JET_RESOLVE_E_TABLE   encoding, signing or staging failed: out->table_status says why.                      \
 * @par Assumptions                                                                                                    \
 *     As the solve; store set up (jet_table_store_init* or _recover).                                                 \
 * @par ISR and reentrancy                                                                                             \
 *     As the solve, and not reentrant for one store: never in an ISR.                                                 \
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

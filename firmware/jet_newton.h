/*
 * jet_newton.h - damped Newton for a square system F(z) = 0: LU with
 * partial pivoting (jet_lu.h) for the step, backtracking on max|F|; real
 * type by jet_real.h.
 *
 * The caller gives one function that evaluates F and, when asked, its
 * Jacobian at the same point (so that what they share, sines and cosines,
 * is computed once), and the workspace:
 * JET_NEWTON_WORK_REALS(n) reals and JET_NEWTON_WORK_INDICES(n) indices
 * (jet_resolve.h, precision-independent so a header can size a struct).
 * Bounded: max_iterations Newton steps of at most JET_NEWTON_LINE_SEARCH_STEPS
 * residual evaluations each; no recursion, no dynamic memory.
 */
#ifndef JET_NEWTON_H
#define JET_NEWTON_H

#include <stdint.h>
#include "jet_real.h"
#include "jet_resolve.h"

#ifdef __cplusplus
extern "C" {
#endif

#define jet_newton_solve JET_REAL_NAME(newton_solve)
#define jet_newton_problem_t JET_REAL_NAME(newton_problem_t)
#define jet_newton_result_t JET_REAL_NAME(newton_result_t)

/* Step lengths tried per Newton step: 1, 1/2, ... 2^-11. */
#define JET_NEWTON_LINE_SEARCH_STEPS 12u

/*
 * r = F(z) (n values) and, when jac is not NULL, jac = dF/dz at the same z
 * (n x n, column-major jac[i + n * j]); ctx is the caller's.
 */
typedef void (*JET_REAL_NAME(newton_eval_t))(void *ctx, const jet_real_t *z, jet_real_t *r, jet_real_t *jac);

typedef struct {
    uint32_t n;              /* unknowns = equations, 1 .. JET_RESOLVE_MAX_N */
    uint32_t max_iterations; /* Newton steps at most, 1 .. JET_NEWTON_MAX_ITERATIONS */
    jet_real_t tolerance;    /* converged when max|F(z)| <= tolerance */
    JET_REAL_NAME(newton_eval_t) evaluate;
    void *ctx;               /* passed to evaluate */
} jet_newton_problem_t;

typedef struct {
    jet_real_t residual; /* max|F| at the returned z (-1: not finite) */
    uint32_t iterations; /* Newton steps taken */
} jet_newton_result_t;

/**
 * @brief Damped Newton on F(z) = 0 from z.
 *
 * Newton steps d = -J^-1 F; of z + a d, a = 1, 1/2, ..., the first with a
 * finite, strictly smaller max|F| is taken. The Jacobian is asked for at the
 * start and with the full step, except when the last two residuals predict
 * that the step converges (then the Jacobian is evaluated only if it did
 * not); shorter steps evaluate F alone.
 *
 * @param[in]     problem  n, max_iterations, tolerance, evaluate (not NULL), ctx; NULL gives
 *                         JET_RESOLVE_E_NULL.
 * @param[in,out] z        n values: the start in, the last accepted iterate out. NULL gives E_NULL.
 * @param[out]    work     JET_NEWTON_WORK_REALS(n) reals of scratch; NULL gives JET_RESOLVE_E_NULL.
 * @param[out]    iwork    JET_NEWTON_WORK_INDICES(n) indices of scratch; NULL gives E_NULL.
 * @param[out]    out      Residual max|F| at z (-1: not finite) and Newton steps taken; NULL gives
 *                         JET_RESOLVE_E_NULL.
 * @retval JET_RESOLVE_OK            max|F| <= tolerance (also at z itself, with 0 iterations).
 * @retval JET_RESOLVE_E_NULL        a pointer argument or problem->evaluate is NULL; nothing
 *                                   evaluated.
 * @retval JET_RESOLVE_E_SIZE        n outside 1 .. JET_RESOLVE_MAX_N or max_iterations outside
 *                                   1 .. JET_NEWTON_MAX_ITERATIONS; nothing evaluated.
 * @retval JET_RESOLVE_E_ITERATIONS  max_iterations steps without converging.
 * @retval JET_RESOLVE_E_NO_DESCENT  no step length lowers max|F|.
 * @retval JET_RESOLVE_E_SINGULAR    the LU refuses the Jacobian (jet_lu_factor).
 * @retval JET_RESOLVE_E_DIVERGED    F(z) is not finite.
 * @par Assumptions
 *     The precision is the including file's (jet_real.h); evaluate writes n values of r and, when
 *     jac is not NULL, n x n of jac.
 * @par ISR and reentrancy
 *     Bounded: max_iterations x JET_NEWTON_LINE_SEARCH_STEPS evaluations, each step O(n^3)
 *     floating point: never in an ISR. No shared state: reentrant for distinct z, work, iwork and
 *     out if evaluate is.
 */
jet_resolve_status_t jet_newton_solve(const jet_newton_problem_t *problem, jet_real_t *z,
                                      jet_real_t *work, uint32_t *iwork, jet_newton_result_t *out);

#ifdef __cplusplus
}
#endif

#endif /* JET_NEWTON_H */

/*
 * jet_newton.c - damped Newton with backtracking (jet_newton.h). Compiled
 * once per precision (jet_real.h; jet_newton_f.c is the float build).
 */
#include "jet_newton.h"

#include <stddef.h>
#include "jet_lu.h"

/* max|v|, or -1 when an entry is not finite. */
static jet_real_t jet_newton_max_norm(const jet_real_t *v, uint32_t n)
{
    jet_real_t m = JET_REAL_C(0.0);
    uint32_t i;
    for (i = 0u; i < n; ++i) {
        if (!isfinite(v[i])) {
            return JET_REAL_C(-1.0);
        }
        if (JET_REAL_FABS(v[i]) > m) {
            m = JET_REAL_FABS(v[i]);
        }
    }
    return m;
}

/*
 * The line search: z + alpha * step for alpha = 1, 1/2, ...; 1 when one
 * lowered *norm (z, r, *norm updated). The full step is evaluated with the
 * Jacobian into jac (the LU there is spent once the step is solved) unless
 * `residual_only`; *jac_at_z says whether jac now holds dF/dz at z.
 */
static int jet_newton_backtrack(const jet_newton_problem_t *pb, jet_real_t *z, jet_real_t *r, const jet_real_t *step,
                     jet_real_t *z_trial, jet_real_t *r_trial, jet_real_t *jac, int residual_only,
                     jet_real_t *norm, int *jac_at_z)
{
    const uint32_t n = pb->n;
    jet_real_t alpha = JET_REAL_C(1.0);
    uint32_t ls, i;
    *jac_at_z = 0;
    for (ls = 0u; ls < JET_NEWTON_LINE_SEARCH_STEPS; ++ls) {
        jet_real_t trial;
        const int with_jac = ls == 0u && !residual_only;
        for (i = 0u; i < n; ++i) {
            z_trial[i] = z[i] + alpha * step[i];
        }
        pb->evaluate(pb->ctx, z_trial, r_trial, with_jac ? jac : NULL);
        trial = jet_newton_max_norm(r_trial, n);
        if (trial >= JET_REAL_C(0.0) && trial < *norm) {
            for (i = 0u; i < n; ++i) {
                z[i] = z_trial[i];
                r[i] = r_trial[i];
            }
            *norm = trial;
            *jac_at_z = with_jac;
            return 1;
        }
        alpha *= JET_REAL_C(0.5);
    }
    return 0;
}

jet_resolve_status_t jet_newton_solve(const jet_newton_problem_t *problem, jet_real_t *z,
                                      jet_real_t *work, uint32_t *iwork, jet_newton_result_t *out)
{
    uint32_t n, it, i;
    jet_real_t *jac, *r, *z_trial, *r_trial, *step;
    jet_real_t norm, previous = JET_REAL_C(-1.0);
    int jac_at_z = 1;

    if (problem == NULL || z == NULL || work == NULL || iwork == NULL || out == NULL ||
        problem->evaluate == NULL) {
        return JET_RESOLVE_E_NULL;
    }
    n = problem->n;
    out->iterations = 0u;
    out->residual = JET_REAL_C(0.0);
    if (n == 0u || n > JET_RESOLVE_MAX_N || problem->max_iterations == 0u ||
        problem->max_iterations > JET_NEWTON_MAX_ITERATIONS) {
        return JET_RESOLVE_E_SIZE;
    }
    /* the layout JET_NEWTON_WORK_REALS(n) counts */
    jac = work;
    r = jac + n * n;
    z_trial = r + n;
    r_trial = z_trial + n;
    step = r_trial + n;

    problem->evaluate(problem->ctx, z, r, jac);
    norm = jet_newton_max_norm(r, n);
    for (it = 0u; it < problem->max_iterations; ++it) {
        jet_resolve_status_t st;
        int converging;
        out->residual = norm;
        if (norm < JET_REAL_C(0.0)) {
            return JET_RESOLVE_E_DIVERGED;
        }
        if (norm <= problem->tolerance) {
            return JET_RESOLVE_OK;
        }
        if (!jac_at_z) {
            problem->evaluate(problem->ctx, z, r, jac);
        }
        st = jet_lu_factor(jac, iwork, n);
        if (st != JET_RESOLVE_OK) {
            return st;
        }
        for (i = 0u; i < n; ++i) {
            step[i] = -r[i];
        }
        jet_lu_solve(jac, iwork, n, step);
        out->iterations++;
        /*
         * Quadratic convergence, |F+| ~ c |F|^2 with c = |F| / |F-|^2 from the
         * last step, predicts whether this step converges; then its end needs no
         * Jacobian. A wrong guess costs one evaluation at the top of the loop.
         */
        converging = previous > JET_REAL_C(0.0) && norm < previous &&
                     norm * (norm / previous) * (norm / previous) <= problem->tolerance;
        previous = norm;
        if (!jet_newton_backtrack(problem, z, r, step, z_trial, r_trial, jac, converging, &norm, &jac_at_z)) {
            return JET_RESOLVE_E_NO_DESCENT;
        }
    }
    out->residual = norm;
    return norm <= problem->tolerance ? JET_RESOLVE_OK : JET_RESOLVE_E_ITERATIONS;
}

/*
 * jet_newton.c - damped Newton with backtracking (jet_newton.h). Compiled
 * once per precision (jet_real.h; jet_newton_f.c is the float build).
 */
#include "jet_newton.h"

#include <stddef.h>
#include "jet_lu.h"

/* max|v|, or -1 when an entry is not finite. */
static jet_real_t max_norm(const jet_real_t *v, uint32_t n)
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

/* The line search: z + alpha * step for alpha = 1, 1/2, ...; 1 when one lowered *norm (z, r, *norm updated). */
static int backtrack(const jet_newton_problem_t *pb, jet_real_t *z, jet_real_t *r, const jet_real_t *step,
                     jet_real_t *z_trial, jet_real_t *r_trial, jet_real_t *norm)
{
    const uint32_t n = pb->n;
    jet_real_t alpha = JET_REAL_C(1.0);
    uint32_t ls, i;
    for (ls = 0u; ls < JET_NEWTON_LINE_SEARCH_STEPS; ++ls) {
        jet_real_t trial;
        for (i = 0u; i < n; ++i) {
            z_trial[i] = z[i] + alpha * step[i];
        }
        pb->residual(pb->ctx, z_trial, r_trial);
        trial = max_norm(r_trial, n);
        if (trial >= JET_REAL_C(0.0) && trial < *norm) {
            for (i = 0u; i < n; ++i) {
                z[i] = z_trial[i];
                r[i] = r_trial[i];
            }
            *norm = trial;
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
    jet_real_t norm;

    if (problem == NULL || z == NULL || work == NULL || iwork == NULL || out == NULL ||
        problem->residual == NULL || problem->jacobian == NULL) {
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

    problem->residual(problem->ctx, z, r);
    norm = max_norm(r, n);
    for (it = 0u; it < problem->max_iterations; ++it) {
        jet_resolve_status_t st;
        out->residual = norm;
        if (norm < JET_REAL_C(0.0)) {
            return JET_RESOLVE_E_DIVERGED;
        }
        if (norm <= problem->tolerance) {
            return JET_RESOLVE_OK;
        }
        problem->jacobian(problem->ctx, z, jac);
        st = jet_lu_factor(jac, iwork, n);
        if (st != JET_RESOLVE_OK) {
            return st;
        }
        for (i = 0u; i < n; ++i) {
            step[i] = -r[i];
        }
        jet_lu_solve(jac, iwork, n, step);
        out->iterations++;
        if (!backtrack(problem, z, r, step, z_trial, r_trial, &norm)) {
            return JET_RESOLVE_E_NO_DESCENT;
        }
    }
    out->residual = norm;
    return norm <= problem->tolerance ? JET_RESOLVE_OK : JET_RESOLVE_E_ITERATIONS;
}

/*
 * jet_lu.h - dense LU factorization with partial pivoting, in place, and
 * the solve with its factors; real type by jet_real.h.
 *
 * Matrices are column-major, a[i + n * j], n x n with 1 <= n <=
 * JET_RESOLVE_MAX_N. The caller provides the n pivot indices. Every loop is
 * bounded by n; no recursion, no dynamic memory.
 */
#ifndef JET_LU_H
#define JET_LU_H

#include <stdint.h>
#include "jet_real.h"
#include "jet_resolve.h"

#ifdef __cplusplus
extern "C" {
#endif

#define jet_lu_factor JET_REAL_NAME(lu_factor)
#define jet_lu_solve JET_REAL_NAME(lu_solve)

/*
 * A pivot at most this fraction of the matrix's largest entry counts as
 * zero: the matrix is singular to working precision (a few hundred ulps of
 * headroom on the condition numbers the re-solver sees, at most ~1e12).
 */
#if defined(JET_REAL_FLOAT) && JET_REAL_FLOAT
#define JET_LU_PIVOT_EPS 1e-6f
#else
#define JET_LU_PIVOT_EPS 1e-13
#endif

/**
 * @brief Factor a = P L U in place, with partial pivoting.
 *
 * L is unit lower, below the diagonal; U on and above it; pivot[k] is the
 * row swapped with row k at step k. On failure a is scratch.
 *
 * @param[in,out] a      n x n, column-major a[i + n * j]; replaced by the factors. NULL gives
 *                       JET_RESOLVE_E_NULL.
 * @param[out]    pivot  n row indices; NULL gives JET_RESOLVE_E_NULL.
 * @param[in]     n      Order, 1 .. JET_RESOLVE_MAX_N.
 * @retval JET_RESOLVE_OK          a and pivot hold the factors.
 * @retval JET_RESOLVE_E_NULL      a or pivot is NULL.
 * @retval JET_RESOLVE_E_SIZE      n is 0 or above JET_RESOLVE_MAX_N.
 * @retval JET_RESOLVE_E_SINGULAR  a pivot <= JET_LU_PIVOT_EPS times the largest entry, or an entry
 *                                 that is not finite.
 * @par Assumptions
 *     The precision is the including file's (jet_real.h).
 * @par ISR and reentrancy
 *     O(n^3) floating point, no shared state: reentrant for distinct arrays; never in an ISR.
 */
jet_resolve_status_t jet_lu_factor(jet_real_t *a, uint32_t *pivot, uint32_t n);

/**
 * @brief Solve A x = b with the factors of jet_lu_factor; b is overwritten by x.
 *
 * @param[in]     a      The factors from jet_lu_factor; not NULL (not checked).
 * @param[in]     pivot  Its pivots; not NULL (not checked).
 * @param[in]     n      The order given to jet_lu_factor.
 * @param[in,out] b      n values: the right-hand side in, x out; not NULL (not checked).
 * @par Assumptions
 *     jet_lu_factor(a, pivot, n) returned JET_RESOLVE_OK; nothing is checked here.
 * @par ISR and reentrancy
 *     O(n^2) floating point, no shared state: reentrant for distinct arrays; never in an ISR.
 */
void jet_lu_solve(const jet_real_t *a, const uint32_t *pivot, uint32_t n, jet_real_t *b);

#ifdef __cplusplus
}
#endif

#endif /* JET_LU_H */

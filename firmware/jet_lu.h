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

/*
 * Factor a = P L U in place (L unit lower, below the diagonal; U on and
 * above it); pivot[k] is the row swapped with row k at step k. Returns OK,
 * E_SINGULAR (a pivot <= JET_LU_PIVOT_EPS times the largest entry, or an
 * entry that is not finite), E_NULL or E_SIZE (n outside 1 ..
 * JET_RESOLVE_MAX_N). On failure a is scratch.
 */
jet_resolve_status_t jet_lu_factor(jet_real_t *a, uint32_t *pivot, uint32_t n);

/* Solve A x = b with the factors of jet_lu_factor; b is overwritten by x. */
void jet_lu_solve(const jet_real_t *a, const uint32_t *pivot, uint32_t n, jet_real_t *b);

#ifdef __cplusplus
}
#endif

#endif /* JET_LU_H */

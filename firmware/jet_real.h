/*
 * jet_real.h - the real type of the on-board solver core (jet_lu, jet_newton, jet_onboard).
 *
 * Compile-time switch, the only one:
 *
 *   JET_REAL_FLOAT   1: jet_real_t is float (fabsf, float constants; the
 *                    core builds with -Wdouble-promotion);
 *                    0 or undefined: jet_real_t is double.
 *
 * The runtime holds the core in both precisions: jet_lu.c and jet_newton.c
 * are the double build, jet_lu_f.c and jet_newton_f.c define JET_REAL_FLOAT
 * and include them. Every external name goes through JET_REAL_NAME, which
 * appends _d or _f, so one firmware may link re-solvers of both precisions.
 * A file that uses the core sets JET_REAL_FLOAT (or leaves it undefined)
 * before it includes jet_lu.h or jet_newton.h, and calls the plain names
 * (jet_lu_factor, jet_newton_solve, ...): one precision per file.
 */
#ifndef JET_REAL_H
#define JET_REAL_H

#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(JET_REAL_FLOAT) && JET_REAL_FLOAT
typedef float jet_real_t;
#define JET_REAL_C(x) x##f
#define JET_REAL_FABS fabsf
#define JET_REAL_NAME(name) jet_##name##_f
#else
typedef double jet_real_t;
#define JET_REAL_C(x) x
#define JET_REAL_FABS fabs
#define JET_REAL_NAME(name) jet_##name##_d
#endif

#ifdef __cplusplus
}
#endif

#endif /* JET_REAL_H */

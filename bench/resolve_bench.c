/*
 * resolve_bench.c - times the generated re-solver (driven by bench/resolve.py).
 *
 *   resolve_bench time R   every grid point of expected.h, R rounds; prints
 *                          one line per solve: "<ns> <iterations>"
 *   resolve_bench count K  K solves over the grid (for callgrind), no output
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "expected.h"

static rs_work_t work;

static int solve_point(uint32_t k, rs_result_t *res)
{
    rs_real_t freq[RS_N_FLEX];
    uint32_t i;
    for (i = 0u; i < RS_N_FLEX; ++i) {
        freq[i] = (rs_real_t)exp_point[k].freq[i];
    }
    return (int)RS(solve)(freq, (rs_real_t)exp_point[k].disp, &work, res);
}

int main(int argc, char **argv)
{
    rs_result_t res;
    long n;
    long r;
    uint32_t k;
    if (argc != 3) {
        return 2;
    }
    n = strtol(argv[2], NULL, 10);
    if (strcmp(argv[1], "time") == 0) {
        for (r = 0; r < n; ++r) {
            for (k = 0u; k < EXP_POINTS; ++k) {
                struct timespec a, b;
                int st;
                clock_gettime(CLOCK_MONOTONIC, &a);
                st = solve_point(k, &res);
                clock_gettime(CLOCK_MONOTONIC, &b);
                if (st != 0) {
                    return 1;
                }
                printf("%ld %u\n", (long)(b.tv_sec - a.tv_sec) * 1000000000L + (b.tv_nsec - a.tv_nsec),
                       (unsigned)res.iterations);
            }
        }
        return 0;
    }
    for (r = 0; r < n; ++r) {
        if (solve_point((uint32_t)r % EXP_POINTS, &res) != 0) {
            return 1;
        }
    }
    return 0;
}

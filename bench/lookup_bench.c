/*
 * lookup_bench.c - the baseline an engineer would write instead of an
 * on-board re-solve: switch times tabulated on a grid over the envelope
 * (frequency scale x displacement scale) and bilinearly interpolated.
 * bench/lookup.py writes lookup_table.h (LK_real, grid size, node
 * coordinates, table) and runs this under callgrind:
 *
 *   lookup_bench K   K lookups at points spread over the envelope
 *
 * instructions per lookup = (Ir of K lookups - Ir of 0) / K.
 */
#include <stdint.h>
#include <stdlib.h>
#include "lookup_table.h"

volatile LK_real lk_sink; /* the lookups' result goes somewhere, so they are not optimised away */

/* Cell index of x on ascending nodes (clamped to the last cell). */
static uint32_t cell(const LK_real *nodes, uint32_t n, LK_real x)
{
    uint32_t i = 0u;
    while (i + 2u < n && x >= nodes[i + 1u]) {
        ++i;
    }
    return i;
}

static void lookup(LK_real fs, LK_real ds, LK_real *tau)
{
    const uint32_t i = cell(lk_freq, LK_NF, fs);
    const uint32_t j = cell(lk_disp, LK_ND, ds);
    const LK_real u = (fs - lk_freq[i]) / (lk_freq[i + 1u] - lk_freq[i]);
    const LK_real v = (ds - lk_disp[j]) / (lk_disp[j + 1u] - lk_disp[j]);
    uint32_t k;
    for (k = 0u; k < LK_N; ++k) {
        const LK_real a = lk_tau[i][j][k] + u * (lk_tau[i + 1u][j][k] - lk_tau[i][j][k]);
        const LK_real b = lk_tau[i][j + 1u][k] + u * (lk_tau[i + 1u][j + 1u][k] - lk_tau[i][j + 1u][k]);
        tau[k] = a + v * (b - a);
    }
}

int main(int argc, char **argv)
{
    LK_real tau[LK_N];
    long n;
    long r;
    if (argc != 2) {
        return 2;
    }
    n = strtol(argv[1], NULL, 10);
    for (r = 0; r < n; ++r) {
        /* A deterministic walk over the envelope, so every cell is visited. */
        const LK_real fs = lk_freq[0] + (lk_freq[LK_NF - 1u] - lk_freq[0]) * (LK_real)(r % 37) / (LK_real)36;
        const LK_real ds = lk_disp[0] + (lk_disp[LK_ND - 1u] - lk_disp[0]) * (LK_real)(r % 41) / (LK_real)40;
        lookup(fs, ds, tau);
        lk_sink = tau[LK_N - 1u];
    }
    return 0;
}

/*
 * jet_resolve.c - statuses and the integer edge builder of the re-solver
 * (jet_resolve.h). Integers only; every loop bounded by
 * JET_RESOLVE_MAX_TRANSITIONS.
 */
#include "jet_resolve.h"

#include <stddef.h>

#define MAX_TICK 0x7FFFFFFF

static const char *const status_name[JET_RESOLVE_STATUS_COUNT] = {
    "OK", "E_NULL", "E_NOT_FINITE", "E_ENVELOPE", "E_ITERATIONS", "E_NO_DESCENT",
    "E_SINGULAR", "E_ORDERING", "E_DIVERGED", "E_QUANTIZE", "E_TABLE",
};

const char *jet_resolve_status_name(jet_resolve_status_t status)
{
    /* The unsigned view also catches negative values; enums may be unsigned on some ABIs. */
    if ((unsigned int)status >= (unsigned int)JET_RESOLVE_STATUS_COUNT) {
        return "E_UNKNOWN";
    }
    return status_name[status];
}

/* Stable insertion sort by tick: transitions of one tick keep their order. */
static void sort_by_tick(jet_resolve_transition_t *tr, uint32_t n)
{
    uint32_t i;
    for (i = 1u; i < n; ++i) {
        const jet_resolve_transition_t key = tr[i];
        uint32_t j = i;
        while (j > 0u && tr[j - 1u].tick > key.tick) {
            tr[j] = tr[j - 1u];
            --j;
        }
        tr[j] = key;
    }
}

/* The rules of quantize.violation() for one side, on sorted transitions. */
static jet_resolve_status_t check_side(const jet_resolve_transition_t *tr, uint32_t n, uint8_t side,
                                       uint32_t min_on, uint32_t min_off)
{
    uint32_t i;
    uint8_t expect_open = 1u;
    int64_t last = -1;
    int64_t last_close = -1;
    int64_t open_tick = 0;
    for (i = 0u; i < n; ++i) {
        if (tr[i].side != side) {
            continue;
        }
        if (tr[i].tick <= last || tr[i].opens != expect_open) {
            return JET_RESOLVE_E_QUANTIZE;
        }
        if (tr[i].opens != 0u) {
            if (last_close >= 0 && tr[i].tick - last_close < (int64_t)min_off) {
                return JET_RESOLVE_E_QUANTIZE;
            }
            open_tick = tr[i].tick;
        } else {
            if (tr[i].tick - open_tick < (int64_t)min_on) {
                return JET_RESOLVE_E_QUANTIZE;
            }
            last_close = tr[i].tick;
        }
        last = tr[i].tick;
        expect_open = (uint8_t)(expect_open == 0u ? 1u : 0u);
    }
    return expect_open != 0u ? JET_RESOLVE_OK : JET_RESOLVE_E_QUANTIZE;
}

jet_resolve_status_t jet_resolve_build_edges(jet_resolve_transition_t *tr, uint32_t n,
                                             uint32_t positive_mask, uint32_t negative_mask,
                                             uint32_t min_on, uint32_t min_off,
                                             jet_edge_t *edge, uint32_t cap, uint32_t *count)
{
    uint32_t i;
    uint32_t out = 0u;
    uint8_t on[2] = {0u, 0u};
    jet_resolve_status_t st;

    if (tr == NULL || edge == NULL || count == NULL) {
        return JET_RESOLVE_E_NULL;
    }
    *count = 0u;
    if (n == 0u || n > JET_RESOLVE_MAX_TRANSITIONS) {
        return JET_RESOLVE_E_QUANTIZE;
    }
    for (i = 0u; i < n; ++i) {
        if (tr[i].tick < 0 || tr[i].tick > MAX_TICK || tr[i].side > 1u) {
            return JET_RESOLVE_E_QUANTIZE;
        }
    }
    sort_by_tick(tr, n);
    st = check_side(tr, n, 0u, min_on, min_off);
    if (st == JET_RESOLVE_OK) {
        st = check_side(tr, n, 1u, min_on, min_off);
    }
    if (st != JET_RESOLVE_OK || tr[0].tick != 0) {
        return JET_RESOLVE_E_QUANTIZE;
    }
    i = 0u;
    while (i < n) {
        const int64_t k = tr[i].tick;
        uint32_t mask;
        while (i < n && tr[i].tick == k) {
            on[tr[i].side] = tr[i].opens;
            ++i;
        }
        mask = (on[0] != 0u ? positive_mask : 0u) | (on[1] != 0u ? negative_mask : 0u);
        if (out >= cap) {
            return JET_RESOLVE_E_QUANTIZE;
        }
        edge[out].tick = (uint32_t)k;
        edge[out].mask = mask;
        ++out;
    }
    if (edge[out - 1u].mask != 0u) {
        return JET_RESOLVE_E_QUANTIZE;
    }
    *count = out;
    return JET_RESOLVE_OK;
}

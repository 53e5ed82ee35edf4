/*
 * jet_resolve.c - statuses and the integer edge builder of the re-solver
 * (jet_resolve.h). Integers only; every loop bounded by
 * JET_RESOLVE_MAX_TRANSITIONS (and the 32 jets of a mask). The minimum
 * on/off rule is jet_pulse.c's, the one the table validator applies.
 */
#include "jet_resolve.h"

#include <stddef.h>

#include "jet_pulse.h"
#include "jet_scheduler.h"

#define JET_RESOLVE_NAME_ENTRY(name) #name,
static const char *const jet_resolve_status_names[JET_RESOLVE_STATUS_COUNT] = {
    JET_RESOLVE_STATUS_LIST(JET_RESOLVE_NAME_ENTRY)
};
#undef JET_RESOLVE_NAME_ENTRY

const char *jet_resolve_status_name(jet_resolve_status_t status)
{
    /* The unsigned view also catches negative values; enums may be unsigned on some ABIs. */
    if ((unsigned int)status >= (unsigned int)JET_RESOLVE_STATUS_COUNT) {
        return "E_UNKNOWN";
    }
    return jet_resolve_status_names[status];
}

/* Stable insertion sort by tick: transitions of one tick keep their order. */
static void jet_resolve_sort_by_tick(jet_resolve_transition_t *tr, uint32_t n)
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

/* One side's transitions, sorted: strictly increasing ticks, alternating
 * open, close, ending closed (quantize.violation()'s "switch twice in one tick"). */
static jet_resolve_status_t jet_resolve_check_side(const jet_resolve_transition_t *tr, uint32_t n, uint8_t side)
{
    uint32_t i;
    uint8_t expect_open = 1u;
    int64_t last = -1;
    for (i = 0u; i < n; ++i) {
        if (tr[i].side != side) {
            continue;
        }
        if (tr[i].tick <= last || tr[i].opens != expect_open) {
            return JET_RESOLVE_E_QUANTIZE;
        }
        last = tr[i].tick;
        expect_open = (uint8_t)(expect_open == 0u ? 1u : 0u);
    }
    return expect_open != 0u ? JET_RESOLVE_OK : JET_RESOLVE_E_QUANTIZE;
}

/* The minimum on/off rule (jet_pulse.h) over the built edges. */
static jet_resolve_status_t jet_resolve_check_pulses(const jet_edge_t *edge, uint32_t count, uint32_t min_on,
                                         uint32_t min_off)
{
    jet_pulse_t pulses;
    uint32_t i;
    jet_pulse_init(&pulses, JET_TABLE_MAX_JETS, min_on, min_off);
    for (i = 0u; i < count; ++i) {
        if (jet_pulse_step(&pulses, edge[i].tick, edge[i].mask, NULL) != JET_PULSE_OK) {
            return JET_RESOLVE_E_QUANTIZE;
        }
    }
    return JET_RESOLVE_OK;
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
        if (tr[i].tick < 0 || tr[i].tick > (int64_t)JET_SCHED_MAX_TICK || tr[i].side > 1u) {
            return JET_RESOLVE_E_QUANTIZE;
        }
    }
    jet_resolve_sort_by_tick(tr, n);
    st = jet_resolve_check_side(tr, n, 0u);
    if (st == JET_RESOLVE_OK) {
        st = jet_resolve_check_side(tr, n, 1u);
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
    if (edge[out - 1u].mask != 0u || jet_resolve_check_pulses(edge, out, min_on, min_off) != JET_RESOLVE_OK) {
        return JET_RESOLVE_E_QUANTIZE;
    }
    *count = out;
    return JET_RESOLVE_OK;
}

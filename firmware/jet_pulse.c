/*
 * jet_pulse.c - see jet_pulse.h. Integers only; every loop bounded by
 * JET_TABLE_MAX_JETS.
 */
#include <stddef.h>
#include "jet_pulse.h"

void jet_pulse_init(jet_pulse_t *p, uint32_t jet_count, uint32_t min_on, uint32_t min_off)
{
    uint32_t j;

    for (j = 0u; j < JET_TABLE_MAX_JETS; ++j) {
        p->on_since[j] = 0u;
        p->off_since[j] = 0u;
    }
    p->ever_on = 0u;
    p->mask = 0u;
    p->jet_count = jet_count < JET_TABLE_MAX_JETS ? jet_count : JET_TABLE_MAX_JETS;
    p->min_on = min_on;
    p->min_off = min_off;
}

jet_pulse_status_t jet_pulse_step(jet_pulse_t *p, uint32_t tick, uint32_t mask, uint32_t *jet)
{
    const uint32_t turned_off = p->mask & ~mask;
    const uint32_t turned_on = mask & ~p->mask;
    uint32_t j;

    for (j = 0u; j < p->jet_count; ++j) {
        if (((turned_off >> j) & 1u) != 0u && tick - p->on_since[j] < p->min_on) {
            if (jet != NULL) {
                *jet = j;
            }
            return JET_PULSE_E_MIN_ON;
        }
    }
    for (j = 0u; j < p->jet_count; ++j) {
        if (((turned_on >> j) & 1u) != 0u && ((p->ever_on >> j) & 1u) != 0u &&
            tick - p->off_since[j] < p->min_off) {
            if (jet != NULL) {
                *jet = j;
            }
            return JET_PULSE_E_MIN_OFF;
        }
    }
    for (j = 0u; j < p->jet_count; ++j) {
        if (((turned_on >> j) & 1u) != 0u) {
            p->on_since[j] = tick;
        }
        if (((turned_off >> j) & 1u) != 0u) {
            p->off_since[j] = tick;
        }
    }
    p->ever_on |= mask;
    p->mask = mask;
    return JET_PULSE_OK;
}

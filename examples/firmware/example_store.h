/*
 * example_store.h - how a program plays a generated table safely: through the
 * table store (jet_table.h) rather than by loading the scheduler itself.
 *
 * The table compiled in (pc1r_table.c, from examples/paper_case1_robust.toml)
 * is encoded as a table image, validated against the on-board limits built
 * here from pc1r_config.h, staged and activated, exactly as an uplinked image
 * would be. jet_table_start() then re-checks the active copy's CRC before
 * each maneuver, and jet_table_scrub() stops a maneuver whose table has been
 * corrupted in RAM. Shared by examples/demo and examples/firmware.
 *
 * The ids are the example's own; a spacecraft has its real ones (and may
 * require authenticated images: docs/table-format.md).
 */
#ifndef EXAMPLE_STORE_H
#define EXAMPLE_STORE_H

#include <stddef.h>
#include <stdint.h>

#include "jet_table.h"
#include "pc1r_config.h"
#include "pc1r_table.h"

#define EXAMPLE_SPACECRAFT_ID 1u
#define EXAMPLE_TABLE_ID 1u
#define EXAMPLE_THRUSTER_CONFIG 1u
#define EXAMPLE_TABLE_VERSION 1u

/* What the spacecraft accepts: the spec's jets and valve limits; pc1r is
 * two-sided, so each positive jet opposes each negative one. */
static void example_limits(jet_table_limits_t *lim)
{
    static const jet_table_limits_t none;
    uint32_t a;
    uint32_t b;

    *lim = none;
    lim->spacecraft_id = EXAMPLE_SPACECRAFT_ID;
    lim->table_id = EXAMPLE_TABLE_ID;
    lim->thruster_config_id = EXAMPLE_THRUSTER_CONFIG;
    lim->tick_rate_hz = PC1R_TICK_RATE_HZ;
    lim->max_edges = JET_TABLE_MAX_EDGES;
    lim->jet_count = JET_TABLE_MAX_JETS;
    lim->allowed_mask[0] = PC1R_JETS_POSITIVE_MASK;
    lim->allowed_mask[1] = PC1R_JETS_NEGATIVE_MASK;
    lim->allowed_mask_count = 2u;
    for (a = 0u; a < JET_TABLE_MAX_JETS; ++a) {
        for (b = 0u; b < JET_TABLE_MAX_JETS; ++b) {
            if (((PC1R_JETS_POSITIVE_MASK >> a) & 1u) != 0u && ((PC1R_JETS_NEGATIVE_MASK >> b) & 1u) != 0u &&
                lim->forbidden_pair_count < JET_TABLE_MAX_PAIRS) {
                lim->forbidden_pair[lim->forbidden_pair_count].a = (uint8_t)a;
                lim->forbidden_pair[lim->forbidden_pair_count].b = (uint8_t)b;
                ++lim->forbidden_pair_count;
            }
        }
    }
    lim->min_on_ticks = PC1R_MIN_ON_TICKS;
    lim->min_off_ticks = PC1R_MIN_OFF_TICKS;
    lim->max_duration_ticks = JET_TABLE_MAX_DURATION;
}

/* Encode the compiled-in table, then init, stage and activate it in `store`
 * (the scheduler is left loaded, IDLE). The status of the first step that fails. */
static jet_table_status_t example_store_load(jet_table_store_t *store, jet_scheduler_t *sched)
{
    static uint8_t image[JET_TABLE_IMAGE_MAX];
    jet_table_limits_t lim;
    jet_table_info_t info;
    size_t len = 0u;
    jet_table_status_t st;

    example_limits(&lim);
    info.spacecraft_id = EXAMPLE_SPACECRAFT_ID;
    info.table_id = EXAMPLE_TABLE_ID;
    info.version = EXAMPLE_TABLE_VERSION;
    info.thruster_config_id = EXAMPLE_THRUSTER_CONFIG;
    info.tick_rate_hz = PC1R_TICK_RATE_HZ;
    info.duration_ticks = PC1R_DURATION_TICKS;
    st = jet_table_store_init(store, &lim);
    if (st == JET_TABLE_OK) {
        st = jet_table_encode(&info, pc1r_edges, image, sizeof image, &len);
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_stage(store, image, len);
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_activate(store, sched);
    }
    return st;
}

#endif /* EXAMPLE_STORE_H */

/*
 * example_store.h - how a program plays a generated table safely: through the
 * table store (jet_table.h) rather than by loading the scheduler itself.
 *
 * The table compiled in (pc1r_table.c, from examples/paper_case1_robust.toml)
 * is encoded as a table image, validated against the on-board limits
 * generated into pc1r_config.h, staged and activated (jet_table_load.h, part
 * of the runtime), exactly as an uplinked image would be. jet_table_start() then re-checks the active copy's CRC before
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
#include "jet_table_load.h"
#include "pc1r_config.h"
#include "pc1r_table.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EXAMPLE_SPACECRAFT_ID 1u
#define EXAMPLE_TABLE_ID 1u
#define EXAMPLE_THRUSTER_CONFIG 1u
#define EXAMPLE_TABLE_VERSION 1u

/* What the spacecraft accepts: the spec's jets, opposing pairs and valve
 * limits, as generated into pc1r_config.h (the same as `jetshape uplink
 * --limits-out` writes), with this spacecraft's ids. */
static const jet_table_limits_t example_limits =
    PC1R_TABLE_LIMITS(EXAMPLE_SPACECRAFT_ID, EXAMPLE_TABLE_ID, EXAMPLE_THRUSTER_CONFIG);

/* Init `store`, then encode, stage and activate the compiled-in table in it
 * with jet_table_load() (the scheduler is left loaded, IDLE). The status of
 * the first step that fails. */
static jet_table_status_t example_store_load(jet_table_store_t *store, jet_scheduler_t *sched)
{
    static uint8_t image[JET_TABLE_IMAGE_SIZE(PC1R_EDGE_COUNT)];
    jet_table_info_t info;
    jet_table_status_t st;

    info.spacecraft_id = EXAMPLE_SPACECRAFT_ID;
    info.table_id = EXAMPLE_TABLE_ID;
    info.version = EXAMPLE_TABLE_VERSION;
    info.thruster_config_id = EXAMPLE_THRUSTER_CONFIG;
    info.tick_rate_hz = PC1R_TICK_RATE_HZ;
    info.duration_ticks = PC1R_DURATION_TICKS;
    st = jet_table_store_init(store, &example_limits);
    if (st == JET_TABLE_OK) {
        st = jet_table_load(store, sched, &info, pc1r_edges, image, sizeof image);
    }
    return st;
}

#ifdef __cplusplus
}
#endif

#endif /* EXAMPLE_STORE_H */

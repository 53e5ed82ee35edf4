/*
 * jet_edge.h - the one data type every jetshape C module shares.
 *
 * An edge is one entry of a Schedule: from tick `tick` (counted from the
 * start of the maneuver) the jets whose bits are set in `mask` are open,
 * until the next edge. Edges are strictly increasing in tick; the last edge
 * of a valid schedule has mask 0 (all jets closed) and its tick is the
 * maneuver duration.
 */
#ifndef JET_EDGE_H
#define JET_EDGE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint32_t tick; /* ticks since the maneuver start */
    uint32_t mask; /* bit j set: jet j open from this tick on */
} jet_edge_t;

/* A read-only view of a schedule: `count` edges at `edge`. */
typedef struct {
    const jet_edge_t *edge;
    uint32_t count;
} jet_edges_t;

#ifdef __cplusplus
}
#endif

#endif /* JET_EDGE_H */

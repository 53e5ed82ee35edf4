/*
 * jet_table_load.h - a table the program holds (compiled in, or re-solved)
 * into the table store: encode -> (sign) -> stage -> activate.
 *
 * The glue every firmware writes around jet_table.h, so that a table built
 * into the program goes through exactly the checks an uplinked image does:
 * the image is validated against the store's limits, version floor and key
 * before it can be activated, and the scheduler plays the decoded copy.
 */
#ifndef JET_TABLE_LOAD_H
#define JET_TABLE_LOAD_H

#include <stddef.h>
#include <stdint.h>
#include "jet_edge.h"
#include "jet_scheduler.h"
#include "jet_table.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Encode `edges` with the header fields of `info` into image[0 .. cap-1]
 * (JET_TABLE_IMAGE_SIZE(edges.count) bytes; JET_TABLE_AUTH_IMAGE_SIZE when
 * the store requires authentication: then it is signed with the store's
 * auth.sign_key_id), stage it and activate it. The store must have been set
 * up (jet_table_store_init, _init_hooks or _recover). Returns the status of
 * the first step that fails: E_NULL, E_BUFFER (cap too small), the
 * validator's rule, E_KEY_UNKNOWN / E_MAC (signing), or jet_table_activate's
 * (E_BUSY while a maneuver runs: the image stays staged). On success the
 * scheduler is loaded (IDLE) with the new table; on failure the active
 * table and what the scheduler plays are unchanged. Not for the tick ISR.
 */
jet_table_status_t jet_table_load(jet_table_store_t *store, jet_scheduler_t *sched,
                                  const jet_table_info_t *info, jet_edges_t edges,
                                  uint8_t *image, size_t cap);

#ifdef __cplusplus
}
#endif

#endif /* JET_TABLE_LOAD_H */

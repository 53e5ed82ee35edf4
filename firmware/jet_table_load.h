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

/**
 * @brief A table the program holds into the store: encode, (sign), stage, activate.
 *
 * Encodes `edges` with the header fields of `info` into image[0 .. cap-1]
 * (JET_TABLE_IMAGE_SIZE(edges.count) bytes; JET_TABLE_AUTH_IMAGE_SIZE when
 * the store requires authentication: then it is signed with the store's
 * auth.sign_key_id), stages it and activates it. Returns the status of the
 * first step that fails. On success the scheduler is loaded (IDLE, granted:
 * start it with jet_table_start); on failure the active table and what the
 * scheduler plays are unchanged.
 *
 * @param[in,out] store  The store; NULL gives JET_TABLE_E_NULL.
 * @param[in,out] sched  The scheduler the store drives; NULL gives JET_TABLE_E_NULL.
 * @param[in]     info   Header fields (ids, version above the floor, tick rate in Hz, duration in
 *                       ticks); NULL gives JET_TABLE_E_NULL.
 * @param[in]     edges  The schedule (e.g. the generated <prefix>_edges).
 * @param[out]    image  Scratch for the image, cap bytes; NULL gives JET_TABLE_E_NULL. Not used
 *                       after the call (the store keeps the decoded copy).
 * @param[in]     cap    Bytes at image.
 * @retval JET_TABLE_OK        active; the scheduler loaded (IDLE).
 * @retval JET_TABLE_E_NULL    store, sched, info or image is NULL, edges.edge NULL with a count above
 *                             0, or the store requires authentication and has no MAC hook.
 * @retval JET_TABLE_E_BUFFER  cap is too small for the image (signed: 32 bytes more).
 * @retval JET_TABLE_E_KEY_UNKNOWN, JET_TABLE_E_MAC  signing failed (no key sign_key_id, hook failed).
 * @retval JET_TABLE_E_LIMITS  or any rule's status up to JET_TABLE_E_DURATION_MISMATCH: staging
 *                             refused the image (jet_table_stage).
 * @retval JET_TABLE_E_CORRUPT the decoded copy did not match (jet_table_stage).
 * @retval JET_TABLE_E_BUSY    a maneuver runs: the image stays staged, activate it later.
 * @retval JET_TABLE_E_PERSIST, JET_TABLE_E_SCHEDULER  activation refused (jet_table_activate).
 * @par Assumptions
 *     The store was set up (jet_table_store_init, _init_hooks or _recover).
 * @par ISR and reentrancy
 *     From a task, never an ISR: O(edges) encode and validation, MAC and floor hooks. Not
 *     reentrant for one store or one scheduler.
 */
jet_table_status_t jet_table_load(jet_table_store_t *store, jet_scheduler_t *sched,
                                  const jet_table_info_t *info, jet_edges_t edges,
                                  uint8_t *image, size_t cap);

#ifdef __cplusplus
}
#endif

#endif /* JET_TABLE_LOAD_H */

/*
 * jet_table_image.h - what the table store (jet_table_store.c) takes from
 * the image codec (jet_table_image.c). Internal to the runtime: firmware
 * calls the functions of jet_table.h.
 */
#ifndef JET_TABLE_IMAGE_H
#define JET_TABLE_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "jet_table.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Rules 0-20 on the image at p (in place); fills *h when the format rules hold.
 *
 * @param[in]  p      The image bytes; NULL gives JET_TABLE_E_NULL.
 * @param[in]  len    Bytes at p.
 * @param[in]  lim    The limits; NULL gives JET_TABLE_E_NULL.
 * @param[in]  floor  The image's version must exceed it (rule 14).
 * @param[in]  auth   The MAC hook; NULL allowed (no key on board).
 * @param[out] h      The decoded header; NULL gives JET_TABLE_E_NULL. Filled once rules 1-8 hold,
 *                    also when a later rule fails.
 * @retval JET_TABLE_OK      every rule holds.
 * @retval JET_TABLE_E_NULL  p, lim or h is NULL.
 * @retval JET_TABLE_E_LIMITS  or any later rule's status up to JET_TABLE_E_DURATION_MISMATCH:
 *                           the first rule broken (as jet_table_validate_auth).
 * @par Assumptions
 *     Internal to the runtime (jet_table_store.c, jet_table_image.c).
 * @par ISR and reentrancy
 *     Reentrant if auth->mac is; O(len). Not for the tick ISR.
 */
jet_table_status_t jet_table_validate_image(const uint8_t *p, size_t len, const jet_table_limits_t *lim,
                                            uint32_t floor, const jet_auth_t *auth, jet_table_header_t *h);

/**
 * @brief Record k of an image that passed jet_table_validate_image.
 *
 * @param[in] image  The validated image; not NULL (not checked).
 * @param[in] k      Record index, below the image's edge_count (not checked).
 * @return The edge (tick, mask) of record k.
 * @par Assumptions
 *     The image passed jet_table_validate_image and k < its edge_count: nothing is bounds-checked.
 * @par ISR and reentrancy
 *     O(1), no state; reentrant.
 */
jet_edge_t jet_table_image_edge(const uint8_t *image, uint32_t k);

/**
 * @brief CRC of the image a decoded table encodes to, without building the image.
 *
 * @param[in] h      The decoded header (its format says whether the MAC is covered); not NULL.
 * @param[in] edge   count edges; not NULL when count > 0.
 * @param[in] count  Edges at edge.
 * @return The CRC-32 (jet_crc32.h) of header, records and, for v2, MAC.
 * @par Assumptions
 *     Pointers are not checked (internal: the store passes its own slots).
 * @par ISR and reentrancy
 *     O(count), no state; reentrant.
 */
uint32_t jet_table_crc_of_decoded(const jet_table_header_t *h, const jet_edge_t *edge, uint32_t count);

/**
 * @brief A decoded table under `lim`: rules 0, 9a, 10-13 and 15-20.
 *
 * The version (14) is the store's to hold to its floor, the MAC (9b, 9c)
 * was checked on the image and the CRC covers it since.
 *
 * @param[in] lim   The limits in force; NULL gives JET_TABLE_E_NULL.
 * @param[in] h     The decoded header; not NULL (not checked).
 * @param[in] edge  h->edge_count edges; not NULL (not checked).
 * @retval JET_TABLE_OK      the table passes.
 * @retval JET_TABLE_E_NULL  lim is NULL.
 * @retval JET_TABLE_E_LIMITS  or another re-validation rule's status (jet_table.h,
 *                           "Re-validation"): the first rule broken.
 * @par Assumptions
 *     h->edge_count <= JET_TABLE_MAX_EDGES (the store checks it first, with the CRC).
 * @par ISR and reentrancy
 *     O(edge_count), no state; reentrant.
 */
jet_table_status_t jet_table_check_decoded(const jet_table_limits_t *lim, const jet_table_header_t *h,
                                           const jet_edge_t *edge);

#ifdef __cplusplus
}
#endif

#endif /* JET_TABLE_IMAGE_H */

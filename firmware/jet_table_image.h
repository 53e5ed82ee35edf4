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

/* Rules 0-20 on the image at p (in place); fills *h when the format rules hold. */
jet_table_status_t jet_table_validate_image(const uint8_t *p, size_t len, const jet_table_limits_t *lim,
                                            uint32_t floor, const jet_auth_t *auth, jet_table_header_t *h);

/* Record k of an image that passed jet_table_validate_image. */
jet_edge_t jet_table_image_edge(const uint8_t *image, uint32_t k);

/* CRC of the image a decoded table encodes to, without building the image. */
uint32_t jet_table_crc_of_decoded(const jet_table_header_t *h, const jet_edge_t *edge, uint32_t count);

/*
 * A decoded table (edge_count <= JET_TABLE_MAX_EDGES) under `lim`: rules 0,
 * 9a, 10-13 and 15-20. The version (14) is the store's to hold to its floor,
 * the MAC (9b, 9c) was checked on the image and the CRC covers it since.
 */
jet_table_status_t jet_table_check_decoded(const jet_table_limits_t *lim, const jet_table_header_t *h,
                                           const jet_edge_t *edge);

#ifdef __cplusplus
}
#endif

#endif /* JET_TABLE_IMAGE_H */

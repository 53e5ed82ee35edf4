/*
 * jet_auth.h - the authentication hook of table images (format v2).
 *
 * An authenticated image carries an HMAC-SHA-256 over its header and
 * records (docs/table-format.md, "Format v2"). jetshape computes no MAC
 * itself: the firmware hands the table module a hook that computes the MAC
 * with the spacecraft's key of a given key id, through the crypto library it
 * links (firmware/auth/jet_auth_mbedtls.h is an adapter for mbed TLS). Keys
 * never pass through this module; the hook's context holds them.
 *
 * The table module compares the MAC it is given with the one in the image
 * with jet_auth_equal(), whose running time does not depend on where (or
 * whether) the two differ.
 */
#ifndef JET_AUTH_H
#define JET_AUTH_H

#include <stddef.h>
#include <stdint.h>
#include "jet_constants.h"

#ifdef __cplusplus
extern "C" {
#endif

#define JET_AUTH_MAC_LEN JET_TABLE_MAC_LEN /* HMAC-SHA-256: 32 bytes */

typedef enum {
    JET_AUTH_OK = 0,         /* mac[] holds the MAC */
    JET_AUTH_E_UNKNOWN_KEY,  /* no key with this id */
    JET_AUTH_E_FAILED        /* the crypto library failed */
} jet_auth_status_t;

/* HMAC-SHA-256 of data[0 .. len-1] with the key `key_id` names, into mac. */
typedef jet_auth_status_t (*jet_auth_mac_fn)(void *ctx, uint32_t key_id, const uint8_t *data,
                                             size_t len, uint8_t mac[JET_AUTH_MAC_LEN]);

typedef struct {
    jet_auth_mac_fn mac;  /* NULL: no key on board (authenticated images are refused) */
    void *ctx;            /* passed to mac, e.g. the key table */
    uint32_t sign_key_id; /* the key the spacecraft signs its own tables with (re-solve) */
} jet_auth_t;

/**
 * @brief Compare two MACs in time independent of their content.
 *
 * Reads every byte whatever they hold and branches on none, so its running
 * time says nothing about where (or whether) a forged MAC differs.
 *
 * @param[in] a    len bytes; not NULL when len > 0 (not checked).
 * @param[in] b    len bytes; not NULL when len > 0 (not checked).
 * @param[in] len  Bytes to compare (JET_AUTH_MAC_LEN for a MAC).
 * @return 1 when a[0 .. len-1] equals b[0 .. len-1], else 0.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(len), no state; reentrant and ISR-safe.
 */
int jet_auth_equal(const uint8_t *a, const uint8_t *b, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* JET_AUTH_H */

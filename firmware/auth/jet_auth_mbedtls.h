/*
 * jet_auth_mbedtls.h - a jet_auth_t hook (jet_auth.h) on mbed TLS: HMAC-SHA-256
 * (RFC 2104) over mbed TLS's SHA-256, with the keys of a key table.
 *
 * Not part of jetshape_runtime: a firmware that verifies authenticated
 * tables with mbed TLS compiles this file and links its own mbed TLS build
 * (2.28 or 3.x); CMake target jetshape_auth_mbedtls where mbed TLS is found.
 * It uses mbed TLS's SHA-256 context, on the stack, rather than its generic
 * message-digest layer, which allocates from the heap.
 *
 *     static const uint8_t k1[32] = { ... };            (from the key store, never from source)
 *     static const jet_auth_key_t keys[] = { { 1u, k1, sizeof k1 } };
 *     static const jet_auth_keyring_t ring = { keys, 1u };
 *     jet_table_hooks_t hooks = { { jet_auth_mbedtls_hmac, (void *)&ring }, ... };
 */
#ifndef JET_AUTH_MBEDTLS_H
#define JET_AUTH_MBEDTLS_H

#include <stddef.h>
#include <stdint.h>
#include "jet_auth.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint32_t key_id;
    const uint8_t *secret;
    size_t secret_len; /* at least JET_AUTH_KEY_MIN_LEN (32; shorter: JET_AUTH_E_FAILED);
                          RFC 2104 hashes keys longer than 64 bytes */
} jet_auth_key_t;

typedef struct {
    const jet_auth_key_t *key;
    uint32_t count;
} jet_auth_keyring_t;

/* jet_auth_mac_fn: ctx is a const jet_auth_keyring_t *. */
jet_auth_status_t jet_auth_mbedtls_hmac(void *ctx, uint32_t key_id, const uint8_t *data, size_t len,
                                        uint8_t mac[JET_AUTH_MAC_LEN]);

#ifdef __cplusplus
}
#endif

#endif /* JET_AUTH_MBEDTLS_H */

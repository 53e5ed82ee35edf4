/*
 * jet_auth_mbedtls.c - see jet_auth_mbedtls.h. HMAC per RFC 2104:
 *     MAC = H((K0 ^ opad) || H((K0 ^ ipad) || data))
 * with H = SHA-256 (block 64 bytes), K0 the key padded with zeros to a block
 * (or H(key) padded, for a key longer than a block).
 */
#include "jet_auth_mbedtls.h"

#include "mbedtls/platform_util.h"
#include "mbedtls/sha256.h"
#include "mbedtls/version.h"

#if MBEDTLS_VERSION_MAJOR >= 3
#define JET_AUTH_MBEDTLS_SHA256_STARTS mbedtls_sha256_starts
#define JET_AUTH_MBEDTLS_SHA256_UPDATE mbedtls_sha256_update
#define JET_AUTH_MBEDTLS_SHA256_FINISH mbedtls_sha256_finish
#else
#define JET_AUTH_MBEDTLS_SHA256_STARTS mbedtls_sha256_starts_ret
#define JET_AUTH_MBEDTLS_SHA256_UPDATE mbedtls_sha256_update_ret
#define JET_AUTH_MBEDTLS_SHA256_FINISH mbedtls_sha256_finish_ret
#endif

#define JET_AUTH_MBEDTLS_BLOCK 64u

/* H(a || b); 0 on success. */
static int jet_auth_mbedtls_sha256_two(const uint8_t *a, size_t alen, const uint8_t *b, size_t blen,
                      uint8_t out[JET_AUTH_MAC_LEN])
{
    mbedtls_sha256_context c;
    int rc;

    mbedtls_sha256_init(&c);
    rc = JET_AUTH_MBEDTLS_SHA256_STARTS(&c, 0);
    if (rc == 0) {
        rc = JET_AUTH_MBEDTLS_SHA256_UPDATE(&c, a, alen);
    }
    if (rc == 0 && blen > 0u) {
        rc = JET_AUTH_MBEDTLS_SHA256_UPDATE(&c, b, blen);
    }
    if (rc == 0) {
        rc = JET_AUTH_MBEDTLS_SHA256_FINISH(&c, out);
    }
    mbedtls_sha256_free(&c);
    return rc;
}

static const jet_auth_key_t *jet_auth_mbedtls_find_key(const jet_auth_keyring_t *ring, uint32_t key_id)
{
    uint32_t i;

    for (i = 0u; i < ring->count; ++i) {
        if (ring->key[i].key_id == key_id) {
            return &ring->key[i];
        }
    }
    return NULL;
}

jet_auth_status_t jet_auth_mbedtls_hmac(void *ctx, uint32_t key_id, const uint8_t *data, size_t len,
                                        uint8_t mac[JET_AUTH_MAC_LEN])
{
    const jet_auth_keyring_t *ring = (const jet_auth_keyring_t *)ctx;
    const jet_auth_key_t *key;
    uint8_t k0[JET_AUTH_MBEDTLS_BLOCK];
    uint8_t pad[JET_AUTH_MBEDTLS_BLOCK];
    uint8_t inner[JET_AUTH_MAC_LEN];
    jet_auth_status_t st = JET_AUTH_OK;
    uint32_t i;

    if (ring == NULL || mac == NULL || (data == NULL && len > 0u) ||
        (ring->key == NULL && ring->count > 0u)) {
        return JET_AUTH_E_FAILED;
    }
    key = jet_auth_mbedtls_find_key(ring, key_id);
    if (key == NULL) {
        return JET_AUTH_E_UNKNOWN_KEY;
    }
    /* A short or empty key (an unprovisioned key store) would make MACs anyone can forge. */
    if (key->secret == NULL || key->secret_len < JET_AUTH_KEY_MIN_LEN) {
        return JET_AUTH_E_FAILED;
    }
    for (i = 0u; i < JET_AUTH_MBEDTLS_BLOCK; ++i) {
        k0[i] = 0u;
    }
    if (key->secret_len > JET_AUTH_MBEDTLS_BLOCK) {
        if (jet_auth_mbedtls_sha256_two(key->secret, key->secret_len, NULL, 0u, k0) != 0) {
            st = JET_AUTH_E_FAILED;
        }
    } else {
        for (i = 0u; i < key->secret_len; ++i) {
            k0[i] = key->secret[i];
        }
    }
    if (st == JET_AUTH_OK) {
        for (i = 0u; i < JET_AUTH_MBEDTLS_BLOCK; ++i) {
            pad[i] = (uint8_t)(k0[i] ^ 0x36u);
        }
        if (jet_auth_mbedtls_sha256_two(pad, JET_AUTH_MBEDTLS_BLOCK, data, len, inner) != 0) {
            st = JET_AUTH_E_FAILED;
        }
    }
    if (st == JET_AUTH_OK) {
        for (i = 0u; i < JET_AUTH_MBEDTLS_BLOCK; ++i) {
            pad[i] = (uint8_t)(k0[i] ^ 0x5Cu);
        }
        if (jet_auth_mbedtls_sha256_two(pad, JET_AUTH_MBEDTLS_BLOCK, inner, sizeof inner, mac) != 0) {
            st = JET_AUTH_E_FAILED;
        }
    }
    /* Key material must not outlive the call on the stack. */
    mbedtls_platform_zeroize(k0, sizeof k0);
    mbedtls_platform_zeroize(pad, sizeof pad);
    mbedtls_platform_zeroize(inner, sizeof inner);
    return st;
}

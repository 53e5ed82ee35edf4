/*
 * test_auth.c - authenticated table images (format v2) through the mbed TLS
 * adapter (firmware/auth/jet_auth_mbedtls.c) and the table module.
 *
 *   - the adapter computes HMAC-SHA-256 as RFC 4231 publishes it (all seven
 *     test cases), and refuses key ids it does not hold;
 *   - jet_auth_equal() tells equal from different at every byte and bit;
 *   - every shared vector (PYTHONPATH=testing python -m jetshape_testing.vectors), v1 and v2, gets its
 *     listed status from jet_table_validate_auth() and through a store with
 *     the key, and the C encoder and signer reproduce the v2 images byte for
 *     byte;
 *   - every single-bit flip of the body or the MAC of an authenticated image
 *     is rejected, also when the CRC is made consistent again (by the MAC,
 *     behind the format fields); an unknown key id is rejected; a store that
 *     requires authentication refuses v1 images; a failing crypto library
 *     fails closed.
 *
 * Host only: the target build has no mbed TLS (a firmware links its own).
 */
#include <stdio.h>
#include <string.h>

#include "unity.h"
#include "jet_auth.h"
#include "jet_auth_mbedtls.h"
#include "jet_crc32.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "jet_table_vectors.h"

static jet_table_store_t store;
static jet_scheduler_t sched;
static uint8_t buf[JET_TABLE_IMAGE_MAX + 64u];

static const jet_auth_key_t test_keys[1] = {
    { JET_VECTOR_KEY_ID, jet_vector_key_secret, sizeof jet_vector_key_secret } };
static const jet_auth_keyring_t ring = { test_keys, 1u };
static jet_auth_t auth;
static jet_table_hooks_t hooks;

static char text[160];

static const char *named(const char *what, jet_table_status_t expected, jet_table_status_t got)
{
    (void)snprintf(text, sizeof text, "%s: expected %s, got %s", what,
                   jet_table_status_name(expected), jet_table_status_name(got));
    return text;
}

#define ASSERT_STATUS_MSG(expected, actual, what)                                 \
    do {                                                                          \
        const jet_table_status_t e_ = (expected);                                 \
        const jet_table_status_t a_ = (actual);                                   \
        TEST_ASSERT_EQUAL_INT_MESSAGE((int)e_, (int)a_, named((what), e_, a_));   \
    } while (0)
#define ASSERT_STATUS(expected, actual) ASSERT_STATUS_MSG(expected, actual, #actual)

static const jet_vector_t *vector(const char *name)
{
    const jet_vector_t *v = jet_vector_named(name);
    TEST_ASSERT_NOT_NULL_MESSAGE(v, name);
    return v;
}

static void fix_crc(uint8_t *img, size_t len)
{
    const uint32_t c = jet_crc32(img, len - 4u);
    img[len - 4u] = (uint8_t)(c >> 24);
    img[len - 3u] = (uint8_t)(c >> 16);
    img[len - 2u] = (uint8_t)(c >> 8);
    img[len - 1u] = (uint8_t)c;
}

void setUp(void)
{
    auth.mac = jet_auth_mbedtls_hmac;
    auth.ctx = (void *)&ring;
    auth.sign_key_id = JET_VECTOR_KEY_ID;
    memset(&hooks, 0, sizeof hooks);
    hooks.auth = auth;
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init_hooks(&store, &jet_vector_limits, &hooks));
}

void tearDown(void)
{
}

/* ---- the adapter: RFC 4231 ---------------------------------------------- */

typedef struct {
    uint8_t key_byte;    /* the key: key_len copies of key_byte, or 0x01..0x19 (case 4) */
    uint32_t key_len;
    const char *data;    /* ASCII, or NULL: data_len copies of data_byte */
    uint8_t data_byte;
    uint32_t data_len;
    uint32_t mac_len;    /* 16 for case 5 (truncated), else 32 */
    uint8_t mac[32];
} rfc4231_case_t;

/* RFC 4231, section 4, HMAC-SHA-256 of test cases 1-7. */
static const rfc4231_case_t rfc4231[7] = {
    { 0x0Bu, 20u, "Hi There", 0u, 8u, 32u,
      { 0xb0, 0x34, 0x4c, 0x61, 0xd8, 0xdb, 0x38, 0x53, 0x5c, 0xa8, 0xaf, 0xce, 0xaf, 0x0b, 0xf1, 0x2b,
        0x88, 0x1d, 0xc2, 0x00, 0xc9, 0x83, 0x3d, 0xa7, 0x26, 0xe9, 0x37, 0x6c, 0x2e, 0x32, 0xcf, 0xf7 } },
    { 0u, 0u, "what do ya want for nothing?", 0u, 28u, 32u, /* key "Jefe" */
      { 0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e, 0x6a, 0x04, 0x24, 0x26, 0x08, 0x95, 0x75, 0xc7,
        0x5a, 0x00, 0x3f, 0x08, 0x9d, 0x27, 0x39, 0x83, 0x9d, 0xec, 0x58, 0xb9, 0x64, 0xec, 0x38, 0x43 } },
    { 0xAAu, 20u, NULL, 0xDDu, 50u, 32u,
      { 0x77, 0x3e, 0xa9, 0x1e, 0x36, 0x80, 0x0e, 0x46, 0x85, 0x4d, 0xb8, 0xeb, 0xd0, 0x91, 0x81, 0xa7,
        0x29, 0x59, 0x09, 0x8b, 0x3e, 0xf8, 0xc1, 0x22, 0xd9, 0x63, 0x55, 0x14, 0xce, 0xd5, 0x65, 0xfe } },
    { 0x01u, 25u, NULL, 0xCDu, 50u, 32u, /* key 0x01 0x02 ... 0x19 */
      { 0x82, 0x55, 0x8a, 0x38, 0x9a, 0x44, 0x3c, 0x0e, 0xa4, 0xcc, 0x81, 0x98, 0x99, 0xf2, 0x08, 0x3a,
        0x85, 0xf0, 0xfa, 0xa3, 0xe5, 0x78, 0xf8, 0x07, 0x7a, 0x2e, 0x3f, 0xf4, 0x67, 0x29, 0x66, 0x5b } },
    { 0x0Cu, 20u, "Test With Truncation", 0u, 20u, 16u,
      { 0xa3, 0xb6, 0x16, 0x74, 0x73, 0x10, 0x0e, 0xe0, 0x6e, 0x0c, 0x79, 0x6c, 0x29, 0x55, 0x55, 0x2b } },
    { 0xAAu, 131u, "Test Using Larger Than Block-Size Key - Hash Key First", 0u, 54u, 32u,
      { 0x60, 0xe4, 0x31, 0x59, 0x1e, 0xe0, 0xb6, 0x7f, 0x0d, 0x8a, 0x26, 0xaa, 0xcb, 0xf5, 0xb7, 0x7f,
        0x8e, 0x0b, 0xc6, 0x21, 0x37, 0x28, 0xc5, 0x14, 0x05, 0x46, 0x04, 0x0f, 0x0e, 0xe3, 0x7f, 0x54 } },
    { 0xAAu, 131u,
      "This is a test using a larger than block-size key and a larger than block-size data. "
      "The key needs to be hashed before being used by the HMAC algorithm.", 0u, 152u, 32u,
      { 0x9b, 0x09, 0xff, 0xa7, 0x1b, 0x94, 0x2f, 0xcb, 0x27, 0x63, 0x5f, 0xbc, 0xd5, 0xb0, 0xe9, 0x44,
        0xbf, 0xdc, 0x63, 0x64, 0x4f, 0x07, 0x13, 0x93, 0x8a, 0x7f, 0x51, 0x53, 0x5c, 0x3a, 0x35, 0xe2 } },
};

static void test_adapter_reproduces_rfc4231(void)
{
    uint32_t c;
    for (c = 0u; c < 7u; ++c) {
        const rfc4231_case_t *t = &rfc4231[c];
        uint8_t key[131];
        uint8_t data[160];
        uint8_t mac[JET_AUTH_MAC_LEN];
        jet_auth_key_t k;
        jet_auth_keyring_t r;
        uint32_t i;
        char msg[32];

        (void)snprintf(msg, sizeof msg, "RFC 4231 test case %lu", (unsigned long)(c + 1u));
        if (c == 1u) {
            memcpy(key, "Jefe", 4u);
            k.secret_len = 4u;
        } else {
            for (i = 0u; i < t->key_len; ++i) {
                key[i] = (uint8_t)(c == 3u ? i + 1u : t->key_byte);
            }
            k.secret_len = t->key_len;
        }
        if (t->data != NULL) {
            TEST_ASSERT_EQUAL_UINT32_MESSAGE(t->data_len, (uint32_t)strlen(t->data), msg);
            memcpy(data, t->data, t->data_len);
        } else {
            memset(data, t->data_byte, t->data_len);
        }
        k.key_id = 1000u + c;
        k.secret = key;
        r.key = &k;
        r.count = 1u;
        if (k.secret_len < JET_AUTH_KEY_MIN_LEN) {
            /* cases 1-5: keys of 4 to 25 bytes, shorter than any key jetshape makes */
            TEST_ASSERT_EQUAL_INT_MESSAGE(JET_AUTH_E_FAILED,
                                          jet_auth_mbedtls_hmac(&r, k.key_id, data, t->data_len, mac), msg);
            continue;
        }
        TEST_ASSERT_EQUAL_INT_MESSAGE(JET_AUTH_OK,
                                      jet_auth_mbedtls_hmac(&r, k.key_id, data, t->data_len, mac), msg);
        TEST_ASSERT_EQUAL_HEX8_ARRAY_MESSAGE(t->mac, mac, t->mac_len, msg);
        TEST_ASSERT_EQUAL_INT_MESSAGE(JET_AUTH_E_UNKNOWN_KEY,
                                      jet_auth_mbedtls_hmac(&r, k.key_id + 1u, data, t->data_len, mac), msg);
    }
}

static void test_adapter_refuses_bad_arguments(void)
{
    uint8_t mac[JET_AUTH_MAC_LEN];
    const jet_auth_keyring_t empty = { NULL, 0u };
    TEST_ASSERT_EQUAL_INT(JET_AUTH_E_FAILED, jet_auth_mbedtls_hmac(NULL, 9u, buf, 4u, mac));
    TEST_ASSERT_EQUAL_INT(JET_AUTH_E_FAILED, jet_auth_mbedtls_hmac((void *)&ring, 9u, NULL, 4u, mac));
    TEST_ASSERT_EQUAL_INT(JET_AUTH_E_UNKNOWN_KEY, jet_auth_mbedtls_hmac((void *)&empty, 9u, buf, 4u, mac));
}

/* An on-board key of 0 bytes (an empty key store) or fewer than 32 is refused,
 * and an image "authenticated" under it is not accepted. */
static void test_adapter_refuses_a_short_key(void)
{
    static const uint8_t secret[JET_AUTH_KEY_MIN_LEN] = { 0 };
    const uint32_t lengths[3] = { 0u, 1u, JET_AUTH_KEY_MIN_LEN - 1u };
    uint8_t mac[JET_AUTH_MAC_LEN];
    uint32_t i;

    for (i = 0u; i < 3u; ++i) {
        const jet_auth_key_t k = { 9u, secret, lengths[i] };
        const jet_auth_keyring_t r = { &k, 1u };
        jet_auth_t a;
        uint8_t img[JET_TABLE_IMAGE_MAX];
        size_t n = jet_vector_valid_as(5u, img, sizeof img);

        TEST_ASSERT_EQUAL_INT(JET_AUTH_E_FAILED, jet_auth_mbedtls_hmac((void *)&r, 9u, buf, 4u, mac));
        a.mac = jet_auth_mbedtls_hmac;
        a.ctx = (void *)&r;
        a.sign_key_id = 9u;
        ASSERT_STATUS(JET_TABLE_E_MAC, jet_table_sign(&a, 9u, img, n, sizeof img, &n));
    }
    {
        const jet_auth_key_t k = { 9u, secret, JET_AUTH_KEY_MIN_LEN };
        const jet_auth_keyring_t r = { &k, 1u };
        TEST_ASSERT_EQUAL_INT(JET_AUTH_OK, jet_auth_mbedtls_hmac((void *)&r, 9u, buf, 4u, mac));
    }
}

/* ---- constant-time compare -------------------------------------------- */

static void test_equal_tells_every_byte_and_bit(void)
{
    uint8_t a[JET_AUTH_MAC_LEN];
    uint8_t b[JET_AUTH_MAC_LEN];
    uint32_t i;
    uint32_t bit;
    for (i = 0u; i < sizeof a; ++i) {
        a[i] = (uint8_t)(i * 37u + 11u);
    }
    memcpy(b, a, sizeof a);
    TEST_ASSERT_EQUAL_INT(1, jet_auth_equal(a, b, sizeof a));
    TEST_ASSERT_EQUAL_INT(1, jet_auth_equal(a, b, 0u));
    for (i = 0u; i < sizeof a; ++i) {
        for (bit = 0u; bit < 8u; ++bit) {
            b[i] = (uint8_t)(a[i] ^ (1u << bit));
            TEST_ASSERT_EQUAL_INT(0, jet_auth_equal(a, b, sizeof a));
            b[i] = a[i];
        }
        b[i] = (uint8_t)~a[i];
        TEST_ASSERT_EQUAL_INT(0, jet_auth_equal(a, b, sizeof a));
        b[i] = a[i];
    }
}

/* ---- the shared vectors, with the key ---------------------------------- */

static void test_every_vector_gets_its_status_with_the_key(void)
{
    uint32_t i;
    uint32_t authenticated = 0u;
    for (i = 0u; i < JET_VECTOR_COUNT; ++i) {
        const jet_vector_t *v = &jet_vectors[i];
        jet_table_status_t st;
        ASSERT_STATUS_MSG(v->status, jet_table_validate_auth(v->bytes, v->len, jet_vector_limits_of(v), v->floor, &auth),
                          v->name);
        /* through a store holding the key, base_v4 active where the floor says so */
        setUp();
        ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init_hooks(&store, jet_vector_limits_of(v), &hooks));
        if (v->floor != 0u) {
            const jet_vector_t *b = vector("base_v4");
            ASSERT_STATUS(JET_TABLE_OK, jet_table_stage(&store, b->bytes, b->len));
            ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
        }
        st = jet_table_stage(&store, v->bytes, v->len);
        ASSERT_STATUS_MSG(v->status, st, v->name);
        if (st == JET_TABLE_OK) {
            ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_activate(&store, &sched), v->name);
            ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_start(&store, &sched, 0u), v->name);
            TEST_ASSERT_EQUAL_UINT32_MESSAGE(v->info.version, jet_table_active_version(&store), v->name);
        } else {
            TEST_ASSERT_EQUAL_UINT32_MESSAGE(v->floor, jet_table_active_version(&store), v->name);
        }
        authenticated += (uint32_t)v->needs_key;
    }
    TEST_ASSERT_TRUE(authenticated >= 10u);
}

static void test_c_encoder_and_signer_reproduce_the_v2_vectors(void)
{
    uint32_t i;
    uint32_t compared = 0u;
    for (i = 0u; i < JET_VECTOR_COUNT; ++i) {
        const jet_vector_t *v = &jet_vectors[i];
        jet_edges_t e;
        size_t n = 0u;
        size_t m = 0u;
        if (!v->has_table || !v->sign) {
            continue;
        }
        e.edge = v->edges;
        e.count = v->edge_count;
        memset(buf, 0xA5, sizeof buf);
        ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_encode(&v->info, e, buf, sizeof buf, &n), v->name);
        ASSERT_STATUS_MSG(JET_TABLE_OK, jet_table_sign(&auth, JET_VECTOR_KEY_ID, buf, n, sizeof buf, &m), v->name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(v->len, (uint32_t)m, v->name);
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(v->bytes, buf, v->len, v->name);
        TEST_ASSERT_EQUAL_HEX8_MESSAGE(0xA5u, buf[m], v->name);
        ++compared;
    }
    TEST_ASSERT_TRUE(compared >= 5u);
}

static void test_sign_refuses(void)
{
    const jet_vector_t *v = vector("valid");
    const jet_vector_t *s = vector("auth_valid");
    jet_auth_t none = auth;
    size_t m = 1u;
    memcpy(buf, v->bytes, v->len);
    ASSERT_STATUS(JET_TABLE_E_BUFFER, jet_table_sign(&auth, JET_VECTOR_KEY_ID, buf, v->len, v->len + 31u, &m));
    TEST_ASSERT_EQUAL_UINT32(0u, (uint32_t)m);
    memcpy(buf, v->bytes, v->len);
    ASSERT_STATUS(JET_TABLE_E_KEY_UNKNOWN, jet_table_sign(&auth, JET_VECTOR_KEY_ID + 1u, buf, v->len, sizeof buf, &m));
    memcpy(buf, s->bytes, s->len);
    ASSERT_STATUS(JET_TABLE_E_FORMAT_VERSION, jet_table_sign(&auth, JET_VECTOR_KEY_ID, buf, s->len, sizeof buf, &m));
    memcpy(buf, vector("crc_flipped")->bytes, v->len);
    ASSERT_STATUS(JET_TABLE_E_CRC, jet_table_sign(&auth, JET_VECTOR_KEY_ID, buf, v->len, sizeof buf, &m));
    none.mac = NULL;
    ASSERT_STATUS(JET_TABLE_E_NULL, jet_table_sign(&none, JET_VECTOR_KEY_ID, buf, v->len, sizeof buf, &m));
}

/* ---- tampering --------------------------------------------------------- */

static void test_every_single_bit_flip_of_body_or_mac_is_rejected(void)
{
    const jet_vector_t *v = vector("auth_valid");
    const size_t mac_end = v->len - 4u;
    uint32_t byte;
    uint32_t by_mac = 0u;
    for (byte = 0u; byte < mac_end; ++byte) {
        uint32_t bit;
        for (bit = 0u; bit < 8u; ++bit) {
            jet_table_status_t st;
            memcpy(buf, v->bytes, v->len);
            buf[byte] = (uint8_t)(buf[byte] ^ (1u << bit));
            st = jet_table_validate_auth(buf, v->len, &jet_vector_limits, v->floor, &auth);
            TEST_ASSERT_TRUE_MESSAGE(st != JET_TABLE_OK, "a flip was accepted");
            fix_crc(buf, v->len); /* a forger can always recompute the CRC */
            st = jet_table_validate_auth(buf, v->len, &jet_vector_limits, v->floor, &auth);
            TEST_ASSERT_TRUE_MESSAGE(st != JET_TABLE_OK, "a flip with a consistent CRC was accepted");
            if (byte >= JET_TABLE_HEADER_LEN ||
                (byte >= JET_TABLE_OFF_SPACECRAFT_ID && byte < JET_TABLE_OFF_EDGE_COUNT)) {
                ASSERT_STATUS_MSG(JET_TABLE_E_MAC, st, "record, MAC or header content flipped");
                ++by_mac;
            }
            ASSERT_STATUS_MSG(st, jet_table_stage(&store, buf, v->len), "stage as validate");
        }
    }
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_active_version(&store));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));
    TEST_ASSERT_TRUE(by_mac >= 8u * (mac_end - JET_TABLE_HEADER_LEN));
}

static void test_unknown_key_and_no_key_are_refused(void)
{
    const jet_vector_t *v = vector("auth_valid");
    jet_auth_t none = auth;
    ASSERT_STATUS(JET_TABLE_E_KEY_UNKNOWN,
                  jet_table_validate_auth(vector("auth_unknown_key")->bytes, vector("auth_unknown_key")->len,
                                          &jet_vector_limits, 4u, &auth));
    ASSERT_STATUS(JET_TABLE_E_KEY_UNKNOWN, jet_table_validate(v->bytes, v->len, &jet_vector_limits, 4u));
    none.mac = NULL;
    ASSERT_STATUS(JET_TABLE_E_KEY_UNKNOWN, jet_table_validate_auth(v->bytes, v->len, &jet_vector_limits, 4u, &none));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init(&store, &jet_vector_limits)); /* no hooks */
    ASSERT_STATUS(JET_TABLE_E_KEY_UNKNOWN, jet_table_stage(&store, v->bytes, v->len));
}

static jet_auth_status_t broken_library(void *ctx, uint32_t key_id, const uint8_t *data, size_t len,
                                        uint8_t mac[JET_AUTH_MAC_LEN])
{
    (void)ctx;
    (void)key_id;
    (void)data;
    (void)len;
    memset(mac, 0, JET_AUTH_MAC_LEN);
    return JET_AUTH_E_FAILED;
}

static void test_a_failing_library_fails_closed(void)
{
    const jet_vector_t *v = vector("auth_valid");
    jet_auth_t broken = auth;
    broken.mac = broken_library;
    ASSERT_STATUS(JET_TABLE_E_MAC, jet_table_validate_auth(v->bytes, v->len, &jet_vector_limits, 4u, &broken));
}

static void test_store_requiring_authentication(void)
{
    const jet_vector_t *plain = vector("valid");
    const jet_vector_t *signed_v5 = vector("auth_valid");
    ASSERT_STATUS(JET_TABLE_OK, jet_table_store_init_hooks(&store, &jet_vector_limits_auth, &hooks));
    ASSERT_STATUS(JET_TABLE_E_UNAUTHENTICATED, jet_table_stage(&store, plain->bytes, plain->len));
    ASSERT_STATUS(JET_TABLE_E_UNAUTHENTICATED,
                  jet_table_stage(&store, vector("base_v4")->bytes, vector("base_v4")->len));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_table_staged_version(&store));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_stage(&store, signed_v5->bytes, signed_v5->len));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_activate(&store, &sched));
    ASSERT_STATUS(JET_TABLE_OK, jet_table_start(&store, &sched, 0u));
    TEST_ASSERT_EQUAL_HEX32(signed_v5->edges[0].mask, jet_scheduler_tick(&sched, 0u));
    /* a stored v2 table is re-checked like any other (its MAC is part of the CRC) */
    ASSERT_STATUS(JET_TABLE_OK, jet_table_scrub(&store, &sched));
    ((jet_table_header_t *)(void *)&store.slot[JET_TABLE_COMMIT_ACTIVE(store.commit)].header)->mac[5] ^= 1u;
    ASSERT_STATUS(JET_TABLE_E_CORRUPT, jet_table_scrub(&store, &sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_ABORTED, jet_scheduler_state(&sched));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_adapter_reproduces_rfc4231);
    RUN_TEST(test_adapter_refuses_bad_arguments);
    RUN_TEST(test_adapter_refuses_a_short_key);
    RUN_TEST(test_equal_tells_every_byte_and_bit);
    RUN_TEST(test_every_vector_gets_its_status_with_the_key);
    RUN_TEST(test_c_encoder_and_signer_reproduce_the_v2_vectors);
    RUN_TEST(test_sign_refuses);
    RUN_TEST(test_every_single_bit_flip_of_body_or_mac_is_rejected);
    RUN_TEST(test_unknown_key_and_no_key_are_refused);
    RUN_TEST(test_a_failing_library_fails_closed);
    RUN_TEST(test_store_requiring_authentication);
    return UNITY_END();
}

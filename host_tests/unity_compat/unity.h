/*
 * unity.h - jetshape's Unity-API-compatible test harness.
 *
 * Why this exists: the host tests are written against the Unity test
 * framework's API, but Unity is not packaged in any registry our build
 * machines reach and its source must not be copied into this repository.
 * When no real Unity is found (see host_tests/CMakeLists.txt) the tests are
 * built against this file instead. It was written by this project from
 * Unity's documented behaviour, not from Unity's source.
 *
 * Rules: it provides only the macros listed in README.md, each with the same
 * meaning as in Unity, and prints Unity's result format. Every test must
 * also compile unchanged, and pass, against the real Unity: never use a
 * macro or helper here that Unity does not have. Functions named jet_unity_*
 * are this harness's internals; tests must not call them.
 */
#ifndef JET_UNITY_COMPAT_H
#define JET_UNITY_COMPAT_H

#include <stddef.h>
#include <stdint.h>

/* Each test file defines these; they run around every test, as in Unity. */
void setUp(void);
void tearDown(void);

typedef enum {
    JET_UNITY_DEC, /* print as unsigned decimal */
    JET_UNITY_HEX8,
    JET_UNITY_HEX16,
    JET_UNITY_HEX32
} jet_unity_style_t;

void jet_unity_begin(const char *file);
int jet_unity_end(void);
void jet_unity_run(void (*test)(void), const char *name, int line);

void jet_unity_fail(const char *msg, int line);
void jet_unity_ignore(const char *msg, int line);
void jet_unity_true(int cond, int want, const char *msg, int line);
void jet_unity_null(const void *p, int want_null, const char *msg, int line);
void jet_unity_int(intmax_t expected, intmax_t actual, const char *msg, int line);
void jet_unity_uint(uintmax_t expected, uintmax_t actual, jet_unity_style_t style,
                    const char *msg, int line);
void jet_unity_memory(const void *expected, const void *actual, size_t len,
                      const char *msg, int line);
void jet_unity_u8_array(const uint8_t *expected, const uint8_t *actual, size_t n,
                        jet_unity_style_t style, const char *msg, int line);
void jet_unity_u32_array(const uint32_t *expected, const uint32_t *actual, size_t n,
                         const char *msg, int line);
void jet_unity_double_within(double delta, double expected, double actual,
                             const char *msg, int line);

/* Running tests */
#define UNITY_BEGIN() jet_unity_begin(__FILE__)
#define UNITY_END() jet_unity_end()
#define RUN_TEST(func) jet_unity_run((func), #func, __LINE__)

/* Failing and ignoring */
#define TEST_FAIL_MESSAGE(msg) jet_unity_fail((msg), __LINE__)
#define TEST_FAIL() jet_unity_fail(NULL, __LINE__)
#define TEST_IGNORE_MESSAGE(msg) jet_unity_ignore((msg), __LINE__)
#define TEST_IGNORE() jet_unity_ignore(NULL, __LINE__)

/* Booleans and pointers */
#define TEST_ASSERT_TRUE_MESSAGE(c, msg) jet_unity_true((c) ? 1 : 0, 1, (msg), __LINE__)
#define TEST_ASSERT_FALSE_MESSAGE(c, msg) jet_unity_true((c) ? 1 : 0, 0, (msg), __LINE__)
#define TEST_ASSERT_MESSAGE(c, msg) TEST_ASSERT_TRUE_MESSAGE(c, msg)
#define TEST_ASSERT_TRUE(c) TEST_ASSERT_TRUE_MESSAGE(c, NULL)
#define TEST_ASSERT_FALSE(c) TEST_ASSERT_FALSE_MESSAGE(c, NULL)
#define TEST_ASSERT(c) TEST_ASSERT_TRUE_MESSAGE(c, NULL)
#define TEST_ASSERT_NULL_MESSAGE(p, msg) jet_unity_null((const void *)(p), 1, (msg), __LINE__)
#define TEST_ASSERT_NOT_NULL_MESSAGE(p, msg) jet_unity_null((const void *)(p), 0, (msg), __LINE__)
#define TEST_ASSERT_NULL(p) TEST_ASSERT_NULL_MESSAGE(p, NULL)
#define TEST_ASSERT_NOT_NULL(p) TEST_ASSERT_NOT_NULL_MESSAGE(p, NULL)

/* Integers. As in Unity, the signed forms compare at full width and each
 * unsigned width first converts both sides to that width. */
#define TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, msg) \
    jet_unity_int((intmax_t)(e), (intmax_t)(a), (msg), __LINE__)
#define TEST_ASSERT_EQUAL_INT(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_MESSAGE(e, a, msg) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, msg)
#define TEST_ASSERT_EQUAL(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, NULL)

#define JET_UNITY_UINT_(T, style, e, a, msg) \
    jet_unity_uint((uintmax_t)(T)(e), (uintmax_t)(T)(a), (style), (msg), __LINE__)
#define TEST_ASSERT_EQUAL_UINT_MESSAGE(e, a, msg) JET_UNITY_UINT_(unsigned int, JET_UNITY_DEC, e, a, msg)
#define TEST_ASSERT_EQUAL_UINT8_MESSAGE(e, a, msg) JET_UNITY_UINT_(uint8_t, JET_UNITY_DEC, e, a, msg)
#define TEST_ASSERT_EQUAL_UINT16_MESSAGE(e, a, msg) JET_UNITY_UINT_(uint16_t, JET_UNITY_DEC, e, a, msg)
#define TEST_ASSERT_EQUAL_UINT32_MESSAGE(e, a, msg) JET_UNITY_UINT_(uint32_t, JET_UNITY_DEC, e, a, msg)
#define TEST_ASSERT_EQUAL_HEX8_MESSAGE(e, a, msg) JET_UNITY_UINT_(uint8_t, JET_UNITY_HEX8, e, a, msg)
#define TEST_ASSERT_EQUAL_HEX16_MESSAGE(e, a, msg) JET_UNITY_UINT_(uint16_t, JET_UNITY_HEX16, e, a, msg)
#define TEST_ASSERT_EQUAL_HEX32_MESSAGE(e, a, msg) JET_UNITY_UINT_(uint32_t, JET_UNITY_HEX32, e, a, msg)
#define TEST_ASSERT_EQUAL_UINT(e, a) TEST_ASSERT_EQUAL_UINT_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_UINT8(e, a) TEST_ASSERT_EQUAL_UINT8_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_UINT16(e, a) TEST_ASSERT_EQUAL_UINT16_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_UINT32(e, a) TEST_ASSERT_EQUAL_UINT32_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_HEX8(e, a) TEST_ASSERT_EQUAL_HEX8_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_HEX16(e, a) TEST_ASSERT_EQUAL_HEX16_MESSAGE(e, a, NULL)
#define TEST_ASSERT_EQUAL_HEX32(e, a) TEST_ASSERT_EQUAL_HEX32_MESSAGE(e, a, NULL)

/* Memory and arrays (a length of 0 fails, as in Unity) */
#define TEST_ASSERT_EQUAL_MEMORY_MESSAGE(e, a, len, msg) \
    jet_unity_memory((e), (a), (size_t)(len), (msg), __LINE__)
#define TEST_ASSERT_EQUAL_MEMORY(e, a, len) TEST_ASSERT_EQUAL_MEMORY_MESSAGE(e, a, len, NULL)
#define TEST_ASSERT_EQUAL_UINT8_ARRAY_MESSAGE(e, a, n, msg) \
    jet_unity_u8_array((e), (a), (size_t)(n), JET_UNITY_DEC, (msg), __LINE__)
#define TEST_ASSERT_EQUAL_HEX8_ARRAY_MESSAGE(e, a, n, msg) \
    jet_unity_u8_array((e), (a), (size_t)(n), JET_UNITY_HEX8, (msg), __LINE__)
#define TEST_ASSERT_EQUAL_UINT32_ARRAY_MESSAGE(e, a, n, msg) \
    jet_unity_u32_array((e), (a), (size_t)(n), (msg), __LINE__)
#define TEST_ASSERT_EQUAL_UINT8_ARRAY(e, a, n) TEST_ASSERT_EQUAL_UINT8_ARRAY_MESSAGE(e, a, n, NULL)
#define TEST_ASSERT_EQUAL_HEX8_ARRAY(e, a, n) TEST_ASSERT_EQUAL_HEX8_ARRAY_MESSAGE(e, a, n, NULL)
#define TEST_ASSERT_EQUAL_UINT32_ARRAY(e, a, n) TEST_ASSERT_EQUAL_UINT32_ARRAY_MESSAGE(e, a, n, NULL)

/* Doubles: passes when |expected - actual| <= delta */
#define TEST_ASSERT_DOUBLE_WITHIN_MESSAGE(delta, e, a, msg) \
    jet_unity_double_within((double)(delta), (double)(e), (double)(a), (msg), __LINE__)
#define TEST_ASSERT_DOUBLE_WITHIN(delta, e, a) TEST_ASSERT_DOUBLE_WITHIN_MESSAGE(delta, e, a, NULL)

#endif /* JET_UNITY_COMPAT_H */

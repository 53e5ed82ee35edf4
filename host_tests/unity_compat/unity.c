/*
 * unity.c - jetshape's Unity-API-compatible harness (see unity.h, README.md).
 *
 * A failing assertion prints its result line and jumps back to the runner,
 * which is how Unity stops a test at its first failure; tearDown still runs.
 * Output follows Unity's format so CI logs read the same with either:
 *   file:line:test:PASS | file:line:test:FAIL: detail | file:line:test:IGNORE
 *   -----------------------
 *   N Tests M Failures K Ignored
 *   OK | FAIL
 */
#include <math.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>
#include "unity.h"

#define DETAIL_LEN 256

static struct {
    const char *file;
    const char *test;
    int test_line;
    unsigned tests;
    unsigned failures;
    unsigned ignored;
    int failed;      /* current test failed */
    int was_ignored; /* current test ignored */
    int in_test;     /* an assertion outside RUN_TEST has nowhere to jump */
    jmp_buf abort_test;
} run;

static void result_prefix(int line)
{
    printf("%s:%d:%s:", run.file, line, run.test);
}

static void append_message(const char *msg)
{
    if (msg != NULL) {
        printf(". %s", msg);
    }
}

static void stop_test(void)
{
    fflush(stdout);
    if (run.in_test) {
        longjmp(run.abort_test, 1);
    }
}

/* Every failure ends here: one result line, then out of the test. */
static void fail_with(const char *detail, const char *msg, int line)
{
    /* A failure in tearDown after a failed test is not a second result. */
    if (!run.failed) {
        run.failed = 1;
        ++run.failures;
        result_prefix(line);
        printf("FAIL");
        if (detail != NULL) {
            printf(": %s", detail);
            append_message(msg);
        } else if (msg != NULL) {
            printf(": %s", msg);
        }
        printf("\n");
    }
    stop_test();
}

void jet_unity_begin(const char *file)
{
    memset(&run, 0, sizeof run);
    run.file = file;
    run.test = "";
}

int jet_unity_end(void)
{
    printf("\n-----------------------\n");
    printf("%u Tests %u Failures %u Ignored \n", run.tests, run.failures, run.ignored);
    printf("%s\n", run.failures == 0u ? "OK" : "FAIL");
    fflush(stdout);
    return (int)run.failures;
}

void jet_unity_run(void (*test)(void), const char *name, int line)
{
    run.test = name;
    run.test_line = line;
    run.failed = 0;
    run.was_ignored = 0;
    run.in_test = 1;
    ++run.tests;
    if (setjmp(run.abort_test) == 0) {
        setUp();
        test();
    }
    if (setjmp(run.abort_test) == 0) {
        tearDown();
    }
    run.in_test = 0;
    if (!run.failed && !run.was_ignored) {
        result_prefix(line);
        printf("PASS\n");
    }
    fflush(stdout);
}

void jet_unity_fail(const char *msg, int line)
{
    fail_with(NULL, msg, line);
}

void jet_unity_ignore(const char *msg, int line)
{
    if (!run.failed && !run.was_ignored) {
        run.was_ignored = 1;
        ++run.ignored;
        result_prefix(line);
        printf("IGNORE");
        if (msg != NULL) {
            printf(": %s", msg);
        }
        printf("\n");
    }
    stop_test();
}

void jet_unity_true(int cond, int want, const char *msg, int line)
{
    if (cond != want) {
        fail_with(want ? "Expected TRUE Was FALSE" : "Expected FALSE Was TRUE", msg, line);
    }
}

void jet_unity_null(const void *p, int want_null, const char *msg, int line)
{
    if (want_null && p != NULL) {
        fail_with("Expected NULL", msg, line);
    } else if (!want_null && p == NULL) {
        fail_with("Expected Non-NULL", msg, line);
    }
}

void jet_unity_int(intmax_t expected, intmax_t actual, const char *msg, int line)
{
    char detail[DETAIL_LEN];

    if (expected != actual) {
        snprintf(detail, sizeof detail, "Expected %lld Was %lld", (long long)expected, (long long)actual);
        fail_with(detail, msg, line);
    }
}

static void format_uint(char *out, size_t len, uintmax_t v, jet_unity_style_t style)
{
    switch (style) {
    case JET_UNITY_HEX8:
        snprintf(out, len, "0x%02llX", (unsigned long long)v);
        break;
    case JET_UNITY_HEX16:
        snprintf(out, len, "0x%04llX", (unsigned long long)v);
        break;
    case JET_UNITY_HEX32:
        snprintf(out, len, "0x%08llX", (unsigned long long)v);
        break;
    case JET_UNITY_DEC:
    default:
        snprintf(out, len, "%llu", (unsigned long long)v);
        break;
    }
}

static void uint_mismatch(const char *prefix, uintmax_t expected, uintmax_t actual,
                          jet_unity_style_t style, const char *msg, int line)
{
    char e[32];
    char a[32];
    char detail[DETAIL_LEN];

    format_uint(e, sizeof e, expected, style);
    format_uint(a, sizeof a, actual, style);
    snprintf(detail, sizeof detail, "%sExpected %s Was %s", prefix, e, a);
    fail_with(detail, msg, line);
}

void jet_unity_uint(uintmax_t expected, uintmax_t actual, jet_unity_style_t style,
                    const char *msg, int line)
{
    if (expected != actual) {
        uint_mismatch("", expected, actual, style, msg, line);
    }
}

/* Unity's rules for what may be compared at all; 0 if the comparison must
 * not go on (reached only when failing outside a test could not jump out). */
static int comparable(const void *expected, const void *actual, size_t n,
                      const char *msg, int line)
{
    if (n == 0u) {
        fail_with("Nothing to compare: length 0", msg, line);
        return 0;
    }
    if (expected == NULL && actual != NULL) {
        fail_with("Expected a NULL array", msg, line);
        return 0;
    }
    if (expected != NULL && actual == NULL) {
        fail_with("Actual array is NULL", msg, line);
        return 0;
    }
    return 1;
}

static void element_mismatch(const char *what, size_t i, uintmax_t expected, uintmax_t actual,
                             jet_unity_style_t style, const char *msg, int line)
{
    char prefix[64];

    snprintf(prefix, sizeof prefix, "%s %lu ", what, (unsigned long)i);
    uint_mismatch(prefix, expected, actual, style, msg, line);
}

void jet_unity_memory(const void *expected, const void *actual, size_t len,
                      const char *msg, int line)
{
    const unsigned char *e = (const unsigned char *)expected;
    const unsigned char *a = (const unsigned char *)actual;
    size_t i;

    if (!comparable(expected, actual, len, msg, line) || e == a) {
        return;
    }
    for (i = 0u; i < len; ++i) {
        if (e[i] != a[i]) {
            element_mismatch("Memory Mismatch. Byte", i, e[i], a[i], JET_UNITY_HEX8, msg, line);
        }
    }
}

void jet_unity_u8_array(const uint8_t *expected, const uint8_t *actual, size_t n,
                        jet_unity_style_t style, const char *msg, int line)
{
    size_t i;

    if (!comparable(expected, actual, n, msg, line) || expected == actual) {
        return;
    }
    for (i = 0u; i < n; ++i) {
        if (expected[i] != actual[i]) {
            element_mismatch("Element", i, expected[i], actual[i], style, msg, line);
        }
    }
}

void jet_unity_u32_array(const uint32_t *expected, const uint32_t *actual, size_t n,
                         const char *msg, int line)
{
    size_t i;

    if (!comparable(expected, actual, n, msg, line) || expected == actual) {
        return;
    }
    for (i = 0u; i < n; ++i) {
        if (expected[i] != actual[i]) {
            element_mismatch("Element", i, expected[i], actual[i], JET_UNITY_DEC, msg, line);
        }
    }
}

void jet_unity_double_within(double delta, double expected, double actual,
                             const char *msg, int line)
{
    char detail[DETAIL_LEN];
    double diff = fabs(expected - actual);

    /* Equal infinities are "within" any delta; NaN never is. */
    if (isinf(expected) && isinf(actual) && (expected > 0.0) == (actual > 0.0)) {
        return;
    }
    if (isnan(diff) || diff > fabs(delta)) {
        snprintf(detail, sizeof detail, "Expected %.17g Was %.17g (delta %.17g)",
                 expected, actual, delta);
        fail_with(detail, msg, line);
    }
}

/*
 * test_table_tool.c - the C table module driven from the command line, so
 * that generator/tests/test_table.py can hold Python and C to the same bytes
 * and the same statuses (it compiles this file itself with the host cc).
 *
 *   test_table_tool encode OUT SC TABLE VERSION CONFIG RATE DURATION [TICK:MASK]...
 *       jet_table_encode() the table and write the image to OUT.
 *   test_table_tool sign IN OUT
 *       jet_table_sign() the v1 image IN with the vectors' test key into OUT.
 *   test_table_tool validate FLOOR [--require-auth] FILE...
 *       print, one line per FILE, jet_table_status_name() of
 *       jet_table_validate_auth(FILE's bytes, jet_vector_limits (or
 *       jet_vector_limits_auth), FLOOR, the test key).
 *   test_table_tool play FILE START NOW...
 *       the flight path: stage FILE into a store with jet_vector_limits,
 *       activate, jet_table_start(START), then print one line per NOW (in
 *       the order given) with the mask jet_scheduler_tick(NOW) returns; the
 *       first line is the stage status, the last the scheduler state
 *       (IDLE, RUNNING, DONE or ABORTED).
 *
 * Needs jet_table_vectors.h (PYTHONPATH=testing python -m jetshape_testing.vectors DIR) on the
 * include path for the limits and the key. Built with -DJET_TOOL_AUTH the key
 * is held through the mbed TLS adapter (firmware/auth); without it there is no
 * key on board, and `sign` is refused. Exit code 0, or 2 on a usage or I/O error.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "jet_table.h"
#include "jet_table_vectors.h"
#ifdef JET_TOOL_AUTH
#include "jet_auth_mbedtls.h"
#endif

#define TOOL_MAX_FILE (JET_TABLE_IMAGE_MAX * 4u)

static uint8_t image[TOOL_MAX_FILE];
static jet_edge_t edges[JET_TABLE_MAX_EDGES];

#ifdef JET_TOOL_AUTH
static const jet_auth_key_t tool_keys[1] = {
    { JET_VECTOR_KEY_ID, jet_vector_key_secret, sizeof jet_vector_key_secret } };
static const jet_auth_keyring_t tool_ring = { tool_keys, 1u };
static const jet_auth_t tool_auth = { jet_auth_mbedtls_hmac, (void *)&tool_ring, JET_VECTOR_KEY_ID };
#define TOOL_AUTH (&tool_auth)
#define TOOL_CAN_SIGN 1
#else
#define TOOL_AUTH ((const jet_auth_t *)NULL)
#define TOOL_CAN_SIGN 0
#endif

static int read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        return 0;
    }
    *n = fread(image, 1u, sizeof image, f);
    (void)fclose(f);
    return 1;
}

static int write_file(const char *path, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (f == NULL || fwrite(image, 1u, n, f) != n) {
        return 0;
    }
    return fclose(f) == 0;
}

static int parse_u32(const char *s, uint32_t *out)
{
    char *end = NULL;
    unsigned long v = strtoul(s, &end, 0);
    if (end == s || *end != '\0' || v > 0xFFFFFFFFul) {
        return 0;
    }
    *out = (uint32_t)v;
    return 1;
}

static int do_encode(int argc, char **argv)
{
    jet_table_info_t info;
    jet_edges_t e;
    size_t n = 0u;
    uint32_t count = 0u;
    int i;

    if (argc < 9 || !parse_u32(argv[3], &info.spacecraft_id) || !parse_u32(argv[4], &info.table_id) ||
        !parse_u32(argv[5], &info.version) || !parse_u32(argv[6], &info.thruster_config_id) ||
        !parse_u32(argv[7], &info.tick_rate_hz) || !parse_u32(argv[8], &info.duration_ticks)) {
        return 2;
    }
    for (i = 9; i < argc; ++i) {
        char tick[32];
        const char *colon = strchr(argv[i], ':');
        size_t len = colon ? (size_t)(colon - argv[i]) : 0u;
        if (count >= JET_TABLE_MAX_EDGES || colon == NULL || len == 0u || len >= sizeof tick) {
            return 2;
        }
        memcpy(tick, argv[i], len);
        tick[len] = '\0';
        if (!parse_u32(tick, &edges[count].tick) || !parse_u32(colon + 1, &edges[count].mask)) {
            return 2;
        }
        ++count;
    }
    e.edge = edges;
    e.count = count;
    if (jet_table_encode(&info, e, image, sizeof image, &n) != JET_TABLE_OK) {
        return 2;
    }
    return write_file(argv[2], n) ? 0 : 2;
}

static int do_sign(int argc, char **argv)
{
    size_t n = 0u;
    size_t signed_len = 0u;

    if (argc != 4 || !TOOL_CAN_SIGN || !read_file(argv[2], &n) ||
        jet_table_sign(TOOL_AUTH, JET_VECTOR_KEY_ID, image, n, sizeof image, &signed_len) != JET_TABLE_OK) {
        return 2;
    }
    return write_file(argv[3], signed_len) ? 0 : 2;
}

static int do_validate(int argc, char **argv)
{
    const jet_table_limits_t *limits = &jet_vector_limits;
    uint32_t floor;
    int i = 3;

    if (argc < 3 || !parse_u32(argv[2], &floor)) {
        return 2;
    }
    if (argc > 3 && strcmp(argv[3], "--require-auth") == 0) {
        limits = &jet_vector_limits_auth;
        ++i;
    }
    for (; i < argc; ++i) {
        size_t n = 0u;
        if (!read_file(argv[i], &n)) {
            return 2;
        }
        printf("%s\n", jet_table_status_name(jet_table_validate_auth(image, n, limits, floor, TOOL_AUTH)));
    }
    return 0;
}

static const char *state_name(jet_sched_state_t state)
{
    switch (state) {
    case JET_SCHED_IDLE: return "IDLE";
    case JET_SCHED_RUNNING: return "RUNNING";
    case JET_SCHED_DONE: return "DONE";
    default: return "ABORTED";
    }
}

static int do_play(int argc, char **argv)
{
    static jet_table_store_t store;
    jet_scheduler_t sched;
    jet_table_status_t status;
    size_t n = 0u;
    uint32_t start;
    int i;

    if (argc < 4 || !read_file(argv[2], &n) || !parse_u32(argv[3], &start) ||
        jet_table_store_init(&store, &jet_vector_limits) != JET_TABLE_OK ||
        jet_scheduler_init(&sched) != JET_SCHED_OK) {
        return 2;
    }
    status = jet_table_stage(&store, image, n);
    if (status == JET_TABLE_OK) {
        status = jet_table_activate(&store, &sched);
    }
    if (status == JET_TABLE_OK) {
        status = jet_table_start(&store, &sched, start);
    }
    printf("%s\n", jet_table_status_name(status));
    for (i = 4; i < argc; ++i) {
        uint32_t now;
        if (!parse_u32(argv[i], &now)) {
            return 2;
        }
        printf("%lu\n", (unsigned long)jet_scheduler_tick(&sched, now));
    }
    printf("%s\n", state_name(jet_scheduler_state(&sched)));
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 2 && strcmp(argv[1], "encode") == 0) {
        return do_encode(argc, argv);
    }
    if (argc >= 2 && strcmp(argv[1], "sign") == 0) {
        return do_sign(argc, argv);
    }
    if (argc >= 2 && strcmp(argv[1], "validate") == 0) {
        return do_validate(argc, argv);
    }
    if (argc >= 2 && strcmp(argv[1], "play") == 0) {
        return do_play(argc, argv);
    }
    fprintf(stderr, "usage: test_table_tool encode OUT SC TABLE VERSION CONFIG RATE DURATION "
                    "[TICK:MASK]... | sign IN OUT | validate FLOOR [--require-auth] FILE... | play FILE START NOW...\n");
    return 2;
}

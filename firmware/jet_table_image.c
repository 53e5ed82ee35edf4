/*
 * jet_table_image.c - the table image codec: validation, encoding, signing
 * and reading a header (jet_table.h; the contract), with the checks the store
 * re-applies to a decoded table (jet_table_image.h). docs/table-format.md
 * holds the format and the validation rules (numbered as in the comments).
 *
 * Images are parsed byte by byte, big-endian, never through a cast of the
 * buffer to a struct, and no byte is read before the length has been shown
 * to cover it: the header only after rule 1 (len >= 52), the records and the
 * MAC only after rules 5 and 6 (len == image length == 48 + 8 * edge count
 * + the trailer of its format).
 */
#include "jet_table.h"
#include "jet_table_image.h"
#include "jet_crc32.h"
#include "jet_pulse.h"

#if JET_TABLE_MAX_EDGES < 1u || JET_TABLE_MAX_EDGES > 0x0FFFFFFFu
#error "JET_TABLE_MAX_EDGES out of range"
#endif
#if JET_TABLE_MAX_DURATION != JET_SCHED_MAX_TICK
#error "the table and scheduler disagree on the longest schedule"
#endif

#define JET_TABLE_NAME_ENTRY(name) #name,
static const char *const jet_table_status_names[JET_TABLE_STATUS_COUNT] = {
    JET_TABLE_STATUS_LIST(JET_TABLE_NAME_ENTRY)
};
#undef JET_TABLE_NAME_ENTRY

const char *jet_table_status_name(jet_table_status_t status)
{
    if ((unsigned)status >= (unsigned)JET_TABLE_STATUS_COUNT) {
        return "E_UNKNOWN";
    }
    return jet_table_status_names[status];
}

/* ---- big-endian access ------------------------------------------------- */

static uint16_t jet_table_get_u16(const uint8_t *p)
{
    return (uint16_t)(((uint32_t)p[0] << 8) | (uint32_t)p[1]);
}

static uint32_t jet_table_get_u32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) |
           (uint32_t)p[3];
}

static void jet_table_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)(v & 0xFFu);
}

static void jet_table_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)((v >> 16) & 0xFFu);
    p[2] = (uint8_t)((v >> 8) & 0xFFu);
    p[3] = (uint8_t)(v & 0xFFu);
}

static int jet_table_is_v2(const jet_table_header_t *h)
{
    return h->format_major == JET_TABLE_FORMAT_V2;
}

/* Bytes after the records: the MAC (v2) and the CRC. */
static size_t jet_table_trailer_len(uint16_t major)
{
    return (major == JET_TABLE_FORMAT_V2 ? (size_t)JET_TABLE_MAC_LEN : 0u) + JET_TABLE_CRC_LEN;
}

static void jet_table_put_header(uint8_t out[JET_TABLE_HEADER_LEN], const jet_table_header_t *h)
{
    jet_table_put_u32(out + JET_TABLE_OFF_MAGIC, h->magic);
    jet_table_put_u16(out + JET_TABLE_OFF_FORMAT_MAJOR, h->format_major);
    jet_table_put_u16(out + JET_TABLE_OFF_FORMAT_MINOR, h->format_minor);
    jet_table_put_u16(out + JET_TABLE_OFF_HEADER_LEN, h->header_len);
    jet_table_put_u16(out + JET_TABLE_OFF_FLAGS, h->flags);
    jet_table_put_u32(out + JET_TABLE_OFF_IMAGE_LEN, h->image_len);
    jet_table_put_u32(out + JET_TABLE_OFF_SPACECRAFT_ID, h->spacecraft_id);
    jet_table_put_u32(out + JET_TABLE_OFF_TABLE_ID, h->table_id);
    jet_table_put_u32(out + JET_TABLE_OFF_VERSION, h->version);
    jet_table_put_u32(out + JET_TABLE_OFF_THRUSTER_CONFIG_ID, h->thruster_config_id);
    jet_table_put_u32(out + JET_TABLE_OFF_TICK_RATE_HZ, h->tick_rate_hz);
    jet_table_put_u32(out + JET_TABLE_OFF_DURATION_TICKS, h->duration_ticks);
    jet_table_put_u32(out + JET_TABLE_OFF_EDGE_COUNT, h->edge_count);
    jet_table_put_u32(out + JET_TABLE_OFF_KEY_ID, jet_table_is_v2(h) ? h->key_id : h->reserved);
}

static void jet_table_get_header(const uint8_t *p, jet_table_header_t *h)
{
    uint32_t i;
    uint32_t word44;

    h->magic = jet_table_get_u32(p + JET_TABLE_OFF_MAGIC);
    h->format_major = jet_table_get_u16(p + JET_TABLE_OFF_FORMAT_MAJOR);
    h->format_minor = jet_table_get_u16(p + JET_TABLE_OFF_FORMAT_MINOR);
    h->header_len = jet_table_get_u16(p + JET_TABLE_OFF_HEADER_LEN);
    h->flags = jet_table_get_u16(p + JET_TABLE_OFF_FLAGS);
    h->image_len = jet_table_get_u32(p + JET_TABLE_OFF_IMAGE_LEN);
    h->spacecraft_id = jet_table_get_u32(p + JET_TABLE_OFF_SPACECRAFT_ID);
    h->table_id = jet_table_get_u32(p + JET_TABLE_OFF_TABLE_ID);
    h->version = jet_table_get_u32(p + JET_TABLE_OFF_VERSION);
    h->thruster_config_id = jet_table_get_u32(p + JET_TABLE_OFF_THRUSTER_CONFIG_ID);
    h->tick_rate_hz = jet_table_get_u32(p + JET_TABLE_OFF_TICK_RATE_HZ);
    h->duration_ticks = jet_table_get_u32(p + JET_TABLE_OFF_DURATION_TICKS);
    h->edge_count = jet_table_get_u32(p + JET_TABLE_OFF_EDGE_COUNT);
    word44 = jet_table_get_u32(p + JET_TABLE_OFF_KEY_ID);
    h->reserved = jet_table_is_v2(h) ? 0u : word44;
    h->key_id = jet_table_is_v2(h) ? word44 : 0u;
    for (i = 0u; i < JET_TABLE_MAC_LEN; ++i) {
        h->mac[i] = 0u;
    }
    h->crc = 0u;
}

uint32_t jet_table_crc_of_decoded(const jet_table_header_t *h, const jet_edge_t *edge, uint32_t count)
{
    uint8_t buf[JET_TABLE_HEADER_LEN];
    uint32_t c = jet_crc32_init();
    uint32_t i;

    jet_table_put_header(buf, h);
    c = jet_crc32_update(c, buf, JET_TABLE_HEADER_LEN);
    for (i = 0u; i < count; ++i) {
        jet_table_put_u32(buf, edge[i].tick);
        jet_table_put_u32(buf + 4u, edge[i].mask);
        c = jet_crc32_update(c, buf, JET_TABLE_RECORD_LEN);
    }
    if (jet_table_is_v2(h)) {
        c = jet_crc32_update(c, h->mac, JET_TABLE_MAC_LEN);
    }
    return jet_crc32_final(c);
}

/* ---- validation -------------------------------------------------------- */

jet_table_status_t jet_table_check_limits(const jet_table_limits_t *limits)
{
    uint32_t jets;
    uint32_t i;

    if (limits == NULL) {
        return JET_TABLE_E_NULL;
    }
    if (limits->tick_rate_hz == 0u || limits->max_edges == 0u ||
        limits->max_edges > JET_TABLE_MAX_EDGES || limits->jet_count == 0u ||
        limits->jet_count > JET_TABLE_MAX_JETS ||
        limits->max_duration_ticks > JET_TABLE_MAX_DURATION ||
        limits->allowed_mask_count > JET_TABLE_MAX_MASKS ||
        limits->forbidden_pair_count > JET_TABLE_MAX_PAIRS ||
        limits->require_authentication > 1u) {
        return JET_TABLE_E_LIMITS;
    }
    jets = (limits->jet_count == 32u) ? 0xFFFFFFFFu : ((1u << limits->jet_count) - 1u);
    for (i = 0u; i < limits->allowed_mask_count; ++i) {
        if ((limits->allowed_mask[i] & ~jets) != 0u) {
            return JET_TABLE_E_LIMITS;
        }
    }
    for (i = 0u; i < limits->forbidden_pair_count; ++i) {
        const jet_table_pair_t *pr = &limits->forbidden_pair[i];
        if (pr->a >= limits->jet_count || pr->b >= limits->jet_count || pr->a == pr->b) {
            return JET_TABLE_E_LIMITS;
        }
    }
    return JET_TABLE_OK;
}

/* Rules 1-8. Fills *h (with the MAC and CRC) when they hold. */
static jet_table_status_t jet_table_check_format(const uint8_t *p, size_t len, jet_table_header_t *h)
{
    size_t trailer;
    size_t body;
    uint32_t stored;
    uint32_t i;

    if (len < (size_t)JET_TABLE_MIN_IMAGE_LEN) { /* 1 */
        return JET_TABLE_E_TOO_SHORT;
    }
    jet_table_get_header(p, h); /* the 48 header bytes exist: len >= 52 */
    if (h->magic != JET_TABLE_MAGIC) { /* 2 */
        return JET_TABLE_E_MAGIC;
    }
    if ((h->format_major != JET_TABLE_FORMAT_V1 && h->format_major != JET_TABLE_FORMAT_V2) ||
        h->format_minor > JET_TABLE_FORMAT_MINOR) { /* 3 */
        return JET_TABLE_E_FORMAT_VERSION;
    }
    if (h->header_len != JET_TABLE_HEADER_LEN) { /* 4 */
        return JET_TABLE_E_HEADER_LENGTH;
    }
    if ((size_t)h->image_len != len) { /* 5 */
        return JET_TABLE_E_IMAGE_LENGTH;
    }
    /* 6: no multiplication, so no overflow for any edge count */
    trailer = jet_table_trailer_len(h->format_major);
    if (len < (size_t)JET_TABLE_HEADER_LEN + trailer) {
        return JET_TABLE_E_EDGE_COUNT;
    }
    body = len - (size_t)JET_TABLE_HEADER_LEN - trailer;
    if ((body % JET_TABLE_RECORD_LEN) != 0u ||
        (body / JET_TABLE_RECORD_LEN) != (size_t)h->edge_count) {
        return JET_TABLE_E_EDGE_COUNT;
    }
    stored = jet_table_get_u32(p + (len - JET_TABLE_CRC_LEN));
    if (jet_crc32(p, len - JET_TABLE_CRC_LEN) != stored) { /* 7 */
        return JET_TABLE_E_CRC;
    }
    h->crc = stored;
    if (jet_table_is_v2(h)) {
        const uint8_t *mac = p + (len - trailer);
        for (i = 0u; i < JET_TABLE_MAC_LEN; ++i) {
            h->mac[i] = mac[i];
        }
    }
    if (h->flags != 0u || h->reserved != 0u) { /* 8 */
        return JET_TABLE_E_RESERVED;
    }
    return JET_TABLE_OK;
}

/* Rule 9a: the authentication policy, for a table of format `major`. */
static jet_table_status_t jet_table_check_policy(const jet_table_limits_t *lim, uint16_t major)
{
    return (major != JET_TABLE_FORMAT_V2 && lim->require_authentication != 0u)
               ? JET_TABLE_E_UNAUTHENTICATED
               : JET_TABLE_OK;
}

/* Rules 9a-9c: the authentication policy and the MAC, for an image that passed 1-8. */
static jet_table_status_t jet_table_check_auth(const uint8_t *p, size_t len, const jet_table_limits_t *lim,
                                     const jet_auth_t *auth, const jet_table_header_t *h)
{
    uint8_t mac[JET_AUTH_MAC_LEN];
    jet_auth_status_t as;
    int equal;
    uint32_t i;

    if (!jet_table_is_v2(h)) {
        return jet_table_check_policy(lim, h->format_major); /* 9a */
    }
    if (auth == NULL || auth->mac == NULL) { /* 9b: no key at all */
        return JET_TABLE_E_KEY_UNKNOWN;
    }
    /* the MAC covers the header and records: everything before its 32 bytes */
    as = auth->mac(auth->ctx, h->key_id, p, len - JET_TABLE_MAC_LEN - JET_TABLE_CRC_LEN, mac);
    if (as == JET_AUTH_E_UNKNOWN_KEY) { /* 9b */
        return JET_TABLE_E_KEY_UNKNOWN;
    }
    equal = as == JET_AUTH_OK && jet_auth_equal(mac, h->mac, JET_TABLE_MAC_LEN);
    for (i = 0u; i < JET_AUTH_MAC_LEN; ++i) {
        mac[i] = 0u;
    }
    return equal ? JET_TABLE_OK : JET_TABLE_E_MAC; /* 9c; a failing library fails closed */
}

/* Rules 10-17 on a header: built for this spacecraft, table, thrusters and
 * tick rate, newer than *floor (rule 14; floor NULL: not checked), and of a
 * size the limits allow. */
static jet_table_status_t jet_table_check_header_rules(const jet_table_header_t *h,
                                             const jet_table_limits_t *lim, const uint32_t *floor)
{
    if (h->spacecraft_id != lim->spacecraft_id) { /* 10 */
        return JET_TABLE_E_SPACECRAFT;
    }
    if (h->table_id != lim->table_id) { /* 11 */
        return JET_TABLE_E_TABLE_ID;
    }
    if (h->thruster_config_id != lim->thruster_config_id) { /* 12 */
        return JET_TABLE_E_THRUSTER_CONFIG;
    }
    if (h->tick_rate_hz != lim->tick_rate_hz) { /* 13 */
        return JET_TABLE_E_TICK_RATE;
    }
    if (floor != NULL && h->version <= *floor) { /* 14 */
        return JET_TABLE_E_VERSION_REPLAY;
    }
    if (h->edge_count == 0u) { /* 15 */
        return JET_TABLE_E_NO_EDGES;
    }
    if (h->edge_count > lim->max_edges) { /* 16; also bounds the edge loops */
        return JET_TABLE_E_TOO_MANY_EDGES;
    }
    if (h->duration_ticks > lim->max_duration_ticks) { /* 17 */
        return JET_TABLE_E_DURATION;
    }
    return JET_TABLE_OK;
}

static int jet_table_mask_allowed(const jet_table_limits_t *lim, uint32_t mask)
{
    uint32_t i;

    if (mask == 0u) {
        return 1;
    }
    for (i = 0u; i < lim->allowed_mask_count; ++i) {
        if (lim->allowed_mask[i] == mask) {
            return 1;
        }
    }
    return 0;
}

/* Rules 18-20, fed one edge at a time (from image bytes or a stored copy). */
typedef struct {
    const jet_table_limits_t *lim;
    jet_pulse_t pulses;
    uint32_t jets;
    uint32_t prev_tick;
    uint32_t prev_mask;
    uint32_t count; /* edges seen */
} jet_table_edge_rules_t;

static void jet_table_edge_rules_init(jet_table_edge_rules_t *r, const jet_table_limits_t *lim)
{
    r->lim = lim;
    r->jets = (lim->jet_count == 32u) ? 0xFFFFFFFFu : ((1u << lim->jet_count) - 1u);
    r->prev_tick = 0u;
    r->prev_mask = 0u;
    r->count = 0u;
    jet_pulse_init(&r->pulses, lim->jet_count, lim->min_on_ticks, lim->min_off_ticks);
}

static jet_table_status_t jet_table_edge_rules_step(jet_table_edge_rules_t *r, uint32_t tick, uint32_t mask)
{
    const jet_table_limits_t *lim = r->lim;
    jet_pulse_status_t ps;
    uint32_t k;

    if (r->count > 0u && tick <= r->prev_tick) { /* 18a */
        return JET_TABLE_E_TICK_ORDER;
    }
    if ((mask & ~r->jets) != 0u) { /* 18b */
        return JET_TABLE_E_JET_INDEX;
    }
    for (k = 0u; k < lim->forbidden_pair_count; ++k) { /* 18c */
        const uint32_t pair = (1u << lim->forbidden_pair[k].a) | (1u << lim->forbidden_pair[k].b);
        if ((mask & pair) == pair) {
            return JET_TABLE_E_OPPOSING_JETS;
        }
    }
    if (!jet_table_mask_allowed(lim, mask)) { /* 18d */
        return JET_TABLE_E_MASK;
    }
    ps = jet_pulse_step(&r->pulses, tick, mask, NULL); /* 18e, 18f */
    if (ps == JET_PULSE_E_MIN_ON) {
        return JET_TABLE_E_MIN_ON;
    }
    if (ps == JET_PULSE_E_MIN_OFF) {
        return JET_TABLE_E_MIN_OFF;
    }
    r->prev_tick = tick;
    r->prev_mask = mask;
    ++r->count;
    return JET_TABLE_OK;
}

static jet_table_status_t jet_table_edge_rules_end(const jet_table_edge_rules_t *r, const jet_table_header_t *h)
{
    if (r->prev_mask != 0u) { /* 19 */
        return JET_TABLE_E_JETS_ON_AT_END;
    }
    if (r->prev_tick != h->duration_ticks) { /* 20 */
        return JET_TABLE_E_DURATION_MISMATCH;
    }
    return JET_TABLE_OK;
}

jet_table_status_t jet_table_validate_image(const uint8_t *p, size_t len, const jet_table_limits_t *lim,
                                            uint32_t floor, const jet_auth_t *auth, jet_table_header_t *h)
{
    jet_table_edge_rules_t rules;
    uint32_t i;
    jet_table_status_t st;

    if (p == NULL || lim == NULL || h == NULL) {
        return JET_TABLE_E_NULL;
    }
    st = jet_table_check_limits(lim); /* 0 */
    if (st == JET_TABLE_OK) {
        st = jet_table_check_format(p, len, h); /* 1-8 */
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_check_auth(p, len, lim, auth, h); /* 9a-9c */
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_check_header_rules(h, lim, &floor); /* 10-17 */
    }
    if (st != JET_TABLE_OK) {
        return st;
    }
    jet_table_edge_rules_init(&rules, lim);
    for (i = 0u; i < h->edge_count && st == JET_TABLE_OK; ++i) { /* 18, edge by edge */
        /* in bounds: 48 + 8 * i + 8 <= 48 + 8 * edge_count = len - trailer */
        const uint8_t *rec = p + JET_TABLE_HEADER_LEN + (size_t)i * JET_TABLE_RECORD_LEN;
        st = jet_table_edge_rules_step(&rules, jet_table_get_u32(rec), jet_table_get_u32(rec + 4u));
    }
    return st != JET_TABLE_OK ? st : jet_table_edge_rules_end(&rules, h); /* 19, 20 */
}

jet_table_status_t jet_table_check_decoded(const jet_table_limits_t *lim, const jet_table_header_t *h,
                                           const jet_edge_t *edge)
{
    jet_table_edge_rules_t rules;
    uint32_t i;
    jet_table_status_t st = jet_table_check_limits(lim);

    if (st == JET_TABLE_OK) {
        st = jet_table_check_policy(lim, h->format_major);
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_check_header_rules(h, lim, NULL);
    }
    if (st != JET_TABLE_OK) {
        return st;
    }
    jet_table_edge_rules_init(&rules, lim);
    for (i = 0u; i < h->edge_count && st == JET_TABLE_OK; ++i) { /* <= max_edges: rule 16 */
        st = jet_table_edge_rules_step(&rules, edge[i].tick, edge[i].mask);
    }
    return st != JET_TABLE_OK ? st : jet_table_edge_rules_end(&rules, h);
}

jet_edge_t jet_table_image_edge(const uint8_t *image, uint32_t k)
{
    const uint8_t *rec = image + JET_TABLE_HEADER_LEN + (size_t)k * JET_TABLE_RECORD_LEN;
    jet_edge_t e;

    e.tick = jet_table_get_u32(rec);
    e.mask = jet_table_get_u32(rec + 4u);
    return e;
}

jet_table_status_t jet_table_validate_auth(const uint8_t *image, size_t len,
                                           const jet_table_limits_t *limits,
                                           uint32_t version_floor, const jet_auth_t *auth)
{
    jet_table_header_t h;
    return jet_table_validate_image(image, len, limits, version_floor, auth, &h);
}

jet_table_status_t jet_table_validate(const uint8_t *image, size_t len,
                                      const jet_table_limits_t *limits,
                                      uint32_t version_floor)
{
    return jet_table_validate_auth(image, len, limits, version_floor, NULL);
}

jet_table_status_t jet_table_read_header(const uint8_t *image, size_t len,
                                         jet_table_header_t *header)
{
    jet_table_header_t h;
    jet_table_status_t st;

    if (image == NULL || header == NULL) {
        return JET_TABLE_E_NULL;
    }
    st = jet_table_check_format(image, len, &h);
    if (st == JET_TABLE_OK) {
        *header = h;
    }
    return st;
}

/* ---- encoding ---------------------------------------------------------- */

jet_table_status_t jet_table_encode(const jet_table_info_t *info, jet_edges_t edges,
                                    uint8_t *out, size_t cap, size_t *out_len)
{
    jet_table_header_t h;
    size_t need;
    size_t off;
    uint32_t i;

    if (info == NULL || out == NULL || out_len == NULL ||
        (edges.count > 0u && edges.edge == NULL)) {
        return JET_TABLE_E_NULL;
    }
    /* compare by division: 52 + 8 * count may not fit in a size_t */
    if (cap < (size_t)JET_TABLE_MIN_IMAGE_LEN ||
        (size_t)edges.count > (cap - (size_t)JET_TABLE_MIN_IMAGE_LEN) / JET_TABLE_RECORD_LEN ||
        edges.count > (0xFFFFFFFFu - JET_TABLE_MIN_IMAGE_LEN) / JET_TABLE_RECORD_LEN) {
        return JET_TABLE_E_BUFFER;
    }
    need = (size_t)JET_TABLE_MIN_IMAGE_LEN + (size_t)edges.count * JET_TABLE_RECORD_LEN;
    h.magic = JET_TABLE_MAGIC;
    h.format_major = (uint16_t)JET_TABLE_FORMAT_V1;
    h.format_minor = (uint16_t)JET_TABLE_FORMAT_MINOR;
    h.header_len = (uint16_t)JET_TABLE_HEADER_LEN;
    h.flags = 0u;
    h.image_len = JET_TABLE_MIN_IMAGE_LEN + edges.count * JET_TABLE_RECORD_LEN;
    h.spacecraft_id = info->spacecraft_id;
    h.table_id = info->table_id;
    h.version = info->version;
    h.thruster_config_id = info->thruster_config_id;
    h.tick_rate_hz = info->tick_rate_hz;
    h.duration_ticks = info->duration_ticks;
    h.edge_count = edges.count;
    h.reserved = 0u;
    h.key_id = 0u;
    jet_table_put_header(out, &h);
    off = JET_TABLE_HEADER_LEN;
    for (i = 0u; i < edges.count; ++i) {
        jet_table_put_u32(out + off, edges.edge[i].tick);
        jet_table_put_u32(out + off + 4u, edges.edge[i].mask);
        off += JET_TABLE_RECORD_LEN;
    }
    jet_table_put_u32(out + off, jet_crc32(out, off));
    *out_len = need;
    return JET_TABLE_OK;
}

jet_table_status_t jet_table_sign(const jet_auth_t *auth, uint32_t key_id, uint8_t *image,
                                  size_t len, size_t cap, size_t *out_len)
{
    jet_table_header_t h;
    jet_auth_status_t as;
    jet_table_status_t st;
    size_t body;

    if (auth == NULL || auth->mac == NULL || image == NULL || out_len == NULL) {
        return JET_TABLE_E_NULL;
    }
    *out_len = 0u;
    st = jet_table_check_format(image, len, &h);
    if (st != JET_TABLE_OK) {
        return st;
    }
    if (jet_table_is_v2(&h)) {
        return JET_TABLE_E_FORMAT_VERSION; /* already authenticated */
    }
    if (cap < len || cap - len < (size_t)JET_TABLE_MAC_LEN ||
        len > (size_t)(0xFFFFFFFFu - JET_TABLE_MAC_LEN)) {
        return JET_TABLE_E_BUFFER;
    }
    body = len - JET_TABLE_CRC_LEN; /* header and records */
    h.format_major = (uint16_t)JET_TABLE_FORMAT_V2;
    h.image_len = (uint32_t)(len + JET_TABLE_MAC_LEN); /* fits: checked above */
    h.key_id = key_id;
    jet_table_put_header(image, &h);
    as = auth->mac(auth->ctx, key_id, image, body, image + body);
    if (as != JET_AUTH_OK) {
        return as == JET_AUTH_E_UNKNOWN_KEY ? JET_TABLE_E_KEY_UNKNOWN : JET_TABLE_E_MAC;
    }
    jet_table_put_u32(image + body + JET_TABLE_MAC_LEN, jet_crc32(image, body + JET_TABLE_MAC_LEN));
    *out_len = len + JET_TABLE_MAC_LEN;
    return JET_TABLE_OK;
}

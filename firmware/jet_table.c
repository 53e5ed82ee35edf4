/*
 * jet_table.c - see jet_table.h for the contract and docs/table-format.md
 * for the format and the validation rules (numbered as in the comments).
 *
 * Images are parsed byte by byte, big-endian, never through a cast of the
 * buffer to a struct, and no byte is read before the length has been shown
 * to cover it: the header only after rule 1 (len >= 52), the records and the
 * MAC only after rules 5 and 6 (len == image length == 48 + 8 * edge count
 * + the trailer of its format).
 *
 * The store's writes: staging writes only the slot that is neither active
 * nor previous, then the staged index; activation writes the floor (hook
 * first), then the commit word; revert writes the commit word. Each is
 * followed by JET_TABLE_FAULT_POINT(), where the fault-injection test cuts the power.
 */
#include "jet_table.h"
#include "jet_crc32.h"
#include "jet_pulse.h"

#if JET_TABLE_MAX_EDGES < 1u || JET_TABLE_MAX_EDGES > 0x0FFFFFFFu
#error "JET_TABLE_MAX_EDGES out of range"
#endif
#if JET_TABLE_MAX_DURATION != JET_SCHED_MAX_TICK
#error "the table and scheduler disagree on the longest schedule"
#endif
#if JET_TABLE_SLOTS >= JET_TABLE_NO_SLOT
#error "slot indices must fit below JET_TABLE_NO_SLOT"
#endif

#ifdef JET_TABLE_FAULT_INJECTION
void jet_table_fault_point(void);
#define JET_TABLE_FAULT_POINT() jet_table_fault_point()
#else
#define JET_TABLE_FAULT_POINT() ((void)0)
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

/* CRC of the image a decoded table encodes to, without building the image. */
static uint32_t jet_table_crc_of_decoded(const jet_table_header_t *h, const jet_edge_t *edge,
                               uint32_t count)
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

/* Rules 0-20 on the image at p. Fills *h when the format rules hold. */
static jet_table_status_t jet_table_validate_image(const uint8_t *p, size_t len,
                                         const jet_table_limits_t *lim, uint32_t floor,
                                         const jet_auth_t *auth, jet_table_header_t *h)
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

/* ---- the store --------------------------------------------------------- */

static int jet_table_slot_ok(uint8_t slot)
{
    return slot < JET_TABLE_SLOTS;
}

/* The commit word passes its check and names distinct slots (or none). */
static int jet_table_commit_valid(uint32_t c)
{
    const uint8_t a = JET_TABLE_COMMIT_ACTIVE(c);
    const uint8_t b = JET_TABLE_COMMIT_PREVIOUS(c);
    return c == JET_TABLE_COMMIT(a, b) && (jet_table_slot_ok(a) || a == JET_TABLE_NO_SLOT) &&
           (jet_table_slot_ok(b) || b == JET_TABLE_NO_SLOT) && (a != b || a == JET_TABLE_NO_SLOT);
}

static uint8_t jet_table_active_index(const jet_table_store_t *s)
{
    return jet_table_commit_valid(s->commit) ? JET_TABLE_COMMIT_ACTIVE(s->commit) : JET_TABLE_NO_SLOT;
}

static uint8_t jet_table_previous_index(const jet_table_store_t *s)
{
    return jet_table_commit_valid(s->commit) ? JET_TABLE_COMMIT_PREVIOUS(s->commit) : JET_TABLE_NO_SLOT;
}

/* The staged slot, when it is one the committed state does not use. */
static uint8_t jet_table_staged_index(const jet_table_store_t *s)
{
    const uint8_t i = s->staged;
    return (jet_table_slot_ok(i) && i != jet_table_active_index(s) && i != jet_table_previous_index(s)) ? i : JET_TABLE_NO_SLOT;
}

static const jet_table_slot_t *jet_table_slot_at(const jet_table_store_t *s, uint8_t slot)
{
    return jet_table_slot_ok(slot) ? &s->slot[slot] : NULL;
}

/* The decoded copy still encodes to the bytes that were validated. */
static int jet_table_slot_intact(const jet_table_slot_t *sl)
{
    return sl->header.edge_count <= JET_TABLE_MAX_EDGES &&
           jet_table_crc_of_decoded(&sl->header, sl->edge, sl->header.edge_count) == sl->header.crc;
}

static jet_edges_t jet_table_slot_edges(const jet_table_slot_t *sl)
{
    jet_edges_t e;
    e.edge = sl->edge;
    e.count = sl->header.edge_count;
    return e;
}

/*
 * A stored table is as good as when it was staged, under the limits in force
 * now: its CRC (E_CORRUPT), then rules 0, 9a, 10-13 and 15-20. The version
 * (14) was held to the floor at activation, and the MAC (9b, 9c) at staging;
 * the CRC covers the MAC since.
 */
static jet_table_status_t jet_table_check_stored(const jet_table_store_t *s, const jet_table_slot_t *sl)
{
    const jet_table_header_t *h = &sl->header;
    jet_table_edge_rules_t rules;
    uint32_t i;
    jet_table_status_t st;

    if (!jet_table_slot_intact(sl)) {
        return JET_TABLE_E_CORRUPT;
    }
    st = jet_table_check_limits(&s->limits);
    if (st == JET_TABLE_OK) {
        st = jet_table_check_policy(&s->limits, h->format_major);
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_check_header_rules(h, &s->limits, NULL);
    }
    if (st != JET_TABLE_OK) {
        return st;
    }
    jet_table_edge_rules_init(&rules, &s->limits);
    for (i = 0u; i < h->edge_count && st == JET_TABLE_OK; ++i) { /* <= max_edges: rule 16 */
        st = jet_table_edge_rules_step(&rules, sl->edge[i].tick, sl->edge[i].mask);
    }
    return st != JET_TABLE_OK ? st : jet_table_edge_rules_end(&rules, h);
}

/* A new grant word: every schedule granted before is revoked. */
static void jet_table_revoke(jet_table_store_t *s)
{
    s->grant += 1u;
    JET_TABLE_FAULT_POINT();
}

/* Load `sl` into the scheduler under a new grant: only jet_table_start starts it. */
static jet_sched_status_t jet_table_load_granted(jet_table_store_t *store, jet_scheduler_t *sched,
                                       const jet_table_slot_t *sl)
{
    jet_table_revoke(store);
    return jet_scheduler_load_granted(sched, jet_table_slot_edges(sl), &store->grant);
}

static void jet_table_set_commit(jet_table_store_t *s, uint8_t active, uint8_t previous)
{
    s->commit = JET_TABLE_COMMIT(active, previous); /* the one word that commits */
    JET_TABLE_FAULT_POINT();
}

static void jet_table_set_staged(jet_table_store_t *s, uint8_t slot)
{
    s->staged = slot;
    JET_TABLE_FAULT_POINT();
}

/* Limits, hooks and an empty store's bookkeeping; the hooks are checked first. */
static jet_table_status_t jet_table_configure(jet_table_store_t *store, const jet_table_limits_t *limits,
                                    const jet_table_hooks_t *hooks)
{
    jet_table_status_t st;

    if (store == NULL || limits == NULL) {
        return JET_TABLE_E_NULL;
    }
    if (hooks != NULL && (hooks->floor_read == NULL) != (hooks->floor_write == NULL)) {
        return JET_TABLE_E_NULL;
    }
    st = jet_table_check_limits(limits);
    if (st != JET_TABLE_OK) {
        return st;
    }
    store->limits = *limits;
    if (hooks != NULL) {
        store->hooks = *hooks;
    } else {
        store->hooks.auth.mac = NULL;
        store->hooks.auth.ctx = NULL;
        store->hooks.auth.sign_key_id = 0u;
        store->hooks.floor_read = NULL;
        store->hooks.floor_write = NULL;
        store->hooks.floor_ctx = NULL;
    }
    JET_TABLE_FAULT_POINT();
    return JET_TABLE_OK;
}

/* The floor after init or recovery: the hook's, never below `at_least`. */
static jet_table_status_t jet_table_load_floor(jet_table_store_t *store, uint32_t at_least)
{
    uint32_t floor = at_least;
    jet_table_status_t st = JET_TABLE_OK;

    if (store->hooks.floor_read != NULL) {
        uint32_t persisted = 0u;
        if (store->hooks.floor_read(store->hooks.floor_ctx, &persisted) != 0) {
            persisted = 0xFFFFFFFFu; /* fail closed: nothing can be staged */
            st = JET_TABLE_E_PERSIST;
        }
        floor = persisted > floor ? persisted : floor;
    }
    store->version_floor = floor;
    JET_TABLE_FAULT_POINT();
    return st;
}

jet_table_status_t jet_table_store_init_hooks(jet_table_store_t *store,
                                              const jet_table_limits_t *limits,
                                              const jet_table_hooks_t *hooks)
{
    uint32_t i;
    jet_table_status_t st = jet_table_configure(store, limits, hooks);

    if (st != JET_TABLE_OK) {
        return st;
    }
    for (i = 0u; i < JET_TABLE_SLOTS; ++i) {
        store->slot[i].header.edge_count = 0u;
        store->slot[i].header.version = 0u;
    }
    jet_table_revoke(store);
    jet_table_set_staged(store, JET_TABLE_NO_SLOT);
    jet_table_set_commit(store, JET_TABLE_NO_SLOT, JET_TABLE_NO_SLOT);
    return jet_table_load_floor(store, 0u);
}

jet_table_status_t jet_table_store_init(jet_table_store_t *store,
                                        const jet_table_limits_t *limits)
{
    return jet_table_store_init_hooks(store, limits, NULL);
}

jet_table_status_t jet_table_store_recover(jet_table_store_t *store,
                                           const jet_table_limits_t *limits,
                                           const jet_table_hooks_t *hooks)
{
    jet_table_status_t st = jet_table_configure(store, limits, hooks);
    jet_table_status_t fst;
    uint8_t active;
    uint8_t previous;
    uint32_t kept = 0u;
    const jet_table_slot_t *sl;

    if (st != JET_TABLE_OK) {
        return st;
    }
    jet_table_revoke(store); /* what was granted under the old limits is not played on */
    jet_table_set_staged(store, JET_TABLE_NO_SLOT);
    if (!jet_table_commit_valid(store->commit)) {
        jet_table_set_commit(store, JET_TABLE_NO_SLOT, JET_TABLE_NO_SLOT);
        st = JET_TABLE_E_CORRUPT;
    }
    active = jet_table_active_index(store);
    previous = jet_table_previous_index(store);
    sl = jet_table_slot_at(store, active);
    fst = (sl != NULL) ? jet_table_check_stored(store, sl) : JET_TABLE_OK;
    if (fst != JET_TABLE_OK) {
        active = JET_TABLE_NO_SLOT;
        st = (st != JET_TABLE_OK) ? st : fst;
    }
    sl = jet_table_slot_at(store, previous);
    fst = (sl != NULL) ? jet_table_check_stored(store, sl) : JET_TABLE_OK;
    if (fst != JET_TABLE_OK) {
        previous = JET_TABLE_NO_SLOT;
        st = (st != JET_TABLE_OK) ? st : fst;
    }
    if (active != jet_table_active_index(store) || previous != jet_table_previous_index(store)) {
        jet_table_set_commit(store, active, previous);
    }
    /* The floor is at least every kept table's version (and the retained floor). */
    kept = store->version_floor;
    sl = jet_table_slot_at(store, active);
    if (sl != NULL && sl->header.version > kept) {
        kept = sl->header.version;
    }
    sl = jet_table_slot_at(store, previous);
    if (sl != NULL && sl->header.version > kept) {
        kept = sl->header.version;
    }
    fst = jet_table_load_floor(store, kept);
    return st != JET_TABLE_OK ? st : fst;
}

jet_table_status_t jet_table_stage(jet_table_store_t *store, const uint8_t *image, size_t len)
{
    jet_table_header_t h;
    jet_table_slot_t *sl;
    jet_table_status_t st;
    uint8_t target = JET_TABLE_NO_SLOT;
    uint8_t i;
    uint32_t k;

    if (store == NULL || image == NULL) {
        return JET_TABLE_E_NULL;
    }
    st = jet_table_validate_image(image, len, &store->limits, store->version_floor, &store->hooks.auth, &h);
    if (st != JET_TABLE_OK) {
        return st; /* nothing touched */
    }
    /* The slot that is neither active nor previous: the staged one, or a free one. */
    for (i = 0u; i < JET_TABLE_SLOTS && target == JET_TABLE_NO_SLOT; ++i) {
        if (i != jet_table_active_index(store) && i != jet_table_previous_index(store)) {
            target = i;
        }
    }
    if (!jet_table_slot_ok(target)) {
        return JET_TABLE_E_CORRUPT; /* store bookkeeping damaged: refuse */
    }
    sl = &store->slot[target];
    jet_table_set_staged(store, JET_TABLE_NO_SLOT); /* the old staged table is overwritten now */
    sl->header = h;
    JET_TABLE_FAULT_POINT();
    for (k = 0u; k < h.edge_count; ++k) { /* edge_count <= max_edges <= capacity */
        const uint8_t *rec = image + JET_TABLE_HEADER_LEN + (size_t)k * JET_TABLE_RECORD_LEN;
        sl->edge[k].tick = jet_table_get_u32(rec);
        sl->edge[k].mask = jet_table_get_u32(rec + 4u);
        JET_TABLE_FAULT_POINT();
    }
    /* The copy must be what was validated (the image may have changed meanwhile). */
    if (!jet_table_slot_intact(sl)) {
        return JET_TABLE_E_CORRUPT;
    }
    jet_table_set_staged(store, target);
    return JET_TABLE_OK;
}

void jet_table_discard_staged(jet_table_store_t *store)
{
    if (store != NULL) {
        jet_table_set_staged(store, JET_TABLE_NO_SLOT);
    }
}

/* Load `sl` into the scheduler; on refusal put the active table back. */
static jet_table_status_t jet_table_load_or_restore(jet_table_store_t *store, jet_scheduler_t *sched,
                                          const jet_table_slot_t *sl)
{
    const jet_table_slot_t *act;

    if (jet_table_load_granted(store, sched, sl) == JET_SCHED_OK) {
        return JET_TABLE_OK;
    }
    act = jet_table_slot_at(store, jet_table_active_index(store));
    if (act != NULL) {
        (void)jet_table_load_granted(store, sched, act);
    }
    return JET_TABLE_E_SCHEDULER;
}

/* Raise the floor: durable through the hook first, then in the store. */
static jet_table_status_t jet_table_raise_floor(jet_table_store_t *store, uint32_t floor)
{
    if (store->hooks.floor_write != NULL &&
        store->hooks.floor_write(store->hooks.floor_ctx, floor) != 0) {
        return JET_TABLE_E_PERSIST;
    }
    store->version_floor = floor;
    JET_TABLE_FAULT_POINT();
    return JET_TABLE_OK;
}

static jet_table_status_t jet_table_activate_staged(jet_table_store_t *store, jet_scheduler_t *sched,
                                                  int abort_running)
{
    const jet_table_slot_t *sl;
    jet_table_status_t st;
    uint8_t staged;

    if (store == NULL || sched == NULL) {
        return JET_TABLE_E_NULL;
    }
    staged = jet_table_staged_index(store);
    sl = jet_table_slot_at(store, staged);
    if (sl == NULL) {
        return JET_TABLE_E_NOT_STAGED;
    }
    if (!abort_running && jet_scheduler_state(sched) == JET_SCHED_RUNNING) {
        return JET_TABLE_E_BUSY;
    }
    st = jet_table_check_stored(store, sl);
    if (st != JET_TABLE_OK) {
        jet_table_set_staged(store, JET_TABLE_NO_SLOT);
        return st;
    }
    if (sl->header.version <= store->version_floor) {
        jet_table_set_staged(store, JET_TABLE_NO_SLOT);
        return JET_TABLE_E_VERSION_REPLAY;
    }
    /* The floor is durable before the new version can become active, so a
     * reset from here on cannot bring an older version back. */
    st = jet_table_raise_floor(store, sl->header.version);
    if (st != JET_TABLE_OK) {
        return st;
    }
    if (jet_scheduler_state(sched) == JET_SCHED_RUNNING) {
        jet_scheduler_abort(sched); /* only reached with abort_running */
    }
    st = jet_table_load_or_restore(store, sched, sl);
    if (st != JET_TABLE_OK) {
        return st;
    }
    /* The commit: from here on nothing can fail. The old previous slot is
     * simply no longer named, so it is free. */
    jet_table_set_commit(store, staged, jet_table_active_index(store));
    jet_table_set_staged(store, JET_TABLE_NO_SLOT);
    return JET_TABLE_OK;
}

jet_table_status_t jet_table_activate(jet_table_store_t *store, jet_scheduler_t *sched)
{
    return jet_table_activate_staged(store, sched, 0);
}

jet_table_status_t jet_table_activate_abort(jet_table_store_t *store, jet_scheduler_t *sched)
{
    return jet_table_activate_staged(store, sched, 1);
}

jet_table_status_t jet_table_start(jet_table_store_t *store, jet_scheduler_t *sched, uint32_t now)
{
    const jet_table_slot_t *act;
    jet_table_status_t st;

    if (store == NULL || sched == NULL) {
        return JET_TABLE_E_NULL;
    }
    if (jet_scheduler_state(sched) == JET_SCHED_RUNNING) {
        jet_scheduler_abort(sched); /* as jet_scheduler_start: the caller lost track */
        return JET_TABLE_E_BUSY;
    }
    act = jet_table_slot_at(store, jet_table_active_index(store));
    st = (act != NULL) ? jet_table_check_stored(store, act) : JET_TABLE_E_NO_ACTIVE;
    if (st == JET_TABLE_OK && (jet_table_load_granted(store, sched, act) != JET_SCHED_OK ||
                               jet_scheduler_start_granted(sched, now, &store->grant) != JET_SCHED_OK)) {
        st = JET_TABLE_E_SCHEDULER;
    }
    if (st != JET_TABLE_OK) {
        /* nothing of a table that failed is left to start, by any call */
        jet_table_revoke(store);
        jet_scheduler_unload(sched);
    }
    return st;
}

jet_table_status_t jet_table_scrub(jet_table_store_t *store, jet_scheduler_t *sched)
{
    const jet_table_status_t st = jet_table_check_active(store);

    if (st != JET_TABLE_OK && st != JET_TABLE_E_NULL) {
        jet_table_revoke(store);
        jet_scheduler_unload(sched); /* NULL-safe; RUNNING becomes ABORTED, jets closed */
    }
    return st;
}

jet_table_status_t jet_table_revert(jet_table_store_t *store, jet_scheduler_t *sched)
{
    const jet_table_slot_t *prev;
    jet_table_status_t st;
    uint8_t previous;

    if (store == NULL || sched == NULL) {
        return JET_TABLE_E_NULL;
    }
    previous = jet_table_previous_index(store);
    prev = jet_table_slot_at(store, previous);
    if (prev == NULL) {
        return JET_TABLE_E_NO_PREVIOUS;
    }
    if (jet_scheduler_state(sched) == JET_SCHED_RUNNING) {
        return JET_TABLE_E_BUSY;
    }
    st = jet_table_check_stored(store, prev);
    if (st != JET_TABLE_OK) {
        jet_table_set_commit(store, jet_table_active_index(store), JET_TABLE_NO_SLOT);
        return st;
    }
    st = jet_table_load_or_restore(store, sched, prev);
    if (st != JET_TABLE_OK) {
        return st;
    }
    jet_table_set_commit(store, previous, jet_table_active_index(store));
    return JET_TABLE_OK;
}

jet_table_status_t jet_table_check_active(const jet_table_store_t *store)
{
    const jet_table_slot_t *sl;

    if (store == NULL) {
        return JET_TABLE_E_NULL;
    }
    sl = jet_table_slot_at(store, jet_table_active_index(store));
    if (sl == NULL) {
        return JET_TABLE_E_NO_ACTIVE;
    }
    return jet_table_check_stored(store, sl);
}

jet_edges_t jet_table_active_edges(const jet_table_store_t *store)
{
    jet_edges_t none;
    const jet_table_slot_t *sl = (store != NULL) ? jet_table_slot_at(store, jet_table_active_index(store)) : NULL;

    if (sl != NULL) {
        return jet_table_slot_edges(sl);
    }
    none.edge = NULL;
    none.count = 0u;
    return none;
}

const jet_table_header_t *jet_table_active_header(const jet_table_store_t *store)
{
    const jet_table_slot_t *sl = (store != NULL) ? jet_table_slot_at(store, jet_table_active_index(store)) : NULL;
    return (sl != NULL) ? &sl->header : NULL;
}

static uint32_t jet_table_version_in(const jet_table_store_t *store, uint8_t slot)
{
    const jet_table_slot_t *sl = jet_table_slot_at(store, slot);
    return (sl != NULL) ? sl->header.version : 0u;
}

uint32_t jet_table_active_version(const jet_table_store_t *store)
{
    return (store != NULL) ? jet_table_version_in(store, jet_table_active_index(store)) : 0u;
}

uint32_t jet_table_previous_version(const jet_table_store_t *store)
{
    return (store != NULL) ? jet_table_version_in(store, jet_table_previous_index(store)) : 0u;
}

uint32_t jet_table_staged_version(const jet_table_store_t *store)
{
    return (store != NULL) ? jet_table_version_in(store, jet_table_staged_index(store)) : 0u;
}

uint32_t jet_table_version_floor(const jet_table_store_t *store)
{
    return (store != NULL) ? store->version_floor : 0u;
}

/*
 * jet_table.c - see jet_table.h for the contract and docs/table-format.md
 * for the format and the validation rules (numbered as in the comments).
 *
 * Images are parsed byte by byte, big-endian, never through a cast of the
 * buffer to a struct, and no byte is read before the length has been shown
 * to cover it: the header only after rule 1 (len >= 52), the records only
 * after rules 5 and 6 (len == image length == 52 + 8 * edge count).
 */
#include "jet_table.h"
#include "jet_crc32.h"

/* Header field offsets (docs/table-format.md, "Header"). */
#define OFF_MAGIC 0u
#define OFF_MAJOR 4u
#define OFF_MINOR 6u
#define OFF_HEADER_LEN 8u
#define OFF_FLAGS 10u
#define OFF_IMAGE_LEN 12u
#define OFF_SPACECRAFT 16u
#define OFF_TABLE_ID 20u
#define OFF_VERSION 24u
#define OFF_THRUSTER_CONFIG 28u
#define OFF_TICK_RATE 32u
#define OFF_DURATION 36u
#define OFF_EDGE_COUNT 40u
#define OFF_RESERVED 44u

#if JET_TABLE_MAX_EDGES < 1u || JET_TABLE_MAX_EDGES > 0x0FFFFFFFu
#error "JET_TABLE_MAX_EDGES out of range"
#endif
#if JET_TABLE_MAX_DURATION != JET_SCHED_MAX_TICK
#error "the table and scheduler disagree on the longest schedule"
#endif

static const char *const status_names[JET_TABLE_STATUS_COUNT] = {
    "OK",
    "E_NULL",
    "E_LIMITS",
    "E_TOO_SHORT",
    "E_MAGIC",
    "E_FORMAT_VERSION",
    "E_HEADER_LENGTH",
    "E_IMAGE_LENGTH",
    "E_EDGE_COUNT",
    "E_CRC",
    "E_RESERVED",
    "E_SPACECRAFT",
    "E_TABLE_ID",
    "E_THRUSTER_CONFIG",
    "E_TICK_RATE",
    "E_VERSION_REPLAY",
    "E_NO_EDGES",
    "E_TOO_MANY_EDGES",
    "E_DURATION",
    "E_TICK_ORDER",
    "E_JET_INDEX",
    "E_OPPOSING_JETS",
    "E_MASK",
    "E_MIN_ON",
    "E_MIN_OFF",
    "E_JETS_ON_AT_END",
    "E_DURATION_MISMATCH",
    "E_NOT_STAGED",
    "E_BUSY",
    "E_CORRUPT",
    "E_NO_PREVIOUS",
    "E_SCHEDULER",
    "E_BUFFER",
};

const char *jet_table_status_name(jet_table_status_t status)
{
    if ((unsigned)status >= (unsigned)JET_TABLE_STATUS_COUNT) {
        return "E_UNKNOWN";
    }
    return status_names[status];
}

/* ---- big-endian access ------------------------------------------------- */

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(((uint32_t)p[0] << 8) | (uint32_t)p[1]);
}

static uint32_t get_u32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) |
           (uint32_t)p[3];
}

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)(v & 0xFFu);
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)((v >> 16) & 0xFFu);
    p[2] = (uint8_t)((v >> 8) & 0xFFu);
    p[3] = (uint8_t)(v & 0xFFu);
}

static void put_header(uint8_t out[JET_TABLE_HEADER_LEN], const jet_table_header_t *h)
{
    put_u32(out + OFF_MAGIC, h->magic);
    put_u16(out + OFF_MAJOR, h->format_major);
    put_u16(out + OFF_MINOR, h->format_minor);
    put_u16(out + OFF_HEADER_LEN, h->header_len);
    put_u16(out + OFF_FLAGS, h->flags);
    put_u32(out + OFF_IMAGE_LEN, h->image_len);
    put_u32(out + OFF_SPACECRAFT, h->spacecraft_id);
    put_u32(out + OFF_TABLE_ID, h->table_id);
    put_u32(out + OFF_VERSION, h->version);
    put_u32(out + OFF_THRUSTER_CONFIG, h->thruster_config_id);
    put_u32(out + OFF_TICK_RATE, h->tick_rate_hz);
    put_u32(out + OFF_DURATION, h->duration_ticks);
    put_u32(out + OFF_EDGE_COUNT, h->edge_count);
    put_u32(out + OFF_RESERVED, h->reserved);
}

static void get_header(const uint8_t *p, jet_table_header_t *h)
{
    h->magic = get_u32(p + OFF_MAGIC);
    h->format_major = get_u16(p + OFF_MAJOR);
    h->format_minor = get_u16(p + OFF_MINOR);
    h->header_len = get_u16(p + OFF_HEADER_LEN);
    h->flags = get_u16(p + OFF_FLAGS);
    h->image_len = get_u32(p + OFF_IMAGE_LEN);
    h->spacecraft_id = get_u32(p + OFF_SPACECRAFT);
    h->table_id = get_u32(p + OFF_TABLE_ID);
    h->version = get_u32(p + OFF_VERSION);
    h->thruster_config_id = get_u32(p + OFF_THRUSTER_CONFIG);
    h->tick_rate_hz = get_u32(p + OFF_TICK_RATE);
    h->duration_ticks = get_u32(p + OFF_DURATION);
    h->edge_count = get_u32(p + OFF_EDGE_COUNT);
    h->reserved = get_u32(p + OFF_RESERVED);
    h->crc = 0u;
}

/* CRC of the image a decoded table encodes to, without building the image. */
static uint32_t crc_of_decoded(const jet_table_header_t *h, const jet_edge_t *edge,
                               uint32_t count)
{
    uint8_t buf[JET_TABLE_HEADER_LEN];
    uint32_t c = jet_crc32_init();
    uint32_t i;

    put_header(buf, h);
    c = jet_crc32_update(c, buf, JET_TABLE_HEADER_LEN);
    for (i = 0u; i < count; ++i) {
        put_u32(buf, edge[i].tick);
        put_u32(buf + 4u, edge[i].mask);
        c = jet_crc32_update(c, buf, JET_TABLE_RECORD_LEN);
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
        limits->forbidden_pair_count > JET_TABLE_MAX_PAIRS) {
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

/* Rules 1-8. Fills *h (with the CRC) when they hold. */
static jet_table_status_t check_format(const uint8_t *p, size_t len, jet_table_header_t *h)
{
    size_t body;
    uint32_t stored;

    if (len < (size_t)JET_TABLE_MIN_IMAGE_LEN) { /* 1 */
        return JET_TABLE_E_TOO_SHORT;
    }
    get_header(p, h); /* the 48 header bytes exist: len >= 52 */
    if (h->magic != JET_TABLE_MAGIC) { /* 2 */
        return JET_TABLE_E_MAGIC;
    }
    if (h->format_major != JET_TABLE_FORMAT_MAJOR ||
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
    body = len - (size_t)JET_TABLE_MIN_IMAGE_LEN;
    if ((body % JET_TABLE_RECORD_LEN) != 0u ||
        (body / JET_TABLE_RECORD_LEN) != (size_t)h->edge_count) {
        return JET_TABLE_E_EDGE_COUNT;
    }
    stored = get_u32(p + (len - JET_TABLE_CRC_LEN));
    if (jet_crc32(p, len - JET_TABLE_CRC_LEN) != stored) { /* 7 */
        return JET_TABLE_E_CRC;
    }
    h->crc = stored;
    if (h->flags != 0u || h->reserved != 0u) { /* 8 */
        return JET_TABLE_E_RESERVED;
    }
    return JET_TABLE_OK;
}

static int mask_allowed(const jet_table_limits_t *lim, uint32_t mask)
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

/* Rules 0-19 on the image at p. Fills *h when the format rules hold. */
static jet_table_status_t validate_image(const uint8_t *p, size_t len,
                                         const jet_table_limits_t *lim, uint32_t floor,
                                         jet_table_header_t *h)
{
    uint32_t on_since[JET_TABLE_MAX_JETS];
    uint32_t off_since[JET_TABLE_MAX_JETS];
    uint32_t ever_on = 0u;
    uint32_t prev_tick = 0u;
    uint32_t prev_mask = 0u;
    uint32_t jets;
    uint32_t i;
    uint32_t j;
    jet_table_status_t st;

    if (p == NULL || lim == NULL || h == NULL) {
        return JET_TABLE_E_NULL;
    }
    st = jet_table_check_limits(lim); /* 0 */
    if (st != JET_TABLE_OK) {
        return st;
    }
    st = check_format(p, len, h); /* 1-8 */
    if (st != JET_TABLE_OK) {
        return st;
    }
    if (h->spacecraft_id != lim->spacecraft_id) { /* 9 */
        return JET_TABLE_E_SPACECRAFT;
    }
    if (h->table_id != lim->table_id) { /* 10 */
        return JET_TABLE_E_TABLE_ID;
    }
    if (h->thruster_config_id != lim->thruster_config_id) { /* 11 */
        return JET_TABLE_E_THRUSTER_CONFIG;
    }
    if (h->tick_rate_hz != lim->tick_rate_hz) { /* 12 */
        return JET_TABLE_E_TICK_RATE;
    }
    if (h->version <= floor) { /* 13 */
        return JET_TABLE_E_VERSION_REPLAY;
    }
    if (h->edge_count == 0u) { /* 14 */
        return JET_TABLE_E_NO_EDGES;
    }
    if (h->edge_count > lim->max_edges) { /* 15; also bounds the loop below */
        return JET_TABLE_E_TOO_MANY_EDGES;
    }
    if (h->duration_ticks > lim->max_duration_ticks) { /* 16 */
        return JET_TABLE_E_DURATION;
    }
    jets = (lim->jet_count == 32u) ? 0xFFFFFFFFu : ((1u << lim->jet_count) - 1u);
    for (j = 0u; j < JET_TABLE_MAX_JETS; ++j) {
        on_since[j] = 0u;
        off_since[j] = 0u;
    }
    for (i = 0u; i < h->edge_count; ++i) { /* 17, edge by edge */
        /* in bounds: 48 + 8 * i + 8 <= 48 + 8 * edge_count = len - 4 */
        const uint8_t *rec = p + JET_TABLE_HEADER_LEN + (size_t)i * JET_TABLE_RECORD_LEN;
        const uint32_t tick = get_u32(rec);
        const uint32_t mask = get_u32(rec + 4u);
        uint32_t turned_on;
        uint32_t turned_off;
        uint32_t k;

        if (i > 0u && tick <= prev_tick) { /* 17a */
            return JET_TABLE_E_TICK_ORDER;
        }
        if ((mask & ~jets) != 0u) { /* 17b */
            return JET_TABLE_E_JET_INDEX;
        }
        for (k = 0u; k < lim->forbidden_pair_count; ++k) { /* 17c */
            const uint32_t pair = (1u << lim->forbidden_pair[k].a) | (1u << lim->forbidden_pair[k].b);
            if ((mask & pair) == pair) {
                return JET_TABLE_E_OPPOSING_JETS;
            }
        }
        if (!mask_allowed(lim, mask)) { /* 17d */
            return JET_TABLE_E_MASK;
        }
        turned_off = prev_mask & ~mask;
        turned_on = mask & ~prev_mask;
        for (j = 0u; j < lim->jet_count; ++j) { /* 17e */
            if (((turned_off >> j) & 1u) != 0u && tick - on_since[j] < lim->min_on_ticks) {
                return JET_TABLE_E_MIN_ON;
            }
        }
        for (j = 0u; j < lim->jet_count; ++j) { /* 17f */
            if (((turned_on >> j) & 1u) != 0u && ((ever_on >> j) & 1u) != 0u &&
                tick - off_since[j] < lim->min_off_ticks) {
                return JET_TABLE_E_MIN_OFF;
            }
        }
        for (j = 0u; j < lim->jet_count; ++j) {
            if (((turned_on >> j) & 1u) != 0u) {
                on_since[j] = tick;
            }
            if (((turned_off >> j) & 1u) != 0u) {
                off_since[j] = tick;
            }
        }
        ever_on |= mask;
        prev_tick = tick;
        prev_mask = mask;
    }
    if (prev_mask != 0u) { /* 18 */
        return JET_TABLE_E_JETS_ON_AT_END;
    }
    if (prev_tick != h->duration_ticks) { /* 19 */
        return JET_TABLE_E_DURATION_MISMATCH;
    }
    return JET_TABLE_OK;
}

jet_table_status_t jet_table_validate(const uint8_t *image, size_t len,
                                      const jet_table_limits_t *limits,
                                      uint32_t version_floor)
{
    jet_table_header_t h;
    return validate_image(image, len, limits, version_floor, &h);
}

jet_table_status_t jet_table_read_header(const uint8_t *image, size_t len,
                                         jet_table_header_t *header)
{
    jet_table_header_t h;
    jet_table_status_t st;

    if (image == NULL || header == NULL) {
        return JET_TABLE_E_NULL;
    }
    st = check_format(image, len, &h);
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
    h.format_major = (uint16_t)JET_TABLE_FORMAT_MAJOR;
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
    h.crc = 0u;
    put_header(out, &h);
    off = JET_TABLE_HEADER_LEN;
    for (i = 0u; i < edges.count; ++i) {
        put_u32(out + off, edges.edge[i].tick);
        put_u32(out + off + 4u, edges.edge[i].mask);
        off += JET_TABLE_RECORD_LEN;
    }
    put_u32(out + off, jet_crc32(out, off));
    *out_len = need;
    return JET_TABLE_OK;
}

/* ---- the store --------------------------------------------------------- */

static int slot_ok(uint8_t index)
{
    return index < JET_TABLE_SLOTS;
}

static jet_table_slot_t *slot_at(jet_table_store_t *s, uint8_t index)
{
    return slot_ok(index) ? &s->slot[index] : NULL;
}

static const jet_table_slot_t *slot_at_c(const jet_table_store_t *s, uint8_t index)
{
    return slot_ok(index) ? &s->slot[index] : NULL;
}

/* The decoded copy still encodes to the bytes that were validated. */
static int slot_intact(const jet_table_slot_t *sl)
{
    return sl->header.edge_count <= JET_TABLE_MAX_EDGES &&
           crc_of_decoded(&sl->header, sl->edge, sl->header.edge_count) == sl->header.crc;
}

static jet_edges_t slot_edges(const jet_table_slot_t *sl)
{
    jet_edges_t e;
    e.edge = sl->edge;
    e.count = sl->header.edge_count;
    return e;
}

static void slot_free(jet_table_store_t *s, uint8_t *index)
{
    jet_table_slot_t *sl = slot_at(s, *index);
    if (sl != NULL) {
        sl->role = JET_TABLE_SLOT_FREE;
    }
    *index = JET_TABLE_NO_SLOT;
}

jet_table_status_t jet_table_store_init(jet_table_store_t *store,
                                        const jet_table_limits_t *limits)
{
    uint32_t i;
    jet_table_status_t st;

    if (store == NULL || limits == NULL) {
        return JET_TABLE_E_NULL;
    }
    st = jet_table_check_limits(limits);
    if (st != JET_TABLE_OK) {
        return st;
    }
    store->limits = *limits;
    for (i = 0u; i < JET_TABLE_SLOTS; ++i) {
        store->slot[i].role = JET_TABLE_SLOT_FREE;
        store->slot[i].header.edge_count = 0u;
        store->slot[i].header.version = 0u;
    }
    store->version_floor = 0u;
    store->active = JET_TABLE_NO_SLOT;
    store->previous = JET_TABLE_NO_SLOT;
    store->staged = JET_TABLE_NO_SLOT;
    return JET_TABLE_OK;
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
    st = validate_image(image, len, &store->limits, store->version_floor, &h);
    if (st != JET_TABLE_OK) {
        return st; /* nothing touched */
    }
    /* The slot that is neither active nor previous: the staged one, or a free one. */
    if (slot_ok(store->staged)) {
        target = store->staged;
    } else {
        for (i = 0u; i < JET_TABLE_SLOTS; ++i) {
            if (i != store->active && i != store->previous) {
                target = i;
                break;
            }
        }
    }
    sl = slot_at(store, target);
    if (sl == NULL) {
        return JET_TABLE_E_CORRUPT; /* store bookkeeping damaged: refuse */
    }
    store->staged = JET_TABLE_NO_SLOT;
    sl->role = JET_TABLE_SLOT_FREE;
    sl->header = h;
    for (k = 0u; k < h.edge_count; ++k) { /* edge_count <= max_edges <= capacity */
        const uint8_t *rec = image + JET_TABLE_HEADER_LEN + (size_t)k * JET_TABLE_RECORD_LEN;
        sl->edge[k].tick = get_u32(rec);
        sl->edge[k].mask = get_u32(rec + 4u);
    }
    /* The copy must be what was validated (the image may have changed meanwhile). */
    if (!slot_intact(sl)) {
        return JET_TABLE_E_CORRUPT;
    }
    sl->role = JET_TABLE_SLOT_STAGED;
    store->staged = target;
    return JET_TABLE_OK;
}

void jet_table_discard_staged(jet_table_store_t *store)
{
    if (store != NULL) {
        slot_free(store, &store->staged);
    }
}

/* Load `sl` into the scheduler; on refusal put the active table back. */
static jet_table_status_t load_or_restore(jet_table_store_t *store, jet_scheduler_t *sched,
                                          const jet_table_slot_t *sl)
{
    const jet_table_slot_t *act;

    if (jet_scheduler_load(sched, slot_edges(sl)) == JET_SCHED_OK) {
        return JET_TABLE_OK;
    }
    act = slot_at_c(store, store->active);
    if (act != NULL) {
        (void)jet_scheduler_load(sched, slot_edges(act));
    }
    return JET_TABLE_E_SCHEDULER;
}

static jet_table_status_t activate(jet_table_store_t *store, jet_scheduler_t *sched,
                                   int abort_running)
{
    jet_table_slot_t *sl;
    jet_table_status_t st;
    uint8_t old_active;

    if (store == NULL || sched == NULL) {
        return JET_TABLE_E_NULL;
    }
    sl = slot_at(store, store->staged);
    if (sl == NULL || sl->role != JET_TABLE_SLOT_STAGED) {
        return JET_TABLE_E_NOT_STAGED;
    }
    if (!abort_running && jet_scheduler_state(sched) == JET_SCHED_RUNNING) {
        return JET_TABLE_E_BUSY;
    }
    if (!slot_intact(sl)) {
        slot_free(store, &store->staged);
        return JET_TABLE_E_CORRUPT;
    }
    if (sl->header.version <= store->version_floor) {
        slot_free(store, &store->staged);
        return JET_TABLE_E_VERSION_REPLAY;
    }
    if (jet_scheduler_state(sched) == JET_SCHED_RUNNING) {
        jet_scheduler_abort(sched); /* only reached with abort_running */
    }
    st = load_or_restore(store, sched, sl);
    if (st != JET_TABLE_OK) {
        return st;
    }
    /* The swap: from here on nothing can fail. */
    old_active = store->active;
    slot_free(store, &store->previous);
    if (slot_ok(old_active)) {
        store->slot[old_active].role = JET_TABLE_SLOT_PREVIOUS;
        store->previous = old_active;
    }
    sl->role = JET_TABLE_SLOT_ACTIVE;
    store->active = store->staged;
    store->staged = JET_TABLE_NO_SLOT;
    store->version_floor = sl->header.version;
    return JET_TABLE_OK;
}

jet_table_status_t jet_table_activate(jet_table_store_t *store, jet_scheduler_t *sched)
{
    return activate(store, sched, 0);
}

jet_table_status_t jet_table_activate_abort(jet_table_store_t *store, jet_scheduler_t *sched)
{
    return activate(store, sched, 1);
}

jet_table_status_t jet_table_revert(jet_table_store_t *store, jet_scheduler_t *sched)
{
    jet_table_slot_t *prev;
    jet_table_status_t st;
    uint8_t old_active;

    if (store == NULL || sched == NULL) {
        return JET_TABLE_E_NULL;
    }
    prev = slot_at(store, store->previous);
    if (prev == NULL || prev->role != JET_TABLE_SLOT_PREVIOUS) {
        return JET_TABLE_E_NO_PREVIOUS;
    }
    if (jet_scheduler_state(sched) == JET_SCHED_RUNNING) {
        return JET_TABLE_E_BUSY;
    }
    if (!slot_intact(prev)) {
        slot_free(store, &store->previous);
        return JET_TABLE_E_CORRUPT;
    }
    st = load_or_restore(store, sched, prev);
    if (st != JET_TABLE_OK) {
        return st;
    }
    old_active = store->active;
    prev->role = JET_TABLE_SLOT_ACTIVE;
    store->active = store->previous;
    store->previous = JET_TABLE_NO_SLOT;
    if (slot_ok(old_active)) {
        store->slot[old_active].role = JET_TABLE_SLOT_PREVIOUS;
        store->previous = old_active;
    }
    return JET_TABLE_OK;
}

jet_table_status_t jet_table_check_active(const jet_table_store_t *store)
{
    const jet_table_slot_t *sl;

    if (store == NULL) {
        return JET_TABLE_E_NULL;
    }
    sl = slot_at_c(store, store->active);
    if (sl == NULL) {
        return JET_TABLE_E_NOT_STAGED;
    }
    return slot_intact(sl) ? JET_TABLE_OK : JET_TABLE_E_CORRUPT;
}

jet_edges_t jet_table_active_edges(const jet_table_store_t *store)
{
    jet_edges_t none;
    const jet_table_slot_t *sl = (store != NULL) ? slot_at_c(store, store->active) : NULL;

    if (sl != NULL) {
        return slot_edges(sl);
    }
    none.edge = NULL;
    none.count = 0u;
    return none;
}

const jet_table_header_t *jet_table_active_header(const jet_table_store_t *store)
{
    const jet_table_slot_t *sl = (store != NULL) ? slot_at_c(store, store->active) : NULL;
    return (sl != NULL) ? &sl->header : NULL;
}

static uint32_t version_at(const jet_table_store_t *store, int which)
{
    const jet_table_slot_t *sl;
    if (store == NULL) {
        return 0u;
    }
    sl = slot_at_c(store, which == 0 ? store->active : (which == 1 ? store->previous : store->staged));
    return (sl != NULL) ? sl->header.version : 0u;
}

uint32_t jet_table_active_version(const jet_table_store_t *store)
{
    return version_at(store, 0);
}

uint32_t jet_table_previous_version(const jet_table_store_t *store)
{
    return version_at(store, 1);
}

uint32_t jet_table_staged_version(const jet_table_store_t *store)
{
    return version_at(store, 2);
}

uint32_t jet_table_version_floor(const jet_table_store_t *store)
{
    return (store != NULL) ? store->version_floor : 0u;
}

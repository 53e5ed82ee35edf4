/*
 * jet_table_store.c - the table store: slots, staging, activation, revert,
 * scrubbing and recovery (jet_table.h; the contract). Images are read and
 * checked through the codec (jet_table_image.h).
 *
 * The store's writes: staging writes only the slot that is neither active
 * nor previous, then the staged index; activation writes the floor (hook
 * first), then the commit word; revert writes the commit word. Each is
 * followed by JET_TABLE_FAULT_POINT(), where the fault-injection test cuts the power.
 */
#include "jet_table.h"
#include "jet_table_image.h"

#if JET_TABLE_SLOTS >= JET_TABLE_NO_SLOT
#error "slot indices must fit below JET_TABLE_NO_SLOT"
#endif

#ifdef JET_TABLE_FAULT_INJECTION
void jet_table_fault_point(void);
#define JET_TABLE_FAULT_POINT() jet_table_fault_point()
#else
#define JET_TABLE_FAULT_POINT() ((void)0)
#endif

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
 * now: its CRC (E_CORRUPT), then the rules of a decoded table.
 */
static jet_table_status_t jet_table_check_stored(const jet_table_store_t *s, const jet_table_slot_t *sl)
{
    if (!jet_table_slot_intact(sl)) {
        return JET_TABLE_E_CORRUPT;
    }
    return jet_table_check_decoded(&s->limits, &sl->header, sl->edge);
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
        sl->edge[k] = jet_table_image_edge(image, k);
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

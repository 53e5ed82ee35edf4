/*
 * jet_scheduler.c - see jet_scheduler.h for the contract.
 *
 * The scheduler keeps the index of the next edge not yet in force, so a tick
 * only looks at edges it has not passed yet: each edge is passed once per
 * maneuver, whatever the call pattern.
 */
#include <stddef.h>
#include "jet_scheduler.h"

/* Structural checks only; what the masks mean is the table module's business. */
static jet_sched_status_t jet_scheduler_validate_edges(jet_edges_t edges)
{
    uint32_t i;

    if (edges.count == 0u) {
        return JET_SCHED_E_BAD_EDGES;
    }
    if (edges.edge == NULL) {
        return JET_SCHED_E_NULL;
    }
    for (i = 1u; i < edges.count; ++i) {
        if (edges.edge[i].tick <= edges.edge[i - 1u].tick) {
            return JET_SCHED_E_BAD_EDGES;
        }
    }
    /* Edges increase, so bounding the last bounds them all. */
    if (edges.edge[edges.count - 1u].tick > JET_SCHED_MAX_TICK) {
        return JET_SCHED_E_BAD_EDGES;
    }
    if (edges.edge[edges.count - 1u].mask != 0u) {
        return JET_SCHED_E_BAD_EDGES;
    }
    return JET_SCHED_OK;
}

static void jet_scheduler_close_all(jet_scheduler_t *s, jet_sched_state_t state)
{
    s->mask = 0u;
    s->state = state;
}

static void jet_scheduler_reset(jet_scheduler_t *s)
{
    s->edges.edge = NULL;
    s->edges.count = 0u;
    s->start = 0u;
    s->next = 0u;
    s->missed = 0u;
    s->grant = NULL;
    s->granted = 0u;
    jet_scheduler_close_all(s, JET_SCHED_IDLE);
}

/* The store that granted the schedule has since changed its grant word. */
static int jet_scheduler_revoked(const jet_scheduler_t *s)
{
    return s->grant != NULL && *s->grant != s->granted;
}

/*
 * Apply every edge due at `elapsed`. Of the edges passed by this call only
 * the last one is ever in force; the others are counted as missed.
 */
static void jet_scheduler_advance(jet_scheduler_t *s, uint32_t elapsed)
{
    const uint32_t first = s->next;
    uint32_t i = first;

    while (i < s->edges.count && s->edges.edge[i].tick <= elapsed) {
        ++i;
    }
    if (i == first) {
        return;
    }
    s->missed += (i - first) - 1u;
    s->next = i;
    if (i == s->edges.count) {
        /* Forced rather than read: the last edge's mask was 0 at load, and
         * the jets must be closed at the end even if the table changed. */
        jet_scheduler_close_all(s, JET_SCHED_DONE);
    } else {
        s->mask = s->edges.edge[i - 1u].mask;
    }
}

jet_sched_status_t jet_scheduler_init(jet_scheduler_t *s)
{
    if (s == NULL) {
        return JET_SCHED_E_NULL;
    }
    jet_scheduler_reset(s);
    return JET_SCHED_OK;
}

jet_sched_status_t jet_scheduler_load_granted(jet_scheduler_t *s, jet_edges_t edges,
                                              const uint32_t *grant)
{
    jet_sched_status_t st;

    if (s == NULL) {
        return JET_SCHED_E_NULL;
    }
    if (s->state == JET_SCHED_RUNNING) {
        jet_scheduler_close_all(s, JET_SCHED_ABORTED);
        return JET_SCHED_E_BUSY;
    }
    jet_scheduler_reset(s);
    st = jet_scheduler_validate_edges(edges);
    if (st == JET_SCHED_OK) {
        s->edges = edges;
        if (grant != NULL) {
            s->grant = grant;
            s->granted = *grant;
        }
    }
    return st;
}

jet_sched_status_t jet_scheduler_load(jet_scheduler_t *s, jet_edges_t edges)
{
    return jet_scheduler_load_granted(s, edges, NULL);
}

/* Start when the schedule's grant is `grant` (NULL: none) and still holds. */
static jet_sched_status_t jet_scheduler_start_with(jet_scheduler_t *s, uint32_t now, const uint32_t *grant)
{
    if (s == NULL) {
        return JET_SCHED_E_NULL;
    }
    if (s->state == JET_SCHED_RUNNING) {
        jet_scheduler_close_all(s, JET_SCHED_ABORTED);
        return JET_SCHED_E_BUSY;
    }
    if (s->edges.count == 0u || s->edges.edge == NULL) {
        s->mask = 0u;
        return JET_SCHED_E_NOT_LOADED;
    }
    if (s->grant != grant || jet_scheduler_revoked(s)) {
        s->mask = 0u;
        return JET_SCHED_E_NOT_GRANTED;
    }
    s->start = now;
    s->next = 0u;
    s->missed = 0u;
    jet_scheduler_close_all(s, JET_SCHED_RUNNING);
    return JET_SCHED_OK;
}

jet_sched_status_t jet_scheduler_start(jet_scheduler_t *s, uint32_t now)
{
    return jet_scheduler_start_with(s, now, NULL);
}

jet_sched_status_t jet_scheduler_start_granted(jet_scheduler_t *s, uint32_t now,
                                               const uint32_t *grant)
{
    return grant == NULL ? JET_SCHED_E_NULL : jet_scheduler_start_with(s, now, grant);
}

void jet_scheduler_unload(jet_scheduler_t *s)
{
    jet_sched_state_t state;

    if (s == NULL) {
        return;
    }
    state = (s->state == JET_SCHED_RUNNING) ? JET_SCHED_ABORTED : s->state;
    jet_scheduler_reset(s);
    s->state = state;
}

uint32_t jet_scheduler_tick(jet_scheduler_t *s, uint32_t now)
{
    uint32_t elapsed;

    if (s == NULL) {
        return 0u;
    }
    if (s->state != JET_SCHED_RUNNING) {
        s->mask = 0u;
        return 0u;
    }
    if (jet_scheduler_revoked(s)) {
        jet_scheduler_close_all(s, JET_SCHED_ABORTED);
        return 0u;
    }
    /* Unsigned subtraction is the modulo-2^32 distance, across the wrap. */
    elapsed = now - s->start;
    /* Below 2^31: now or later (the last edge plus the lateness slack);
     * from 2^31 on: before the start. */
    if (elapsed <= JET_SCHED_MAX_TICK + JET_SCHED_LATE_SLACK) {
        jet_scheduler_advance(s, elapsed);
    }
    return s->mask;
}

jet_sched_status_t jet_scheduler_next_edge(const jet_scheduler_t *s, uint32_t *at)
{
    if (s == NULL || at == NULL) {
        return JET_SCHED_E_NULL;
    }
    if (s->state != JET_SCHED_RUNNING) {
        return JET_SCHED_E_NOT_RUNNING;
    }
    if (jet_scheduler_revoked(s)) {
        return JET_SCHED_E_NOT_GRANTED;
    }
    /* RUNNING implies next < count: reaching the last edge ends the run. */
    *at = s->start + s->edges.edge[s->next].tick;
    return JET_SCHED_OK;
}

void jet_scheduler_abort(jet_scheduler_t *s)
{
    if (s == NULL) {
        return;
    }
    if (s->state == JET_SCHED_RUNNING) {
        jet_scheduler_close_all(s, JET_SCHED_ABORTED);
    } else {
        s->mask = 0u;
    }
}

jet_sched_state_t jet_scheduler_state(const jet_scheduler_t *s)
{
    return (s == NULL) ? JET_SCHED_IDLE : s->state;
}

uint32_t jet_scheduler_mask(const jet_scheduler_t *s)
{
    return (s == NULL) ? 0u : s->mask;
}

uint32_t jet_scheduler_missed(const jet_scheduler_t *s)
{
    return (s == NULL) ? 0u : s->missed;
}

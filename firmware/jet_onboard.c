/*
 * jet_onboard.c - the on-board re-solver's driver (jet_onboard.h), in the
 * precision jet_real.h selects: this file is the double build,
 * jet_onboard_f.c includes it for the float one.
 *
 * The model is the generated data of one spec; nothing here depends on a
 * spec but through it. Every loop is bounded by a model size, and the
 * sizes are bounded at generation (n_z <= JET_RESOLVE_MAX_N, transitions
 * <= JET_RESOLVE_MAX_TRANSITIONS).
 */
#include "jet_onboard.h"

#include <math.h>
#include "jet_newton.h"
#include "jet_scheduler.h"

typedef JET_REAL_NAME(onboard_model_t) model_t;
typedef JET_REAL_NAME(onboard_structure_t) structure_t;
typedef JET_REAL_NAME(onboard_result_t) result_t;

/* The caller's workspace, seen through the model's layout. */
typedef struct {
    jet_real_t *z;
    jet_real_t *root;
    jet_real_t *newton;
    jet_real_t *p;
    jet_real_t *p_target;
    jet_real_t *h;
    jet_real_t *frac;
    uint32_t *pivot;
    int64_t *tick;
    jet_resolve_transition_t *tr;
    jet_edge_t *edge;
} work_view_t;

/* What jet_newton_solve passes back to the residual: the structure and the parameters. */
typedef struct {
    const structure_t *structure;
    const jet_real_t *p;
} eval_ctx_t;

static work_view_t jet_onboard_work_view(const model_t *m, void *work)
{
    unsigned char *base = (unsigned char *)work;
    const jet_onboard_layout_t *l = &m->layout;
    work_view_t w;
    w.z = (jet_real_t *)(void *)(base + l->z);
    w.root = (jet_real_t *)(void *)(base + l->root);
    w.newton = (jet_real_t *)(void *)(base + l->newton);
    w.p = (jet_real_t *)(void *)(base + l->p);
    w.p_target = (jet_real_t *)(void *)(base + l->p_target);
    w.h = (jet_real_t *)(void *)(base + l->h);
    w.frac = (jet_real_t *)(void *)(base + l->frac);
    w.pivot = (uint32_t *)(void *)(base + l->pivot);
    w.tick = (int64_t *)(void *)(base + l->tick);
    w.tr = (jet_resolve_transition_t *)(void *)(base + l->tr);
    w.edge = (jet_edge_t *)(void *)(base + l->edge);
    return w;
}

static int jet_onboard_finite(jet_real_t v)
{
    return isfinite(v) ? 1 : 0;
}

/*
 * F(z, p) and, when jac is not NULL, dF/dz, for jet_newton_solve: with the
 * Jacobian one CasADi function computes both, sharing the sines and cosines.
 */
static void jet_onboard_evaluate(void *ctx, const jet_real_t *z, jet_real_t *r, jet_real_t *jac)
{
    const eval_ctx_t *e = (const eval_ctx_t *)ctx;
    const jet_real_t *arg[2];
    jet_real_t *res[2];
    arg[0] = z;
    arg[1] = e->p;
    res[0] = r;
    res[1] = jac;
    (void)(jac == NULL ? e->structure->residual : e->structure->residual_jacobian)(arg, res, NULL, NULL, 0);
}

/* Does z keep structure s (every entry of its check > 0)? */
static int jet_onboard_keeps_structure(const structure_t *s, const jet_real_t *z, jet_real_t *h)
{
    const jet_real_t *arg[1];
    jet_real_t *res[1];
    uint32_t i;
    arg[0] = z;
    res[0] = h;
    (void)s->check(arg, res, NULL, NULL, 0);
    for (i = 0u; i < s->n_check; ++i) {
        if (!(h[i] > JET_REAL_C(0.0))) {
            return 0;
        }
    }
    return 1;
}

/* p for frequency scales freq_scale[mode] and the move's disp_scale. */
static void jet_onboard_params(const model_t *m, const jet_real_t *freq_scale, jet_real_t disp_scale, jet_real_t *p)
{
    uint32_t i;
    for (i = 0u; i + 1u < m->n_p; ++i) {
        p[i] = m->omega_nominal[i] * freq_scale[m->mode_of[i]];
    }
    p[m->n_p - 1u] = m->target_nominal * disp_scale;
}

/*
 * The envelope check of the inputs (E_NOT_FINITE before E_ENVELOPE, OK)
 * and *cell, the start-table cell they fall in: per axis, the upper bound
 * belongs to its last cell; frac[axis] is where in the cell, 0 .. 1.
 */
static jet_resolve_status_t jet_onboard_locate(const model_t *m, const jet_real_t *freq_scale, jet_real_t disp_scale,
                                               uint32_t *cell, jet_real_t *frac)
{
    const jet_real_t cells = (jet_real_t)m->cells;
    uint32_t a;
    uint32_t c = 0u;
    int outside = 0;
    for (a = 0u; a <= m->n_flex; ++a) {
        const int move = a == m->n_flex;
        const jet_real_t lo = move ? m->disp_lo : m->freq_lo[a];
        const jet_real_t hi = move ? m->disp_hi : m->freq_hi[a];
        const jet_real_t v = move ? disp_scale : freq_scale[a];
        const jet_real_t width = (hi - lo) / cells;
        uint32_t i = 0u;
        if (!jet_onboard_finite(v)) {
            return JET_RESOLVE_E_NOT_FINITE;
        }
        const int inside = v >= lo && v <= hi;
        outside |= !inside;
        frac[a] = JET_REAL_C(0.0);
        if (inside && width > JET_REAL_C(0.0)) {
            const jet_real_t t = (v - lo) / width;
            i = t < cells ? (uint32_t)t : m->cells - 1u;
            frac[a] = t - (jet_real_t)i;
        }
        c = c * m->cells + i;
    }
    if (outside) {
        return JET_RESOLVE_E_ENVELOPE;
    }
    *cell = c;
    return JET_RESOLVE_OK;
}

/*
 * The leaf of `cell` the inputs fall in: down the cell's k-d tree, each
 * split halving frac on its axis (exact in binary: a doubling, then at most
 * a subtraction of 1 from a value in [1, 2]); the midpoint belongs to the
 * upper half. E_SIZE for a malformed tree: an index out of range, a split
 * on no axis, or more than max_depth splits; never a read out of bounds.
 */
static jet_resolve_status_t jet_onboard_leaf(const model_t *m, uint32_t cell, jet_real_t *frac, uint32_t *leaf)
{
    uint32_t node = cell;
    uint32_t depth;
    if (m->n_nodes == 0u) {
        *leaf = cell;
        return cell < m->n_leaves ? JET_RESOLVE_OK : JET_RESOLVE_E_SIZE;
    }
    if (m->node == NULL || cell >= m->n_nodes || m->max_depth > JET_ONBOARD_MAX_DEPTH) {
        return JET_RESOLVE_E_SIZE;
    }
    for (depth = 0u; depth <= JET_ONBOARD_MAX_DEPTH; ++depth) {
        const jet_onboard_node_t *n = &m->node[node];
        uint32_t axis;
        jet_real_t u;
        if (n->split == 0u) {
            if (n->child >= m->n_leaves) {
                return JET_RESOLVE_E_SIZE;
            }
            *leaf = n->child;
            return JET_RESOLVE_OK;
        }
        axis = (uint32_t)n->split - 1u;
        if (depth >= m->max_depth || axis > m->n_flex || (uint32_t)n->child + 1u >= m->n_nodes) {
            return JET_RESOLVE_E_SIZE;
        }
        u = frac[axis] + frac[axis];
        node = (uint32_t)n->child + (u >= JET_REAL_C(1.0) ? 1u : 0u);
        frac[axis] = u >= JET_REAL_C(1.0) ? u - JET_REAL_C(1.0) : u;
    }
    return JET_RESOLVE_E_SIZE;
}

/*
 * From start k to the parameters in w->p_target: the start's root moved
 * along its slope, then Newton (substeps = 1, the default); more sub-steps
 * walk there from the start's anchor, each predicted by the slope.
 * OK when the root keeps the start's structure.
 */
static jet_resolve_status_t jet_onboard_solve_from(const model_t *m, uint32_t k, const work_view_t *w,
                                                   uint32_t *iterations, jet_real_t *residual)
{
    const uint32_t np = m->n_p;
    const structure_t *s = &m->structure[m->start_structure[k]];
    const jet_real_t *anchor = &m->start[(size_t)k * (np + m->n_z * (1u + np))];
    const jet_real_t *root = anchor + np;
    const jet_real_t *dz_dp = root + m->n_z;
    const uint32_t n_z = s->n_z;
    const uint32_t substeps = m->substeps;
    jet_real_t *const z = w->z;
    jet_real_t *const p = w->p;
    eval_ctx_t ctx;
    jet_newton_problem_t problem;
    uint32_t i, j, step;
    ctx.structure = s;
    ctx.p = p;
    problem.n = n_z;
    problem.max_iterations = m->max_iterations;
    problem.tolerance = m->tolerance;
    problem.evaluate = jet_onboard_evaluate;
    problem.ctx = &ctx;
    for (i = 0u; i < n_z; ++i) {
        z[i] = root[i];
    }
    for (j = 0u; j < np; ++j) {
        p[j] = anchor[j];
    }
    for (step = 1u; step <= substeps; ++step) {
        jet_newton_result_t res;
        jet_resolve_status_t st;
        for (j = 0u; j < np; ++j) {
            const jet_real_t next = step == substeps ? w->p_target[j]
                                    : anchor[j] + (w->p_target[j] - anchor[j]) *
                                                      ((jet_real_t)step / (jet_real_t)substeps);
            const jet_real_t dp = next - p[j];
            const jet_real_t *slope = dz_dp + j; /* dz_dp[i][j], row by row */
            p[j] = next;
            for (i = 0u; i < n_z; ++i) {
                z[i] += *slope * dp;
                slope += np;
            }
        }
        st = jet_newton_solve(&problem, z, w->newton, w->pivot, &res);
        *iterations += res.iterations;
        *residual = res.residual;
        if (st != JET_RESOLVE_OK) {
            return st;
        }
        if (jet_onboard_keeps_structure(s, z, w->h) == 0) {
            return JET_RESOLVE_E_ORDERING;
        }
    }
    return JET_RESOLVE_OK;
}

static inline jet_real_t jet_onboard_edge_time(const model_t *m, const jet_onboard_transition_t *t, const jet_real_t *x,
                                        uint32_t n_x)
{
    jet_real_t v;
    if (t->i1 < 0) {
        return JET_REAL_C(0.0);
    }
    v = x[t->i1];
    if (t->c1 == 2) {
        v = v + v;
    }
    if (t->c2 > 0) {
        v = v + x[t->i2];
    } else if (t->c2 < 0) {
        v = v - x[t->i2];
    }
    if (t->snap != 0u) {
        const jet_real_t tf = x[n_x - 1u];
        if (JET_REAL_FABS(v - tf) <= m->snap_rtol * tf) {
            v = tf;
        }
    }
    return v;
}

/* The maneuver's length under structure s: its last transition, the final closing, is the latest. */
static jet_real_t jet_onboard_final_time(const model_t *m, const structure_t *s, const jet_real_t *x)
{
    jet_real_t tf = JET_REAL_C(0.0);
    uint32_t i;
    for (i = 0u; i < s->n_transitions; ++i) {
        const jet_real_t e = jet_onboard_edge_time(m, &m->transition[s->first_transition + i], x, s->n_x);
        tf = e > tf ? e : tf;
    }
    return tf;
}

static void jet_onboard_clear_result(result_t *out, const jet_real_t *x)
{
    out->x = x;
    out->residual = JET_REAL_C(0.0);
    out->iterations = 0u;
    out->iterations_total = 0u;
    out->solves = 0u;
    out->cell = 0u;
    out->structure = 0u;
    out->n_x = 0u;
    out->table_status = JET_TABLE_OK;
}

/* A failed solve's x: zeros. */
static jet_resolve_status_t jet_onboard_no_answer(const model_t *m, jet_real_t *root, jet_resolve_status_t st)
{
    uint32_t i;
    for (i = 0u; i < m->n_z; ++i) {
        root[i] = JET_REAL_C(0.0);
    }
    return st;
}

jet_resolve_status_t JET_REAL_NAME(onboard_solve)(const model_t *model, const jet_real_t *freq_scale,
                                                  jet_real_t disp_scale, void *work, result_t *out)
{
    work_view_t w;
    jet_real_t best = JET_REAL_C(0.0);
    jet_resolve_status_t first; /* the cell's own start's, reported when every start fails */
    uint32_t i, k, cell = 0u, leaf = 0u;

    if (model == NULL || freq_scale == NULL || work == NULL || out == NULL) {
        return JET_RESOLVE_E_NULL;
    }
    w = jet_onboard_work_view(model, work);
    jet_onboard_clear_result(out, w.root);
    first = jet_onboard_locate(model, freq_scale, disp_scale, &cell, w.frac);
    if (first == JET_RESOLVE_OK) {
        first = jet_onboard_leaf(model, cell, w.frac, &leaf);
    }
    if (first != JET_RESOLVE_OK) {
        return jet_onboard_no_answer(model, w.root, first);
    }
    jet_onboard_params(model, freq_scale, disp_scale, w.p_target);
    out->cell = leaf;
    if (model->cell_first[leaf + 1u] <= model->cell_first[leaf]) {
        /* a leaf without starts is malformed model data: no answer, not an empty OK */
        return jet_onboard_no_answer(model, w.root, JET_RESOLVE_E_SIZE);
    }
    /*
     * Every start of the leaf; each root that keeps its structure is a
     * feasible schedule, and the least t_f among them is the answer (the
     * optimum's structure is among the leaf's; docs/resolve.md).
     */
    for (k = model->cell_first[leaf]; k < model->cell_first[leaf + 1u]; ++k) {
        const uint32_t sk = model->start_structure[k];
        const structure_t *s = &model->structure[sk];
        uint32_t iterations = 0u;
        jet_real_t residual = JET_REAL_C(0.0);
        jet_real_t tf;
        const jet_resolve_status_t st = jet_onboard_solve_from(model, k, &w, &iterations, &residual);
        out->iterations_total += iterations;
        out->solves += 1u;
        if (st != JET_RESOLVE_OK) {
            first = k == model->cell_first[leaf] ? st : first;
            continue;
        }
        tf = jet_onboard_final_time(model, s, w.z);
        if (out->n_x == 0u || tf < best) {
            best = tf;
            out->structure = sk;
            out->n_x = s->n_x;
            out->iterations = iterations;
            out->residual = residual;
            for (i = 0u; i < s->n_z; ++i) {
                w.root[i] = w.z[i];
            }
        }
    }
    return out->n_x == 0u ? jet_onboard_no_answer(model, w.root, first) : JET_RESOLVE_OK;
}

jet_resolve_status_t JET_REAL_NAME(onboard_ticks)(const model_t *model, uint32_t structure,
                                                  const jet_real_t *x, int64_t *tick, uint32_t *count)
{
    const structure_t *s;
    const jet_onboard_transition_t *tr;
    uint32_t i, j;
    if (model == NULL || x == NULL || tick == NULL || count == NULL) {
        return JET_RESOLVE_E_NULL;
    }
    *count = 0u;
    if (structure >= model->n_structures) {
        return JET_RESOLVE_E_SIZE;
    }
    s = &model->structure[structure];
    tr = &model->transition[s->first_transition];
    for (i = 0u; i < s->n_transitions; ++i) {
        const jet_real_t e = jet_onboard_edge_time(model, &tr[i], x, s->n_x);
        /* x = (t + shift) * rate; shift = 0 for an opening (docs/quantization.md) */
        const jet_real_t xi = tr[i].opens != 0u ? e * model->tick_rate : (e + model->closing_shift) * model->tick_rate;
        int64_t k;
        /* No tick outside -1 .. JET_SCHED_MAX_TICK + 1 can be valid; inside, the cast is exact. */
        if (!jet_onboard_finite(xi) ||
            !(xi > JET_REAL_C(-1.0) && xi < (jet_real_t)JET_SCHED_MAX_TICK + JET_REAL_C(1.0))) {
            tick[i] = -1;
            return JET_RESOLVE_E_QUANTIZE;
        }
        /* nearest: the floor, then up when the exact fraction is >= 0.5 (never floor(x + 0.5)).
         * The floor is the cast, one less below zero: no libm, so the runtime links without -lm. */
        k = (int64_t)xi;
        if ((jet_real_t)k > xi) {
            k -= 1;
        }
        tick[i] = k + ((xi - (jet_real_t)k) >= JET_REAL_C(0.5) ? 1 : 0);
    }
    if (model->two_sided != 0u) {
        for (i = 0u; i < s->n_transitions; ++i) {
            if (tr[i].opens == 0u) {
                continue;
            }
            for (j = 0u; j < s->n_transitions; ++j) {
                if (tr[j].opens == 0u && tr[j].edge == tr[i].edge && tick[j] > tick[i]) {
                    tick[i] = tick[j];
                }
            }
        }
    }
    *count = s->n_transitions;
    return JET_RESOLVE_OK;
}

jet_resolve_status_t JET_REAL_NAME(onboard_quantize)(const model_t *model, uint32_t structure,
                                                     const jet_real_t *x, void *work, jet_edge_t *edge,
                                                     uint32_t *count)
{
    const jet_onboard_transition_t *tr;
    work_view_t w;
    jet_resolve_status_t st;
    uint32_t i, n = 0u;
    if (model == NULL || x == NULL || work == NULL || edge == NULL || count == NULL) {
        return JET_RESOLVE_E_NULL;
    }
    *count = 0u;
    w = jet_onboard_work_view(model, work);
    st = JET_REAL_NAME(onboard_ticks)(model, structure, x, w.tick, &n);
    if (st != JET_RESOLVE_OK) {
        return st;
    }
    tr = &model->transition[model->structure[structure].first_transition];
    for (i = 0u; i < n; ++i) {
        w.tr[i].tick = w.tick[i];
        w.tr[i].side = tr[i].side;
        w.tr[i].opens = tr[i].opens;
    }
    return jet_resolve_build_edges(w.tr, n, model->valves.positive_mask, model->valves.negative_mask,
                                   model->valves.min_on_ticks, model->valves.min_off_ticks, edge, n + 1u, count);
}

/* E_TABLE (the table status kept in out, no image) unless ts is OK. */
static jet_resolve_status_t jet_onboard_table_failure(jet_table_status_t ts, size_t *image_len, result_t *out)
{
    if (ts == JET_TABLE_OK) {
        return JET_RESOLVE_OK;
    }
    out->table_status = ts;
    *image_len = 0u;
    return JET_RESOLVE_E_TABLE;
}

/* Solve, quantize and encode (format v1); nothing validated yet. */
static jet_resolve_status_t jet_onboard_build_image(const model_t *m, const jet_real_t *freq_scale,
                                                    jet_real_t disp_scale, const jet_table_info_t *info, void *work,
                                                    uint8_t *image, size_t cap, size_t *image_len, result_t *out)
{
    work_view_t w;
    jet_resolve_status_t st;
    jet_table_info_t inf;
    jet_edges_t view;
    uint32_t count = 0u;

    if (m == NULL || info == NULL || work == NULL || image == NULL || image_len == NULL || out == NULL) {
        return JET_RESOLVE_E_NULL;
    }
    *image_len = 0u;
    st = JET_REAL_NAME(onboard_solve)(m, freq_scale, disp_scale, work, out);
    if (st != JET_RESOLVE_OK) {
        return st;
    }
    w = jet_onboard_work_view(m, work);
    st = JET_REAL_NAME(onboard_quantize)(m, out->structure, out->x, work, w.edge, &count);
    if (st != JET_RESOLVE_OK) {
        return st;
    }
    inf = *info;
    inf.tick_rate_hz = m->valves.tick_rate_hz;
    inf.duration_ticks = w.edge[count - 1u].tick;
    view.edge = w.edge;
    view.count = count;
    return jet_onboard_table_failure(jet_table_encode(&inf, view, image, cap, image_len), image_len, out);
}

jet_resolve_status_t JET_REAL_NAME(onboard_image)(const model_t *model, const jet_real_t *freq_scale,
                                                  jet_real_t disp_scale, const jet_table_info_t *info,
                                                  const jet_table_limits_t *limits, uint32_t version_floor,
                                                  void *work, uint8_t *image, size_t cap, size_t *image_len,
                                                  result_t *out)
{
    jet_resolve_status_t st;
    if (limits == NULL) {
        return JET_RESOLVE_E_NULL;
    }
    st = jet_onboard_build_image(model, freq_scale, disp_scale, info, work, image, cap, image_len, out);
    if (st != JET_RESOLVE_OK) {
        return st;
    }
    return jet_onboard_table_failure(jet_table_validate(image, *image_len, limits, version_floor), image_len, out);
}

jet_resolve_status_t JET_REAL_NAME(onboard_stage)(const model_t *model, jet_table_store_t *store,
                                                  const jet_real_t *freq_scale, jet_real_t disp_scale,
                                                  const jet_table_info_t *info, void *work, uint8_t *image,
                                                  size_t cap, size_t *image_len, result_t *out)
{
    jet_resolve_status_t st;
    if (store == NULL) {
        return JET_RESOLVE_E_NULL;
    }
    st = jet_onboard_build_image(model, freq_scale, disp_scale, info, work, image, cap, image_len, out);
    if (st == JET_RESOLVE_OK && store->limits.require_authentication != 0u) {
        /* a store that accepts only authenticated tables: sign with the on-board key */
        const jet_auth_t *auth = &store->hooks.auth;
        st = jet_onboard_table_failure(jet_table_sign(auth, auth->sign_key_id, image, *image_len, cap, image_len),
                                       image_len, out);
    }
    if (st != JET_RESOLVE_OK) {
        return st;
    }
    /* staging applies every rule, with the store's limits, floor and key */
    return jet_onboard_table_failure(jet_table_stage(store, image, *image_len), image_len, out);
}

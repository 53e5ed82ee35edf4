/*
 * test_onboard.c - the re-solver's driver (jet_onboard.h) on a model made
 * here by hand, whose answers are known in closed form. Compiled once in
 * double and once with JET_REAL_FLOAT=1 (host_tests/CMakeLists.txt).
 *
 * The model: one flexible mode, p = (omega, target) = (freq scale, disp
 * scale) x 1, two cells per axis over freq 0.8 .. 1.2, disp 1 .. 2.
 *   structure 0: z^2 = omega * target, held while 0 < z < 1.3; t_f = z;
 *   structure 1: z = 1.5 * target, held while z > 0; t_f = z (longer
 *                than structure 0 wherever both hold).
 *
 *   1. the answer is the root of structure 0 (sqrt, formed here), and
 *      where that root leaves its structure, structure 1's (1.5 * target);
 *      where both hold the least t_f wins, whichever start comes first;
 *      a cell whose every start fails reports its first start's status;
 *   2. the upper bounds of the envelope belong to the last cells;
 *   3. inputs outside the envelope, not finite or NULL get their status
 *      before any solve;
 *   4. ticks by the nearest rule on times exact in both precisions (64 Hz,
 *      closing shift 1/16 s): a fraction of one half rounds up; an opening
 *      of a two-sided schedule waits for the closing of its edge; a time
 *      out of the scheduler's range and a bad structure index are refused;
 *   5. the edges the valve rules accept, from the quantizer;
 *   6. the driver writes only the workspace's arrays the model's layout
 *      names (guards between them stay);
 *   7. a k-d tree under cell 0 (split at freq 0.9, its upper half at disp
 *      1.25): each point gets its leaf's starts, a midpoint goes to the
 *      upper half; a malformed tree (an index out of range, a split on no
 *      axis, deeper than max_depth, a cycle) gives E_SIZE, never a read
 *      past its arrays.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include "unity.h"
#include "jet_onboard.h"
#include "jet_real.h"

#if defined(JET_REAL_FLOAT) && JET_REAL_FLOAT
#define TOL 1e-5
#define NEWTON_TOL JET_REAL_C(1e-6)
#else
#define TOL 1e-12
#define NEWTON_TOL JET_REAL_C(1e-13)
#endif

#define onboard_solve JET_REAL_NAME(onboard_solve)
#define onboard_ticks JET_REAL_NAME(onboard_ticks)
#define onboard_quantize JET_REAL_NAME(onboard_quantize)
#define onboard_image JET_REAL_NAME(onboard_image)
typedef JET_REAL_NAME(onboard_model_t) model_t;
typedef JET_REAL_NAME(onboard_structure_t) structure_t;
typedef JET_REAL_NAME(onboard_result_t) result_t;

#define N_Z 1u
#define N_P 2u
#define N_CHECK 2u
#define N_TRANSITIONS 4u
#define GUARD JET_REAL_C(12345.0)
#define LIMIT JET_REAL_C(1.3)

/* The workspace, with a guard after every array. */
typedef struct {
    jet_real_t z[N_Z];
    jet_real_t g0;
    jet_real_t root[N_Z];
    jet_real_t g1;
    jet_real_t newton[JET_NEWTON_WORK_REALS(N_Z)];
    jet_real_t g2;
    jet_real_t p[N_P];
    jet_real_t g3;
    jet_real_t p_target[N_P];
    jet_real_t g4;
    jet_real_t h[N_CHECK];
    jet_real_t g5;
    jet_real_t frac[N_P];
    jet_real_t g9;
    uint32_t pivot[JET_NEWTON_WORK_INDICES(N_Z)];
    uint32_t g6;
    int64_t tick[N_TRANSITIONS];
    int64_t g7;
    jet_resolve_transition_t tr[N_TRANSITIONS];
    jet_edge_t edge[N_TRANSITIONS + 1u];
    uint32_t g8;
} work_t;

static work_t work;

/* CasADi's calling convention: (arg, res, iw, w, mem). */
static int square_residual(const jet_real_t **arg, jet_real_t **res, int32_t *iw, jet_real_t *w, int mem)
{
    (void)iw;
    (void)w;
    (void)mem;
    res[0][0] = arg[0][0] * arg[0][0] - arg[1][0] * arg[1][1];
    return 0;
}

static int square_residual_jacobian(const jet_real_t **arg, jet_real_t **res, int32_t *iw, jet_real_t *w, int mem)
{
    (void)square_residual(arg, res, iw, w, mem);
    res[1][0] = arg[0][0] + arg[0][0];
    return 0;
}

static int square_check(const jet_real_t **arg, jet_real_t **res, int32_t *iw, jet_real_t *w, int mem)
{
    (void)iw;
    (void)w;
    (void)mem;
    res[0][0] = arg[0][0];
    res[0][1] = LIMIT - arg[0][0];
    return 0;
}

static int linear_residual(const jet_real_t **arg, jet_real_t **res, int32_t *iw, jet_real_t *w, int mem)
{
    (void)iw;
    (void)w;
    (void)mem;
    res[0][0] = arg[0][0] - JET_REAL_C(1.5) * arg[1][1];
    return 0;
}

static int linear_residual_jacobian(const jet_real_t **arg, jet_real_t **res, int32_t *iw, jet_real_t *w, int mem)
{
    (void)linear_residual(arg, res, iw, w, mem);
    res[1][0] = JET_REAL_C(1.0);
    return 0;
}

static int linear_check(const jet_real_t **arg, jet_real_t **res, int32_t *iw, jet_real_t *w, int mem)
{
    (void)iw;
    (void)w;
    (void)mem;
    res[0][0] = arg[0][0];
    return 0;
}

static const structure_t structures[2] = {
    {square_residual, square_residual_jacobian, square_check, 1u, 1u, 2u, 2u, 0u},
    {linear_residual, linear_residual_jacobian, linear_check, 1u, 1u, 1u, 4u, 2u},
};

/* 0: open the positive jets at 0 (edge 0), close them at x0 (edge 1). 1: the same, then the negative
 * jets from x0 (edge 1) to 2 x0 (edge 2). */
static const jet_onboard_transition_t transitions[6] = {
    {-1, 0, 0, 0, 0u, 0u, 1u, 0u}, {0, 1, 0, 0, 0u, 0u, 0u, 1u},
    {-1, 0, 0, 0, 0u, 0u, 1u, 0u}, {0, 1, 0, 0, 0u, 0u, 0u, 1u},
    {0, 1, 0, 0, 0u, 1u, 1u, 1u}, {0, 2, 0, 0, 0u, 1u, 0u, 2u},
};

/* Rows p0, p1, z, dz/dp0, dz/dp1: structure 0 at (1, 1), z = 1; structure 1 at (1, 1), z = 1.5. */
#define START_0 JET_REAL_C(1.0), JET_REAL_C(1.0), JET_REAL_C(1.0), JET_REAL_C(0.5), JET_REAL_C(0.5)
#define START_1 JET_REAL_C(1.0), JET_REAL_C(1.0), JET_REAL_C(1.5), JET_REAL_C(0.0), JET_REAL_C(1.5)
static const jet_real_t starts[7 * 5] = {START_0, START_0, START_1, START_0, START_1, START_0, START_1};
/* cell 0 (freq low, disp low): structure 0; cell 1: structure 0 alone; cell 2: structure 1 first; cell 3: both. */
static const uint8_t start_structure[7] = {0u, 0u, 1u, 0u, 0u, 1u, 0u};
static const uint16_t cell_first[5] = {0u, 1u, 2u, 4u, 6u};
static const jet_real_t omega_nominal[1] = {JET_REAL_C(1.0)};
static const uint8_t mode_of[1] = {0u};
static const jet_real_t freq_lo[1] = {JET_REAL_C(0.8)};
static const jet_real_t freq_hi[1] = {JET_REAL_C(1.2)};

static const model_t model = {
    1u, N_P, N_Z, 2u, 2u, 8u, 1u, 0u, 0u, 4u, /* ..., substeps, max_depth, n_nodes, n_leaves */
    structures, transitions, starts, start_structure, cell_first, NULL, omega_nominal, mode_of, freq_lo, freq_hi,
    JET_REAL_C(1.0), JET_REAL_C(1.0), JET_REAL_C(2.0), /* target, disp_lo, disp_hi */
    NEWTON_TOL,                                        /* tolerance */
    JET_REAL_C(1e-12),                                 /* snap_rtol */
    JET_REAL_C(64.0), JET_REAL_C(0.0625), 1u,          /* tick rate, closing shift, two-sided */
    {64u, 0x1u, 0x2u, 1u, 1u},
    {offsetof(work_t, z), offsetof(work_t, root), offsetof(work_t, newton), offsetof(work_t, p),
     offsetof(work_t, p_target), offsetof(work_t, h), offsetof(work_t, frac), offsetof(work_t, pivot),
     offsetof(work_t, tick), offsetof(work_t, tr), offsetof(work_t, edge)},
};

/*
 * The same cells, cell 0 (freq 0.8 .. 1, disp 1 .. 1.5) split at freq 0.9
 * (node 4 below, leaf 0: structure 0), its upper half at disp 1.25 (node 6
 * below, leaf 4: structure 0; node 7 above, leaf 5: structure 1 alone).
 * Cells 1 .. 3 are leaves 1 .. 3 with one start each.
 */
static const jet_real_t tree_starts[6 * 5] = {START_0, START_0, START_1, START_1, START_0, START_1};
static const uint8_t tree_start_structure[6] = {0u, 0u, 1u, 1u, 0u, 1u};
static const uint16_t tree_leaf_first[7] = {0u, 1u, 2u, 3u, 4u, 5u, 6u};
static const jet_onboard_node_t tree[8] = {
    {4u, 1u}, {1u, 0u}, {2u, 0u}, {3u, 0u}, /* the cells; cell 0 split on axis 0 (freq) */
    {0u, 0u}, {6u, 2u},                     /* freq below 0.9: leaf 0; above, split on axis 1 (disp) */
    {4u, 0u}, {5u, 0u},                     /* disp below 1.25: leaf 4; above: leaf 5 */
};

static model_t tree_model(void)
{
    model_t m = model;
    m.max_depth = 2u;
    m.n_nodes = 8u;
    m.n_leaves = 6u;
    m.start = tree_starts;
    m.start_structure = tree_start_structure;
    m.cell_first = tree_leaf_first;
    m.node = tree;
    return m;
}

void setUp(void)
{
    memset(&work, 0, sizeof(work));
    work.g0 = work.g1 = work.g2 = work.g3 = work.g4 = work.g5 = work.g9 = GUARD;
    work.g6 = 0xA5A5A5A5u;
    work.g7 = -12345;
    work.g8 = 0x5A5A5A5Au;
}

void tearDown(void)
{
    TEST_ASSERT_TRUE(work.g0 == GUARD && work.g1 == GUARD && work.g2 == GUARD && work.g3 == GUARD &&
                     work.g4 == GUARD && work.g5 == GUARD && work.g9 == GUARD);
    TEST_ASSERT_EQUAL_HEX32(0xA5A5A5A5u, work.g6);
    TEST_ASSERT_TRUE(work.g7 == -12345);
    TEST_ASSERT_EQUAL_HEX32(0x5A5A5A5Au, work.g8);
}

static jet_resolve_status_t solve_at(jet_real_t freq, jet_real_t disp, result_t *out)
{
    return onboard_solve(&model, &freq, disp, &work, out);
}

static void test_least_time_root_of_the_cell(void)
{
    result_t out;
    /* cell 0: structure 0 alone, z = sqrt(0.9 * 1.2) */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, solve_at(JET_REAL_C(0.9), JET_REAL_C(1.2), &out));
    TEST_ASSERT_EQUAL_UINT32(0u, out.cell);
    TEST_ASSERT_EQUAL_UINT32(0u, out.structure);
    TEST_ASSERT_EQUAL_UINT32(1u, out.n_x);
    TEST_ASSERT_EQUAL_UINT32(1u, out.solves);
    TEST_ASSERT_TRUE(out.x == work.root);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, sqrt(0.9 * 1.2), (double)out.x[0]);
    TEST_ASSERT_TRUE(out.iterations >= 1u && out.iterations <= 8u && out.iterations_total == out.iterations);
    TEST_ASSERT_TRUE(out.residual >= JET_REAL_C(0.0) && out.residual <= NEWTON_TOL);

    /* cell 2: structure 1's start first, but structure 0's root sqrt(1.1 * 1.2) is sooner */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, solve_at(JET_REAL_C(1.1), JET_REAL_C(1.2), &out));
    TEST_ASSERT_EQUAL_UINT32(2u, out.cell);
    TEST_ASSERT_EQUAL_UINT32(2u, out.solves);
    TEST_ASSERT_EQUAL_UINT32(0u, out.structure);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, sqrt(1.1 * 1.2), (double)out.x[0]);
    TEST_ASSERT_TRUE(out.iterations_total >= out.iterations);

    /* cell 3: structure 0's root sqrt(1.1 * 1.8) > 1.3 leaves it; structure 1 answers 1.5 * 1.8 */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, solve_at(JET_REAL_C(1.1), JET_REAL_C(1.8), &out));
    TEST_ASSERT_EQUAL_UINT32(3u, out.cell);
    TEST_ASSERT_EQUAL_UINT32(1u, out.structure);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, 1.5 * 1.8, (double)out.x[0]);

    /* cell 1: its one start's root sqrt(0.9 * 1.9) leaves structure 0: that start's status */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_ORDERING, solve_at(JET_REAL_C(0.9), JET_REAL_C(1.9), &out));
    TEST_ASSERT_EQUAL_UINT32(1u, out.cell);
    TEST_ASSERT_EQUAL_UINT32(0u, out.n_x);
    TEST_ASSERT_EQUAL_UINT32(1u, out.solves);
}

static void test_upper_bounds_belong_to_the_last_cells(void)
{
    result_t out;
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, solve_at(JET_REAL_C(1.2), JET_REAL_C(2.0), &out));
    TEST_ASSERT_EQUAL_UINT32(3u, out.cell);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, 3.0, (double)out.x[0]);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, solve_at(JET_REAL_C(0.8), JET_REAL_C(1.0), &out));
    TEST_ASSERT_EQUAL_UINT32(0u, out.cell);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, sqrt(0.8), (double)out.x[0]);
}

static void test_bad_inputs_refused_before_any_solve(void)
{
    result_t out;
    const jet_real_t freq = JET_REAL_C(1.0);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_ENVELOPE, solve_at(JET_REAL_C(1.21), JET_REAL_C(1.5), &out));
    TEST_ASSERT_EQUAL_UINT32(0u, out.solves);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_ENVELOPE, solve_at(JET_REAL_C(1.0), JET_REAL_C(0.99), &out));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NOT_FINITE, solve_at((jet_real_t)NAN, JET_REAL_C(1.5), &out));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NOT_FINITE, solve_at(JET_REAL_C(1.0), (jet_real_t)INFINITY, &out));
    TEST_ASSERT_EQUAL_UINT32(0u, out.solves);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NULL, onboard_solve(NULL, &freq, JET_REAL_C(1.5), &work, &out));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NULL, onboard_solve(&model, NULL, JET_REAL_C(1.5), &work, &out));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NULL, onboard_solve(&model, &freq, JET_REAL_C(1.5), NULL, &out));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NULL, onboard_solve(&model, &freq, JET_REAL_C(1.5), &work, NULL));
}

static void test_a_cell_without_starts_is_no_answer(void)
{
    /* cell 1 emptied: its points get E_SIZE and a zeroed root, never OK with no unknowns */
    static const uint16_t empty_cell_1[5] = {0u, 1u, 1u, 4u, 6u};
    const jet_real_t freq = JET_REAL_C(0.9);
    model_t bad = model;
    result_t out;
    bad.cell_first = empty_cell_1;
    work.root[0] = JET_REAL_C(7.0);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_SIZE, onboard_solve(&bad, &freq, JET_REAL_C(1.9), &work, &out));
    TEST_ASSERT_EQUAL_UINT32(0u, out.n_x);
    TEST_ASSERT_EQUAL_UINT32(0u, out.solves);
    TEST_ASSERT_TRUE(work.root[0] == JET_REAL_C(0.0));
    /* the other cells are as before */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, onboard_solve(&bad, &freq, JET_REAL_C(1.2), &work, &out));
}

static jet_resolve_status_t tree_solve_at(const model_t *m, jet_real_t freq, jet_real_t disp, result_t *out)
{
    return onboard_solve(m, &freq, disp, &work, out);
}

static void test_descent_to_the_leaf(void)
{
    const model_t m = tree_model();
    result_t out;
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(0.85), JET_REAL_C(1.2), &out));
    TEST_ASSERT_EQUAL_UINT32(0u, out.cell);
    TEST_ASSERT_EQUAL_UINT32(0u, out.structure);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, sqrt(0.85 * 1.2), (double)out.x[0]);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(0.95), JET_REAL_C(1.2), &out));
    TEST_ASSERT_EQUAL_UINT32(4u, out.cell);
    TEST_ASSERT_EQUAL_UINT32(0u, out.structure);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, sqrt(0.95 * 1.2), (double)out.x[0]);
    /* leaf 5 holds structure 1 alone: its root, though structure 0's would be sooner */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(0.95), JET_REAL_C(1.4), &out));
    TEST_ASSERT_EQUAL_UINT32(5u, out.cell);
    TEST_ASSERT_EQUAL_UINT32(1u, out.structure);
    TEST_ASSERT_EQUAL_UINT32(1u, out.solves);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, 1.5 * 1.4, (double)out.x[0]);
    /* disp 1.25 is the split's midpoint exactly (a quarter of the way up a cell 0.5 wide): the upper half */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(0.95), JET_REAL_C(1.25), &out));
    TEST_ASSERT_EQUAL_UINT32(5u, out.cell);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(0.95), JET_REAL_C(1.2495), &out));
    TEST_ASSERT_EQUAL_UINT32(4u, out.cell);
    /* the unsplit cells are their leaves; the envelope's upper corner is the last */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(1.1), JET_REAL_C(1.2), &out));
    TEST_ASSERT_EQUAL_UINT32(2u, out.cell);
    TEST_ASSERT_EQUAL_UINT32(1u, out.structure);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(1.2), JET_REAL_C(2.0), &out));
    TEST_ASSERT_EQUAL_UINT32(3u, out.cell);
    TEST_ASSERT_DOUBLE_WITHIN(TOL, 3.0, (double)out.x[0]);
}

/* Each malformed tree refuses the points that reach its fault (E_SIZE, zeroed root, nothing solved). */
static void assert_refused(const model_t *m, jet_real_t freq, jet_real_t disp)
{
    result_t out;
    work.root[0] = JET_REAL_C(7.0);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_SIZE, tree_solve_at(m, freq, disp, &out));
    TEST_ASSERT_EQUAL_UINT32(0u, out.solves);
    TEST_ASSERT_EQUAL_UINT32(0u, out.n_x);
    TEST_ASSERT_TRUE(work.root[0] == JET_REAL_C(0.0));
}

static void test_a_malformed_tree_is_no_answer(void)
{
    jet_onboard_node_t bad[8];
    model_t m = tree_model();
    result_t out;
    m.node = bad;

    memcpy(bad, tree, sizeof(bad));
    bad[5].child = 7u; /* its upper child would be node 8, past the 8 nodes */
    assert_refused(&m, JET_REAL_C(0.95), JET_REAL_C(1.2));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(0.85), JET_REAL_C(1.2), &out));

    memcpy(bad, tree, sizeof(bad));
    bad[7].child = 6u; /* leaf 6 of 6 leaves */
    assert_refused(&m, JET_REAL_C(0.95), JET_REAL_C(1.4));

    memcpy(bad, tree, sizeof(bad));
    bad[5].split = 3u; /* axis 2: the model has two */
    assert_refused(&m, JET_REAL_C(0.95), JET_REAL_C(1.2));

    memcpy(bad, tree, sizeof(bad));
    bad[5].child = 4u; /* a cycle: node 5's upper child is itself, ended by max_depth */
    assert_refused(&m, JET_REAL_C(0.95), JET_REAL_C(1.4));

    memcpy(bad, tree, sizeof(bad));
    m.max_depth = 1u; /* leaves 4 and 5 lie deeper */
    assert_refused(&m, JET_REAL_C(0.95), JET_REAL_C(1.2));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, tree_solve_at(&m, JET_REAL_C(0.85), JET_REAL_C(1.2), &out));
    m.max_depth = JET_ONBOARD_MAX_DEPTH + 1u;
    assert_refused(&m, JET_REAL_C(0.85), JET_REAL_C(1.2));

    m = tree_model();
    m.n_nodes = 3u; /* fewer nodes than cells */
    assert_refused(&m, JET_REAL_C(1.1), JET_REAL_C(1.8));
    m = tree_model();
    m.node = NULL;
    assert_refused(&m, JET_REAL_C(0.85), JET_REAL_C(1.2));
    m = model;
    m.n_leaves = 3u; /* no tree, cell_first too short for cell 3 */
    assert_refused(&m, JET_REAL_C(1.1), JET_REAL_C(1.8));
}

static void test_nearest_ticks(void)
{
    int64_t tick[N_TRANSITIONS];
    uint32_t count = 99u;
    model_t one_sided = model;
    /* x0 = 1 + 1/8 + 1/128: opening at 72.5 ticks -> 73, closing at (x0 + 1/16) 64 = 76.5 -> 77 */
    const jet_real_t x = JET_REAL_C(1.1328125);
    const jet_real_t far = JET_REAL_C(2e7); /* 1.28e9 ticks: past JET_SCHED_MAX_TICK */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, onboard_ticks(&model, 0u, &x, tick, &count));
    TEST_ASSERT_EQUAL_UINT32(2u, count);
    TEST_ASSERT_TRUE(tick[0] == 0 && tick[1] == 77);
    /* structure 1: the negative jets' opening (73) waits for the positive jets' closing (77) */
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, onboard_ticks(&model, 1u, &x, tick, &count));
    TEST_ASSERT_EQUAL_UINT32(4u, count);
    /* the closing at 2 x0: (2.265625 + 0.0625) 64 = 149 */
    TEST_ASSERT_TRUE(tick[0] == 0 && tick[1] == 77 && tick[2] == 77 && tick[3] == 149);
    one_sided.two_sided = 0u;
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, onboard_ticks(&one_sided, 1u, &x, tick, &count));
    TEST_ASSERT_TRUE(tick[2] == 73);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_QUANTIZE, onboard_ticks(&model, 0u, &far, tick, &count));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_SIZE, onboard_ticks(&model, 2u, &x, tick, &count));
    TEST_ASSERT_EQUAL_UINT32(0u, count);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NULL, onboard_ticks(&model, 0u, NULL, tick, &count));
}

static void test_quantized_edges(void)
{
    jet_edge_t edge[N_TRANSITIONS + 1u];
    uint32_t count = 0u;
    const jet_real_t x = JET_REAL_C(1.1328125);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_OK, onboard_quantize(&model, 1u, &x, &work, edge, &count));
    TEST_ASSERT_EQUAL_UINT32(3u, count);
    TEST_ASSERT_TRUE(edge[0].tick == 0u && edge[0].mask == 0x1u);
    TEST_ASSERT_TRUE(edge[1].tick == 77u && edge[1].mask == 0x2u);
    TEST_ASSERT_TRUE(edge[2].tick == 149u && edge[2].mask == 0u);
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NULL, onboard_quantize(&model, 1u, &x, NULL, edge, &count));
}

static void test_image_needs_its_arguments(void)
{
    result_t out;
    uint8_t image[8];
    size_t len = 1u;
    const jet_real_t freq = JET_REAL_C(1.0);
    jet_table_info_t info;
    memset(&info, 0, sizeof(info));
    TEST_ASSERT_EQUAL_INT(JET_RESOLVE_E_NULL, onboard_image(&model, &freq, JET_REAL_C(1.5), &info, NULL, 0u, &work,
                                                            image, sizeof(image), &len, &out));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_least_time_root_of_the_cell);
    RUN_TEST(test_upper_bounds_belong_to_the_last_cells);
    RUN_TEST(test_bad_inputs_refused_before_any_solve);
    RUN_TEST(test_a_cell_without_starts_is_no_answer);
    RUN_TEST(test_descent_to_the_leaf);
    RUN_TEST(test_a_malformed_tree_is_no_answer);
    RUN_TEST(test_nearest_ticks);
    RUN_TEST(test_quantized_edges);
    RUN_TEST(test_image_needs_its_arguments);
    return UNITY_END();
}

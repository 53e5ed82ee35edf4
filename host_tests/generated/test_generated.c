/*
 * test_generated.c - a generated table, run through the scheduler, against
 * what the generator predicted in its manifest (expected.h).
 *
 * Compiled once per example spec, each time with that spec's generated
 * sources and expected.h on the include path (host_tests/generated/CMakeLists.txt).
 *
 *   1. the generated table holds the manifest's edges;
 *   2. ticked every tick, the scheduler's output changes exactly at the
 *      manifest's edges, to the manifest's masks;
 *   3. driven by timer compares instead (starting just before the 32-bit
 *      counter wraps), it produces the same waveform;
 *   4. a closed-form simulation of the plant, driven tick by tick by the
 *      scheduler's output through the valve delays, ends in the manifest's
 *      predicted final modal state and residual vibration.
 */
#include <math.h>
#include <stdint.h>
#include "unity.h"
#include "jet_scheduler.h"
#include "expected.h"

/* Relative tolerance of the simulation check against the manifest's prediction. */
#define REL_TOL 1e-9
/* Room for every edge a waveform can have, plus one to catch extra ones. */
#define MAX_CHANGES (EXP_EDGE_COUNT + 1u)
/* Valve transitions commanded but not yet physical: at most one per side
 * and direction is ever pending, because commands of a side alternate and
 * are at least one tick apart while a delay may exceed a tick. */
#define MAX_PENDING 8u
/* Ticks the scheduler may run past its last edge while closings settle. */
#define SETTLE_TICKS 1000000u

typedef struct {
    uint32_t count;
    jet_edge_t change[MAX_CHANGES];
} waveform_t;

void setUp(void) {}
void tearDown(void) {}

static void record(waveform_t *w, uint32_t tick, uint32_t mask)
{
    if (w->count > 0u && w->change[w->count - 1u].mask == mask) {
        return;
    }
    TEST_ASSERT_TRUE_MESSAGE(w->count < MAX_CHANGES, "more mask changes than the manifest has edges");
    w->change[w->count].tick = tick;
    w->change[w->count].mask = mask;
    w->count++;
}

/* The rules every commanded mask obeys, checked on every tick. */
static void check_mask(uint32_t mask)
{
    const uint32_t pos = mask & EXP_POSITIVE_MASK;
    const uint32_t neg = mask & EXP_NEGATIVE_MASK;

    TEST_ASSERT_EQUAL_HEX32(0u, mask & ~(EXP_POSITIVE_MASK | EXP_NEGATIVE_MASK));
    /* The jets of one side realise one level together: all or none. */
    TEST_ASSERT_TRUE(pos == 0u || pos == EXP_POSITIVE_MASK);
    TEST_ASSERT_TRUE(neg == 0u || neg == EXP_NEGATIVE_MASK);
    if (EXP_OPPOSITE) {
        TEST_ASSERT_FALSE_MESSAGE(pos != 0u && neg != 0u, "opposite jets open in the same tick");
    }
}

static void periodic_waveform(uint32_t start, waveform_t *w)
{
    jet_scheduler_t s;
    uint32_t k;

    w->count = 0u;
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&s));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load(&s, EXP_TABLE));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&s, start));
    for (k = 0u; k <= EXP_DURATION_TICKS; ++k) {
        const uint32_t mask = jet_scheduler_tick(&s, start + k);
        check_mask(mask);
        record(w, k, mask);
        TEST_ASSERT_EQUAL_INT(k < EXP_DURATION_TICKS ? JET_SCHED_RUNNING : JET_SCHED_DONE,
                              jet_scheduler_state(&s));
    }
    TEST_ASSERT_EQUAL_UINT32(0u, jet_scheduler_missed(&s));
}

static void timer_compare_waveform(uint32_t start, waveform_t *w)
{
    jet_scheduler_t s;
    uint32_t at = 0u;
    uint32_t n;

    w->count = 0u;
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&s));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load(&s, EXP_TABLE));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&s, start));
    /* Each compare fires one edge; bounded by the edge count. */
    for (n = 0u; n < EXP_EDGE_COUNT && jet_scheduler_state(&s) == JET_SCHED_RUNNING; ++n) {
        uint32_t mask;
        TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_next_edge(&s, &at));
        mask = jet_scheduler_tick(&s, at);
        check_mask(mask);
        record(w, at - start, mask);
    }
    TEST_ASSERT_EQUAL_INT(JET_SCHED_DONE, jet_scheduler_state(&s));
    TEST_ASSERT_EQUAL_UINT32(0u, jet_scheduler_missed(&s));
}

static void assert_same_waveform(const waveform_t *a, const waveform_t *b)
{
    uint32_t i;

    TEST_ASSERT_EQUAL_UINT32(a->count, b->count);
    for (i = 0u; i < a->count; ++i) {
        TEST_ASSERT_EQUAL_UINT32(a->change[i].tick, b->change[i].tick);
        TEST_ASSERT_EQUAL_HEX32(a->change[i].mask, b->change[i].mask);
    }
}

static void test_table_holds_the_manifest_edges(void)
{
    uint32_t i;

    TEST_ASSERT_EQUAL_UINT32(EXP_EDGE_COUNT, EXP_TABLE_COUNT);
    TEST_ASSERT_EQUAL_UINT32(EXP_EDGE_COUNT, EXP_TABLE.count);
    TEST_ASSERT_EQUAL_UINT32(EXP_TICK_RATE_HZ, EXP_CONFIG_TICK_RATE_HZ);
    TEST_ASSERT_EQUAL_HEX32(EXP_POSITIVE_MASK, EXP_CONFIG_POSITIVE_MASK);
    TEST_ASSERT_EQUAL_HEX32(EXP_NEGATIVE_MASK, EXP_CONFIG_NEGATIVE_MASK);
    for (i = 0u; i < EXP_EDGE_COUNT; ++i) {
        TEST_ASSERT_EQUAL_UINT32(exp_edges[i].tick, EXP_TABLE.edge[i].tick);
        TEST_ASSERT_EQUAL_HEX32(exp_edges[i].mask, EXP_TABLE.edge[i].mask);
    }
}

static void test_periodic_ticks_reproduce_the_manifest_edges(void)
{
    waveform_t w;
    uint32_t i;

    periodic_waveform(0u, &w);
    TEST_ASSERT_EQUAL_UINT32(EXP_EDGE_COUNT, w.count);
    for (i = 0u; i < EXP_EDGE_COUNT; ++i) {
        TEST_ASSERT_EQUAL_UINT32(exp_edges[i].tick, w.change[i].tick);
        TEST_ASSERT_EQUAL_HEX32(exp_edges[i].mask, w.change[i].mask);
    }
}

static void test_timer_compare_gives_the_periodic_waveform(void)
{
    waveform_t periodic;
    waveform_t compare;
    /* Start so that the maneuver spans the 32-bit wrap. */
    const uint32_t start = 0xFFFFFFFFu - EXP_DURATION_TICKS / 2u;

    periodic_waveform(start, &periodic);
    timer_compare_waveform(start, &compare);
    assert_same_waveform(&periodic, &compare);
}

/* ------------------------------------------------------------------ plant */

typedef struct {
    double t;        /* physical time, s from the first thrust */
    double p, v;     /* rigid modal position and velocity */
    double y[EXP_N_FLEX > 0u ? EXP_N_FLEX : 1u];
    double yd[EXP_N_FLEX > 0u ? EXP_N_FLEX : 1u];
    int on[2];       /* physical state of [positive, negative] side */
    uint32_t pending;
    struct { double at; unsigned side; int on; } queue[MAX_PENDING];
} sim_t;

static void input(const sim_t *s, double u[EXP_N_INPUTS])
{
    uint32_t j;

    for (j = 0u; j < EXP_N_INPUTS; ++j) {
        u[j] = 0.0;
    }
    u[EXP_POSITIVE_INPUT] += s->on[0] ? 1.0 : 0.0;
    u[EXP_NEGATIVE_INPUT] -= s->on[1] ? 1.0 : 0.0;
}

/* Exact propagation over h with the present input. A mode y'' + 2 z w y' +
 * w^2 y = b with sigma = z w, wd = w sqrt(1 - z^2), e = exp(-sigma h),
 * C = cos(wd h), S = sin(wd h) / wd moves to
 *   y = e (y0 (C + sigma S) + v0 S) + (b / w^2) (1 - e (C + sigma S)),
 *   v = e (v0 (C - sigma S) - w^2 y0 S + b S). */
static void propagate(sim_t *s, double h)
{
    double u[EXP_N_INPUTS];
    double a = 0.0;
    uint32_t i, j;

    input(s, u);
    for (j = 0u; j < EXP_N_INPUTS; ++j) {
        a += exp_rigid_gain[j] * u[j];
    }
    for (i = 0u; i < EXP_N_FLEX; ++i) {
        const double w = exp_omega[i];
        const double sigma = exp_zeta[i] * w;
        const double wd = w * sqrt(1.0 - exp_zeta[i] * exp_zeta[i]);
        const double e = exp(-sigma * h);
        const double c = cos(wd * h);
        const double sn = sin(wd * h) / wd;
        const double half = sin(0.5 * wd * h);
        const double y0 = s->y[i];
        const double v0 = s->yd[i];
        /* 1 - e (C + sigma S) as (1 - e) + e (2 sin^2(wd h / 2) - sigma S):
         * no cancellation for small steps. */
        const double from_rest = -expm1(-sigma * h) + e * (2.0 * half * half - sigma * sn);
        double b = 0.0;
        for (j = 0u; j < EXP_N_INPUTS; ++j) {
            b += exp_flex_gain[i][j] * u[j];
        }
        s->y[i] = e * (y0 * (c + sigma * sn) + v0 * sn) + (b / (w * w)) * from_rest;
        s->yd[i] = e * (v0 * (c - sigma * sn) - w * w * y0 * sn + b * sn);
    }
    s->p += h * (s->v + 0.5 * a * h);
    s->v += a * h;
    s->t += h;
}

/* Physical time of tick k: tick 0 is the first command, open_delay before
 * the first thrust. */
static double tick_time(uint32_t k)
{
    return (double)k / (double)EXP_TICK_RATE_HZ - EXP_OPEN_DELAY;
}

/* Same formula and operation order as quantize.physical_time(). */
static double physical_time(uint32_t k, int opens)
{
    return tick_time(k) + (opens ? EXP_OPEN_DELAY : EXP_CLOSE_DELAY);
}

/* Apply, in time order, every pending transition at or before `until`,
 * then propagate to `until`. Returns 0 once nothing is open or pending
 * after the scheduler is done, with the state at that last transition. */
static int advance(sim_t *s, double until, int done)
{
    while (s->pending > 0u) {
        uint32_t i, first = 0u;
        for (i = 1u; i < s->pending; ++i) {
            if (s->queue[i].at < s->queue[first].at) {
                first = i;
            }
        }
        if (s->queue[first].at > until) {
            break;
        }
        propagate(s, s->queue[first].at - s->t);
        s->t = s->queue[first].at; /* exactly the transition time, as in Python */
        s->on[s->queue[first].side] = s->queue[first].on;
        s->queue[first] = s->queue[s->pending - 1u];
        s->pending--;
        if (done && s->pending == 0u && !s->on[0] && !s->on[1]) {
            return 0;
        }
    }
    propagate(s, until - s->t);
    s->t = until;
    return 1;
}

static void command(sim_t *s, unsigned side, int opens, uint32_t k)
{
    TEST_ASSERT_TRUE(s->pending < MAX_PENDING);
    s->queue[s->pending].at = physical_time(k, opens);
    s->queue[s->pending].side = side;
    s->queue[s->pending].on = opens;
    s->pending++;
}

static void simulate(sim_t *s)
{
    jet_scheduler_t sched;
    int commanded[2] = { 0, 0 };
    uint32_t k;
    int running = 1;

    *s = (sim_t){ 0.0, 0.0, 0.0, { 0.0 }, { 0.0 }, { 0, 0 }, 0u, { { 0.0, 0u, 0 } } };
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_init(&sched));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_load(&sched, EXP_TABLE));
    TEST_ASSERT_EQUAL_INT(JET_SCHED_OK, jet_scheduler_start(&sched, 0u));
    s->t = tick_time(0u);
    for (k = 0u; running && k <= EXP_DURATION_TICKS + SETTLE_TICKS; ++k) {
        const uint32_t mask = jet_scheduler_tick(&sched, k);
        const int now[2] = { (mask & EXP_POSITIVE_MASK) != 0u, (mask & EXP_NEGATIVE_MASK) != 0u };
        unsigned side;
        for (side = 0u; side < 2u; ++side) {
            if (now[side] != commanded[side]) {
                command(s, side, now[side], k);
                commanded[side] = now[side];
            }
        }
        running = advance(s, tick_time(k + 1u), jet_scheduler_state(&sched) == JET_SCHED_DONE);
    }
    TEST_ASSERT_FALSE_MESSAGE(running, "the valves never settled closed");
}

static double tol(double expected, double scale)
{
    return REL_TOL * fmax(fabs(expected), scale);
}

static void test_plant_simulation_matches_the_prediction(void)
{
    sim_t s;
    const double move = fabs(EXP_RIGID_TARGET);
    /* State components that are zero by design (velocities, flexible
     * displacements) are compared relative to their natural scale, not to
     * their own rounding noise: the move for positions, the move over t_f
     * for velocities. */
    const double floor_y = move;
    const double floor_v = move / EXP_SOLUTION_TF;
    uint32_t i;

    simulate(&s);
    /* The same doubles through the same operations as in Python: equal. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12 * fmax(1.0, EXP_T_END), EXP_T_END, s.t);
    TEST_ASSERT_DOUBLE_WITHIN(tol(EXP_RIGID_POSITION, floor_y), EXP_RIGID_POSITION, s.p);
    TEST_ASSERT_DOUBLE_WITHIN(tol(EXP_RIGID_VELOCITY, floor_v), EXP_RIGID_VELOCITY, s.v);
    for (i = 0u; i < EXP_N_FLEX; ++i) {
        const double w = exp_omega[i];
        /* Envelope of the free (decaying) vibration after t_f. */
        const double q = (s.yd[i] + exp_zeta[i] * w * s.y[i]) / (w * sqrt(1.0 - exp_zeta[i] * exp_zeta[i]));
        const double amplitude = sqrt(s.y[i] * s.y[i] + q * q);
        TEST_ASSERT_DOUBLE_WITHIN(tol(exp_y[i], floor_y), exp_y[i], s.y[i]);
        TEST_ASSERT_DOUBLE_WITHIN(tol(exp_y_dot[i], w * floor_y), exp_y_dot[i], s.yd[i]);
        /* The residual vibration itself: strictly relative. */
        TEST_ASSERT_DOUBLE_WITHIN(REL_TOL * exp_amplitude[i], exp_amplitude[i], amplitude);
    }
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_table_holds_the_manifest_edges);
    RUN_TEST(test_periodic_ticks_reproduce_the_manifest_edges);
    RUN_TEST(test_timer_compare_gives_the_periodic_waveform);
    RUN_TEST(test_plant_simulation_matches_the_prediction);
    return UNITY_END();
}

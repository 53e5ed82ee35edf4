"""Generate one example's re-solver in double and in float, and expected.h for test_resolve.c.

    python make_resolve.py SPEC OUT_DIR

writes OUT_DIR/double/ and OUT_DIR/float/ (what `jetshape generate` writes
for the spec with [onboard].precision set to each), and in each an
expected.h: a grid across the spec's envelope with the switch times from the
Python solver, reached by continuation from the nominal root along an
independent path (case 1: roots.newton_batch on the problem's square
equations, Eq. 35 or, for a damped plant, the paper's switch count with
every switch free; case 2: IPOPT from the previous
sub-step, then roots.polish_case2, each point checked as a KKT point with
roots.is_local_minimum), the on-board ticks and edges the nearest rule gives
for those times (resolve_codegen.onboard_edges, in the build's real type),
and points outside the envelope with the status they must get.
"""
from __future__ import annotations

import copy
import sys
import tomllib
from pathlib import Path

import numpy as np

from jetshape.emit import codegen
from jetshape.onboard import envelope, onboard, resolve_codegen, resolve_system, vcache
from jetshape.solver import roots
from jetshape.solver import solve as solve_mod
from jetshape.model import spec as spec_mod
from jetshape.model.problem import Structure

GRID = {1: (41, 11), 2: (21, 7)}  # (frequency scales, displacements) per case
SUBSTEPS = 4


def case1_expected(problem, spec, points):
    # Case1.functions is (residual, jacobian); a damped case 1's Structure starts with its (square) equations.
    residual, jacobian = problem.functions[:2]
    valid = roots.structure_valid if isinstance(problem, Structure) else roots.case1_valid
    x = np.repeat(np.asarray(problem_root(spec))[:, None], len(points), axis=1)
    p0 = problem.params()
    for j in range(1, SUBSTEPS + 1):
        # newton_batch takes one p for all columns; step each point by itself.
        for k, pt in enumerate(points):
            p = p0 + (resolve_system.params(problem, spec, *pt) - p0) * j / SUBSTEPS
            xk, norm = roots.newton_batch(residual, jacobian, x[:, k : k + 1], p, iterations=8)
            if not norm[0] <= roots.ROOT_TOL:
                raise SystemExit(f"python continuation failed at {pt}: residual {norm[0]:.2e}")
            x[:, k] = xk[:, 0]
    for k, pt in enumerate(points):
        if not valid(x[:, k]):
            raise SystemExit(f"switch times out of order at {pt}: the envelope is too wide")
    return x.T


def case2_expected(problem, spec, points):
    solver, bounds = roots.case2_nlp(problem)
    p0 = problem.params()
    x0 = np.asarray(problem_root(spec))
    out = []
    for pt in points:
        target = resolve_system.params(problem, spec, *pt)
        # IPOPT can wander to a slower local minimum along a path; keep the
        # least t_f over two sub-step counts (more if neither is a KKT point).
        best = None
        for substeps in (SUBSTEPS, 16, 64):
            x = x0.copy()
            for j in range(1, substeps + 1):
                p = p0 + (target - p0) * j / substeps
                sol = solver(x0=x, p=p, **bounds)
                x = roots.polish_case2(problem, np.array(sol["x"]).ravel(), p)
            g = np.max(np.abs(np.array(problem.functions[0](x, target))))
            if g <= 1e-12 and roots.is_local_minimum(problem, x, target):
                if best is None or x[-1] < best[-1]:
                    best = x
                if substeps >= 16:
                    break
        if best is None:
            raise SystemExit(f"python continuation failed at {pt}")
        x = best
        out.append(x)
    return np.array(out)


_ROOT = {}


def problem_root(spec):
    return _ROOT["x"]


def grid_points(spec, n_freq, n_disp):
    o = spec.onboard
    lo = np.array([r[0] for r in o.frequency_scale])
    hi = np.array([r[1] for r in o.frequency_scale])
    pts = []
    for s in np.linspace(0.0, 1.0, n_freq):
        for d in np.linspace(o.displacement_scale[0], o.displacement_scale[1], n_disp):
            pts.append((list(lo + s * (hi - lo)), float(d)))
    return pts


def outside_points(spec):
    o = spec.onboard
    n = spec.plant.n_flex
    lo, hi = o.frequency_scale[0]
    d_lo, d_hi = o.displacement_scale
    mid = 0.5 * (d_lo + d_hi)
    env, nan = "JET_RESOLVE_E_ENVELOPE", "JET_RESOLVE_E_NOT_FINITE"
    rows = [
        ([lo * 0.99] * n, 1.0, env), ([hi * 1.01] * n, 1.0, env),
        ([1.0] * n, d_lo * 0.99, env), ([1.0] * n, d_hi * 1.01, env),
        ([0.0] * n, 1.0, env), ([-1.0] * n, 1.0, env), ([1.0] * n, -mid, env),
        ([hi * 2] * n, d_hi * 2, env),
        ([float("nan")] * n, 1.0, nan), ([1.0] * n, float("inf"), nan), ([float("-inf")] * n, 1.0, nan),
    ]
    return rows


def c_lit(v: float) -> str:
    if np.isnan(v):
        return "NAN"
    if np.isinf(v):
        return "INFINITY" if v > 0 else "(-INFINITY)"
    return codegen.c_double(v)


def header(spec, system, points, xs, outside, real, prefix) -> str:
    P = prefix.upper()
    lines = [
        "/* Generated by host_tests/resolve/make_resolve.py: expected values from the Python solver. */",
        "#ifndef EXPECTED_H", "#define EXPECTED_H", "#include <math.h>", "#include <stdint.h>",
        f'#include "{prefix}_resolve.h"', f'#include "{prefix}_table.h"', f'#include "{prefix}_config.h"',
        f"#define RS(name) {prefix}_resolve_##name", f"typedef {prefix}_real_t rs_real_t;",
        f"typedef {prefix}_resolve_work_t rs_work_t;", f"typedef {prefix}_resolve_result_t rs_result_t;",
        f"#define RS_N_FLEX {P}_RESOLVE_N_FLEX", f"#define RS_N_X {P}_RESOLVE_N_X",
        f"#define RS_N_TRANSITIONS {P}_RESOLVE_N_TRANSITIONS", f"#define RS_N_STRUCTURES {P}_RESOLVE_N_STRUCTURES", f"#define RS_MAX_EDGES {P}_RESOLVE_MAX_EDGES",
        f"#define RS_IMAGE_MAX {P}_RESOLVE_IMAGE_MAX", f"#define RS_TABLE {prefix}_edges",
        f"#define RS_IS_FLOAT {1 if real == 'float' else 0}",
        f"#define RS_TOL {'1e-4' if real == 'float' else '1e-9'}",
        f"#define RS_MAX_ITERATIONS_VERIFIED {spec.onboard.verify_iterations}u",
        f"#define RS_TICK_RATE {spec.timing.tick_rate}u", f"#define RS_TABLE_LIMITS {P}_TABLE_LIMITS",
        f"#define EXP_POINTS {len(points)}u",
        "typedef struct { double freq[RS_N_FLEX]; double disp; double x[RS_N_X];",
        "  int64_t tick[RS_N_TRANSITIONS]; int32_t edges_ok; uint32_t edge_count; jet_edge_t edge[RS_MAX_EDGES]; } exp_point_t;",
        "static const exp_point_t exp_point[EXP_POINTS] = {",
    ]
    for (freq, disp), x in zip(points, xs):
        # The on-board quantizer in this build's real type, fed this build's rounding of x.
        ticks = resolve_codegen.nearest_ticks(system, x, spec.timing, real)
        try:
            ek, em = resolve_codegen.onboard_edges(system, x, spec, real)
            ok = 1
        except spec_mod.SpecError:
            ek, em, ok = (), (), 0
        edges = ", ".join(f"{{{k}u, 0x{m:08X}u}}" for k, m in zip(ek, em)) or "{0u, 0u}"
        lines.append(
            f"  {{ {{{', '.join(c_lit(v) for v in freq)}}}, {c_lit(disp)}, {{{', '.join(c_lit(v) for v in x)}}},"
            f" {{{', '.join(str(t) for t in ticks)}}}, {ok}, {len(ek)}u, {{{edges}}} }},"
        )
    lines += ["};", f"#define EXP_OUTSIDE {len(outside)}u",
              "typedef struct { double freq[RS_N_FLEX]; double disp; int status; } exp_outside_t;",
              "static const exp_outside_t exp_outside[EXP_OUTSIDE] = {"]
    for freq, disp, status in outside:
        lines.append(f"  {{ {{{', '.join(c_lit(v) for v in freq)}}}, {c_lit(disp)}, {status} }},")
    lines += ["};", "#endif", ""]
    return "\n".join(lines)


def main(spec_path: str, out_dir: str) -> int:
    doc = tomllib.loads(Path(spec_path).read_text())
    base = spec_mod.parse(doc, spec_path)
    solution = solve_mod.solve(base)
    _ROOT["x"] = solution.x
    problem = roots.make_problem(base.plant, base.actuator, base.orders, base.pulses_per_jet)
    points = grid_points(base, *GRID[base.case])
    xs = case1_expected(problem, base, points) if base.case == 1 else case2_expected(problem, base, points)
    for real in ("double", "float"):
        d = copy.deepcopy(doc)
        d["onboard"]["precision"] = real
        if real == "float":
            d["onboard"]["tolerance"] = spec_mod.DEFAULT_TOLERANCE["float"]
        spec = spec_mod.parse(d, spec_path)
        sol = solve_mod.Solution(**{**solution.__dict__, "spec_sha256": spec.sha256})
        files = codegen.generate(spec, sol, onboard.build(spec, sol, cache=vcache.Cache(vcache.default_dir())))
        out = Path(out_dir) / real
        codegen.write_outputs(out, files)
        system = resolve_system.square_system(spec, sol)
        (out / "expected.h").write_text(header(spec, system, points, xs, outside_points(spec), real, spec.prefix))
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))

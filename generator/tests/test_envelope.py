"""The [onboard] envelope check of `jetshape generate` (envelope.py, docs/resolve.md "What is verified")."""
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate

from jetshape import cli
from jetshape.onboard import envelope

from conftest import EXAMPLES, ROOT

pytestmark = pytest.mark.numerical

SPECS = Path(__file__).parent / "specs"
HUB = SPECS / "hub_appendage_onboard.toml"
HUB_VERIFIED = SPECS / "hub_dense_verified.toml"
# where its on-board answers are checked apart from the generator: the corners, the nominal design, the centre
HUB_VERIFIED_CHECKED = [(0.85, 0.85), (0.85, 1.12), (1.01, 0.85), (1.01, 1.12), (1.0, 1.0), (0.93, 0.985)]


def _onboard(text: str, extra: str) -> str:
    """The spec with `extra` keys added to (or replacing those of) its [onboard] section."""
    head, onboard = text.split("[onboard]")
    keys = {ln.split("=")[0].strip(): ln for ln in onboard.splitlines() if "=" in ln and not ln.lstrip().startswith("#")}
    keys.update({ln.split("=")[0].strip(): ln for ln in extra.splitlines() if "=" in ln})
    return head + "[onboard]\n" + "\n".join(keys.values()) + "\n"


def _spec(tmp_path, source: Path, extra: str) -> Path:
    p = tmp_path / source.name
    p.write_text(_onboard(source.read_text(), extra))
    return p


@pytest.mark.parametrize("precision, tol", [("double", 1e-9), ("float", 1e-4)])
def test_declared_envelope_verified_and_recorded(tmp_path, capsys, precision, tol):
    extra = f'precision = "{precision}"\nverify_grid = 3\nverify_random = 2\n'
    if precision == "float":
        extra += "tolerance = 2e-5\n"
    spec = _spec(tmp_path, EXAMPLES / "paper_case1_robust.toml", extra)
    out = tmp_path / "out"
    assert cli.main(["generate", str(spec), "-o", str(out), "--no-bound"]) == 0
    v = json.loads((out / "manifest.json").read_text())["onboard_verification"]
    assert v["points_checked"] == 3 * 3 + 2 and v["declared_points_failed"] == 0 and not v["shrunk"]
    assert v["verified_envelope"] == v["declared_envelope"] == {"frequency_scale": [[0.8, 1.25]],
                                                               "displacement_scale": [0.5, 2.0]}
    assert v["time_tolerance_s"] == tol and 0 <= v["max_time_error_s"] <= tol
    # Newton from the start table's root of the point's cell: at most 4 iterations, no continuation walk
    assert 1 <= v["max_iterations"] <= 4 and v["start_cells_per_axis"] == 1
    assert "envelope verified at 11 points" in capsys.readouterr().err
    c = (out / "pc1r_resolve.c").read_text()
    cells = v["start_cells_per_axis"]
    assert f"#define PC1R_RESOLVE_CELLS {cells}u" in (out / "pc1r_resolve.h").read_text()
    rows = c[c.index("_resolve_start[PC1R_RESOLVE_N_STARTS"):].split("};", 1)[0]
    assert len(re.findall(r"^    /\* \d+ \*/", rows, re.M)) >= v["start_leaves"] >= cells ** 2  # a start per leaf at least


def test_times_off_by_more_than_the_tolerance_fail(tmp_path, capsys, monkeypatch):
    """Float on-board times are ~1e-6 s from the certified optimum's: within 1e-4 s, not within 1e-7 s.
    One start cell, never split: refining it would split to onboard.max_depth before failing, to the same end."""
    monkeypatch.setitem(envelope.TIME_TOL, "float", 1e-7)
    extra = 'precision = "float"\ntolerance = 2e-5\ncells = 1\nmax_depth = 0\nverify_grid = 2\nverify_random = 0\n'
    spec = _spec(tmp_path, EXAMPLES / "paper_case1_robust.toml", extra)
    assert cli.main(["generate", str(spec), "-o", str(tmp_path / "out"), "--no-bound"]) == 3
    assert "on-board edge times" in capsys.readouterr().err


@pytest.mark.slow
def test_hub_plant_with_one_cell_fails_naming_the_points(tmp_path, capsys):
    """One start cell for the hub plant, checked at the envelope's corners: the cell holds every structure
    optimal at its centre and corners, but the 11-edge one is anchored at the centre, too far from the
    corner (0.8, 2) for Newton. The message names that point and the optimum the ground finds there."""
    spec = _spec(tmp_path, HUB, "cells = 1\nmax_depth = 0\nverify_grid = 2\nverify_random = 0\n")
    out = tmp_path / "out"
    assert cli.main(["generate", str(spec), "-o", str(out)]) == 3
    err = capsys.readouterr().err
    assert "on-board envelope not verified, nothing written" in err
    assert re.search(r"at [1-3] of 4 checked points", err)
    assert "frequency scale 0.8, displacement scale 2: on board E_" in err
    assert "the certified optimum is 12.58336" in err and "11 edges" in err
    assert not out.exists()


def _ode_final_state(times, levels, t_f, freq_scale, disp_scale):
    """The hub plant M x'' + K x = G u (the spec's matrices, written out here; the frequency scaled by
    scaling K by its square) under the bang-bang input with these edges, integrated by DOP853 to t_f:
    (error from the scaled final position, velocity) of the hub angle and appendage deflection."""
    m = np.array([[311.3842, 25.4184], [25.4184, 49.5436]])
    k = np.array([[0.0, 0.0], [0.0, 200.0]]) * freq_scale ** 2
    g = np.array([2.0, 0.0])
    target = np.array([0.1, 0.0]) * disp_scale

    def u(t):
        i = int(np.searchsorted(times, t, side="right")) - 1
        return float(levels[max(i, 0)]) if t < t_f else 0.0

    def rhs(t, y):
        return np.concatenate([y[2:], np.linalg.solve(m, g * u(t) - k @ y[:2])])

    y = np.zeros(4)
    for a, b in zip(times[:-1], times[1:]):  # one integration per constant piece: no step across an edge
        y = scipy.integrate.solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-11, atol=1e-13).y[:, -1]
    return y[:2] - target, y[2:]


def _compiles_warning_free(files, tmp_path):
    """The generated sources under the project's warning flags, for the host and (when installed) the Cortex-M4F."""
    d = tmp_path / "src"
    d.mkdir()
    for name, data in files.items():
        (d / name).write_bytes(data)
    flags = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wshadow", "-Wdouble-promotion", "-Werror",
             "-O2", f"-I{ROOT / 'firmware'}", f"-I{d}"]
    arm = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
    compilers = [("cc", [])] + ([("arm-none-eabi-gcc", arm)] if shutil.which("arm-none-eabi-gcc") else [])
    for cc, extra in compilers:
        for name in sorted(n for n in files if n.endswith(".c")):
            subprocess.run([cc, *flags, *extra, "-c", str(d / name), "-o", str(tmp_path / f"{name}.o")], check=True)


@pytest.mark.slow
def test_hub_verified_box_gives_the_certified_optimum_on_the_dense_grid(tmp_path):
    """The hub plant's verified box (hub_dense_verified.toml, whose header says why the box is what it is),
    generated with the dense default check: all 41 x 41 grid points and the random ones agree with the
    certified optimum within verify_iterations, from one switch structure (the nominal 9-edge one, whose
    least-time region the box lies in). Apart from the generator, at the box's corners (the
    upper one nearest where the nominal structure's shortest pulse shrinks towards the 20 ms minimum
    on-time, the lower one nearest where the optimum changes to the 7-edge structure), the nominal
    design and the centre, the generated C's answer ends at rest on target in an ODE of the plant and
    is no slower than the LP's least time on a grid (and beats it only by the grid's coarseness).

    The flyable point frequency x 0.82025, move x 1.775 is not in the box: see
    test_hub_far_flyable_point_lies_beyond_a_band_that_cannot_fly."""
    from jetshape.emit import codegen
    from jetshape.solver import lpbound, roots, solve as solve_mod
    from jetshape.onboard import onboard, resolve_cells, resolve_system
    from jetshape.model import spec as spec_mod

    s = spec_mod.load(HUB_VERIFIED)
    sol = solve_mod.solve(s)
    optima = resolve_cells.GroundOptima()
    resolver = onboard.build(s, sol, optima=optima)
    files = codegen.generate(s, sol, resolver)
    v = json.loads(files["manifest.json"])["onboard_verification"]
    assert v["grid_points_per_axis"] == 41 and v["points_checked"] == 41 * 41 + s.onboard.verify_random
    assert v["declared_points_failed"] == 0 and not v["shrunk"]
    assert v["verified_envelope"] == {"frequency_scale": [[0.85, 1.01]], "displacement_scale": [0.85, 1.12]}
    assert v["max_iterations"] <= v["iterations_allowed"] == s.onboard.verify_iterations
    assert v["max_time_error_s"] <= 1e-9
    assert v["switch_structures"] == v["structures_answering"] == 1  # the box lies between the bands
    _compiles_warning_free(files, tmp_path)

    table = resolve_cells.start_table(resolver.spec, sol, resolver.verification.cells, optima)
    build = envelope.OnboardBuild(files, "hubd", max(sy.n_z for sy in table.systems))
    try:
        answers = [(f, d, *build.solve(envelope.Point((f, d), None))) for f, d in HUB_VERIFIED_CHECKED]
    finally:
        build.close()
    for f, d, status, z, (structure, iterations, _) in answers:
        assert status == "OK" and iterations <= s.onboard.verify_iterations, (f, d, status, iterations)
        system = table.systems[structure]
        scaled = resolve_cells.scaled_spec(s, (f,), d)
        problem = resolve_system.problem_of(scaled, system.solution)
        times, levels = problem.edges(z[:system.n_x])
        t_f = float(times[-1])
        assert len(times) == 9, (f, d, times)  # the nominal design's structure, as the ground solves it there
        err, vel = _ode_final_state(np.asarray(times), np.asarray(levels)[:, 0], t_f, f, d)
        assert np.max(np.abs(err)) < 1e-7 and np.max(np.abs(vel)) < 1e-7, (f, d, err, vel)
        bracket = roots.time_bracket(scaled.plant, scaled.orders, problem.modes)
        bound = lpbound.least_time(scaled.plant, problem.modes, scaled.orders, roots.bounds_of(s.actuator),
                                   bracket, solve_mod.lp_pieces(scaled, problem.modes, bracket))
        assert solve_mod.within(t_f, bound) and t_f >= 0.99 * bound.tf, (f, d, t_f, bound.tf)


def _breaks_a_valve_rule(sol) -> bool:
    """Whether the schedule, rounded to the hub spec's 1 ms ticks by the nearest rule (a close commanded
    early by the 6 ms close delay less the 4 ms open delay), has a pulse shorter than the 20 ms minimum
    on-time or a jet off for less than the 20 ms minimum off-time between two of its pulses."""
    t = np.asarray(sol.times, dtype=float)
    u = np.asarray(sol.levels, dtype=float)[:, 0]
    pulses = {side: [(round(a * 1000), round((b + 0.004 - 0.006) * 1000))
                     for a, b, level in zip(t[:-1], t[1:], u[:-1]) if level == side] for side in (1.0, -1.0)}
    short_on = any(c - o < 20 for p in pulses.values() for o, c in p)
    short_off = any(p[i + 1][0] - p[i][1] < 20 for p in pulses.values() for i in range(len(p) - 1))
    return short_on or short_off


@pytest.mark.slow
def test_hub_far_flyable_point_lies_beyond_a_band_that_cannot_fly():
    """At frequency x 0.82025, move x 1.775 the ground certifies a flyable 7-edge optimum (10.900406 s),
    but no verified box holding the nominal design (1, 1) can hold it: such a box holds frequency x
    0.8225, move x 1.7375, a point of the dense grid of the declared envelope where the certified
    optimum (9 edges) has a pulse below the 20 ms minimum on-time, which no start table can fly."""
    from jetshape.onboard import resolve_cells
    from jetshape.solver import solve as solve_mod
    from jetshape.model import spec as spec_mod

    s = spec_mod.load(HUB)
    far = solve_mod.solve(resolve_cells.scaled_spec(s, (0.82025,), 1.775))
    assert far.shippable and far.times.size == 7 and abs(far.tf - 10.900406) < 1e-6
    assert not _breaks_a_valve_rule(far)
    # frequency 0.8225 lies between 0.82025 and 1, move 1.7375 between 1 and 1.775
    between = solve_mod.solve(resolve_cells.scaled_spec(s, (0.8225,), 1.7375))
    assert between.shippable and _breaks_a_valve_rule(between)


@pytest.mark.slow
def test_shrink_envelope_writes_the_largest_verified_box(tmp_path, capsys):
    # one start cell for a wide envelope: far from its centre Newton needs 5 iterations, not 4, or more
    extra = "cells = 1\nmax_depth = 0\nmax_iterations = 5\nfrequency_scale = [0.5, 2.5]\nverify_grid = 5\nverify_random = 4\n"
    spec = _spec(tmp_path, EXAMPLES / "paper_case1_robust.toml", extra)
    assert cli.main(["generate", str(spec), "-o", str(tmp_path / "refused"), "--no-bound"]) == 3
    err = capsys.readouterr().err
    assert "--shrink-envelope writes it" in err
    assert "on board the certified optimum, but after 5 Newton iterations (at most 4 verify" in err
    assert "on board E_ITERATIONS" in err
    out = tmp_path / "out"
    assert cli.main(["generate", str(spec), "-o", str(out), "--no-bound", "--shrink-envelope"]) == 0
    assert "ENVELOPE SHRUNK (--shrink-envelope)" in capsys.readouterr().err
    v = json.loads((out / "manifest.json").read_text())["onboard_verification"]
    assert v["shrunk"] and v["declared_points_failed"] > 0 and v["points_checked"] == 29
    (flo, fhi), = v["verified_envelope"]["frequency_scale"]
    dlo, dhi = v["verified_envelope"]["displacement_scale"]
    assert 0.5 <= flo <= 1.0 <= fhi <= 2.5 and 0.5 <= dlo <= 1.0 <= dhi <= 2.0
    assert (fhi - flo) * (dhi - dlo) < 2.0 * 1.5
    assert v["max_iterations"] <= v["iterations_allowed"] == 4
    # the re-solver refuses what lies outside the box it was generated for
    c = (out / "pc1r_resolve.c").read_text()
    model = {m.group(2): float(m.group(1)) for m in
             re.finditer(r"([-+0-9.eE]+)f?,\s*/\* (displacement scale, lowest|and highest) \*/", c)}
    assert model == {"displacement scale, lowest": dlo, "and highest": dhi}


def _outcome(coords, index, agrees):
    return envelope.Outcome(envelope.Point(coords, index), "OK", 1, 1, 0, 0.0, "" if agrees else "x")


def test_largest_box_by_hand():
    """Grid 0.5, 0.75, 1, 1.25, 1.5 on both axes; the frequency 1.5 column and the corner (0.5, 0.5) fail.

    The largest box holding (1, 1) is then [0.5, 1.25] x [0.75, 1.5] (volume 0.75 x 0.75 of the
    declared); a failing random point at (0.6, 1.4) inside it leaves [0.75, 1.25] x [0.5, 1.5] (0.5 x 1).
    """
    box = envelope.Box(((0.5, 1.5),), (0.5, 1.5))
    a = [0.5, 0.75, 1.0, 1.25, 1.5]
    grid = [_outcome((a[i], a[j]), (i, j), not (i == 4 or (i, j) == (0, 0))) for i in range(5) for j in range(5)]
    assert envelope.largest_box(box, 5, grid) == envelope.Box(((0.5, 1.25),), (0.75, 1.5))
    off = grid + [_outcome((0.6, 1.4), None, False), _outcome((1.4, 0.6), None, True)]
    assert envelope.largest_box(box, 5, off) == envelope.Box(((0.75, 1.25),), (0.5, 1.5))
    none = [_outcome((a[i], a[j]), (i, j), (i, j) != (2, 2)) for i in range(5) for j in range(5)]
    assert envelope.largest_box(box, 5, none) is None


COARSE_TICKS = """[timing]
tick_rate = 2
min_on_time = 0.0
min_off_time = 0.0
open_delay = 0.004
close_delay = 0.006
quantization = "nearest"
max_residual_vibration = 1000
max_position_error = 1000
max_velocity_error = 1000
"""


def test_optimum_switching_twice_in_a_tick_is_refused_naming_the_point(tmp_path, capsys):
    """Paper case 1 at 2 Hz ticks, moves down to 0.1 x: the nominal schedule's pulses (>= 0.71 s) quantize,
    but small moves shrink a pulse below one tick, where the on-board quantizer refuses (E_QUANTIZE).
    That is a generation failure naming the point; the ground optimum there, rounded here by the
    nearest rule, indeed opens and closes one jet in the same tick."""
    from jetshape.onboard import resolve_cells
    from jetshape.solver import solve as solve_mod
    from jetshape.model import spec as spec_mod

    text = (EXAMPLES / "paper_case1_robust.toml").read_text()
    head, rest = text.split("[timing]")
    text = head + COARSE_TICKS + rest[rest.index("[jets]"):]
    extra = "displacement_scale = [0.1, 1.0]\ncells = 2\nverify_grid = 9\nverify_random = 0\nverify_iterations = 20\n"
    spec = tmp_path / "coarse.toml"
    spec.write_text(_onboard(text, extra))
    out = tmp_path / "out"
    assert cli.main(["generate", str(spec), "-o", str(out), "--no-bound"]) == 3
    err = capsys.readouterr().err
    m = re.search(r"frequency scale ([\d.]+), displacement scale ([\d.]+): the certified optimum \([\d.]+ s, "
                  r"structure \d+\) does not quantize on board: E_QUANTIZE", err)
    assert m, err
    assert not out.exists()
    freq, disp = float(m.group(1)), float(m.group(2))
    sol = solve_mod.solve(resolve_cells.scaled_spec(spec_mod.load(spec), (freq,), disp), bound=False)
    t = np.asarray(sol.times, dtype=float)
    u = np.asarray(sol.levels, dtype=float)[:, 0]
    pulses = [(a, b) for a, b, level in zip(t[:-1], t[1:], u[:-1]) if level != 0]
    assert any(round(a * 2) == round((b + 0.004 - 0.006) * 2) for a, b in pulses), (t, u)


@pytest.mark.slow
def test_hub_dense_grid_refuses_the_optima_that_cannot_fly(tmp_path, capsys):
    """The hub plant's declared envelope on the dense 41 x 41 grid does not verify, even with Newton's
    iterations not held to fewer than the on-board cap (verify_iterations = max_iterations = 20): the
    message names points where the certified optimum breaks a valve rule on board (E_QUANTIZE) and the
    largest verified box. At the first such point the ground optimum, rounded here to 1 ms ticks by the
    nearest rule, has a pulse shorter than the 20 ms minimum on-time, or a jet switching twice in a
    tick: no start table could make it fly, so a coarse one (4 cells; 16 take twice the CPU) proves it."""
    from jetshape.onboard import resolve_cells
    from jetshape.solver import solve as solve_mod
    from jetshape.model import spec as spec_mod

    spec = _spec(tmp_path, HUB, "cells = 4\nmax_depth = 0\nverify_random = 0\nverify_iterations = 20\n")
    out = tmp_path / "out"
    assert cli.main(["generate", str(spec), "-o", str(out)]) == 3
    err = capsys.readouterr().err
    assert "checked points of the envelope" in err and "of 1681 checked points" in err
    assert "the largest verified box holding the nominal design is" in err
    assert not out.exists()
    m = re.search(r"frequency scale ([\d.]+), displacement scale ([\d.]+): the certified optimum \([\d.]+ s, "
                  r"structure \d+\) does not quantize on board: E_QUANTIZE", err)
    assert m, err
    sol = solve_mod.solve(resolve_cells.scaled_spec(spec_mod.load(spec), (float(m.group(1)),), float(m.group(2))))
    assert _breaks_a_valve_rule(sol), (sol.times, sol.levels)


def _leaves_of(c_text: str, axes):
    """The leaves' boxes (lo, hi) per axis, read from the generated node array and walked here: node c
    of the cells is the cell, a split halves its box on axis split - 1 (lower child, then upper)."""
    rows = c_text[c_text.index("_resolve_node["):].split("};", 1)[0]
    nodes = [(int(a), int(b)) for a, b in re.findall(r"\{ (\d+)u, (\d+)u \}", rows)]
    leaves, todo = [], [(0, [tuple(a) for a in axes])]
    while todo:
        node, box = todo.pop()
        child, split = nodes[node]
        if split == 0:
            leaves.append(box)
            continue
        lo, hi = box[split - 1]
        mid = 0.5 * (lo + hi)
        todo += [(child, box[:split - 1] + [(lo, mid)] + box[split:]),
                 (child + 1, box[:split - 1] + [(mid, hi)] + box[split:])]
    return leaves


@pytest.mark.slow
def test_hub_start_table_refined_where_the_one_cell_fails(tmp_path, capsys):
    """The hub plant checked on a 3 x 3 grid: one unsplit cell (max_depth = 0) fails at some points;
    refined (the default max_depth), the table verifies. Its leaves, read back from the generated tree
    and walked here, are not a uniform grid: every point that failed unrefined lies in a leaf smaller
    than the largest leaf, and there are fewer leaves than half a uniform grid of the smallest leaf's
    size would have. The C with its tree compiles warning-free."""
    grid = "cells = 1\nverify_grid = 3\nverify_random = 0\n"
    flat = _spec(tmp_path, HUB, grid + "max_depth = 0\n")
    assert cli.main(["generate", str(flat), "-o", str(tmp_path / "flat")]) == 3
    failing = [(float(f), float(d)) for f, d in
               re.findall(r"^  frequency scale ([\d.]+), displacement scale ([\d.]+):", capsys.readouterr().err, re.M)]
    assert failing
    out = tmp_path / "out"
    assert cli.main(["generate", str(_spec(tmp_path, HUB, grid)), "-o", str(out)]) == 0
    v = json.loads((out / "manifest.json").read_text())["onboard_verification"]
    assert v["declared_points_failed"] == 0 and v["max_iterations"] <= 4 and 1 <= v["tree_depth"] <= 6
    leaves = _leaves_of((out / "hub_resolve.c").read_text(), [(0.8, 1.25), (0.5, 2.0)])
    assert len(leaves) == v["start_leaves"] > 1

    def area(b):  # relative to the envelope's
        return (b[0][1] - b[0][0]) / 0.45 * (b[1][1] - b[1][0]) / 1.5

    def holds(b, p):
        return all(lo <= x <= hi for x, (lo, hi) in zip(p, b))
    largest, smallest = max(map(area, leaves)), min(map(area, leaves))
    assert abs(sum(map(area, leaves)) - 1.0) < 1e-12  # the leaves tile the envelope
    for p in failing:
        assert min(area(b) for b in leaves if holds(b, p)) < largest, p
    assert len(leaves) < 0.5 / smallest
    files = {p.name: p.read_bytes() for p in out.iterdir() if p.name.startswith("hub_resolve")}
    _compiles_warning_free(files, tmp_path)

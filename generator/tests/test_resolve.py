"""[onboard] and the generated on-board re-solver (docs/resolve.md)."""
import math
import re
import shutil
import subprocess

import numpy as np
import pytest

from jetshape import cli
from jetshape.emit import codegen
from jetshape.schedule import quantize
from jetshape.onboard import resolve_cells, resolve_codegen, resolve_system
from jetshape.model import spec
from jetshape.util import versions

from conftest import EXAMPLES, ROOT

pytestmark = pytest.mark.numerical

SPEC1 = EXAMPLES / "paper_case1_robust.toml"
RESOLVE_FILES = ["pc1r_resolve.c", "pc1r_resolve.h", "pc1r_resolve_casadi.c", "pc1r_resolve_casadi.h"]
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wshadow", "-Werror"]


def _with_onboard(text: str, onboard: str) -> str:
    head = text.split("[onboard]")[0]
    return head + "[onboard]\n" + onboard + "\n"


def test_onboard_section_parsed_with_defaults():
    s = spec.load(SPEC1)
    o = s.onboard
    assert o.frequency_scale == ((0.8, 1.25),)
    assert o.displacement_scale == (0.5, 2.0)
    assert (o.precision, o.max_iterations, o.tolerance, o.substeps, o.cells, o.max_depth) == ("double", 20, 1e-12, 1, 0, 6)
    # one flexible mode: the dense check's 41 x 41 grid; verified points take at most 4 iterations; no flash budget
    assert (o.verify_grid, o.verify_iterations, o.max_table_bytes) == (41, 4, 0)
    doc = {**_doc(), "onboard": {"frequency_scale": [0.9, 1.1], "displacement_scale": [1.0, 1.0], "precision": "float"}}
    o = spec.parse(doc).onboard
    assert o.tolerance == spec.DEFAULT_TOLERANCE["float"] and o.substeps == 1 and o.max_iterations == 20


def _doc():
    import tomllib

    doc = tomllib.loads(SPEC1.read_text())
    doc.pop("onboard")
    return doc


def test_without_onboard_no_resolver(tmp_path):
    text = SPEC1.read_text().split("[onboard]")[0]
    f = tmp_path / "s.toml"
    f.write_text(text)
    assert cli.main(["generate", str(f), "-o", str(tmp_path / "out")]) == 0
    assert not any("resolve" in p.name for p in (tmp_path / "out").iterdir())


BAD = [
    ("frequency_scale = [0.8]\ndisplacement_scale = [0.5, 2.0]", "onboard.frequency_scale", "[lowest, highest]"),
    ("frequency_scale = [1.1, 1.3]\ndisplacement_scale = [0.5, 2.0]", "onboard.frequency_scale", "must contain 1"),
    ("frequency_scale = [1.2, 0.8]\ndisplacement_scale = [0.5, 2.0]", "onboard.frequency_scale", "must not exceed"),
    ("frequency_scale = [[0.8, 1.2], [0.9, 1.1]]\ndisplacement_scale = [0.5, 2.0]", "onboard.frequency_scale", "one [lo, hi] per flexible mode"),
    ("frequency_scale = [-0.5, 1.2]\ndisplacement_scale = [0.5, 2.0]", "onboard.frequency_scale[0]", ">= 0.1"),
    ("frequency_scale = [0.8, 1.2]", "onboard.displacement_scale", "is required"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 20.0]", "onboard.displacement_scale[1]", "<= 10"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nprecision = \"half\"", "onboard.precision", "'double', 'float'"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nmax_iterations = 0", "onboard.max_iterations", ">= 1"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nmax_iterations = 2.5", "onboard.max_iterations", "integer"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\ntolerance = 0.5", "onboard.tolerance", "<= 0.01"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nprecision = \"float\"\ntolerance = 1e-12", "onboard.tolerance", ">= 1e-06"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nsubsteps = 100", "onboard.substeps", "<= 64"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nnewton = 3", "onboard.newton", "unknown key"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nmax_iterations = 3\nverify_iterations = 4",
     "onboard.verify_iterations", "<= onboard.max_iterations = 3"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nverify_iterations = 0", "onboard.verify_iterations", ">= 1"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nmax_table_bytes = -1", "onboard.max_table_bytes", ">= 0"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nmax_table_bytes = 2e4", "onboard.max_table_bytes", "integer"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nmax_table_bytes = 200000000", "onboard.max_table_bytes", "<= 1e+08"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nverify_grid = 1", "onboard.verify_grid", "2 .. 65"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nmax_depth = 13", "onboard.max_depth", "<= 12"),
    ("frequency_scale = [0.8, 1.2]\ndisplacement_scale = [0.5, 2.0]\nmax_depth = -1", "onboard.max_depth", ">= 0"),
]


@pytest.mark.parametrize("onboard, path, allowed", BAD, ids=[f"{b[1]}:{b[2][:16]}" for b in BAD])
def test_bad_onboard_exits_2_naming_the_key(tmp_path, capsys, onboard, path, allowed):
    f = tmp_path / "bad.toml"
    f.write_text(_with_onboard(SPEC1.read_text(), onboard))
    out = tmp_path / "out"
    assert cli.main(["generate", str(f), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"spec error: {path}:" in err or f"spec error: {path} " in err, err
    assert allowed in err, err
    assert not out.exists()


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """paper_case1_robust generated twice (double), and once in float, each checked on a 6 x 6 grid:
    what these tests read is the C, which the grid's density does not change. Also the double spec."""
    dirs = [tmp_path_factory.mktemp(n) for n in ("a", "b", "f")]
    envelope = "frequency_scale = [0.8, 1.25]\ndisplacement_scale = [0.5, 2.0]\nverify_grid = 6"
    double = dirs[0].parent / "double.toml"
    double.write_text(_with_onboard(SPEC1.read_text(), envelope))
    for d in dirs[:2]:
        assert cli.main(["generate", str(double), "-o", str(d), "--no-cache"]) == 0
    src = dirs[2] / "float.toml"
    src.write_text(_with_onboard(SPEC1.read_text(), envelope + "\nprecision = \"float\""))
    assert cli.main(["generate", str(src), "-o", str(dirs[2] / "out")]) == 0
    return dirs[0], dirs[1], dirs[2] / "out", double


def test_generation_deterministic_and_bannered(generated):
    a, b, _, double = generated
    s = spec.load(double)
    v = versions.banner_fields()
    for name in RESOLVE_FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
        first = (a / name).read_text().splitlines()[0]
        assert first == f"/* {codegen.banner(s)} */", name
        assert v["casadi"] in first and s.sha256 in first
    # the manifest lists them
    assert all(n in (a / "manifest.json").read_text() for n in RESOLVE_FILES)


def test_float_code_has_no_double(generated):
    f = generated[2]
    for name in ("pc1r_resolve_casadi.c", "pc1r_resolve.c"):
        text = f.joinpath(name).read_text()
        body = [ln for ln in text.splitlines() if not ln.lstrip().startswith(("/*", "*", "#"))]
        for ln in body:
            ln = re.sub(r"JET_REAL_C\([^)]*\)", "", ln)  # JET_REAL_C(x) pastes the f suffix on
            assert not re.search(r"(?<![\w.])(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?(?![\w.f])", ln), ln
    casadi_c = f.joinpath("pc1r_resolve_casadi.c").read_text()
    assert "sinf(" in casadi_c and "cosf(" in casadi_c and not re.search(r"(?<![\w.])(sin|cos)\(", casadi_c)
    assert "typedef float pc1r_real_t;" in f.joinpath("pc1r_resolve.h").read_text()


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
@pytest.mark.parametrize("which", ["double", "float"])
def test_generated_c_compiles_with_project_flags(generated, tmp_path, which):
    d = generated[0] if which == "double" else generated[2]
    extra = ["-Wdouble-promotion"] if which == "float" else []
    for name in ("pc1r_resolve.c", "pc1r_resolve_casadi.c"):
        subprocess.run(["cc", *FLAGS, *extra, f"-I{ROOT / 'firmware'}", f"-I{d}", "-c", str(d / name), "-o", str(tmp_path / (name + ".o"))], check=True)


@pytest.mark.skipif(shutil.which("cc") is None or shutil.which("nm") is None, reason="no C compiler or nm")
@pytest.mark.parametrize("which", ["double", "float"])
def test_every_symbol_of_the_generated_c_carries_the_prefix(generated, tmp_path, which):
    """Static ones too: an unprefixed static (finite()) met glibc's math.h under -std=gnu99."""
    d = generated[0] if which == "double" else generated[2]
    for name in ("pc1r_table.c", "pc1r_resolve.c", "pc1r_resolve_casadi.c"):
        obj = tmp_path / (name + ".o")
        # -O0 keeps every static function and object in the symbol table
        subprocess.run(["cc", "-std=c99", "-O0", f"-I{ROOT / 'firmware'}", f"-I{d}", "-c", str(d / name), "-o", str(obj)],
                       check=True)
        nm = subprocess.run(["nm", "--defined-only", str(obj)], check=True, capture_output=True, text=True).stdout
        symbols = [line.split()[2] for line in nm.splitlines() if len(line.split()) == 3]
        # GCC's names for function-local statics, e.g. "pc1r_x.0", keep the prefix as well
        assert symbols and all(sym.startswith("pc1r_") for sym in symbols), (name, symbols)


@pytest.mark.skipif(shutil.which("cc") is None or shutil.which("nm") is None, reason="no C compiler or nm")
@pytest.mark.parametrize("which", ["double", "float"])
def test_generated_resolve_c_is_data_and_the_model_only(generated, tmp_path, which):
    """The driver is the runtime's (firmware/jet_onboard.c): <prefix>_resolve.c has no statement,
    defines no function, and the one name it exports is the model; the header's API is macros onto it."""
    d = generated[0] if which == "double" else generated[2]
    code = re.sub(r"/\*.*?\*/", "", (d / "pc1r_resolve.c").read_text(), flags=re.S)
    code = "\n".join(ln for ln in code.splitlines() if not ln.lstrip().startswith("#"))
    assert not re.search(r"\b(for|while|do|if|else|switch|return|goto)\b", code)
    obj = tmp_path / "resolve.o"
    subprocess.run(["cc", "-std=c99", "-O0", f"-I{ROOT / 'firmware'}", f"-I{d}", "-c", str(d / "pc1r_resolve.c"),
                    "-o", str(obj)], check=True)
    nm = subprocess.run(["nm", "--defined-only", str(obj)], check=True, capture_output=True, text=True).stdout
    kinds = {line.split()[2]: line.split()[1] for line in nm.splitlines() if len(line.split()) == 3}
    assert not [n for n, k in kinds.items() if k in "Tt"], kinds
    assert [n for n, k in kinds.items() if k.isupper()] == ["pc1r_resolve_model"], kinds
    sfx = "f" if which == "float" else "d"
    header = (d / "pc1r_resolve.h").read_text()
    for call in ("solve", "ticks", "quantize", "image", "stage"):
        assert re.search(rf"#define pc1r_resolve_{call}\(.*\\\n\s+jet_onboard_{call}_{sfx}\(&pc1r_resolve_model,", header), call


def test_casadi_float_literal_rewrite():
    code = "  a0=2.;\n  a1=5.0000000000000000e-01;\n  a2=(a0*1.4142135623730951);\n/* CasADi 3.8.2 */\n  *major = 3;\n"
    out = resolve_codegen._c_float_body(code)
    assert "a0=2.f;" in out and "5.0000000000000000e-01f" in out and "1.4142135623730951f" in out
    assert "CasADi 3.8.2 */" in out and "*major = 3;" in out
    calls = resolve_codegen._c_float_body("  a3=sin(a2);\n  a4=casadi_sq(a3);\n  a5=(cos(a4)+sqrt(a5));\n/* sin(x) */\n")
    assert calls == "  a3=sinf(a2);\n  a4=casadi_sq(a3);\n  a5=(cosf(a4)+sqrtf(a5));\n/* sin(x) */\n"


@pytest.fixture(scope="module")
def case1(paper_solutions):
    s = spec.load(SPEC1)
    sol = paper_solutions["paper_case1_robust"]
    return s, sol, resolve_system.square_system(s, sol)


def test_onboard_ticks_equal_quantize_py_nearest_rule(case1):
    """The mirror of the C quantizer, in double, is quantize.py's nearest rule on the same times."""
    s, sol, system = case1
    problem = resolve_system.make_problem(s.plant, s.actuator, s.orders, s.pulses_per_jet)
    rng = np.random.default_rng(1)
    for k in range(200):
        x = sol.x * rng.uniform(0.9, 1.1) + rng.uniform(-1e-3, 1e-3, sol.x.size) * (k > 0)
        x = np.sort(x)
        times, levels = problem.edges(x)
        trans = quantize.transitions(times, levels, s.jets, s.timing)
        ref = quantize._transition_ticks(trans, list(range(len(trans))), [quantize.nearest_tick(t.x) for t in trans], True)
        assert resolve_codegen.nearest_ticks(system, x, s.timing, "double") == ref


def test_case1_square_system_is_the_problem_residual(case1):
    s, sol, system = case1
    assert system.n_z == system.n_x == 3
    assert np.max(np.abs(np.array(system.residual(system.z0, system.p0)))) < 1e-12
    assert system.condition < 1e3


def test_case2_kkt_system_well_conditioned(paper_solutions):
    s = spec.load(EXAMPLES / "paper_case2_robust.toml")
    system = resolve_system.square_system(s, paper_solutions["paper_case2_robust"])
    # 9 decision unknowns + 6 equalities + lead pin + one active end gap.
    assert (system.n_x, system.n_z) == (9, 17)
    assert np.max(np.abs(np.array(system.residual(system.z0, system.p0)))) < 1e-11
    assert system.condition < 100
    assert np.min(np.array(system.check(system.z0))) > 0
    assert "ordering[9]" in system.note


def _newton(system, z, p, iterations=30):
    for _ in range(iterations):
        f = np.array(system.residual(z, p)).ravel()
        if np.max(np.abs(f)) < 1e-13:
            break
        z = z - np.linalg.solve(np.array(system.jacobian(z, p)), f)
    return z


@pytest.mark.parametrize("name, scale", [("hub_appendage_robust", 1.05), ("paper_case2", 1.05)])
def test_structure_kkt_system_follows_the_ground_solution(tmp_path, name, scale):
    """A structure from the LP bound (hub), and a symmetric one-sided one whose equations repeat (paper case 2):
    the square system has the nominal solution as root and Newton from it lands on the ground solver's
    solution of the changed plant."""
    import dataclasses

    from jetshape.model.problem import Structure
    from jetshape.solver.solve import solve

    s = spec.load(EXAMPLES / f"{name}.toml")
    sol = solve(s)
    if name == "paper_case2":  # ship the LP structure of the paper's plant: 3 of its 4 vibration equations are independent
        levels = tuple(tuple(float(v) for v in row) for row in sol.levels)
        sol = dataclasses.replace(sol, structure=dataclasses.replace(sol.structure, source="lp"), x=sol.times[1:])
        assert Structure(plant=s.plant, orders=s.orders, modes=sol.modes, levels=levels).n_constraints == 4
    system = resolve_system.square_system(s, sol)
    assert np.max(np.abs(np.array(system.residual(system.z0, system.p0)))) < 1e-11
    assert np.isfinite(system.condition) and np.min(np.array(system.check(system.z0))) > 0
    p = system.p0.copy()
    p[:-1] *= scale  # every constrained frequency
    z = _newton(system, system.z0, p)
    moved = solve(dataclasses.replace(s, plant=s.plant.with_frequency_scale(scale)), bound=False)
    assert np.allclose(z[: system.n_x], moved.times[1:], rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["paper_case1_robust", "paper_case2_robust"])
def test_start_table_slopes_are_the_roots_derivatives(paper_solutions, name):
    """Each start's stored dz/dp against central differences of roots found by Newton at p +- h
    (an independent computation: no sensitivity formula), and its root a root at its anchor, the cell's centre."""
    s = spec.load(EXAMPLES / f"{name}.toml")
    sol = paper_solutions[name]
    problem = resolve_system.problem_of(s, sol)
    table = resolve_cells.start_table(s, sol, 2)
    (flo, fhi), (dlo, dhi) = s.onboard.frequency_scale[0], s.onboard.displacement_scale
    # the cells' centres, row-major with the move's axis last, by the tensor grid's formula
    centres = [(flo + (i + 0.5) * (fhi - flo) / 2, dlo + (j + 0.5) * (dhi - dlo) / 2) for i in range(2) for j in range(2)]
    # the paper's plants keep one structure over the envelope: one start per cell
    assert len(table.systems) == 1 and [len(c) for c in table.leaves] == [1] * len(centres)
    system = table.systems[0]
    for centre, (start,) in zip(centres, table.leaves):
        p = resolve_system.params(problem, s, centre[:-1], centre[-1])
        assert np.array_equal(start.p, p) and start.slope.shape == (system.n_z, system.n_p)
        assert np.max(np.abs(np.array(system.residual(start.z, p)))) < 1e-10
        for j in range(system.n_p):
            h = 1e-6 * abs(p[j])
            step = np.eye(system.n_p)[j] * h
            diff = (_newton(system, start.z, p + step) - _newton(system, start.z, p - step)) / (2 * h)
            assert np.allclose(start.slope[:, j], diff, rtol=1e-5, atol=1e-6 * np.max(np.abs(diff)))


class _Envelope:
    def __init__(self, *axes):
        self.frequency_scale, self.displacement_scale = axes[:-1], axes[-1]


def _grid(cells, dims):
    return resolve_cells.Partition.grid(_Envelope(*[(0.5, 1.5)] * dims), cells)


def test_neighbours_of_a_cell():
    """Cells within one on every axis, row-major with the move's axis last (as the C numbers them)."""
    assert _grid(3, 2).neighbours(0) == [1, 3, 4]
    assert _grid(3, 2).neighbours(4) == [0, 1, 2, 3, 5, 6, 7, 8]
    assert _grid(3, 2).neighbours(5) == [1, 2, 4, 7, 8]
    assert _grid(1, 3).neighbours(0) == []
    assert len(_grid(3, 3).neighbours(13)) == 26


def test_unsplit_partition_is_the_tensor_grid():
    """Without a split: no tree nodes for the C, the cells' centres and corners the tensor grid's floats
    bit for bit (lo + (i + 1/2) (hi - lo) / cells), on an envelope whose widths are not binary fractions."""
    env = _Envelope((0.8, 1.25), (0.5, 2.0))
    part = resolve_cells.Partition.grid(env, 3)
    assert part.node_rows() == [] and part.depth == 0 and part.leaves == list(range(9))
    for c, (i, j) in enumerate((i, j) for i in range(3) for j in range(3)):
        assert part.centre(c) == (0.8 + (i + 0.5) * (1.25 - 0.8) / 3, 0.5 + (j + 0.5) * (2.0 - 0.5) / 3)
        assert [part.point(k) for k in part.corners(c)] == [
            (0.8 + a * (1.25 - 0.8) / 3, 0.5 + b * (2.0 - 0.5) / 3) for a in (i, i + 1) for b in (j, j + 1)]


def test_split_partition_for_the_c():
    """One cell over [0.5, 1.5]^2 split at frequency 1, its upper half at move 1: the C's nodes are the
    cell (split on axis 0, children 1 and 2), the lower half (leaf 0), the upper (split on axis 1,
    children 3 and 4), whose halves are leaves 1 and 2; the boxes are the halves and quarters."""
    part = _grid(1, 2).split({0: 0})
    part = part.split({2: 1})
    assert part.node_rows() == [(1, 1), (0, 0), (3, 2), (1, 0), (2, 0)]
    assert part.leaves == [1, 3, 4] and part.depth == 2
    assert part.box(1) == ((0.5, 1.0), (0.5, 1.5))
    assert part.box(3) == ((1.0, 1.5), (0.5, 1.0)) and part.box(4) == ((1.0, 1.5), (1.0, 1.5))
    assert part.centre(4) == (1.25, 1.25)
    # leaf 0 (the lower half) touches both quarters; the quarters touch each other and it
    assert part.neighbours(0) == [1, 2] and part.neighbours(1) == [0, 2]


def _failing(part, corner_size, points):
    """Outcomes at `points` where every point within corner_size of the corner (1.5, 1.5) fails unless its
    leaf is no wider than a sixteenth of the envelope on both axes: a stand-in for a plant whose
    first-order starts are good enough everywhere but near that corner."""
    from jetshape.onboard import envelope

    out = []
    for c in points:
        leaf = next(i for i, n in enumerate(part.leaves)
                    if all(lo <= x <= hi for x, (lo, hi) in zip(c, part.box(n))))
        small = all(hi - lo <= 1 / 16 for lo, hi in part.box(part.leaves[leaf]))
        bad = all(x >= 1.5 - corner_size for x in c) and not small
        out.append(envelope.Outcome(envelope.Point(c, None), "OK", 5 if bad else 2, 1, 0, 0.0,
                                    "slow" if bad else "", leaf))
    return out


def test_refinement_splits_only_where_points_fail():
    """The refinement loop (envelope.refined) on a stand-in check that fails near one corner: the leaves
    crowd into that corner (the quarter holding it has most of them), the opposite quarter stays one
    leaf, every point passes at depth 8, and max_depth 3 leaves the corner's leaves failing."""
    from jetshape.onboard import envelope

    grid = np.linspace(0.5, 1.5, 21)
    points = [(float(a), float(b)) for a in grid for b in grid]
    part = _grid(1, 2)
    for _ in range(20):
        outcomes = _failing(part, 0.1, points)
        nxt, deepest = envelope.refined(part, outcomes, 8)
        if nxt is None:
            break
        part = nxt
    assert not envelope.failures(outcomes) and not deepest

    def leaves_meeting(lo, hi):  # the leaves that overlap the square [lo, hi]^2
        return sum(all(a < hi and b > lo for a, b in part.box(n)) for n in part.leaves)
    assert leaves_meeting(1.0, 1.5) > len(part.leaves) / 2 and leaves_meeting(0.5, 1.0) == 1
    part = _grid(1, 2)
    for _ in range(20):
        nxt, deepest = envelope.refined(part, _failing(part, 0.1, points), 3)
        if nxt is None:
            break
        part = nxt
    assert part.depth == 3 and deepest and all(part.nodes[n].depth == 3 for n in deepest)
    assert all(part.box(n)[0][1] == 1.5 for n in deepest)  # the failing ones hold the corner's side


def test_unflyable_points_split_nothing():
    """A point whose certified optimum cannot fly (it does not quantize) fails whatever the table: no split."""
    from jetshape.onboard import envelope

    o = envelope.Outcome(envelope.Point((1.4, 1.4), None), "OK", 2, 1, 0, 0.0, "does not quantize", 0, False)
    assert envelope.refined(_grid(1, 2), [o], 6) == (None, [])


def test_python_max_depth_is_the_runtime_bound():
    header = (ROOT / "firmware" / "jet_onboard.h").read_text()
    assert f"#define JET_ONBOARD_MAX_DEPTH {spec.MAX_DEPTH}u" in header


def test_reach_stops_where_the_root_is_lost(case1):
    """Followed into parameters where Newton cannot keep the root, reach returns the last root it held."""
    s, sol, system = case1
    far = system.p0 * np.array([1.0, 1e6])  # a move a million times longer: the first steps are already lost
    assert resolve_cells.reach(system, system.z0, system.p0, far) is None
    assert resolve_cells.follow(system, system.z0, system.p0, far) is None
    near = system.p0 * np.array([1.02, 1.0])
    z, p = resolve_cells.reach(system, system.z0, system.p0, near)
    assert p is near and np.max(np.abs(np.array(system.residual(z, p)))) < 1e-10

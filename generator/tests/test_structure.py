"""The LP bound and the structure search: plants whose least-time schedule is not the paper's structure.

Reference times: the paper (reference README) and, for the plants the
paper's structure gets wrong, a least-time computation over any structure by
a fine-grid LP bisection made apart from this code (HiGHS, 3200+ pieces).
"""
import numpy as np
import pytest

from jetshape import cli
from jetshape.solver import lpbound, structure
from jetshape.model import spec as spec_mod
from jetshape.model.problem import constrained_modes
from jetshape.solver.roots import bounds_of, time_bracket
from jetshape.solver.solve import solve
from conftest import EXAMPLES

pytestmark = pytest.mark.numerical

HUB = {
    "plant": {"form": "matrices", "M": [[311.3842, 25.4184], [25.4184, 49.5436]], "K": [[0.0, 0.0], [0.0, 200.0]],
              "G": [[2.0], [0.0]]},
    "actuator": {"type": "two-sided"},
    "maneuver": {"final_position": [0.1, 0.0]},
}
CHAIN3 = {
    "plant": {"form": "chain", "masses": [0.938, 2.86, 16.792], "springs": [2.323, 0.607]},
    "actuator": {"type": "two-sided", "body": 3},
    "maneuver": {"final_position": [1.234] * 3},
}
ROUNDING = 5e-5  # s: the reference times are quoted to 4 decimals
GRID_ERROR = 5e-4  # s: an LP bound on a grid is above the least time, by at most this on these grids


def _spec(doc, order):
    return spec_mod.parse({**doc, "robustness": {"order": order}})


@pytest.mark.parametrize(
    "doc, order, least, paper_tf",
    [
        (HUB, 1, 8.4699, 9.7872),  # the paper's structure: 5 switches, not optimal (13.5 % slower)
        (HUB, 0, 8.0870, 8.0870),
        (HUB, 2, 9.1986, 9.1985),
        (CHAIN3, 0, 14.2892, 15.3804),  # 7.1 % slower
    ],
)
def test_least_time_over_structures_is_certified_at_the_bound(doc, order, least, paper_tf):
    sol = solve(_spec(doc, order))
    assert sol.shippable and sol.certificate.certified
    assert least - GRID_ERROR <= sol.tf <= least + ROUNDING  # the reference is a grid bound too
    assert sol.bound.within and 0 <= sol.bound.tf - sol.tf <= GRID_ERROR
    assert abs(sol.structure.paper_tf - paper_tf) <= ROUNDING
    assert (sol.structure.source == "paper") == (paper_tf - sol.tf <= ROUNDING)


@pytest.mark.slow
def test_the_hub_needs_seven_switches_with_short_pulses():
    sol = solve(_spec(HUB, 1))
    assert len(sol.switch_times) == 7
    widths = np.diff(sol.times)
    assert np.allclose(widths, widths[::-1], rtol=0, atol=1e-9)  # undamped: symmetric about t_f / 2
    assert 0.05 < widths[1] < 0.2 and widths[1] < widths.min() * 1.0001  # the short pulses near 1.1 s and 7.4 s


def _bound(name, pieces):
    s = spec_mod.load(EXAMPLES / f"{name}.toml")
    modes, _ = constrained_modes(s.plant, s.orders)
    bracket = time_bracket(s.plant, s.orders, modes)
    return lpbound.least_time(s.plant, modes, s.orders, bounds_of(s.actuator), bracket, pieces), s, modes


@pytest.mark.slow
@pytest.mark.parametrize("name, least", [("paper_case1", 4.218), ("paper_case1_robust", 5.8660),
                                         ("paper_case2", 3.1218), ("paper_case2_robust", 4.8818)])
def test_bound_is_above_the_papers_least_time_and_closes_in_as_the_grid_refines(name, least):
    coarse = _bound(name, 200)[0]
    fine = _bound(name, 800)[0]
    assert fine.tf <= coarse.tf * (1 + 1e-9)  # every 200-piece input is an 800-piece input
    assert least - 5e-4 <= fine.tf <= least + 5e-4  # the paper rounds to 4 digits
    assert fine.infeasible_tf < fine.tf


def test_rigid_plant_bound_is_the_bang_bang_time():
    """No flexible mode: an even grid holds the rigid bang-bang exactly, 2 sqrt(2) s for the paper's move."""
    s = spec_mod.parse({"plant": {"form": "modal", "rigid_gain": 0.5}, "actuator": {"type": "two-sided"},
                        "maneuver": {"rigid_displacement": 1.0}})
    b = lpbound.least_time(s.plant, (), (), bounds_of("two-sided"), (2.0, 4.0), 100)
    assert abs(b.tf - 2 * np.sqrt(2.0)) <= 1e-7


def test_verify_rejects_a_grid_input_that_misses_the_move():
    b, s, modes = _bound("paper_case1_robust", 200)
    p = lpbound._Plant(s.plant, modes, s.orders, bounds_of(s.actuator))
    assert lpbound.verify(p, b.grid_input) <= lpbound.VERIFY_TOL
    u = b.grid_input.u.copy()
    u[len(u) // 3] *= 0.5
    bad = lpbound.GridInput(b.grid_input.tf, b.grid_input.alpha, u, b.grid_input.costate)
    assert lpbound.verify(p, bad) > 1e-4


def test_lp_switching_function_shows_the_papers_robust_structure():
    """From the LP alone (no paper equations): B = {1, -2, 2, -2, 2, -2, 1} and the paper's switch times."""
    b, s, modes = _bound("paper_case1_robust", 800)
    problem, x0 = structure.from_bound(s.plant, modes, s.orders, bounds_of(s.actuator), b.grid_input)
    assert [lv[0] for lv in problem.levels] == [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 0.0]
    refined = structure.refine(problem, x0)
    assert np.allclose(refined.x, [0.7124, 1.6563, 2.9330, 4.2097, 5.1536, 5.8660], atol=1.5e-4)


def test_a_grazed_pulse_is_dropped():
    """Paper case 2: the LP's switching function grazes zero near the start; refining without that pulse works."""
    b, s, modes = _bound("paper_case2", 800)
    found = structure.search(s.plant, modes, s.orders, bounds_of(s.actuator), b)
    assert found.x is not None
    assert abs(found.x[-1] - 3.1218) <= 1e-4 and len(found.problem.levels) == 4


def test_uncertified_is_refused_by_generate_and_uplink_unless_allowed(tmp_path, monkeypatch, capsys):
    from jetshape.solver import certify

    monkeypatch.setattr(certify, "certify", lambda *a, **k: certify.Certificate(False, -1.0, 0.0, 1.0, 0.0, 1, 4, "forced"))
    spec = str(EXAMPLES / "paper_case1.toml")
    out = tmp_path / "gen"
    assert cli.main(["generate", spec, "-o", str(out)]) == 4
    assert not out.exists()
    ids = ["--spacecraft-id", "1", "--table-id", "1", "--version", "1", "--thruster-config", "1"]
    assert cli.main(["uplink", spec, "-o", str(tmp_path / "t.bin"), *ids]) == 4
    assert not (tmp_path / "t.bin").exists()
    capsys.readouterr()
    assert cli.main(["generate", spec, "-o", str(out), "--allow-uncertified"]) == 0
    assert "#define PC1_CERTIFIED 0" in (out / "pc1_config.h").read_text()
    import json

    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["certified"] is False and manifest["solution"]["certified"] is False


def test_certified_table_says_so(tmp_path):
    out = tmp_path / "gen"
    assert cli.main(["generate", str(EXAMPLES / "hub_appendage_robust.toml"), "-o", str(out)]) == 0
    assert "#define HUB1R_CERTIFIED 1" in (out / "hub1r_config.h").read_text()

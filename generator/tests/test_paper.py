"""Every published number of the paper (docs/design.md, "The paper's numbers"), to the digits given there.

A value printed with d decimals is checked to half a unit of its last digit.
Values the paper derived from other rounded values (noted) get the sum of
those roundings.
"""
import numpy as np
import pytest

from jetshape.model import plant as plant_mod
from jetshape.model import spec as spec_mod
from jetshape.solver.roots import make_problem, find_roots, time_bracket
from jetshape.solver.solve import solve

pytestmark = pytest.mark.numerical

OMEGA = np.sqrt(2.0)


def digits(value, decimals):
    return pytest.approx(value, abs=0.5 * 10.0**-decimals)


def test_case1_time_optimal(paper_solutions):
    s = paper_solutions["paper_case1"]
    assert s.switch_times.tolist() == [digits(1.003, 3), digits(2.109, 3), digits(3.215, 3)]
    assert s.tf == digits(4.218, 3)
    assert s.control_on_time == digits(4.218, 3)
    assert s.certificate.certified


def test_case1_robust_first_order(paper_solutions):
    s = paper_solutions["paper_case1_robust"]
    t = s.switch_times
    assert t[[0, 1, 2, 4]].tolist() == [digits(0.7124, 4), digits(1.6563, 4), digits(2.9330, 4), digits(5.1536, 4)]
    # The paper's t4 = 4.2097 is 2 t3 - t2 of its rounded t2, t3 (ours: 4.20961).
    assert t[3] == pytest.approx(4.2097, abs=1.5e-4)
    assert s.tf == digits(5.8660, 4)
    assert np.diff(s.levels[:, 0]).tolist()[:-1] == [-2, 2, -2, 2, -2]  # B = {1, -2, 2, -2, 2, -2, 1}
    assert s.certificate.certified


def test_case1_robust_second_order():
    doc = _paper_doc("two-sided", order=2)
    s = solve(spec_mod.parse(doc))
    half = s.switch_times[:4]
    assert half.tolist() == [digits(0.5383, 4), digits(1.4019, 4), digits(2.6459, 4), digits(3.8010, 4)]
    assert s.tf == digits(7.6019, 4)
    assert s.certificate.certified


def test_case2_time_optimal(paper_solutions):
    s = paper_solutions["paper_case2"]
    (j0, a0, d0), (j1, a1, d1) = s.pulses
    assert (j0, j1) == (0, 1) and a0 == 0.0
    assert d0 == digits(0.9003, 4) and d1 == digits(0.9003, 4)
    assert a1 == pytest.approx(2 / d0, abs=1e-9)  # t1 = 2 / delta (Eq. 50a)
    assert s.tf == digits(3.1218, 4)
    assert s.control_on_time == digits(1.8, 1)
    assert s.certificate.certified


def test_case2_time_optimal_erratum_of_eq51(paper_solutions):
    """The corrected Eq. (51) sin(w d/2) cos(w/d) = 0 holds; the printed one does not."""
    d = paper_solutions["paper_case2"].pulses[0][2]
    assert np.sin(OMEGA * d / 2) * np.cos(OMEGA / d) == pytest.approx(0, abs=1e-12)
    assert abs(np.sin(OMEGA * d / 2) * np.cos(OMEGA / (2 * d))) > 0.1


def test_case2_robust_first_order(paper_solutions):
    s = paper_solutions["paper_case2_robust"]
    u1 = [(a, w) for j, a, w in s.pulses if j == 0]
    u2 = [(a, w) for j, a, w in s.pulses if j == 1]
    # Paper numbering (Fig. 6): even j are pulses of u1, odd j of u2.
    (t0, d0), (t2, d2) = u1
    (t1, d1), (t3, d3) = u2
    assert t0 == 0.0
    assert [d0, t1, d1, t2, d2, d3] == [digits(v, 4) for v in (0.4274, 2.3357, 0.4329, 2.1132, 0.4329, 0.4274)]
    # The paper's t3 = 4.4544 is t_f - delta3 of its rounded values (ours: 4.45445).
    assert t3 == pytest.approx(4.4544, abs=1e-4)
    assert s.tf == digits(4.8818, 4)
    # The paper's 1.721 is the sum of its four rounded widths, 1.7206 (ours 1.72047).
    assert s.control_on_time == pytest.approx(1.7206, abs=4 * 0.5e-4)
    assert s.certificate.certified


def test_rigidized_plant_single_switch():
    doc = {
        "plant": {"form": "modal", "rigid_gain": 0.5},
        "actuator": {"type": "two-sided"},
        "maneuver": {"rigid_displacement": 1.0},
    }
    s = solve(spec_mod.parse(doc))
    assert s.switch_times.tolist() == [pytest.approx(s.tf / 2, abs=1e-12)]
    assert s.tf == digits(2.828, 3)
    assert s.certificate.certified


def test_shaped_times_bound_the_search():
    """The search's upper bound is the rigid bang-bang convolved with ZV shapers:
    5.0499 (ZV), 7.2713 (ZVD), 9.4928 (ZVDD) s; and the two-impulse preshaped
    time-optimal input of Eq. (41) ends at 6.439 s."""
    p = plant_mod.from_chain([1, 1], [1], [0], [1, 1])
    for order, expected in ((0, 5.0499), (1, 7.2713), (2, 9.4928)):
        assert time_bracket(p, (order,), (0,))[1] == digits(expected, 4)
    problem = make_problem(p, "two-sided", (0,), None)
    times, _ = problem.edges(find_roots(problem, 64, 0).x[0])
    half_period = np.pi / OMEGA
    assert times[-1] + half_period == digits(6.439, 3)
    # Eq. (41)'s edges are the time-optimal ones and their copies delayed by pi/w;
    # the paper added rounded values, so allow two roundings.
    ours = sorted(np.concatenate([times, times + half_period]))
    printed = [0.0, 1.003, 2.109, 2.221, 3.215, 3.224, 4.218, 4.330, 5.436, 6.439]
    assert ours == [pytest.approx(v, abs=1e-3) for v in printed]


def _paper_doc(actuator, order):
    bodies = {"body": 1} if actuator == "two-sided" else {"bodies": [1, 2]}
    return {
        "plant": {"form": "chain", "masses": [1.0, 1.0], "springs": [1.0]},
        "actuator": {"type": actuator, **bodies},
        "maneuver": {"final_position": [1.0, 1.0]},
        "robustness": {"order": order},
    }

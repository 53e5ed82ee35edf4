"""The solver's global search, its independent checks and its determinism."""
import dataclasses
import json

import numpy as np
import pytest
import scipy.linalg

from jetshape.solver import certify
from jetshape import cli
from jetshape.model import response
from jetshape.model import plant as plant_mod
from jetshape.model import spec as spec_mod
from jetshape.solver.roots import bounds_of, find_roots, make_problem
from jetshape.solver.solve import solve
from conftest import EXAMPLES

pytestmark = pytest.mark.numerical

SHIP_RESIDUAL = 1e-10
SHIP_REST = 1e-9


def _doc(masses, springs, actuator="two-sided", body=1, order=0, final=None, solver=None):
    bodies = {"body": body} if actuator == "two-sided" else {"bodies": body}
    doc = {
        "plant": {"form": "chain", "masses": masses, "springs": springs},
        "actuator": {"type": actuator, **bodies},
        "maneuver": {"final_position": final or [1.0] * len(masses)},
        "robustness": {"order": order},
    }
    if solver:
        doc["solver"] = solver
    return doc


def assert_shippable(sol, plant):
    """Residuals and an exact simulation (response.py, a separate path) end on target, at rest."""
    assert sol.checks.constraint_residual <= SHIP_RESIDUAL
    end = response.final_state(plant, sol.times, sol.levels)
    scale = abs(plant.rigid_target)
    assert abs(end.rigid_position - plant.rigid_target) <= SHIP_REST * scale
    assert abs(end.rigid_velocity) * sol.tf <= SHIP_REST * scale
    assert np.all(response.residual_amplitude(plant, sol.times, sol.levels) <= SHIP_REST * scale)
    if plant.shapes is not None:
        x, v = response.physical_state(plant, end)
        assert np.allclose(x, plant.shapes[:, 0] * plant.rigid_target, atol=SHIP_REST * scale)
        assert np.allclose(v, 0.0, atol=SHIP_REST * scale)


@pytest.mark.parametrize("name", ["paper_case1", "paper_case1_robust", "paper_case2", "paper_case2_robust"])
def test_paper_solutions_are_shippable(paper_solutions, name):
    sol = paper_solutions[name]
    assert_shippable(sol, spec_mod.load(EXAMPLES / f"{name}.toml").plant)
    assert sol.checks.sensitivity_rest <= SHIP_REST


def test_robust_solution_is_flat_in_frequency(paper_solutions):
    """First-order robustness: residual vibration grows like the square of the frequency error."""
    sol = paper_solutions["paper_case1_robust"]
    plant = spec_mod.load(EXAMPLES / "paper_case1_robust.toml").plant
    amp = response.sensitivity_curve(plant, sol.times, sol.levels, [1.001, 1.002])[:, 0]
    assert amp[1] / amp[0] == pytest.approx(4.0, rel=1e-2)
    nominal = spec_mod.load(EXAMPLES / "paper_case1.toml").plant
    opt = response.sensitivity_curve(nominal, *_edges("paper_case1"), [1.001, 1.002])[:, 0]
    assert opt[1] / opt[0] == pytest.approx(2.0, rel=1e-2)


def _edges(name):
    sol = solve(spec_mod.load(EXAMPLES / f"{name}.toml"))
    return sol.times, sol.levels


def test_three_flexible_modes_first_order_robust():
    spec = spec_mod.load(EXAMPLES / "chain4_robust.toml")
    sol = solve(spec)
    assert len(sol.switch_times) == 2 * (1 + 3 + 3) - 1
    assert sol.certificate.certified
    assert_shippable(sol, spec.plant)
    assert sol.checks.sensitivity_rest <= SHIP_REST


def test_same_input_same_bytes():
    spec = spec_mod.load(EXAMPLES / "paper_case2_robust.toml")
    assert solve(spec).to_json() == solve(spec).to_json()


def test_the_three_plant_forms_agree():
    chain = solve(spec_mod.parse(_doc([1.0, 1.0], [1.0], order=1)))
    matrices = solve(spec_mod.parse({
        "plant": {"form": "matrices", "M": [[1, 0], [0, 1]], "K": [[1, -1], [-1, 1]], "G": [[1], [0]]},
        "actuator": {"type": "two-sided"},
        "maneuver": {"final_position": [1, 1]},
        "robustness": {"order": 1},
    }))
    # The paper's own modal normalisation (Eq. 25): y1 = (x1 + x2) / 2, gains 1/2.
    modal = solve(spec_mod.parse({
        "plant": {"form": "modal", "rigid_gain": 0.5, "mode": [{"omega": np.sqrt(2.0), "gain": 0.5}]},
        "actuator": {"type": "two-sided"},
        "maneuver": {"rigid_displacement": 1.0},
        "robustness": {"order": 1},
    }))
    for other in (matrices, modal):
        assert np.allclose(other.times, chain.times, rtol=0, atol=1e-12)


def test_negative_move_mirrors_the_input():
    pos = solve(spec_mod.parse(_doc([1.0, 1.0], [1.0], order=1)))
    neg = solve(spec_mod.parse(_doc([1.0, 1.0], [1.0], order=1, final=[-1.0, -1.0])))
    assert np.allclose(neg.times, pos.times, atol=1e-12)
    assert np.array_equal(neg.levels, -pos.levels)
    assert neg.certificate.certified


def test_negative_move_case2_leads_with_the_negative_jet():
    sol = solve(spec_mod.parse(_doc([1.0, 1.0], [1.0], "one-sided-pair", [1, 2], final=[-1.0, -1.0])))
    assert sol.levels[0].tolist() == [0.0, -1.0]
    assert sol.tf == pytest.approx(3.1218, abs=5e-5)
    assert sol.certificate.certified


def test_unexcited_mode_is_left_out():
    """Three equal masses pushed at the middle: the antisymmetric mode never moves."""
    spec = spec_mod.parse(_doc([1.0, 1.0, 1.0], [1.0, 1.0], body=2))
    sol = solve(spec)
    assert spec.plant.n_flex == 2 and sol.modes == (1,)
    assert len(sol.switch_times) == 3
    assert sol.certificate.certified
    assert_shippable(sol, spec.plant)


def test_roots_are_reported_and_only_the_least_is_certified():
    p = plant_mod.from_chain([1, 1], [1], [0], [1, 1])
    problem = make_problem(p, "two-sided", (0,), None)
    roots = find_roots(problem, 256, 0)
    assert len(roots.tf) >= 2 and roots.tf == sorted(roots.tf)
    verdicts = []
    for x in roots.x:
        times, levels = problem.edges(x)
        verdicts.append(certify.certify(p, problem.modes, problem.orders, times, levels, bounds_of("two-sided")).certified)
    assert verdicts[0] and not any(verdicts[1:])


def test_certificate_rejects_a_perturbed_schedule(paper_solutions):
    sol = paper_solutions["paper_case1_robust"]
    p = spec_mod.load(EXAMPLES / "paper_case1_robust.toml").plant
    times = sol.times.copy()
    times[2] += 1e-3
    cert = certify.certify(p, sol.modes, sol.orders, times, sol.levels, bounds_of("two-sided"))
    # Still bang-bang with the right signs (fastest to where it ends), but that is not the target.
    assert cert.margin > 0 and not cert.certified
    assert "misses the target" in cert.reason


def test_certificate_rejects_the_wrong_plant(paper_solutions):
    """The nominal optimum is not optimal once robustness states are added."""
    sol = paper_solutions["paper_case1"]
    p = spec_mod.load(EXAMPLES / "paper_case1.toml").plant
    cert = certify.certify(p, sol.modes, (1,), sol.times, sol.levels, bounds_of("two-sided"))
    assert not cert.certified


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_random_chains_solve_and_pass_independent_checks(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 4))
    masses = rng.uniform(0.5, 2.0, n).round(3).tolist()
    springs = rng.uniform(0.5, 2.0, n - 1).round(3).tolist()
    spec = spec_mod.parse(_doc(masses, springs, body=int(rng.integers(1, n + 1)), order=int(rng.integers(0, 2)),
                               final=[float(rng.uniform(0.5, 3.0))] * n))
    sol = solve(spec)
    assert_shippable(sol, spec.plant)
    assert sol.checks.sensitivity_rest <= SHIP_REST


def test_cli_json_schema_and_atomic_output(tmp_path, capsys):
    out = tmp_path / "sol.json"
    assert cli.main(["solve", str(EXAMPLES / "paper_case1.toml"), "--json", "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["schema"] == "jetshape.solution/2.1" and doc["case"] == 1
    assert doc["edges"][-1] == {"t": doc["tf"], "u": [0.0]}
    assert [e["u"] for e in doc["edges"][:-1]] == [[1.0], [-1.0], [1.0], [-1.0]]
    assert doc["certificate"]["certified"] is True
    assert doc["roots"]["distinct"] >= 1
    assert doc["structure"]["source"] == "paper" and doc["structure"]["edges"] == 5
    assert doc["bound"]["within"] is True and doc["bound"]["pieces"] >= 800
    assert 0 <= doc["bound"]["gap"] < 1e-4 and doc["bound"]["lp_bound"] == doc["tf"] + doc["bound"]["gap"]
    assert doc["shippable"] is True
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sol.json"]


def _refuse(*args, **kwargs):
    return certify.Certificate(False, -1.0, 0.0, 1.0, 0.0, 1, 4, "forced for the test")


def test_uncertified_exits_4_naming_time_and_bound_unless_allowed(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(certify, "certify", _refuse)
    spec = str(EXAMPLES / "paper_case1.toml")
    out = tmp_path / "o.txt"
    assert cli.main(["solve", spec, "-o", str(out)]) == 4
    err = capsys.readouterr().err
    assert "best t_f 4.21786" in err and "forced for the test" in err and "LP bound on the least time 4.2178" in err
    assert not out.exists()
    assert cli.main(["solve", spec, "-o", str(out), "--allow-uncertified"]) == 0
    assert "WARNING (--allow-uncertified)" in capsys.readouterr().err
    assert "NOT CERTIFIED" in out.read_text()


def test_paper_pulse_count_without_root_is_left_for_the_lp_structure(tmp_path):
    """One pulse per jet cannot stop a plant whose jets are not placed symmetrically; the LP's structure can."""
    doc = _doc([1.0, 2.0, 1.0], [1.0, 3.0], "one-sided-pair", [1, 2], solver={"pulses_per_jet": 1, "seeds": 8})
    spec = spec_mod.parse(doc)
    sol = solve(spec)
    assert sol.structure.source == "lp" and sol.structure.paper_tf is None
    assert sol.shippable
    assert_shippable(sol, spec.plant)
    assert max(j for j, _, _ in sol.pulses) == 1 and len(sol.pulses) > 2


def test_no_root_anywhere_exits_4(tmp_path, monkeypatch, capsys):
    from jetshape.solver import structure

    monkeypatch.setattr(structure, "search", lambda *a: structure.Candidate(None, None, "forced for the test"))
    doc = _doc([1.0, 2.0, 1.0], [1.0, 3.0], "one-sided-pair", [1, 2], solver={"pulses_per_jet": 1, "seeds": 8})
    from test_spec import _to_toml

    f = tmp_path / "s.toml"
    f.write_text(_to_toml(doc))
    assert cli.main(["solve", str(f), "-o", str(tmp_path / "o.txt")]) == 4
    err = capsys.readouterr().err
    assert "no solution" in err and "LP bound on the least time" in err
    assert not (tmp_path / "o.txt").exists()


@pytest.mark.slow
@pytest.mark.parametrize("n_modes", [4, 5])
def test_many_modes_second_order_robust_is_found_and_certified(n_modes):
    """25 and 31 switches: the sizes where sorted-uniform seeds stopped finding any root."""
    spec = spec_mod.parse(_doc([1.0] * (n_modes + 1), [1.0] * n_modes, order=2))
    sol = solve(spec)
    assert len(sol.switch_times) == 2 * (1 + 3 * n_modes) - 1
    assert sol.certificate.certified
    assert_shippable(sol, spec.plant)
    assert sol.checks.sensitivity_rest <= SHIP_REST


def test_vanishing_is_judged_against_the_terms_that_cancel():
    # Two terms of 1e7 that cancel to 1: relative 5e-8, not a zero; cancelling exactly is.
    assert certify._vanishing(np.array([1e7, -1e7 + 1]), np.array([1.0, 1.0])) > certify.SWITCH_RTOL
    assert certify._vanishing(np.array([1e7, -1e7]), np.array([1.0, 1.0])) == 0.0
    assert certify._vanishing(np.array([3.0, 4.0]), np.array([0.0, 0.0])) == 0.0


def _expm_80bit(m):
    """exp(m) by Taylor series with scaling and squaring in numpy's long double: no BLAS, no scipy."""
    m = np.asarray(m, dtype=np.longdouble)
    norm = float(np.max(np.sum(np.abs(m), axis=1)))
    halvings = max(0, int(np.ceil(np.log2(norm / 0.25)))) if norm > 0 else 0
    x = m / np.longdouble(2) ** halvings
    term = np.eye(m.shape[0], dtype=np.longdouble)
    out = term.copy()
    for k in range(1, 30):  # |x| <= 1/4: the terms fall below 1e-19 of the sum long before
        term = term @ x / k
        out = out + term
    for _ in range(halvings):
        out = out @ out
    return out


@pytest.mark.skipif(np.finfo(np.longdouble).eps > 1e-18, reason="long double is no wider than double here")
def test_sampled_switching_function_is_within_its_rounding_bound():
    """Two modes 0.6 % apart, second-order robust (random plant 136): the terms of sigma cancel by 10^9.

    The certificate and the structure search read signs of sigma only above
    certify.ROUNDING_EPS eps sum|terms|; over 20,000 samples (the structure
    search's count) every sample must be that close to an 80-bit evaluation.
    A recurrence exp(-A h) R(t) was 4 times past the bound here.
    """
    from jetshape.model.problem import constrained_modes
    from jetshape_testing.plants import random_spec

    spec = spec_mod.parse(random_spec(np.random.default_rng(1136), seeds=8))
    modes, _ = constrained_modes(spec.plant, spec.orders)
    a, b = certify.augmented_plant(spec.plant, modes, spec.orders)
    tf, count = 49.5, 20000
    lam = np.random.default_rng(0).standard_normal(a.shape[0]) / np.linalg.norm((scipy.linalg.expm(-a * tf) @ b).T, axis=0)
    rows = certify.switching_rows(a, b, 0.0, tf / count, count + 1)
    for j in range(0, count + 1, 1250):
        exact = (_expm_80bit(-a * (j * tf / count)) @ b.astype(np.longdouble)).T @ lam.astype(np.longdouble)
        bound = certify.ROUNDING_EPS * np.finfo(float).eps * (np.abs(rows[j]) @ np.abs(lam))
        assert np.all(np.abs(rows[j] @ lam - exact.astype(float)) <= bound), j


def test_a_pulse_pinned_at_the_start_is_an_edge_at_0_despite_rounding(paper_solutions):
    # A root of a sweep plant had its lead pulse start at -4.8e-31 s: an edge before t = 0.
    sol = paper_solutions["paper_case2"]
    spec = spec_mod.load(EXAMPLES / "paper_case2.toml")
    problem = make_problem(spec.plant, spec.actuator, spec.orders, spec.pulses_per_jet)
    x = np.array(sol.x, dtype=float)
    x[problem.lead_start_index()] = -4.8e-31
    times, levels = problem.edges(x)
    assert times[0] == 0.0 and np.array_equal(times, sol.times) and np.array_equal(levels, sol.levels)


@pytest.mark.parametrize("name", ["paper_case1_robust", "paper_case2_robust"])
def test_the_search_ends_at_the_first_certified_least_root(name):
    spec = spec_mod.load(EXAMPLES / f"{name}.toml")
    early = solve(spec, bound=False)
    every = solve(dataclasses.replace(spec, all_seeds=True), bound=False)
    assert early.certificate.certified and every.certificate.certified
    assert early.seeds < spec.seeds == every.seeds
    assert early.tf == pytest.approx(every.tf, rel=1e-12)


def test_an_uncertified_paper_root_runs_every_seed():
    """The hub plant's paper structure is not optimal, so no root of it certifies."""
    spec = spec_mod.load(EXAMPLES / "hub_appendage_robust.toml")
    sol = solve(spec)
    assert not sol.structure.paper_certified
    assert sol.seeds == spec.seeds

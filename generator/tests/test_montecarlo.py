"""jetshape montecarlo: the dispersed quantized schedule against an edge-by-edge simulation and an ODE integrator."""
import json
import tomllib

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import EXAMPLES
from jetshape import cli
from jetshape.campaigns import montecarlo
from jetshape.model import response
from jetshape.campaigns.cluster import IN_PROCESS, Engine
from jetshape.model.dispersion import BLOCK, QUANTITIES
from jetshape.model.plant import Plant
from jetshape.schedule.quantize import quantize
from jetshape.solver.solve import solve
from jetshape.model.spec import parse

pytestmark = pytest.mark.numerical

# Two flexible modes, both excited, on a two-sided modal plant: a quick solve.
TWO_MODES = {
    "plant": {"form": "modal", "rigid_gain": 1.0,
              "mode": [{"omega": 1.3, "gain": 0.6}, {"omega": 3.1, "gain": -0.4}]},
    "actuator": {"type": "two-sided"},
    "maneuver": {"rigid_displacement": 1.0},
    "robustness": {"order": 0},
    "timing": {"tick_rate": 500, "min_on_time": 0.01, "min_off_time": 0.01, "open_delay": 0.004,
               "close_delay": 0.003, "quantization": "nearest"},
    "jets": {"positive": ["p"], "negative": ["n"], "positive_bits": [0], "negative_bits": [1]},
    "output": {"prefix": "two"},
}
NO_DISPERSION = {"thrust_scale": [1, 1], "open_delay_error": [0, 0], "close_delay_error": [0, 0], "jitter": [0, 0],
                 "clock_error": [0, 0], "frequency_scale": [1, 1], "damping": [0, 0]}
# Wide enough that valves' delays differ per side and per transition, and modes are damped.
WIDE = {"thrust_scale": [0.9, 1.1], "open_delay_error": [-0.002, 0.002], "close_delay_error": [-0.002, 0.002],
        "jitter": [-0.0005, 0.0005], "clock_error": [-0.001, 0.001], "frequency_scale": [0.8, 1.2],
        "damping": [0.0, 0.05], "jitter_distribution": "normal", "thrust_scale_distribution": "uniform"}


def _doc(name):
    with open(EXAMPLES / name, "rb") as f:
        return tomllib.load(f)


_SOLUTIONS = {}


def _campaign(doc, dispersion):
    spec = parse({**doc, "dispersion": dispersion})
    key = json.dumps(doc, sort_keys=True)
    solution = _SOLUTIONS[key] = _SOLUTIONS.get(key) or solve(spec, bound=False)
    schedule = quantize(spec, solution)
    return spec, schedule, montecarlo.campaign(spec, schedule, solution.times[-1])


@pytest.fixture(scope="module", params=["case1_robust", "case2", "two_modes"])
def plant_doc(request):
    return {"case1_robust": lambda: _doc("paper_case1_robust.toml"), "case2": lambda: _doc("paper_case2.toml"),
            "two_modes": lambda: TWO_MODES}[request.param]()


def test_undispersed_samples_have_the_quantized_schedules_figures(plant_doc):
    _, schedule, c = _campaign(plant_doc, NO_DISPERSION)
    b = montecarlo.evaluate_block(c, 0, 5)
    nominal = schedule.after
    for k, v in enumerate(nominal.vibration):
        np.testing.assert_allclose(b.vibration[:, k], v, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(b.position_error, nominal.position_error, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(b.velocity_error, nominal.velocity_error, rtol=1e-9, atol=1e-12)


def _side_transitions(schedule):
    """[(tick, side, opens)] read off the masks, as the firmware switches them."""
    out, on = [], {1: False, -1: False}
    for k, mask in zip(schedule.ticks, schedule.masks):
        for side in (1, -1):
            now = bool(mask & schedule.jets.side_mask(side))
            if now != on[side]:
                out.append((k, side, now))
            on[side] = now
    return out


def _dispersed_sample(spec, schedule, draws, j):
    """(plant, edge times, levels) of sample j, written out transition by transition from the docs' model."""
    t = schedule.timing
    side_of = {1: 0, -1: 1}
    inputs = {jet.side: jet.input for jet in schedule.jets.jets}
    events = []
    last = {1: -np.inf, -1: -np.inf}
    for i, (k, side, opens) in enumerate(_side_transitions(schedule)):
        s = side_of[side]
        delay = t.open_delay + draws["open_delay_error"][s, j] if opens else t.close_delay + draws["close_delay_error"][s, j]
        time = k / t.tick_rate * (1 + draws["clock_error"][0, j]) - t.open_delay + max(delay, 0.0) + draws["jitter"][i, j]
        time = max(time, last[side])  # a valve does not close before it opened
        last[side] = time
        events.append((time, side, opens))
    events.sort(key=lambda e: e[0])
    state = {1: False, -1: False}
    times, levels = [], []
    for time, side, opens in events:
        state[side] = opens
        u = np.zeros(spec.plant.n_inputs)
        u[inputs[1]] += draws["thrust_scale"][0, j] if state[1] else 0.0
        u[inputs[-1]] -= draws["thrust_scale"][1, j] if state[-1] else 0.0
        if times and time - times[-1] < 1e-12:
            levels[-1] = u
        else:
            times.append(time)
            levels.append(u)
    times = np.array(times) - times[0]  # a time-invariant plant: figures do not depend on the start
    p = spec.plant
    zeta = np.minimum(p.zeta + draws["damping"][:, j], 0.99)
    plant = Plant(p.rigid_gain, p.omega * draws["frequency_scale"][:, j], zeta, p.flex_gain, p.rigid_target)
    return plant, times, np.array(levels)


def test_dispersed_samples_equal_an_edge_by_edge_simulation(plant_doc):
    spec, schedule, c = _campaign(plant_doc, WIDE)
    b = montecarlo.evaluate_block(c, 3, 40)
    draws = spec.dispersion.draw_block(3, c.counts())
    move = abs(spec.plant.rigid_target)
    for j in range(40):
        plant, times, levels = _dispersed_sample(spec, schedule, draws, j)
        np.testing.assert_allclose(b.vibration[j], response.residual_amplitude(plant, times, levels) / move,
                                   rtol=1e-8, atol=1e-12)
        pos, vel = response.rigid_error(plant, times, levels)
        assert b.position_error[j] == pytest.approx(pos / move, rel=1e-8, abs=1e-12)
        assert b.velocity_error[j] == pytest.approx(vel * c.tf / move, rel=1e-8, abs=1e-11)


def test_a_dispersed_sample_equals_an_ode_integration():
    spec, schedule, c = _campaign(_doc("paper_case1_robust.toml"), WIDE)
    draws = spec.dispersion.draw_block(0, c.counts())
    b = montecarlo.evaluate_block(c, 0, 2)
    plant, times, levels = _dispersed_sample(spec, schedule, draws, 1)
    w, z = plant.omega[0], plant.zeta[0]
    x = np.zeros(4)  # rigid position, velocity, mode, mode rate
    for e in range(len(times) - 1):
        u = levels[e, 0]

        def rhs(_, s, u=u):
            return [s[1], plant.rigid_gain[0] * u, s[3], plant.flex_gain[0, 0] * u - 2 * z * w * s[3] - w * w * s[2]]

        x = solve_ivp(rhs, (times[e], times[e + 1]), x, method="DOP853", rtol=1e-11, atol=1e-13).y[:, -1]
    wd = w * np.sqrt(1 - z * z)
    amplitude = np.hypot(x[2], (x[3] + z * w * x[2]) / wd)
    move = abs(plant.rigid_target)
    assert b.vibration[1, 0] == pytest.approx(amplitude / move, rel=1e-6)
    assert b.position_error[1] == pytest.approx((x[0] - plant.rigid_target) / move, rel=1e-6, abs=1e-10)


def test_draws_follow_their_distributions():
    spec = parse({**_doc("paper_case1_robust.toml"), "dispersion": {**WIDE, "seed": 7}})
    d = spec.dispersion
    draws = d.draw_block(0, {"side": 2, "mode": 1, "transition": 12, "sample": 1})
    normal = draws["frequency_scale"].ravel()  # normal on [0.8, 1.2]: mean 1, sigma 0.2 / 3, clipped
    assert normal.min() >= 0.8 and normal.max() <= 1.2
    assert abs(normal.mean() - 1.0) < 4 * (0.2 / 3) / np.sqrt(BLOCK)
    assert np.std(normal) == pytest.approx(0.2 / 3, rel=0.05)
    uniform = draws["thrust_scale"].ravel()  # uniform on [0.9, 1.1]: sigma 0.2 / sqrt(12)
    assert uniform.min() >= 0.9 and uniform.max() <= 1.1
    assert np.std(uniform) == pytest.approx(0.2 / np.sqrt(12), rel=0.05)
    assert np.array_equal(draws["jitter"], d.draw_block(0, {"side": 2, "mode": 1, "transition": 12, "sample": 1})["jitter"])
    assert not np.array_equal(draws["jitter"], d.draw_block(1, {"side": 2, "mode": 1, "transition": 12, "sample": 1})["jitter"])


def assert_same_result(a, b, spec, schedule):
    """Two Results hold the same statistics, bit for bit: counts, extremes, histograms and sums."""
    assert a.samples == b.samples and (a.short_pulses, a.short_gaps) == (b.short_pulses, b.short_gaps)
    assert np.array_equal(a.sums, b.sums)
    assert list(a.streams) == list(b.streams)
    for name, x in a.streams.items():
        y = b.streams[name]
        assert (x.count, x.least, x.least_positive, x.greatest, x.greatest_at) == \
               (y.count, y.least, y.least_positive, y.greatest, y.greatest_at), name
        assert np.array_equal(x.counts, y.counts), name
    assert a.as_dict(spec, schedule) == b.as_dict(spec, schedule)


def test_a_sample_does_not_depend_on_the_chunking_or_the_sample_count():
    spec, schedule, c = _campaign(_doc("paper_case1_robust.toml"), WIDE)
    with Engine(IN_PROCESS) as engine:
        big = montecarlo.run(c, 2 * BLOCK + 5, engine, blocks_per_chunk=1)
        big3 = montecarlo.run(c, 2 * BLOCK + 5, engine, blocks_per_chunk=3)
    assert_same_result(big, big3, spec, schedule)
    whole, first = montecarlo.evaluate_block(c, 1), montecarlo.evaluate_block(c, 1, 7)
    for field in ("vibration", "position_error", "velocity_error", "shortest_on", "shortest_off"):
        assert np.array_equal(getattr(first, field), getattr(whole, field)[:7]), field


def test_sensitivity_names_the_dispersed_quantity():
    only_frequency = {**NO_DISPERSION, "frequency_scale": [0.9, 1.1]}
    spec, schedule, c = _campaign(_doc("paper_case1_robust.toml"), only_frequency)
    with Engine(IN_PROCESS) as engine:
        sens = montecarlo.run(c, 3000, engine).sensitivity()
    assert sens["frequency_scale[mode 1]"] > 0.9
    assert all(v is None for k, v in sens.items() if k != "frequency_scale[mode 1]")


def _all_samples(c, samples):
    """Every sample's figures, kept in memory: what the streaming statistics are checked against."""
    blocks = [montecarlo.evaluate_block(c, b, min(BLOCK, samples - b * BLOCK)) for b in range(-(-samples // BLOCK))]
    return {f: np.concatenate([getattr(b, f) for b in blocks]) for f in ("vibration", "position_error", "velocity_error",
                                                                       "shortest_on", "shortest_off")}


@pytest.mark.parametrize("samples", [1000, 3 * BLOCK + 11])
def test_statistics_are_order_statistics_of_the_samples(samples):
    """Worst case and its sample exact; percentiles within the stated relative error of numpy's on every sample."""
    spec, schedule, c = _campaign(_doc("paper_case1_robust.toml"), WIDE)
    with Engine(IN_PROCESS) as engine:
        d = montecarlo.run(c, samples, engine, blocks_per_chunk=2).as_dict(spec, schedule)
    every = _all_samples(c, samples)
    eps = d["percentile_relative_error"]
    assert eps == 2.0 ** -11
    for name, v in (("vibration", np.max(every["vibration"], axis=1)), ("position_error", np.abs(every["position_error"])),
                    ("velocity_error", np.abs(every["velocity_error"]))):
        s = d["statistics"][name]
        assert s["worst"] == np.max(v) and s["worst_sample"] == int(np.argmax(v)), name
        exact = np.percentile(v, montecarlo.PERCENTILES)
        got = np.array([s["p50"], s["p99"], s["p99_73"]])
        assert np.all(np.abs(got - exact) <= eps * exact), (name, got, exact)
    assert d["pulses_below_min_on_time"] == int(np.sum(every["shortest_on"] < schedule.timing.min_on_time))
    assert d["gaps_below_min_off_time"] == int(np.sum(every["shortest_off"] < schedule.timing.min_off_time))
    assert sum(d["histogram"]["counts"]) == samples


def _write_spec(tmp_path, dispersion):
    text = (EXAMPLES / "paper_case1_robust.toml").read_text() + "\n[dispersion]\n" + dispersion + "\n"
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("line, key", [
    ("thrust_scale = [1.1, 0.9]", "dispersion.thrust_scale"),
    ("thrust_scale = [0.01, 1.0]", "dispersion.thrust_scale[0]"),
    ("open_delay_error = [-0.005, 0.0]", "dispersion.open_delay_error"),  # below -timing.open_delay
    ("jitter = [0.0]", "dispersion.jitter"),
    ("damping_distribution = 'gauss'", "dispersion.damping_distribution"),
    ("seed = -1", "dispersion.seed"),
    ("samples = 10", "dispersion.samples"),
])
def test_a_bad_dispersion_exits_2_naming_the_key(tmp_path, capsys, line, key):
    out = tmp_path / "result.json"
    assert cli.main(["montecarlo", str(_write_spec(tmp_path, line)), "--samples", "10", "--scheduler", IN_PROCESS,
                     "-o", str(out)]) == 2
    assert f"spec error: {key}:" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("samples", ["0", "-3", "many"])
def test_a_bad_sample_count_exits_2(capsys, samples):
    with pytest.raises(SystemExit) as e:
        cli.main(["montecarlo", str(EXAMPLES / "paper_case1_robust.toml"), "--samples", samples])
    assert e.value.code == 2
    assert "--samples" in capsys.readouterr().err


def test_montecarlo_command_repeats_with_its_seed_and_writes_the_figure(tmp_path):
    spec = _write_spec(tmp_path, "seed = 11")
    a, b, figure = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "mc.png"
    args = ["--samples", "5000", "--scheduler", IN_PROCESS, "--no-progress", "--json"]
    assert cli.main(["montecarlo", str(spec), *args, "-o", str(a), "--plot", str(figure)]) == 0
    assert cli.main(["montecarlo", str(spec), *args, "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()
    result = json.loads(a.read_text())
    assert result["seed"] == 11 and result["samples"] == 5000
    assert set(result["dispersion"]) == {"seed", *QUANTITIES}
    assert set(result["statistics"]["vibration"]) == {"p50", "p99", "p99_73", "worst", "worst_sample"}
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    other = tmp_path / "c.json"
    assert cli.main(["montecarlo", str(_write_spec(tmp_path, "seed = 12")), *args, "-o", str(other)]) == 0
    assert json.loads(other.read_text())["statistics"] != result["statistics"]


def test_a_delay_the_default_errors_would_make_negative_is_zero():
    doc = _doc("paper_case1_robust.toml")
    doc = {**doc, "timing": {**doc["timing"], "open_delay": 0.0, "close_delay": 0.0}}
    spec, schedule, c = _campaign(doc, {})  # the default error ranges reach below -timing.open_delay = 0
    draws = spec.dispersion.draw_block(0, c.counts())
    assert np.min(draws["open_delay_error"]) < 0
    b = montecarlo.evaluate_block(c, 0, 20)
    for j in range(20):
        plant, times, levels = _dispersed_sample(spec, schedule, draws, j)
        np.testing.assert_allclose(b.vibration[j] * abs(plant.rigid_target),
                                   response.residual_amplitude(plant, times, levels), rtol=1e-8, atol=1e-12)


def test_defaults_apply_without_a_dispersion_section():
    spec = parse(_doc("paper_case1_robust.toml"))
    d = spec.dispersion
    assert d.seed == 0
    for name, (_, _, default, dist, _) in QUANTITIES.items():
        assert [d[name].lo, d[name].hi] == default and d[name].distribution == dist


def test_cos_sin_from_one_tangent_equal_libm_to_rounding():
    """Against numpy's cos and sin (libm): small phases, the pole of tan(x / 2) at pi, and large phases."""
    x = np.concatenate([np.random.default_rng(3).uniform(-lim, lim, 200000) for lim in (1e-3, 1.0, 10.0, 1e5)]
                       + [np.array([0.0, np.pi, -np.pi, np.nextafter(np.pi, 0.0), 2 * np.pi, 1e-300])])
    c, s = montecarlo.cos_sin(x)
    assert np.max(np.abs(c - np.cos(x))) <= 4.5e-16
    assert np.max(np.abs(s - np.sin(x))) <= 4.5e-16


def test_memory_does_not_grow_with_the_sample_count():
    """Ten times the samples, the same peak: no sample is kept (10^9 of them kept would take 81 GiB)."""
    import tracemalloc

    spec, schedule, c = _campaign(_doc("paper_case1_robust.toml"), WIDE)

    def peak(samples):
        with Engine(IN_PROCESS) as engine:
            tracemalloc.start()
            result = montecarlo.run(c, samples, engine)
            peak_bytes = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
        assert result.samples == samples
        return peak_bytes

    small, large = peak(16 * BLOCK), peak(160 * BLOCK)
    assert large < small + 1_000_000, (small, large)  # 590,000 more samples kept would be 28 MB more

"""Fly a quantized table in Basilisk and compare the end state with the exact response.

docs/fly.md states the model; in short:

* Realization. Basilisk's hub translates along its x axis and carries one
  linearTranslationOneDOFStateEffector per excited flexible mode: a body of
  mass m_i on a spring k_i (and damper c_i) along x. Such a hub-and-bodies
  system has, for a force on the hub, the modal model

      x / F = r^2 / s^2 + sum_j g_j^2 / (s^2 + w_j^2)

  and every such driving-point function (the one of input 1, the positive
  jets, with gains r and g_j) has exactly one realization (Foster's form of
  the hub's dynamic mass): the hub-fixed frequencies W_i^2 are the N roots of
  f(l) = r^2 - l sum_j g_j^2 / (w_j^2 - l), one in each (w_{i-1}^2, w_i^2);
  m_i = 1 / (W_i^2 sum_j g_j^2 w_j^2 / (w_j^2 - W_i^2)^2), k_i = m_i W_i^2,
  and the hub has the rest of the total mass 1 / r^2. The modes of that
  model are checked against the spec's (frequencies and gains).
* Every other input must act at one point of it: the hub, or one body (the
  negative jet of a one-sided pair on the second of two bodies); its thrusters
  are attached there (a thruster set added to the body's dynamic effectors).
* The table's ticks and jet masks (the schedule `generate` ships) become
  thruster on-time commands (THRArrayOnTimeCmdMsg), each written at the
  moment the valve's thrust starts or stops: a command at tick k acts
  open_delay (close_delay) later. Time 0 is the first thrust, as for the
  exact response of the same valve input (quantize.physical_input).
* The end state is read back from Basilisk (the hub's position and velocity,
  each body's deflection and its rate), turned into modal coordinates of the
  realization, and compared with response.state_at of the same plant.

Basilisk is imported only when a flight starts (`jetshape[basilisk]`).
"""
from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from ..schedule import quantize
from ..model import response
from ..util.atomic import write_atomic
from ..util.errors import SpecError
from ..model.plant import Plant
from ..schedule.quantize import Schedule
from ..model.spec import Spec

SCHEMA = "jetshape.fly/1"
# A gain below this fraction of the input's largest leaves the mode unflown (unexcited).
GAIN_RTOL = 1e-12
# The realization must reproduce the spec's frequencies and gains to this relative error.
MATCH_RTOL = 1e-7
# Integration step: at most this, and at most this fraction of the fastest mode's period.
MAX_STEP = 1e-3
STEP_PER_PERIOD = 0.01
# After the last valve closes the flight coasts this many periods of the slowest mode.
COAST_PERIODS = 2.0
PLOT_SAMPLES = 600
NANO = 1_000_000_000


@dataclass(frozen=True)
class Realization:
    """Hub + spring-mass bodies whose modal model is the plant's (excited modes only)."""

    hub_mass: float
    masses: np.ndarray  # (N,) kg
    stiffness: np.ndarray  # (N,) N/m
    damping: np.ndarray  # (N,) N s/m
    modes: np.ndarray  # (N,) indices of the plant's flexible modes that are flown
    shapes: np.ndarray  # (1 + N, 1 + N): coordinates (x, rho_1..rho_N) of each mode, mass-normalised
    stations: tuple[int, ...]  # per input: 0 the hub, i body i
    forces: tuple[float, ...]  # per input: hub-frame force along x at level +1, N

    @property
    def mass_matrix(self) -> np.ndarray:
        return _mass_matrix(self.hub_mass, self.masses)


def _mass_matrix(hub_mass: float, masses: np.ndarray) -> np.ndarray:
    """M of the coordinates (x, rho_1..rho_N): kinetic energy m_h x'^2 / 2 + sum m_i (x' + rho_i')^2 / 2."""
    n = masses.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[0, 0] = hub_mass + float(np.sum(masses))
    m[0, 1:] = m[1:, 0] = masses
    m[1:, 1:] = np.diag(masses)
    return m


# --------------------------------------------------------------- realization


def _hub_fixed(r: float, omega: np.ndarray, g: np.ndarray) -> np.ndarray:
    """W_i^2: the roots of f, one in each interval between the squared frequencies."""
    lam = omega**2
    scale = float(lam[-1])

    def p(x):  # f(x) times prod(w_j^2 - x), scaled: no poles, the same roots
        x *= scale
        terms = [np.prod(np.delete(lam - x, j)) for j in range(lam.shape[0])]
        return (r * r * np.prod(lam - x) - x * float(np.dot(g * g, terms))) / scale ** lam.shape[0]

    edges = np.concatenate([[0.0], lam / scale])
    return np.array([scipy.optimize.brentq(p, a, b, xtol=1e-15, rtol=1e-14) * scale for a, b in zip(edges, edges[1:])])


def _station_rows(shapes: np.ndarray) -> np.ndarray:
    """Modal row of each point: the hub (x), then each body's absolute position (x + rho_i)."""
    return np.vstack([shapes[0], shapes[0] + shapes[1:]])


def realize(plant: Plant) -> Realization:
    """The hub + bodies model of the plant (module docstring); SpecError when there is none."""
    b = np.column_stack([plant.rigid_gain, plant.flex_gain.T]).T  # (1 + n_flex, n_inputs)
    scale = np.max(np.abs(b), axis=0)
    flown = np.flatnonzero(np.any(np.abs(plant.flex_gain) > GAIN_RTOL * scale, axis=1))
    r, g, omega = float(b[0, 0]), plant.flex_gain[flown, 0], plant.omega[flown]
    if np.any(np.abs(g) <= GAIN_RTOL * scale[0]):
        raise SpecError("actuator", "fly: the positive jets leave a flexible mode unexcited that another jet excites; "
                                    "Basilisk's hub + spring-mass model needs the positive jets to excite every mode")
    if flown.shape[0] > 1 and np.any(plant.zeta[flown] > 0):
        raise SpecError("plant.zeta", "fly: damped plants with more than one flexible mode are not flown (a damper "
                                      "per body is modal damping only for a single mode)")
    wh2 = _hub_fixed(r, omega, g) if flown.shape[0] else np.zeros(0)
    masses = np.array([1.0 / (w2 * np.sum(g * g * omega**2 / (omega**2 - w2) ** 2)) for w2 in wh2])
    hub_mass = 1.0 / (r * r) - float(np.sum(masses))
    stiffness = masses * wh2
    lam, shapes = scipy.linalg.eigh(np.diag(np.concatenate([[0.0], stiffness])), _mass_matrix(hub_mass, masses))
    b = b[np.concatenate([[0], flown + 1])]  # the rigid mode and the flown ones
    shapes = shapes * np.where(np.sign(shapes[0]) == np.sign(b[:, 0]), 1.0, -1.0)  # the spec's mode signs
    _check_match(np.sqrt(np.abs(lam[1:])), omega, shapes[0], b[:, 0])
    if flown.shape[0] == 1:
        damping = np.array([2.0 * plant.zeta[flown[0]] * omega[0] / shapes[1, 1] ** 2])
    else:
        damping = np.zeros_like(masses)
    stations, forces = _stations(b, _station_rows(shapes))
    return Realization(hub_mass, masses, stiffness, damping, flown, shapes, stations, forces)


def _check_match(omega_real, omega, hub_row, gains) -> None:
    if not (np.allclose(omega_real, omega, rtol=MATCH_RTOL, atol=0.0)
            and np.allclose(hub_row, gains, rtol=MATCH_RTOL, atol=MATCH_RTOL * float(np.max(np.abs(gains))))):
        raise SpecError("plant", "fly: the hub + spring-mass realization does not reproduce the modal model "
                                 f"(frequencies {omega_real.tolist()} for {omega.tolist()})")


def _stations(b: np.ndarray, rows: np.ndarray) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """Per input, the point it acts at and its force there: b[:, k] = force * rows[station]."""
    stations, forces = [], []
    for k in range(b.shape[1]):
        for s, row in enumerate(rows):
            force = float(b[0, k] / row[0])
            if np.allclose(b[:, k], force * row, rtol=0.0, atol=MATCH_RTOL * float(np.max(np.abs(b[:, k])))):
                stations.append(s)
                forces.append(force)
                break
        else:
            raise SpecError("actuator", f"fly: input {k + 1} acts at no single point of the hub + spring-mass model "
                                        "(its modal gains are those of neither the hub nor a body)")
    return tuple(stations), tuple(forces)


# ------------------------------------------------------------------- valves


@dataclass(frozen=True)
class Pulse:
    jet: int  # index into spec.jets.jets
    start: float  # s from the first thrust
    end: float


def pulses(schedule: Schedule) -> list[Pulse]:
    """Each jet's thrust intervals: its mask bit's on-ticks moved by the valve delays."""
    out = []
    for j, jet in enumerate(schedule.jets.jets):
        on = None
        for tick, mask in zip(schedule.ticks, schedule.masks):
            lit = bool(mask >> jet.bit & 1)
            if lit and on is None:
                on = tick
            elif not lit and on is not None:
                out.append(Pulse(j, quantize.physical_time(on, True, schedule.timing),
                                 quantize.physical_time(tick, False, schedule.timing)))
                on = None
    return out


def _nanos(t: float) -> int:
    return int(round(t * NANO))


def integration_step(events_ns: list[int], limit: float) -> int:
    """The longest step (ns) of at most `limit` s on which every valve event falls."""
    grid = math.gcd(*events_ns) if any(events_ns) else _nanos(limit)
    n = max(1, math.ceil(grid / _nanos(limit)))
    while grid % n:
        n += 1
    step = grid // n
    if step < 1000:
        raise SpecError("timing", "fly: the tick and the valve delays are not whole multiples of 1 us")
    return step


# -------------------------------------------------------------------- flight


@dataclass(frozen=True)
class Flight:
    plant: Plant  # the flown (possibly mistuned) plant
    realization: Realization
    frequency_scale: float
    step: float  # s
    times: np.ndarray  # sample times, s from the first thrust
    modal: np.ndarray  # (len(times), 1 + N): Basilisk's modal coordinates
    modal_rate: np.ndarray
    exact: np.ndarray  # the same from response.state_at
    exact_rate: np.ndarray
    pulses: tuple[Pulse, ...]


def _thruster(td, direction: float, thrust: float):
    c = td.THRSimConfig()
    c.thrLoc_B = [[0.0], [0.0], [0.0]]
    c.thrDir_B = [[direction], [0.0], [0.0]]
    c.MaxThrust = thrust
    c.steadyIsp = 0.0
    c.MinOnTime = 0.0
    return c


class _Scenario:
    """The Basilisk simulation of one realization, its thruster sets and their command messages."""

    def __init__(self, real: Realization, schedule: Schedule, step_ns: int):
        from Basilisk.architecture import messaging
        from Basilisk.simulation import linearTranslationOneDOFStateEffector as lt
        from Basilisk.simulation import spacecraft, svIntegrators
        from Basilisk.simulation import thrusterDynamicEffector as td
        from Basilisk.utilities import SimulationBaseClass

        self.sim = SimulationBaseClass.SimBaseClass()
        self.sim.CreateNewProcess("jetshape").addTask(self.sim.CreateNewTask("dynamics", step_ns))
        total = real.hub_mass + float(np.sum(real.masses))
        self.sc = spacecraft.Spacecraft()
        self.sc.hub.mHub = real.hub_mass
        self.sc.hub.IHubPntBc_B = (np.eye(3) * total).tolist()  # no torque ever acts: any inertia
        # RK4 by name, not by default: the tests' tolerance is its error bound (docs/fly.md).
        self.integrator = svIntegrators.svIntegratorRK4(self.sc)
        self.sc.setIntegrator(self.integrator)
        self.bodies = []
        for m, k, c in zip(real.masses, real.stiffness, real.damping):
            body = lt.LinearTranslationOneDOFStateEffector()
            body.setMass(float(m))
            body.setK(float(k))
            body.setC(float(c))
            body.setFHat_B([[1.0], [0.0], [0.0]])
            body.setIPntFc_F((np.eye(3) * float(m)).tolist())
            self.sc.addStateEffector(body)
            self.bodies.append(body)
        self.sets = {}  # station -> (effector, message, payload, [jet indices])
        for j, jet in enumerate(schedule.jets.jets):
            station = real.stations[jet.input]
            if station not in self.sets:
                self.sets[station] = (td.ThrusterDynamicEffector(), messaging.THRArrayOnTimeCmdMsg(),
                                      messaging.THRArrayOnTimeCmdMsgPayload(), [])
            effector, _, _, jets = self.sets[station]
            same_side = sum(1 for other in schedule.jets.jets if other.side == jet.side)
            force = real.forces[jet.input] * jet.side  # a negative jet realises level -1
            config = _thruster(td, math.copysign(1.0, force), abs(force) / same_side)
            if station == 0:
                effector.addThruster(config)
            else:
                effector.addThruster(config, self.bodies[station - 1].translatingBodyConfigLogOutMsg)
            jets.append(j)
        for station, (effector, msg, payload, jets) in self.sets.items():
            payload.OnTimeRequest = [0.0] * len(jets)
            msg.write(payload)
            effector.cmdsInMsg.subscribeTo(msg)
            if station == 0:
                self.sc.addDynamicEffector(effector)
            else:
                self.bodies[station - 1].addDynamicEffector(effector)
            self.sim.AddModelToTask("dynamics", effector)
        self.sim.AddModelToTask("dynamics", self.sc)
        self.sim.InitializeSimulation()

    def run_to(self, t_ns: int) -> None:
        self.sim.ConfigureStopTime(t_ns)
        self.sim.ExecuteSimulation()

    def command(self, now_ns: int, pulses: list[Pulse]) -> None:
        """Each thruster's on-time from now: the rest of its pulse, or 0 (on the ns clock events are exact)."""
        for effector, msg, payload, jets in self.sets.values():
            payload.OnTimeRequest = [next(((_nanos(p.end) - now_ns) / NANO for p in pulses
                                           if p.jet == j and _nanos(p.start) <= now_ns < _nanos(p.end)), 0.0)
                                     for j in jets]
            msg.write(payload, now_ns)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q') in the coordinates (x, rho_1..rho_N)."""
        hub = self.sc.dynManager
        x = hub.getStateObject(self.sc.hub.nameOfHubPosition).getState()[0][0]
        v = hub.getStateObject(self.sc.hub.nameOfHubVelocity).getState()[0][0]
        rho = [b.effProps.rEff_CB_B[0][0] for b in self.bodies]
        rho_dot = [b.effProps.rEffPrime_CB_B[0][0] for b in self.bodies]
        return np.array([x, *rho]), np.array([v, *rho_dot])


def fly(spec: Spec, schedule: Schedule, frequency_scale: float = 1.0, max_step: float | None = None) -> Flight:
    """Fly `schedule` (quantized from spec's solution) on the spec's plant with its frequencies scaled."""
    plant = spec.plant.with_frequency_scale(frequency_scale)
    real = realize(plant)
    flown = pulses(schedule)
    events = sorted({t for p in flown for t in (p.start, p.end)})
    omega_max = float(np.max(plant.omega[real.modes], initial=0.0))
    limit = MAX_STEP if max_step is None else max_step
    if omega_max > 0:
        limit = min(limit, STEP_PER_PERIOD * 2.0 * math.pi / omega_max)
    step_ns = integration_step([_nanos(t) for t in events], limit)
    slowest = float(np.min(plant.omega[real.modes], initial=math.inf))
    coast = COAST_PERIODS * 2.0 * math.pi / slowest if math.isfinite(slowest) else 0.0
    t_end_ns = (_nanos(events[-1] + coast) // step_ns + 1) * step_ns
    samples = {int(n) // step_ns * step_ns for n in np.linspace(0, t_end_ns, PLOT_SAMPLES)} | {t_end_ns}
    event_ns = {_nanos(t) for t in events}
    stops = sorted(samples | event_ns)
    scenario = _Scenario(real, schedule, step_ns)
    times, q, q_dot = [], [], []
    for stop in stops:
        # The commands of time 0 go in before the first step: written after it, Basilisk never fired them.
        if stop > 0:
            scenario.run_to(stop)
        if stop in event_ns:
            scenario.command(stop, flown)
        if stop in samples:
            pos, vel = scenario.state()
            times.append(stop / NANO)
            q.append(pos)
            q_dot.append(vel)
    to_modal = real.shapes.T @ real.mass_matrix  # y = Phi^T M q
    times = np.array(times)
    exact = response.state_at(plant, schedule.input_times, schedule.input_levels, times)
    cols = real.modes
    return Flight(plant, real, float(frequency_scale), step_ns / NANO, times,
                  np.array(q) @ to_modal.T, np.array(q_dot) @ to_modal.T,
                  np.column_stack([exact.rigid_position, exact.y[:, cols]]),
                  np.column_stack([exact.rigid_velocity, exact.y_dot[:, cols]]), tuple(flown))


# ------------------------------------------------------------------- figures


def end_figures(flight: Flight, modal: np.ndarray, rate: np.ndarray, tf: float) -> dict:
    """Pointing error, rate and residual vibration at the end, relative to the move (as quantize.Figures)."""
    plant, d = flight.plant, abs(flight.plant.rigid_target)
    modes = flight.realization.modes
    vibration = np.zeros(plant.n_flex)
    vibration[modes] = response.modal_amplitude(plant.omega[modes], plant.zeta[modes], modal[-1, 1:], rate[-1, 1:]) / d
    out = {"position_error": float((modal[-1, 0] - plant.rigid_target) / d),
           "velocity_error": float(rate[-1, 0] * tf / d),
           "vibration": vibration.tolist()}
    if plant.shapes is not None:
        state = response.ModalState(flight.times[-1], modal[-1, 0], rate[-1, 0], _full(plant, modes, modal[-1, 1:]),
                                    _full(plant, modes, rate[-1, 1:]))
        x, v = response.physical_state(plant, state)
        target = plant.shapes[:, 0] * plant.rigid_target
        out["body_position_error"] = (x - target).tolist()
        out["body_velocity"] = v.tolist()
    return out


def _full(plant: Plant, modes: np.ndarray, values: np.ndarray) -> np.ndarray:
    y = np.zeros(plant.n_flex)
    y[modes] = values
    return y


def as_dict(spec: Spec, schedule: Schedule, flight: Flight, tf: float) -> dict:
    real = flight.realization
    basilisk = end_figures(flight, flight.modal, flight.modal_rate, tf)
    exact = end_figures(flight, flight.exact, flight.exact_rate, tf)
    return {
        "schema": SCHEMA,
        "spec": spec.source,
        "spec_sha256": spec.sha256,
        "frequency_scale": flight.frequency_scale,
        "integration_step_s": flight.step,
        "end_time_s": float(flight.times[-1]),
        "table": {"tick_rate": schedule.tick_rate, "ticks": list(schedule.ticks), "masks": list(schedule.masks)},
        "realization": {
            "hub_mass": real.hub_mass,
            "bodies": [{"mode": int(m) + 1, "mass": float(a), "stiffness": float(k), "damping": float(c)}
                       for m, a, k, c in zip(real.modes, real.masses, real.stiffness, real.damping)],
            "inputs": [{"station": "hub" if s == 0 else f"body {s}", "force": f}
                       for s, f in zip(real.stations, real.forces)],
        },
        "basilisk": basilisk,
        "exact": exact,
        "difference": {k: (np.asarray(basilisk[k]) - np.asarray(exact[k])).tolist()
                       for k in ("position_error", "velocity_error", "vibration")},
    }


def summary(result: dict) -> str:
    b, e = result["basilisk"], result["exact"]
    lines = [f"flown in Basilisk: {result['spec']}, frequencies x {result['frequency_scale']:g}, "
             f"step {result['integration_step_s'] * 1e3:g} ms, until {result['end_time_s']:.6g} s",
             "                      Basilisk      exact (jetshape)   (relative to the move)",
             f"pointing error     {b['position_error']:12.4e}   {e['position_error']:12.4e}",
             f"rate (times t_f)   {b['velocity_error']:12.4e}   {e['velocity_error']:12.4e}"]
    for i, (vb, ve) in enumerate(zip(b["vibration"], e["vibration"]), 1):
        lines.append(f"vibration mode {i:<3d} {vb:12.4e}   {ve:12.4e}")
    return "\n".join(lines) + "\n"


def plot(flight: Flight, path) -> None:
    """Rigid coordinate error and each flown mode, Basilisk against the exact response, one PNG."""
    from ..report.report import DPI, PNG_METADATA, pyplot

    plt = pyplot()
    n = flight.modal.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.4 * n), sharex=True, squeeze=False)
    d = abs(flight.plant.rigid_target)
    for i, ax in enumerate(axes[:, 0]):
        offset = flight.plant.rigid_target if i == 0 else 0.0
        ax.plot(flight.times, (flight.exact[:, i] - offset) / d, color="0.6", lw=3, label="exact (jetshape)")
        ax.plot(flight.times, (flight.modal[:, i] - offset) / d, color="C0", lw=1, label="Basilisk")
        ax.set_ylabel("rigid error" if i == 0 else f"mode {flight.realization.modes[i - 1] + 1}")
        for p in flight.pulses:
            ax.axvspan(p.start, p.end, color="C1", alpha=0.08, lw=0)
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[0, 0].set_title(f"modal coordinates relative to the move; frequencies x {flight.frequency_scale:g}; "
                         "shaded: a jet fires")
    axes[-1, 0].set_xlabel("s from the first thrust")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata=PNG_METADATA)
    plt.close(fig)
    write_atomic(path, buf.getvalue())

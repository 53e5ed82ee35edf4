"""Input-shaping baselines: impulse sequences convolved with a bang-bang input.

These are what the paper's robust bang-bang is compared against (Liu & Wie
1992, Figs. 4-5, Eq. 41). An impulse sequence (shaper) is a list of
(time, amplitude) with amplitudes summing to 1; convolving an input with it
gives a shaped input that moves the rigid body the same way and leaves less
vibration in the mode the shaper was designed for. A shaped bang-bang is no
longer ±1: its levels are sums of shifted copies (±0.5, ±0.25, ...).

Shapers for a mode (omega, zeta), with K = exp(-zeta pi / sqrt(1 - zeta^2)),
T_d/2 = pi / omega_d the damped half period (Singer & Seering 1990; Singhose,
Seering & Singer 1994):
    ZV    amplitudes (1, K) / (1 + K)                 at 0, T_d/2
    ZVD   (1, 2K, K^2) / (1 + K)^2                    at 0, T_d/2, T_d
    ZVDD  (1, 3K, 3K^2, K^3) / (1 + K)^3              at 0, T_d/2, T_d, 3T_d/2
    EI    ((1 + V)/4, (1 - V)/2, (1 + V)/4)           at 0, T/2, T   (zeta = 0)
The EI (extra-insensitive) shaper is the one of Singhose, Seering & Singer,
"Residual vibration reduction using vector diagrams to generate shaped
inputs", ASME J. Mech. Design 116 (1994), with V the vibration limit (here
5 %). Its definition, for an undamped or a damped mode alike: three
impulses, amplitudes summing to 1, whose percentage vibration (the shaped
move's residual amplitude over the unshaped move's at the same frequency,
damping ratio held fixed) is exactly V at the nominal frequency, at the top
of a hump (zero slope there), and zero at one frequency below and one above
it; the band under V then reaches past both zeros. Undamped this is the
closed form above. Damped, the paper gives only a curve fit; here the
definition itself is solved (ei_damped): the amplitudes, the two later
impulse times and the two zero frequencies are the six unknowns of its six
equations, solved by Newton continued in zeta from the undamped closed form,
which is their exact solution at zeta = 0.

Edges follow response.py: `times` (E,) from 0 to t_f, `levels` (E, n_inputs)
held from each edge on, all zero at t_f.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
import scipy.optimize

from ..model.plant import Plant
from ..model.response import sensitivity_curve

EI_VIBRATION_LIMIT = 0.05
EI_ZETA_STEP = 0.02  # continuation step of the damped EI (ei_damped)
# Edge times closer than this (relative to the move's length) are one edge:
# shifted copies of a switch that land on each other must not leave a
# zero-length interval.
MERGE_RTOL = 1e-12
# A level below this is a rounding residue of cancelling jumps, i.e. zero.
LEVEL_ATOL = 1e-12


@dataclass(frozen=True)
class Impulses:
    times: np.ndarray  # (J,) ascending, first 0
    amplitudes: np.ndarray  # (J,) summing to 1


@dataclass(frozen=True)
class Edges:
    times: np.ndarray  # (E,)
    levels: np.ndarray  # (E, n_inputs)

    @property
    def tf(self) -> float:
        return float(self.times[-1])

    @property
    def switch_count(self) -> int:
        return int(self.times.shape[0] - 2)

    @property
    def control_on_time(self) -> float:
        """Integral of |u| summed over the inputs: jet open time for ±1 levels,
        the open time an equivalent pulse-width modulation would need otherwise."""
        return float(np.sum(np.diff(self.times)[:, None] * np.abs(self.levels[:-1])))


# ---------------------------------------------------------------- shapers


def _damping_factor(omega: float, zeta: float) -> tuple[float, float]:
    """(K, half damped period) of a mode."""
    if not 0 <= zeta < 1:
        raise ValueError(f"shapers need 0 <= zeta < 1, got {zeta}")
    wd = omega * np.sqrt(1.0 - zeta * zeta)
    return float(np.exp(-zeta * np.pi / np.sqrt(1.0 - zeta * zeta))), float(np.pi / wd)


def zv_family(omega: float, zeta: float, derivatives: int) -> Impulses:
    """ZV (derivatives=0), ZVD (1), ZVDD (2), ...: the binomial expansion of ZV.

    Convolving ZV with itself n times puts an (n+1)-fold zero of the residual at
    the nominal frequency, i.e. the residual and its first n derivatives vanish.
    """
    k, half = _damping_factor(omega, zeta)
    n = derivatives + 1
    amps = np.array([comb(n, j) * k**j for j in range(n + 1)], dtype=float)
    return Impulses(np.arange(n + 1) * half, amps / amps.sum())


def zv(omega: float, zeta: float = 0.0) -> Impulses:
    return zv_family(omega, zeta, 0)


def zvd(omega: float, zeta: float = 0.0) -> Impulses:
    return zv_family(omega, zeta, 1)


def zvdd(omega: float, zeta: float = 0.0) -> Impulses:
    return zv_family(omega, zeta, 2)


def ei(omega: float, zeta: float = 0.0, vibration_limit: float = EI_VIBRATION_LIMIT) -> Impulses:
    """Extra-insensitive shaper: the closed form undamped, ei_damped otherwise (see module docstring)."""
    if not 0 < vibration_limit < 1:
        raise ValueError("the EI vibration limit must be in (0, 1)")
    if zeta != 0:
        return ei_damped(omega, zeta, vibration_limit)
    v = vibration_limit
    half = np.pi / omega
    return Impulses(np.array([0.0, half, 2 * half]), np.array([(1 + v) / 4, (1 - v) / 2, (1 + v) / 4]))


def _residual_vector(amplitudes, times, w, zeta):
    """(R, dR/dw) of sum_j A_j e^{-zeta w (t_J - t_j)} e^{i w_d t_j}, the complex residual_ratio."""
    rate = -zeta * (times[-1] - times) + 1j * np.sqrt(1.0 - zeta * zeta) * times
    terms = amplitudes * np.exp(w * rate)
    return np.sum(terms), np.sum(terms * rate)


def ei_damped(omega: float, zeta: float, vibration_limit: float = EI_VIBRATION_LIMIT) -> Impulses:
    """Three-impulse EI of a damped mode, in units where omega = 1 and then scaled.

    Unknowns A_1, A_3 (A_2 = 1 - A_1 - A_3), t_2, t_3 and the zero
    frequencies w_lo < 1 < w_hi; equations |R(1)|^2 = V^2, d|R|^2/dw (1) = 0,
    R(w_lo) = 0 and R(w_hi) = 0 (real and imaginary parts).
    """
    _damping_factor(omega, zeta)
    v = vibration_limit

    def unpack(z):
        a = np.array([z[0], 1.0 - z[0] - z[1], z[1]])
        return a, np.array([0.0, z[2], z[3]])

    def equations(z, zeta):
        a, t = unpack(z)
        r, dr = _residual_vector(a, t, 1.0, zeta)
        lo, _ = _residual_vector(a, t, z[4], zeta)
        hi, _ = _residual_vector(a, t, z[5], zeta)
        return [abs(r) ** 2 - v * v, (np.conj(r) * dr).real, lo.real, lo.imag, hi.real, hi.imag]

    zero = np.arccos(-(1 - v) / (1 + v))  # w T / 2 at the undamped zeros, T = 2 pi
    z = np.array([(1 + v) / 4, (1 + v) / 4, np.pi, 2 * np.pi, zero / np.pi, 2 - zero / np.pi])
    # Continuation in zeta from the undamped closed form: Newton's basin shrinks as zeta grows.
    with np.errstate(all="ignore"):  # a failing continuation may overflow; the check below rejects it
        for step in np.linspace(0.0, zeta, 1 + int(np.ceil(zeta / EI_ZETA_STEP)))[1:]:
            z = scipy.optimize.root(lambda y: equations(y, step), z, method="hybr", options={"xtol": 1e-14}).x
    a, t = unpack(z)
    # hybr may call a root "not making progress" once it sits on it: judge the residual.
    if not np.max(np.abs(equations(z, zeta))) <= 1e-12 or np.any(a <= 0) or not 0 < t[1] < t[2]:
        raise ValueError(f"no damped EI shaper found for zeta = {zeta} and V = {v}")
    return Impulses(t / omega, a)


SHAPERS = {"ZV": zv, "ZVD": zvd, "ZVDD": zvdd, "EI": ei}


def residual_ratio(imp: Impulses, omega, zeta: float = 0.0) -> np.ndarray:
    """|sum_j A_j e^{-zeta w (t_J - t_j)} e^{i w_d t_j}|: the shaped move's residual over the unshaped move's.

    The textbook closed form of a shaper's percentage vibration, vectorised over omega.
    """
    w = np.asarray(omega, dtype=float)[..., None]
    wd = w * np.sqrt(1.0 - zeta * zeta)
    decay = np.exp(-zeta * w * (imp.times[-1] - imp.times))
    return np.abs(np.sum(imp.amplitudes * decay * np.exp(1j * wd * imp.times), axis=-1))


def combine(a: Impulses, b: Impulses) -> Impulses:
    """The convolution of two impulse sequences (one shaper per mode, applied in series)."""
    t = (a.times[:, None] + b.times[None, :]).ravel()
    amp = (a.amplitudes[:, None] * b.amplitudes[None, :]).ravel()
    times, amps = _merge(t, amp[:, None])
    return Impulses(times, amps[:, 0])


def for_plant(plant: Plant, kind: str) -> Impulses:
    """One shaper of `kind` per excited flexible mode, convolved together."""
    make = SHAPERS[kind]
    seq = Impulses(np.zeros(1), np.ones(1))
    for i in np.flatnonzero(plant.excited()):
        seq = combine(seq, make(float(plant.omega[i]), float(plant.zeta[i])))
    return seq


# ------------------------------------------------------------- convolution


def _merge(times: np.ndarray, jumps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sort (time, jump-vector) pairs and add jumps whose times coincide."""
    order = np.argsort(times, kind="stable")
    times, jumps = times[order], jumps[order]
    tol = MERGE_RTOL * max(float(np.max(np.abs(times), initial=0.0)), 1.0)
    new_group = np.concatenate([[True], np.diff(times) > tol])
    group = np.cumsum(new_group) - 1
    out = np.zeros((int(group[-1]) + 1, jumps.shape[1]))
    np.add.at(out, group, jumps)
    return times[new_group], out


def convolve(times, levels, imp: Impulses) -> Edges:
    """Edges of sum_j A_j u(t - t_j) for the piecewise-constant u given by (times, levels).

    Works on the jumps of u (a sum of steps), so coincident shifted switches
    merge exactly instead of being looked up on the wrong side of an edge.
    """
    times = np.asarray(times, dtype=float)
    levels = np.asarray(levels, dtype=float)
    jumps = np.diff(np.vstack([np.zeros((1, levels.shape[1])), levels]), axis=0)  # (E, n)
    t = (times[:, None] + imp.times[None, :]).ravel()
    dj = (jumps[:, None, :] * imp.amplitudes[None, :, None]).reshape(-1, levels.shape[1])
    t, dj = _merge(t, dj)
    lv = np.cumsum(dj, axis=0)
    lv[np.abs(lv) < LEVEL_ATOL] = 0.0
    # Drop edges that change nothing (e.g. jumps that cancelled), keeping t = 0 and t_f.
    changed = np.concatenate([[True], np.any(lv[1:] != lv[:-1], axis=1)])
    return Edges(t[changed], lv[changed])


# ---------------------------------------------------------- rigid bang-bang


def _phase(plant: Plant, actuator: str, direction: float) -> tuple[np.ndarray, float]:
    """(level vector, |rigid acceleration|) of the strongest full-on input pushing the rigid body in `direction`."""
    # Admissible full-on levels per input: two-sided ±1; one-sided pair u1 = +1, u2 = -1.
    if actuator == "two-sided":
        choices = [(0, 1.0), (0, -1.0)]
    elif actuator == "one-sided-pair":
        choices = [(0, 1.0), (1, -1.0)]
    else:
        raise ValueError(f"unknown actuator {actuator!r}")
    best = None
    for i, level in choices:
        accel = level * float(plant.rigid_gain[i]) * direction
        if accel > 0 and (best is None or accel > best[1]):
            u = np.zeros(plant.n_inputs)
            u[i] = level
            best = (u, accel)
    if best is None:
        raise ValueError("no input pushes the rigid body in the needed direction")
    return best


def rigid_bang_bang(plant: Plant, actuator: str) -> Edges:
    """The time-optimal rest-to-rest input of the rigidized plant (one switch).

    Accelerate at a_a, then decelerate at a_d: equal peak speed v = a_a t_a = a_d t_d
    and distance D = v (t_a + t_d) / 2 give v = sqrt(2 D a_a a_d / (a_a + a_d)).
    For equal gains that is the familiar t_f = 2 sqrt(|D / phi0|), switch at t_f / 2.
    """
    d = float(plant.rigid_target)
    if d == 0:
        raise ValueError("a zero rigid move needs no input")
    u_acc, a_acc = _phase(plant, actuator, np.sign(d))
    u_dec, a_dec = _phase(plant, actuator, -np.sign(d))
    v = np.sqrt(2 * abs(d) * a_acc * a_dec / (a_acc + a_dec))
    t_a, t_d = v / a_acc, v / a_dec
    return Edges(np.array([0.0, t_a, t_a + t_d]), np.vstack([u_acc, u_dec, np.zeros(plant.n_inputs)]))


def shaped_bang_bang(plant: Plant, actuator: str, kind: str) -> Edges:
    """The rigid bang-bang convolved with one `kind` shaper per excited flexible mode."""
    bb = rigid_bang_bang(plant, actuator)
    return convolve(bb.times, bb.levels, for_plant(plant, kind))


def preshaped(plant: Plant, times, levels, kind: str = "ZV") -> Edges:
    """Any input (e.g. the time-optimal bang-bang) convolved with shapers: Eq. (41) is ZV on the time-optimal."""
    return convolve(times, levels, for_plant(plant, kind))


# ------------------------------------------------------- insensitivity measure
#
# Residual-vibration ratio (the input-shaping convention, docs/report.md): at a
# frequency scale r (every flexible frequency times r), the residual amplitude
# an input leaves in a mode divided by the residual amplitude the unshaped
# rigid bang-bang leaves in that mode at the same r; the worst excited mode
# counts. For a shaped bang-bang this is exactly the shaper's own percentage
# vibration |sum A_j e^{i r w t_j}|, independent of the move, which is why it
# is the convention shaper insensitivities are quoted in (a fixed reference at
# r = 1 would tilt the EI shaper's flat top over the limit on one side).

VIBRATION_LIMIT = 0.05
# The EI shaper touches the limit at r = 1 by design; rounding must not split
# its band in two.
LIMIT_RTOL = 1e-9
# A reference residual below this fraction of its largest value over the
# curve means the unshaped move itself leaves no vibration there: the ratio is
# undefined (NaN) and counts as over the limit.
REFERENCE_RTOL = 1e-9
SCAN_STEP = 0.002  # frequency-ratio step of the outward scan before bisection
SCAN_RANGE = (0.05, 5.0)


def vibration_ratio(plant: Plant, actuator: str, times, levels, scales) -> np.ndarray:
    """(len(scales),) worst-mode residual ratio against the unshaped rigid bang-bang (see above)."""
    excited = plant.excited()
    if not np.any(excited):
        return np.zeros(np.atleast_1d(scales).shape[0])
    bb = rigid_bang_bang(plant, actuator)
    num = sensitivity_curve(plant, times, levels, scales)[:, excited]
    den = sensitivity_curve(plant, bb.times, bb.levels, scales)[:, excited]
    floor = REFERENCE_RTOL * max(float(np.max(den)), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(den > floor, num / np.where(den > floor, den, 1.0), np.nan)
    return np.max(ratio, axis=1)


@dataclass(frozen=True)
class Band:
    low: float  # frequency ratio where the ratio first exceeds the limit below 1
    high: float  # ... and above 1
    limit: float

    @property
    def width(self) -> float:
        return self.high - self.low


def insensitivity(plant: Plant, actuator: str, times, levels, limit: float = VIBRATION_LIMIT) -> Band:
    """The frequency-ratio interval around 1 where the residual ratio stays <= limit.

    Scans outward from r = 1 in SCAN_STEP steps, then bisects each end to
    1e-10. Width 0 (low = high = 1) if the input is over the limit at r = 1.
    """

    def ok(r):
        v = vibration_ratio(plant, actuator, times, levels, np.atleast_1d(r))
        return np.isfinite(v) & (v <= limit * (1 + LIMIT_RTOL))

    if not ok(1.0)[0]:
        return Band(1.0, 1.0, limit)

    def edge(direction: float, stop: float) -> float:
        n = int(np.ceil(abs(stop - 1.0) / SCAN_STEP))
        grid = 1.0 + direction * SCAN_STEP * np.arange(1, n + 1)
        bad = np.flatnonzero(~ok(grid))
        if bad.size == 0:
            return float(grid[-1])  # under the limit over the whole scan range
        inside = 1.0 if bad[0] == 0 else float(grid[bad[0] - 1])
        outside = float(grid[bad[0]])
        while abs(outside - inside) > 1e-10:
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if ok(mid)[0] else (inside, mid)
        return inside

    return Band(edge(-1.0, SCAN_RANGE[0]), edge(1.0, SCAN_RANGE[1]), limit)

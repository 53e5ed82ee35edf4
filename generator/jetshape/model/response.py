"""Exact response of a plant to a piecewise-constant input (docs/design.md "Exact response").

Between two edges every input is constant, so each modal equation

    rigid:     y0''                          = a      (a = rigid_gain . u)
    flexible:  yi'' + 2 zeta w yi' + w^2 yi  = b_i    (b = flex_gain @ u)

has a closed-form solution. The state is carried from edge to edge with that
exact transition; no ODE integrator is involved, so the only errors are
floating-point rounding.

An input is given as edges: `times` (E,) strictly increasing from 0 and
`levels` (E, n_inputs), `levels[e]` holding from `times[e]` until `times[e+1]`;
the last edge is t_f, where every level is 0 (the input stays off afterwards).
The plant is at rest at 0 for t <= 0.

Damping: undamped (zeta = 0) and underdamped (0 < zeta < 1) modes are exact;
zeta >= 1 raises NotImplementedError (no jetshape problem needs it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .plant import Plant


@dataclass(frozen=True)
class ModalState:
    """Modal state at time(s) t.

    For a scalar t: t, rigid_position and rigid_velocity are floats, y and y_dot
    are (n_flex,). For an array of m times: t, rigid_* are (m,), y and y_dot
    are (m, n_flex).
    """

    t: float | np.ndarray
    rigid_position: float | np.ndarray
    rigid_velocity: float | np.ndarray
    y: np.ndarray
    y_dot: np.ndarray


# ---------------------------------------------------------------- input checks


def _check_edges(plant: Plant, times, levels) -> tuple[np.ndarray, np.ndarray]:
    times = np.asarray(times, dtype=float)
    levels = np.asarray(levels, dtype=float)
    if levels.ndim == 1 and plant.n_inputs == 1:
        levels = levels[:, None]
    if times.ndim != 1 or times.shape[0] < 1:
        raise ValueError("times must be a non-empty 1-D array of edge times")
    if levels.shape != (times.shape[0], plant.n_inputs):
        raise ValueError(
            f"levels must have shape (len(times), n_inputs) = ({times.shape[0]}, {plant.n_inputs}), "
            f"got {levels.shape}"
        )
    if times[0] != 0.0:
        raise ValueError(f"the first edge must be at t = 0, got {times[0]!r}")
    if np.any(np.diff(times) <= 0):
        raise ValueError("edge times must be strictly increasing")
    if np.any(levels[-1] != 0):
        raise ValueError("the last edge (t_f) must switch every input off (all levels 0)")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(levels))):
        raise ValueError("edge times and levels must be finite")
    return times, levels


def _check_damping(zeta: np.ndarray) -> None:
    if np.any(zeta < 0):
        raise ValueError("damping ratios must be >= 0")
    if np.any(zeta >= 1):
        raise NotImplementedError(
            "exact response handles undamped and underdamped modes (0 <= zeta < 1) only; "
            f"got zeta = {zeta[zeta >= 1].tolist()}"
        )


# ------------------------------------------------------ closed-form transitions


def _flex_step(omega, zeta, y0, v0, b, h):
    """Exact state of y'' + 2 zeta w y' + w^2 y = b after time h from (y0, v0).

    Works elementwise (broadcasting) over modes and times. With
    sigma = zeta w, wd = w sqrt(1 - zeta^2), C = cos(wd h), S = sin(wd h)/wd:
        y(h) = e^{-sigma h} [y0 (C + sigma S) + v0 S] + (b/w^2) F
        v(h) = e^{-sigma h} [v0 (C - sigma S) - w^2 y0 S] + b e^{-sigma h} S
    where F = 1 - e^{-sigma h}(C + sigma S) is the step response from rest.
    """
    sigma = zeta * omega
    wd = omega * np.sqrt(1.0 - zeta * zeta)
    decay = np.exp(-sigma * h)
    c = np.cos(wd * h)
    s = np.sin(wd * h) / wd
    # F written without the cancellation of "1 - cos" for small wd h:
    # 1 - cos x = 2 sin^2(x/2) and 1 - e^{-x} = -expm1(-x). For zeta = 0 this is
    # exactly 2 sin^2(w h / 2).
    step = -np.expm1(-sigma * h) + decay * (2.0 * np.sin(0.5 * wd * h) ** 2 - sigma * s)
    y = decay * (y0 * (c + sigma * s) + v0 * s) + (b / (omega * omega)) * step
    v = decay * (v0 * (c - sigma * s) - omega * omega * y0 * s + b * s)
    return y, v


def _rigid_step(p0, v0, a, h):
    """Exact state of y0'' = a after time h from (p0, v0)."""
    return p0 + h * (v0 + 0.5 * a * h), v0 + a * h


# ------------------------------------------------------------ edge accumulation


def _flex_at_edges(omega, zeta, gain, times, levels):
    """Flexible state (y, y') at every edge, shape (E, n_modes) each.

    Modes are whatever columns omega/zeta/gain describe, so callers can stack
    several frequency-scaled copies of a plant and propagate them in one pass.
    """
    _check_damping(zeta)
    force = levels @ gain.T  # (E, n_modes): modal force on each interval
    y = np.zeros((times.shape[0], omega.shape[0]))
    v = np.zeros_like(y)
    for e in range(times.shape[0] - 1):
        y[e + 1], v[e + 1] = _flex_step(omega, zeta, y[e], v[e], force[e], times[e + 1] - times[e])
    return y, v


def _rigid_at_edges(rigid_gain, times, levels):
    accel = levels @ rigid_gain  # (E,)
    p = np.zeros(times.shape[0])
    v = np.zeros_like(p)
    for e in range(times.shape[0] - 1):
        p[e + 1], v[e + 1] = _rigid_step(p[e], v[e], accel[e], times[e + 1] - times[e])
    return p, v


# ------------------------------------------------------------------ public API


def state_at(plant: Plant, times, levels, t) -> ModalState:
    """Exact modal state at time t (scalar or array; any t, before 0 and after t_f too)."""
    times, levels = _check_edges(plant, times, levels)
    t_arr = np.atleast_1d(np.asarray(t, dtype=float))
    if t_arr.ndim != 1:
        raise ValueError("t must be a scalar or a 1-D array")

    yf, vf = _flex_at_edges(plant.omega, plant.zeta, plant.flex_gain, times, levels)
    p, pv = _rigid_at_edges(plant.rigid_gain, times, levels)

    # Propagate from the last edge at or before each t with that interval's level
    # (after t_f that is the zero level). Before 0 the plant is at rest: clamping
    # h to 0 returns the edge-0 state, which is rest.
    k = np.clip(np.searchsorted(times, t_arr, side="right") - 1, 0, None)
    h = np.maximum(t_arr - times[k], 0.0)
    force = levels[k] @ plant.flex_gain.T  # (m, n_flex)
    accel = levels[k] @ plant.rigid_gain  # (m,)
    y, y_dot = _flex_step(plant.omega, plant.zeta, yf[k], vf[k], force, h[:, None])
    rp, rv = _rigid_step(p[k], pv[k], accel, h)

    if np.ndim(t) == 0:
        return ModalState(float(t_arr[0]), float(rp[0]), float(rv[0]), y[0], y_dot[0])
    return ModalState(t_arr, rp, rv, y, y_dot)


def final_state(plant: Plant, times, levels) -> ModalState:
    """Exact modal state at t_f (the last edge)."""
    times, levels = _check_edges(plant, times, levels)
    return state_at(plant, times, levels, float(times[-1]))


def modal_amplitude(omega, zeta, y, v):
    """Envelope amplitude of the free response starting from (y, v).

    Free response: y(tau) = A e^{-sigma tau} cos(wd tau - phase), with
    A = sqrt(y^2 + ((v + sigma y)/wd)^2); for zeta = 0, sqrt(y^2 + (v/w)^2).
    """
    sigma = zeta * omega
    wd = omega * np.sqrt(1.0 - zeta * zeta)
    return np.hypot(y, (v + sigma * y) / wd)


def residual_amplitude(plant: Plant, times, levels) -> np.ndarray:
    """(n_flex,) amplitude of each mode's free vibration after t_f.

    The input is off after t_f, so mode i vibrates freely:
        y_i(t_f + tau) = A_i e^{-zeta w tau} cos(w_d tau - phase_i),
    and A_i = sqrt(y^2 + ((y' + zeta w y)/w_d)^2) at t_f, w_d = w sqrt(1 - zeta^2),
    is returned: the amplitude of the decaying envelope at t_f, in modal units.
    For an undamped mode it is sqrt(y^2 + (y'/w)^2), constant for all later time.
    """
    times, levels = _check_edges(plant, times, levels)
    y, v = _flex_at_edges(plant.omega, plant.zeta, plant.flex_gain, times, levels)
    return modal_amplitude(plant.omega, plant.zeta, y[-1], v[-1])


def relative_to_move(plant: Plant, amplitude):
    """Modal residual amplitudes as jetshape reports vibration everywhere: divided by |rigid move|.

    The one normalisation of "residual vibration" (docs/design.md "Residual
    vibration"): solve's checks, the quantized schedule's figures and limits,
    the report and the Monte Carlo campaign all divide through here.
    """
    return np.asarray(amplitude, dtype=float) / abs(plant.rigid_target)


def residual_vibration(plant: Plant, times, levels, scales=None) -> np.ndarray:
    """Residual vibration of each flexible mode relative to the move: (n_flex,) at the nominal
    frequencies, or (len(scales), n_flex) with every frequency times each scale."""
    if scales is None:
        return relative_to_move(plant, residual_amplitude(plant, times, levels))
    return relative_to_move(plant, sensitivity_curve(plant, times, levels, scales))


def physical_state(plant: Plant, state: ModalState) -> tuple[np.ndarray, np.ndarray]:
    """(x, x') body positions and velocities, x = shapes @ [y0, y1..]; (n_bodies,) or (m, n_bodies)."""
    if plant.shapes is None:
        raise ValueError("physical_state needs a physical plant (chain or matrices); modal plants have no shapes")
    q = np.concatenate([np.asarray(state.rigid_position, dtype=float)[..., None], state.y], axis=-1)
    q_dot = np.concatenate([np.asarray(state.rigid_velocity, dtype=float)[..., None], state.y_dot], axis=-1)
    return q @ plant.shapes.T, q_dot @ plant.shapes.T


def sensitivity_curve(plant: Plant, times, levels, scales) -> np.ndarray:
    """(len(scales), n_flex) residual amplitudes with every flexible frequency times each scale.

    Row j equals residual_amplitude(plant.with_frequency_scale(scales[j]), ...):
    gains and damping ratios stay, only the frequencies change.
    """
    times, levels = _check_edges(plant, times, levels)
    scales = np.atleast_1d(np.asarray(scales, dtype=float))
    if scales.ndim != 1 or np.any(~(scales > 0)) or not np.all(np.isfinite(scales)):
        raise ValueError("scales must be a 1-D array of positive, finite frequency scales")
    n_s, n_f = scales.shape[0], plant.n_flex
    # Stack every scaled copy of the modes side by side and propagate them at once.
    omega = (scales[:, None] * plant.omega[None, :]).ravel()
    zeta = np.tile(plant.zeta, n_s)
    gain = np.tile(plant.flex_gain, (n_s, 1))
    y, v = _flex_at_edges(omega, zeta, gain, times, levels)
    return modal_amplitude(omega, zeta, y[-1], v[-1]).reshape(n_s, n_f)


def stiffness_sensitivity_curve(plant: Plant, times, levels, stiffness_scales) -> np.ndarray:
    """(len(stiffness_scales), n_flex) residual amplitudes with the stiffness K times each scale.

    For M x'' + K x = G u, scaling K by s leaves the mass-normalised eigenvectors
    (hence shapes, modal gains and the rigid mode) unchanged and multiplies every
    eigenvalue w^2 by s, so every frequency by sqrt(s): this is
    sensitivity_curve at sqrt(s) (modal damping ratios held fixed). Modal plants
    have no K and raise ValueError.
    """
    if plant.shapes is None:
        raise ValueError("stiffness sensitivity needs a physical plant (chain or matrices); modal plants have no K")
    s = np.atleast_1d(np.asarray(stiffness_scales, dtype=float))
    if np.any(~(s > 0)):
        raise ValueError("stiffness scales must be positive")
    return sensitivity_curve(plant, times, levels, np.sqrt(s))


def rigid_error(plant: Plant, times, levels) -> tuple[float, float]:
    """(final rigid position - rigid_target, final rigid velocity), in modal units."""
    times, levels = _check_edges(plant, times, levels)
    p, v = _rigid_at_edges(plant.rigid_gain, times, levels)
    return float(p[-1] - plant.rigid_target), float(v[-1])

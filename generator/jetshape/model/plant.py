"""Plant: the spacecraft's structure in mass-normalised modal form.

Modal equations (docs/design.md "The mathematics"):
    rigid:     y0''                          = rigid_gain . u
    flexible:  yi'' + 2 zeta_i w_i yi' + w_i^2 yi = flex_gain[i] . u

A Plant is built from a mass-spring chain, from M, K, G matrices, or given
directly in modal form. Physical forms keep their mode shapes so responses can
be mapped back to body positions (x = shapes @ y).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg

from ..util.errors import SpecError

# A generalized eigenvalue below this fraction of the largest is a rigid mode.
RIGID_EIG_RTOL = 1e-9
# An input gain below this fraction of the largest gain of the mode leaves the
# mode unexcited (e.g. an antisymmetric mode driven at a chain's centre).
GAIN_RTOL = 1e-12


@dataclass(frozen=True)
class Plant:
    rigid_gain: np.ndarray  # (n_inputs,) rigid modal acceleration per unit input
    omega: np.ndarray  # (n_flex,) flexible frequencies, rad/s, ascending
    zeta: np.ndarray  # (n_flex,) modal damping ratios
    flex_gain: np.ndarray  # (n_flex, n_inputs) modal input gains
    rigid_target: float  # rigid modal coordinate at the end of the move
    shapes: np.ndarray | None = None  # (n_bodies, 1 + n_flex); None for modal plants

    @property
    def n_inputs(self) -> int:
        return int(self.rigid_gain.shape[0])

    @property
    def n_flex(self) -> int:
        return int(self.omega.shape[0])

    def excited(self, inputs: np.ndarray | None = None) -> np.ndarray:
        """Boolean mask of flexible modes that the inputs excite at all."""
        g = np.abs(self.flex_gain)
        scale = max(float(np.max(g, initial=0.0)), float(np.max(np.abs(self.rigid_gain))))
        return np.any(g > GAIN_RTOL * scale, axis=1)

    def with_frequency_scale(self, scale) -> "Plant":
        """The same plant with every (or each) flexible frequency multiplied by scale."""
        s = np.broadcast_to(np.asarray(scale, dtype=float), self.omega.shape)
        return replace(self, omega=self.omega * s)

    def with_target(self, rigid_target: float) -> "Plant":
        return replace(self, rigid_target=float(rigid_target))


def chain_matrices(masses, springs):
    """M and K of bodies in a line joined by springs (spring i joins body i and i+1)."""
    n = len(masses)
    m = np.diag(np.asarray(masses, dtype=float))
    k = np.zeros((n, n))
    for i, ki in enumerate(springs):
        k[i : i + 2, i : i + 2] += ki * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return m, k


def from_matrices(m, k, g, final_position, zeta=None, path="plant") -> Plant:
    """Modal form of M x'' + K x = G u, mass-normalised (V^T M V = I)."""
    m = np.asarray(m, dtype=float)
    k = np.asarray(k, dtype=float)
    g = np.asarray(g, dtype=float)
    x_f = np.asarray(final_position, dtype=float)
    lam, v = scipy.linalg.eigh(k, m)
    # eigh's eigenvector signs are arbitrary: fix them so the output is deterministic.
    for j in range(v.shape[1]):
        if v[np.argmax(np.abs(v[:, j])), j] < 0:
            v[:, j] = -v[:, j]
    tol = RIGID_EIG_RTOL * max(float(np.max(np.abs(lam))), 1.0)
    rigid = np.abs(lam) <= tol
    if int(np.sum(rigid)) != 1:
        raise SpecError(
            path,
            f"the structure has {int(np.sum(rigid))} rigid-body modes; jetshape needs exactly one "
            "(a connected chain, or K with a one-dimensional null space)",
        )
    if np.any(lam[~rigid] < 0):
        raise SpecError(f"{path}.K", "must be positive semi-definite (a negative eigenvalue was found)")
    k_norm = float(np.linalg.norm(k, 2))
    if np.linalg.norm(k @ x_f) > 1e-9 * k_norm * max(float(np.linalg.norm(x_f)), 1e-300):
        raise SpecError(
            "maneuver.final_position",
            "must be a rigid-body motion (K @ final_position = 0): every spring must end unstretched",
        )
    phi = v.T @ g
    omega = np.sqrt(lam[~rigid])
    n_flex = omega.shape[0]
    z = np.zeros(n_flex) if zeta is None else np.asarray(zeta, dtype=float)
    if z.shape != (n_flex,):
        raise SpecError(f"{path}.zeta", f"must list one damping ratio per flexible mode ({n_flex})")
    rigid_shape = v[:, rigid][:, 0]
    rigid_target = float(rigid_shape @ m @ x_f)
    shapes = np.column_stack([rigid_shape, v[:, ~rigid]])
    return Plant(
        rigid_gain=phi[rigid][0],
        omega=omega,
        zeta=z,
        flex_gain=phi[~rigid],
        rigid_target=rigid_target,
        shapes=shapes,
    )


def from_chain(masses, springs, bodies, final_position, zeta=None) -> Plant:
    """Chain plant with one input at each of `bodies` (0-based indices)."""
    m, k = chain_matrices(masses, springs)
    g = np.zeros((len(masses), len(bodies)))
    for col, body in enumerate(bodies):
        g[body, col] = 1.0
    return from_matrices(m, k, g, final_position, zeta)


def from_modal(rigid_gain, omega, flex_gain, rigid_target, zeta=None) -> Plant:
    omega = np.asarray(omega, dtype=float)
    order = np.argsort(omega, kind="stable")
    rigid_gain = np.atleast_1d(np.asarray(rigid_gain, dtype=float))
    flex_gain = np.asarray(flex_gain, dtype=float).reshape(omega.shape[0], rigid_gain.shape[0])
    z = np.zeros(omega.shape[0]) if zeta is None else np.asarray(zeta, dtype=float)
    return Plant(
        rigid_gain=rigid_gain,
        omega=omega[order],
        zeta=z[order],
        flex_gain=flex_gain[order],
        rigid_target=float(rigid_target),
    )

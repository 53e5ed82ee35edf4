"""Solution: switch times in seconds, t_f, certificate and the checks behind them.

Its JSON form is schema "jetshape.solution/1" (docs/solution-format.md).
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from . import versions

SCHEMA = "jetshape.solution/1"
BEST_REPORTED = 5


@dataclass(frozen=True)
class Checks:
    """Independent checks of a root, each from a path other than the solver's."""

    constraint_residual: float  # max |residual| of the problem's own (dimensionless) equations
    position_error: float  # exact simulation: rigid position at t_f minus target, relative
    final_velocity: float  # exact simulation: rigid velocity at t_f, times t_f / target
    vibration: tuple[float, ...]  # exact simulation: residual amplitude per flexible mode, relative to the move
    sensitivity_rest: float  # augmented plant at t_f: max |d^k y / dw^k| state, relative to the move


@dataclass(frozen=True)
class Solution:
    case: int
    actuator: str
    orders: tuple[int, ...]
    modes: tuple[int, ...]  # constrained (excited) flexible modes
    times: np.ndarray  # edge times, 0 .. t_f
    levels: np.ndarray  # (edges, inputs): level of each input from that edge on
    x: np.ndarray  # the solver's unknowns
    pulses: tuple  # case 2: ((jet, start, width), ...) in decision order; () for case 1
    roots_tf: tuple[float, ...]  # t_f of every distinct valid root, ascending
    seeds: int
    converged: int
    checks: Checks
    certificate: object  # certify.Certificate
    spec_sha256: str

    @property
    def tf(self) -> float:
        return float(self.times[-1])

    @property
    def switch_times(self) -> np.ndarray:
        return self.times[1:-1]

    @property
    def control_on_time(self) -> float:
        """Total time each jet is open, summed over the inputs."""
        return float(np.sum(np.diff(self.times)[:, None] * np.abs(self.levels[:-1])))

    def as_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "generator": versions.banner_fields(),
            "spec_sha256": self.spec_sha256,
            "case": self.case,
            "actuator": self.actuator,
            "tf": self.tf,
            "control_on_time": self.control_on_time,
            "edges": [{"t": float(t), "u": [float(v) for v in u]} for t, u in zip(self.times, self.levels)],
            "pulses": [{"jet": int(j), "start": float(a), "width": float(w)} for j, a, w in self.pulses],
            "robustness": {"orders": list(self.orders), "constrained_modes": list(self.modes)},
            "roots": {
                "distinct": len(self.roots_tf),
                "best_tf": list(self.roots_tf[:BEST_REPORTED]),
                "seeds": self.seeds,
                "converged": self.converged,
            },
            "checks": {
                "constraint_residual": self.checks.constraint_residual,
                "position_error": self.checks.position_error,
                "final_velocity": self.checks.final_velocity,
                "vibration": list(self.checks.vibration),
                "sensitivity_rest": self.checks.sensitivity_rest,
            },
            "certificate": self.certificate.as_dict(),
        }

    def to_json(self) -> str:
        return json.dumps(self.as_dict(), indent=2, allow_nan=False) + "\n"

    def summary(self) -> str:
        c = self.certificate
        lines = [
            f"case {self.case} ({self.actuator}), robustness orders {list(self.orders)}",
            f"t_f              {self.tf:.6f} s",
            f"control-on time  {self.control_on_time:.6f} s",
            f"switch times     {', '.join(f'{t:.6f}' for t in self.switch_times)} s",
        ]
        if self.pulses:
            lines.append("pulses           jet   start (s)   width (s)")
            lines += [f"                 u{j + 1}  {a:10.6f}  {w:10.6f}" for j, a, w in self.pulses]
        lines.append("edges            t (s)       level")
        lines += [f"                 {t:10.6f}  {' '.join(f'{v:+.0f}' for v in u)}" for t, u in zip(self.times, self.levels)]
        best = ", ".join(f"{t:.4f}" for t in self.roots_tf[:BEST_REPORTED])
        lines += [
            f"roots            {len(self.roots_tf)} distinct valid roots from {self.seeds} seeds; best t_f: {best}",
            f"certificate      {'CERTIFIED time-optimal' if c.certified else 'NOT CERTIFIED'}"
            f" (margin {c.margin:.3g}, min slope {c.min_slope:.3g}, on a {c.states}-state plant"
            f"{' with frequency sensitivities' if any(self.orders[i] for i in self.modes) else ''})",
            f"                 {c.reason}",
            f"checks           constraints {self.checks.constraint_residual:.1e}, position {self.checks.position_error:.1e},"
            f" velocity {self.checks.final_velocity:.1e}, sensitivity states {self.checks.sensitivity_rest:.1e}",
            f"residual vib.    {', '.join(f'{v:.1e}' for v in self.checks.vibration) or 'no flexible modes'} (relative to the move)",
        ]
        return "\n".join(lines) + "\n"

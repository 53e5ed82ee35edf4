"""Solution: switch times in seconds, t_f, certificate and the checks behind them.

Its JSON form is schema "jetshape.solution/2.1" (docs/solution-format.md).
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ..model import units
from ..util import versions

SCHEMA = "jetshape.solution/2.1"
BEST_REPORTED = 5
# The frequency band solve reports and the one below which it hints at more robustness:
# the scales around 1 where the vibration ratio (shapers.vibration_ratio) stays <= 5 %.
BAND_LIMIT = 0.05
HINT_HALF_WIDTH = 0.05


@dataclass(frozen=True)
class ModeInfo:
    """One flexible mode of the plant as jetshape computed it (from M and K, a chain, or as given)."""

    omega: float  # rad/s
    zeta: float
    gain: tuple[float, ...]  # modal input gain of each input
    constrained: bool  # excited by an input, so covered by the constraints

    def as_dict(self) -> dict:
        return {"omega": self.omega, "frequency_hz": units.hertz(self.omega), "zeta": self.zeta,
                "gain": list(self.gain), "constrained": self.constrained}


@dataclass(frozen=True)
class PlantInfo:
    """What the plant became: its modal form, and the move in the spec's unit and names."""

    source: str  # "computed from M and K" (chain or matrices) or "as given (modal form)"
    rigid_gain: tuple[float, ...]
    modes: tuple[ModeInfo, ...]
    names: tuple[str, ...]  # one per body or coordinate (physical plants); ("rigid mode y0",) for a modal plant
    final_position: tuple[float, ...]  # in `unit`
    unit: str

    @staticmethod
    def of(spec) -> "PlantInfo":
        p = spec.plant
        excited = p.excited()
        modes = tuple(ModeInfo(float(w), float(z), tuple(float(g) for g in gain), bool(e))
                      for w, z, gain, e in zip(p.omega, p.zeta, p.flex_gain, excited))
        move = units.final_positions(spec)
        return PlantInfo("as given (modal form)" if p.shapes is None else "computed from M and K", tuple(float(g) for g in p.rigid_gain), modes,
                         tuple(units.coordinate_names(spec)[:len(move)]), move, units.position_unit(spec))

    def as_dict(self) -> dict:
        return {"modal_form": self.source, "rigid_gain": list(self.rigid_gain),
                "modes": [m.as_dict() for m in self.modes],
                "final_position": {"unit": self.unit, "names": list(self.names), "values": list(self.final_position)}}

    def lines(self) -> list[str]:
        move = ", ".join(f"{n} {v:.6g}" for n, v in zip(self.names, self.final_position))
        out = [f"move             {move} ({self.unit}), rest to rest"]
        if not self.modes:
            return out + ["modes            none flexible (rigid body only)"]
        out.append(f"modes            {'omega (rad/s)':>13}  {'f (Hz)':>10}  {'zeta':>6}  gain per input  ({self.source})")
        for i, m in enumerate(self.modes):
            gains = " ".join(f"{g:+.6g}" for g in m.gain)
            note = "" if m.constrained else "  not excited: not constrained"
            out.append(f"  mode {i + 1:<9d} {m.omega:13.6g}  {units.hertz(m.omega):10.6g}  {m.zeta:6.3g}  {gains}{note}")
        return out


@dataclass(frozen=True)
class Checks:
    """Independent checks of a root, each from a path other than the solver's."""

    constraint_residual: float  # max |residual| of the problem's own (dimensionless) equations
    position_error: float  # exact simulation: rigid position at t_f minus target, relative
    final_velocity: float  # exact simulation: rigid velocity at t_f, times t_f / target
    vibration: tuple[float, ...]  # exact simulation: residual amplitude per flexible mode, relative to the move
    sensitivity_rest: float  # augmented plant at t_f: max |d^k y / dw^k| state, relative to the move


@dataclass(frozen=True)
class StructureInfo:
    """Which switch structure the solution has, and how the paper's structure did."""

    source: str  # "paper": the paper's structure; "lp": the structure the LP bound showed
    edges: int
    paper_tf: float | None  # t_f of the best root of the paper's structure (None: none found)
    paper_certified: bool


@dataclass(frozen=True)
class BoundCheck:
    """The LP bound on the least time (lpbound.py) and the check of the solution against it."""

    tf: float  # the least time on the grid: an upper bound on the true least time
    infeasible_tf: float  # the largest t_f tried that the LP did not show feasible
    pieces: int
    lp_solves: int
    within: bool  # t_f <= tf * (1 + tolerance)
    tolerance: float

    def as_dict(self, solution_tf: float) -> dict:
        return {
            "lp_bound": self.tf,
            "pieces": self.pieces,
            "lp_solves": self.lp_solves,
            "infeasible_below": self.infeasible_tf,
            "tolerance": self.tolerance,
            "within": self.within,
            "gap": self.tf - solution_tf,
        }


@dataclass(frozen=True)
class InsensitivityInfo:
    """A specified-insensitivity table: the band asked for, the one achieved, and how it was checked."""

    band: tuple[tuple[float, float], ...]  # requested [lo, hi] per flexible mode
    limit: float  # V
    worst: float  # max vibration over the continuous band (exact response)
    worst_at: tuple[int, float]  # (mode, scale) of the worst
    achieved: tuple[tuple[float, float], ...]  # per constrained mode: the interval around 1 with vibration <= V
    samples: int  # band samples of the final solve
    rounds: int  # solves until the continuous band held

    def as_dict(self) -> dict:
        return {"band": [list(b) for b in self.band], "max_vibration": self.limit, "worst": self.worst,
                "worst_at": {"mode": self.worst_at[0], "scale": self.worst_at[1]},
                "achieved": [list(b) for b in self.achieved], "samples": self.samples, "rounds": self.rounds}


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
    structure: StructureInfo
    bound: BoundCheck | None  # None when the bound was off and not needed
    insensitivity: InsensitivityInfo | None = None  # a specified-insensitivity table ([robustness].band)
    plant: PlantInfo | None = None  # what the plant became (solve.py always sets it)
    # The frequency scales around 1 where the vibration ratio stays <= BAND_LIMIT (exact response);
    # None without an excited flexible mode.
    band: tuple[float, float] | None = None

    @property
    def shippable(self) -> bool:
        """Certified time-optimal, and no slower than the LP bound where it was computed."""
        return bool(self.certificate.certified) and (self.bound is None or self.bound.within)

    def refusal(self) -> str:
        """Why the solution must not ship (empty when it may): the time, the certificate and the bound."""
        if self.shippable:
            return ""
        why = self.certificate.reason if not self.certificate.certified else "slower than the LP bound"
        text = f"best t_f {self.tf:.6f} s is not certified: {why}"
        if self.bound is not None:
            text += f"; LP bound on the least time {self.bound.tf:.6f} s ({self.bound.pieces} pieces)"
        return text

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
            "structure": {
                "source": self.structure.source,
                "edges": self.structure.edges,
                "paper_tf": self.structure.paper_tf,
                "paper_certified": self.structure.paper_certified,
            },
            "bound": None if self.bound is None else self.bound.as_dict(self.tf),
            "shippable": self.shippable,
            "plant": None if self.plant is None else self.plant.as_dict(),
            "band_5_percent": None if self.band is None else {"low": self.band[0], "high": self.band[1],
                                                              "max_vibration_ratio": BAND_LIMIT},
        } | ({} if self.insensitivity is None else {"insensitivity": self.insensitivity.as_dict()})

    @property
    def narrow(self) -> bool:
        """The 5 % band is narrower than +-5 % around the nominal frequency."""
        return self.band is not None and (self.band[0] > 1 - HINT_HALF_WIDTH or self.band[1] < 1 + HINT_HALF_WIDTH)

    def _band_lines(self) -> list[str]:
        if self.band is None:
            return []
        lo, hi = self.band
        lines = [f"5 % band         [{lo:.4f}, {hi:.4f}] of the nominal frequencies: residual vibration under 5 % of the"
                 f" unshaped bang-bang's (exact response, every frequency scaled together)"]
        if self.narrow and self.insensitivity is None:
            lines.append(f"hint             narrower than +-{100 * HINT_HALF_WIDTH:g} %: for a wider band give "
                         f"[robustness].band = [lo, hi] (specified insensitivity) or a higher robustness.order")
        return lines

    def _structure_text(self) -> str:
        st = self.structure
        if st.source == "paper":
            return f"the paper's ({st.edges - 2} switches)"
        paper = "no valid root" if st.paper_tf is None else (
            f"t_f {st.paper_tf:.6f} s, {'certified' if st.paper_certified else 'not certified'}")
        return f"from the LP bound ({st.edges - 2} switches); the paper's structure: {paper}"

    def _bound_text(self) -> str:
        b = self.bound
        if b is None:
            return "off"
        verdict = "t_f within it" if b.within else "t_f ABOVE IT"
        return f"{b.tf:.6f} s on {b.pieces} pieces ({b.lp_solves} LPs): {verdict} (gap {b.tf - self.tf:.2e} s)"

    def _insensitivity_lines(self) -> list[str]:
        si, c = self.insensitivity, self.certificate
        bands = ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in (si.band[i] for i in self.modes))
        achieved = ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in si.achieved)
        mode, scale = si.worst_at
        return [
            f"band             {bands} (frequency scales), vibration <= {si.limit:g} of the unshaped bang-bang's",
            f"band achieved    {achieved}; worst {si.worst:.6f} at scale {scale:.6f} of mode {mode + 1}"
            f" (exact response, continuous band; {si.samples} samples after {si.rounds} solve(s))",
            f"candidates       t_f of each seed structure that held the band: {', '.join(f'{t:.4f}' for t in self.roots_tf)}",
            f"certificate      {'CERTIFIED' if c.certified else 'NOT CERTIFIED'} (KKT of the sampled problem"
            f" and LP bound; not a proof of global optimality)",
            f"                 {c.reason}",
            f"checks           rigid equations {self.checks.constraint_residual:.1e}, position {self.checks.position_error:.1e},"
            f" velocity {self.checks.final_velocity:.1e}",
            f"residual vib.    {', '.join(f'{v:.1e}' for v in self.checks.vibration)} at the nominal frequency (relative to the move)",
            f"LP bound         {self._bound_text()}",
        ]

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
        plant = [] if self.plant is None else self.plant.lines()
        if self.insensitivity is not None:
            return "\n".join(lines + self._insensitivity_lines() + self._band_lines() + plant) + "\n"
        best = ", ".join(f"{t:.4f}" for t in self.roots_tf[:BEST_REPORTED])
        lines += [
            f"roots            {len(self.roots_tf)} distinct valid roots of the paper's structure from {self.seeds} seeds; best t_f: {best or 'none'}",
            f"certificate      {'CERTIFIED time-optimal' if c.certified else 'NOT CERTIFIED'}"
            f" (margin {c.margin:.3g}, min slope {c.min_slope:.3g}, on a {c.states}-state plant"
            f"{' with frequency sensitivities' if any(self.orders[i] for i in self.modes) else ''})",
            f"                 {c.reason}",
            f"checks           constraints {self.checks.constraint_residual:.1e}, position {self.checks.position_error:.1e},"
            f" velocity {self.checks.final_velocity:.1e}, sensitivity states {self.checks.sensitivity_rest:.1e}",
            f"residual vib.    {', '.join(f'{v:.1e}' for v in self.checks.vibration) or 'no flexible modes'} (relative to the move)",
            f"structure        {self._structure_text()}",
            f"LP bound         {self._bound_text()}",
        ]
        return "\n".join(lines + self._band_lines() + plant) + "\n"

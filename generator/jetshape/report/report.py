"""Report: the figures and the comparison table that make the paper's argument for a spec.

`jetshape report SPEC -o DIR` writes into DIR (docs/report.md):
    responses_<input>.png   input(s) and physical responses for four stiffness
                            values (paper Figs. 2, 3, 7, 8)
    sensitivity_frequency.png  residual-vibration ratio against frequency ratio (Fig. 5)
    sensitivity_stiffness.png  the same against stiffness ratio (physical plants)
    maneuver_time.png       t_f and control-on time of every input (Fig. 4)
    quantized_schedule.png  the spec's solution against the physical input its
                            quantized schedule produces (quantize.py), and the
                            residual vibration of both; only if the spec has
                            [timing] and [jets] (index.html says why not)
    index.html              the figures and the summary table
    .jetshape-report        marker: DIR holds a report, so the next run may replace it

The inputs compared: the rigid bang-bang (the unshaped reference), the
time-optimal solution, the spec's own (robust) solution, the time-optimal
input preshaped with ZV (Eq. 41), and the rigid bang-bang shaped with ZV, ZVD,
EI and ZVDD (shapers.py). A specified-insensitivity spec is also compared with
the robust tables of orders 1 and 2, its band drawn on the vibration plots.

The page opens with the least-time table: the shipped t_f and structure, the
paper structure's root when another was shipped, and the LP bound. An
uncertified solution reaches a report only with --allow-uncertified (the
command line refuses it otherwise) and is warned about at the top.

Everything is written into a temporary sibling of DIR and renamed into place
at the end, so a failure (a bad spec exits 2 before anything is created)
leaves either the old DIR or the new one, never a half-written report. DIR is
replaced as a whole, so it must be new, empty or an earlier report (it holds
the marker) and must not hold the spec (outputs.check_folder).
"""
from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..emit import codegen
from ..util import outputs
from ..model import response, units
from ..solver import shapers
from ..model import spec as spec_mod
from ..schedule.quantize import Figures, Schedule, quantize
from ..model.response import physical_state, state_at
from ..solver.solve import solve

# Stiffness scales of the response figures (paper Figs. 2, 3, 7, 8 show four k);
# modal plants have no K, so there the same numbers scale the frequencies.
RESPONSE_SCALES = (0.8, 0.9, 1.0, 1.2)
MAX_PANELS = 4  # coordinate panels per response figure; more bodies are sampled evenly
SENSITIVITY_RANGE = (0.5, 1.5)
SENSITIVITY_POINTS = 501
SENSITIVITY_YMAX = 30.0  # percent: the plot is about the band under 5 %, not the tails
DPI = 110
PNG_METADATA = {"Software": None}  # no version string: identical input, identical bytes
QUANTIZED_FIGURE = "quantized_schedule.png"
DIFF_ATOL = 1e-9  # s
QUANTIZED_YMIN = 1e-4  # percent of |D|: the log axis stops here (continuous optima reach ~1e-12)
MARKER = ".jetshape-report"


@dataclass(frozen=True)
class Candidate(shapers.Edges):
    key: str  # file-name safe
    label: str
    style: dict
    certified: bool | None = None  # None: not a solver solution, no certificate applies
    band: shapers.Band | None = None


# ------------------------------------------------------------------ inputs


def time_optimal_spec(spec):
    """The same spec without robustness (and with the default pulse count that goes with it)."""
    return robust_spec(spec, 0)


def robust_spec(spec, order: int):
    """The same spec robust to `order` in every mode, instead of its own robustness (orders or band)."""
    return dataclasses.replace(spec, orders=tuple(order for _ in spec.orders), pulses_per_jet=None, band=None)


# The robust orders an SI table is compared against (docs/report.md).
SI_COMPARED_ORDERS = (1, 2)
SI_STYLES = {1: {"color": "tab:pink", "lw": 1.8}, 2: {"color": "tab:cyan", "lw": 1.8}}


def candidates(spec, solution, time_optimal, robust=()) -> list[Candidate]:
    """The inputs compared; `robust` ((order, Solution), ...) are the robust tables an SI table is set against."""
    plant, act = spec.plant, spec.actuator
    bb = shapers.rigid_bang_bang(plant, act)
    out = [Candidate(bb.times, bb.levels, "rigid", "rigid bang-bang (unshaped)", {"color": "0.5", "ls": ":"})]
    out.append(Candidate(time_optimal.times, time_optimal.levels, "time_optimal", "time-optimal",
                         {"color": "tab:blue", "lw": 2.0}, time_optimal.certificate.certified))
    if spec.band is not None:
        bands = sorted(set(spec.band[i] for i in solution.modes))
        label = (f"specified insensitivity (≤ {100 * spec.max_vibration:g} % on "
                 + ", ".join(f"[{lo:.4g}, {hi:.4g}]" for lo, hi in bands) + ")")
        out.append(Candidate(solution.times, solution.levels, "insensitive", label,
                             {"color": "tab:red", "lw": 2.4}, solution.certificate.certified))
        for order, sol in robust:
            out.append(Candidate(sol.times, sol.levels, f"robust{order}", f"robust time-optimal (order {order})",
                                 SI_STYLES[order], sol.certificate.certified))
    elif any(spec.orders):
        label = f"robust time-optimal (orders {list(spec.orders)})"
        out.append(Candidate(solution.times, solution.levels, "robust", label,
                             {"color": "tab:red", "lw": 2.4}, solution.certificate.certified))
    pre = shapers.preshaped(plant, time_optimal.times, time_optimal.levels, "ZV")
    out.append(Candidate(pre.times, pre.levels, "time_optimal_zv", "time-optimal + ZV (as Eq. 41)",
                         {"color": "tab:purple", "ls": "-."}))
    styles = {"ZV": "tab:green", "ZVD": "tab:orange", "EI": "tab:brown", "ZVDD": "tab:olive"}
    for kind, color in styles.items():
        try:
            e = shapers.shaped_bang_bang(plant, act, kind)
        except ValueError:
            continue  # heavily damped modes (zeta near 1) have no EI shaper (shapers.ei_damped)
        name = "EI (5 %)" if kind == "EI" else kind
        out.append(Candidate(e.times, e.levels, kind.lower(), f"bang-bang + {name}", {"color": color, "ls": "--"}))
    return [dataclasses.replace(c, band=shapers.insensitivity(plant, act, c.times, c.levels)) for c in out]


# ----------------------------------------------------------------- figures


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"svg.hashsalt": "jetshape", "font.size": 9, "axes.grid": True, "grid.alpha": 0.3})
    return plt


def _save(fig, path: Path) -> None:
    fig.savefig(path, dpi=DPI, metadata=PNG_METADATA)
    import matplotlib.pyplot as plt

    plt.close(fig)


def _input_names(spec) -> list[str]:
    return ["u"] if spec.actuator == "two-sided" else ["u1 (positive jet)", "u2 (negative jet)"]


def _coordinates(spec, scale: float, c: Candidate, t: np.ndarray):
    """(values (m, n_panels), panel labels, unit) of the coordinates plotted at stiffness scale `scale`,
    in the spec's unit and names."""
    plant = spec.plant
    scaled = plant.with_frequency_scale(np.sqrt(scale) if plant.shapes is not None else scale)
    st = state_at(scaled, c.times, c.levels, t)
    if plant.shapes is not None:
        x = units.shown_positions(spec, physical_state(scaled, st)[0])
    else:
        x = np.column_stack([st.rigid_position, st.y])
    labels, unit = units.coordinate_names(spec), units.position_unit(spec)
    pick = np.unique(np.linspace(0, x.shape[1] - 1, min(MAX_PANELS, x.shape[1])).round().astype(int))
    return x[:, pick], [labels[i] for i in pick], unit


def response_figure(spec, c: Candidate, t_end: float, path: Path) -> None:
    plt = pyplot()
    plant = spec.plant
    t = np.linspace(0.0, t_end, 1200)
    physical = plant.shapes is not None
    scale_name = "k / k0" if physical else "ω / ω0"
    series = [(s, *_coordinates(spec, s, c, t)) for s in RESPONSE_SCALES]
    n_panels = series[0][1].shape[1]
    fig, axes = plt.subplots(1 + n_panels, 1, figsize=(8, 2.0 + 1.9 * n_panels), sharex=True)
    ax = axes[0]
    tt = np.append(c.times, t_end)
    for j, name in enumerate(_input_names(spec)):
        ax.step(tt, np.append(c.levels[:, j], 0.0), where="post", label=name, lw=1.6)
    ax.set_ylabel("input (fraction of full thrust)")
    ax.set_title(f"{c.label}: t_f = {c.tf:.4f} s ({spec.source})")
    ax.legend(loc="upper right")
    colors = plt.cm.viridis(np.linspace(0.0, 0.85, len(RESPONSE_SCALES)))
    for p, ax in enumerate(axes[1:]):
        for (s, x, labels, unit), col in zip(series, colors):
            ax.plot(t, x[:, p], color=col, lw=1.8 if s == 1.0 else 1.1, label=f"{scale_name} = {s:g}")
        ax.axvline(c.tf, color="k", ls=":", lw=1, label="t_f")
        ax.set_ylabel(f"{labels[p]} ({unit})")
        ax.legend(loc="lower right", ncol=3, fontsize=7)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    _save(fig, path)


def sensitivity_figure(spec, cands: list[Candidate], path: Path, stiffness: bool) -> None:
    plt = pyplot()
    plant, act = spec.plant, spec.actuator
    x = np.linspace(*SENSITIVITY_RANGE, SENSITIVITY_POINTS)
    freq = np.sqrt(x) if stiffness else x  # K times s scales every frequency by sqrt(s)
    fig, ax = plt.subplots(figsize=(8, 4.8))
    for c in cands:
        if c.key == "rigid":
            continue  # 100 % by definition: it is the reference
        ratio = 100.0 * shapers.vibration_ratio(plant, act, c.times, c.levels, freq)
        ax.plot(x, ratio, label=f"{c.label} (t_f {c.tf:.2f} s)", **c.style)
    ax.axhline(100 * shapers.VIBRATION_LIMIT, color="red", lw=1.2, label="5 % limit")
    if spec.band is not None:
        _band_marks(ax, spec, stiffness)
    ax.set_ylim(0, SENSITIVITY_YMAX)
    ax.set_xlim(*SENSITIVITY_RANGE)
    ax.set_xlabel("stiffness ratio k / k0 (1)" if stiffness else "frequency ratio ω / ω0 (1)")
    ax.set_ylabel("vibration ratio (% of the unshaped bang-bang's residual)")
    ax.set_title("Residual vibration against " + ("stiffness" if stiffness else "frequency") + " error")
    ax.legend(loc="upper center", fontsize=7, ncol=2)
    fig.tight_layout()
    _save(fig, path)


def _band_marks(ax, spec, stiffness: bool) -> None:
    """The specified-insensitivity band (squared on the stiffness axis) and its vibration limit."""
    for lo, hi in sorted(set(spec.band)):
        ax.axvspan(lo**2 if stiffness else lo, hi**2 if stiffness else hi, color="tab:red", alpha=0.08)
    ax.axhline(100 * spec.max_vibration, color="tab:red", lw=0.8, ls="--",
               label=f"specified band, ≤ {100 * spec.max_vibration:g} %")


def maneuver_time_figure(cands: list[Candidate], path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 0.5 * len(cands) + 1.5))
    y = np.arange(len(cands))[::-1]
    tf = [c.tf for c in cands]
    on = [c.control_on_time for c in cands]
    ax.barh(y + 0.2, tf, height=0.38, color="tab:blue", label="maneuver time t_f")
    ax.barh(y - 0.2, on, height=0.38, color="tab:gray", label="control-on time ∫|u| dt")
    for yi, v in zip(y, tf):
        ax.text(v, yi + 0.2, f" {v:.3f}", va="center", fontsize=7)
    ax.set_yticks(y, [c.label for c in cands])
    ax.set_xlabel("time (s)")
    ax.set_xlim(0, 1.15 * max(tf))
    ax.set_title("Maneuver time comparison")
    ax.legend(loc="upper right")  # the top bars (rigid, time-optimal) are the short ones
    fig.tight_layout()
    _save(fig, path)


@dataclass(frozen=True)
class Quantized:
    """The spec's solution quantized under its [timing] and [jets], or why there is none."""

    schedule: Schedule | None
    reason: str | None  # set when schedule is None


def quantized_schedule(spec, solution) -> Quantized:
    missing = [name for name, v in (("timing", spec.timing), ("jets", spec.jets)) if v is None]
    if missing:
        sections = " and ".join(f"[{m}]" for m in missing)
        return Quantized(None, f"the spec has no {sections} section{'s' if len(missing) > 1 else ''}, "
                               "so there is no tick rate, valve delay or jet map to quantize to")
    # quantize() asks for the whole generation set; [output] only names C files, so a
    # spec without it still quantizes the same way.
    gen = spec if spec.prefix is not None else dataclasses.replace(spec, prefix="report")
    try:
        return Quantized(quantize(gen, solution), None)
    except spec_mod.SpecError as e:
        return Quantized(None, f"the solution cannot be quantized under the spec's [timing]: {e}")


def residual_curve(plant, times, levels, scales) -> np.ndarray:
    """sqrt(sum_i A_i(s)^2) / |D| at each frequency scale s: the quantity quantize.Figures bands over."""
    if not plant.n_flex:
        return np.zeros(np.atleast_1d(scales).shape[0])
    return np.sqrt(np.sum(response.residual_vibration(plant, times, levels, scales) ** 2, axis=1))


def _held(times, levels, t) -> np.ndarray:
    """Levels in force at times t (zero before the first edge)."""
    i = np.searchsorted(times, t, side="right") - 1
    return np.where((i >= 0)[:, None], levels[np.clip(i, 0, None)], 0.0)


def _differences(cont_t, cont_u, q_t, q_u, j):
    """[(start, end, value)] maximal intervals where input j of the two inputs differ.

    Intervals shorter than DIFF_ATOL s are rounding residue of the delay arithmetic
    (k / rate - open_delay + close_delay), not a difference a valve could make.
    """
    b = np.union1d(cont_t, q_t)
    d = _held(q_t, q_u, b)[:, j] - _held(cont_t, cont_u, b)[:, j]
    out = []
    for k in range(len(b) - 1):
        if d[k] != 0.0:
            if out and out[-1][1] == b[k] and out[-1][2] == d[k]:
                out[-1] = (out[-1][0], b[k + 1], d[k])
            else:
                out.append((b[k], b[k + 1], d[k]))
    return [x for x in out if x[1] - x[0] > DIFF_ATOL]


def quantized_figure(spec, solution, sched: Schedule, path: Path) -> None:
    plt = pyplot()
    plant, timing = spec.plant, sched.timing
    names = _input_names(spec)
    n_in = len(names)
    fig = plt.figure(figsize=(8, 3.0 + 2.2 * n_in + 3.2))
    grid = fig.add_gridspec(2 * n_in + 1, 1, height_ratios=[2.2] * n_in + [1.1] * n_in + [3.2])
    t_end = max(float(solution.times[-1]), float(sched.input_times[-1]))
    t_plot = t_end * 1.05
    axes = [fig.add_subplot(grid[0])]
    for r in range(1, 2 * n_in):
        axes.append(fig.add_subplot(grid[r], sharex=axes[0]))
    for j, name in enumerate(names):
        ax = axes[j]
        ax.step(np.append(solution.times, t_plot), np.append(solution.levels[:, j], 0.0), where="post",
                color="tab:blue", lw=2.6, alpha=0.55, label="continuous solution")
        ax.step(np.append(sched.input_times, t_plot), np.append(sched.input_levels[:, j], 0.0), where="post",
                color="tab:red", lw=1.0, label=f"quantized physical input ({sched.policy})")
        ax.set_ylabel(f"{name.split(' ')[0]} (fraction of thrust)")
        ax.set_ylim(-1.25, 1.9)  # the band over +1 keeps the legend off the pulses
        ax.legend(loc="upper center", fontsize=7, ncol=2)
        if j == 0:
            ax.set_title(f"Continuous against quantized schedule ({spec.source})\n{timing.tick_rate} Hz ticks, "
                         f"valve delays {1e3 * timing.open_delay:g} ms open / {1e3 * timing.close_delay:g} ms close, "
                         f"{sched.policy} rounding")
    for j, name in enumerate(names):
        ax = axes[n_in + j]
        diffs = _differences(solution.times, solution.levels, sched.input_times, sched.input_levels, j)
        if diffs:
            ax.bar([a for a, _, _ in diffs], [v for _, _, v in diffs], width=[b - a for a, b, _ in diffs],
                   align="edge", color="tab:red", edgecolor="tab:red", lw=0.8, label="quantized − continuous")
            for a, b, v in diffs:
                right = a > 0.85 * t_end  # label to the left of the bar near the right edge
                ax.annotate(f"{1e3 * (b - a):.3g} ms", (b if not right else a, 0.5 * v), xytext=(-3 if right else 3, 0),
                            textcoords="offset points", fontsize=6.5, va="center", ha="right" if right else "left")
        else:
            ax.plot([], [], color="tab:red", label="quantized − continuous (none)")
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_ylim(-1.3, 2.3)
        ax.set_ylabel(f"Δ{name.split(' ')[0]} (fraction)")
        ax.legend(loc="upper center", fontsize=7)
    axes[2 * n_in - 1].set_xlabel("time from first thrust (s); bar widths: how long the inputs differ")
    axes[0].set_xlim(-0.02 * t_end, t_plot)

    ax = fig.add_subplot(grid[2 * n_in])
    x = np.linspace(*SENSITIVITY_RANGE, SENSITIVITY_POINTS)
    cont = 100.0 * residual_curve(plant, solution.times, solution.levels, x)
    quant = 100.0 * residual_curve(plant, sched.input_times, sched.input_levels, x)
    lo, hi = timing.rounding_band
    ax.axvspan(lo, hi, color="0.85", alpha=0.6, label=f"rounding band [{lo:g}, {hi:g}]")
    ax.semilogy(x, np.maximum(cont, QUANTIZED_YMIN), color="tab:blue", lw=2.0,
                label=f"continuous (band RMS {100 * sched.before.band_rms:.3g} %)")
    ax.semilogy(x, np.maximum(quant, QUANTIZED_YMIN), color="tab:red", lw=1.2, ls="--",
                label=f"quantized (band RMS {100 * sched.after.band_rms:.3g} %)")
    ax.set_xlim(*SENSITIVITY_RANGE)
    ax.set_ylim(QUANTIZED_YMIN, None)
    ax.set_xlabel("frequency ratio ω / ω0 (1)")
    ax.set_ylabel("residual vibration √ΣA² / |D| (%)")
    ax.legend(loc="upper center", fontsize=7, ncol=3)
    fig.tight_layout()
    _save(fig, path)


# -------------------------------------------------------------------- html


def _band_text(b: shapers.Band) -> str:
    if b.width == 0:
        return "0 (over 5 % at ω0)"
    return f"{b.width:.4f} [{b.low:.4f}, {b.high:.4f}]"


def _cert_text(c: Candidate) -> str:
    if c.certified is None:
        return "n/a (not a solver solution)"
    if c.key == "insensitive":
        return "certified (KKT + LP bound)" if c.certified else "NOT certified"
    return "certified time-optimal" if c.certified else "NOT certified"


def _figures_row(label: str, f: Figures) -> list[str]:
    return [label, f"{math.sqrt(sum(v * v for v in f.vibration)):.3e}", f"{f.band_rms:.3e}", f"{f.band_max:.3e}",
            f"{f.position_error:+.3e}", f"{f.velocity_error:+.3e}"]


def quantized_context(q: Quantized) -> dict:
    """The quantized-schedule section's text (templates/report_sections.html.j2, `quantized`)."""
    if q.schedule is None:
        return {"reason": q.reason}
    s = q.schedule
    lo, hi = s.timing.rounding_band
    head = ["input", "residual at ω0 √ΣA²/|D|", f"band RMS over [{lo:g}, {hi:g}]", "band max",
            "position error /|D|", "velocity error ·t_f/|D|"]
    rows = [_figures_row("continuous solution (before)", s.before)]
    if s.policy != "nearest":
        rows.append(_figures_row("nearest rounding", s.nearest))
    rows.append(_figures_row(f"quantized, {s.policy} (after)", s.after))
    return {"reason": None, "tick_rate": s.tick_rate, "open_ms": f"{1e3 * s.timing.open_delay:g}",
            "close_ms": f"{1e3 * s.timing.close_delay:g}", "policy": s.policy, "edges": len(s.ticks),
            "ticks": s.duration_ticks, "seconds": f"{s.duration_ticks / s.tick_rate:.3f}", "head": head, "rows": rows}


def least_time_context(solution) -> dict:
    """The shipped t_f beside the paper's structure and the independent LP bound (section `least_time`)."""
    st, b = solution.structure, solution.bound
    if solution.insensitivity is not None:
        return insensitive_context(solution)
    rows = [("shipped", f"{solution.tf:.6f}", f"{st.edges - 2} switches, "
             + ("the paper's structure" if st.source == "paper" else "the structure the LP bound shows"),
             "certified time-optimal" if solution.certificate.certified else "NOT certified")]
    if st.source != "paper":
        rows.append(("paper's structure", "—" if st.paper_tf is None else f"{st.paper_tf:.6f}",
                     "best root of the multi-start", "certified" if st.paper_certified else "not certified"))
    if b is not None:
        rows.append(("LP bound", f"{b.tf:.6f}", f"least time of piecewise-constant inputs on {b.pieces} pieces"
                     f" ({b.lp_solves} LPs): an upper bound on the least time",
                     "t_f within it" if b.within else "t_f ABOVE IT"))
    return {"insensitive": False, "rows": rows, "bound": b is not None}


def _robustness_text(spec) -> str:
    if spec.band is None:
        return f"robustness orders {list(spec.orders)}"
    bands = ", ".join(f"[{lo:g}, {hi:g}]" for lo, hi in sorted(set(spec.band)))
    return f"specified insensitivity: vibration ≤ {spec.max_vibration:g} on {bands}"


def insensitive_context(solution) -> dict:
    """The SI table's t_f, the band asked for and achieved, and what its certificate says."""
    si, b, c = solution.insensitivity, solution.bound, solution.certificate
    asked = ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in (si.band[i] for i in solution.modes))
    got = ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in si.achieved)
    rows = [("shipped", f"{solution.tf:.6f}", f"{solution.structure.edges - 2} switches; vibration ≤ {si.limit:g} on {asked}",
             "certified (KKT + LP bound)" if c.certified else "NOT certified"),
            ("band achieved", "", f"{got}; worst {si.worst:.6f} at scale {si.worst_at[1]:.6f} (exact response,"
             f" continuous band)", ""),
            ("LP bound", f"{b.tf:.6f}", f"least time of grid inputs on {b.pieces} pieces meeting the move and the band"
             f" at its {si.samples} samples ({b.lp_solves} LPs): an upper bound on the sampled problem's least time",
             "t_f within it" if b.within else "t_f ABOVE IT")]
    return {"insensitive": True, "rows": rows, "reason": c.reason}


def plant_context(info) -> dict:
    """Every mode's frequency, damping and gain as jetshape computed them, and the move in the spec's unit."""
    rows = [(f"mode {i + 1}", f"{m.omega:.6g}", f"{units.hertz(m.omega):.6g}", f"{m.zeta:.3g}",
             " ".join(f"{g:+.6g}" for g in m.gain), "yes" if m.constrained else "no (not excited)")
            for i, m in enumerate(info.modes)]
    return {"move": ", ".join(f"{n} {v:.6g}" for n, v in zip(info.names, info.final_position)), "unit": info.unit,
            "source": info.source, "rigid_gain": " ".join(f"{g:+.6g}" for g in info.rigid_gain), "rows": rows}


def _sections():
    return codegen.environment().get_template("report_sections.html.j2").module


def plant_html(info) -> str:
    """The page's plant section alone."""
    return str(_sections().plant(plant_context(info)))


def index_html(spec, cands: list[Candidate], figures: list[tuple[str, str]], q: Quantized | None = None,
               warnings: tuple[str, ...] = (), solution=None) -> str:
    """The page (templates/report.html.j2): every number formatted here, the markup and escaping there."""
    physical = spec.plant.shapes is not None
    head = ["input", "t_f (s)", "control-on time (s)", "switches", "5 % width in ω/ω0 [low, high]"]
    if physical:
        head.append("5 % range in k/k0")
    head.append("certificate")
    rows = []
    for c in cands:
        cells = [c.label, f"{c.tf:.4f}", f"{c.control_on_time:.4f}", str(c.switch_count),
                 "reference (100 %)" if c.key == "rigid" else _band_text(c.band)]
        if physical:
            cells.append("—" if c.key == "rigid" or c.band.width == 0 else f"[{c.band.low ** 2:.4f}, {c.band.high ** 2:.4f}]")
        cells.append(_cert_text(c))
        rows.append(cells)
    has_plant = solution is not None and solution.plant is not None
    return codegen.environment().get_template("report.html.j2").render(
        source=spec.source, sha256=spec.sha256, actuator=spec.actuator, robustness=_robustness_text(spec),
        warnings=warnings, head=head, rows=rows, figures=figures,
        least_time=least_time_context(solution) if solution is not None else None,
        plant=plant_context(solution.plant) if has_plant else None,
        quantized=quantized_context(q) if q is not None else None)


# ------------------------------------------------------------------- build


def write_report(spec, out_dir: Path, solution=None, inputs=()) -> Path:
    """Solve (unless `solution` is given), draw and publish the report of `spec` into out_dir.

    Returns the index path. An uncertified solution is reported, not hidden: the
    caller warns on stderr (the command line does) and index.html says so at the top.
    OutputError when out_dir may not be replaced (it is not an earlier report, or
    holds one of `inputs`); QualityError when the quantized schedule breaks a limit.
    """
    outputs.check_folder(out_dir, inputs, marker=MARKER)
    solution = solve(spec) if solution is None else solution
    own = any(spec.orders) or spec.band is not None  # the spec's solution is not the time-optimal one
    time_optimal = solve(time_optimal_spec(spec)) if own else solution
    warnings = []
    if not solution.shippable:
        warnings.append(f"the solution may not ship: {solution.refusal()}")
    if time_optimal is not solution and not time_optimal.shippable:
        msg = f"the time-optimal comparison solution may not ship: {time_optimal.refusal()}"
        print(f"jetshape: warning: {msg}", file=sys.stderr)
        warnings.append(msg)
    robust = [(r, solve(robust_spec(spec, r))) for r in SI_COMPARED_ORDERS] if spec.band is not None else []
    cands = candidates(spec, solution, time_optimal, robust)
    q = quantized_schedule(spec, solution)
    out_dir = Path(out_dir)
    note = "jetshape report: this folder is replaced as a whole by the next `jetshape report`\n"
    with outputs.replaced_folder(out_dir, MARKER, note) as tmp:
        figures = []
        t_end = 1.4 * max(c.tf for c in cands if c.certified is not None)
        for c in cands:
            if c.certified is not None:
                name = f"responses_{c.key}.png"
                response_figure(spec, c, t_end, tmp / name)
                figures.append((name, f"Input and responses of the {c.label} solution for four stiffness values"))
        sensitivity_figure(spec, cands, tmp / "sensitivity_frequency.png", stiffness=False)
        figures.append(("sensitivity_frequency.png", "Residual vibration against frequency ratio"))
        if spec.plant.shapes is not None:
            sensitivity_figure(spec, cands, tmp / "sensitivity_stiffness.png", stiffness=True)
            figures.append(("sensitivity_stiffness.png", "Residual vibration against stiffness ratio"))
        maneuver_time_figure(cands, tmp / "maneuver_time.png")
        figures.append(("maneuver_time.png", "Maneuver time and control-on time of every input"))
        if q.schedule is not None:
            quantized_figure(spec, solution, q.schedule, tmp / QUANTIZED_FIGURE)
            figures.append((QUANTIZED_FIGURE, "Continuous solution against the physical input of its quantized "
                                              "schedule, and the residual vibration of both"))
        (tmp / "index.html").write_text(index_html(spec, cands, figures, q, tuple(warnings), solution), encoding="utf-8")
    return out_dir / "index.html"

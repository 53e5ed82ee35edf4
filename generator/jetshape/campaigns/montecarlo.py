"""Monte Carlo dispersion campaign of a quantized schedule, evaluated in closed form.

The firmware fires the Schedule's (tick, mask) edges; each change of a side's
jets is a valve transition. In sample s, transition i (commanded at tick k_i)
takes effect at

    t_i = k_i / rate * (1 + clock_error) - open_delay + delay_i + jitter_i,

delay_i = the side's opening (closing) delay plus its error (0 if that is
negative: a valve does not respond before it is commanded), and moves its
input by +-thrust_scale of its side. A side's transitions are kept in order
(a pulse the delays would make negative has zero width instead): the valves
cannot close before they open.

The input is off after the last transition T, and each flexible mode then
vibrates freely. Writing the mode's response to the steps b_i at t_i as one
complex exponential (lambda = -sigma + j w_d, sigma = zeta w, w_d = w
sqrt(1 - zeta^2)) gives the envelope amplitude at T directly, without
propagating the state from edge to edge:

    A = | sum_i b_i exp(-sigma (T - t_i)) exp(-j w_d t_i) | / (w w_d),

valid because sum_i b_i = 0 (every valve closes again). The rigid mode ends
at p = sum_i a_i (T - t_i)^2 / 2 with velocity v = sum_i a_i (T - t_i).
Figures are relative to the move |D| as in quantize.Figures: A / |D|,
(p - D) / |D|, v t_f / |D|. Each is a sum over the transitions of
elementwise operations on a block of samples, so a sample's figures depend
on its own draws only, never on the block it was evaluated with.
"""
from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np

from ..model.dispersion import BLOCK, Dispersion
from .percentiles import RELATIVE_ERROR, Sketch, Stream
from ..model.plant import Plant
from ..schedule.quantize import Schedule
from ..model.response import relative_to_move

SCHEMA = "jetshape.montecarlo/1"
PERCENTILES = (50.0, 99.0, 99.73)
SIDES = (1, -1)
SIDE_NAMES = ("positive", "negative")
HISTOGRAM_BINS = 40
TEXT_BINS = 10  # of the text summary: HISTOGRAM_BINS / 4 bins each
# Blocks per task: 32768 samples, a tenth of a second of work, so a task's
# overhead on a cluster is small and a 10^6-sample run is 31 tasks.
CHUNK_BLOCKS = 8


@dataclass(frozen=True)
class Campaign:
    """What every sample shares: the schedule's valve transitions, the plant, the dispersions."""

    ticks: np.ndarray  # (N,) commanded tick of each transition, ascending
    side: np.ndarray  # (N,) 0 positive jets, 1 negative jets
    opens: np.ndarray  # (N,) bool
    push: np.ndarray  # (N,) +-1: the change of the transition's input at unit thrust
    input: np.ndarray  # (N,) input index the transition's side drives
    tick_rate: int
    open_delay: float
    close_delay: float
    min_on_time: float
    min_off_time: float
    plant: Plant
    tf: float  # of the Solution, for the velocity figure
    dispersion: Dispersion

    @property
    def n_transitions(self) -> int:
        return int(self.ticks.shape[0])

    def counts(self) -> dict[str, int]:
        return {"side": 2, "mode": self.plant.n_flex, "transition": self.n_transitions, "sample": 1}

    def parameter_names(self) -> list[str]:
        """The per-sample draws the sensitivity correlates with the vibration, in column order."""
        names = []
        for q in self.dispersion.quantities:
            if q.per == "side":
                names += [f"{q.name}[{s}]" for s in SIDE_NAMES]
            elif q.per == "mode":
                names += [f"{q.name}[mode {i + 1}]" for i in range(self.plant.n_flex)]
            elif q.per == "sample":
                names.append(q.name)
            else:
                names.append(f"{q.name} (rms)")
        return names


def campaign(spec, schedule: Schedule, tf: float) -> Campaign:
    """The Campaign of a spec's quantized schedule (t_f of its Solution)."""
    jets = schedule.jets
    inputs = {j.side: j.input for j in jets.jets}
    rows = []
    on = {1: False, -1: False}
    for k, mask in zip(schedule.ticks, schedule.masks):
        for side in SIDES:
            now = bool(mask & jets.side_mask(side))
            if now != on[side]:
                rows.append((k, SIDES.index(side), now, side * (1.0 if now else -1.0), inputs[side]))
            on[side] = now
    ticks, side, opens, push, inp = (np.array(c) for c in zip(*rows))
    t = schedule.timing
    return Campaign(ticks=ticks.astype(float), side=side, opens=opens.astype(bool), push=push, input=inp,
                    tick_rate=t.tick_rate, open_delay=t.open_delay, close_delay=t.close_delay,
                    min_on_time=t.min_on_time, min_off_time=t.min_off_time, plant=spec.plant, tf=float(tf),
                    dispersion=spec.dispersion)


@dataclass(frozen=True)
class Block:
    """Figures of the samples of one block, and the sums the sensitivity needs."""

    vibration: np.ndarray  # (n, n_flex) relative to |D|
    position_error: np.ndarray  # (n,)
    velocity_error: np.ndarray  # (n,)
    shortest_on: np.ndarray  # (n,) s, shortest physical pulse of any side
    shortest_off: np.ndarray  # (n,) s, shortest physical gap (inf without gaps)
    sums: np.ndarray  # (8, P) _moments of the parameters and the worst vibration


# Samples run along the last axis: (transitions, samples) arrays, so every
# operation below reads contiguous rows, and sums over the transitions add the
# rows in order whatever the number of samples.


def _physical_times(c: Campaign, d: dict[str, np.ndarray]) -> np.ndarray:
    """(N, BLOCK) time of every transition, each side's kept in order."""
    errors = np.concatenate([d["open_delay_error"], d["close_delay_error"]])  # (4, BLOCK)
    delay = np.maximum(np.where(c.opens, c.open_delay, c.close_delay)[:, None] + errors[c.side + 2 * ~c.opens], 0.0)
    commanded = c.ticks / c.tick_rate
    t = (commanded - c.open_delay)[:, None] + commanded[:, None] * d["clock_error"] + delay + d["jitter"]
    # A running maximum row by row: np.maximum.accumulate along the short
    # axis took 8x longer on (6, 4096) blocks.
    for s in (0, 1):
        rows = np.flatnonzero(c.side == s)
        for prev, row in zip(rows[:-1], rows[1:]):
            np.maximum(t[row], t[prev], out=t[row])
    return t


def _pulse_extremes(c: Campaign, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(shortest pulse, shortest gap) over both sides, per sample."""
    on, off = np.full(t.shape[1], np.inf), np.full(t.shape[1], np.inf)
    for s in (0, 1):
        side_t = t[np.flatnonzero(c.side == s)]  # open, close, open, close, ...
        if side_t.shape[0]:
            on = np.minimum(on, np.min(side_t[1::2] - side_t[0::2], axis=0))
        if side_t.shape[0] > 2:
            off = np.minimum(off, np.min(side_t[2::2] - side_t[1:-1:2], axis=0))
    return on, off


def _figures(c: Campaign, d: dict[str, np.ndarray], t: np.ndarray):
    plant = c.plant
    move = abs(plant.rigid_target)
    du = d["thrust_scale"][c.side] * c.push[:, None]  # (N, BLOCK)
    lag = np.max(t, axis=0) - t  # T - t_i
    accel = plant.rigid_gain[c.input][:, None] * du
    pos = np.sum(accel * lag * lag, axis=0) / 2
    vel = np.sum(accel * lag, axis=0)
    vibration = np.zeros((t.shape[1], plant.n_flex))
    damped = np.any(plant.zeta > 0) or c.dispersion["damping"].hi > 0
    for m in range(plant.n_flex):
        omega = plant.omega[m] * d["frequency_scale"][m]
        zeta = np.minimum(plant.zeta[m] + d["damping"][m], 0.99)
        sigma, wd = zeta * omega, omega * np.sqrt(1.0 - zeta * zeta)
        weight = plant.flex_gain[m, c.input][:, None] * du
        if damped:
            decay = np.multiply(-sigma, lag)
            weight *= np.exp(decay, out=decay)
        # The sum's real and imaginary parts. cos_sin costs the same at any
        # phase, so the whole phase w_d t_i is taken at once.
        wc, ws = cos_sin(np.multiply(wd, t))
        wc *= weight
        ws *= weight
        re, im = np.sum(wc, axis=0), np.sum(ws, axis=0)
        vibration[:, m] = relative_to_move(plant, np.hypot(re, im) / (omega * wd))
    return vibration, (pos - plant.rigid_target) / move, vel * c.tf / move


def cos_sin(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos x, sin x) from one tangent of x / 2: cos = (1 - u^2) / (1 + u^2), sin = 2 u / (1 + u^2).

    numpy's float64 cos and sin call libm element by element, its tan is
    vectorized: this is three times faster than cos and sin and agrees with
    them to rounding (2.3e-16 at most, measured on |x| <= 1e5 and at the pole
    of tan(x / 2) at pi; the tests allow 4.5e-16).
    """
    u = np.multiply(x, 0.5)
    np.tan(u, out=u)
    u2 = u * u
    inv = np.add(u2, 1.0)
    np.divide(1.0, inv, out=inv)
    np.subtract(1.0, u2, out=u2)
    u2 *= inv
    u *= inv
    u *= 2.0
    return u2, u


def _parameters(c: Campaign, d: dict[str, np.ndarray]) -> np.ndarray:
    """(P, BLOCK) per-sample draws in parameter_names order, mapped from their ranges onto [-1, 1]."""
    rows = []
    for q in c.dispersion.quantities:
        half = 0.5 * (q.hi - q.lo) or 1.0  # an undispersed quantity is 0 in every sample
        x = (d[q.name] - 0.5 * (q.lo + q.hi)) / half
        rows.append(np.sqrt(np.mean(x * x, axis=0, keepdims=True)) if q.per == "transition" else x)
    return np.concatenate(rows)


def _moments(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(8, P) sums x, x^2, x^3, x^4, y, x y, x^2 y, y^2 over the samples: what a quadratic fit of y on x needs."""
    x2 = x * x
    ones = np.ones(x.shape[0])
    return np.stack([x.sum(axis=1), x2.sum(axis=1), (x2 * x).sum(axis=1), (x2 * x2).sum(axis=1),
                     y.sum() * ones, x @ y, x2 @ y, (y @ y) * ones])


def evaluate_block(c: Campaign, block: int, n: int = BLOCK) -> Block:
    """The first n samples of `block` (n = BLOCK but in a campaign's last block)."""
    d = c.dispersion.draw_block(block, c.counts())
    t = _physical_times(c, d)
    vibration, pos, vel = _figures(c, d, t)
    on, off = _pulse_extremes(c, t)
    x = _parameters(c, d)[:, :n]
    y = np.max(vibration[:n], axis=1, initial=0.0)
    return Block(vibration[:n], pos[:n], vel[:n], on[:n], off[:n], _moments(x, y))


def metric_names(c: Campaign) -> list[str]:
    """The figures the statistics cover, in the order of _metrics."""
    modes = [f"vibration[mode {i + 1}]" for i in range(c.plant.n_flex)] if c.plant.n_flex > 1 else []
    return ["vibration", *modes, "position_error", "velocity_error"]


def _metrics(b: Block) -> list[np.ndarray]:
    """Per-sample magnitude of every figure of metric_names."""
    modes = [b.vibration[:, i] for i in range(b.vibration.shape[1])] if b.vibration.shape[1] > 1 else []
    return [np.max(b.vibration, axis=1, initial=0.0), *modes, np.abs(b.position_error), np.abs(b.velocity_error)]


@dataclass(frozen=True)
class Tally:
    """What a run of consecutive blocks adds to a Result: a few kB, however many samples."""

    samples: int
    sketches: tuple[Sketch, ...]  # per figure of metric_names
    short_pulses: int  # samples with a physical pulse below timing.min_on_time
    short_gaps: int  # samples with a gap below timing.min_off_time
    sums: tuple[np.ndarray, ...]  # each block's (8, P) _moments, in block order


def evaluate_blocks(c: Campaign, first: int, count: int, samples: int) -> Tally:
    """The Tally of blocks first .. first + count - 1 of a campaign of `samples` samples: the unit of work of a worker."""
    blocks = [evaluate_block(c, b, min(BLOCK, samples - b * BLOCK)) for b in range(first, first + count)]
    columns = [np.concatenate(m) for m in zip(*(_metrics(b) for b in blocks))]
    on = np.concatenate([b.shortest_on for b in blocks])
    off = np.concatenate([b.shortest_off for b in blocks])
    return Tally(int(on.shape[0]), tuple(Sketch.of(v, first * BLOCK) for v in columns),
                 int(np.sum(on < c.min_on_time)), int(np.sum(off < c.min_off_time)), tuple(b.sums for b in blocks))


def chunks(samples: int, blocks_per_chunk: int = CHUNK_BLOCKS) -> list[tuple[int, int]]:
    """(first block, block count) of every chunk of a campaign."""
    n_blocks = -(-samples // BLOCK)
    return [(b, min(blocks_per_chunk, n_blocks - b)) for b in range(0, n_blocks, blocks_per_chunk)]


def run(c: Campaign, samples: int, engine, blocks_per_chunk: int = CHUNK_BLOCKS, progress=None) -> Result:
    """The campaign's Result, its chunks evaluated on `engine` (cluster.Engine); progress(n) after n more samples.

    Each chunk's Tally is added as it comes (in chunk order) and dropped, so
    memory does not grow with the sample count.
    """
    result = Result(c)
    tasks = [(c, first, count, samples) for first, count in chunks(samples, blocks_per_chunk)]
    for tally in engine.results(evaluate_blocks, tasks):
        result.add(tally)
        if progress:
            progress(tally.samples)
    return result


# ---------------------------------------------------------------- the result


class Result:
    """The statistics of a campaign, added up chunk by chunk (percentiles.py: exact extremes and counts,
    percentiles within percentiles.RELATIVE_ERROR)."""

    def __init__(self, campaign: Campaign):
        self.campaign = campaign
        self.samples = 0
        self.streams = {name: Stream() for name in metric_names(campaign)}
        self.short_pulses = 0
        self.short_gaps = 0
        self.sums = np.zeros((8, len(campaign.parameter_names())))

    def add(self, t: Tally) -> None:
        """Add the next chunk's Tally (chunks in order: the sums are added block by block, in block order)."""
        self.samples += t.samples
        for stream, sketch in zip(self.streams.values(), t.sketches):
            stream.add(sketch)
        self.short_pulses += t.short_pulses
        self.short_gaps += t.short_gaps
        for sums in t.sums:
            self.sums += sums

    def sensitivity(self) -> dict[str, float | None]:
        """Share of the worst residual vibration's variance each draw explains alone (R^2 of a quadratic fit).

        Quadratic, not linear: the vibration grows with a frequency error of
        either sign, which a correlation coefficient would score near 0. None
        for a quantity that is not dispersed.
        """
        n = float(self.samples)
        out = {}
        for name, (sx, sx2, sx3, sx4, sy, sxy, sx2y, syy) in zip(self.campaign.parameter_names(), self.sums.T):
            a = np.array([[n, sx, sx2], [sx, sx2, sx3], [sx2, sx3, sx4]])
            rhs = np.array([sy, sxy, sx2y])
            total = syy - sy * sy / n
            if sx2 == 0 or not total > 0 or np.linalg.cond(a) > 1e12:
                out[name] = None
                continue
            explained = float(np.linalg.solve(a, rhs) @ rhs - sy * sy / n)
            out[name] = min(max(explained / total, 0.0), 1.0)
        return out

    def histogram(self) -> dict:
        """Counts of the worst residual vibration in HISTOGRAM_BINS log-spaced bins from its least positive value to its greatest."""
        v = self.streams["vibration"]
        lo, hi = (v.least_positive, v.greatest) if np.isfinite(v.least_positive) else (1e-300, 1.0)
        edges = np.geomspace(lo, hi if hi > lo else lo * 10, HISTOGRAM_BINS + 1)
        return {"metric": "vibration", "edges": edges.tolist(), "counts": v.histogram(edges).tolist()}

    def as_dict(self, spec, schedule: Schedule) -> dict:
        stats = {}
        for name, v in self.streams.items():
            p = v.percentiles(PERCENTILES)
            stats[name] = {"p50": float(p[0]), "p99": float(p[1]), "p99_73": float(p[2]),
                           "worst": float(v.greatest), "worst_sample": int(v.greatest_at)}
        c = self.campaign
        return {
            "schema": SCHEMA,
            "spec": spec.source,
            "spec_sha256": spec.sha256,
            "samples": self.samples,
            "seed": c.dispersion.seed,
            "dispersion": c.dispersion.as_dict(),
            "schedule": {"edges": len(schedule.ticks), "transitions": c.n_transitions,
                         "duration_ticks": schedule.duration_ticks, "tick_rate": schedule.tick_rate,
                         "nominal": schedule.after.as_dict()},
            "statistics": stats,
            "percentile_relative_error": RELATIVE_ERROR,
            "pulses_below_min_on_time": self.short_pulses,
            "gaps_below_min_off_time": self.short_gaps,
            "sensitivity": self.sensitivity(),
            "histogram": self.histogram(),
        }


def summary(result: dict) -> str:
    """Human-readable text of a Result.as_dict()."""
    lines = [f"jetshape montecarlo: {result['spec']}, {result['samples']} samples, seed {result['seed']}",
             f"  {'figure (of the move)':26s} {'50 %':>11s} {'99 %':>11s} {'99.73 %':>11s} {'worst':>11s}  sample"]
    for name, s in result["statistics"].items():
        lines.append(f"  {name:26s} {s['p50']:11.4g} {s['p99']:11.4g} {s['p99_73']:11.4g} {s['worst']:11.4g}  "
                     f"{s['worst_sample']}")
    lines.append(f"  samples with a pulse below timing.min_on_time: {result['pulses_below_min_on_time']}, "
                 f"a gap below timing.min_off_time: {result['gaps_below_min_off_time']}")
    ranked = sorted(((r, k) for k, r in result["sensitivity"].items() if r is not None), reverse=True)
    lines.append("  share of the vibration's variance explained: " + ", ".join(f"{k} {r:.2f}" for r, k in ranked[:4]))
    lines.append("  residual vibration (of the move), samples per bin:")
    edges, counts = result["histogram"]["edges"], result["histogram"]["counts"]
    step = len(counts) // TEXT_BINS
    widest = max(sum(counts[i:i + step]) for i in range(0, len(counts), step)) or 1
    for i in range(0, len(counts), step):
        n = sum(counts[i:i + step])
        lines.append(f"    {edges[i]:9.3g} .. {edges[i + step]:9.3g} {n:9d} {'#' * round(40 * n / widest)}")
    return "\n".join(lines) + "\n"


def figure_png(result: dict) -> bytes:
    """Histogram of the worst residual vibration and the sensitivity bars: the bytes of one PNG."""
    from ..report.report import DPI, PNG_METADATA, pyplot

    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    h = result["histogram"]
    edges = np.asarray(h["edges"])
    ax1.stairs(h["counts"], edges, fill=True)
    ax1.set_xscale("log")
    stats = result["statistics"]["vibration"]
    for key, label in (("p50", "50 %"), ("p99", "99 %"), ("p99_73", "99.73 %")):
        ax1.axvline(stats[key], color="k", lw=0.8, ls="--")
        ax1.annotate(label, (stats[key], 0.95), xycoords=("data", "axes fraction"), rotation=90, fontsize=8)
    ax1.set_xlabel("residual vibration, worst mode (of the move)")
    ax1.set_ylabel("samples")
    ax1.set_title(f"{result['samples']} samples, seed {result['seed']}")
    sens = [(k, r) for k, r in result["sensitivity"].items() if r is not None]
    ax2.barh([k for k, _ in sens], [r for _, r in sens])
    ax2.set_xlim(0, 1)
    ax2.invert_yaxis()
    ax2.set_xlabel("share of the residual vibration's variance explained alone (quadratic fit)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata=PNG_METADATA)
    plt.close(fig)
    return buf.getvalue()

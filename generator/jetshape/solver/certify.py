"""Certify: Pontryagin's switching-function test of time-optimality.

For a linear plant z' = A z + B u with rest start and target and 0 admissible,
a costate lambda(t) = exp(-A^T t) lambda_0 whose switching function
sigma(t) = B^T lambda(t) has, on every interval, the sign that makes the
applied level minimise sigma . u (level at the upper bound where sigma < 0, at
the lower bound where sigma > 0), and vanishes only at the switches, proves the
schedule time-optimal (docs/design.md "Certificate"; paper Eqs. 16-21).

Robust schedules are certified on the plant augmented with the frequency
sensitivities y^(k) = d^k y / dw^k of each constrained mode (k <= r_i); they
obey, by differentiating the modal equation k times,

    y^(k)'' = -(w^2 y^(k) + 2 k w y^(k-1) + k (k-1) y^(k-2))
              - 2 zeta (w y^(k)' + k y^(k-1)')

which is still linear, and the robustness constraints are their rest
conditions at t_f. This check does not reuse the constraint equations the
solver solved: it builds A, B from the plant, takes matrix exponentials, and
finds lambda_0 from the switch instants alone.

The sign test proves the schedule fastest to wherever it ends, so the
certificate also requires that end to be the target at rest (simulated exactly
on the augmented plant).

Rounding. On plants with close modes sigma(t) = R(t) lambda_0 adds up terms
up to 10^9 times larger than max |sigma| (the sensitivities of two modes 1 %
apart nearly coincide, so lambda_0 weighs them with large opposite signs).
Its last digits then depend on how BLAS orders its sums, which differs
between processors and OpenBLAS kernels: a random plant (two modes 0.6 %
apart, second-order robust) was certified on one kernel and refused on
another, its sampled sigma stepped along a recurrence whose error (2e-5 of
max |sigma|) was of the size of the margin (5e-5). So the decision is made
only on quantities that rounding cannot flip:

  - every R(t) is the product of two exponentials scipy computes directly
    (switching_rows), never a long recurrence, whose error compounds with
    the number of steps (there it was 100 times the direct one);
  - each sampled sigma carries a bound on its rounding error,
    ROUNDING_EPS eps sum_j |R(t)_kj lambda_0j| (the largest error measured
    there against an 80-bit evaluation was 97 eps sum |terms|, over 20,000
    samples and OpenBLAS's SkylakeX, Haswell and Sandybridge kernels; the
    recurrence's was 1,069);
  - a sign counts only where |sigma| exceeds RESOLVED times that bound: the
    margin must, every sampled point off the switches must, and the points
    too close to a switch for that (where sigma is within its rounding of
    zero) are covered by the slope at the switch, which must be steep enough
    for that zone to stay inside the interval's switching ends.

A schedule whose sign test is within rounding of failing is thus refused on
every machine; one that passes, passes by a factor RESOLVED above anything a
kernel's rounding can change.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize

from ..model.plant import Plant

NULL_RTOL = 1e-10  # singular values below this fraction of the largest (columns equilibrated) span the costate space
INTERIOR = 0.1  # the margin is read on each interval less this fraction at each switching end
SAMPLES_PER_PERIOD = 64
MIN_SAMPLES = 4000
MARGIN_TOL = 1e-9
ENDPOINT_TOL = 1e-9
# sigma(t_s) is a sum of terms that cancel; on plants with close modes they are
# 10^7 times larger than sigma itself, so "vanishes" is judged against them.
SWITCH_RTOL = 1e-9
ROUNDING_EPS = 256  # |computed sigma - sigma| <= this * eps * sum of |its terms| (module docstring, "Rounding")
RESOLVED = 4  # a sign counts where |sigma| exceeds its rounding bound this many times


@dataclass(frozen=True)
class Certificate:
    certified: bool
    margin: float  # min of sign-corrected sigma / max|sigma| away from the switches
    min_slope: float  # min |sigma'(t_s)| t_f / max|sigma| over the switches
    switch_residual: float  # max over the switches of |sigma_k(t_s)| / sum of |its terms| (_vanishing)
    endpoint_error: float  # max scaled |z(t_f) - target| of the augmented plant (endpoint_deviation)
    costate_dimension: int  # dimension of the costates that vanish at every switch
    states: int  # order of the (augmented) plant the test ran on
    reason: str
    # largest rounding bound on sigma / max|sigma| over the samples: margin and signs count above RESOLVED times it
    rounding: float = 0.0
    # lambda_0 of the test (sigma(t) = (exp(-A t) B)^T lambda_0), when one was found: where
    # a failed test's sigma has the wrong sign is where the structure lacks a pulse.
    costate: np.ndarray | None = field(default=None, compare=False, repr=False)

    def as_dict(self) -> dict:
        d = asdict(self)
        del d["costate"]
        return d


def augmented_blocks(modes, orders) -> list[tuple[int | None, int]]:
    """(mode, k) of each (position, velocity) pair of the augmented state; (None, 0) is rigid."""
    return [(None, 0)] + [(i, k) for i in modes for k in range(orders[i] + 1)]


def augmented_plant(plant: Plant, modes, orders) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the rigid mode, each constrained mode and its sensitivities."""
    blocks = augmented_blocks(modes, orders)
    n = 2 * len(blocks)
    a = np.zeros((n, n))
    b = np.zeros((n, plant.n_inputs))
    a[0, 1] = 1.0
    b[1] = plant.rigid_gain
    index = {blk: 2 * j for j, blk in enumerate(blocks)}
    for (mode, k), row in index.items():
        if mode is None:
            continue
        w, z = plant.omega[mode], plant.zeta[mode]
        a[row, row + 1] = 1.0
        v = row + 1
        a[v, row] -= w * w
        a[v, v] -= 2 * z * w
        if k >= 1:
            prev = index[(mode, k - 1)]
            a[v, prev] -= 2 * k * w
            a[v, prev + 1] -= 2 * z * k
        if k >= 2:
            a[v, index[(mode, k - 2)]] -= k * (k - 1)
        if k == 0:
            b[v] = plant.flex_gain[mode]
    return a, b


def final_state(a, b, times, levels) -> np.ndarray:
    """Exact z(t_f) of z' = A z + B u from rest under piecewise-constant u.

    Van Loan's block exponential exp([[A, B], [0, 0]] h) holds both exp(A h)
    and the input integral, so no quadrature is involved.
    """
    n, m = b.shape
    z = np.zeros(n)
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    for e, u in zip(_expm_stack(block, np.diff(times)), levels[:-1]):
        z = e[:n, :n] @ z + e[:n, n:] @ u
    return z


def endpoint_deviation(plant: Plant, modes, orders, times, levels) -> np.ndarray:
    """Scaled |z(t_f) - target| per augmented state: the rigid pair first, then each mode's.

    Positions are relative to the move, velocities times t_f; the k-th
    frequency sensitivity is multiplied by w^k so every entry is dimensionless.
    """
    a, b = augmented_plant(plant, modes, orders)
    z = final_state(a, b, np.asarray(times, dtype=float), np.asarray(levels, dtype=float).reshape(len(times), -1))
    z[0] -= plant.rigid_target
    return np.abs(z) * state_scale(plant, modes, orders, float(times[-1]))


def state_scale(plant: Plant, modes, orders, tf: float) -> np.ndarray:
    """Factors that make the augmented state dimensionless (endpoint_deviation), per state."""
    blocks = augmented_blocks(modes, orders)
    scale = np.empty(2 * len(blocks))
    for j, (mode, k) in enumerate(blocks):
        w = 1.0 / tf if mode is None else plant.omega[mode]
        scale[2 * j] = w**k
        scale[2 * j + 1] = w ** (k - 1)
    return scale / abs(plant.rigid_target)


def _expm_stack(a, factors) -> np.ndarray:
    """exp(a f) for each f, shape (len(factors), n, n): one scipy call over the stack (scipy computes
    each slice exactly as alone, without the per-call overhead that dominates for small plants)."""
    return scipy.linalg.expm(a[None] * np.asarray(factors, dtype=float)[:, None, None])


def switching_rows(a, b, start: float, step: float, count: int) -> np.ndarray:
    """R(t) at t = start + j step for j < count, shape (count, n_inputs, n).

    With blocks of g = ceil(sqrt(count)) samples,
    R(start + (i g + k) step) = exp(-A (start + i g step)) (exp(-A k step) B):
    about 2 sqrt(count) exponentials, each computed directly by scipy, so
    every sample has the rounding of one product of two (module docstring,
    "Rounding"), however long the grid.
    """
    n, m = b.shape
    g = max(1, int(np.ceil(np.sqrt(count))))
    inner = _expm_stack(-a, [k * step for k in range(g)]) @ b  # (g, n, m)
    blocks = -(-count // g)
    out = np.empty((blocks, g, m, n))
    for i, e in enumerate(_expm_stack(-a, [start + i * g * step for i in range(blocks)])):
        out[i] = (e @ inner).transpose(0, 2, 1)
    return out.reshape(-1, m, n)[:count]


def _wanted_sign(levels, bounds):
    """+1 where sigma must be > 0 (level at lower bound), -1 where < 0, 0 if singular."""
    lo = np.array([bd[0] for bd in bounds])
    hi = np.array([bd[1] for bd in bounds])
    return np.where(np.isclose(levels, hi), -1.0, np.where(np.isclose(levels, lo), 1.0, 0.0))


def certify(plant: Plant, modes, orders, times, levels, bounds) -> Certificate:
    """Switching-function certificate of the schedule (times, levels) with input bounds."""
    times = np.asarray(times, dtype=float)
    levels = np.asarray(levels, dtype=float).reshape(times.size, -1)
    a, b = augmented_plant(plant, modes, orders)
    tf = float(times[-1])
    n = a.shape[0]
    signs = _wanted_sign(levels[:-1], bounds)  # per interval, per input
    if np.any(signs == 0):
        return _fail(n, 0, "an input rests strictly inside its bounds (singular arc)")
    # Each interior edge where input k changes level is a zero of sigma_k.
    switches = []
    for e in range(1, times.size - 1):
        for k in np.flatnonzero(levels[e] != levels[e - 1]):
            switches.append((times[e], int(k)))
    # R(t_s) = (exp(-A t_s) B)^T at each switch: its row k vanishes on the costate
    at_switch = _expm_stack(-a, [t for t, _ in switches])
    switch_rows = [(e @ b).T[k] for e, (_, k) in zip(at_switch, switches)]
    zero_rows = np.array(switch_rows).reshape(-1, n)
    basis = _null_space(zero_rows, n)
    if basis.shape[1] == 0:
        return _fail(n, 0, "no costate vanishes at every switch")
    w_max = float(np.max(plant.omega[list(modes)], initial=0.0))
    count = max(MIN_SAMPLES, int(np.ceil(tf * w_max / (2 * np.pi) * SAMPLES_PER_PERIOD)))
    grid = np.linspace(0.0, tf, count + 1)
    rows = switching_rows(a, b, 0.0, tf / count, grid.size)
    sig_basis = rows @ basis  # (grid, inputs, basis)
    interval = np.clip(np.searchsorted(times, grid, side="right") - 1, 0, times.size - 2)
    want = signs[interval]  # (grid, inputs)
    interior = _interior_mask(grid, times, levels, interval)
    coef = _best_costate(sig_basis, want, interior)
    if coef is None:
        return _fail(n, basis.shape[1], "no costate that vanishes at the switches has the required signs")
    sigma = sig_basis @ coef
    scale = float(np.max(np.abs(sigma)))
    if scale == 0:
        return _fail(n, basis.shape[1], "the switching function is identically zero")
    lam0 = basis @ coef / scale
    signed = want * sigma / scale
    resolved = RESOLVED * ROUNDING_EPS * np.finfo(float).eps * (np.abs(rows) @ np.abs(lam0))  # (grid, inputs)
    margin = float(np.min(signed[interior]))
    switch_res = max((_vanishing(row, lam0) for row in switch_rows), default=0.0)
    slopes = [abs(float((-(e @ a @ b).T)[k] @ lam0)) * tf for e, (_, k) in zip(at_switch, switches)]
    min_slope = min(slopes, default=np.inf)
    # Within `near` of a switch sigma = slope (t - t_s) is within its resolved rounding of zero:
    # there the slope proves the sign, so that zone must lie inside the interval's switching ends.
    off_switch = np.ones_like(signed, dtype=bool)
    steep = True
    for (t, k), slope in zip(switches, slopes):
        near = 2 * float(np.max(resolved[:, k])) * tf / max(slope, 1e-300)
        e = int(np.searchsorted(times, t))
        steep &= near < INTERIOR * min(times[e] - times[e - 1], times[e + 1] - times[e])
        off_switch[np.abs(grid - t) <= near, k] = False
    wrong = np.any(signed[off_switch] <= resolved[off_switch])
    endpoint = float(np.max(endpoint_deviation(plant, modes, orders, times, levels)))
    rounding = float(np.max(resolved)) / RESOLVED
    ok = (margin > max(MARGIN_TOL, RESOLVED * rounding) and not wrong and steep and min_slope > MARGIN_TOL
          and switch_res < SWITCH_RTOL and endpoint < ENDPOINT_TOL)
    reason = (
        "switching function has the sign of -u on every interval and vanishes only at the switches;"
        " the schedule ends at the target at rest"
    )
    if not ok:
        reason = _why_not(margin, wrong, min_slope if steep else 0.0, switch_res, endpoint, rounding)
    return Certificate(ok, margin, float(min_slope), switch_res, endpoint, basis.shape[1], n, reason, rounding, lam0)


def _fail(n, dim, reason):
    return Certificate(False, float("-inf"), 0.0, float("inf"), float("inf"), dim, n, reason)


def _why_not(margin, wrong, min_slope, switch_res, endpoint, rounding):
    if endpoint >= ENDPOINT_TOL:
        return f"optimal only for where it ends: the schedule misses the target or leaves motion (deviation {endpoint:.3g})"
    if wrong or margin <= max(MARGIN_TOL, RESOLVED * rounding):
        return (f"switching function has the wrong sign or an extra zero, or is within rounding of one"
                f" (margin {margin:.3g}, rounding {rounding:.2g})")
    if min_slope <= MARGIN_TOL:
        return "switching function touches zero without crossing at a switch, or crosses within rounding of that"
    return f"switching function does not vanish at a switch (residual {switch_res:.3g})"


def _vanishing(row, lam0):
    """|row . lam0| relative to the terms it sums: 0 is an exact zero, eps its rounding floor."""
    terms = row * lam0
    size = float(np.sum(np.abs(terms)))
    return abs(float(np.sum(terms))) / size if size > 0 else 0.0


def _null_space(rows, n):
    """Costates lambda_0 with rows @ lambda_0 = 0, found on equilibrated columns.

    The states of a long, robust maneuver differ in size by orders of
    magnitude (the k-th frequency sensitivity grows like t_f^k), and so do
    the columns of `rows`; the rank test is only scale-free once each column
    has unit norm. The basis is mapped back to the original coordinates.
    """
    if rows.size == 0:
        return np.eye(n)
    col = np.linalg.norm(rows, axis=0)
    col[col == 0] = 1.0
    _, s, vt = np.linalg.svd(rows / col)
    rank = int(np.sum(s > NULL_RTOL * s[0]))
    basis = vt[rank:].T / col[:, None]
    return basis / np.maximum(np.linalg.norm(basis, axis=0), 1e-300)


def _interior_mask(grid, times, levels, interval):
    """Grid points away from each input's own switches by INTERIOR of the interval length."""
    lo, hi = times[interval], times[interval + 1]
    length = hi - lo
    mask = np.ones((grid.size, levels.shape[1]), dtype=bool)
    for k in range(levels.shape[1]):
        starts_switch = np.r_[False, levels[1:-1, k] != levels[:-2, k]][interval]
        ends_switch = (levels[interval + 1, k] != levels[interval, k]) & (interval + 1 < times.size - 1)
        near_lo = starts_switch & (grid - lo < INTERIOR * length)
        near_hi = ends_switch & (hi - grid < INTERIOR * length)
        mask[:, k] = ~(near_lo | near_hi)
    return mask


def _best_costate(sig_basis, want, interior):
    """Costate coefficients maximising the least sign-corrected sigma at interior points."""
    d = sig_basis.shape[2]
    if d == 1:
        signed = (want[..., None] * sig_basis)[interior][:, 0]
        return np.array([1.0 if np.median(signed) >= 0 else -1.0])
    # Several costates fit the switch instants: pick the one with the widest margin (an LP).
    rows = (want[..., None] * sig_basis)[interior]  # (m, d): want * sigma >= s
    rows = rows / np.max(np.abs(rows))
    return _widest_margin(rows)


# Rows of the margin LP given to HiGHS at first, and added per round: a few
# thousand samples hold only d + 1 active rows, and HiGHS takes 0.5 s on
# 8,000 rows where it takes milliseconds on a few hundred.
LP_ROWS = 256
LP_ROUNDS = 32


def _widest_margin(rows):
    """max s over |c| <= 1 with rows @ c >= s, by adding violated rows to a subset.

    The subset's LP is a relaxation of the full one, so its optimum is the
    full optimum as soon as no row outside it is violated; the rounds stop
    then, and the full LP is solved if they run out.
    """
    chosen = np.unique(np.linspace(0, rows.shape[0] - 1, min(LP_ROWS, rows.shape[0])).astype(int))
    for _ in range(LP_ROUNDS):
        x = _margin_lp(rows[chosen])
        if x is None:
            return None
        slack = rows @ x[:-1] - x[-1]
        violated = np.setdiff1d(np.flatnonzero(slack < -1e-12), chosen)
        if violated.size == 0:
            return x[:-1] if x[-1] > 0 else None
        chosen = np.union1d(chosen, violated[np.argsort(slack[violated])[:LP_ROWS]])
    x = _margin_lp(rows)
    return x[:-1] if x is not None and x[-1] > 0 else None


def _margin_lp(rows):
    d = rows.shape[1]
    res = scipy.optimize.linprog(
        c=np.r_[np.zeros(d), -1.0],
        A_ub=np.column_stack([-rows, np.ones(rows.shape[0])]),
        b_ub=np.zeros(rows.shape[0]),
        bounds=[(-1, 1)] * d + [(None, 1)],
        method="highs",
    )
    return res.x if res.success else None

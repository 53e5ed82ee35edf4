"""Envelope: the [onboard] envelope verified on the ground before a re-solver ships (docs/resolve.md).

At every point of a grid over the envelope (`onboard.verify_grid` points per
axis: one axis per flexible mode, one for the move) and at
`onboard.verify_random` random points off it, the generated C itself --
compiled for this host and called through ctypes (OnboardBuild), so what is
checked is the code that flies, not a model of it -- re-solves, and its
answer must be the certified optimum at that point:

  1. its root, polished in double by Newton on the same square system, must
     pass the independent checks and carry the optimality certificate
     (attempts.attempt: exact simulation, then Pontryagin's conditions on the
     plant with its sensitivity states, which for this linear plant prove
     the schedule time-optimal over every switch structure);
  2. the time of every on-board transition (each jet opening or closing)
     must be within TIME_TOL of the certified root's;
  3. the on-board quantizer must turn it into edges (E_QUANTIZE where the
     optimum switches twice within one tick fails the point: it would be a
     flight-time refusal inside the verified envelope);
  4. the on-board solve must have reached its answer in at most
     onboard.verify_iterations Newton iterations.

The answer is the root of one of the switch structures of the start table
(resolve_cells.py): the one the on-board code reports, whose square system
the ground polishes and certifies.

The start table is refined where the check fails (checked): every leaf of
its partition holding a failing point is halved at the midpoint of one axis
(split_axis), up to onboard.max_depth splits below its cell, and the new
table checked again; a point whose on-board answer is the same as before is
not judged again. A point whose certified optimum cannot fly (it does not
quantize) splits nothing: no start table makes it fly.

Where the on-board solve fails, or its root does not certify, the full
ground solver (solve.solve, multi-start plus the LP bound's structure
search) says what the optimum there is, for the message. A failing point
makes `generate` refuse (EnvelopeError, exit 3) naming where, or with
`--shrink-envelope` ship the largest box of verified points that holds the
nominal design (largest_box).
"""
from __future__ import annotations

import ctypes
import dataclasses
import itertools
import subprocess
import tempfile
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..emit import codegen
from . import cc, flash, resolve_cells, resolve_codegen
from ..util import progress, resources
from ..util.errors import EnvelopeError, NoSolution

TIME_TOL = {"double": 1e-9, "float": 1e-4}  # s: an on-board edge time this close to the ground's agrees
FAILURES_LISTED = 8  # failing points an error message names one by one
SHRINK_ROUNDS = 3  # --shrink-envelope: boxes tried, each checked again with its own start table


@dataclass(frozen=True)
class Box:
    frequency_scale: tuple[tuple[float, float], ...]  # one (lo, hi) per flexible mode
    displacement_scale: tuple[float, float]

    @property
    def axes(self) -> tuple[tuple[float, float], ...]:
        return self.frequency_scale + (self.displacement_scale,)

    def contains(self, coords) -> bool:
        return all(lo <= c <= hi for c, (lo, hi) in zip(coords, self.axes))

    def as_dict(self) -> dict:
        return {"frequency_scale": [list(r) for r in self.frequency_scale],
                "displacement_scale": list(self.displacement_scale)}

    def text(self) -> str:
        freq = ", ".join(f"frequency_scale[{i}] = [{lo:.6g}, {hi:.6g}]" for i, (lo, hi) in enumerate(self.frequency_scale))
        lo, hi = self.displacement_scale
        return f"{freq}, displacement_scale = [{lo:.6g}, {hi:.6g}]"


@dataclass(frozen=True)
class Point:
    coords: tuple[float, ...]  # frequency scale of each flexible mode, then the displacement scale
    index: tuple[int, ...] | None  # grid index per axis; None off the grid

    @property
    def freq(self) -> tuple[float, ...]:
        return self.coords[:-1]

    @property
    def disp(self) -> float:
        return self.coords[-1]

    def text(self) -> str:
        return f"frequency scale {', '.join(f'{c:.6g}' for c in self.freq)}, displacement scale {self.disp:.6g}"


@dataclass(frozen=True)
class Outcome:
    point: Point
    status: str  # the on-board status name ("OK", "E_ORDERING", ...)
    iterations: int  # on-board Newton iterations to the answer
    solves: int  # starts the on-board code solved from (the cell's)
    structure: int  # the answer's switch structure (its index in the start table)
    error: float  # s, largest transition-time difference from the certified root (inf: none to compare)
    why: str  # empty when the two agree
    leaf: int = 0  # the start table's leaf the on-board code solved in
    flyable: bool = True  # False: the certified optimum itself does not quantize (no start table helps)

    @property
    def agrees(self) -> bool:
        return not self.why


@dataclass(frozen=True)
class Verification:
    declared: Box
    verified: Box  # the declared box, or with --shrink-envelope the largest verified one
    precision: str
    grid: int
    cells: int  # start-table cells per axis, each the root of a k-d tree
    structures: int  # switch structures of the start table
    outcomes: tuple[Outcome, ...]  # the check of the verified envelope
    declared_failures: int  # points of the declared envelope's check that failed
    iterations_allowed: int  # onboard.verify_iterations
    footprint: flash.Footprint  # the shipped re-solver's data, measured
    max_table_bytes: int  # onboard.max_table_bytes; 0: no budget
    leaves: int = 0  # of the start table's k-d trees (cells^dims without a split)
    depth: int = 0  # splits from a cell to the deepest leaf
    max_depth: int = 0  # onboard.max_depth

    @property
    def shrunk(self) -> bool:
        return self.verified != self.declared

    def as_dict(self) -> dict:
        """The manifest's "onboard_verification": what was checked where, and how well it agreed."""
        errors = [o.error for o in self.outcomes]
        iterations = [o.iterations for o in self.outcomes]
        return {
            "declared_envelope": self.declared.as_dict(),
            "verified_envelope": self.verified.as_dict(),
            "shrunk": self.shrunk,
            "precision": self.precision,
            "time_tolerance_s": TIME_TOL[self.precision],
            "grid_points_per_axis": self.grid,
            "points_checked": len(self.outcomes),
            "declared_points_failed": self.declared_failures,
            "start_cells_per_axis": self.cells,
            "start_leaves": self.leaves,
            "tree_depth": self.depth,
            "max_depth": self.max_depth,
            "max_time_error_s": float(max(errors)),
            "max_iterations": int(max(iterations)),
            "iterations_allowed": self.iterations_allowed,
            "mean_iterations": float(np.mean(iterations)),
            "max_solves": int(max(o.solves for o in self.outcomes)),
            "switch_structures": self.structures,
            "structures_answering": len({o.structure for o in self.outcomes}),
            "max_table_bytes": self.max_table_bytes or None,
            "flash": self.footprint.as_dict(),
        }


# ------------------------------------------------------------------ points


def points(onboard, seed: int) -> list[Point]:
    """The grid over the envelope, then the random points (uniform inside it, fixed by `seed`)."""
    box = declared(onboard)
    axes = [np.linspace(lo, hi, onboard.verify_grid) for lo, hi in box.axes]
    grid = [Point(tuple(float(axes[k][i]) for k, i in enumerate(idx)), idx)
            for idx in itertools.product(range(onboard.verify_grid), repeat=len(axes))]
    rng = np.random.default_rng(seed)
    lo = np.array([a[0] for a in box.axes])
    hi = np.array([a[1] for a in box.axes])
    extra = [Point(tuple(float(v) for v in lo + rng.random(lo.size) * (hi - lo)), None)
             for _ in range(onboard.verify_random)]
    return grid + extra


def declared(onboard) -> Box:
    return Box(tuple(tuple(r) for r in onboard.frequency_scale), tuple(onboard.displacement_scale))


def scaled_spec(spec, point: Point):
    """The spec whose plant has the point's frequencies and move: what the ground solves."""
    return resolve_cells.scaled_spec(spec, point.freq, point.disp)


# ------------------------------------------------------- the on-board code


class OnboardBuild:
    """The generated re-solver and the runtime built as a shared library of this host, called by ctypes.

    The same C as on board, compiled without fast-math (ISO C99: no
    contraction into fused multiply-adds), so each operation rounds as the
    flight build's does; sin and cos are the host's libm.
    """

    def __init__(self, files: dict[str, bytes], prefix: str, n_z: int):
        self.n_z = n_z  # the largest of the structures
        self._dir = tempfile.TemporaryDirectory(prefix="jetshape-envelope-")
        d = Path(self._dir.name)
        for name, data in files.items():
            if name.endswith((".c", ".h")):
                (d / name).write_bytes(data)
        shim = d / "envelope_shim.c"
        shim.write_text(codegen.environment().get_template("envelope_shim.c.j2").render(prefix=prefix, PREFIX=prefix.upper()))
        runtime = resources.runtime_dir()
        sources = [d / f"{prefix}_resolve.c", d / f"{prefix}_resolve_casadi.c", shim,
                   *sorted(runtime.glob("jet_*.c"))]
        lib = d / "resolve.so"
        cmd = [cc.compiler(), "-std=c99", "-O2", "-fPIC", "-shared", f"-I{runtime}", f"-I{d}",
               *map(str, sources), "-o", str(lib), "-lm"]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            raise EnvelopeError(f"onboard: the re-solver did not build for the envelope check: {run.stderr.strip()}")
        self._lib = ctypes.CDLL(str(lib))
        self._lib.jetshape_envelope_solve.restype = ctypes.c_int32
        self._lib.jetshape_envelope_solve.argtypes = [ctypes.POINTER(ctypes.c_double), ctypes.c_double,
                                                      ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_uint32)]
        self._lib.jetshape_envelope_status.restype = ctypes.c_char_p
        self._lib.jetshape_envelope_status.argtypes = [ctypes.c_int32]

    def solve(self, point: Point) -> tuple[str, np.ndarray, tuple[int, int, int]]:
        """(status name, z, (structure, iterations, solves)) of the on-board re-solve at the point."""
        return self.solve_and_quantize(point)[:3]

    def solve_and_quantize(self, point: Point) -> tuple[str, np.ndarray, tuple[int, int, int], str, int]:
        """solve()'s answer, the status of quantizing it into edges as the image builder does, and the
        start table's leaf it was solved in."""
        freq = (ctypes.c_double * len(point.freq))(*point.freq)
        z = (ctypes.c_double * self.n_z)()
        counts = (ctypes.c_uint32 * 5)()
        st = self._lib.jetshape_envelope_solve(freq, point.disp, z, counts)
        name = self._lib.jetshape_envelope_status
        return (name(st).decode(), np.array(z[:]), tuple(int(c) for c in counts[:3]), name(counts[3]).decode(),
                int(counts[4]))

    def close(self) -> None:
        self._dir.cleanup()


# ---------------------------------------------------------------- the check

def transition_times(system, x) -> np.ndarray:
    """The time of every on-board transition (resolve_codegen.edge_time), s: what the quantizer rounds.

    Compared rather than the Solution's edges, which merge edges that meet and
    snap pulse ends to t_f by relative thresholds, so two roots 1e-13 s apart
    may list a different number of them.
    """
    return np.array([float(resolve_codegen.edge_time(t.time, x, "double")) for t in system.transitions])


def ground_text(spec, point: Point, bound) -> str:
    """What the full ground solver finds at the point, for a failure's message."""
    from ..solver.solve import solve

    try:
        sol = solve(scaled_spec(spec, point), bound=bound)
    except NoSolution as e:
        return f"the ground solver finds no solution ({e})"
    if not sol.shippable:
        return f"the ground solver finds no certified optimum ({sol.refusal()})"
    return f"the certified optimum is {sol.tf:.6f} s with {sol.times.size} edges ({sol.structure.source} structure)"


def judge(spec, solution, table, point: Point, status: str, z, counts, bound, explain=True,
          quantized="OK", leaf=0) -> Outcome:
    """One point's outcome: is the on-board answer (status, z, counts) the certified optimum there,
    and does it quantize (`quantized`: the on-board quantizer's status for it)?

    `counts` is (structure, iterations, solves) as the on-board code reports
    them; `table` the start table (resolve_cells.StartTable) it was built with.
    A failure's message says what the ground solver finds there unless `explain` is off.
    For a solution shipped uncertified (--allow-uncertified) the certificate is not
    asked of the on-board roots either, only the independent checks.
    """
    structure, iterations, solves = counts
    tol = TIME_TOL[spec.onboard.precision]

    def outcome(error, why, flyable=True):
        return Outcome(point, status, iterations, solves, structure, error, why, leaf, flyable)

    def ground():
        return ground_text(spec, point, bound) if explain else "not explained"

    if status != "OK":
        return outcome(float("inf"), f"on board {status}; {ground()}")
    system = table.systems[structure]
    z = np.asarray(z[:system.n_z], dtype=float)
    # the root polished in double at the scaled plant's omegas and target, as the on-board code forms them
    ref = resolve_cells.ground_attempt(spec, system, point.freq, point.disp, z)
    if ref is None:
        return outcome(float("inf"), f"on board a root of structure {structure} that, polished, leaves it; {ground()}")
    x = z[:system.n_x]
    if not (ref.certified if solution.shippable else ref.failed is None):
        why = ref.failed or ref.certificate.reason
        return outcome(float("inf"), f"on board {ref.tf:.6f} s (structure {structure}), not the certified "
                                     f"optimum ({why}); {ground()}")
    error = float(np.max(np.abs(transition_times(system, x) - transition_times(system, ref.x))))
    if not error <= tol:
        return outcome(error, f"on-board edge times {error:.3g} s from the certified optimum's ({ref.tf:.9f} s)")
    if quantized != "OK":
        # the optimum itself cannot fly at this tick rate here (two switches in one tick, a valve rule)
        return outcome(error, f"the certified optimum ({ref.tf:.9f} s, structure {structure}) does not quantize "
                              f"on board: {quantized} (two switches within one tick or a valve rule broken)", False)
    cap = spec.onboard.verify_iterations
    if iterations > cap:
        return outcome(error, f"on board the certified optimum, but after {iterations} Newton iterations "
                              f"(at most {cap} verify, onboard.verify_iterations; a finer start table, "
                              f"onboard.cells or onboard.max_depth, needs fewer)")
    return outcome(error, "")


def check(spec, solution, built, bound=None, previous=None) -> tuple[list[Outcome], dict]:
    """(every point's outcome, each point's answer: point -> (its key, Outcome, the raw answer));
    `built` = (files, start table), the rendered re-solver for (spec, solution).

    A point whose on-board answer (status, root, structure, iterations, starts
    solved, quantizing) is that of `previous` (an earlier table's answers) keeps
    its outcome: the judgment is a function of the answer. Failures are not
    explained (explained() does that for the ones a message lists).
    """
    files, table = built
    build = OnboardBuild(files, spec.prefix, max(s.n_z for s in table.systems))
    previous = previous or {}
    try:
        out, answers = [], {}
        checking = points(spec.onboard, int(spec.sha256[:16], 16))
        for point in checking:
            raw = build.solve_and_quantize(point)
            status, z, counts, quantized, leaf = raw
            key = (status, table.systems[counts[0]].key if status == "OK" else None, z.tobytes(), counts[1:],
                   quantized)
            old = previous.get(point)
            if old is not None and old[0] == key:
                o = dataclasses.replace(old[1], structure=counts[0], leaf=leaf)
            else:
                o = judge(spec, solution, table, point, status, z, counts, bound, False, quantized, leaf)
            answers[point] = (key, o, raw)
            out.append(o)
            progress.verified(len(out), len(checking))
        return out, answers
    finally:
        build.close()


def explained(spec, solution, table, outcomes: list[Outcome], answers: dict, bound) -> list[Outcome]:
    """The outcomes with the first FAILURES_LISTED failures judged again, saying what the ground finds there."""
    listed = {id(o) for o in failures(outcomes)[:FAILURES_LISTED]}
    out = []
    for o in outcomes:
        if id(o) in listed:
            status, z, counts, quantized, leaf = answers[o.point][2]
            o = judge(spec, solution, table, o.point, status, z, counts, bound, True, quantized, leaf)
        out.append(o)
    return out


def split_axis(partition, node: int, coords: list) -> int:
    """The axis to halve a leaf along: its longest side (in units of the envelope's), and among equal
    sides the one along which its failing points (`coords`) lie furthest from its centre on average,
    so that the half holding them is the smaller region; the first on a tie."""
    n = partition.nodes[node]
    widths = [hi - lo for lo, hi in zip(n.lo, n.hi)]
    box = partition.box(node)
    offsets = [abs(float(np.mean([(c[a] - 0.5 * (lo + hi)) / (hi - lo) for c in coords])))
               for a, (lo, hi) in enumerate(box)]
    return max(range(len(widths)), key=lambda a: (widths[a], offsets[a], -a))


def refined(partition, outcomes: list[Outcome], max_depth: int):
    """(the partition with each leaf halved that holds a failing point a finer table may help, below
    max_depth splits; None if none is; the nodes of the failing leaves already max_depth deep)."""
    bad = defaultdict(list)
    for o in failures(outcomes):
        if o.flyable:
            bad[o.leaf].append(o.point.coords)
    leaves = partition.leaves
    splits, deepest = {}, []
    for leaf, coords in sorted(bad.items()):
        node = leaves[leaf]
        if partition.nodes[node].depth < max_depth:
            splits[node] = split_axis(partition, node, coords)
        else:
            deepest.append(node)
    return (partition.split(splits) if splits else None), deepest


def largest_box(box: Box, grid: int, outcomes: list[Outcome]) -> Box | None:
    """The largest box (volume relative to `box`) with corners on the grid, holding scale 1 on every
    axis, inside which every checked point agrees; None when there is none."""
    axes = [np.linspace(lo, hi, grid) for lo, hi in box.axes]
    good = np.ones((grid,) * len(axes), dtype=bool)
    for o in outcomes:
        if o.point.index is not None and not o.agrees:
            good[o.point.index] = False
    off_grid_bad = [o.point.coords for o in outcomes if o.point.index is None and not o.agrees]
    spans = []
    for a, (lo, hi) in zip(axes, box.axes):
        ranges = [(i, j) for i in range(grid) for j in range(i, grid) if a[i] <= 1.0 <= a[j]]
        spans.append([(i, j, (a[j] - a[i]) / (hi - lo) if hi > lo else 1.0) for i, j in ranges])
    candidates = sorted(itertools.product(*spans), key=lambda c: -float(np.prod([s[2] for s in c])))
    for cand in candidates:
        if not good[tuple(slice(i, j + 1) for i, j, _ in cand)].all():
            continue
        found = Box(tuple((float(axes[k][i]), float(axes[k][j])) for k, (i, j, _) in enumerate(cand[:-1])),
                    (float(axes[-1][cand[-1][0]]), float(axes[-1][cand[-1][1]])))
        if not any(found.contains(c) for c in off_grid_bad):
            return found
    return None


def region_text(box: Box, failures: list[Outcome], checked: int) -> str:
    """Where the check failed: the box the failing points span, and the first of them one by one."""
    coords = np.array([o.point.coords for o in failures])
    span = Box(tuple((float(lo), float(hi)) for lo, hi in zip(coords.min(axis=0)[:-1], coords.max(axis=0)[:-1])),
               (float(coords[:, -1].min()), float(coords[:, -1].max())))
    lines = [f"onboard: the re-solver does not reproduce the certified ground optimum at {len(failures)} of "
             f"{checked} checked points of the envelope {box.text()}; they span {span.text()}:"]
    lines += [f"  {o.point.text()}: {o.why}" for o in failures[:FAILURES_LISTED]]
    if len(failures) > FAILURES_LISTED:
        lines.append(f"  ... and {len(failures) - FAILURES_LISTED} more")
    return "\n".join(lines)


def failures(outcomes: list[Outcome]) -> list[Outcome]:
    return [o for o in outcomes if not o.agrees]


def with_cells(spec, cells: int):
    return dataclasses.replace(spec, onboard=dataclasses.replace(spec.onboard, cells=cells))


def table_text(partition) -> str:
    cells = partition.cells
    leaves = len(partition.leaves)
    return (f"{cells} cell{'s' if cells != 1 else ''} per axis" +
            (f", {leaves} leaves at most {partition.depth} splits deep" if partition.depth else ""))


def over_budget_text(spec, size, partition, region: str) -> str:
    o = spec.onboard
    return (f"onboard.max_table_bytes = {o.max_table_bytes}: the re-solver would need {size.total} bytes "
            f"(start table {size.start_table} bytes for {table_text(partition)}, "
            f"{size.starts} starts; {len(size.structures)} switch structures {sum(size.structures)} bytes; "
            f"shared {size.shared + size.descriptors} bytes; {size.measured_by}) {region}")


def depth_text(spec, partition, deepest: list[int]) -> str:
    boxes = "; ".join(Box(b[:-1], b[-1]).text() for b in (partition.box(n) for n in deepest[:FAILURES_LISTED]))
    more = f"; ... and {len(deepest) - FAILURES_LISTED} more" if len(deepest) > FAILURES_LISTED else ""
    return (f"onboard.max_depth = {spec.onboard.max_depth}: {len(deepest)} leaves of the start table that deep "
            f"still fail: {boxes}{more}")


def checked(spec, solution, render, bound):
    """(spec with its start-table cells chosen, the check's outcomes, its (files, start table), its
    Footprint, why the table was not refined further where it fails: "" or the flash budget or
    onboard.max_depth).

    The spec's onboard.cells (0: 1) per axis, each cell refined (refined())
    until every point agrees or no failing leaf may be split. With
    onboard.max_table_bytes only tables that fit count: where the next
    refinement would not, the last that fits is the one checked, and its
    failures are the region that drives the size. `render(spec, partition)`
    gives the re-solver's (files, start table) for a spec and partition.
    """
    o = spec.onboard
    budget = o.max_table_bytes
    chosen = with_cells(spec, o.cells or 1)
    partition = resolve_cells.Partition.grid(o, chosen.onboard.cells)
    fitted, answers, note = None, None, ""
    while True:
        built = render(chosen, partition)
        size = _footprint(built, spec.prefix) if budget else None  # without a budget only the last is measured
        if budget and size.total > budget:
            if fitted is None:
                raise EnvelopeError(over_budget_text(chosen, size, partition,
                                                     f"for the envelope {declared(o).text()}"))
            note = over_budget_text(chosen, size, partition, "to refine the start table where it fails")
            built, size, outcomes, answers = fitted
            break
        outcomes, answers = check(chosen, solution, built, bound, answers)
        fitted = built, size, outcomes, answers
        partition, deepest = refined(partition, outcomes, o.max_depth)
        if partition is None:
            note = depth_text(spec, built[1].partition, deepest) if deepest else ""
            break
    outcomes = explained(chosen, solution, built[1], outcomes, answers, bound)
    return chosen, outcomes, built, size or _footprint(built, spec.prefix), note


def _footprint(built, prefix: str) -> flash.Footprint:
    files, table = built
    return flash.measure(files, prefix, len(table.systems), table.n_starts)


def verify(spec, solution, render, shrink: bool, bound=None):
    """(Verification, the spec to generate for: cells chosen, with `shrink` perhaps a smaller envelope,
    the verified re-solver's files).

    EnvelopeError unless the declared envelope verifies or, with `shrink`, a
    verified box holding the nominal design is found (each box tried is
    checked again with its own start table, within the flash budget).
    """
    o = spec.onboard
    box = declared(o)
    chosen, outcomes, built, size, note = checked(spec, solution, render, bound)
    first = len(failures(outcomes))
    for _ in range(SHRINK_ROUNDS if shrink else 0):
        best = largest_box(declared(chosen.onboard), o.verify_grid, outcomes) if failures(outcomes) else None
        if best is None:
            break
        chosen, outcomes, built, size, note = checked(with_envelope(spec, best), solution, render, bound)
    bad = failures(outcomes)
    if bad:
        best = largest_box(declared(chosen.onboard), o.verify_grid, outcomes)
        hint = ("\nno verified box holds the nominal design" if best is None else
                f"\nthe largest verified box holding the nominal design is {best.text()}"
                + (" (--shrink-envelope writes it)" if not shrink else ""))
        raise EnvelopeError(region_text(declared(chosen.onboard), bad, len(outcomes))
                            + (f"\n{note}" if note else "") + hint)
    files, table = built
    partition = table.partition
    return Verification(box, declared(chosen.onboard), o.precision, o.verify_grid, chosen.onboard.cells,
                        len(table.systems), tuple(outcomes), first, o.verify_iterations, size,
                        o.max_table_bytes, len(partition.leaves), partition.depth, o.max_depth), chosen, files


def with_envelope(spec, box: Box):
    """The spec with its [onboard] envelope replaced by `box` (what --shrink-envelope generates for)."""
    onboard = dataclasses.replace(spec.onboard, frequency_scale=box.frequency_scale,
                                  displacement_scale=box.displacement_scale)
    return dataclasses.replace(spec, onboard=onboard)

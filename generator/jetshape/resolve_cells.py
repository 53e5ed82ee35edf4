"""Resolve cells: the start table of the on-board re-solver, a switch structure per cell (docs/resolve.md).

The envelope is cut into `cells` cells per axis. At each cell's centre the
certified ground optimum gives the cell its own switch structure and,
polished on that structure's square system, the root Newton starts from on
board. The least-time structure can change inside a cell, so a cell also
lists the other structures certified optimal at its corners (anchored
there) and those of the cells next to it, each root followed on the ground
from that cell's own root towards the face (or corner) the two cells share,
as far as it exists; one start per structure. On board every start of the cell is solved and
the least t_f among the roots that keep their structure wins (docs/resolve.md
says why that is the optimum). The envelope check (envelope.py) verifies the
result.

Every start is a root z_a at its anchor p_a and the root's sensitivity
dz/dp = -(dF/dz)^-1 dF/dp there, with which the on-board start
z = z_a + slope (p - p_a) is second-order accurate in the distance from the
anchor.
"""
from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import resolve_system
from .errors import NoSolution
from .problem import Case2
from .resolve_system import SquareSystem

CONTINUATION_STEPS = 8  # from a known root to a cell's centre, on the ground
ROOT_TOL = 1e-10  # a start's residual must be this small at its centre


@dataclass(frozen=True)
class Start:
    structure: int  # index into StartTable.systems
    p: np.ndarray  # the anchor: the parameters the root is at
    z: np.ndarray  # the root there
    slope: np.ndarray  # dz/dp there, (n_z, n_p)


@dataclass
class StartTable:
    systems: list  # [SquareSystem], one per switch structure; systems[0] the shipped solution's
    cells: list  # per cell, in cell_centres' order: [Start], the cell's own structure first

    @property
    def n_starts(self) -> int:
        return sum(len(c) for c in self.cells)


def scaled_spec(spec, freq_scale, disp_scale):
    """The spec whose plant has these frequency scales (one per flexible mode) and move: what the ground solves."""
    plant = spec.plant.with_frequency_scale(tuple(freq_scale)).with_target(spec.plant.rigid_target * disp_scale)
    moved = None if spec.final_position is None else tuple(x * disp_scale for x in spec.final_position)
    return dataclasses.replace(spec, plant=plant, final_position=moved)


def cell_centres(onboard, cells: int) -> list[tuple[float, ...]]:
    """Scales at the centre of every start-table cell, in the C's order (row-major, the move's axis last)."""
    axes = [tuple(r) for r in onboard.frequency_scale] + [tuple(onboard.displacement_scale)]
    ticks = [[lo + (i + 0.5) * (hi - lo) / cells for i in range(cells)] for lo, hi in axes]
    return [tuple(c) for c in itertools.product(*ticks)]


def neighbours(index: int, cells: int, dims: int) -> list[int]:
    """The cells next to cell `index` (every axis index within one), in cell order, itself excluded."""
    own = np.unravel_index(index, (cells,) * dims)
    out = []
    for step in itertools.product((-1, 0, 1), repeat=dims):
        idx = tuple(int(i + s) for i, s in zip(own, step))
        if any(step) and all(0 <= i < cells for i in idx):
            out.append(int(np.ravel_multi_index(idx, (cells,) * dims)))
    return sorted(out)


class GroundOptima:
    """The certified ground optimum at each point asked for, solved once: the cells' structures.

    One per plant: the envelope check renders the start table for several
    cell counts and envelopes, and a point seen before (the centres and
    corners of C cells are corners of 2C) is not solved again.
    """

    def __init__(self, bound=None):
        self.bound = bound
        self._solved = {}
        self.roots = {}  # point -> (SquareSystem, certified root) or None: _certified_root's answers

    def at(self, spec, centre):
        """(scaled spec, certified Solution) at the centre, or None where the ground certifies nothing."""
        from .solve import solve

        if centre not in self._solved:
            scaled = scaled_spec(spec, centre[:-1], centre[-1])
            try:
                sol = solve(scaled, bound=self.bound)
            except NoSolution:
                sol = None
            self._solved[centre] = (scaled, sol) if sol is not None and sol.shippable else None
        return self._solved[centre]


def _slope_function(system: SquareSystem) -> ca.Function:
    z = ca.SX.sym("z", system.n_z)
    p = ca.SX.sym("p", system.n_p)
    return ca.Function("Fp", [z, p], [ca.densify(ca.jacobian(system.residual(z, p), p))])


def _reached(system: SquareSystem, z, p) -> bool:
    r = np.array(system.residual(z, p)).ravel()
    return bool(np.all(np.isfinite(r)) and np.max(np.abs(r)) <= ROOT_TOL)


def reach(system: SquareSystem, z, p_from, p_to) -> tuple[np.ndarray, np.ndarray] | None:
    """(root, p) as far towards p_to as the root at p_from is followed in CONTINUATION_STEPS Newton
    solves (p_to itself if it gets there); None if lost at the first step."""
    last = None
    for j in range(1, CONTINUATION_STEPS + 1):
        p = p_from + (p_to - p_from) * j / CONTINUATION_STEPS
        z = resolve_system.newton_root(system, z, p)
        if not _reached(system, z, p):
            break
        last = (z, p_to if j == CONTINUATION_STEPS else p)
    return last


def follow(system: SquareSystem, z, p_from, p_to) -> np.ndarray | None:
    """The root at p_to followed from the root z at p_from; None if lost on the way."""
    got = reach(system, z, p_from, p_to)
    return got[0] if got is not None and got[1] is p_to else None


def _structure_of(systems: list, system: SquareSystem) -> int:
    """The index of system's structure in `systems`, appended when new."""
    for k, known in enumerate(systems):
        if known.key == system.key:
            return k
    systems.append(system)
    return len(systems) - 1


def pinned(problem, x) -> np.ndarray:
    """x with a pulse train's lead start exactly 0: the square system pins it, Newton leaves ~1e-25."""
    x = np.array(x, dtype=float)
    if isinstance(problem, Case2):
        x[problem.lead_start_index()] = 0.0
    return x


def ground_attempt(spec, system: SquareSystem, freq_scale, disp_scale, z):
    """solve.attempt on the root of `system` nearest z at these scales (its independent checks and
    certificate); None when that root does not keep the structure (a check entry <= 0)."""
    from .solve import attempt, bounds_of

    problem = resolve_system.problem_of(scaled_spec(spec, freq_scale, disp_scale), system.solution)
    root = resolve_system.newton_root(system, z, problem.params())
    if not np.all(np.array(system.check(root)).ravel() > 0):
        return None
    return attempt("onboard", problem, pinned(problem, root[:system.n_x]), bounds_of(spec.actuator))


def _certified_root(spec, systems: list, point, p, optima, known: dict) -> tuple[int, np.ndarray] | None:
    """_find_certified_root, once per point and GroundOptima."""
    if point not in optima.roots:
        optima.roots[point] = _find_certified_root(spec, systems, point, p, optima, known)
    if optima.roots[point] is None:
        return None
    system, z = optima.roots[point]
    k = _structure_of(systems, system)
    known[k] = (z, p)
    return k, z


def _find_certified_root(spec, systems: list, point, p, optima, known: dict) -> tuple[SquareSystem, np.ndarray] | None:
    """(system, root) of the certified optimum at the point (scales), or None where the ground certifies none.

    A structure already found is followed here from its last certified root
    (`known`: structure -> (root, p)) and kept if it certifies: the
    certificate proves it time-optimal over every structure. Otherwise the
    full ground solve says which structure is optimal; one constraining
    other modes, or with no regular square system, is not used.
    """
    for k, (zk, pk) in sorted(known.items()):
        z = follow(systems[k], zk, pk, p)
        ref = None if z is None else ground_attempt(spec, systems[k], point[:-1], point[-1], z)
        if ref is not None and ref.certified:
            return systems[k], z
    found = optima.at(spec, point)
    if found is None:
        return None
    scaled, ground = found
    try:
        system = resolve_system.square_system(scaled, ground)
    except ValueError:
        return None
    if system.modes != systems[0].modes:
        return None
    system = systems[_structure_of(systems, system)]  # the table's own system of that structure
    z = system.root_from(ground.x, p)
    return (system, z) if _reached(system, z, p) else None


def lattice(onboard, cells: int) -> list[tuple[float, ...]]:
    """The cells' corners: cells + 1 points per axis, row-major as the cells."""
    axes = [tuple(r) for r in onboard.frequency_scale] + [tuple(onboard.displacement_scale)]
    ticks = [[lo + i * (hi - lo) / cells for i in range(cells + 1)] for lo, hi in axes]
    return [tuple(c) for c in itertools.product(*ticks)]


def corners(index: int, cells: int, dims: int) -> list[int]:
    """The corners of cell `index`, as indices into lattice()."""
    own = np.unravel_index(index, (cells,) * dims)
    return sorted(int(np.ravel_multi_index(tuple(int(i + s) for i, s in zip(own, step)), (cells + 1,) * dims))
                  for step in itertools.product((0, 1), repeat=dims))


def start_table(spec, solution, cells: int, optima: GroundOptima | None = None) -> StartTable:
    """Every cell's starts: its own structure's root at its centre, then the other structures
    optimal at its corners (anchored there) or at its neighbours' centres (followed towards the
    face they share). One start per structure and cell.

    Without a certified optimum at the centre, or for a solution shipped
    uncertified, the cell's one start is the shipped solution's root
    followed there, or the nominal root with no slope where that is lost;
    the envelope check then finds the points of that cell.
    """
    optima = optima or GroundOptima()
    problem = resolve_system.problem_of(spec, solution)
    systems = [resolve_system.square_system(spec, solution)]
    nominal = systems[0]
    dims = spec.plant.n_flex + 1

    def p_of(point):
        return resolve_system.params(problem, spec, point[:-1], point[-1])

    def certified(points):
        if not solution.shippable:
            return [None] * len(points)
        return [_certified_root(spec, systems, q, p_of(q), optima, known) for q in points]

    known = {0: (nominal.z0, nominal.p0)}
    centres, lattice_points = cell_centres(spec.onboard, cells), lattice(spec.onboard, cells)
    own, at_corner = certified(centres), certified(lattice_points)
    slope_of = {}

    def start(k, z, p):
        if k not in slope_of:
            slope_of[k] = _slope_function(systems[k])
        dfdp = np.array(slope_of[k](z, p))
        return Start(k, p, z, -np.linalg.solve(np.array(systems[k].jacobian(z, p)), dfdp))

    table = []
    for i, centre in enumerate(centres):
        p = p_of(centre)
        if own[i] is None:
            z = follow(nominal, nominal.z0, nominal.p0, p)
            table.append([start(0, z, p) if z is not None else
                          Start(0, p, nominal.z0, np.zeros((nominal.n_z, nominal.n_p)))])
            continue
        starts = [start(own[i][0], own[i][1], p)]
        for c in corners(i, cells, dims):
            if at_corner[c] is not None and all(s.structure != at_corner[c][0] for s in starts):
                starts.append(start(at_corner[c][0], at_corner[c][1], p_of(lattice_points[c])))
        for j in neighbours(i, cells, dims):
            if own[j] is None or any(s.structure == own[j][0] for s in starts):
                continue
            # towards the face the cells share (p is linear in the scales)
            got = reach(systems[own[j][0]], own[j][1], p_of(centres[j]), 0.5 * (p_of(centres[j]) + p))
            if got is not None:
                starts.append(start(own[j][0], got[0], got[1]))
        table.append([starts[0]] + sorted(starts[1:], key=lambda s: s.structure))
    return StartTable(systems, table)

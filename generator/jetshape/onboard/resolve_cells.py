"""Resolve cells: the start table of the on-board re-solver, a switch structure per leaf (docs/resolve.md).

The envelope is cut into `cells` cells per axis, each the root of a k-d tree
(Partition) that the envelope check refines where it fails, halving a leaf
at the midpoint of one axis; without a split every cell is a leaf. Below,
"cell" is a leaf of that partition. At each cell's centre the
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
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import resolve_system
from ..util.errors import NoSolution
from ..model.problem import Case2
from .resolve_system import SquareSystem
from ..model.spec import MAX_DEPTH

CONTINUATION_STEPS = 8  # from a known root to a cell's centre, on the ground
ROOT_TOL = 1e-10  # a start's residual must be this small at its centre
MAX_INDEX = 0xFFFF  # starts and nodes are indexed by uint16_t on board


@dataclass(frozen=True)
class Start:
    structure: int  # index into StartTable.systems
    p: np.ndarray  # the anchor: the parameters the root is at
    z: np.ndarray  # the root there
    slope: np.ndarray  # dz/dp there, (n_z, n_p)


@dataclass(frozen=True)
class Node:
    lo: tuple[int, ...]  # its box, per axis in Partition units
    hi: tuple[int, ...]
    depth: int  # splits above it
    axis: int | None = None  # a split: halved at the midpoint of this axis
    child: int | None = None  # a split: the lower half's node; the upper half is child + 1


@dataclass(frozen=True)
class Partition:
    """The start table's leaves: `cells` per axis, each the root of a k-d tree of midpoint splits.

    Boxes are integers in units of 1 / (2 cells 2^MAX_DEPTH) of each axis, so
    that every corner and centre of any leaf is lo + (k (hi - lo)) / units
    with an integer k: the same float wherever it recurs (a corner shared by
    leaves is solved once), and for an unsplit cell the same as the tensor
    grid's lo + ((i + 1/2) (hi - lo)) / cells (a power of two scales both
    operands of each rounding).
    """

    axes: tuple[tuple[float, float], ...]  # (lo, hi) of each axis: the frequency scales', then the move's
    cells: int
    nodes: tuple[Node, ...] = field(default=())

    @classmethod
    def grid(cls, onboard, cells: int) -> Partition:
        axes = tuple(tuple(r) for r in onboard.frequency_scale) + (tuple(onboard.displacement_scale),)
        step = 2 * 2 ** MAX_DEPTH
        nodes = tuple(Node(tuple(i * step for i in idx), tuple((i + 1) * step for i in idx), 0)
                      for idx in itertools.product(range(cells), repeat=len(axes)))
        return cls(axes, cells, nodes)

    @property
    def units(self) -> int:
        return 2 * self.cells * 2 ** MAX_DEPTH

    @property
    def leaves(self) -> list[int]:
        """The leaves' nodes, in leaf order (node order): without a split, the cells in row-major order."""
        return [i for i, n in enumerate(self.nodes) if n.axis is None]

    @property
    def depth(self) -> int:
        return max(n.depth for n in self.nodes)

    def point(self, k) -> tuple[float, ...]:
        return tuple(lo + (i * (hi - lo)) / self.units for i, (lo, hi) in zip(k, self.axes))

    def centre(self, node: int) -> tuple[float, ...]:
        n = self.nodes[node]
        return self.point(tuple((a + b) // 2 for a, b in zip(n.lo, n.hi)))

    def corners(self, node: int) -> list[tuple[int, ...]]:
        """Its box's corners in Partition units, sorted (row-major)."""
        n = self.nodes[node]
        return list(itertools.product(*zip(n.lo, n.hi)))

    def box(self, node: int) -> tuple[tuple[float, float], ...]:
        n = self.nodes[node]
        return tuple(zip(self.point(n.lo), self.point(n.hi)))

    def neighbours(self, leaf: int) -> list[int]:
        """The leaves whose boxes touch leaf `leaf`'s (a face, an edge or a corner), in leaf order."""
        leaves = self.leaves
        own = self.nodes[leaves[leaf]]
        return [j for j, node in enumerate(leaves) if j != leaf and
                all(a_lo <= b_hi and b_lo <= a_hi for a_lo, a_hi, b_lo, b_hi in
                    zip(own.lo, own.hi, self.nodes[node].lo, self.nodes[node].hi))]

    def split(self, splits: dict[int, int]) -> Partition:
        """The partition with each node of `splits` (node -> axis) halved at that axis's midpoint."""
        nodes = list(self.nodes)
        for node, axis in sorted(splits.items()):
            n = nodes[node]
            mid = (n.lo[axis] + n.hi[axis]) // 2
            nodes[node] = dataclasses.replace(n, axis=axis, child=len(nodes))
            nodes.append(Node(n.lo, n.hi[:axis] + (mid,) + n.hi[axis + 1:], n.depth + 1))
            nodes.append(Node(n.lo[:axis] + (mid,) + n.lo[axis + 1:], n.hi, n.depth + 1))
        return dataclasses.replace(self, nodes=tuple(nodes))

    def node_rows(self) -> list[tuple[int, int]]:
        """(child, split) of every node as the C's jet_onboard_node_t: a leaf (its leaf index, 0), a split
        (its lower child, 1 + axis); none without a split (every cell its own leaf)."""
        if self.depth == 0:
            return []
        leaf_of = {node: i for i, node in enumerate(self.leaves)}
        return [(leaf_of[i], 0) if n.axis is None else (n.child, n.axis + 1) for i, n in enumerate(self.nodes)]


@dataclass
class StartTable:
    systems: list  # [SquareSystem], one per switch structure; systems[0] the shipped solution's
    leaves: list  # per leaf of the partition, in leaf order: [Start], the leaf's own structure first
    partition: Partition

    @property
    def n_starts(self) -> int:
        return sum(len(c) for c in self.leaves)


def scaled_spec(spec, freq_scale, disp_scale):
    """The spec whose plant has these frequency scales (one per flexible mode) and move: what the ground solves."""
    plant = spec.plant.with_frequency_scale(tuple(freq_scale)).with_target(spec.plant.rigid_target * disp_scale)
    moved = None if spec.final_position is None else tuple(x * disp_scale for x in spec.final_position)
    return dataclasses.replace(spec, plant=plant, final_position=moved)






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
        from ..solver.solve import solve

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
    """attempts.attempt on the root of `system` nearest z at these scales (its independent checks and
    certificate); None when that root does not keep the structure (a check entry <= 0)."""
    from ..solver.attempts import attempt
    from ..solver.roots import bounds_of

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


def start_table(spec, solution, cells: int, optima: GroundOptima | None = None,
                partition: Partition | None = None) -> StartTable:
    """Every leaf's starts: its own structure's root at its centre, then the other structures
    optimal at its corners (anchored there) or at its neighbours' centres (followed towards the
    face they share). One start per structure and leaf. The leaves are `partition`'s, by default
    the `cells` per axis unsplit.

    Without a certified optimum at the centre, or for a solution shipped
    uncertified, the leaf's one start is the shipped solution's root
    followed there, or the nominal root with no slope where that is lost;
    the envelope check then finds the points of that leaf.
    """
    optima = optima or GroundOptima()
    partition = partition or Partition.grid(spec.onboard, cells)
    problem = resolve_system.problem_of(spec, solution)
    systems = [resolve_system.square_system(spec, solution)]
    nominal = systems[0]

    def p_of(point):
        return resolve_system.params(problem, spec, point[:-1], point[-1])

    def certified(points):
        if not solution.shippable:
            return [None] * len(points)
        return [_certified_root(spec, systems, q, p_of(q), optima, known) for q in points]

    known = {0: (nominal.z0, nominal.p0)}
    leaves = partition.leaves
    centres = [partition.centre(n) for n in leaves]
    lattice_points = sorted({c for n in leaves for c in partition.corners(n)})
    own = certified(centres)
    at_corner = dict(zip(lattice_points, certified([partition.point(c) for c in lattice_points])))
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
        for c in partition.corners(leaves[i]):
            if at_corner[c] is not None and all(s.structure != at_corner[c][0] for s in starts):
                starts.append(start(at_corner[c][0], at_corner[c][1], p_of(partition.point(c))))
        for j in partition.neighbours(i):
            if own[j] is None or any(s.structure == own[j][0] for s in starts):
                continue
            # towards the face the leaves share (p is linear in the scales)
            got = reach(systems[own[j][0]], own[j][1], p_of(centres[j]), 0.5 * (p_of(centres[j]) + p))
            if got is not None:
                starts.append(start(own[j][0], got[0], got[1]))
        table.append([starts[0]] + sorted(starts[1:], key=lambda s: s.structure))
    return StartTable(systems, table, partition)

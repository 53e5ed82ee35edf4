"""Spec: the user's TOML input, validated key by key.

Every key is declared once in SCHEMA with its type, unit and allowed range;
docs/spec.md documents the same keys (a test keeps the two in step). Unknown
keys are errors. A failed check raises SpecError naming the key path and what
is allowed; the CLI turns it into exit status 2.
"""
from __future__ import annotations

import hashlib
import json
import math
import re
import reprlib
import tomllib
import warnings
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from . import dispersion as dispersion_mod
from ..util import inputs
from ..util.errors import SpecDeprecation, SpecError
from .plant import Plant, from_chain, from_matrices, from_modal

DEFAULT_MAX_VIBRATION = 0.05  # [robustness].max_vibration
MAX_ORDER = 4  # robustness order per mode; beyond this the switch count explodes
MAX_BODIES = 64
MAX_TICK_RATE = 1_000_000  # Hz; a faster tick leaves the scheduler ISR no time
MAX_JET_BIT = 31  # jet masks are uint32_t
MAX_DEPTH = 12  # onboard.max_depth: JET_ONBOARD_MAX_DEPTH (jet_onboard.h), the on-board descent's bound
MAX_NAME = 24  # jet names become parts of C macro names
MAX_PREFIX = 16  # the prefix starts every generated symbol; C99 guarantees 31 significant characters
# Smallest scale of timing.rounding_band and of the [onboard] envelope: far below it the
# closed-form response divides by vanishing frequencies (y'/w overflows).
MIN_SCALE = 0.1
# Every physical number of a plant and a move lies within +-MAX_VALUE, and a
# positive one (mass, stiffness, frequency) at least MIN_POSITIVE: squares and
# products of such numbers stay far from the float range's ends.
MAX_VALUE = 1e9
MIN_POSITIVE = 1e-9
# The solver is time-scale invariant only within these: the rigid bang-bang
# time t_r = 2 sqrt(|D / phi|) of the move, and omega * t_r of the fastest
# excited mode (radians of vibration per move). Beyond MAX_OMEGA_T roots are
# no longer certified and case 2 searches for minutes; outside the time range
# the tolerances are lost in rounding.
MIN_MOVE_TIME, MAX_MOVE_TIME = 1e-6, 1e7  # s
MAX_OMEGA_T = 1e4
# Sections the generator needs and `jetshape solve` does not: optional in a
# spec, required (with an error naming them) by Spec.require_generation().
GENERATION_SECTIONS = ("timing", "jets", "output")
# Sections checked (and defaulted) only when present.
OPTIONAL_SECTIONS = GENERATION_SECTIONS + ("onboard", "dispersion")
# Smallest [onboard].tolerance each precision can reach on these residuals (O(1) sums of cosines).
MIN_TOLERANCE = {"double": 1e-15, "float": 1e-6}
DEFAULT_TOLERANCE = {"double": 1e-12, "float": 2e-5}
# onboard.verify_grid = 0: points per axis of the dense envelope check by the envelope's dimension (flexible
# modes + the move), about 1,700 to 2,400 points in all; key 0 for any higher dimension (docs/resolve.md).
DENSE_GRID = {2: 41, 3: 13, 0: 7}
# [maneuver].unit: what final_position is in; degrees are converted to radians.
UNITS = ("rad", "deg", "m")
ROTATIONS = ("rad", "deg")
_IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_PREFIX = re.compile(r"[a-z][a-z0-9_]*\Z")



@dataclass(frozen=True)
class Field:
    kind: str  # "float", "int", "str", "bool", "floats", "matrix", "ints", "order", "float-or-floats", "name", "names"
    doc: str
    unit: str = ""
    required: bool = False
    default: object = None
    gt: float | None = None  # exclusive lower bound
    ge: float | None = None  # inclusive lower bound
    le: float | None = None  # inclusive upper bound
    choices: tuple = ()

    def allowed(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        parts = []
        if self.gt is not None:
            parts.append(f"> {self.gt:g}")
        if self.ge is not None:
            parts.append(f">= {self.ge:g}")
        if self.le is not None:
            parts.append(f"<= {self.le:g}")
        return " and ".join(parts) if parts else "any finite value"


# section -> key -> Field. "plant.mode" is an array of tables.
SCHEMA: dict[str, dict[str, Field]] = {
    "plant": {
        "form": Field("str", "how the structure is given", required=True, choices=("chain", "matrices", "modal")),
        "masses": Field("floats", "body masses or inertias, in order along the chain", "kg or kg m^2", ge=MIN_POSITIVE, le=MAX_VALUE),
        "springs": Field("floats", "stiffness of the spring joining body i and body i+1", "N/m or N m/rad", ge=MIN_POSITIVE, le=MAX_VALUE),
        "M": Field("matrix", "mass matrix, symmetric positive definite", "kg", ge=-MAX_VALUE, le=MAX_VALUE),
        "K": Field("matrix", "stiffness matrix, symmetric, exactly one rigid-body mode", "N/m", ge=-MAX_VALUE, le=MAX_VALUE),
        "G": Field("matrix", "input distribution: one column per input", "1", ge=-MAX_VALUE, le=MAX_VALUE),
        "zeta": Field("floats", "modal damping ratio of each flexible mode, in the order of ascending frequency", "1", ge=0, le=0.99),
        "rigid_gain": Field("float-or-floats", "rigid-mode acceleration per unit of each input (modal form)", "1/s^2 per input", ge=-MAX_VALUE, le=MAX_VALUE),
        "names": Field("names", "name of each body or coordinate, in order, for the output and the report's axes (physical forms)"),
    },
    "plant.mode": {
        "omega": Field("float", "natural frequency", "rad/s", required=True, ge=MIN_POSITIVE, le=MAX_VALUE),
        "gain": Field("float-or-floats", "modal input gain of each input", "1/s^2 per input", required=True, ge=-MAX_VALUE, le=MAX_VALUE),
        "zeta": Field("float", "damping ratio", "1", default=0.0, ge=0, le=0.99),
    },
    "actuator": {
        "type": Field("str", "input structure", required=True, choices=("two-sided", "one-sided-pair")),
        "body": Field("int", "body (1 = first) the two-sided jets act on; chain form only", ge=1),
        "bodies": Field("ints", "bodies of the positive and of the negative jet; chain form only", ge=1),
    },
    "maneuver": {
        "final_position": Field("floats", "position of every body at the end of the rest-to-rest move (physical forms)", "m or rad", ge=-MAX_VALUE, le=MAX_VALUE),
        "rigid_displacement": Field("float", "rigid modal coordinate at the end of the move (modal form)", "modal units", ge=-MAX_VALUE, le=MAX_VALUE),
        "unit": Field("str", "unit of final_position (physical forms): 'deg' is converted to rad; undeclared, the numbers are taken as SI (m or rad) as given", choices=UNITS),
        "allow_multi_revolution": Field("bool", "with unit = 'rad' or 'deg': allow a final_position beyond one revolution (2 pi rad)"),
    },
    "robustness": {
        "order": Field("order", "derivative order of robustness per flexible mode: one integer for all, or a list", "1", default=0, ge=0, le=MAX_ORDER),
        "band": Field("ranges", "specified insensitivity: frequency scales over which the residual vibration must stay <= max_vibration: [lo, hi] for every flexible mode, or one [lo, hi] per mode", "1", ge=MIN_SCALE, le=10),
        "max_vibration": Field("float", "largest residual vibration on the band, relative to the one the unshaped rigid bang-bang of the same move leaves at the same frequency: > 0 and < 1, default 0.05", "1"),
    },
    "solver": {
        "seeds": Field("int", "number of multi-start seeds", default=256, ge=8, le=100000),
        "seed": Field("int", "seed of the deterministic random generator for the seeds", default=0, ge=0, le=2**32 - 1),
        "all_seeds": Field("bool", "refine every seed even once the least root found is certified (lists every root; slower)", default=False),
        "pulses_per_jet": Field("int", "pulses of each one-sided jet (one-sided-pair); default 1 + sum of robustness orders", ge=1, le=8),
        "bound": Field("bool", "compute the LP bound on the least time and check the solution against it (off: only when the paper's structure is not certified)", default=True),
        "bound_pieces": Field("int", "pieces of the LP bound's grid (raised to 32 per period of the fastest constrained mode)", default=800, ge=50, le=16000),
    },
    # --- generation: quantization to timer ticks (docs/quantization.md) ---
    "timing": {
        "tick_rate": Field("int", "scheduler tick rate", "Hz", required=True, ge=1, le=MAX_TICK_RATE),
        "min_on_time": Field("float", "shortest pulse a valve can make: every commanded pulse of a jet lasts at least this", "s", required=True, ge=0, le=10),
        "min_off_time": Field("float", "shortest gap between two pulses of the same jet", "s", required=True, ge=0, le=10),
        "open_delay": Field("float", "valve opening delay: command to thrust", "s", required=True, ge=0, le=1),
        "close_delay": Field("float", "valve closing delay: command to no thrust", "s", required=True, ge=0, le=1),
        "quantization": Field("str", "rounding of the edges to ticks", default="optimized", choices=("nearest", "optimized")),
        "rounding_band": Field("floats", "lowest and highest frequency scale of the band the optimized rounding minimises residual vibration over", "1", default=[0.9, 1.1], ge=MIN_SCALE, le=10),
        "rounding_band_points": Field("int", "evenly spaced frequency scales in the rounding band (both ends included)", default=21, ge=1, le=1001),
        "max_residual_vibration": Field("float", "largest residual vibration of any flexible mode at its nominal frequency that the quantized schedule may leave, relative to the move", "1", default=0.02, gt=0, le=1000),
        "max_position_error": Field("float", "largest rigid positioning error the quantized schedule may leave, relative to the move", "1", default=0.05, gt=0, le=1000),
        "max_velocity_error": Field("float", "largest rigid end velocity the quantized schedule may leave, times t_f, relative to the move", "1", default=0.05, gt=0, le=1000),
    },
    "jets": {
        "positive": Field("names", "jets opened together for the positive level: u = +1 (two-sided) or u1 = +1 (one-sided-pair)", required=True),
        "negative": Field("names", "jets opened together for the negative level: u = -1 (two-sided) or u2 = -1 (one-sided-pair)", required=True),
        "positive_bits": Field("ints", "mask bit of each positive jet, in the order of jets.positive", required=True, ge=0, le=MAX_JET_BIT),
        "negative_bits": Field("ints", "mask bit of each negative jet, in the order of jets.negative", required=True, ge=0, le=MAX_JET_BIT),
    },
    # --- on-board re-solve (docs/resolve.md); optional ---
    "onboard": {
        "frequency_scale": Field("ranges", "lowest and highest scale of the flexible frequencies the spacecraft may re-solve for: [lo, hi] for every flexible mode, or one [lo, hi] per mode", "1", required=True, ge=MIN_SCALE, le=10),
        "displacement_scale": Field("floats", "lowest and highest scale of the rigid move (slew angle) the spacecraft may re-solve for: [lo, hi]", "1", required=True, ge=MIN_SCALE, le=10),
        "precision": Field("str", "real type of the generated re-solver", default="double", choices=("double", "float")),
        "max_iterations": Field("int", "Newton iteration cap per sub-step", default=20, ge=1, le=200),
        "tolerance": Field("float", "max-norm of the dimensionless residual that counts as converged; default 1e-12 (double), 2e-5 (float)", "1", gt=0, le=1e-2),
        "substeps": Field("int", "continuation sub-steps from the start cell's centre to the new parameters, each predicted by the cell's slope (1: Newton at the new parameters from the cell's root moved along its slope)", default=1, ge=1, le=64),
        "cells": Field("int", "start-table cells per axis of the envelope, each the root of a k-d tree that `generate` refines where the envelope check fails (onboard.max_depth); 0: 1", default=0, ge=0, le=16),
        "max_depth": Field("int", "the most times `generate` may halve a start-table cell (each time at the midpoint of one axis) where the envelope check fails in it; 0: never (a tensor grid of onboard.cells)", default=6, ge=0, le=MAX_DEPTH),
        "verify_iterations": Field("int", "Newton iterations (all sub-steps together) a verified point may take on board; at most onboard.max_iterations", default=4, ge=1, le=200),
        "max_table_bytes": Field("int", "flash budget of the re-solver's data: the start table and every switch structure's compiled CasADi functions, as arm-none-eabi-size measures them (0: no budget)", "bytes", default=0, ge=0, le=100_000_000),
        "verify_grid": Field("int", "points per axis of the grid on which `generate` verifies the envelope (one axis per flexible mode, one for the move); 0: 41 for one flexible mode, 13 for two, 7 for more (docs/resolve.md)", default=0, ge=0, le=65),
        "verify_random": Field("int", "random points inside the envelope, off the grid, that `generate` verifies as well", default=8, ge=0, le=10000),
    },
    "output": {
        "prefix": Field("name", "C prefix of every generated file and symbol: lower case letters, digits, _", required=True),
        "require_authentication": Field("bool", "the on-board limits `generate` and `uplink` write accept only authenticated (v2) images; `uplink` then needs --key-file", default=False),
    },
}

# --- Monte Carlo dispersions of the quantized schedule (jetshape montecarlo); optional ---
SCHEMA["dispersion"] = dispersion_mod.fields(Field)

REQUIRED_SECTIONS = ("plant", "actuator", "maneuver")

# Keys renamed since they were released: section -> {old name: new name}. The old name
# still parses, as the new one, with a warning (renamed()).
RENAMED_KEYS = {"timing": {"band": "rounding_band", "band_points": "rounding_band_points"}}


@dataclass(frozen=True)
class Timing:
    tick_rate: int  # Hz
    min_on_time: float  # s
    min_off_time: float  # s
    open_delay: float  # s
    close_delay: float  # s
    quantization: str  # "nearest" | "optimized"
    rounding_band: tuple[float, float]  # frequency scales the optimized rounding covers ([timing].rounding_band)
    rounding_band_points: int
    # Limits on the quantized schedule's figures, relative to the move (quantize.Figures).
    max_residual_vibration: float
    max_position_error: float
    max_velocity_error: float

    def ticks_at_least(self, seconds: float) -> int:
        """Fewest whole ticks lasting at least `seconds`, read as the decimal the user wrote.

        The double nearest 0.02 is slightly above 0.02, so ceil(0.02 * 1000) on it
        could be 21; the shortest decimal that round-trips (repr) is what the spec
        says, and Fraction makes the product exact.
        """
        return math.ceil(Fraction(repr(float(seconds))) * self.tick_rate)

    @property
    def min_on_ticks(self) -> int:
        return self.ticks_at_least(self.min_on_time)

    @property
    def min_off_ticks(self) -> int:
        return self.ticks_at_least(self.min_off_time)


@dataclass(frozen=True)
class Onboard:
    frequency_scale: tuple[tuple[float, float], ...]  # one (lo, hi) per flexible mode
    displacement_scale: tuple[float, float]
    precision: str  # "double" | "float"
    max_iterations: int  # per sub-step
    tolerance: float
    substeps: int
    cells: int  # start-table cells per axis; 0 until generate chooses them (envelope.py)
    verify_grid: int  # points per axis of the ground check (envelope.py)
    verify_random: int  # random off-grid points of the ground check
    verify_iterations: int  # Newton iterations a verified point may take on board (envelope.py)
    max_table_bytes: int  # flash budget of the re-solver's data; 0: none (flash.py)
    max_depth: int = 6  # splits of a start-table cell's k-d tree (envelope.py)


@dataclass(frozen=True)
class Jet:
    name: str
    bit: int
    side: int  # +1: opened for the positive level, -1: for the negative level
    input: int  # index (0-based) of the input whose level this jet realises


@dataclass(frozen=True)
class Jets:
    jets: tuple[Jet, ...]  # positive jets first, each side in spec order

    def side_mask(self, side: int) -> int:
        mask = 0
        for j in self.jets:
            if j.side == side:
                mask |= 1 << j.bit
        return mask


@dataclass(frozen=True)
class Spec:
    plant: Plant
    actuator: str  # "two-sided" | "one-sided-pair"
    orders: tuple[int, ...]  # robustness order per flexible mode
    seeds: int
    seed: int
    pulses_per_jet: int | None
    sha256: str  # of the normalised spec (sorted-key JSON of the parsed TOML)
    source: str  # file name, for messages
    timing: Timing | None = None  # [timing]; needed by `generate`
    jets: Jets | None = None  # [jets]; needed by `generate`
    prefix: str | None = None  # [output].prefix; needed by `generate`
    require_authentication: bool = False  # [output].require_authentication: the on-board limits refuse v1 images
    onboard: Onboard | None = None  # [onboard]; when present `generate` also writes the re-solver
    check_bound: bool = True  # [solver].bound: compute the LP bound on the least time, check the solution against it
    bound_pieces: int = 800  # [solver].bound_pieces
    all_seeds: bool = False  # [solver].all_seeds: no early end of the multi-start at a certified root
    band: tuple[tuple[float, float], ...] | None = None  # [robustness].band per flexible mode (specified insensitivity)
    max_vibration: float = DEFAULT_MAX_VIBRATION  # [robustness].max_vibration
    # [dispersion], its documented defaults when the spec has none (jetshape montecarlo).
    dispersion: dispersion_mod.Dispersion | None = None
    unit: str | None = None  # [maneuver].unit as declared (None: not declared); the plant is in SI (rad, m)
    names: tuple[str, ...] | None = None  # [plant].names, one per body or coordinate (physical forms)
    final_position: tuple[float, ...] | None = None  # [maneuver].final_position as typed, in `unit` (physical forms)

    def require_generation(self) -> None:
        """Raise SpecError naming the first section `jetshape generate` needs and the spec lacks."""
        for section, value in (("timing", self.timing), ("jets", self.jets), ("output", self.prefix)):
            if value is None:
                raise SpecError(section, "section is required to generate C (see docs/spec.md)")

    @property
    def case(self) -> int:
        return 1 if self.actuator == "two-sided" else 2


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(v: int | float) -> bool:
    # TOML integers are unbounded; one beyond the float range is not finite here.
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


_SHOWN = reprlib.Repr()
_SHOWN.maxlevel, _SHOWN.maxlist, _SHOWN.maxdict, _SHOWN.maxstring, _SHOWN.maxlong, _SHOWN.maxother = 3, 8, 8, 48, 24, 48


def shown(v) -> str:
    """repr(v) cut to a line: messages quote what the user wrote, not a megabyte of it."""
    return _SHOWN.repr(v)


def _check_number(path: str, v, f: Field, integer: bool) -> float | int:
    if integer and not (isinstance(v, int) and not isinstance(v, bool)):
        raise SpecError(path, f"must be an integer, {f.allowed()} (got {shown(v)})")
    if not _is_number(v) or not _finite(v):
        raise SpecError(path, f"must be a finite number, {f.allowed()} (got {shown(v)})")
    bad = (
        (f.gt is not None and not v > f.gt)
        or (f.ge is not None and not v >= f.ge)
        or (f.le is not None and not v <= f.le)
    )
    if bad:
        raise SpecError(path, f"must be {f.allowed()} (got {shown(v)})")
    return v


def _check_list(path: str, v, f: Field, integer: bool) -> list:
    if not isinstance(v, list) or not v:
        raise SpecError(path, f"must be a non-empty list of numbers, each {f.allowed()} (got {shown(v)})")
    return [_check_number(f"{path}[{i}]", x, f, integer) for i, x in enumerate(v)]


def _check_field(path: str, v, f: Field):
    kind = f.kind
    if kind == "bool":
        if not isinstance(v, bool):
            raise SpecError(path, f"must be true or false (got {v!r})")
        return v
    if kind == "name":
        return _check_name(path, v)
    if kind == "names":
        if not isinstance(v, list) or not v:
            raise SpecError(path, f"must be a non-empty list of names (got {shown(v)})")
        return [_check_name(f"{path}[{i}]", x) for i, x in enumerate(v)]
    if kind == "str":
        if not isinstance(v, str) or (f.choices and v not in f.choices):
            raise SpecError(path, f"must be {f.allowed()} (got {shown(v)})")
        return v
    if kind in ("float", "int"):
        return _check_number(path, v, f, kind == "int")
    if kind in ("floats", "ints"):
        return _check_list(path, v, f, kind == "ints")
    if kind == "float-or-floats":
        return [_check_number(path, v, f, False)] if _is_number(v) else _check_list(path, v, f, False)
    if kind == "ranges":
        if isinstance(v, list) and v and all(isinstance(r, list) for r in v):
            return [_check_list(f"{path}[{i}]", r, f, False) for i, r in enumerate(v)]
        return tuple(_check_list(path, v, f, False))  # one flat [lo, hi] for every mode
    if kind == "order":
        return _check_number(path, v, f, True) if not isinstance(v, list) else _check_list(path, v, f, True)
    if kind == "matrix":
        if not isinstance(v, list) or not v or not all(isinstance(r, list) and r for r in v):
            raise SpecError(path, "must be a non-empty list of rows (lists of numbers)")
        width = len(v[0])
        for i, row in enumerate(v):
            if len(row) != width:
                raise SpecError(f"{path}[{i}]", f"must have {width} entries like row 0 (got {len(row)})")
            for j, x in enumerate(row):
                _check_number(f"{path}[{i}][{j}]", x, f, False)
        return v
    raise AssertionError(kind)


def _check_name(path: str, v) -> str:
    if not isinstance(v, str) or not _IDENT.match(v) or len(v) > MAX_NAME:
        raise SpecError(path, f"must be a C identifier: a letter, then letters, digits or _, at most {MAX_NAME} characters (got {shown(v)})")
    return v


def _cut(key: str) -> str:
    """A key as messages show it: on one line (control characters escaped), at most 48 characters."""
    key = key if key.isprintable() else key.encode("unicode_escape").decode("ascii")
    return key if len(key) <= 48 else key[:45] + "..."


def _check_table(path: str, table, fields: dict[str, Field]) -> dict:
    if not isinstance(table, dict):
        raise SpecError(path, "must be a table")
    for key in table:
        if key not in fields and not (path == "plant" and key == "mode"):
            raise SpecError(f"{path}.{_cut(key)}", "unknown key; allowed: " + ", ".join(sorted(fields)))
    out = {}
    for key, f in fields.items():
        if key in table:
            out[key] = _check_field(f"{path}.{key}", table[key], f)
        elif f.required:
            raise SpecError(f"{path}.{key}", f"is required ({f.doc}; {f.allowed()})")
        elif f.default is not None:
            out[key] = f.default
    return out


def _forbid(path: str, table: dict, keys, why: str):
    for key in keys:
        if key in table:
            raise SpecError(f"{path}.{key}", f"not allowed {why}")


def _require(path: str, table: dict, keys, why: str):
    for key in keys:
        if key not in table:
            raise SpecError(f"{path}.{key}", f"is required {why} ({SCHEMA[path][key].doc})")


def _body_index(path: str, body: int, n_bodies: int) -> int:
    if not 1 <= body <= n_bodies:
        raise SpecError(path, f"must be a body number in 1..{n_bodies} (got {body})")
    return body - 1


def _inputs_for(actuator: dict) -> int:
    return 1 if actuator["type"] == "two-sided" else 2


def _chain_plant(plant: dict, actuator: dict, maneuver: dict) -> Plant:
    _require("plant", plant, ("masses", "springs"), "for form = 'chain'")
    _forbid("plant", plant, ("M", "K", "G", "rigid_gain"), "for form = 'chain'")
    masses, springs = plant["masses"], plant["springs"]
    n = len(masses)
    if n > MAX_BODIES:
        raise SpecError("plant.masses", f"must have at most {MAX_BODIES} bodies (got {n})")
    if len(springs) != n - 1:
        raise SpecError("plant.springs", f"must have len(masses) - 1 = {n - 1} entries (got {len(springs)})")
    if actuator["type"] == "two-sided":
        _require("actuator", actuator, ("body",), "for a two-sided actuator on a chain")
        _forbid("actuator", actuator, ("bodies",), "for a two-sided actuator (use actuator.body)")
        bodies = [_body_index("actuator.body", actuator["body"], n)]
    else:
        _require("actuator", actuator, ("bodies",), "for a one-sided pair on a chain")
        _forbid("actuator", actuator, ("body",), "for a one-sided pair (use actuator.bodies)")
        if len(actuator["bodies"]) != 2:
            raise SpecError("actuator.bodies", f"must list 2 bodies: the positive jet's, then the negative jet's (got {len(actuator['bodies'])})")
        bodies = [_body_index(f"actuator.bodies[{i}]", b, n) for i, b in enumerate(actuator["bodies"])]
    x_f = _final_position(maneuver, n)
    return from_chain(masses, springs, bodies, x_f, plant.get("zeta"))


def _matrices_plant(plant: dict, actuator: dict, maneuver: dict) -> Plant:
    _require("plant", plant, ("M", "K", "G"), "for form = 'matrices'")
    _forbid("plant", plant, ("masses", "springs", "rigid_gain"), "for form = 'matrices'")
    _forbid("actuator", actuator, ("body", "bodies"), "for form = 'matrices' (G says where the inputs act)")
    m, k, g = (np.asarray(plant[key], dtype=float) for key in ("M", "K", "G"))
    n = m.shape[0]
    for key, a in (("M", m), ("K", k)):
        if a.shape != (n, n):
            raise SpecError(f"plant.{key}", f"must be square {n}x{n} (got {a.shape[0]}x{a.shape[1]})")
        if not np.allclose(a, a.T, rtol=1e-12, atol=0.0):
            raise SpecError(f"plant.{key}", "must be symmetric")
    if np.min(np.linalg.eigvalsh(m)) <= 0:
        raise SpecError("plant.M", "must be positive definite")
    want = _inputs_for(actuator)
    if g.shape != (n, want):
        raise SpecError("plant.G", f"must be {n}x{want} (one column per input of a {actuator['type']} actuator; got {g.shape[0]}x{g.shape[1]})")
    x_f = _final_position(maneuver, n)
    return from_matrices(m, k, g, x_f, plant.get("zeta"))


def _modal_plant(plant: dict, modes: list, actuator: dict, maneuver: dict) -> Plant:
    _require("plant", plant, ("rigid_gain",), "for form = 'modal'")
    _forbid("plant", plant, ("masses", "springs", "M", "K", "G", "zeta", "names"), "for form = 'modal' (give zeta per [[plant.mode]])")
    _forbid("actuator", actuator, ("body", "bodies"), "for form = 'modal' (the gains say where the inputs act)")
    _forbid("maneuver", maneuver, ("final_position",), "for form = 'modal' (use maneuver.rigid_displacement)")
    _forbid("maneuver", maneuver, ("unit", "allow_multi_revolution"), "for form = 'modal' (rigid_displacement is a modal coordinate)")
    _require("maneuver", maneuver, ("rigid_displacement",), "for form = 'modal'")
    want = _inputs_for(actuator)
    gains = plant["rigid_gain"]
    if len(gains) != want:
        raise SpecError("plant.rigid_gain", f"must give {want} gain(s), one per input (got {len(gains)})")
    if not isinstance(modes, list):
        raise SpecError("plant.mode", "must be an array of tables ([[plant.mode]])")
    checked = [_check_table(f"plant.mode[{i}]", m, SCHEMA["plant.mode"]) for i, m in enumerate(modes)]
    for i, m in enumerate(checked):
        if len(m["gain"]) != want:
            raise SpecError(f"plant.mode[{i}].gain", f"must give {want} gain(s), one per input (got {len(m['gain'])})")
    return from_modal(
        gains,
        [m["omega"] for m in checked],
        [m["gain"] for m in checked],
        maneuver["rigid_displacement"],
        [m["zeta"] for m in checked],
    )


def _final_position(maneuver: dict, n: int) -> list:
    """final_position in SI units: degrees converted to radians, more than a revolution refused unless allowed."""
    _forbid("maneuver", maneuver, ("rigid_displacement",), "for a physical plant (use maneuver.final_position)")
    _require("maneuver", maneuver, ("final_position",), "for a physical plant")
    x_f = maneuver["final_position"]
    if len(x_f) != n:
        raise SpecError("maneuver.final_position", f"must give one position per body ({n}; got {len(x_f)})")
    unit = maneuver.get("unit")
    if "allow_multi_revolution" in maneuver and unit not in ROTATIONS:
        raise SpecError("maneuver.allow_multi_revolution", "only with maneuver.unit = 'rad' or 'deg' (a rotation)")
    if unit == "deg":
        x_f = [math.radians(x) for x in x_f]
    if unit in ROTATIONS and not maneuver.get("allow_multi_revolution", False):
        for i, x in enumerate(x_f):
            if abs(x) > 2 * math.pi:
                given = maneuver["final_position"][i]
                raise SpecError(f"maneuver.final_position[{i}]", f"must be within one revolution, +-2 pi rad = +-360 deg "
                                f"(got {given!r} {unit}); set maneuver.allow_multi_revolution = true for a longer slew")
    return x_f


def _names(plant: dict, n: int) -> tuple[str, ...] | None:
    names = plant.get("names")
    if names is None:
        return None
    if len(names) != n:
        raise SpecError("plant.names", f"must give one name per body or coordinate ({n}; got {len(names)})")
    if len({x.lower() for x in names}) != n:
        raise SpecError("plant.names", f"must be distinct (got {shown(names)})")
    return tuple(names)


def _orders(order, plant: Plant) -> tuple[int, ...]:
    if isinstance(order, list):
        if len(order) != plant.n_flex:
            raise SpecError("robustness.order", f"must list one order per flexible mode ({plant.n_flex}; got {len(order)})")
        return tuple(order)
    return (order,) * plant.n_flex


def _check_plant(plant: Plant, actuator: str, move_key: str):
    if plant.rigid_target == 0:
        raise SpecError("maneuver", "the move has zero rigid displacement: nothing to do")
    if actuator == "two-sided" and plant.rigid_gain[0] == 0:
        raise SpecError("actuator", "the input does not move the rigid body (zero rigid-mode gain)")
    if actuator == "one-sided-pair" and np.any(plant.rigid_gain == 0):
        raise SpecError("actuator", "each jet must move the rigid body (a rigid-mode gain is zero)")
    modal = (plant.rigid_gain, plant.omega, plant.flex_gain, [plant.rigid_target])
    if not all(np.all(np.isfinite(a)) for a in modal):
        raise SpecError("plant", "its modal form is not finite (the matrices are too ill-conditioned)")
    with np.errstate(over="ignore", divide="ignore"):
        t_move = 2.0 * float(np.sqrt(abs(plant.rigid_target) / np.min(np.abs(plant.rigid_gain))))
    if not MIN_MOVE_TIME <= t_move <= MAX_MOVE_TIME:
        raise SpecError(move_key, f"the rigid bang-bang of this move lasts {t_move:.3g} s; jetshape solves moves of "
                                  f"{MIN_MOVE_TIME:g} to {MAX_MOVE_TIME:g} s (2 sqrt(|move / rigid gain|))")
    if plant.n_flex == 0:
        return
    fastest = float(np.max(plant.omega[plant.excited()], initial=0.0))
    if fastest * t_move > MAX_OMEGA_T:
        raise SpecError(move_key, f"the rigid bang-bang of this move lasts {t_move:.3g} s, {fastest * t_move:.3g} rad of the "
                                  f"fastest excited mode (omega = {fastest:.3g} rad/s); jetshape solves up to "
                                  f"omega * t = {MAX_OMEGA_T:g} (give a smaller move, or leave modes that fast out of a modal plant)")
    if np.any(np.diff(plant.omega) <= 1e-9 * plant.omega[-1]):
        raise SpecError("plant", "two flexible modes share a frequency; merge them or separate the frequencies")


def _timing(t: dict) -> Timing:
    band = t["rounding_band"]
    if len(band) != 2:
        raise SpecError("timing.rounding_band", f"must be [lowest, highest] frequency scale (got {len(band)} numbers)")
    if band[0] > band[1]:
        raise SpecError("timing.rounding_band", f"lowest scale must not exceed the highest (got {band!r})")
    if t["rounding_band_points"] == 1 and band[0] != band[1]:
        raise SpecError("timing.rounding_band_points", "must be >= 2 unless timing.rounding_band is a single scale [s, s]")
    return Timing(
        tick_rate=t["tick_rate"],
        min_on_time=float(t["min_on_time"]),
        min_off_time=float(t["min_off_time"]),
        open_delay=float(t["open_delay"]),
        close_delay=float(t["close_delay"]),
        quantization=t["quantization"],
        rounding_band=(float(band[0]), float(band[1])),
        rounding_band_points=t["rounding_band_points"],
        max_residual_vibration=float(t["max_residual_vibration"]),
        max_position_error=float(t["max_position_error"]),
        max_velocity_error=float(t["max_velocity_error"]),
    )


def _jets(j: dict, actuator: str) -> Jets:
    # The positive level is input 1 for both actuator types; the negative level
    # is input 1 (two-sided, u = -1) or input 2 (one-sided-pair, u2 = -1).
    negative_input = 0 if actuator == "two-sided" else 1
    jets, names, bits = [], {}, {}
    for side, key, inp in ((1, "positive", 0), (-1, "negative", negative_input)):
        if len(j[f"{key}_bits"]) != len(j[key]):
            raise SpecError(f"jets.{key}_bits", f"must give one bit per name in jets.{key} ({len(j[key])}; got {len(j[f'{key}_bits'])})")
        for i, (name, bit) in enumerate(zip(j[key], j[f"{key}_bits"])):
            # Names become upper-case macro names, so they must differ ignoring case.
            if name.upper() in names:
                raise SpecError(f"jets.{key}[{i}]", f"jet name {name!r} is already used by {names[name.upper()]}")
            if bit in bits:
                raise SpecError(f"jets.{key}_bits[{i}]", f"bit {bit} is already used by jet {bits[bit]!r}")
            names[name.upper()] = f"jets.{key}[{i}]"
            bits[bit] = name
            jets.append(Jet(name=name, bit=bit, side=side, input=inp))
    return Jets(tuple(jets))


def _prefix(o: dict) -> str:
    p = o["prefix"]
    if not _PREFIX.match(p) or len(p) > MAX_PREFIX:
        raise SpecError("output.prefix", f"must be lower case letters, digits or _, starting with a letter, at most {MAX_PREFIX} characters (got {p!r})")
    if p == "jet":
        # jet_table.h, jet_edge.h, ... are the runtime's own files.
        raise SpecError("output.prefix", "'jet' is the runtime's own prefix; choose another")
    return p


def _range(path: str, r: list, why: str = "the nominal design, where the continuation starts") -> tuple[float, float]:
    if len(r) != 2:
        raise SpecError(path, f"must be [lowest, highest] (got {len(r)} numbers)")
    if r[0] > r[1]:
        raise SpecError(path, f"lowest must not exceed highest (got {r!r})")
    if not r[0] <= 1.0 <= r[1]:
        raise SpecError(path, f"must contain 1 ({why}) (got {r!r})")
    return (float(r[0]), float(r[1]))


def _mode_ranges(path: str, ranges, plant: Plant, why: str) -> tuple[tuple[float, float], ...]:
    """One [lo, hi] for every flexible mode (a flat pair) or one per mode."""
    if isinstance(ranges, tuple):
        return (_range(path, list(ranges), why),) * plant.n_flex
    if len(ranges) != plant.n_flex:
        raise SpecError(path, f"must give one [lo, hi] per flexible mode ({plant.n_flex}; got {len(ranges)})")
    return tuple(_range(f"{path}[{i}]", r, why) for i, r in enumerate(ranges))


def _onboard(o: dict, plant: Plant) -> Onboard:
    if plant.n_flex == 0:
        raise SpecError("onboard", "the plant has no flexible mode: nothing to re-solve for")
    freq = _mode_ranges("onboard.frequency_scale", o["frequency_scale"], plant,
                        "the nominal design, where the continuation starts")
    disp = _range("onboard.displacement_scale", o["displacement_scale"])
    precision = o["precision"]
    tol = float(o.get("tolerance", DEFAULT_TOLERANCE[precision]))
    if tol < MIN_TOLERANCE[precision]:
        raise SpecError("onboard.tolerance", f"must be >= {MIN_TOLERANCE[precision]:g} for precision = {precision!r} (got {tol!r})")
    if o["verify_iterations"] > o["max_iterations"]:
        raise SpecError("onboard.verify_iterations", f"must be <= onboard.max_iterations = {o['max_iterations']} "
                                                     f"(got {o['verify_iterations']})")
    grid = o["verify_grid"] or DENSE_GRID.get(plant.n_flex + 1, DENSE_GRID[0])
    if grid == 1:
        raise SpecError("onboard.verify_grid", "must be 0 (the dense default) or 2 .. 65 (got 1)")
    return Onboard(freq, disp, precision, o["max_iterations"], tol, o["substeps"], o["cells"], grid,
                   o["verify_random"], o["verify_iterations"], o["max_table_bytes"], o["max_depth"])


def _insensitivity(r: dict, plant: Plant):
    """(band per flexible mode, V) of a specified-insensitivity request, or (None, default V)."""
    if "band" not in r:
        if "max_vibration" in r:
            raise SpecError("robustness.max_vibration", "only with robustness.band")
        return None, DEFAULT_MAX_VIBRATION
    if plant.n_flex == 0:
        raise SpecError("robustness.band", "the plant has no flexible mode: there is no vibration to bound")
    if any(r["order"] if isinstance(r["order"], list) else [r["order"]]):
        raise SpecError("robustness.order", "must be 0 (or absent) with robustness.band: the band replaces the orders")
    v = r.get("max_vibration", DEFAULT_MAX_VIBRATION)
    if not 0 < v < 1:
        raise SpecError("robustness.max_vibration", f"must be > 0 and < 1 (got {shown(v)})")
    return _mode_ranges("robustness.band", r["band"], plant, "the nominal frequency"), float(v)


def normalised_hash(doc: dict) -> str:
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def renamed(doc: dict) -> dict:
    """`doc` with every key under its current name (RENAMED_KEYS), a SpecDeprecation warning for each old one.

    The old name is read as the new one, so both spell the same spec, hash and output.
    """
    out = dict(doc)
    for section, names in RENAMED_KEYS.items():
        table = doc.get(section)
        if not isinstance(table, dict):
            continue  # _check_table names what is wrong with it
        for old, new in names.items():
            if old not in table:
                continue
            if new in table:
                raise SpecError(f"{section}.{old}, {section}.{new}",
                                f"both given, and {section}.{old} is the old name of {section}.{new}: keep only {section}.{new}")
            warnings.warn(f"{section}.{old} is deprecated: it is now {section}.{new} (read as that)", SpecDeprecation)
            table = {(new if key == old else key): value for key, value in table.items()}
        out[section] = table
    return out


def parse(doc: dict, source: str = "<spec>") -> Spec:
    doc = renamed(doc)
    for key in doc:
        if key not in SCHEMA or key == "plant.mode":
            raise SpecError(_cut(key), "unknown section; allowed: " + ", ".join(s for s in SCHEMA if "." not in s))
    for section in REQUIRED_SECTIONS:
        if section not in doc:
            raise SpecError(section, "section is required")
    sections = {
        s: _check_table(s, doc.get(s, {}), SCHEMA[s])
        for s in SCHEMA
        if "." not in s and (s in doc or s not in OPTIONAL_SECTIONS)
    }
    plant_t, actuator, maneuver = sections["plant"], sections["actuator"], sections["maneuver"]
    form = plant_t["form"]
    if form == "chain":
        plant = _chain_plant(plant_t, actuator, maneuver)
    elif form == "matrices":
        plant = _matrices_plant(plant_t, actuator, maneuver)
    else:
        plant = _modal_plant(plant_t, doc["plant"].get("mode", []), actuator, maneuver)
    if form != "modal" and "mode" in doc["plant"]:
        raise SpecError("plant.mode", "only for form = 'modal'")
    _check_plant(plant, actuator["type"], "maneuver.rigid_displacement" if form == "modal" else "maneuver.final_position")
    band, max_vibration = _insensitivity(sections["robustness"], plant)
    if band is not None and "onboard" in sections:
        raise SpecError("onboard", "the on-board re-solver does not re-solve specified-insensitivity tables (robustness.band)")
    solver = sections["solver"]
    if "pulses_per_jet" in solver and actuator["type"] != "one-sided-pair":
        raise SpecError("solver.pulses_per_jet", "only for a one-sided-pair actuator")
    if "pulses_per_jet" in solver and band is not None:
        raise SpecError("solver.pulses_per_jet", "not with robustness.band: the pulse trains tried are those of the "
                                                 "robust roots of orders 0, 1 and 2 and of the LP bound, whatever "
                                                 "their pulse count")
    return Spec(
        plant=plant,
        actuator=actuator["type"],
        orders=_orders(sections["robustness"]["order"], plant),
        seeds=solver["seeds"],
        all_seeds=solver["all_seeds"],
        seed=solver["seed"],
        pulses_per_jet=solver.get("pulses_per_jet"),
        check_bound=solver["bound"],
        bound_pieces=solver["bound_pieces"],
        sha256=normalised_hash(doc),
        source=source,
        timing=_timing(sections["timing"]) if "timing" in sections else None,
        jets=_jets(sections["jets"], actuator["type"]) if "jets" in sections else None,
        prefix=_prefix(sections["output"]) if "output" in sections else None,
        require_authentication="output" in sections and sections["output"]["require_authentication"],
        onboard=_onboard(sections["onboard"], plant) if "onboard" in sections else None,
        band=band,
        max_vibration=max_vibration,
        dispersion=_dispersion(doc.get("dispersion", {}), sections.get("timing")),
        unit=maneuver.get("unit"),
        names=None if form == "modal" else _names(plant_t, plant.shapes.shape[0]),
        final_position=None if form == "modal" else tuple(float(x) for x in maneuver["final_position"]),
    )


def _dispersion(table, timing: dict | None) -> dispersion_mod.Dispersion:
    checked = _check_table("dispersion", table, SCHEMA["dispersion"])
    delays = (timing["open_delay"], timing["close_delay"]) if timing else (None, None)
    return dispersion_mod.from_table(checked, *delays, given=set(table))


MAX_SPEC_BYTES = 4 << 20  # a 64-body spec in matrix form is under 200 kB
_HEADER = re.compile(r"\s*\[\[?\s*([^\]#]+?)\s*\]")
_ASSIGN = re.compile(r"\s*([^=\s#\[][^=#]*?)\s*=")


def key_at(lines: list[str], index: int) -> str:
    """The dotted key whose value is on line `index` (0-based): the last assignment at or
    above it, under its table header; best effort, for messages only."""
    key = section = None
    for line in lines[: index + 1]:
        if m := _HEADER.match(line):
            section, key = m.group(1), None
        elif m := _ASSIGN.match(line):
            key = m.group(1).strip("\"' ")
    return ".".join(_cut(p) for p in (section, key) if p) or "(top level)"


def _nesting_line(text: str) -> int:
    """Line (0-based) where arrays or inline tables first nest deeper than a spec ever does."""
    depth, line, quote = 0, 0, None
    chars = iter(text)
    for c in chars:
        if c == "\n":
            line += 1
        if quote:
            if c == "\\" and quote == '"':
                next(chars, None)
            elif c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "#":
            for c in chars:
                if c == "\n":
                    line += 1
                    break
        elif c in "[{":
            depth += 1
            if depth > 16:
                return line
        elif c in "]}":
            depth -= 1
    return 0


def _long_integer_line(text: str) -> int:
    m = re.search(r"\d[\d_]{4299,}", text)
    return text.count("\n", 0, m.start()) if m else 0


def load(path: str | Path) -> Spec:
    return parse(read(path), str(path))


def read(path: str | Path) -> dict:
    """The TOML document of a spec file, not yet checked; SpecError when it cannot be read."""
    p = Path(path)
    try:
        raw = inputs.read(p, MAX_SPEC_BYTES).data
    except inputs.InputError as e:
        raise SpecError(str(p), f"the spec file {e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        good = raw[: e.start].decode("utf-8")
        lines = good.split("\n")
        raise SpecError(f"{p}: {key_at(lines, len(lines) - 1)}",
                        f"not UTF-8 text: byte {raw[e.start]:#04x} on line {len(lines)} (TOML is UTF-8)") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(str(p), f"not valid TOML: {e}") from None
    except RecursionError:
        where = key_at(text.split("\n"), _nesting_line(text))
        raise SpecError(f"{p}: {where}", "arrays or inline tables nested too deeply to parse; no spec value nests more than 2 deep") from None
    except ValueError as e:  # tomllib passes on int()'s limit on digits
        where = key_at(text.split("\n"), _long_integer_line(text))
        raise SpecError(f"{p}: {where}", f"a number jetshape cannot read ({e})") from None
    return doc

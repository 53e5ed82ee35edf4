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
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .plant import Plant, PlantError, from_chain, from_matrices, from_modal

MAX_ORDER = 4  # robustness order per mode; beyond this the switch count explodes
MAX_BODIES = 64


class SpecError(ValueError):
    def __init__(self, path: str, message: str):
        super().__init__(f"{path}: {message}")
        self.path = path
        self.message = message


@dataclass(frozen=True)
class Field:
    kind: str  # "float", "int", "str", "bool", "floats", "matrix", "ints", "order", "float-or-floats"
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
        "masses": Field("floats", "body masses or inertias, in order along the chain", "kg or kg m^2", gt=0),
        "springs": Field("floats", "stiffness of the spring joining body i and body i+1", "N/m or N m/rad", gt=0),
        "M": Field("matrix", "mass matrix, symmetric positive definite", "kg"),
        "K": Field("matrix", "stiffness matrix, symmetric, exactly one rigid-body mode", "N/m"),
        "G": Field("matrix", "input distribution: one column per input", "1"),
        "zeta": Field("floats", "modal damping ratio of each flexible mode (only 0 is solved today)", "1", ge=0, le=0.99),
        "rigid_gain": Field("float-or-floats", "rigid-mode acceleration per unit of each input (modal form)", "1/s^2 per input", gt=None),
    },
    "plant.mode": {
        "omega": Field("float", "natural frequency", "rad/s", required=True, gt=0),
        "gain": Field("float-or-floats", "modal input gain of each input", "1/s^2 per input", required=True),
        "zeta": Field("float", "damping ratio (only 0 is solved today)", "1", default=0.0, ge=0, le=0.99),
    },
    "actuator": {
        "type": Field("str", "input structure", required=True, choices=("two-sided", "one-sided-pair")),
        "body": Field("int", "body (1 = first) the two-sided jets act on; chain form only", ge=1),
        "bodies": Field("ints", "bodies of the positive and of the negative jet; chain form only", ge=1),
    },
    "maneuver": {
        "final_position": Field("floats", "position of every body at the end of the rest-to-rest move (physical forms)", "m or rad"),
        "rigid_displacement": Field("float", "rigid modal coordinate at the end of the move (modal form)", "modal units"),
    },
    "robustness": {
        "order": Field("order", "derivative order of robustness per flexible mode: one integer for all, or a list", "1", default=0, ge=0, le=MAX_ORDER),
    },
    "solver": {
        "seeds": Field("int", "number of multi-start seeds", default=256, ge=8, le=100000),
        "seed": Field("int", "seed of the deterministic random generator for the seeds", default=0, ge=0, le=2**32 - 1),
        "pulses_per_jet": Field("int", "pulses of each one-sided jet (one-sided-pair); default 1 + sum of robustness orders", ge=1, le=8),
    },
}

REQUIRED_SECTIONS = ("plant", "actuator", "maneuver")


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

    @property
    def case(self) -> int:
        return 1 if self.actuator == "two-sided" else 2


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_number(path: str, v, f: Field, integer: bool) -> float | int:
    if integer and not (isinstance(v, int) and not isinstance(v, bool)):
        raise SpecError(path, f"must be an integer, {f.allowed()} (got {v!r})")
    if not _is_number(v) or not math.isfinite(v):
        raise SpecError(path, f"must be a finite number, {f.allowed()} (got {v!r})")
    bad = (
        (f.gt is not None and not v > f.gt)
        or (f.ge is not None and not v >= f.ge)
        or (f.le is not None and not v <= f.le)
    )
    if bad:
        raise SpecError(path, f"must be {f.allowed()} (got {v!r})")
    return v


def _check_list(path: str, v, f: Field, integer: bool) -> list:
    if not isinstance(v, list) or not v:
        raise SpecError(path, f"must be a non-empty list of numbers, each {f.allowed()} (got {v!r})")
    return [_check_number(f"{path}[{i}]", x, f, integer) for i, x in enumerate(v)]


def _check_field(path: str, v, f: Field):
    kind = f.kind
    if kind == "str":
        if not isinstance(v, str) or (f.choices and v not in f.choices):
            raise SpecError(path, f"must be {f.allowed()} (got {v!r})")
        return v
    if kind in ("float", "int"):
        return _check_number(path, v, f, kind == "int")
    if kind in ("floats", "ints"):
        return _check_list(path, v, f, kind == "ints")
    if kind == "float-or-floats":
        return [_check_number(path, v, f, False)] if _is_number(v) else _check_list(path, v, f, False)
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


def _check_table(path: str, table, fields: dict[str, Field]) -> dict:
    if not isinstance(table, dict):
        raise SpecError(path, "must be a table")
    for key in table:
        if key not in fields and not (path == "plant" and key == "mode"):
            raise SpecError(f"{path}.{key}", "unknown key; allowed: " + ", ".join(sorted(fields)))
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
    for i, z in enumerate(plant.get("zeta", [])):
        _reject_damping(f"plant.zeta[{i}]", z)
    x_f = _final_position(maneuver, n)
    return _plant_or_spec_error(lambda: from_chain(masses, springs, bodies, x_f, plant.get("zeta")))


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
    for i, z in enumerate(plant.get("zeta", [])):
        _reject_damping(f"plant.zeta[{i}]", z)
    x_f = _final_position(maneuver, n)
    return _plant_or_spec_error(lambda: from_matrices(m, k, g, x_f, plant.get("zeta")))


def _modal_plant(plant: dict, modes: list, actuator: dict, maneuver: dict) -> Plant:
    _require("plant", plant, ("rigid_gain",), "for form = 'modal'")
    _forbid("plant", plant, ("masses", "springs", "M", "K", "G", "zeta"), "for form = 'modal' (give zeta per [[plant.mode]])")
    _forbid("actuator", actuator, ("body", "bodies"), "for form = 'modal' (the gains say where the inputs act)")
    _forbid("maneuver", maneuver, ("final_position",), "for form = 'modal' (use maneuver.rigid_displacement)")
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
        _reject_damping(f"plant.mode[{i}].zeta", m["zeta"])
    return from_modal(
        gains,
        [m["omega"] for m in checked],
        [m["gain"] for m in checked],
        maneuver["rigid_displacement"],
        [m["zeta"] for m in checked],
    )


def _reject_damping(path: str, zeta: float):
    # The switch structure of Eq. (35) assumes undamped modes; damped solving is a later issue.
    if zeta != 0:
        raise SpecError(path, f"damped modes are not solved yet: must be 0 (got {zeta!r})")


def _final_position(maneuver: dict, n: int) -> list:
    _forbid("maneuver", maneuver, ("rigid_displacement",), "for a physical plant (use maneuver.final_position)")
    _require("maneuver", maneuver, ("final_position",), "for a physical plant")
    x_f = maneuver["final_position"]
    if len(x_f) != n:
        raise SpecError("maneuver.final_position", f"must give one position per body ({n}; got {len(x_f)})")
    return x_f


def _plant_or_spec_error(build) -> Plant:
    try:
        return build()
    except PlantError as e:
        raise SpecError(e.path, e.message) from None


def _orders(order, plant: Plant) -> tuple[int, ...]:
    if isinstance(order, list):
        if len(order) != plant.n_flex:
            raise SpecError("robustness.order", f"must list one order per flexible mode ({plant.n_flex}; got {len(order)})")
        return tuple(order)
    return (order,) * plant.n_flex


def _check_plant(plant: Plant, actuator: str):
    if plant.rigid_target == 0:
        raise SpecError("maneuver", "the move has zero rigid displacement: nothing to do")
    if actuator == "two-sided" and plant.rigid_gain[0] == 0:
        raise SpecError("actuator", "the input does not move the rigid body (zero rigid-mode gain)")
    if actuator == "one-sided-pair" and np.any(plant.rigid_gain == 0):
        raise SpecError("actuator", "each jet must move the rigid body (a rigid-mode gain is zero)")
    if plant.n_flex == 0:
        return
    if np.any(np.diff(plant.omega) <= 1e-9 * plant.omega[-1]):
        raise SpecError("plant", "two flexible modes share a frequency; merge them or separate the frequencies")


def normalised_hash(doc: dict) -> str:
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def parse(doc: dict, source: str = "<spec>") -> Spec:
    for key in doc:
        if key not in SCHEMA or key == "plant.mode":
            raise SpecError(key, "unknown section; allowed: " + ", ".join(s for s in SCHEMA if "." not in s))
    for section in REQUIRED_SECTIONS:
        if section not in doc:
            raise SpecError(section, "section is required")
    sections = {s: _check_table(s, doc.get(s, {}), SCHEMA[s]) for s in SCHEMA if "." not in s}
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
    _check_plant(plant, actuator["type"])
    solver = sections["solver"]
    if "pulses_per_jet" in solver and actuator["type"] != "one-sided-pair":
        raise SpecError("solver.pulses_per_jet", "only for a one-sided-pair actuator")
    return Spec(
        plant=plant,
        actuator=actuator["type"],
        orders=_orders(sections["robustness"]["order"], plant),
        seeds=solver["seeds"],
        seed=solver["seed"],
        pulses_per_jet=solver.get("pulses_per_jet"),
        sha256=normalised_hash(doc),
        source=source,
    )


def load(path: str | Path) -> Spec:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise SpecError(str(p), f"cannot read the spec file ({e.strerror})") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(str(p), f"not valid TOML: {e}") from None
    return parse(doc, str(p))

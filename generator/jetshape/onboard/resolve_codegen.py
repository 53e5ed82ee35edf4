"""Resolve codegen: the on-board re-solver, `<prefix>_resolve*.{c,h}` (docs/resolve.md).

When a spec has an `[onboard]` section, `jetshape generate` also writes

  <prefix>_resolve_casadi.c/.h  for each switch structure of the start table
                                (resolve_cells.py) its residual, residual
                                with dense Jacobian (one function) and
                                structure check, by CasADi's CodeGenerator;
  <prefix>_resolve.c/.h         data only: the start table, the structures'
                                transitions, envelope, tick and valve numbers
                                and the one model struct the runtime's
                                re-solver reads (firmware/jet_onboard.c;
                                templates/resolve.{c,h}.j2).

The square systems are resolve_system.py's; this module mirrors the on-board
quantizer in Python (for the host tests' expectations) and renders the C.
"""
from __future__ import annotations

import re
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from ..schedule import quantize as quantize_mod
from . import resolve_cells
from .resolve_system import SquareSystem, TimeFormula

# A pulse ending within this fraction of t_f of t_f ends at t_f (problem.Case2.edges snaps the same way).
SNAP_RTOL = {"double": 1e-12, "float": 1e-6}
NP_REAL = {"double": np.float64, "float": np.float32}


# ------------------------------------------------------------ on-board mirror


def edge_time(formula: TimeFormula, x, real: str):
    """The on-board evaluation of an edge time, operation by operation, in `real`."""
    t_ = NP_REAL[real]
    if formula.i1 < 0:
        return t_(0.0)
    t = t_(x[formula.i1])
    if formula.c1 == 2:
        t = t_(t + t)
    if formula.c2 > 0:
        t = t_(t + t_(x[formula.i2]))
    elif formula.c2 < 0:
        t = t_(t - t_(x[formula.i2]))
    if formula.snap:
        tf = t_(x[len(x) - 1])
        if abs(t_(t - tf)) <= t_(SNAP_RTOL[real]) * tf:
            t = tf
    return t


def closing_shift(timing, real: str):
    t_ = NP_REAL[real]
    return t_(t_(timing.open_delay) - t_(timing.close_delay))


def nearest_ticks(system: SquareSystem, x, timing, real: str) -> list[int]:
    """Commanded tick of each on-board transition: the nearest rule of docs/quantization.md in `real`.

    In double this is quantize.py's arithmetic (commanded_x, nearest_tick); in
    float the same operations rounded to float32, as the float build does.
    """
    t_ = NP_REAL[real]
    x = [t_(v) for v in x]
    rate = t_(timing.tick_rate)
    shift = closing_shift(timing, real)
    ticks = []
    for tr in system.transitions:
        t = edge_time(tr.time, x, real)
        xi = t_(t * rate) if tr.opens else t_(t_(t + shift) * rate)
        k = np.floor(xi)
        ticks.append(int(k) + (1 if t_(xi - k) >= t_(0.5) else 0))
    if timing and spec_two_sided(system):
        closing = {tr.edge: ticks[i] for i, tr in enumerate(system.transitions) if not tr.opens}
        ticks = [max(k, closing[tr.edge]) if tr.opens and tr.edge in closing else k for k, tr in zip(ticks, system.transitions)]
    return ticks


def spec_two_sided(system: SquareSystem) -> bool:
    return system.case == 1


def onboard_edges(system: SquareSystem, x, spec, real: str):
    """(ticks, masks) the on-board quantizer produces for x, or the SpecError it would refuse with."""
    ticks = nearest_ticks(system, x, spec.timing, real)
    trans = [quantize_mod.Transition(tr.edge, tr.side, tr.opens, 0.0, 0.0) for tr in system.transitions]
    err = quantize_mod.violation(trans, ticks, spec.jets, spec.timing)
    if err is not None:
        raise err
    return quantize_mod.edges(trans, ticks, spec.jets)


# ------------------------------------------------------------------ C code


# CasADi's CodeGenerator writes every constant as a double literal (2., 5.0000000000000000e-01) and calls
# the double math functions whatever casadi_real is, with no option for either (CasADi 3.8), and no
# typedef or macro changes a literal's type: the float build rewrites them (_c_float_body), the double
# build uses CasADi's output as it is.
_FLOAT_LITERAL = re.compile(r"(?<![\w.])((?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(?![\w.])")


# C99 <math.h> functions CasADi's code may call; the float build calls their f versions.
_MATH_CALL = re.compile(r"(?<![\w.])(sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|log|sqrt|pow|fabs|"
                        r"floor|ceil|fmin|fmax|fmod|erf|hypot)\(")


def _c_float_body(code: str) -> str:
    """CasADi's statements in float: every floating literal suffixed f, every math call its f version
    (sinf, cosf, ...; comments and directives untouched). Explicit names rather than <tgmath.h>, whose
    newlib version needs the complex long double functions newlib lacks."""
    out = []
    for line in code.splitlines(keepends=True):
        stripped = line.lstrip()
        if stripped.startswith(("/*", "*", "#")):
            out.append(line)
        else:
            line = _FLOAT_LITERAL.sub(lambda m: m.group(1) + "f", line)
            out.append(_MATH_CALL.sub(lambda m: m.group(1) + "f(", line))
    text = "".join(out)
    for line in text.splitlines():
        if not line.lstrip().startswith(("/*", "*", "#")):
            left = re.findall(r"(?<![\w.])(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?(?![\w.f])", line)
            assert not left, f"double literal left in float code: {line!r}"
    return text


def casadi_functions(system: SquareSystem, name: str) -> list:
    """One structure's functions for the C: residual, residual with Jacobian, structure check."""
    z = ca.SX.sym("z", system.n_z)
    p = ca.SX.sym("p", system.n_p)
    r = system.residual(z, p)
    return [
        ca.Function(f"{name}_residual", [z, p], [r], ["z", "p"], ["r"]),
        # F and dF/dz in one function, dF/dz formed from F's own expression graph, so that
        # their common subexpressions (the sines and cosines) are computed once.
        ca.Function(f"{name}_residual_jacobian", [z, p], [r, ca.densify(ca.jacobian(r, z))],
                    ["z", "p"], ["r", "J"], {"cse": True}),
        ca.Function(f"{name}_check", [z], [system.check(z)], ["z"], ["h"]),
    ]


def casadi_name(prefix: str, k: int) -> str:
    return f"{prefix}_rs{k}"


def casadi_sources(env, systems: list, prefix: str, precision: str, banner: str) -> dict[str, bytes]:
    """<prefix>_resolve_casadi.c/.h by CasADi's CodeGenerator, made to build under the project's flags
    (templates/resolve_casadi.*.j2 put the includes around it)."""
    base = f"{prefix}_resolve_casadi"
    funcs = [f for k, s in enumerate(systems) for f in casadi_functions(s, casadi_name(prefix, k))]
    opts = {
        "with_header": True,
        "casadi_real": precision,
        "casadi_int": "int32_t",
        # CasADi adds "_": its internal names become <prefix>_rs_f0, ... (a "__" would be reserved in C++)
        "prefix": f"{prefix}_rs",
        "with_mem": False,
        "main": False,
        "mex": False,
        "cpp": False,
        "include_math": False,  # resolve_casadi.c.j2 includes math.h
        "verbose": False,
        "indent": 2,
    }
    cg = ca.CodeGenerator(f"{base}.c", opts)
    for f in funcs:
        cg.add(f)
    with tempfile.TemporaryDirectory() as d:
        cg.generate(d + "/")
        c_text = Path(d, f"{base}.c").read_text()
        h_text = Path(d, f"{base}.h").read_text()
    if precision == "float":
        c_text = _c_float_body(c_text)
    ctx = {"banner": banner, "base": base, "is_float": precision == "float"}
    return {f"{base}.c": env.get_template("resolve_casadi.c.j2").render(body=c_text, **ctx).encode(),
            f"{base}.h": env.get_template("resolve_casadi.h.j2").render(body=h_text, **ctx).encode()}


def c_real(x: float, precision: str) -> str:
    if precision == "float":
        v = np.float32(x)
        text = repr(float(v))
        # shortest decimal that round-trips to this float32
        for digits in range(1, 10):
            cand = f"{float(v):.{digits}g}"
            if np.float32(float(cand)) == v:
                text = cand
                break
        if not any(ch in text for ch in ".e"):
            text += ".0"
        return text + "f"
    text = repr(float(x))
    return text if any(ch in text for ch in ".en") else text + ".0"




def _padded(values, size: int, prec: str) -> list[str]:
    return [c_real(v, prec) for v in values] + [c_real(0.0, prec)] * (size - len(values))


def structure_rows(systems: list, prefix: str) -> tuple[list[dict], list[dict]]:
    """(per structure its sizes, functions and transitions' place; every structure's transitions, in order)."""
    rows, transitions = [], []
    for k, s in enumerate(systems):
        rows.append({"k": k, "name": casadi_name(prefix, k), "n_z": s.n_z, "n_x": s.n_x, "n_check": s.n_check,
                     "first": len(transitions), "n_transitions": len(s.transitions),
                     "note": s.note, "condition": f"{s.condition:.3g}"})
        transitions += [
            {"i1": tr.time.i1, "c1": tr.time.c1, "i2": tr.time.i2, "c2": tr.time.c2, "snap": int(tr.time.snap),
             "side": 0 if tr.side > 0 else 1, "opens": int(tr.opens), "edge": tr.edge}
            for tr in s.transitions
        ]
    return rows, transitions


def start_rows(table: resolve_cells.StartTable, n_z: int, prec: str) -> tuple[list[dict], list[int]]:
    """(every start as C literals, padded to n_z unknowns; the index of each leaf's first start, then the count)."""
    rows, first = [], []
    for leaf in table.leaves:
        first.append(len(rows))
        for s in leaf:
            slope = [list(row) for row in s.slope] + [[0.0] * s.slope.shape[1]] * (n_z - s.slope.shape[0])
            rows.append({"structure": s.structure, "p": [c_real(v, prec) for v in s.p], "z": _padded(s.z, n_z, prec),
                         "slope": [[c_real(v, prec) for v in row] for row in slope]})
    return rows, first + [len(rows)]


def context(spec, table: resolve_cells.StartTable, banner: str) -> dict:
    o = spec.onboard
    prec = o.precision
    systems = table.systems
    structures, transitions = structure_rows(systems, spec.prefix)
    n_z = max(s.n_z for s in systems)
    starts, first = start_rows(table, n_z, prec)
    nodes = table.partition.node_rows()
    if len(starts) > resolve_cells.MAX_INDEX or len(nodes) > resolve_cells.MAX_INDEX:
        raise ValueError(f"{len(starts)} starts and {len(nodes)} tree nodes: the on-board indices hold "
                         f"at most {resolve_cells.MAX_INDEX}")
    modes = systems[0].modes
    t = spec.timing
    return {
        "banner": banner,
        "prefix": spec.prefix,
        "PREFIX": spec.prefix.upper(),
        "real": prec,
        "is_float": prec == "float",
        "sfx": "f" if prec == "float" else "d",  # the runtime re-solver's precision (jet_onboard.h)
        "structures": structures,
        "n_x": max(s.n_x for s in systems),
        "n_z": n_z,
        "n_p": systems[0].n_p,
        "n_check": max(s.n_check for s in systems),
        "n_transitions": max(len(s.transitions) for s in systems),
        "n_flex": spec.plant.n_flex,
        "case": spec.case,
        "cells": o.cells,
        "n_cells": o.cells ** (spec.plant.n_flex + 1),
        "n_leaves": len(table.leaves),
        "nodes": nodes,
        "max_depth": table.partition.depth,
        "starts": starts,
        "cell_first": first,
        "max_starts": max(len(c) for c in table.leaves),
        "omega0": [c_real(spec.plant.omega[m], prec) for m in modes],
        "modes": list(modes),
        "target0": c_real(spec.plant.rigid_target, prec),
        "freq_lo": [c_real(r[0], prec) for r in o.frequency_scale],
        "freq_hi": [c_real(r[1], prec) for r in o.frequency_scale],
        "disp_lo": c_real(o.displacement_scale[0], prec),
        "disp_hi": c_real(o.displacement_scale[1], prec),
        "max_iterations": o.max_iterations,
        "tolerance": c_real(o.tolerance, prec),
        "substeps": o.substeps,
        "transitions": transitions,
        "n_all_transitions": len(transitions),
        "two_sided": int(spec.case == 1),
        "snap_rtol": c_real(SNAP_RTOL[prec], prec),
        "tick_rate": t.tick_rate,
        "rate_real": c_real(float(t.tick_rate), prec),
        "shift": c_real(float(closing_shift(t, prec)), prec),
        "min_on_ticks": t.min_on_ticks,
        "min_off_ticks": t.min_off_ticks,
        "positive_mask": f"0x{spec.jets.side_mask(1):08X}u",
        "negative_mask": f"0x{spec.jets.side_mask(-1):08X}u",
    }


def file_names(prefix: str) -> dict[str, str]:
    return {"resolve.c.j2": f"{prefix}_resolve.c", "resolve.h.j2": f"{prefix}_resolve.h"}


def render(env, spec, table: resolve_cells.StartTable, banner: str) -> dict[str, bytes]:
    """Every re-solver file of `spec` with its start table (resolve_cells.start_table), name -> bytes."""
    files = casadi_sources(env, table.systems, spec.prefix, spec.onboard.precision, banner)
    ctx = context(spec, table, banner)
    for template, name in file_names(spec.prefix).items():
        files[name] = env.get_template(template).render(**ctx).encode()
    return files

"""Sweep: a family of certified solutions over a grid of spec values.

Each `--vary KEY=START:STOP:COUNT` is an axis of COUNT evenly spaced values
(START and STOP included) of one spec key, `section.key`. A key whose value in
the spec is a list (maneuver.final_position, plant.masses, ...) is scaled by
the value, every entry alike; any other key is set to it. The grid is every
combination of the axes' values, the first axis varying slowest. Every point
is solved as `jetshape solve` would solve that spec, and every point is
listed in the index: a point that is refused (a bad value), not solved, or
not certified says why, and is never left out.
"""
from __future__ import annotations

import copy
import itertools
import json
import math
from dataclasses import dataclass

import numpy as np

from ..util.errors import NoSolution, SpecError, UsageError

SCHEMA = "jetshape.sweep/1"
MARKER = ".jetshape-sweep"
MAX_COUNT = 10_000
MAX_POINTS = 100_000
NUMERIC = ("float", "int", "floats", "float-or-floats", "order", "matrix")


@dataclass(frozen=True)
class Axis:
    key: str  # section.key
    values: tuple[float, ...]
    integer: bool  # an integer key: the values are whole numbers


def parse_vary(text: str) -> Axis:
    """The Axis of one --vary argument; UsageError naming it when it is malformed."""
    from ..model.spec import SCHEMA as SPEC_SCHEMA

    key, sep, grid = text.partition("=")
    parts = grid.split(":")
    if not sep or len(parts) != 3:
        raise UsageError(f"--vary {text}", "must be KEY=START:STOP:COUNT, e.g. maneuver.final_position=0.5:2:16")
    section, _, name = key.rpartition(".")
    field = SPEC_SCHEMA.get(section, {}).get(name) if section != "plant.mode" else None
    if field is None:
        raise UsageError(f"--vary {key}", "is not a spec key (section.key, docs/spec.md)")
    if field.kind not in NUMERIC:
        raise UsageError(f"--vary {key}", "is not a numeric key")
    try:
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise UsageError(f"--vary {text}", "START and STOP must be numbers and COUNT an integer") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise UsageError(f"--vary {text}", "START and STOP must be finite")
    if not 1 <= count <= MAX_COUNT:
        raise UsageError(f"--vary {text}", f"COUNT must be 1 .. {MAX_COUNT} (got {count})")
    if count == 1 and start != stop:
        raise UsageError(f"--vary {text}", "COUNT 1 needs START = STOP")
    values = np.linspace(start, stop, count)
    integer = field.kind in ("int", "order")
    if integer and not np.all(values == np.round(values)):
        raise UsageError(f"--vary {text}", f"{key} is an integer: the grid must hit whole numbers only")
    return Axis(key, tuple(float(v) for v in values), integer)


def grid(axes: list[Axis]) -> list[tuple[float, ...]]:
    n = math.prod(len(a.values) for a in axes)
    if n > MAX_POINTS:
        raise UsageError("--vary", f"the grid has {n} points, more than {MAX_POINTS}")
    return list(itertools.product(*(a.values for a in axes)))


def _current(doc: dict, key: str):
    section, name = key.rsplit(".", 1)
    table = doc.get(section)
    return table.get(name) if isinstance(table, dict) else None


def labels(doc: dict, axes: list[Axis]) -> list[str]:
    """What each axis is called in messages and figures: a list-valued key is scaled, so its label says so."""
    return [f"{a.key} (scale)" if isinstance(_current(doc, a.key), list) else a.key for a in axes]


def point_line(i: int, names: list[str], values: tuple[float, ...], result: dict) -> str:
    """One line per grid point: its values, what became of it and its t_f."""
    where = ", ".join(f"{n} = {v:g}" for n, v in zip(names, values))
    tf = "" if result["tf"] is None else f"  t_f {result['tf']:.6f} s"
    return f"{point_name(i)}  {where}: {result['status']}{tf}"


def _scaled(value, factor: float):
    return [_scaled(v, factor) for v in value] if isinstance(value, list) else value * factor


def point_document(doc: dict, axes: list[Axis], values: tuple[float, ...]) -> dict:
    """The spec document of one grid point."""
    out = copy.deepcopy(doc)
    for axis, v in zip(axes, values):
        section, name = axis.key.rsplit(".", 1)
        table = out.setdefault(section, {})
        if not isinstance(table, dict):
            continue  # parse refuses the section and names it
        current = _current(doc, axis.key)
        table[name] = _scaled(current, v) if isinstance(current, list) else int(v) if axis.integer else v
    return out


def solve_point(doc: dict, source: str, bound: bool | None, allow_uncertified: bool) -> dict:
    """Solve one point: {"status", "tf", "error", "solution" (its JSON text)}; never raises for a bad point."""
    from ..solver.solve import solve
    from ..model.spec import parse

    try:
        solution = solve(parse(doc, source), bound=bound)
    except SpecError as e:
        return {"status": "spec error", "tf": None, "error": str(e)}
    except NoSolution as e:
        return {"status": "no solution", "tf": None, "error": str(e)}
    except (ArithmeticError, ValueError, RuntimeError, NotImplementedError) as e:
        return {"status": "failed", "tf": None, "error": f"{type(e).__name__}: {e}"}
    if not solution.shippable and not allow_uncertified:
        return {"status": "uncertified", "tf": solution.tf, "error": solution.refusal()}
    return {"status": "certified" if solution.shippable else "uncertified, allowed", "tf": solution.tf,
            "error": solution.refusal() or None, "solution": solution.to_json()}


# Points per task: a point solves in a few tens of milliseconds, about what a
# dask task costs the scheduler and the client, so with one point per task two
# workers swept only 1.1x as fast as one process.
POINTS_PER_TASK = 8


def solve_points(tasks: list[tuple]) -> list[dict]:
    """solve_point of each argument tuple: the unit of work of a worker."""
    return [solve_point(*t) for t in tasks]


def run(engine, tasks: list[tuple], on_point=None) -> list[dict]:
    """solve_point over tasks on `engine`, POINTS_PER_TASK to a task, in task order; on_point(n) per n solved."""
    chunks = [(tasks[i:i + POINTS_PER_TASK],) for i in range(0, len(tasks), POINTS_PER_TASK)]
    done = None if on_point is None else (lambda _, results: on_point(len(results)))
    return [r for results in engine.map(solve_points, chunks, done) for r in results]


def point_name(i: int) -> str:
    return f"point-{i:05d}.json"


def files(spec_path: str, doc: dict, sha256: str, axes: list[Axis], points: list[tuple], results: list[dict]) -> dict[str, str]:
    """name -> text of every JSON file of the sweep folder: one per solved point, and index.json."""
    out = {}
    rows = []
    for i, (values, r) in enumerate(zip(points, results)):
        row = {"point": i, "values": dict(zip((a.key for a in axes), values)), "status": r["status"], "tf": r["tf"],
               "file": None, "error": r["error"]}
        if "solution" in r:
            row["file"] = point_name(i)
            out[row["file"]] = r["solution"]
        rows.append(row)
    failed = [row["point"] for row in rows if row["file"] is None]
    index = {"schema": SCHEMA, "spec": spec_path, "spec_sha256": sha256,
             "axes": [{"key": a.key, "values": list(a.values),
                       "applied": "scaled" if isinstance(_current(doc, a.key), list) else "set"} for a in axes],
             "points": len(rows), "solved": len(rows) - len(failed), "failed": failed, "grid": rows}
    out["index.json"] = json.dumps(index, indent=2, allow_nan=False) + "\n"
    return out


def tf_figure(names: list[str], axes: list[Axis], points: list[tuple], results: list[dict], path) -> None:
    """t_f over the grid: a curve for one axis, a colour map for two, t_f per point for more. Failures in red."""
    from ..report.report import DPI, PNG_METADATA, pyplot

    plt = pyplot()
    tf = np.array([r["tf"] if r.get("solution") else np.nan for r in results], dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    bad = np.isnan(tf)
    if len(axes) == 2:
        shape = (len(axes[0].values), len(axes[1].values))
        mesh = ax.pcolormesh(axes[1].values, axes[0].values, tf.reshape(shape), shading="nearest")
        fig.colorbar(mesh, ax=ax, label="t_f (s)")
        p = np.array(points)
        ax.plot(p[bad, 1], p[bad, 0], "rx", label="not solved or not certified")
        ax.set_xlabel(names[1])
        ax.set_ylabel(names[0])
    else:
        x = np.array([p[0] for p in points]) if len(axes) == 1 else np.arange(len(points))
        ax.plot(x, tf, "o-", ms=3)
        ax.plot(x[bad], np.full(int(bad.sum()), np.nanmin(tf) if not bad.all() else 0.0), "rx",
                label="not solved or not certified")
        ax.set_xlabel(names[0] if len(axes) == 1 else "grid point (first axis slowest)")
        ax.set_ylabel("t_f (s)")
    if bad.any():
        ax.legend(loc="best")
    ax.set_title(f"least time over the grid ({int((~bad).sum())} of {len(points)} points solved)")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, metadata=PNG_METADATA)
    plt.close(fig)

"""Baseline for the on-board re-solve: a switch-time table with bilinear interpolation.

Over the spec's [onboard] envelope (frequency scale x displacement scale;
case 1 with one flexible mode, as paper_case1_robust), the exact roots are
tabulated on G x G nodes; on board the half switch times tau are bilinearly
interpolated (bench/lookup_bench.c). For each G this reports

  memory     table bytes (nodes x unknowns x sizeof real) plus node coordinates
  accuracy   at TEST_POINTS random points of the envelope, against the exact
             root there: worst switch-time error, and worst residual vibration
             (response.residual_amplitude, relative to the move) of the
             interpolated schedule; the re-solver's is at rounding level
  speed      x86-64 instructions per lookup from callgrind, float and double:
             (Ir of K lookups - Ir of 0) / K

Exact roots: Newton continued from the nominal root in SUBSTEPS steps, as the
on-board re-solver does.

    .venv/bin/python bench/lookup.py
"""
from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from jetshape.model import response
from jetshape.solver import roots
from jetshape.model import spec as spec_mod

from offline import new_problem

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "examples" / "paper_case1_robust.toml"
GRIDS = (5, 9, 17)  # each a subgrid of the last: its nodes are solved once
TEST_POINTS = 100
SUBSTEPS = 4
NEWTON_ITERATIONS = 8  # per sub-step
LOOKUPS = 2000
ROOT_TOL = 1e-11  # Newton's rounding floor on these sums is above roots.ROOT_TOL for some points


def exact_tau(problem, tau0, points) -> np.ndarray:
    """(len(points), n) exact roots at (frequency scale, displacement scale) points, all at once.

    Plain Newton (steps are small along the continuation) with one parameter
    column per point, as roots.newton_batch's maps but with p varying.
    """
    residual, jacobian = problem.functions
    count, n = len(points), problem.n_unknowns
    fmap, jmap = residual.map(count), jacobian.map(count)
    p0 = problem.params()[:, None]
    scale = np.array([[fs] * len(problem.modes) + [ds] for fs, ds in points]).T
    x = np.repeat(tau0[:, None], count, axis=1)
    for s in range(1, SUBSTEPS + 1):
        p = p0 * (1 + (scale - 1) * s / SUBSTEPS)
        for _ in range(NEWTON_ITERATIONS):
            f = np.array(fmap(x, p))
            jac = np.array(jmap(x, p)).reshape(n, count, n).transpose(1, 0, 2)
            x = x - np.linalg.solve(jac, f.T[:, :, None])[:, :, 0].T
    norm = np.max(np.abs(np.array(fmap(x, p))), axis=0)
    bad = [k for k in range(count) if not (norm[k] <= ROOT_TOL and roots.case1_valid(x[:, k]))]
    if bad:
        raise RuntimeError(f"no root by continuation at {[points[k] for k in bad[:3]]} ...")
    return x.T


def interpolate(freq, disp, table, fs, ds) -> np.ndarray:
    """Same arithmetic as lookup_bench.c, in double."""
    i = min(max(np.searchsorted(freq, fs, side="right") - 1, 0), len(freq) - 2)
    j = min(max(np.searchsorted(disp, ds, side="right") - 1, 0), len(disp) - 2)
    u = (fs - freq[i]) / (freq[i + 1] - freq[i])
    v = (ds - disp[j]) / (disp[j + 1] - disp[j])
    a = table[i, j] + u * (table[i + 1, j] - table[i, j])
    b = table[i, j + 1] + u * (table[i + 1, j + 1] - table[i, j + 1])
    return a + v * (b - a)


def vibration(problem, tau, fs, ds) -> float:
    plant = problem.plant.with_frequency_scale(fs).with_target(problem.plant.rigid_target * ds)
    times, levels = problem.edges(tau)
    return float(np.max(response.residual_amplitude(plant, times, levels)) / abs(plant.rigid_target))


def header(freq, disp, table, real: str) -> str:
    fmt = (lambda v: repr(float(v))) if real == "double" else (lambda v: f"{float(np.float32(v))!r}f")
    rows = ",\n".join("  {" + ", ".join("{" + ", ".join(fmt(v) for v in cell) + "}" for cell in row) + "}" for row in table)
    return (f"typedef {real} LK_real;\n#define LK_NF {len(freq)}u\n#define LK_ND {len(disp)}u\n#define LK_N {table.shape[2]}u\n"
            f"static const LK_real lk_freq[LK_NF] = {{{', '.join(fmt(v) for v in freq)}}};\n"
            f"static const LK_real lk_disp[LK_ND] = {{{', '.join(fmt(v) for v in disp)}}};\n"
            f"static const LK_real lk_tau[LK_NF][LK_ND][LK_N] = {{\n{rows}\n}};\n")


def instructions(freq, disp, table, real: str, work: Path) -> int:
    (work / "lookup_table.h").write_text(header(freq, disp, table, real))
    exe = work / f"lookup_{real}"
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{work}",
                    str(ROOT / "bench" / "lookup_bench.c"), "-o", str(exe)], check=True)

    def ir(k: int) -> int:
        out = work / f"cg.{real}.{k}"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe), str(k)],
                       check=True, capture_output=True)
        return int(re.search(r"^(?:summary|totals):\s+(\d+)", out.read_text(), re.M).group(1))

    return (ir(LOOKUPS) - ir(0)) // LOOKUPS


def measure(spec_path: Path = SPEC) -> dict:
    spec = spec_mod.load(spec_path)
    if spec.onboard is None or spec.actuator != "two-sided" or spec.plant.n_flex != 1:
        raise ValueError(f"{spec_path.name}: the lookup baseline needs case 1, one flexible mode and [onboard]")
    problem = new_problem(spec)
    tau0 = roots.find_roots(problem, spec.seeds, spec.seed).x[0]
    (f_lo, f_hi), = spec.onboard.frequency_scale
    d_lo, d_hi = spec.onboard.displacement_scale
    rng = np.random.default_rng(0)
    points = list(zip(rng.uniform(f_lo, f_hi, TEST_POINTS), rng.uniform(d_lo, d_hi, TEST_POINTS)))
    tests = [(fs, ds, tau) for (fs, ds), tau in zip(points, exact_tau(problem, tau0, points))]
    fine = GRIDS[-1]
    nodes = [(fs, ds) for fs in np.linspace(f_lo, f_hi, fine) for ds in np.linspace(d_lo, d_hi, fine)]
    fine_table = exact_tau(problem, tau0, nodes).reshape(fine, fine, -1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for g in GRIDS:
            freq, disp = np.linspace(f_lo, f_hi, g), np.linspace(d_lo, d_hi, g)
            step = (fine - 1) // (g - 1)
            table = fine_table[::step, ::step]
            dt = max(np.max(np.abs(interpolate(freq, disp, table, fs, ds) - tau)) for fs, ds, tau in tests)
            vib = max(vibration(problem, interpolate(freq, disp, table, fs, ds), fs, ds) for fs, ds, _ in tests)
            n_real = table.size + 2 * g
            rows.append({"grid": f"{g}x{g}", "bytes_float": 4 * n_real, "bytes_double": 8 * n_real,
                         "max_dt_ms": 1e3 * dt, "max_vibration": vib,
                         "instr_float": instructions(freq, disp, table, "float", Path(tmp)),
                         "instr_double": instructions(freq, disp, table, "double", Path(tmp))})
    exact_vib = max(vibration(problem, tau, fs, ds) for fs, ds, tau in tests)
    return {"spec": spec_path.name, "freq": (f_lo, f_hi), "disp": (d_lo, d_hi), "rows": rows, "exact_vibration": exact_vib}


def lines(m: dict) -> list[str]:
    out = [f"Lookup baseline for {m['spec']}: envelope frequency scale {list(m['freq'])} x displacement scale "
           f"{list(m['disp'])}, bilinear interpolation of the half switch times, {TEST_POINTS} random test points. "
           f"Exact roots at those points leave a residual vibration of at most {m['exact_vibration']:.1e} (relative to the move). "
           "Case 1 only: the case-2 re-solver's KKT system has no lookup counterpart here. Instructions: x86-64, "
           "gcc -O2, (Ir of K lookups - Ir of 0) / K under callgrind; the cell search is linear, hence the growth with the grid.",
           "",
           "| grid | table bytes float / double | worst switch-time error (ms) | worst residual vibration | instructions per lookup float / double |",
           "|---|---|---|---|---|"]
    out += [f"| {r['grid']} | {r['bytes_float']} / {r['bytes_double']} | {r['max_dt_ms']:.3f} | {r['max_vibration']:.2e} "
            f"| {r['instr_float']} / {r['instr_double']} |" for r in m["rows"]]
    return out


def main() -> int:
    print("\n".join(lines(measure(Path(sys.argv[1]) if len(sys.argv) > 1 else SPEC))))
    return 0


if __name__ == "__main__":
    sys.exit(main())

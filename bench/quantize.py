"""Nearest versus optimized rounding for paper_case1_robust at 100 Hz and 1 kHz.

Prints, for each tick rate, the residual vibration (nominal, and RMS / max
over the spec's robustness band) and the rigid positioning error of the
continuous Solution, of nearest rounding and of optimized rounding, all from
response.py's exact simulation of the input the delayed valves produce.
Every figure is relative to the move; see docs/quantization.md.

    .venv/bin/python bench/quantize.py
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from jetshape.schedule import quantize
from jetshape.solver import solve
from jetshape.model import spec

SPEC = Path(__file__).resolve().parents[1] / "examples" / "paper_case1_robust.toml"
RATES = (100, 1000)


def row(label: str, f: quantize.Figures) -> str:
    vib = max(f.vibration, default=0.0)
    return (f"  {label:<10} {vib:12.3e} {f.band_rms:12.3e} {f.band_max:12.3e}"
            f" {f.position_error:+12.3e} {f.velocity_error:+12.3e} {f.cost:12.3e}")


def main() -> int:
    base = spec.load(SPEC)
    solution = solve.solve(base)
    print(f"{SPEC.name}: t_f = {solution.tf:.6f} s, band {list(base.timing.rounding_band)} ({base.timing.rounding_band_points} points),"
          f" open/close delay {base.timing.open_delay}/{base.timing.close_delay} s")
    for rate in RATES:
        timing = dataclasses.replace(base.timing, tick_rate=rate, quantization="optimized")
        s = quantize.quantize(dataclasses.replace(base, timing=timing), solution)
        print(f"\n{rate} Hz ({len(s.ticks)} edges, {s.duration_ticks} ticks, optimized search: {s.evaluations} cost evaluations)")
        print(f"  {'':<10} {'vib nominal':>12} {'vib band rms':>12} {'vib band max':>12} {'position':>12} {'velocity':>12} {'cost':>12}")
        print(row("continuous", s.before))
        print(row("nearest", s.nearest))
        print(row("optimized", s.after))
    return 0


if __name__ == "__main__":
    sys.exit(main())

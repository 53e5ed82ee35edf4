"""Offline solve time: median of repeated runs, and the ratio to the paper's robust case 1.

Run: make bench   (or .venv/bin/python bench/solve_time.py [--repeat N])
Prints figures only; nothing here is asserted by the tests.
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from jetshape import spec as spec_mod
from jetshape.solve import solve

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CASES = ["paper_case1", "paper_case1_robust", "paper_case2", "paper_case2_robust", "chain4_robust"]
BASELINE = "paper_case1_robust"


def median_seconds(spec, repeat: int) -> tuple[float, object]:
    times, sol = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        sol = solve(spec)
        times.append(time.perf_counter() - start)
    return statistics.median(times), sol


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rows = {}
    for name in CASES:
        spec = spec_mod.load(EXAMPLES / f"{name}.toml")
        rows[name] = median_seconds(spec, args.repeat) + (spec,)
    base = rows[BASELINE][0]
    print(f"solve time, median of {args.repeat} runs (same process); ratio against {BASELINE}")
    print(f"{'spec':22} {'switches':>8} {'seeds':>6} {'median s':>9} {'ratio':>7} {'t_f s':>9}  certified")
    for name, (seconds, sol, spec) in rows.items():
        print(
            f"{name:22} {len(sol.switch_times):8d} {spec.seeds:6d} {seconds:9.3f} {seconds / base:7.2f}"
            f" {sol.tf:9.4f}  {sol.certificate.certified}"
        )


if __name__ == "__main__":
    main()

"""Offline solve time of solve() with the LP bound on and off, against the paper-structure-only pipeline.

The baseline is what solve() did before it knew other structures: the
multi-start of the paper's structure, the independent checks and the
certificate of its best root (roots.find_roots + attempts.attempt). With the
bound off and a certified paper root, solve() does exactly that and no more,
so its ratio to the baseline should stay at 1; the bound-on column adds the LP
bound (lpbound.py); the hub spec adds the structure search as well.

Run: .venv/bin/python bench/solve_time.py [--repeat N]   (also part of bench/run)
Prints figures only; nothing here is asserted by the tests.
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from jetshape.solver import attempts, roots
from jetshape.solver import solve as solve_mod
from jetshape.model import spec as spec_mod

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CASES = ["paper_case1", "paper_case1_robust", "paper_case2", "paper_case2_robust", "chain4_robust", "hub_appendage_robust"]


def paper_only(spec):
    """The baseline: the paper's structure, checked and certified (solve() before the structure search)."""
    problem = roots.make_problem(spec.plant, spec.actuator, spec.orders, spec.pulses_per_jet)
    found = roots.find_roots(problem, spec.seeds, spec.seed)
    return attempts.attempt("paper", problem, found.x[0], roots.bounds_of(spec.actuator))


def median_seconds(run, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        start = time.process_time()  # CPU time: others load the machine
        out = run()
        times.append(time.process_time() - start)
    return statistics.median(times), out


def measure(repeat: int) -> list[dict]:
    rows = []
    for name in CASES:
        spec = spec_mod.load(EXAMPLES / f"{name}.toml")
        base, attempt = median_seconds(lambda: paper_only(spec), repeat)
        off, sol_off = median_seconds(lambda: solve_mod.solve(spec, bound=False), repeat)
        on, sol = median_seconds(lambda: solve_mod.solve(spec, bound=True), repeat)
        rows.append({"name": name, "base": base, "off": off, "on": on, "sol": sol, "paper": attempt})
    return rows


def lines(rows, repeat: int) -> list[str]:
    out = [
        f"Median CPU time of {repeat} runs each, same process. baseline = the paper's structure only (multi-start, checks, "
        "certificate); bound off / on = `solve(spec, bound=False / True)`; ratio = that / baseline.",
        "",
        "| spec | baseline s | bound off s | ratio | bound on s | ratio | t_f (s) | structure | paper's t_f (s) "
        "| paper certified | LP bound (s) | certified |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        sol = r["sol"]
        out.append(
            f"| {r['name']} | {r['base']:.3f} | {r['off']:.3f} | {r['off'] / r['base']:.2f} | {r['on']:.3f} "
            f"| {r['on'] / r['base']:.2f} | {sol.tf:.6f} | {sol.structure.source} | {r['paper'].tf:.6f} "
            f"| {r['paper'].certified} | {sol.bound.tf:.6f} | {sol.shippable} |"
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print("\n".join(lines(measure(args.repeat), args.repeat)))


if __name__ == "__main__":
    main()

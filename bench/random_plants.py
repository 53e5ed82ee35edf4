"""Sweep of random plants: the certified fraction and solve-time percentiles of solve().

Plant k is jetshape_testing.plants.random_spec(default_rng(SEED0 + k), seeds)
(chains, hub-dominated and coupled plants, masses and stiffnesses over two
decades, orders 0 to 2, both actuator types; the same families as
generator/tests/test_random_plants.py, other seeds). Each is solved with the
LP bound on, in worker processes (one per core); a plant counts as shipped
when its solution is certified and within its bound. Failures are listed with
their index, so each can be solved again by hand. Solve times are the worker's
CPU time (time.process_time): on a machine others load, wall time measures them.

    .venv/bin/python bench/random_plants.py [--count N] [--workers W] [--seeds S] [--json FILE]

Not part of bench/run (10^4 plants take about 8 hours on one core); its
figures in bench/RESULTS.md ("Random-plant sweep") are pasted from a run of
this script, command included.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import statistics
import time
from collections import Counter

from jetshape.util import blas

blas.single_threaded()  # before numpy loads BLAS (jetshape/util/blas.py)

import numpy as np

SEED0 = 1_000_000  # far from the test suite's seeds


def solve_one(args) -> dict:
    k, seeds = args
    from jetshape.model import spec as spec_mod
    from jetshape.util.errors import NoSolution
    from jetshape.solver.solve import solve
    from jetshape_testing.plants import random_spec

    doc = random_spec(np.random.default_rng(SEED0 + k), seeds=seeds)
    row = {"k": k, "form": doc["plant"]["form"], "actuator": doc["actuator"]["type"], "order": doc["robustness"]["order"]}
    start = time.process_time()
    try:
        sol = solve(spec_mod.parse(doc))
    except NoSolution as e:
        return {**row, "seconds": time.process_time() - start, "outcome": "no solution", "why": str(e)[:200]}
    except Exception as e:  # a crash is a finding: listed with its plant, and the sweep goes on
        return {**row, "seconds": time.process_time() - start, "outcome": "crashed",
                "why": f"{type(e).__name__}: {e}"[:200]}
    row.update(seconds=time.process_time() - start, tf=sol.tf, source=sol.structure.source,
               edges=sol.structure.edges, modes=len(sol.modes), bound=None if sol.bound is None else sol.bound.tf)
    if sol.shippable:
        return {**row, "outcome": "shipped"}
    return {**row, "outcome": "not certified" if not sol.certificate.certified else "above bound",
            "why": sol.refusal()[:200]}


def summary(rows: list[dict], wall: float, workers: int) -> list[str]:
    n = len(rows)
    outcomes = Counter(r["outcome"] for r in rows)
    seconds = sorted(r["seconds"] for r in rows)

    def pct(q):
        return seconds[min(n - 1, int(q * n))]

    shipped = [r for r in rows if r["outcome"] == "shipped"]
    sources = Counter(r["source"] for r in shipped)
    lines = [
        f"{n} random plants (seeds {SEED0} .. {SEED0 + n - 1}), {workers} worker processes, {wall:.0f} s wall.",
        "",
        "| outcome | plants | fraction |",
        "|---|---|---|",
        *[f"| {k} | {v} | {v / n:.4%} |" for k, v in outcomes.most_common()],
        "",
        f"Shipped with the paper's structure: {sources['paper']}; with the structure of the LP bound: {sources['lp']}.",
        "",
        "| solve time | p50 | p90 | p99 | max | mean |",
        "|---|---|---|---|---|---|",
        f"| CPU seconds (one process each) | {pct(0.5):.2f} | {pct(0.9):.2f} | {pct(0.99):.2f} | {seconds[-1]:.2f} "
        f"| {statistics.mean(seconds):.2f} |",
    ]
    failed = [r for r in rows if r["outcome"] != "shipped"]
    if failed:
        lines += ["", "Not shipped:", ""]
        lines += [f"- plant {r['k']} ({r['form']}, {r['actuator']}, order {r['order']}): {r['outcome']}: {r.get('why', '')}"
                  for r in failed[:50]]
    return lines


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=32, help="multi-start seeds of the paper's structure")
    ap.add_argument("--json", help="also write every row as JSON")
    args = ap.parse_args()
    start = time.perf_counter()
    rows = []
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        for i, row in enumerate(pool.imap_unordered(solve_one, [(k, args.seeds) for k in range(args.count)], chunksize=4)):
            rows.append(row)
            if (i + 1) % 100 == 0:
                print(f"  {i + 1} / {args.count}", flush=True)
    rows.sort(key=lambda r: r["k"])
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    print("\n".join(summary(rows, time.perf_counter() - start, args.workers)))


if __name__ == "__main__":
    main()

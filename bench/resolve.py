#!/usr/bin/env python3
"""On-board re-solve benchmark (docs/resolve.md).

For each example spec with [onboard], generates the re-solver in double and
float (host_tests/resolve/make_resolve.py), builds bench/resolve_bench.c with
-O2 on the host and reports, over the test grid across the envelope:

  median time per re-solve (host wall clock; indicative only),
  mean Newton iterations per re-solve,
  instructions per re-solve from valgrind --tool=callgrind (repeatable):
  (Ir of K solves - Ir of 0 solves) / K.

    bench/resolve.py [--json OUT] [--rounds R] [--spec SPEC ...]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "generator"))
sys.path.insert(0, str(ROOT / "host_tests" / "resolve"))

import make_resolve  # noqa: E402

RUNTIME = sorted(p.name for p in (ROOT / "firmware").glob("jet_*.c"))  # the runtime library's sources
CALLGRIND_SOLVES = 50


def build(gen: Path, prefix: str, exe: Path) -> None:
    srcs = [str(ROOT / "bench" / "resolve_bench.c"), str(gen / f"{prefix}_resolve.c"),
            str(gen / f"{prefix}_resolve_casadi.c"), str(gen / f"{prefix}_table.c")]
    srcs += [str(ROOT / "firmware" / f) for f in RUNTIME]
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-std=c99", "-O2", f"-I{ROOT / 'firmware'}", f"-I{gen}", *srcs, "-o", str(exe), "-lm"], check=True)


def callgrind_ir(exe: Path, solves: int, work: Path) -> int:
    out = work / f"cg.{solves}.out"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe), "count", str(solves)],
                   check=True, capture_output=True)
    m = re.search(r"^(?:summary|totals):\s+(\d+)", out.read_text(), re.M)
    return int(m.group(1))


def measure(spec_path: Path, rounds: int, work: Path) -> list[dict]:
    out = work / spec_path.stem
    make_resolve.main(str(spec_path), str(out))
    prefix = re.search(r'^\s*prefix\s*=\s*"([a-z0-9_]+)"', spec_path.read_text(), re.M).group(1)
    rows = []
    for real in ("double", "float"):
        gen = out / real
        exe = gen / "resolve_bench"
        build(gen, prefix, exe)
        lines = subprocess.run([str(exe), "time", str(rounds)], check=True, capture_output=True, text=True).stdout.split()
        ns = [int(v) for v in lines[0::2]]
        its = [int(v) for v in lines[1::2]]
        row = {
            "spec": spec_path.name, "precision": real, "solves": len(ns),
            "median_us": statistics.median(ns) / 1000.0,
            "mean_iterations": sum(its) / len(its),
            "instructions": None,
        }
        if shutil.which("valgrind"):
            ir = callgrind_ir(exe, CALLGRIND_SOLVES, gen) - callgrind_ir(exe, 0, gen)
            row["instructions"] = ir // CALLGRIND_SOLVES
        rows.append(row)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="OUT", help="also write the figures as JSON here")
    ap.add_argument("--rounds", type=int, default=5, help="timing rounds over the grid (default 5)")
    ap.add_argument("--spec", action="append", help="spec(s) with [onboard] (default: the paper's robust cases)")
    args = ap.parse_args(argv)
    specs = [Path(s) for s in args.spec] if args.spec else [ROOT / "examples" / "paper_case1_robust.toml", ROOT / "examples" / "paper_case2_robust.toml"]
    with tempfile.TemporaryDirectory() as d:
        rows = [r for s in specs for r in measure(s, args.rounds, Path(d))]
    print(f"{'spec':28} {'precision':9} {'solves':>6} {'median us':>10} {'mean iter':>9} {'instr/solve':>12}")
    for r in rows:
        ir = f"{r['instructions']:,}" if r["instructions"] is not None else "n/a"
        print(f"{r['spec']:28} {r['precision']:9} {r['solves']:6d} {r['median_us']:10.2f} {r['mean_iterations']:9.2f} {ir:>12}")
    if args.json:
        doc = {"schema": "jetshape.bench.resolve/1", "callgrind_solves": CALLGRIND_SOLVES, "results": rows}
        Path(args.json).write_text(json.dumps(doc, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

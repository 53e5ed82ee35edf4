"""Fuzzing of the table-image validator and store, by execution count.

    bench/fuzzing.py [--runs N]      (default 10^7)

Runs `fuzz/run --runs N` (libFuzzer under ASan + UBSan, seeded with the
shared vectors, v1 and authenticated v2; fuzz/fuzz_table.c states the
properties checked on every input) and reports libFuzzer's own figures. Each
execution runs the input as is and repaired (lengths, MAC and CRC made
consistent) through the validator and a store, five checks in all. A finding
(crash, sanitizer report, failed property) ends the run with a non-zero
status and is reported as such. The corpus (build/fuzz/corpus) is kept between runs,
so a run starts from the units earlier runs found. `make test` keeps its
bounded 60 s run.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUNS = 10_000_000


def measure(runs: int = RUNS) -> dict:
    start = time.perf_counter()
    proc = subprocess.run([str(ROOT / "fuzz" / "run"), "--runs", str(runs)], capture_output=True, text=True)
    wall = time.perf_counter() - start
    text = proc.stdout + proc.stderr
    stats = dict(re.findall(r"^stat::(\w+):\s+(\d+)", text, re.M))
    done = re.search(r"^Done (\d+) runs in (\d+) second", text, re.M)
    return {
        "command": f"fuzz/run --runs {runs}",
        "exit": proc.returncode,
        "runs": int(done.group(1)) if done else None,
        "seconds": int(done.group(2)) if done else None,
        "wall_seconds": round(wall),
        "exec_per_sec": int(stats["average_exec_per_sec"]) if "average_exec_per_sec" in stats else None,
        "new_units": int(stats["new_units_added"]) if "new_units_added" in stats else None,
        "peak_rss_mb": int(stats["peak_rss_mb"]) if "peak_rss_mb" in stats else None,
        "tail": text.strip().splitlines()[-5:],
    }


def lines(r: dict) -> list[str]:
    verdict = ("no finding" if r["exit"] == 0 else
               f"**FINDING or failure: fuzz/run exited {r['exit']}** (reproducer in build/fuzz/artifacts/)")
    out = [
        f"`{r['command']}`: {verdict}.",
        "",
        "| figure | value |",
        "|---|---|",
        f"| executions | {r['runs']} |",
        f"| libFuzzer time (s) | {r['seconds']} |",
        f"| wall time with the build (s) | {r['wall_seconds']} |",
        f"| executions per second | {r['exec_per_sec']} |",
        f"| corpus units added | {r['new_units']} |",
        f"| peak RSS (MB) | {r['peak_rss_mb']} |",
    ]
    if r["exit"] != 0:
        out += ["", "```", *r["tail"], "```"]
    return out + ["", "Method: " + " ".join(__doc__.split("\n\n")[2].split())]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=RUNS)
    r = measure(ap.parse_args().runs)
    print("\n".join(lines(r)))
    return 0 if r["exit"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

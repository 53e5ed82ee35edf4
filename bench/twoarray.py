#!/usr/bin/env python3
"""The on-board envelope of a hub with two flexible solar arrays (docs/resolve.md, "Adaptive start table").

A plant unlike the examples: matrices form with coupling through the mass
matrix, modes 0.40 and 1.10 rad/s, zeta 0.005 on both, order 1 on both, an
[onboard] envelope of frequency x [0.85, 1.15] on each mode and move x
[0.5, 1.5]. Runs `jetshape generate` on it (no verification cache) and
prints what it cost and what it made: CPU and wall time, whether the
envelope verified, the start table's leaves, depth, starts and bytes, the
worst Newton iteration count. A benchmark, not a test: the figures are
printed whatever they are.

    bench/twoarray.py [--max-depth D] [--cells C] [--verify-grid G] [--keep DIR] [--json OUT]
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# K's diagonal chosen so that the modes of M^-1 K are 0.400 and 1.100 rad/s.
SPEC = """# A hub with two flexible solar arrays, coupled through the mass matrix, lightly damped.
[plant]
form = "matrices"
M = [[800.0, 40.0, 12.0], [40.0, 60.0, 0.0], [12.0, 0.0, 25.0]]
K = [[0.0, 0.0, 0.0], [0.0, 9.2804, 0.0], [0.0, 0.0, 30.0235]]
G = [[5.0], [0.0], [0.0]]
zeta = [0.005, 0.005]

[actuator]
type = "two-sided"

[maneuver]
final_position = [0.2, 0.0, 0.0]

[robustness]
order = 1

[timing]
tick_rate = 1000
min_on_time = 0.02
min_off_time = 0.02
open_delay = 0.004
close_delay = 0.006
quantization = "nearest"

[jets]
positive = ["p0"]
negative = ["n0"]
positive_bits = [0]
negative_bits = [1]

[output]
prefix = "tw2"

[onboard]
frequency_scale = [0.85, 1.15]
displacement_scale = [0.5, 1.5]
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--max-depth", type=int, help="onboard.max_depth (default: the spec's default)")
    ap.add_argument("--cells", type=int, help="onboard.cells (default: the spec's default)")
    ap.add_argument("--verify-grid", type=int, help="onboard.verify_grid (default: the dense default)")
    ap.add_argument("--keep", type=Path, help="write the spec and the generated files here")
    ap.add_argument("--json", type=Path, help="also write the figures as JSON")
    args = ap.parse_args(argv)
    extra = "".join(f"{key} = {value}\n" for key, value in
                    (("max_depth", args.max_depth), ("cells", args.cells), ("verify_grid", args.verify_grid))
                    if value is not None)
    with tempfile.TemporaryDirectory(prefix="jetshape-twoarray-") as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        spec = work / "twoarray_onboard.toml"
        spec.write_text(SPEC + extra)
        out = work / "out"
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.monotonic()
        run = subprocess.run([sys.executable, "-m", "jetshape", "generate", str(spec), "-o", str(out), "--no-cache"],
                             capture_output=True, text=True, cwd=ROOT)
        wall = time.monotonic() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        figures = {"exit_status": run.returncode, "cpu_s": round(after.ru_utime - before.ru_utime, 1),
                   "wall_s": round(wall, 1), "verified": run.returncode == 0}
        manifest = out / "manifest.json"
        if run.returncode == 0 and manifest.exists():
            v = json.loads(manifest.read_text())["onboard_verification"]
            figures.update({k: v[k] for k in ("points_checked", "start_cells_per_axis", "start_leaves", "tree_depth",
                                              "max_iterations", "mean_iterations", "switch_structures")})
            figures.update({"starts": v["flash"]["starts"], "start_table_bytes": v["flash"]["start_table_bytes"],
                            "total_bytes": v["flash"]["total_bytes"]})
        else:
            figures["message"] = run.stderr.strip().splitlines()[:12]
    for key, value in figures.items():
        if key == "message":
            print("message:", *value, sep="\n  ")
        else:
            print(f"{key}: {value}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Start-up time of `jetshape inspect`: the command loads only the table module.

    bench/startup.py [--repeat N]

Each figure is the median wall time of N runs (default 15) of a fresh Python
process checking one valid table image with its limits (the shared test
vectors), so it is the cost a ground script pays per image. The baseline, in
the same run, is the same command after importing the stage modules the
command line used to import for every command (codegen, report, solve,
uplink: CasADi, numpy, scipy, Jinja2): what `inspect` cost before each command
imported only its own stages. `python -c pass` is the floor of any Python
command on this machine.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from jetshape_testing import vectors

REPEAT = 15
BASELINE_IMPORTS = "import jetshape.emit.codegen, jetshape.report.report, jetshape.solver.solve, jetshape.image.uplink"
METHOD = (f"median wall time of {{repeat}} fresh `{Path(sys.executable).name}` processes each; "
          "`before` imports codegen, report, solve and uplink first, as every command did")


def _median_seconds(cmd: list[str], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _heavy_modules_loaded(args: list[str]) -> list[str]:
    """Which of CasADi, numpy, scipy, Jinja2, matplotlib `jetshape inspect` loads."""
    probe = ("import sys; from jetshape.cli import main; main(sys.argv[1:]); "
             "print('loaded:', *sorted({m.split('.')[0] for m in sys.modules} & "
             "{'casadi', 'numpy', 'scipy', 'jinja2', 'matplotlib'}), file=sys.stderr)")
    out = subprocess.run([sys.executable, "-c", probe, *args], capture_output=True, text=True, check=True)
    return next(line.split()[1:] for line in out.stderr.splitlines() if line.startswith("loaded:"))


def measure(repeat: int = REPEAT) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        vectors.write_vectors(tmp)
        args = ["inspect", str(Path(tmp) / "valid.bin"), "--limits", str(Path(tmp) / "limits.json"),
                "--active-version", str(vectors.FLOOR)]
        run = f"import sys; from jetshape.cli import main; sys.exit(main({args!r}))"
        return {
            "python": _median_seconds([sys.executable, "-c", "pass"], repeat),
            "after": _median_seconds([sys.executable, "-m", "jetshape", *args], repeat),
            "before": _median_seconds([sys.executable, "-c", f"{BASELINE_IMPORTS}; {run}"], repeat),
            "loaded": _heavy_modules_loaded(args),
            "repeat": repeat,
        }


def lines(r: dict) -> list[str]:
    return [
        "| command | median s | ratio before / after |",
        "|---|---|---|",
        f"| `jetshape inspect IMAGE --limits F` (after) | {r['after']:.3f} | {r['before'] / r['after']:.1f} |",
        f"| the same, stage modules imported first (before) | {r['before']:.3f} | 1.0 |",
        f"| `python -c pass` (floor) | {r['python']:.3f} | |",
        "",
        f"Heavy packages `inspect` loads: {', '.join(r['loaded']) or 'none'} (of CasADi, numpy, scipy, Jinja2, "
        "matplotlib). Method: " + METHOD.format(repeat=r["repeat"]) + ".",
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=REPEAT)
    print("\n".join(lines(measure(ap.parse_args().repeat))))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Scheduler cost: instructions per jet_scheduler_tick() call, tick by tick (see METHOD).

    .venv/bin/python bench/scheduler.py [SPEC]
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from jetshape.model import spec as spec_mod

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "examples" / "paper_case1_robust.toml"
GEN = ROOT / "build" / "bench" / "gen"
METHOD = (
    "`jetshape generate` writes the spec's table; bench/tick_driver.c plays it one call per tick "
    "(tick 0 to two ticks past the last edge) under `valgrind --tool=callgrind "
    "--toggle-collect=jet_scheduler_tick --dump-after=jet_scheduler_tick`, so only instructions inside "
    "jet_scheduler_tick (and what it calls) are counted and callgrind writes one profile part per call: "
    "part k+1 holds exactly the cost of the call at tick k. Every tick's count is measured, so the worst "
    "case is a measured maximum, not an estimate. Counts are x86-64 instructions of the host build "
    "(gcc -O2), a proxy for the flight processor's, which callgrind cannot run."
)
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wshadow", "-Werror"]


@dataclass
class TickCost:
    spec: str
    tick_rate: int
    edges: list[int]  # edge ticks
    per_tick: list[int]  # instructions of the call at tick k
    compiler: str

    @property
    def maneuver(self) -> list[int]:
        """Ticks 0 .. last edge: the calls while the maneuver runs."""
        return self.per_tick[: self.edges[-1] + 1]

    def summary(self) -> dict:
        m = self.maneuver
        at_edges = [m[t] for t in self.edges]
        between = [c for t, c in enumerate(m) if t not in set(self.edges)]
        worst = max(m)
        return {
            "ticks": len(m),
            "worst": worst,
            "worst_tick": m.index(worst),
            "mean": sum(m) / len(m),
            "edge_min": min(at_edges),
            "edge_max": max(at_edges),
            "between_min": min(between),
            "between_max": max(between),
            "after_done": self.per_tick[-1],
        }


def generate(spec_path: Path, out: Path) -> str:
    """Run the CLI exactly as a user would; returns the table prefix."""
    subprocess.run([str(ROOT / ".venv" / "bin" / "jetshape"), "generate", str(spec_path), "-o", str(out)],
                   check=True, capture_output=True, text=True)
    return spec_mod.load(spec_path).prefix


def measure(spec_path: Path = SPEC, gen: Path = GEN) -> TickCost:
    prefix = generate(spec_path, gen)
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "tick_driver"
        subprocess.run(["gcc", *CFLAGS, f"-I{ROOT / 'firmware'}", f"-I{gen}",
                        f'-DTABLE_H="{prefix}_table.h"', f"-DTABLE_EDGES={prefix}_edges",
                        str(ROOT / "bench" / "tick_driver.c"), str(gen / f"{prefix}_table.c"),
                        str(ROOT / "firmware" / "jet_scheduler.c"), "-o", str(exe)], check=True)
        run = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg",
                              "--toggle-collect=jet_scheduler_tick", "--dump-after=jet_scheduler_tick", str(exe)],
                             check=True, capture_output=True, text=True)
        edges = [int(line) for line in run.stdout.split()]
        parts = {}
        for f in Path(tmp).glob("cg.*"):  # cg.N: part N; bare "cg" is the (empty) final dump
            text = f.read_text()
            parts[int(f.suffix[1:])] = int(re.search(r"^summary:\s+(\d+)", text, re.M).group(1))
    per_tick = [parts[k] for k in range(1, len(parts) + 1)]
    if len(per_tick) != edges[-1] + 3:
        raise RuntimeError(f"expected {edges[-1] + 3} per-call dumps, callgrind wrote {len(per_tick)}")
    cc = subprocess.run(["gcc", "-dumpfullversion"], capture_output=True, text=True).stdout.strip()
    return TickCost(spec_path.name, spec_mod.load(spec_path).timing.tick_rate, edges, per_tick, f"gcc {cc} -O2")


def lines(cost: TickCost) -> list[str]:
    s = cost.summary()
    return [
        f"{cost.spec}: {len(cost.edges)} edges over {s['ticks']} ticks at {cost.tick_rate} Hz, "
        f"{cost.compiler}, x86-64 instructions per jet_scheduler_tick() call",
        "",
        "| measure | instructions |",
        "|---|---|",
        f"| worst tick (tick {s['worst_tick']}) | {s['worst']} |",
        f"| mean over the maneuver | {s['mean']:.2f} |",
        f"| tick with an edge (min-max) | {s['edge_min']}-{s['edge_max']} |",
        f"| tick between edges (min-max) | {s['between_min']}-{s['between_max']} |",
        f"| tick after DONE | {s['after_done']} |",
    ]


def main() -> int:
    if shutil.which("valgrind") is None:
        print("not available: valgrind not installed")
        return 0
    print("\n".join(lines(measure(Path(sys.argv[1]) if len(sys.argv) > 1 else SPEC))))
    return 0


if __name__ == "__main__":
    sys.exit(main())

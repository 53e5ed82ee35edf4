"""Every jetshape benchmark in one run; prints the tables and writes bench/RESULTS.md.

    bench/run [--repeat N] [--slsqp-repeat N] [--fuzz-runs N] [--only 1,1b,...] [--out PATH]

Sections: offline solve time against SLSQP, IPOPT and the LP bound (offline.py),
solve() with the bound on and off against the paper-structure pipeline
(solve_time.py), on-board
re-solve (bench/resolve.py, when it exists, beside the table-lookup baseline
of lookup.py), scheduler instructions per tick
(scheduler.py), code size on Cortex-M4F (bench/size), start-up of
`jetshape inspect` (startup.py), and a fuzzing run of the table validator by
execution count (fuzzing.py: 10^7 by default, about 20 minutes), and the
scale of Monte Carlo campaigns, solves and sweeps (scale.py). Each section
of the file opens with the run that wrote it (command, date, seconds, load);
every figure in a section comes from that run. `--only` runs the sections
named by their numbers and replaces just those in the file.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from jetshape.util import blas

blas.single_threaded()  # before numpy loads BLAS (jetshape/util/blas.py)

import casadi
import numpy
import scipy
from jetshape.solver import attempts

import fuzzing
import lookup
import offline
import scale
import scheduler
import solve_time
import startup

BENCH = Path(__file__).resolve().parent
RESOLVE = BENCH / "resolve.py"
SIZE = BENCH / "size"


def _first_line(cmd: list[str]) -> str:
    if shutil.which(cmd[0]) is None:
        return "not installed"
    out = subprocess.run(cmd, capture_output=True, text=True)
    return (out.stdout or out.stderr).splitlines()[0].strip()


def machine() -> list[str]:
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor() or "unknown")
    mem_kb = next(int(line.split()[1]) for line in Path("/proc/meminfo").read_text().splitlines()
                  if line.startswith("MemTotal"))
    os_name = next((line.split("=", 1)[1].strip().strip('"') for line in Path("/etc/os-release").read_text().splitlines()
                    if line.startswith("PRETTY_NAME")), platform.system())
    return [
        "| | |",
        "|---|---|",
        f"| date | {datetime.datetime.now().astimezone().isoformat(timespec='seconds')} |",
        f"| CPU | {cpu} |",
        f"| cores | {os.cpu_count()} |",
        f"| memory | {mem_kb / 2**20:.1f} GiB |",
        f"| OS | {os_name}, Linux {platform.release()} |",
        f"| Python | {platform.python_version()} |",
        f"| numpy / scipy / casadi | {numpy.__version__} / {scipy.__version__} / {casadi.__version__} |",
        f"| gcc | {_first_line(['gcc', '--version'])} |",
        f"| arm-none-eabi-gcc | {_first_line(['arm-none-eabi-gcc', '--version'])} |",
        f"| valgrind | {_first_line(['valgrind', '--version'])} |",
    ]


def _missed_checks(row) -> str:
    """jetshape's own shipping checks (attempts.check_root) on the root another method found."""
    best = row["best"]
    checks = attempts.check_root(best.problem, best.x)
    rest = max([abs(checks.position_error), abs(checks.final_velocity), checks.sensitivity_rest, *checks.vibration])
    verdict = attempts.ship_failure(checks) or "passes"
    return (f"{row['name']}: t_f {best.tf:.6f} s, constraint residual {checks.constraint_residual:.1e}, "
            f"exact-simulation worst rest/target error {rest:.1e} ({verdict})")


def offline_section(repeat: int, slsqp_repeat: int) -> list[str]:
    rows = offline.benchmark(repeat, slsqp_repeat)
    missed = [r["name"] for r in rows if not offline.is_least(r["out"]["jetshape"], r["least"])]
    notes = [
        "",
        f"Seconds are medians of {repeat} runs for jetshape and IPOPT and {slsqp_repeat} for SLSQP, each from a fresh "
        "Problem (CasADi graph building included). jetshape = `make_problem` + `find_roots` (the multi-start, "
        "without the independent checks and certificate of `solve()`). SLSQP starts from jetshape's own seeds "
        "(`_case1_seeds`/`_case2_seeds`, same seed) and keeps its best valid point; its cases ran two at a time, "
        "one per core, after jetshape and IPOPT had finished. IPOPT is one solve from switch times evenly spaced "
        "over the rigid bang-bang time. LP bound = `lpbound.least_time` on the solver's default grid and bracket "
        "(an upper bound on the least time, not a root; gap = bound - least t_f). "
        "ratio = baseline seconds / jetshape seconds. least? = found the least t_f "
        f"any method found (within {offline.LEAST_RTOL:g} relative); a valid root has residual <= "
        f"{offline.ROOT_TOL:g} and strictly ordered positive switch times. Switches: of the least-t_f schedule.",
    ]
    if missed:
        notes += ["", f"**jetshape did not find the least t_f for: {', '.join(missed)}.** "
                  "The least roots found by the other methods, through jetshape's own shipping checks:", ""]
        notes += [f"- {_missed_checks(r)}" for r in rows if r["name"] in missed and r["best"] is not None]
    return offline.table(rows) + notes


def _json_rows(data) -> list[str]:
    """bench/resolve.py's JSON (its format is its own): top-level scalars as lines, lists of records as tables."""
    out = []
    for key, value in data.items():
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            cols = list(dict.fromkeys(k for v in value for k in v))
            out += ["", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
            out += ["| " + " | ".join(_cell(v.get(c)) for c in cols) + " |" for v in value]
        else:
            out.append(f"- {key}: {_cell(value)}")
    return out


def _cell(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def resolve_section() -> list[str]:
    if not RESOLVE.exists():
        return ["not available: bench/resolve.py does not exist yet (no on-board re-solver to measure); "
                "the table-lookup baseline needs its envelope, so it is not available either"]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "resolve.json"
        run = subprocess.run([sys.executable, str(RESOLVE), "--json", str(out)], capture_output=True, text=True)
        if run.returncode != 0 or not out.exists():
            return [f"not available: bench/resolve.py --json failed (exit {run.returncode}): "
                    + (run.stderr.strip().splitlines() or ["no output"])[-1]]
        lines = ["From `bench/resolve.py --json` (the generated Newton re-solver, host build; its docstring "
                 "gives the method):", *_json_rows(json.loads(out.read_text()))]
    try:
        return lines + ["", *lookup.lines(lookup.measure())]
    except (ValueError, RuntimeError, subprocess.CalledProcessError) as e:
        return lines + ["", f"table-lookup baseline not available: {e}"]


def scheduler_section() -> list[str]:
    if shutil.which("valgrind") is None or shutil.which("gcc") is None:
        return ["not available: valgrind or gcc not installed"]
    cost = scheduler.measure()
    return scheduler.lines(cost) + ["", "Method: " + scheduler.METHOD]


def size_section() -> list[str]:
    if not os.access(SIZE, os.X_OK):
        return ["not available: bench/size does not exist"]
    run = subprocess.run([str(SIZE)], capture_output=True, text=True)
    text = run.stdout.strip()
    if run.returncode != 0 or text.startswith("SKIPPED"):
        return [f"not available: {text or run.stderr.strip()}"]
    # bench/size says on stderr which modules it had to leave out: keep that beside the figures.
    left_out = [line for line in run.stderr.splitlines() if line.startswith("bench/size:")]
    return ["From `bench/size`:", "", "```", text, *left_out, "```"]


def fuzz_section(runs: int) -> list[str]:
    if shutil.which("clang") is None:
        return ["not available: clang not installed"]
    return fuzzing.lines(fuzzing.measure(runs))


def _key(title: str) -> str:
    return title.split(".", 1)[0] if title[0].isdigit() else title


def _sections_of(text: str) -> dict[str, list[str]]:
    """The '## ' sections of a RESULTS.md, by key, each with its lines (title excluded)."""
    out, key = {}, None
    for line in text.splitlines():
        if line.startswith("## "):
            key = _key(line[3:])
            out[key] = []
        elif key is not None:
            out[key].append(line)
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5, help="runs of jetshape and of IPOPT per case (median)")
    ap.add_argument("--slsqp-repeat", type=int, default=1, help="runs of SLSQP per case (median; the slow one)")
    ap.add_argument("--fuzz-runs", type=int, default=fuzzing.RUNS, help="executions of the table-validator fuzzer")
    ap.add_argument("--only", help="comma-separated section numbers (e.g. 1,1b,3); the others are kept from --out")
    ap.add_argument("--sweep-points", type=int, default=1000, help="points of the sweep on the local cluster")
    ap.add_argument("--out", type=Path, default=BENCH / "RESULTS.md")
    args = ap.parse_args()
    sections = [
        ("Machine", machine),
        ("1. Offline solve time", lambda: offline_section(args.repeat, args.slsqp_repeat)),
        ("1b. solve() with the LP bound on and off", lambda: solve_time.lines(solve_time.measure(args.repeat), args.repeat)),
        ("2. On-board re-solve", resolve_section),
        ("3. Scheduler: instructions per tick", scheduler_section),
        ("4. Code size on Cortex-M4F", size_section),
        ("5. Command start-up", lambda: startup.lines(startup.measure())),
        ("6. Table validator fuzzing", lambda: fuzz_section(args.fuzz_runs)),
        ("7. Scale: Monte Carlo, solve, sweep", lambda: scale.lines(scale.measure_response(args.repeat),
                                                                   scale.measure_solve(args.repeat),
                                                                   scale.measure_sweep(args.sweep_points), args.repeat)),
    ]
    keys = [_key(t) for t, _ in sections]
    wanted = set(keys) if args.only is None else {k.strip() for k in args.only.split(",")} | {"Machine"}
    unknown = wanted - set(keys)
    if unknown:
        ap.error(f"--only: no section {', '.join(sorted(unknown))}; sections are {', '.join(keys[1:])}")
    kept = _sections_of(args.out.read_text()) if args.only is not None and args.out.exists() else {}
    command = f"`bench/run {' '.join(sys.argv[1:])}`".replace(" `", "`")
    body = []
    for title, make in sections:
        key = _key(title)
        if key not in wanted:
            body += [f"## {title}", *kept.get(key, ["", "not run yet", ""])]
            continue
        print(f"== {title}", flush=True)
        start = time.perf_counter()
        lines = make()
        print("\n".join(lines) + "\n", flush=True)
        when = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
        load = os.getloadavg()[0]  # other work on the machine inflates every time in the section
        stamp = [] if key == "Machine" else [
            f"_Written by {command} on {when} in {time.perf_counter() - start:.0f} s; load average {load:.1f} "
            f"on {os.cpu_count()} cores at its end._", ""]
        body += [f"## {title}", "", *stamp, *lines, ""]
    # sections written by other scripts (e.g. the random-plant sweep) stay as they are
    for key, lines in kept.items():
        if key not in keys:
            body += [f"## {key}", *lines]
    header = ["# jetshape benchmark results", "",
              "Written by `bench/run`; each section names the run that wrote it, and every figure in a section "
              "comes from that run.", ""]
    args.out.write_text("\n".join(header + body).rstrip("\n") + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

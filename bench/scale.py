"""Scale: the batched Monte Carlo evaluation, solve times, and a sweep on the local cluster.

1. Samples per second of montecarlo.evaluate_blocks (one process, one core:
   numpy's elementwise operations are single-threaded) for the robust case-1
   spec's quantized schedule under the default dispersions, and with the
   modes undamped, against the same residual-vibration metric from the
   edge-by-edge exact response (response.residual_amplitude, one sample per
   call) and from an ODE integrator (scipy solve_ivp, DOP853, rtol 1e-10),
   each sample's frequency scaled.
2. solve(spec, bound=False) with its certificate, in process, for the robust
   paper cases: median seconds and the least t_f.
3. A sweep of the robust case-1 spec (maneuver.final_position scaled from 0.5
   to 2, bound off) on a LocalCluster of one worker per core against the
   same points solved one after the other in this process; the results must
   be equal.

Run: .venv/bin/python bench/scale.py [--repeat N] [--points N]   (also part of bench/run)
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
import tomllib
from pathlib import Path

from jetshape.util import blas

blas.single_threaded()  # before numpy loads BLAS (jetshape/util/blas.py)

import numpy as np
from scipy.integrate import solve_ivp

from jetshape.campaigns import montecarlo, sweep
from jetshape.model import response
from jetshape.campaigns.cluster import IN_PROCESS, Engine
from jetshape.schedule.quantize import quantize
from jetshape.solver.solve import solve
from jetshape.model.spec import load, parse

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CASE1 = EXAMPLES / "paper_case1_robust.toml"


def _median(run, repeat: int, clock=time.perf_counter) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        start = clock()
        out = run()
        times.append(clock() - start)
    return statistics.median(times), out


def _rates(run, samples: int, repeat: int, what: str, **extra) -> dict:
    """Wall and CPU seconds (medians) of run(); CPU time is what "per core" means on a shared machine."""
    wall, out = _median(run, repeat)
    cpu, _ = _median(run, repeat, time.process_time)
    return {"what": what, "samples": samples, "seconds": wall, "cpu": cpu, "out": out, **extra}


def _campaign(damping):
    with open(CASE1, "rb") as f:
        doc = tomllib.load(f)
    spec = parse({**doc, "dispersion": {"damping": damping}})
    solution = solve(spec, bound=False)
    schedule = quantize(spec, solution)
    return spec, schedule, montecarlo.campaign(spec, schedule, solution.tf)


def _ode_amplitude(plant, times, levels, scale: float) -> float:
    w = plant.omega[0] * scale
    x = np.zeros(4)
    for e in range(len(times) - 1):
        u = levels[e, 0]

        def rhs(_, s, u=u):
            return [s[1], plant.rigid_gain[0] * u, s[3], plant.flex_gain[0, 0] * u - w * w * s[2]]

        x = solve_ivp(rhs, (times[e], times[e + 1]), x, method="DOP853", rtol=1e-10, atol=1e-13).y[:, -1]
    return float(np.hypot(x[2], x[3] / w))


def measure_response(repeat: int) -> list[dict]:
    rows = []
    blocks = 32
    samples = blocks * montecarlo.BLOCK
    for label, damping in (("default dispersions (damped)", [0.0, 0.005]), ("modes undamped", [0.0, 0.0])):
        spec, schedule, c = _campaign(damping)
        rows.append(_rates(lambda: montecarlo.evaluate_blocks(c, 0, blocks, samples), samples, repeat,
                           f"batched closed form, {label}"))
    plant, times, levels = spec.plant, schedule.input_times, schedule.input_levels
    scales = np.random.default_rng(0).uniform(0.95, 1.05, 2000)
    rows.append(_rates(lambda: [response.residual_amplitude(plant.with_frequency_scale(s), times, levels)
                                for s in scales], len(scales), repeat,
                       "edge-by-edge exact response (response.py), one sample per call"))
    few = scales[:10]
    row = _rates(lambda: [_ode_amplitude(plant, times, levels, s) for s in few], len(few), 1,
                 "ODE integrator (solve_ivp DOP853, rtol 1e-10)")
    exact = [response.residual_amplitude(plant.with_frequency_scale(s), times, levels)[0] for s in few]
    row["agree"] = float(np.max(np.abs(np.array(row["out"]) - exact)))
    return rows + [row]


def measure_solve(repeat: int) -> list[dict]:
    """solve(spec, bound=False) against the same with every seed refined (the search before it ended early)."""
    rows = []
    for name, target in (("paper_case1_robust", 0.05), ("paper_case2_robust", 0.5)):
        spec = load(EXAMPLES / f"{name}.toml")
        every, full = _median(lambda: solve(dataclasses.replace(spec, all_seeds=True), bound=False), repeat)
        seconds, sol = _median(lambda: solve(spec, bound=False), repeat)
        rows.append({"name": name, "seconds": seconds, "tf": sol.tf, "certified": sol.shippable, "target": target,
                     "seeds": sol.seeds, "every": every, "all_seeds": full.seeds, "same": full.tf == sol.tf,
                     "gap": abs(full.tf - sol.tf)})
    return rows


def measure_sweep(points: int) -> dict:
    spec_path = str(CASE1)
    with open(CASE1, "rb") as f:
        doc = tomllib.load(f)
    axes = [sweep.parse_vary(f"maneuver.final_position=0.5:2:{points}")]
    tasks = [(sweep.point_document(doc, axes, v), spec_path, False, False) for v in sweep.grid(axes)]
    start = time.perf_counter()
    with Engine() as engine:
        started = time.perf_counter() - start
        workers = len(engine.client.scheduler_info()["workers"])
        on_cluster = sweep.run(engine, tasks)
    cluster = time.perf_counter() - start
    with Engine(IN_PROCESS) as engine:
        one, in_process = _median(lambda: sweep.run(engine, tasks), 1)
    return {"points": points, "workers": workers, "startup": started, "cluster": cluster, "one": one,
            "equal": on_cluster == in_process, "solved": sum(r["status"] == "certified" for r in in_process)}


def lines(response_rows, solve_rows, sweep_row, repeat: int) -> list[str]:
    base = response_rows[0]["samples"] / response_rows[0]["cpu"]
    out = [f"One process, one thread (median of {repeat}); samples of the residual-vibration metric (with the "
           "position and velocity figures) of `paper_case1_robust.toml`'s quantized schedule (12 valve transitions, "
           "one flexible mode) per second of wall time and per CPU second; ratio = batched closed form (first row) / "
           "that row, per CPU second.", "",
           "| method | samples | wall s | samples/s | CPU s | samples/CPU s | ratio |", "|---|---|---|---|---|---|---|"]
    for r in response_rows:
        rate = r["samples"] / r["cpu"]
        extra = f" (max deviation from the exact response {r['agree']:.1e})" if "agree" in r else ""
        out.append(f"| {r['what']}{extra} | {r['samples']} | {r['seconds']:.3f} | {r['samples'] / r['seconds']:.3g} "
                   f"| {r['cpu']:.3f} | {rate:.3g} | {base / rate:.3g} |")
    out += ["", f"`solve(spec, bound=False)` (global solve and certificate, no LP bound), in process, median of {repeat}; "
            "baseline = the same with `solver.all_seeds = true` (every seed refined, as the search ran before it ended "
            "at the first certified least root); ratio = baseline / default:",
            "", "| spec | default s | seeds run | target s | met | baseline s | seeds run | ratio | least t_f (s) "
            "| baseline t_f - default t_f (s) | certified |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in solve_rows:
        out.append(f"| {r['name']} | {r['seconds']:.4f} | {r['seeds']} | {r['target']} "
                   f"| {'yes' if r['seconds'] <= r['target'] else 'no'} | {r['every']:.3f} | {r['all_seeds']} "
                   f"| {r['every'] / r['seconds']:.1f} | {r['tf']:.6f} | {r['gap']:.1e} | {r['certified']} |")
    s = sweep_row
    out += ["", f"Sweep of `paper_case1_robust.toml`, `maneuver.final_position=0.5:2:{s['points']}`, bound off "
            f"({s['solved']} of {s['points']} points certified; cluster results equal the in-process ones: {s['equal']}):",
            "", "| where | s | points/s | ratio |", "|---|---|---|---|",
            f"| one process | {s['one']:.1f} | {s['points'] / s['one']:.2f} | 1 |",
            f"| LocalCluster, {s['workers']} workers (start-up {s['startup']:.1f} s included) | {s['cluster']:.1f} "
            f"| {s['points'] / s['cluster']:.2f} | {s['one'] / s['cluster']:.2f} |",
            "", f"Machine: {os.cpu_count()} cores, shared with other work while this ran (load average at the end: "
            f"{', '.join(f'{v:.1f}' for v in os.getloadavg())})."]
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--points", type=int, default=1000)
    args = ap.parse_args()
    print("\n".join(lines(measure_response(args.repeat), measure_solve(args.repeat), measure_sweep(args.points),
                          args.repeat)))


if __name__ == "__main__":
    main()

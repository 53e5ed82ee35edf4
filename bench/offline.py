"""Offline solve time: jetshape's global search against two baselines, same run.

Methods, each timed from a fresh Problem (so CasADi graph building counts for
all of them alike) to its best valid root:

  jetshape  make_problem + find_roots: the multi-start of solve.py (checks and
            certificate are left out; bench/solve_time.py times solve() whole)
  SLSQP     scipy.optimize.minimize(method="SLSQP"): minimise t_f subject to
            the same constraints and ordering, from the very starting points
            jetshape's multi-start uses (drawn with roots.case1_seeds /
            _case2_seeds from the spec's seed); exact Jacobians from CasADi,
            scipy's default iteration limit (100), ftol 1e-12
  IPOPT     one CasADi nlpsol solve from a naive start: switch times evenly
            spaced over the rigid bang-bang time
  LP bound  lpbound.least_time: the least time of inputs piecewise constant on
            the solver's default grid (solve.lp_pieces), HiGHS LPs in a
            bracketing search: no root, an upper bound on the least time (its
            value is shown, and its gap to the least t_f)

A point counts only if it is a valid root: constraint residual <= ROOT_TOL
and strictly ordered positive switch times (roots.GAP_RTOL). "least" means
within LEAST_RTOL of the least t_f any method found for that case.

    .venv/bin/python bench/offline.py [--repeat N] [--only NAME]
"""
from __future__ import annotations

import argparse
import multiprocessing
import statistics
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.optimize

from jetshape.solver import lpbound, roots, solve
from jetshape.model import spec as spec_mod
from jetshape.model.problem import Case1

from solve_time import EXAMPLES

PAPER = ["paper_case1", "paper_case1_robust", "paper_case2", "paper_case2_robust"]
CHAIN_MODES = range(1, 6)
CHAIN_ORDERS = range(0, 3)
# Residual (dimensionless, see problem.py) below which a baseline's point is a
# root. Looser than roots.ROOT_TOL: SLSQP and IPOPT stop near 1e-10, and a
# 1e-8 residual moves t_f far less than LEAST_RTOL.
ROOT_TOL = 1e-8
LEAST_RTOL = 1e-6


def chain_spec(n_modes: int, order: int):
    """n+1 equal unit masses and springs, one two-sided jet on body 1, unit move."""
    bodies = n_modes + 1
    doc = {
        "plant": {"form": "chain", "masses": [1.0] * bodies, "springs": [1.0] * n_modes},
        "actuator": {"type": "two-sided", "body": 1},
        "maneuver": {"final_position": [1.0] * bodies},
        "robustness": {"order": order},
    }
    return spec_mod.parse(doc, f"chain{n_modes}_r{order}")


def cases():
    """(name, spec) of every benchmarked case, paper first."""
    out = [(name, spec_mod.load(EXAMPLES / f"{name}.toml")) for name in PAPER]
    out += [(f"chain{n}_r{o}", chain_spec(n, o)) for n in CHAIN_MODES for o in CHAIN_ORDERS]
    return out


def new_problem(spec):
    return roots.make_problem(spec.plant, spec.actuator, spec.orders, spec.pulses_per_jet)


# ------------------------------------------------------------- validity, shared by all methods


def valid_tf(problem, x) -> float | None:
    """t_f of x if it is a valid root (see module docstring), else None."""
    x = np.asarray(x, dtype=float).ravel()
    if not np.all(np.isfinite(x)):
        return None
    p = problem.params()
    if isinstance(problem, Case1):
        if np.max(np.abs(np.array(problem.functions[0](x, p)))) > ROOT_TOL:
            return None
        return 2.0 * float(x[-1]) if roots.case1_valid(x) else None
    constraints, ordering = problem.functions[:2]
    if np.max(np.abs(np.array(constraints(x, p)))) > ROOT_TOL:
        return None
    h = np.array(ordering(x, p)).ravel()
    tf = float(x[-1])
    if np.min(h) < -ROOT_TOL * tf or np.min(h[problem.inner_slice()]) <= roots.GAP_RTOL * tf:
        return None
    return tf


def switches(problem, x) -> int:
    """Switches strictly inside (0, t_f) of the schedule x describes."""
    return len(problem.edges(x)[0]) - 2


# ------------------------------------------------------------- the three methods


def run_jetshape(spec):
    problem = new_problem(spec)
    found = roots.find_roots(problem, spec.seeds, spec.seed)
    return problem, [x for x in found.x if valid_tf(problem, x) is not None]


def multistart_seeds(problem, spec) -> np.ndarray:
    """jetshape's own starting points: same generator functions, same seed."""
    rng = np.random.default_rng(spec.seed)
    bracket = roots.time_bracket(problem.plant, problem.orders, problem.modes)
    if isinstance(problem, Case1):
        return roots.case1_seeds(problem.n_unknowns, spec.seeds, bracket, rng)
    return roots.case2_seeds(problem, spec.seeds, bracket, rng)


def _slsqp_setup(problem):
    """(objective, gradient, constraints, bounds) of min t_f for scipy."""
    n = problem.n_unknowns
    p = problem.params()
    grad = np.zeros(n)
    if isinstance(problem, Case1):
        grad[-1] = 2.0  # t_f = 2 tau_N
        residual, jacobian = problem.functions
        # Ordering tau_1 >= 0, tau_{k+1} - tau_k >= 0 as a constant matrix.
        d = np.eye(n) - np.eye(n, k=-1)
        cons = [
            {"type": "eq", "fun": lambda x: np.array(residual(x, p)).ravel(), "jac": lambda x: np.array(jacobian(x, p))},
            {"type": "ineq", "fun": lambda x: d @ x, "jac": lambda x: d},
        ]
        return (lambda x: 2.0 * x[-1]), (lambda x: grad), cons, None
    grad[-1] = 1.0
    g, h, jg, jh = problem.functions
    cons = [
        {"type": "eq", "fun": lambda x: np.array(g(x, p)).ravel(), "jac": lambda x: np.array(jg(x, p))},
        {"type": "ineq", "fun": lambda x: np.array(h(x, p)).ravel(), "jac": lambda x: np.array(jh(x, p))},
    ]
    bounds = [(0.0, None)] * n
    bounds[problem.lead_start_index()] = (0.0, 0.0)  # the same time-shift pin as jetshape's IPOPT
    return (lambda x: x[-1]), (lambda x: grad), cons, bounds


def run_slsqp(spec):
    problem = new_problem(spec)
    fun, jac, cons, bounds = _slsqp_setup(problem)
    found = []
    for x0 in multistart_seeds(problem, spec).T:
        res = scipy.optimize.minimize(fun, x0, jac=jac, constraints=cons, bounds=bounds,
                                      method="SLSQP", options={"ftol": 1e-12})
        if valid_tf(problem, res.x) is not None:
            found.append(res.x)
    return problem, found


def _ipopt(problem):
    """nlpsol for min t_f; case 2 is exactly jetshape's own NLP."""
    if not isinstance(problem, Case1):
        return roots.case2_nlp(problem)
    n = problem.n_unknowns
    tau = ca.SX.sym("tau", n)
    p = ca.SX.sym("p", problem.n_params)
    g_eq = problem.residual_expr(tau, p)
    g_in = ca.vertcat(tau[0], tau[1:] - tau[:-1])
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-13, "ipopt.max_iter": 300}
    solver = ca.nlpsol("case1", "ipopt", {"x": tau, "p": p, "f": 2 * tau[-1], "g": ca.vertcat(g_eq, g_in)}, opts)
    n_eq = g_eq.numel()
    bounds = {"lbg": np.zeros(n_eq + n), "ubg": np.concatenate([np.zeros(n_eq), np.full(n, np.inf)])}
    return solver, bounds


def naive_start(problem) -> np.ndarray:
    """Switch times evenly spaced over the rigid bang-bang time t_r."""
    t_r = roots.time_bracket(problem.plant, problem.orders, problem.modes)[0]
    if isinstance(problem, Case1):
        n = problem.n_unknowns
        return np.arange(1, n + 1) * t_r / (2 * n)  # tau_k = k t_r / 2N, so t_f = t_r
    # 4P pulse edges evenly over [0, t_r]; pulses alternate jets, the lead jet first.
    cuts = np.linspace(0.0, t_r, 4 * problem.pulses)
    x = np.zeros(problem.n_unknowns)
    lead = problem.lead_jet()
    for j in range(2 * problem.pulses):
        jet = lead if j % 2 == 0 else 1 - lead
        k = 2 * problem.pulses * jet + 2 * (j // 2)
        x[k], x[k + 1] = cuts[2 * j], cuts[2 * j + 1] - cuts[2 * j]
    x[-1] = t_r
    return x


def run_ipopt(spec):
    problem = new_problem(spec)
    solver, bounds = _ipopt(problem)
    x = np.array(solver(x0=naive_start(problem), p=problem.params(), **bounds)["x"]).ravel()
    return problem, [x] if valid_tf(problem, x) is not None else []


def run_lp(spec):
    """(problem, bound): the LP bound with the solver's own grid and bracket."""
    problem = new_problem(spec)
    bracket = roots.time_bracket(problem.plant, problem.orders, problem.modes)
    return problem, lpbound.least_time(problem.plant, problem.modes, problem.orders, roots.bounds_of(spec.actuator),
                                       bracket, solve.lp_pieces(spec, problem.modes, bracket))


def measure_lp(spec, repeat: int) -> tuple[float, object]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        _, bound = run_lp(spec)
        times.append(time.perf_counter() - start)
    return statistics.median(times), bound


METHODS = {"jetshape": run_jetshape, "slsqp": run_slsqp, "ipopt": run_ipopt}


# ------------------------------------------------------------- measuring


@dataclass
class Outcome:
    seconds: float  # median
    tf: float | None  # least valid t_f found (None: no valid root)
    x: np.ndarray | None
    problem: object


def measure(method, spec, repeat: int) -> Outcome:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        problem, found = method(spec)
        times.append(time.perf_counter() - start)
    tfs = [valid_tf(problem, x) for x in found]
    best = int(np.argmin(tfs)) if found else None
    return Outcome(statistics.median(times), tfs[best] if found else None, found[best] if found else None, problem)


def _slsqp_worker(args):
    name, repeat = args
    spec = dict(cases())[name]
    o = measure(run_slsqp, spec, repeat)
    return name, Outcome(o.seconds, o.tf, o.x, None)  # the Problem holds CasADi objects: not sent back


def benchmark(repeat: int, slsqp_repeat: int, only=None, workers: int = 2) -> list[dict]:
    """One row per case: each method's Outcome, the least t_f and the switch count.

    jetshape and IPOPT run one case at a time in this process. SLSQP is by far
    the slowest (every start runs to its iteration limit unless it converges),
    so its cases run `workers` at a time in separate processes, one case per
    core; each times its own case, single-threaded as when run alone.
    """
    selected = [(name, spec) for name, spec in cases() if not only or name in only]
    rows = []
    for name, spec in selected:
        out = {"jetshape": measure(run_jetshape, spec, repeat), "ipopt": measure(run_ipopt, spec, repeat)}
        rows.append({"name": name, "spec": spec, "out": out, "lp": measure_lp(spec, repeat)})
        print(f"  jetshape, IPOPT, LP bound: {name}", flush=True)
    # Only now: nothing else may share the cores while jetshape is timed.
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        for row, (name, o) in zip(rows, pool.imap(_slsqp_worker, [(name, slsqp_repeat) for name, _ in selected])):
            o.problem = row["out"]["jetshape"].problem
            row["out"]["slsqp"] = o
            print(f"  SLSQP: {name}", flush=True)
    for row in rows:
        found = [o for o in row["out"].values() if o.tf is not None]
        best = min(found, key=lambda o: o.tf) if found else None
        problem = row["out"]["jetshape"].problem
        row["least"] = best.tf if best else None
        row["best"] = best
        row["switches"] = switches(problem, best.x) if best else 2 * problem.n_unknowns - 1
    return rows


def is_least(o: Outcome, least) -> bool:
    return o.tf is not None and least is not None and o.tf <= least * (1 + LEAST_RTOL)


def table(rows) -> list[str]:
    """Markdown table lines."""
    head = ("| case | switches | seeds | least t_f (s) | jetshape s | least? | SLSQP s | ratio | least? "
            "| IPOPT s | ratio | least? | LP bound s | ratio | LP bound (s) | pieces | gap (s) |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        out = r["out"]
        js = out["jetshape"]
        lp_s, bound = r["lp"]

        def cell(o: Outcome) -> str:
            return "yes" if is_least(o, r["least"]) else ("no valid root" if o.tf is None else f"no ({o.tf:.6f})")

        least = f"{r['least']:.6f}" if r["least"] is not None else "none found"
        gap = f"{bound.tf - r['least']:.1e}" if r["least"] is not None else "—"
        lines.append(
            f"| {r['name']} | {r['switches']} | {r['spec'].seeds} | {least} | {js.seconds:.3f} | {cell(js)} "
            f"| {out['slsqp'].seconds:.3f} | {out['slsqp'].seconds / js.seconds:.1f} | {cell(out['slsqp'])} "
            f"| {out['ipopt'].seconds:.3f} | {out['ipopt'].seconds / js.seconds:.2f} | {cell(out['ipopt'])} "
            f"| {lp_s:.3f} | {lp_s / js.seconds:.2f} | {bound.tf:.6f} | {bound.pieces} "
            f"| {gap} |"
        )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5, help="runs of jetshape and of IPOPT per case (median)")
    ap.add_argument("--slsqp-repeat", type=int, default=1, help="runs of SLSQP per case (median)")
    ap.add_argument("--only", nargs="*")
    args = ap.parse_args()
    print("\n".join(table(benchmark(args.repeat, args.slsqp_repeat, args.only))))


if __name__ == "__main__":
    main()

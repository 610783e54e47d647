"""Speed of the exact scheduling solvers, with OR-Tools CP-SAT as the reference.

Run on one core (the process pins itself to one CPU where the OS allows it):

    .venv/bin/python benchmarks/bench_scheduling.py [--instances 5] [--seed 0] [--rows ...]

(``--smoke``: one instance per row, 1 s limits for CP-SAT and the reference: does it still
run? The rows ``classical12`` and ``classical20`` need OR-Tools, ``pip install ".[bench]"``.)

Targets (issue): classical R||ΣwC with 3 machines and 12 jobs proven optimal in <= 1 s,
4 machines and 20 jobs in <= 10 s; R_ID with a count-based interaction, 3 machines and
8 jobs, in <= 10 s; the UPMSP-TWCT benchmark size, 4 machines and 40 jobs (p_ij on 1..30,
w_j on 1..100, ``instances.random_twct_problem``), in <= 10 s (row ``twct40``: branch and
price beside the MILP with a time limit, measured in the same run). Instances: p_ij uniform on 1..100, w_j on 1..10 (integers, so CP-SAT
solves the very same instances); count-based times t[k, n] = t1_k * growth^(n-1) with
growth factors drawn in [1.0, 1.6] ("mild") or [1.0, 3.0] ("strong" interference). Every
row checks that all solvers report the same optimum.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from tavc_sched.model import Problem
from tavc_sched.scheduling.instances import random_count_problem, random_twct_problem
from tavc_sched.scheduling.reductions import unrelated_problem
from tavc_sched.scheduling.semantics import evaluate
from tavc_sched.scheduling.solvers import solve


def pin_one_core() -> str:
    """Restrict this process to one CPU; return a note on what was done."""
    try:
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        return f"pinned to CPU {cpu}"
    except (AttributeError, OSError):
        return "not pinned (no sched_setaffinity)"


def cpsat_rsum(p: np.ndarray, w: np.ndarray, time_limit: float = 20.0) -> tuple[float, float, str]:
    """R||ΣwC with optional intervals in CP-SAT, one worker; returns (objective, seconds, status).

    The plain textbook model (an optional fixed-size interval per job and machine, one
    no-overlap per machine, minimise Σ w end); it does not know Smith's rule.
    """
    from ortools.sat.python import cp_model

    n, m = p.shape
    pi = p.astype(int)
    horizon = int(pi.max(axis=1).sum())
    model = cp_model.CpModel()
    ends = []
    per_machine: list[list] = [[] for _ in range(m)]
    for i in range(n):
        start = model.new_int_var(0, horizon, f"s{i}")
        end = model.new_int_var(0, horizon, f"e{i}")
        present = []
        for j in range(m):
            x = model.new_bool_var(f"x{i}_{j}")
            iv = model.new_optional_fixed_size_interval_var(start, int(pi[i, j]), x, f"iv{i}_{j}")
            model.add(end == start + int(pi[i, j])).only_enforce_if(x)
            per_machine[j].append(iv)
            present.append(x)
        model.add_exactly_one(present)
        ends.append(end)
    for ivs in per_machine:
        model.add_no_overlap(ivs)
    model.minimize(sum(int(w[i]) * ends[i] for i in range(n)))
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    # Level 2 adds the linear relaxation of the objective's sum; with one worker it finds
    # far better solutions on these instances than the default (measured: 5094 vs 15904).
    solver.parameters.linearization_level = 2
    solver.parameters.max_time_in_seconds = time_limit
    t0 = time.perf_counter()
    status = solver.solve(model)
    return float(solver.objective_value), time.perf_counter() - t0, solver.status_name(status)


def count_problem(
    rng: np.random.Generator, n: int, m: int, growth: tuple[float, float], K: int = 2
) -> Problem:
    """A random homogeneous sc instance (paper Eq. 7): ``times[k, n-1]`` per unit of work."""
    return random_count_problem(rng, n, m, K, base=(1.0, 2.0), growth=growth, max_weight=10,
                                max_work=5, name="bench_count")


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def summary(times: list[float]) -> str:
    return f"median {statistics.median(times):7.3f} s  max {max(times):7.3f} s"


def bench_classical(
    n: int, m: int, instances: int, seed: int, solvers: tuple[str, ...], cp_limit: float
) -> None:
    rng = np.random.default_rng(seed)
    times: dict[str, list[float]] = {s: [] for s in (*solvers, "cp-sat")}
    for k in range(instances):
        p = rng.integers(1, 101, (n, m)).astype(float)
        w = rng.integers(1, 11, n).astype(float)
        prob = unrelated_problem(p, w)
        values = {}
        for name in solvers:
            r, dt = timed(solve, prob, name, time_limit=60.0)
            assert r.status == "optimal", (name, r.status)
            values[name] = r.objective
            times[name].append(dt)
        obj, dt, status = cpsat_rsum(p, w, cp_limit)
        times["cp-sat"].append(dt)
        agree = len({round(v, 6) for v in values.values()}) == 1
        # CP-SAT's incumbent must never beat a proven optimum; equal when it proves too.
        cp_ok = obj >= values[solvers[0]] - 1e-6 and (
            status != "OPTIMAL" or abs(obj - values[solvers[0]]) < 1e-6
        )
        print(
            f"  R{m}||ΣwC n={n} #{k}: optimum {values[solvers[0]]:.0f}  ours agree: {agree}  "
            f"cp-sat {status} {obj:.0f} consistent: {cp_ok}  "
            + "  ".join(f"{s} {times[s][-1]:.3f}s" for s in times)
        )
    for s, ts in times.items():
        print(f"  -> {s:10s} {summary(ts)}")


def warm_up() -> None:
    """Numba compiles the pricing DP of branch and price on first use (cached on disk
    afterwards): pay it before the first timed row that runs it, not inside it."""
    _, dt = timed(solve, random_twct_problem(np.random.default_rng(0), 6, 2), "branch_price")
    print(f"  (warm-up solve incl. numba load/compile: {dt:.2f} s)")


def bench_interaction(
    n: int, m: int, instances: int, seed: int, growth: tuple[float, float], label: str
) -> None:
    rng = np.random.default_rng(seed)
    ts, nodes = [], []
    for k in range(instances):
        prob = count_problem(rng, n, m, growth)
        r, dt = timed(solve, prob, "bnb", time_limit=60.0)
        ev = evaluate(prob, r.schedule)
        ts.append(dt)
        nodes.append(r.nodes)
        idle = any(step.after for seq in r.schedule.sequences for step in seq)
        print(
            f"  P_ID{m}|sc|ΣwC ({label}) n={n} #{k}: {r.status} {r.objective:.4f} "
            f"(re-evaluated {ev.objective:.4f}) nodes {r.nodes} optimum uses an idle wait: {idle}  {dt:.3f}s"
        )
    print(f"  -> bnb        {summary(ts)}  nodes median {int(statistics.median(nodes))}")


def bench_twct(n: int, m: int, instances: int, seed: int, ref: str, ref_limit: float) -> None:
    """Branch and price (no limit) beside a reference solver with a time limit."""
    rng = np.random.default_rng(seed)
    ts, ref_ts, proven = [], [], 0
    for k in range(instances):
        prob = random_twct_problem(rng, n, m)
        r, dt = timed(solve, prob, "branch_price")
        ts.append(dt)
        proven += r.status == "optimal"
        q, qdt = timed(solve, prob, ref, time_limit=ref_limit)
        ref_ts.append(qdt)
        # A proven optimum is never beaten by the reference's incumbent, and the
        # reference's bound never exceeds it.
        ok = q.objective >= r.objective - 1e-6 and q.best_bound <= r.objective + 1e-6
        print(
            f"  R{m}||ΣwC n={n} #{k}: branch_price {r.status} {r.objective:.0f} gap "
            f"{100 * r.gap:.2f}% nodes {r.nodes} {dt:.3f}s | {ref} ({ref_limit:g} s limit) "
            f"{q.status} {q.objective:.0f} bound {q.best_bound:.0f} gap {100 * q.gap:.2f}% "
            f"{qdt:.3f}s | consistent: {ok}"
        )
    print(f"  -> branch_price {summary(ts)}  proven {proven}/{instances}")
    print(f"  -> {ref:12s} {summary(ref_ts)}")


ROWS = ("classical12", "classical20", "twct40", "interaction")
#: (m, n) of the ``frontier`` row (not run by default: it takes minutes): how far bnb
#: proves R_ID|sc|ΣwC with count-based interaction.
FRONTIER = ((3, 8), (3, 10), (3, 12), (4, 8), (4, 10), (4, 12), (4, 16))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cp-limit", type=float, default=20.0, help="CP-SAT time limit (s)")
    parser.add_argument(
        "--rows", default=",".join(ROWS),
        help=f"comma-separated rows to run ({', '.join(ROWS)}; also frontier)"
    )
    parser.add_argument(
        "--ref", default="milp", choices=("milp", "enumerate"), help="reference for twct40"
    )
    parser.add_argument("--ref-limit", type=float, default=10.0, help="its time limit (s)")
    parser.add_argument("--smoke", action="store_true",
                        help="one instance per row, 1 s limits (--instances 1 --cp-limit 1 "
                             "--ref-limit 1)")
    args = parser.parse_args()
    if args.smoke:
        args.instances, args.cp_limit, args.ref_limit = 1, 1.0, 1.0
    rows = set(args.rows.split(","))
    print(
        f"bench_scheduling: {pin_one_core()}; {args.instances} instances per row, seed {args.seed}"
    )
    solvers = ("enumerate", "milp", "branch_price")
    if rows & {"classical12", "classical20", "twct40"}:
        warm_up()
    if "classical12" in rows:
        print("classical R3||ΣwC, 12 jobs (target <= 1 s):")
        bench_classical(12, 3, args.instances, args.seed, solvers, args.cp_limit)
    if "classical20" in rows:
        print("classical R4||ΣwC, 20 jobs (target <= 10 s):")
        bench_classical(20, 4, args.instances, args.seed + 1, solvers, args.cp_limit)
    if "twct40" in rows:
        print("classical R4||ΣwC, 40 jobs, p on 1..30, w on 1..100 (target <= 10 s):")
        bench_twct(40, 4, args.instances, args.seed + 4, args.ref, args.ref_limit)
    if "interaction" in rows:
        print("R_ID count-based, 3 machines, 8 jobs (target <= 10 s):")
        bench_interaction(8, 3, args.instances, args.seed + 2, (1.0, 1.6), "mild")
        bench_interaction(8, 3, args.instances, args.seed + 3, (1.0, 3.0), "strong")
    if "frontier" in rows:
        print("R_ID count-based frontier, mild interference, bnb with a 60 s limit (aim: 4 x 16):")
        for m, n in FRONTIER:
            bench_interaction(n, m, args.instances, args.seed + 2, (1.0, 1.6), "mild")


if __name__ == "__main__":
    main()

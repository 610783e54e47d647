"""Benchmark: sweep throughput on local Dask clusters of 1 and 2 worker processes.

Runs the same sweep (the paper scenario, a 4 x 5 grid over epsilon x w1/w2, ``--trials``
per point, ``--hours`` per trial) into a fresh store on a local cluster of 1 worker and
then of 2 workers, and prints for each: wall time of the sweep (cluster start-up and
worker imports excluded: the workers are warmed up first), trials per second, the mean
time a trial takes on a worker, the workers' busy fraction, and the speed-up 2 vs 1
worker. On a shared machine the per-trial time grows with the load, so read the
speed-up together with the busy fraction and the load average. It also checks that both stores hold the same rows.

Then (``--big``, default 1000) a sweep of that many short queueing trials on 2 workers,
timed from the command (cluster start-up included), as ``tavc sweep`` would run it.

Run: ``.venv/bin/python benchmarks/bench_sweeps.py [--trials 10] [--hours 10]
[--big 1000] [--big-hours 2]`` (``--smoke``: 1 trial of 0.1 h per point, a large sweep of
20 trials of 0.1 h; the same lines: does it still run?)
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import pandas as pd

from tavc_sched.sweeps.run import local_client, run_sweep
from tavc_sched.sweeps.spec import sweep_from_mapping
from tavc_sched.sweeps.store import TIMING_COLUMNS, ResultStore

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "models" / "scenarios" / "paper_base.toml"


def make_spec(trials: int, hours: float, points: tuple[int, int]):
    eps = [0.02 + 0.28 * i / max(1, points[0] - 1) for i in range(points[0])]
    high = [2000.0 + 1000.0 * i / max(1, points[1] - 1) for i in range(points[1])]
    return sweep_from_mapping({
        "sweep": {"name": "bench", "base": str(BASE), "seed": 1, "trials": trials,
                  "hours": hours, "convergence_hours": min(2.5, hours / 4)},
        "grid": {"learner.epsilon": eps, "circuits.high.value": high},
    })


def timed_run(spec, workers: int, out: Path) -> tuple[float, pd.DataFrame]:
    client = local_client(workers)
    try:
        # Warm the workers (imports), so the figure is the sweep's, not the start-up's.
        client.run(lambda: __import__("tavc_sched.sweeps.run"))
        t0 = time.perf_counter()
        run = run_sweep(spec, out, client=client, progress=False)
        wall = time.perf_counter() - t0
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    assert run.ran == spec.n_trials, run
    return wall, ResultStore(out).read()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10, help="trials per point (20 points)")
    ap.add_argument("--hours", type=float, default=10.0, help="hours per trial")
    ap.add_argument("--big", type=int, default=1000, help="trials of the large sweep (0: skip)")
    ap.add_argument("--big-hours", type=float, default=2.0, help="hours per trial, large sweep")
    ap.add_argument("--smoke", action="store_true",
                    help="smallest size: --trials 1 --hours 0.1 --big 20 --big-hours 0.1")
    args = ap.parse_args()
    if args.smoke:
        args.trials, args.hours, args.big, args.big_hours = 1, 0.1, 20, 0.1
    print(f"machine: {os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}")
    spec = make_spec(args.trials, args.hours, (4, 5))
    with tempfile.TemporaryDirectory() as tmp:
        walls, frames = {}, {}
        for n in (1, 2):
            walls[n], frames[n] = timed_run(spec, n, Path(tmp) / f"w{n}")
            per_trial = frames[n]["elapsed_s"].mean()
            # Busy fraction: time workers spent inside trials over workers x wall time;
            # near 1 means the sweep machinery keeps every worker fed.
            busy = frames[n]["elapsed_s"].sum() / (n * walls[n])
            print(f"{n} worker(s): {spec.n_trials} trials x {args.hours:g} h in "
                  f"{walls[n]:.2f} s = {spec.n_trials / walls[n]:.2f} trials/s "
                  f"({per_trial:.3f} s per trial on a worker, workers busy {busy:.0%}; "
                  f"load average now {os.getloadavg()[0]:.2f})")
        print(f"speed-up 1 -> 2 workers: {walls[1] / walls[2]:.2f}x "
              f"(efficiency {walls[1] / walls[2] / 2:.0%}); other processes on the machine "
              "share its cores, so compare with the load average")
        drop = [c for c in TIMING_COLUMNS if c in frames[1].columns]
        same = frames[1].drop(columns=drop).equals(frames[2].drop(columns=drop))
        print(f"rows identical on 1 and 2 workers: {same}")
        if args.big:
            per_point = max(1, args.big // 20)
            big = make_spec(per_point, args.big_hours, (4, 5))
            t0 = time.perf_counter()
            run = run_sweep(big, Path(tmp) / "big", local=2, progress=False)
            wall = time.perf_counter() - t0
            print(f"large sweep: {run.ran} trials x {args.big_hours:g} h on 2 workers in "
                  f"{wall:.1f} s including cluster start-up ({run.ran / wall:.1f} trials/s)")


if __name__ == "__main__":
    main()

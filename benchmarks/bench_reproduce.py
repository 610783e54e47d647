"""How long ``tavc reproduce`` takes, check by check, beside a reference measured in the same run.

Runs ``tavc reproduce`` (``--quick``, the paper's counts, or both) into a fresh temporary
directory, in a subprocess as a user would, and prints each check's run time from the
stored results, the total wall time and the number of simulated trials. The reference,
measured in the same run, is one base experiment (20 learning trials of 10 h, their 20
frozen twins and 20 random trials) run alone through the library: the part of a
reproduce run that is pure simulation of one table.

Run: ``.venv/bin/python benchmarks/bench_reproduce.py [--mode quick|full|both] [--jobs N]``
(the numba caches should be warm: run it twice, or once after ``tavc reproduce --quick``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _reference(jobs: int | None) -> float:
    from tavc_sched.simulation.experiments import run_experiment

    start = time.perf_counter()
    run_experiment("base", jobs=jobs, progress=False)
    return time.perf_counter() - start


def _reproduce(quick: bool, jobs: int | None) -> tuple[float, list[tuple[str, float]], int]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r"
        argv = [sys.executable, "-m", "tavc_sched.cli", "reproduce", "--out", str(out), "--quiet"]
        if quick:
            argv.append("--quick")
        if jobs is not None:
            argv += ["--jobs", str(jobs)]
        start = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True)
        wall = time.perf_counter() - start
        checks = []
        for meta in sorted((out / "checks").glob("*/result.json")):
            data = json.loads(meta.read_text())
            checks.append((data["name"], float(data["runtime_s"])))
        trials = sum(1 for _ in (out / "trials").rglob("trial_[0-9][0-9][0-9][0-9]"))
    return wall, checks, trials


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", choices=("quick", "full", "both"), default="both")
    parser.add_argument("--jobs", type=int, default=None)
    args = parser.parse_args()
    ref = _reference(args.jobs)
    print(f"reference: one base experiment (60 trials of 10 h), {ref:.1f} s")
    modes = {"quick": [True], "full": [False], "both": [True, False]}[args.mode]
    for quick in modes:
        wall, checks, trials = _reproduce(quick, args.jobs)
        label = "tavc reproduce --quick" if quick else "tavc reproduce"
        print(f"\n{label}: {wall:.1f} s wall, {trials} simulated trials "
              f"({wall / ref:.1f} x the reference); target {'20' if quick else '60'} s")
        for name, seconds in sorted(checks, key=lambda c: -c[1]):
            print(f"  {name:<12} {seconds:6.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

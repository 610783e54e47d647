"""How long ``tavc reproduce`` takes, check by check, beside a reference measured in the same run.

Runs ``tavc reproduce`` (``--quick``, the paper's counts, or both) into a fresh temporary
directory, in a subprocess as a user would, and prints each check's run time from the
stored results, the total wall time and the number of simulated trials. The reference,
measured in the same run, is one base experiment (20 learning trials of 10 h, their 20
frozen twins and 20 random trials) run alone through the library: the part of a
reproduce run that is pure simulation of one table.

Beside each figure it prints the one measured before the analysis was made faster
(issue 14 item 2: commit f317f2f, same 2-core machine, warm numba cache), so old and new
can be read side by side; ``benchmarks/bench_metrics.py`` compares the metrics themselves.

Run: ``.venv/bin/python benchmarks/bench_reproduce.py [--mode quick|full|both] [--jobs N]
[--only CHECK ...]`` (the numba caches should be warm: run it twice, or once after ``tavc
reproduce --quick``). ``--only`` passes on to ``tavc reproduce`` (its wall time is then
that of those checks, not the whole run's); ``--smoke`` is ``--mode quick --only``
``SMOKE_CHECKS``: a few short checks, the same lines, to see that it still runs.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: Wall time and per-check run times (s) of ``tavc reproduce [--quick] --quiet`` at commit
#: f317f2f, before the shared pool, the per-run memo and the vectorised metrics.
BEFORE = {
    True: (53.2, {"backends": 2.6, "baselines": 0.0, "calibration": 0.4, "errata": 0.0,
                  "learning": 6.5, "predictions": 0.0, "slots": 0.1, "table1": 8.3,
                  "table2": 9.7, "table3": 9.2, "table4": 12.9, "tables5_6": 0.9,
                  "theorem1": 0.9}),
    False: (118.2, {"backends": 15.4, "baselines": 0.0, "calibration": 0.3, "errata": 0.0,
                    "learning": 7.8, "predictions": 0.2, "slots": 0.1, "table1": 13.0,
                    "table2": 26.2, "table3": 22.2, "table4": 25.2, "tables5_6": 4.0,
                    "theorem1": 2.5}),
}


#: The checks of ``--smoke``: short ones, one of them with simulated trials (learning).
SMOKE_CHECKS = ("theorem1", "learning", "slots", "errata")


def _reference(jobs: int | None) -> float:
    from tavc_sched.simulation.experiments.running import run_experiment

    start = time.perf_counter()
    run_experiment("base", jobs=jobs, progress=False)
    return time.perf_counter() - start


def _reproduce(quick: bool, jobs: int | None,
               only: list[str] | None = None) -> tuple[float, list[tuple[str, float]], int]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r"
        argv = [sys.executable, "-m", "tavc_sched.cli", "reproduce", "--out", str(out), "--quiet"]
        if quick:
            argv.append("--quick")
        if jobs is not None:
            argv += ["--jobs", str(jobs)]
        if only:
            argv += ["--only", *only]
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
    parser.add_argument("--only", nargs="+", metavar="CHECK",
                        help="run only these checks (tavc reproduce --only)")
    parser.add_argument("--smoke", action="store_true",
                        help=f"--mode quick --only {' '.join(SMOKE_CHECKS)}: does it still run?")
    args = parser.parse_args()
    if args.smoke:
        args.mode, args.only = "quick", list(SMOKE_CHECKS)
    ref = _reference(args.jobs)
    print(f"reference: one base experiment (60 trials of 10 h), {ref:.1f} s")
    modes = {"quick": [True], "full": [False], "both": [True, False]}[args.mode]
    for quick in modes:
        wall, checks, trials = _reproduce(quick, args.jobs, args.only)
        label = "tavc reproduce --quick" if quick else "tavc reproduce"
        before_wall, before = BEFORE[quick]
        print(f"\n{label}: {wall:.1f} s wall (before: {before_wall:.1f} s), {trials} simulated "
              f"trials ({wall / ref:.1f} x the reference); target {'20' if quick else '60'} s")
        print(f"  {'check':<12} {'now':>7} {'before':>8}")
        for name, seconds in sorted(checks, key=lambda c: -c[1]):
            old = before.get(name)
            print(f"  {name:<12} {seconds:6.1f} s {'' if old is None else f'{old:6.1f} s'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""How long the analysis of one experiment takes, metric by metric, old beside new.

Runs the base experiment once in memory (20 learning trials of 10 h, their 20 frozen
twins, 20 random trials), then times each per-run metric of ``analyse`` on its three runs
with the metrics module of this tree and with that of a baseline revision (read with
``git show REV:tavc_sched/simulation/analysis/metrics.py``, or ``tavc_sched/simulation/metrics.py``
at a revision before the layout of issue 19; default ``f317f2f``, the last commit before the
metrics were vectorised; it needs the repository's history), checks that both give identical frames, and times
``analyse`` itself: the first call and a second call on the same logs (the per-run memo
that ``tavc reproduce`` hits when base runs come back in the vacancy experiments).

Run: ``.venv/bin/python benchmarks/bench_metrics.py [--baseline REV] [--repeat N]``
(``--smoke``: one timing each, the same lines).
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
FUNCTIONS = ("state_time_distribution", "traversal_time_summary", "eq9_check", "performance",
             "measured_completion_frequencies")


#: Where the metrics module lives, newest layout first: before the layout of issue 19 it
#: was ``tavc_sched/simulation/metrics.py`` (the default baseline predates the move).
METRICS_PATHS = ("tavc_sched/simulation/analysis/metrics.py", "tavc_sched/simulation/metrics.py")


def _baseline_source(rev: str) -> str:
    """The metrics module's source at ``rev``, at whichever path it had then."""
    for path in METRICS_PATHS:
        shown = subprocess.run(["git", "show", f"{rev}:{path}"], cwd=ROOT, capture_output=True,
                               text=True)
        if shown.returncode == 0:
            return shown.stdout
    raise SystemExit(f"bench_metrics: no metrics module at revision {rev!r} "
                     f"(looked for {', '.join(METRICS_PATHS)}): {shown.stderr.strip()}")


def _baseline_module(rev: str):
    source = _baseline_source(rev)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "baseline_metrics.py"
        path.write_text(source, encoding="utf-8")
        spec = importlib.util.spec_from_file_location("baseline_metrics", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules["baseline_metrics"] = module
        spec.loader.exec_module(module)
    return module


def _best(fn, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def _same(a, b) -> bool:
    if isinstance(a, pd.DataFrame):
        try:
            pd.testing.assert_frame_equal(a, b, check_exact=True)
        except AssertionError:
            return False
        return True
    return bool(np.array_equal(a, b, equal_nan=True))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="f317f2f", help="git revision of the old metrics")
    parser.add_argument("--repeat", type=int, default=3, help="best of N timings")
    parser.add_argument("--smoke", action="store_true", help="one timing each (--repeat 1)")
    args = parser.parse_args()
    if args.smoke:
        args.repeat = 1

    from tavc_sched.simulation.analysis import metrics
    from tavc_sched.simulation.experiments import running as experiments

    old = _baseline_module(args.baseline)
    result = experiments.run_experiment("base", jobs=1, progress=False)
    print(f"base experiment, 3 runs x 20 trials of 10 h; best of {args.repeat}; "
          f"baseline {args.baseline}")
    print(f"{'metric':<34} {'old s':>8} {'new s':>8} {'speed-up':>9}  identical")
    totals = [0.0, 0.0]
    ok = True
    for name in FUNCTIONS:
        t_old = t_new = 0.0
        same = True
        for run, logs in result.logs.items():
            a, b = result.windows[run]
            to, x = _best(partial(getattr(old, name), logs, start_h=a, end_h=b), args.repeat)
            tn, y = _best(partial(getattr(metrics, name), logs, start_h=a, end_h=b), args.repeat)
            t_old, t_new, same = t_old + to, t_new + tn, same and _same(x, y)
        totals[0] += t_old
        totals[1] += t_new
        ok = ok and same
        print(f"{name:<34} {t_old:8.3f} {t_new:8.3f} {t_old / t_new:8.1f}x  {'yes' if same else 'NO'}")
    print(f"{'sum':<34} {totals[0]:8.3f} {totals[1]:8.3f} {totals[0] / totals[1]:8.1f}x")

    experiments._MEMO.clear()
    start = time.perf_counter()
    experiments.analyse(result.spec, result.logs, result.windows)
    first = time.perf_counter() - start
    start = time.perf_counter()
    experiments.analyse(result.spec, result.logs, result.windows)
    again = time.perf_counter() - start
    print(f"\nanalyse(base): first call {first:.2f} s, again on the same logs (memo) {again:.2f} s")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

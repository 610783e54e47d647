"""How long a trial log takes to store and to load: Arrow IPC (ours) beside Parquet.

    .venv/bin/python benchmarks/bench_trial_store.py [--hours 10 100] [--repeat N] [--smoke]

Simulates one base trial per horizon, then saves and loads it ``N`` times (default 20)
as :meth:`TrialLog.save` / :meth:`TrialLog.load` do (Arrow IPC, Feather v2), and as the
earlier Parquet format (``DataFrame.to_parquet`` per table, ``pd.read_parquet`` and the
dtype normalisation), in the same run. Prints milliseconds per trial and the ratios.
A ``tavc reproduce`` stores about 1,300 trials and loads them all again on a resume.
``--smoke``: one trial of 0.1 h, stored and loaded once (does it still run?).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from tavc_sched.model import model_path
from tavc_sched.simulation.backends.queueing.engine import simulate
from tavc_sched.simulation.scenario import load_scenario
from tavc_sched.simulation.trial.log import _TABLES, TrialLog


def _save_parquet(log: TrialLog, d: Path) -> None:
    d.mkdir(parents=True)
    for name in _TABLES:
        getattr(log, name).to_parquet(d / f"{name}.parquet", index=False)
    for name in ("end_state", "meta"):
        (d / f"{name}.json").write_text(json.dumps(getattr(log, name)), encoding="utf-8")


def _median_ms(fn, repeat: int) -> float:
    times = []
    for i in range(repeat):
        start = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def _row(log: TrialLog, hours: float, root: Path, repeat: int) -> None:
    rows = sum(len(getattr(log, n)) for n in _TABLES)
    sa = _median_ms(lambda i: log.save(root / f"a{i}"), repeat)
    sp = _median_ms(lambda i: _save_parquet(log, root / f"p{i}"), repeat)
    la = _median_ms(lambda i: TrialLog.load(root / f"a{i}"), repeat)
    lp = _median_ms(lambda i: TrialLog.load(root / f"p{i}"), repeat)  # its Parquet path
    print(f"{hours:>6g} {rows:>7} {sa:>9.1f}ms {sp:>11.1f}ms {sp / sa:>5.1f}x "
          f"{la:>9.1f}ms {lp:>11.1f}ms {lp / la:>5.1f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, nargs="+", default=[10.0, 100.0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--smoke", action="store_true", help="--hours 0.1 --repeat 1")
    args = parser.parse_args()
    if args.smoke:
        args.hours, args.repeat = [0.1], 1
    scenario = load_scenario(model_path("scenarios/base.toml"))
    root = Path(tempfile.mkdtemp(prefix="bench-trial-store-"))
    try:
        print(f"{'hours':>6} {'rows':>7} {'save arrow':>11} {'save parquet':>13} {'ratio':>6} "
              f"{'load arrow':>11} {'load parquet':>13} {'ratio':>6}")
        for hours in args.hours:
            _row(simulate(scenario, 1, hours=hours), hours, root / f"h{hours:g}", args.repeat)
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()

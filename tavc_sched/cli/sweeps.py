"""``tavc sweep`` (run a parameter sweep on Dask) and ``tavc results`` (summarise a store)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from tavc_sched.cli import _args
from tavc_sched.simulation.batch._interrupt import NOTHING_WRITTEN, interruptible

#: Seconds to wait for a Dask scheduler given by --scheduler before saying it is not there.
CONNECT_TIMEOUT_S = 5

#: ``tavc sweep`` refuses a sweep of more trials than this (points x trials x runs,
#: :func:`tavc_sched.sweeps.spec.estimate_size`) unless ``--max-trials`` allows it: a
#: typo in a grid (an extra axis, a ``range`` of thousands) must not start hours of
#: work and a gigabyte of points without a word. At the paper's 10 h trials the
#: queueing backend runs about 10 trials a second on one core: 100,000 trials are
#: hours on a laptop.
MAX_TRIALS = 100_000

#: ``tavc sweep`` warns, on stderr, before a sweep of more trials than this
#: (``models/sweeps/vacancy_chains.toml``, 28,800 trials, about 30 min on two cores).
WARN_TRIALS = 10_000


def _level(text: str) -> float:
    value = _args.finite_float(text)
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError(f"expected a confidence level between 0 and 1, got {text!r}")
    return value


_level.__name__ = "confidence level"


def _local_workers(text: str) -> int:
    """``--local N``: a positive integer; leave the option out for one worker per core.

    Examples
    --------
    >>> _local_workers("2")
    2
    >>> _local_workers("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a positive integer number of worker processes (leave --local out for one per core), got '0'
    """
    try:
        return _args.positive_int(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            "expected a positive integer number of worker processes (leave --local out for "
            f"one per core), got {text!r}") from None


_local_workers.__name__ = "number of workers"


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` and ``results`` to the ``tavc`` command line."""
    p = sub.add_parser("sweep", help="run a parameter sweep (local processes or a Dask cluster)",
                       description="Run every trial of a sweep file that is not yet in the "
                                   "results store; each trial is written as it arrives, so an "
                                   "interrupted sweep (Ctrl-C) resumes when rerun.")
    p.add_argument("file", help="sweep file (TOML, see docs/sweeps.md)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a running Dask scheduler, e.g. tcp://host:8786 "
                            f"(given up on after {CONNECT_TIMEOUT_S} s)")
    where.add_argument("--jobs", metavar="N", type=_args.jobs, dest="jobs",
                       help="start a local Dask cluster of N worker processes, a positive "
                            "integer (default: one per core); --local N is an alias")
    # The older spelling, kept working (and out of the usage line): same destination.
    where.add_argument("--local", metavar="N", type=_local_workers, dest="jobs",
                       help=argparse.SUPPRESS)
    p.add_argument("--out", metavar="DIR", type=_args.out_dir(),
                   help="results store directory (default: sweep-<name>; rerun to resume)")
    p.add_argument("--trials", metavar="N", type=_args.positive_int,
                   help="trials per point, a positive integer (overrides the file)")
    p.add_argument("--max-trials", metavar="N", type=_args.positive_int, default=MAX_TRIALS,
                   help="refuse (exit 2) a sweep of more trials than N, counted as points x "
                        f"trials x runs before any point is built (default {MAX_TRIALS:,}; "
                        f"a warning past {WARN_TRIALS:,})")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object on stdout instead of the store's path "
                        "(keys in docs/sweeps.md)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_sweep)

    r = sub.add_parser("results", help="summarise a sweep store: tables with t intervals, plots",
                       description="Summarise a results store written by tavc sweep: per-point "
                                   "tables with t confidence intervals (CSV) and heatmaps (PNG).")
    r.add_argument("dir", help="results store written by `tavc sweep`")
    r.add_argument("--out", metavar="DIR", type=_args.out_dir(),
                   help="output directory for tables and plots (default: DIR/summary)")
    r.add_argument("--x", help="heatmap x axis, a swept parameter that varies in the store "
                               "(one with a single value is refused, exit 2; default "
                               "learner.epsilon)")
    r.add_argument("--y", help="heatmap y axis, a swept parameter that varies in the store "
                               "(refused otherwise; default w1/w2 when a circuit value varies)")
    r.add_argument("--level", type=_level, default=0.9,
                   help="confidence level of the intervals, between 0 and 1 (default 0.9)")
    r.add_argument("--share", choices=("optimal", "equilibrium"), default="optimal",
                   help="which predicted state the share heatmap shows")
    r.add_argument("--no-plots", action="store_true", help="tables only")
    r.add_argument("--working-set", metavar="FILE", type=_args.out_file((".toml",)),
                   help="experiment sweeps only: select the working parameter set by the stated "
                        "rule (tavc_sched.sweeps.chains.WORKING_SET_RULE) and write it to FILE "
                        "(e.g. models/parameters/working.toml); needs --sweep")
    r.add_argument("--sweep", metavar="FILE",
                   help="the sweep file the store was run from (for --working-set)")
    r.add_argument("--json", action="store_true",
                   help="print one JSON object (every point's row and the files written; "
                        "keys in docs/sweeps.md) instead of the table")
    r.set_defaults(func=_results)


def _connect(address: str) -> Any:
    """A client of the scheduler at ``address``, or a ModelError within the timeout."""
    from distributed import Client

    from tavc_sched._errors import ModelError

    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ModelError(f"cannot reach a Dask scheduler at {address} within "
                         f"{CONNECT_TIMEOUT_S} s ({reason}); start one with `dask scheduler` "
                         "or leave --scheduler out for local processes",
                         key="--scheduler") from None


def _all_done(spec: Any, out: Any) -> bool:
    from tavc_sched.sweeps.store import ResultStore

    store = ResultStore(out)
    return all(len({i for i in store.finished(p.id) if i < spec.trials}) >= spec.trials
               for p in spec.points)


def _store_kept(args: argparse.Namespace) -> str:
    out = getattr(args, "store", None)
    if out is None:
        return NOTHING_WRITTEN
    # Finished trials are in the store already; say how to go on.
    return f"finished trials are kept in {out}, run the same command again to resume"


@interruptible(_store_kept)
def _sweep(args: argparse.Namespace) -> int:
    from tavc_sched.simulation.batch._interrupt import sigint_deferred
    from tavc_sched.sweeps.run import default_out, local_client, run_sweep
    from tavc_sched.sweeps.spec import load_sweep

    size = _checked_size(args)
    spec = load_sweep(args.file)
    if args.trials is not None:
        spec = spec.with_trials(args.trials)
    out = args.store = args.out or default_out(spec)
    client = None
    finished = False
    try:
        if args.scheduler:
            client = _connect(args.scheduler)
        elif not _all_done(spec, out):  # a finished store needs no cluster
            # Its workers never take a Ctrl-C; this process does (local_client).
            client = local_client(args.jobs)
        run = run_sweep(spec, out, client=client, progress=not args.quiet)
        finished = True
    finally:
        if client is not None:
            # A Ctrl-C during the close must not leave the cluster running, nor be lost:
            # it is held back until the cluster is closed, then ends the command (130).
            with sigint_deferred() as stop:
                cluster = getattr(client, "cluster", None) if not args.scheduler else None
                client.close()
                if cluster is not None:
                    cluster.close()
            if finished:
                stop.check()
    rate = (f", {run.throughput:.2f} trials/s on {_args.plural(run.workers, 'worker')}"
            if run.ran else "")
    print(f"{spec.name}: {_args.plural(run.ran, 'trial')} run, {run.skipped} already done, "
          f"{run.total} in all ({_args.plural(len(spec.points), 'point')} x "
          f"{_args.plural(spec.trials, 'trial')}) in {run.elapsed_s:.1f} s{rate}; store {out}",
          file=sys.stderr)
    if args.json:
        print(_args.dumps({
            "name": spec.name, "store": str(out), "points": len(spec.points),
            "trials_per_point": spec.trials, "runs_per_trial": size.runs,
            "total": run.total, "ran": run.ran, "skipped": run.skipped,
            "elapsed_s": run.elapsed_s, "workers": run.workers,
            "throughput": run.throughput if run.ran else None,
            "scheduler": run.scheduler}))
    else:
        print(out)
    return 0


def _checked_size(args: argparse.Namespace) -> Any:
    """The sweep's size (:func:`tavc_sched.sweeps.spec.estimate_size`), checked before
    any point is built: refused past ``--max-trials``, a warning past :data:`WARN_TRIALS`.

    Raises
    ------
    ModelError
        The estimate exceeds ``--max-trials`` (exit 2), naming both and the flag.
    """
    from tavc_sched._errors import ModelError
    from tavc_sched.sweeps.spec import estimate_size

    size = estimate_size(args.file, trials=args.trials)
    if size.total > args.max_trials:
        raise ModelError(
            f"the sweep is {size.text()}, more than the limit of {args.max_trials:,}; "
            f"run it with --max-trials {size.total} (or shrink the grid or --trials)",
            file=str(args.file), key="--max-trials")
    if size.total > WARN_TRIALS:
        print(f"tavc sweep: warning: {args.file} is {size.text()} (more than "
              f"{WARN_TRIALS:,}): this takes a while; Ctrl-C keeps the finished trials",
              file=sys.stderr)
    return size


@interruptible(lambda args: NOTHING_WRITTEN)
def _results(args: argparse.Namespace) -> int:
    from pathlib import Path

    import pandas as pd

    from tavc_sched._errors import ModelError
    from tavc_sched.sweeps.summary import write_summary

    if not Path(args.dir).is_dir():
        raise ModelError("expected a results store directory written by `tavc sweep`",
                         file=str(args.dir))

    written = write_summary(args.dir, args.out, x=args.x, y=args.y, level=args.level,
                            share=f"{args.share}_share_pct", plots=not args.no_plots)
    table = pd.read_csv(written["points"])
    cols = [c for c in table.columns if c in ("modal_state", "optimal_state", "n_trials", "all_hold")
            or c.endswith(("_mean", "_predicted_pct", "_effect_p"))
            or c.startswith(("learner.", "circuits.", "robots.", "queueing.", "w1/w2"))]
    if args.working_set is not None:
        from tavc_sched.sweeps.chains import write_working_set

        if args.sweep is None:
            raise ModelError("--working-set needs --sweep FILE (the sweep the store was run from)",
                             key="--sweep")
        written["working set"] = write_working_set(args.sweep, args.dir, args.working_set)
    if args.json:
        print(_args.dumps({"points": table.to_dict(orient="records"),
                           "files": {name.replace(" ", "_"): str(path)
                                     for name, path in written.items()}}))
    else:
        with pd.option_context("display.width", 160, "display.max_columns", 20):
            print(table[cols].to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    for name, path in written.items():
        print(f"{name}: {path}", file=sys.stderr)
    return 0

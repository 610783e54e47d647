"""Run a sweep on Dask: local worker processes or an existing distributed cluster.

Each trial is one Dask task (:func:`run_trial`, a pure function of its
:class:`TrialTask`): it simulates the trial with the sweep's backend and returns the
trial's row of outcomes. The process driving the sweep (:func:`run_sweep`) collects the
rows with :func:`distributed.as_completed` and writes each one to the
:class:`~tavc_sched.sweeps.store.ResultStore` at once, so workers need no shared file
system and a remote cluster only needs ``tavc_sched`` installed on its workers.

Fault tolerance is Dask's own: a task whose worker dies (killed, out of memory) is
rescheduled by the scheduler on another worker (up to
``distributed.scheduler.allowed-failures`` times), and a task that raises is retried
``retries`` times. A trial is written only when its row has arrived, and never twice;
rerunning an interrupted sweep skips the trials in the store.

Where a trial runs does not change its row (apart from :data:`TIMING_COLUMNS`): its
seed is :func:`~tavc_sched.sweeps.spec.trial_seed` of the sweep seed, the point id and
the trial index.
"""

from __future__ import annotations

import datetime
import logging
import os
import socket
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from tavc_sched._errors import ModelError
from tavc_sched.simulation.batch._interrupt import sigint_blocked, sigint_deferred, sigint_ignored
from tavc_sched.simulation.batch.runner import Progress
from tavc_sched.sweeps.outcomes import Prediction, predict, trial_outcomes
from tavc_sched.sweeps.spec import (
    ConvergenceSpec,
    SweepSpec,
    canonical_json,
    point_hours,
    trial_seed,
)
from tavc_sched.sweeps.store import TIMING_COLUMNS, ResultStore, _hash

__all__ = ["TrialTask", "SweepRun", "run_trial", "run_sweep", "trial_tasks", "local_client",
           "TIMING_COLUMNS"]


@dataclass(frozen=True)
class TrialTask:
    """Everything one trial needs; shipped to a worker by Dask."""

    point: str
    index: int
    params: Mapping[str, Any]
    scenario: Any = field(repr=False)
    backend: str
    seed: int
    hours: float
    stable_from_h: float
    outcomes: tuple[str, ...]
    convergence: ConvergenceSpec
    prediction: Prediction
    sweep_id: str = ""
    experiment: str | None = None
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.index < 0:
            raise ModelError(f"trial index must be non-negative, got {self.index}", key="trials")
        if not 0 <= self.stable_from_h < self.hours:
            raise ModelError("expected 0 <= stable_from_h < hours", key="convergence_hours")

    @property
    def key(self) -> str:
        """Dask key of the task: unique per sweep (``sweep_id``), point and trial.

        Keys are global on a cluster, and Dask hands a task the result of an earlier one
        with the same key; two sweeps sharing a cluster must never share keys.
        """
        return f"tavc-trial-{self.sweep_id}-{self.point}-{self.index}"


def run_trial(task: TrialTask) -> dict[str, Any]:
    """Simulate one trial and return its row (parameters, seed, outcomes, timing).

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "scenario": {"hours": 0.5},
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [5, 1]},
    ...                  {"name": "b", "value": 1.0, "source": [1, 5], "sink": [5, 5]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> task = TrialTask("00ff", 0, {}, sc, "queueing", 1, 0.5, 0.0, ("modal_state",),
    ...                  ConvergenceSpec(), Prediction(2, "1:1", ("1:1",)))
    >>> row = run_trial(task)
    >>> row["modal_state"] in {"0:2", "1:1", "2:0"}, row["seed_spawn_key"]
    (True, 0)
    """
    from tavc_sched.simulation.backends import get_backend

    started = time.perf_counter()
    if task.experiment is not None:
        return _chain_row(task, started)
    seed = trial_seed(task.seed, task.point, task.index)
    (log,) = get_backend(task.backend).run_seeds(task.scenario, [seed], hours=task.hours)
    row: dict[str, Any] = dict(task.params)
    row.update(
        backend=task.backend,
        hours=float(task.hours),
        stable_from_h=float(task.stable_from_h),
        seed_entropy=canonical_json([int(x) for x in seed.entropy]),
        seed_spawn_key=int(task.index),
    )
    row.update(trial_outcomes(log, prediction=task.prediction, stable_from_h=task.stable_from_h,
                              end_h=task.hours, outcomes=task.outcomes,
                              convergence=task.convergence))
    row["elapsed_s"] = time.perf_counter() - started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["finished_at"] = time.time()
    return row


def _chain_row(task: TrialTask, started: float) -> dict[str, Any]:
    """The row of one trial of an experiment sweep (:mod:`tavc_sched.sweeps.chains`)."""
    from tavc_sched.sweeps.chains import chain_trial

    row: dict[str, Any] = dict(task.params)
    row.update(backend=task.backend, hours=float(task.hours),
               stable_from_h=float(task.stable_from_h),
               seed_entropy=canonical_json([int(task.seed)]), seed_spawn_key=int(task.index))
    row.update(chain_trial(task.experiment, task.overrides, task.seed, task.index,
                           backend=task.backend, hours=task.hours))
    row["elapsed_s"] = time.perf_counter() - started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["finished_at"] = time.time()
    return row


def predictions(spec: SweepSpec) -> dict[str, Prediction]:
    """The model's prediction at every point of ``spec`` (point id -> prediction).

    Examples
    --------
    >>> from tavc_sched.sweeps.spec import sweep_from_mapping
    >>> spec = sweep_from_mapping({"sweep": {"base": "models/scenarios/paper_base.toml"},
    ...     "grid": {"circuits.high.value": [2200.0, 3000.0]}})   # doctest: +SKIP
    >>> [p.optimal for p in predictions(spec).values()]             # doctest: +SKIP
    ['3:3', '4:2']
    """
    return {p.id: predict(p.scenario, at_hours=spec.convergence_hours) for p in spec.points}


def trial_tasks(spec: SweepSpec, preds: Mapping[str, Prediction],
                skip: Mapping[str, set[int]] | None = None) -> list[TrialTask]:
    """The tasks of every trial of ``spec`` not in ``skip`` (point id -> done indices).

    Trial-major order (trial 0 of every point, then trial 1, ...), so an interrupted
    sweep has covered all points evenly.

    Examples
    --------
    >>> from tavc_sched.sweeps.spec import sweep_from_mapping
    >>> spec = sweep_from_mapping({"sweep": {"base": "models/scenarios/paper_base.toml",
    ...     "trials": 2}, "grid": {"learner.epsilon": [0.1, 0.2]}})      # doctest: +SKIP
    >>> tasks = trial_tasks(spec, predictions(spec), {spec.points[0].id: {0}})  # doctest: +SKIP
    >>> [(t.params["learner.epsilon"], t.index) for t in tasks]          # doctest: +SKIP
    [(0.2, 0), (0.1, 1), (0.2, 1)]
    """
    skip = skip or {}
    sweep_id = _hash(spec.fingerprint())[:12]
    return [
        TrialTask(p.id, i, dict(p.params), p.scenario, spec.backend, spec.seed,
                  *point_hours(spec, p.params), spec.outcomes, spec.convergence, preds[p.id],
                  sweep_id, spec.experiment, {**spec.fixed, **p.params})
        for i in range(spec.trials)
        for p in spec.points
        if i not in skip.get(p.id, set())
    ]


@dataclass(frozen=True)
class SweepRun:
    """What :func:`run_sweep` did: trial counts, wall time, workers, throughput."""

    total: int
    ran: int
    skipped: int
    elapsed_s: float
    workers: int
    scheduler: str

    @property
    def throughput(self) -> float:
        """Trials per second of wall time in this run (NaN if none ran)."""
        return self.ran / self.elapsed_s if self.ran and self.elapsed_s > 0 else float("nan")


def local_client(n_workers: int | None = None):  # -> distributed.Client
    """A client of a new local cluster of ``n_workers`` single-threaded processes.

    The default is one worker per CPU core. Close the client and its cluster with
    ``client.close(); client.cluster.close()`` (or use :func:`run_sweep`, which does).

    Examples
    --------
    >>> client = local_client(2)                                  # doctest: +SKIP
    >>> len(client.scheduler_info()["workers"])                   # doctest: +SKIP
    2
    """
    from distributed import Client, LocalCluster

    n = (os.cpu_count() or 1) if n_workers is None else int(n_workers)
    if n < 1:
        raise ModelError(f"expected at least one worker, got {n}", key="--local")
    cluster = client = None
    try:
        # Ctrl-C in a terminal interrupts the whole process group. The cluster's event
        # loop thread, and the worker processes it starts (also those it restarts
        # later), inherit SIGINT blocked, so only this process takes it; a Ctrl-C during
        # the start-up is delivered when the block ends.
        with sigint_blocked():
            # One thread per process: trials are pure-Python CPU work sharing a GIL.
            # Workers log only critical errors: a trial's error reaches this process
            # anyway, and a worker whose scheduler closed first (Ctrl-C) is no error.
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.CRITICAL)
            client = Client(cluster)
        return client
    except BaseException:
        with sigint_ignored():
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        raise


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike[str],
    *,
    client: Any = None,
    scheduler: str | None = None,
    local: int | None = None,
    progress: bool | TextIO = True,
    retries: int = 2,
    max_in_flight: int | None = None,
    on_trial: Callable[[str, int, dict[str, Any]], None] | None = None,
) -> SweepRun:
    """Run every trial of ``spec`` not yet in the store at ``out``, writing each one.

    Parameters
    ----------
    spec
        The sweep (:func:`~tavc_sched.sweeps.spec.load_sweep`).
    out
        Store directory (created if needed; an existing store of the same sweep resumes).
    client
        An existing :class:`distributed.Client` to use (left open).
    scheduler
        Address of a running Dask scheduler (``tcp://host:8786``) to connect to.
    local
        Number of worker processes of a new local cluster (default: one per core), used
        when neither ``client`` nor ``scheduler`` is given.
    progress
        ``True``: a progress line (done/total, trials/s, time left) on stderr; ``False``:
        none; or a stream.
    retries
        Retries of a trial that raises (a dead worker's trials are rescheduled anyway).
    max_in_flight
        Trials submitted but not yet collected (default: 8 per worker thread), so a
        sweep of a million trials does not flood the scheduler.
    on_trial
        Called as ``on_trial(point, index, row)`` after each trial is written.

    Examples
    --------
    >>> from tavc_sched.sweeps.spec import load_sweep                     # doctest: +SKIP
    >>> run = run_sweep(load_sweep("models/sweeps/three_three_map.toml"), "out",
    ...                 local=2)                                          # doctest: +SKIP
    >>> run.ran + run.skipped == run.total                                # doctest: +SKIP
    True
    """
    if client is not None and scheduler is not None:
        raise ModelError("give a client or a scheduler address, not both", key="--scheduler")
    store = ResultStore(out)
    preds = predictions(spec)
    manifest = store.open_for(spec, {k: v.to_mapping() for k, v in preds.items()})
    done = {p.id: {i for i in store.finished(p.id) if i < spec.trials} for p in spec.points}
    skipped = sum(len(v) for v in done.values())
    tasks = trial_tasks(spec, preds, done)
    started_at = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    t0 = time.perf_counter()

    own = None
    if tasks and client is None:
        if scheduler is not None:
            from distributed import Client

            client = own = Client(scheduler)
        else:
            client = own = local_client(local)
    workers = 0
    address = ""
    stream = None if progress is True else (progress or None)
    bar = (Progress(spec.n_trials, done=skipped, label=spec.name, stream=stream)
           if progress is not False and tasks else None)
    written = [0]   # trials written in this run, counted as they land (also on interrupt)
    finished = False
    try:
        if tasks:
            workers = len(client.scheduler_info().get("workers", {}))
            address = str(client.scheduler.address)
            _drive(client, tasks, store, bar, written, retries=retries,
                   limit=max_in_flight or 8 * max(1, _threads(client)), on_trial=on_trial)
        finished = True
    finally:
        ran = written[0]
        if bar is not None:
            bar.close()
        elapsed = time.perf_counter() - t0
        run = SweepRun(spec.n_trials, ran, skipped, elapsed, workers, address)
        store.record_run(manifest, {
            "started": started_at, "elapsed_s": elapsed, "trials_total": spec.n_trials,
            "trials_run": ran, "trials_skipped": skipped, "workers": workers,
            "scheduler": address, "complete": ran + skipped == spec.n_trials,
        })
        if own is not None:
            # A Ctrl-C during the close must not leave the cluster running, nor be lost:
            # held back until the cluster is closed, then raised (after a finished run).
            with sigint_deferred() as stop:
                cluster = getattr(own, "cluster", None)
                own.close()
                if cluster is not None and scheduler is None:
                    cluster.close()
            if finished:
                stop.check()
    return run


def _threads(client: Any) -> int:
    info = client.scheduler_info().get("workers", {})
    return sum(int(w.get("nthreads", 1)) for w in info.values()) or 1


def _drive(client: Any, tasks: list[TrialTask], store: ResultStore, bar: Progress | None,
           written: list[int], *, retries: int, limit: int, on_trial: Callable | None) -> None:
    from distributed import as_completed

    pending = iter(tasks)
    by_key: dict[str, TrialTask] = {}

    def submit_next() -> Any | None:
        task = next(pending, None)
        if task is None:
            return None
        by_key[task.key] = task
        return client.submit(run_trial, task, key=task.key, retries=retries, pure=False)

    first = [f for f in (submit_next() for _ in range(limit)) if f is not None]
    stream = as_completed(first)
    try:
        for fut in stream:
            task = by_key.pop(fut.key)
            row = fut.result()
            fut.release()
            if store.write_trial(task.point, task.index, row):
                written[0] += 1
            if bar is not None:
                bar.advance()
            if on_trial is not None:
                on_trial(task.point, task.index, row)
            nxt = submit_next()
            if nxt is not None:
                stream.add(nxt)
    except BaseException:
        # Leave nothing running on a shared cluster; finished rows are already stored.
        client.cancel([f for f in stream.futures])
        raise


def default_out(spec: SweepSpec) -> Path:
    """Default store directory of a sweep: ``sweep-<name>`` in the working directory."""
    return Path.cwd() / f"sweep-{spec.name}"

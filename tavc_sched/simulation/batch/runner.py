"""Run many trials of a scenario in parallel processes, resumably, with progress.

Trial ``i`` of a run always gets the stream ``SeedSequence(seed).spawn(i + 1)[i]``, so
its result does not depend on how many workers there are, on which worker ran it, or on
how many trials the run has (asking for more trials later extends a run).

With ``out``, every finished trial is written atomically to ``out/trial_NNNN`` (the
backend's :meth:`TrialLog.save`: a temporary directory moved into place with
``os.replace``) and ``out/manifest.json`` records the scenario hash, backend, hours,
seeds, start-state hashes and code version. A rerun with the same arguments loads the
finished trials and runs only the missing ones; an interrupted run loses at most the
trials that were in flight. A directory holding a different run is refused.

Trials that continue from other trials (the vacancy experiments continue from the base
experiment) take ``starts``: ``starts[i]`` is the ``end_state`` of the base trial with
the same index ``i``.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched._io import write_json
from tavc_sched._provenance import code_version
from tavc_sched._rng import as_seed_sequence, child_seeds, seed_record
from tavc_sched.simulation._validate import check_count, check_seed
from tavc_sched.simulation.batch._interrupt import (
    ignore_sigint,
    sigint_blocked,
    sigint_deferred,
    sigint_ignored,
    stop_pool,
)
from tavc_sched.simulation.limits import trial_horizon_s, trial_hours

__all__ = [
    "run_trials",
    "trial_seeds",
    "scenario_hash",
    "load_run",
    "make_executor",
    "shared_executor",
    "Progress",
    "MANIFEST",
]

#: Name of the manifest file in an output directory.
MANIFEST = "manifest.json"
_FORMAT = 1


def trial_seeds(seed: int | np.random.SeedSequence | None, trials: int) -> list[np.random.SeedSequence]:
    """Independent per-trial streams ``SeedSequence(seed).spawn(trials)``.

    Trial ``i``'s stream is the same whatever ``trials`` is (spawn keys are indices).

    Examples
    --------
    >>> a, b = trial_seeds(7, 2), trial_seeds(7, 3)
    >>> a[1].spawn_key == b[1].spawn_key == (1,)
    True
    """
    return child_seeds(seed, trials)


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)


def scenario_hash(scenario: Any) -> str:
    """SHA-256 of the scenario's normalised mapping (what the run depends on).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> len(scenario_hash(SimpleNamespace(to_mapping=lambda: {"a": 1})))
    64
    """
    mapping = scenario.to_mapping() if hasattr(scenario, "to_mapping") else scenario
    return hashlib.sha256(_canonical(mapping).encode()).hexdigest()


def _state_hash(start: Any) -> str | None:
    if start is None:
        return None
    return hashlib.sha256(_canonical(start).encode()).hexdigest()[:16]


# --------------------------------------------------------------------------------------
# Progress


class Progress:
    """A one-line progress bar: ``label done/total [####....] rate ETA``.

    On a terminal the line is redrawn in place; otherwise a line is printed at most
    every ``interval`` seconds and at the end, so logs stay short.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> p = Progress(2, label="base", stream=out, interval=0.0)
    >>> p.advance(); p.advance(); p.close()
    >>> "2/2" in out.getvalue()
    True
    """

    def __init__(self, total: int, *, done: int = 0, label: str = "trials",
                 stream: TextIO | None = None, interval: float = 2.0) -> None:
        self.total, self.done, self.label = total, done, label
        self.stream = sys.stderr if stream is None else stream
        self.interval = interval
        self._start = time.monotonic()
        self._initial = done
        self._last = -np.inf
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._draw(force=True)

    def _line(self) -> str:
        elapsed = time.monotonic() - self._start
        new = self.done - self._initial
        rate = new / elapsed if elapsed > 0 and new > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f}s" if rate > 0 else "?"
        width = 24
        filled = int(width * self.done / self.total) if self.total else width
        bar = "#" * filled + "." * (width - filled)
        return f"{self.label} {self.done}/{self.total} [{bar}] {rate:.2f} trials/s ETA {eta}"

    def _draw(self, force: bool = False) -> None:
        now = time.monotonic()
        if self._tty:
            self.stream.write("\r" + self._line())
        elif force or now - self._last >= self.interval or self.done == self.total:
            self.stream.write(self._line() + "\n")
        else:
            return
        self._last = now
        self.stream.flush()

    def advance(self, n: int = 1) -> None:
        """Count ``n`` more finished trials."""
        self.done += n
        self._draw()

    def close(self) -> None:
        """Finish the line."""
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()


# --------------------------------------------------------------------------------------
# Workers (top-level so that spawned processes can import them)


@dataclass(frozen=True)
class _Task:
    index: int
    scenario: Any
    backend: str
    seed: np.random.SeedSequence
    hours: float | None
    start: Any
    learner: Any
    out: str | None


def _trial_dir(out: Path | str, index: int) -> Path:
    return Path(out) / f"trial_{index:04d}"


def _run_task(task: _Task) -> tuple[int, Any]:
    from tavc_sched.simulation.backends import get_backend

    backend = get_backend(task.backend)
    kwargs: dict[str, Any] = {"hours": task.hours}
    if task.start is not None:
        kwargs["starts"] = [task.start]
    if task.learner is not None:
        kwargs["learner"] = task.learner
    [log] = backend.run_seeds(task.scenario, [task.seed], **kwargs)
    if task.out is not None:
        # Atomic (temp dir + os.replace); a copy another run has just put there is kept.
        log.save(_trial_dir(task.out, task.index), replace=False)
    return task.index, log


class _Pool(ProcessPoolExecutor):
    """A process pool whose workers never take the Ctrl-C meant for this process.

    Workers are started with ``spawn``, so they hold no state inherited from the parent
    (threads, open files, random state) and behave the same on every platform. They are
    started inside :meth:`submit` (one per submission until the pool is full), which
    therefore holds SIGINT back while it runs (:func:`._interrupt.sigint_blocked`): a
    worker inherits the blocked signal, so a Ctrl-C sent to the whole process group
    (what a terminal does) during its start-up does not reach it; once started it
    ignores SIGINT (:func:`._interrupt.ignore_sigint`). Only this process decides, and
    it stops the workers (:func:`._interrupt.stop_pool`).
    """

    def __init__(self, workers: int) -> None:
        super().__init__(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                         initializer=ignore_sigint)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        with sigint_blocked():
            return super().submit(fn, *args, **kwargs)


def make_executor(jobs: int | None = None) -> Executor | None:
    """A process pool of ``jobs`` workers (default: all cores); ``None`` for ``jobs=1``.

    Workers are started with ``spawn`` and never take a Ctrl-C (see :class:`_Pool`);
    stop the pool with :func:`~tavc_sched.simulation.batch._interrupt.stop_pool` to end
    running work at once.

    Examples
    --------
    >>> make_executor(1) is None
    True
    """
    jobs = _jobs(jobs)
    if jobs == 1:
        return None
    return _Pool(jobs)


_SHARED: dict[int, ProcessPoolExecutor] = {}

#: How often a run waiting on its workers looks for a Ctrl-C (seconds).
_POLL_S = 0.1


def shared_executor(jobs: int | None = None) -> Executor | None:
    """One process pool of ``jobs`` workers per process, kept for every later run.

    Starting spawned workers costs seconds (each imports numpy, pandas and numba and
    loads the compiled kernels), far more than a run of the queueing backend, so the
    runs of one process (``tavc reproduce`` runs dozens) share one pool. It is shut
    down when the interpreter exits; a pool whose worker died is replaced. ``None`` for
    ``jobs=1``.

    Examples
    --------
    >>> shared_executor(1) is None
    True
    """
    n = _jobs(jobs)
    if n == 1:
        return None
    pool = _SHARED.get(n)
    if pool is None or getattr(pool, "_broken", False) or getattr(pool, "_shutdown_thread", False):
        pool = _SHARED[n] = _Pool(n)
    return pool


def stop_shared() -> None:
    """Stop every :func:`shared_executor` pool now (its workers terminated and joined).

    What the ``tavc`` console script does once its command has returned: left to the
    interpreter's exit, a pool ends its workers by asking each to exit and waiting while
    each one shuts its own interpreter down (about half a second), a time in which the
    command has printed its output but has not ended. The next run starts a fresh pool.

    Examples
    --------
    >>> stop_shared()
    >>> _SHARED
    {}
    """
    while _SHARED:
        _, pool = _SHARED.popitem()
        stop_pool(pool)


#: With the default ``jobs``, queueing runs of at most this many trial-hours run in this
#: process: a queueing trial takes milliseconds (about 0.5 ms per simulated hour plus
#: ~10 ms to store it), less than handing it to a worker, and far less than starting
#: the workers (seconds).
IN_PROCESS_TRIAL_HOURS = 100.0


def _in_process(jobs: int | None, backend: str, scenario: Any, hours: float | None,
                pending: int) -> bool:
    """Whether the default-``jobs`` run of ``pending`` trials is cheaper in this process.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> sc = SimpleNamespace(hours=10.0)
    >>> _in_process(None, "queueing", sc, 4.0, 5), _in_process(None, "queueing", sc, None, 20)
    (True, False)
    >>> _in_process(2, "queueing", sc, 4.0, 5), _in_process(None, "spatial", sc, 4.0, 5)
    (False, False)
    """
    if jobs is not None or backend != "queueing":
        return False
    trial_hours = float(hours) if hours is not None else float(getattr(scenario, "hours", np.inf))
    return pending * trial_hours <= IN_PROCESS_TRIAL_HOURS


def _abandon(pool: Executor, futures: set[Future]) -> None:
    """Stop the work of an interrupted or failed run.

    Trials still in flight would run on for nobody: a shared pool is stopped (its
    workers terminated and joined, :func:`~._interrupt.stop_pool`) and the next run
    starts a fresh one; in a pool of the caller's only this run's pending trials are
    cancelled (the pool is the caller's).
    """
    for n, p in list(_SHARED.items()):
        if p is pool:
            del _SHARED[n]
            stop_pool(p)
            return
    for fut in futures:
        fut.cancel()


def _jobs(jobs: int | None) -> int:
    if jobs is None or jobs == 0:
        return max(1, os.cpu_count() or 1)
    if jobs < 0:
        raise ModelError(f"jobs must be positive, got {jobs}", key="jobs")
    return int(jobs)


# --------------------------------------------------------------------------------------
# Manifest


def _manifest_head(scenario: Any, backend: str, hours: float | None, seed: Any,
                   depends_on: str | None, learner: Any) -> dict[str, Any]:
    root = as_seed_sequence(seed)
    return {
        "format": _FORMAT,
        "scenario": getattr(scenario, "name", None),
        "scenario_hash": scenario_hash(scenario),
        "backend": backend,
        "hours": hours,
        "seed": seed_record(root),
        "depends_on": depends_on,
        "learner": None if learner is None else repr(learner),
    }


_IDENTITY = ("format", "scenario_hash", "backend", "hours", "seed", "learner")


def _write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    # Rewritten as trials finish: compact (the C encoder; indent would take the pure
    # Python one) and without fsync (an index of atomic trial folders, not the data).
    write_json(path, data, sort_keys=True, separators=(",", ":"), durable=False)


#: The manifest is rewritten at most this often while trials finish (seconds), and when
#: the run ends or is interrupted. Replacing a file ext4 has just written waits for its
#: data under write load (12 ms a time while a reproduce stores its trials), so once per
#: trial cost a reproduce 16 s. A trial folder whose record a killed run had not yet
#: written is still a finished trial; a rerun loads it without its start-state check.
MANIFEST_EVERY_S = 0.5


def _open_manifest(out: Path, head: dict[str, Any]) -> dict[str, Any]:
    path = out / MANIFEST
    if path.is_file():
        with open(path, encoding="utf-8") as fh:
            try:
                old = json.load(fh)
            except json.JSONDecodeError as exc:
                raise ModelError(f"manifest is not valid JSON ({exc})", file=str(path)) from None
        for key in _IDENTITY:
            if old.get(key) != head.get(key):
                raise ModelError(
                    f"this directory holds a different run ({key}: {old.get(key)!r} here, "
                    f"{head.get(key)!r} requested); use another output directory or delete it",
                    file=str(path), key=key,
                )
        old.setdefault("trials", {})
        return old
    return {**head, "code_version": code_version(), "trials": {}}


def _clean_temporaries(out: Path) -> None:
    # Left behind by a process killed while saving; never a finished trial. A live
    # process's (another run writing to the same store) is in use: left alone.
    from tavc_sched.simulation.trial.log import temporary_owner

    for stale in out.glob(".trial_*"):
        owner = temporary_owner(stale)
        if owner is not None and owner != os.getpid() and _alive(owner):
            continue
        shutil.rmtree(stale, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    return True


def load_run(out: str | os.PathLike[str], trials: int | None = None) -> list[Any]:
    """Load the finished trials of an output directory, in trial order.

    Raises ``ModelError`` if a trial below ``trials`` is missing.
    """
    from tavc_sched.simulation.trial.log import TrialLog

    out = Path(out)
    found = sorted(p for p in out.glob("trial_[0-9][0-9][0-9][0-9]") if p.is_dir())
    if trials is None:
        trials = len(found)
    logs = []
    for i in range(trials):
        path = _trial_dir(out, i)
        if not path.is_dir():
            raise ModelError(f"trial {i} has not finished", file=str(path))
        logs.append(TrialLog.load(path))
    return logs


# --------------------------------------------------------------------------------------
# The runner


def _checked_arguments(scenario: Any, trials: Any, seed: Any, hours: Any, jobs: Any,
                       progress: Any, on_trial: Any, starts: Any) -> tuple[int, Any, Any]:
    """:func:`run_trials`'s arguments checked before any trial starts: ``(trials, seed,
    hours)``."""
    trials = check_count(trials, "trials")
    seed = check_seed(seed)
    if hours is not None:
        hours = trial_hours(hours)
    if hasattr(scenario, "robots") and hasattr(scenario, "events"):
        trial_horizon_s(scenario, hours)  # too large a trial is refused before any starts
    if jobs is not None:
        check_count(jobs, "jobs")
    if not (isinstance(progress, bool) or callable(getattr(progress, "write", None))):
        raise TypeError(f"progress: expected True, False or a text stream, got "
                        f"{type(progress).__name__} {progress!r}")
    if on_trial is not None and not callable(on_trial):
        raise TypeError(f"on_trial: expected a function on_trial(index, log), got "
                        f"{type(on_trial).__name__}")
    if starts is not None and len(starts) < trials:
        raise ModelError(f"need a start state for each of {trials} trials, got {len(starts)}",
                         key="starts")
    return trials, seed, hours


def _stored_trials(out_path: Path, manifest: dict[str, Any], seeds: Sequence[Any],
                   starts: Sequence[Any] | None) -> dict[int, Any]:
    """The trials a store already holds (a resumed run), checked against their starts;
    the manifest records any a killed run finished without recording."""
    from tavc_sched.simulation.trial.log import TrialLog

    results: dict[int, Any] = {}
    for i in range(len(seeds)):
        path = _trial_dir(out_path, i)
        if not path.is_dir():
            continue
        record = manifest["trials"].get(str(i))
        want = _state_hash(None if starts is None else starts[i])
        if record is not None and record.get("start_hash") != want:
            raise ModelError(
                f"trial {i} was run from a different start state; use another output "
                "directory or delete it", file=str(path), key="starts")
        results[i] = TrialLog.load(path)
        if record is None:
            # Finished by a run killed before it wrote the record (the manifest is
            # written at most every MANIFEST_EVERY_S): it ran in this directory, whose
            # head matched, so from these starts; recorded now, checked from now on.
            manifest["trials"][str(i)] = {"seed": seed_record(seeds[i]), "start_hash": want}
    _write_json_atomic(out_path / MANIFEST, manifest)
    return results


class _Finished:
    """What :func:`run_trials` does with each finished trial: keep it, record it in the
    manifest (written at most every :data:`MANIFEST_EVERY_S`), advance the bar, tell
    ``on_trial``."""

    def __init__(self, results: dict[int, Any], out_path: Path | None,
                 manifest: dict[str, Any] | None, seeds: Sequence[Any],
                 starts: Sequence[Any] | None, bar: Progress | None,
                 on_trial: Callable[[int, Any], None] | None) -> None:
        self.results, self.out_path, self.manifest = results, out_path, manifest
        self.seeds, self.starts, self.bar, self.on_trial = seeds, starts, bar, on_trial
        self.written_at, self.all_written = time.monotonic(), True

    def save_manifest(self, *, now: bool) -> None:
        if self.manifest is None or self.out_path is None or self.all_written:
            return
        if now or time.monotonic() - self.written_at >= MANIFEST_EVERY_S:
            _write_json_atomic(self.out_path / MANIFEST, self.manifest)
            self.written_at, self.all_written = time.monotonic(), True

    def __call__(self, index: int, log: Any) -> None:
        self.results[index] = log
        if self.manifest is not None:
            self.manifest["trials"][str(index)] = {
                "seed": seed_record(self.seeds[index]),
                "start_hash": _state_hash(None if self.starts is None else self.starts[index]),
            }
            self.all_written = False
            self.save_manifest(now=False)
        if self.bar is not None:
            self.bar.advance()
        if self.on_trial is not None:
            self.on_trial(index, log)


def _run_in_pool(pool: Executor, pending: Sequence[_Task],
                 finished: Callable[[int, Any], None]) -> None:
    """Run ``pending`` on ``pool``, handing each finished trial to ``finished`` (in
    index order within each batch that completes together)."""
    futures: set[Future] = set()
    # Ctrl-C is taken between waits, never inside the pool's locks (see
    # sigint_deferred: an interrupted wait can deadlock the pool's shutdown).
    with sigint_deferred() as ctrl_c:
        try:
            for task in pending:
                futures.add(pool.submit(_run_task, task))
                ctrl_c.check()
            while futures:
                done, futures = wait(futures, timeout=_POLL_S, return_when=FIRST_COMPLETED)
                ctrl_c.check()
                for fut in sorted(done, key=lambda f: f.result()[0]):
                    finished(*fut.result())
        except BaseException:
            with sigint_ignored():  # a second Ctrl-C must not cut the clean-up short
                _abandon(pool, futures)
            raise


def run_trials(
    scenario: Any,
    trials: int,
    *,
    seed: int | np.random.SeedSequence | None = None,
    backend: str = "queueing",
    hours: float | None = None,
    starts: Sequence[Any] | None = None,
    learner: Any = None,
    jobs: int | None = None,
    out: str | os.PathLike[str] | None = None,
    depends_on: str | None = None,
    progress: bool | TextIO = True,
    label: str | None = None,
    executor: Executor | None = None,
    on_trial: Callable[[int, Any], None] | None = None,
) -> list[Any]:
    """Run ``trials`` trials of ``scenario`` and return their logs in trial order.

    Parameters
    ----------
    scenario
        A :class:`~tavc_sched.simulation.scenario.Scenario`.
    trials
        Number of trials.
    seed
        Root seed; default the scenario's ``seed``. Trial ``i`` uses stream ``i``.
    backend
        ``"queueing"`` or ``"spatial"`` (``backends.get_backend``).
    hours
        Trial length override (default the scenario's ``hours``).
    starts
        Per-trial end states to continue from (``starts[i]`` for trial ``i``).
    learner
        Learner override passed to the backend.
    jobs
        Worker processes; default all cores (short queueing runs, at most
        :data:`IN_PROCESS_TRIAL_HOURS` trial-hours, then run in this process); ``1`` runs
        in this process.
    out
        Output directory for resumable runs (``None``: keep results in memory only).
    depends_on
        Free text recorded in the manifest (which run ``starts`` came from).
    progress
        ``True`` for a progress line on stderr, ``False`` for none, or a stream.
    executor
        An existing pool to use (then ``jobs`` is ignored); default the process's
        :func:`shared_executor` of ``jobs`` workers, so several runs share one set of
        worker processes.
    on_trial
        Called as ``on_trial(index, log)`` when a trial finishes (in trial completion order).

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> logs = run_trials(sc, trials=2, seed=1, hours=0.2, jobs=1, progress=False)
    >>> [len(log.robots) for log in logs]
    [2, 2]
    """
    trials, seed, hours = _checked_arguments(scenario, trials, seed, hours, jobs, progress,
                                             on_trial, starts)
    if seed is None:
        seed = getattr(scenario, "seed", None)
    seeds = trial_seeds(seed, trials)
    results: dict[int, Any] = {}
    out_path = Path(out) if out is not None else None
    manifest: dict[str, Any] | None = None

    if out_path is not None:
        out_path.mkdir(parents=True, exist_ok=True)
        head = _manifest_head(scenario, backend, hours, seed, depends_on, learner)
        manifest = _open_manifest(out_path, head)
        _clean_temporaries(out_path)
        results = _stored_trials(out_path, manifest, seeds, starts)

    pending = [
        _Task(i, scenario, backend, seeds[i], hours, None if starts is None else starts[i],
              learner, None if out_path is None else str(out_path))
        for i in range(trials) if i not in results
    ]
    stream = None if progress is True else (progress or None)
    bar = (
        Progress(trials, done=len(results), label=label or getattr(scenario, "name", "trials"),
                 stream=stream)
        if progress is not False and pending else None
    )

    finished = _Finished(results, out_path, manifest, seeds, starts, bar, on_trial)
    try:
        pool = executor
        if pool is None and len(pending) > 1 and not _in_process(jobs, backend, scenario, hours,
                                                                  len(pending)):
            pool = shared_executor(jobs)
        if pool is None:
            for task in pending:
                finished(*_run_task(task))
        else:
            _run_in_pool(pool, pending, finished)
    finally:
        finished.save_manifest(now=True)
        if bar is not None:
            bar.close()
    return [results[i] for i in range(trials)]

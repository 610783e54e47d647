"""Exact discrete-event simulation of the queueing interference model: one trial.

The network and its semantics are fixed by :mod:`tavc_sched.simulation.theory.queueing_model`:
a traversal of circuit ``k`` is leg (last sink -> source_k), FCFS single-server service
at source_k, leg (source_k -> sink_k), FCFS service at sink_k. While ``n`` robots are on
the same directed leg each progresses at rate ``1 / (base * (1 + beta (n - 1)))``.

:func:`simulate` prepares a trial (random streams, robots from the scenario or from an
``end_state``, the learner) and hands it to the one event loop, the compiled kernel of
:mod:`~tavc_sched.simulation.backends.queueing.kernel`, which says how the rate semantics is
simulated exactly (virtual leg clocks). A learner that opts in (``kernel_kind()``,
``to_arrays()``, ``from_arrays()``: the built-in ``q``, ``random`` and ``fixed``) has its
decisions taken in the kernel; any other is called in Python at each decision, inside
the same loop. ``tests/reference_engine.py`` keeps the pure-Python loop the
pinned trial-log hashes were first computed with, as the oracle the kernel is checked
against.

Random times are drawn in blocks of unit-mean variates (``QueueingParams.sample(1.0,
...)``) and scaled by each mean, which is exact because all four distributions are
scale families. The learner has its own random stream (spawned from the trial seed), so
changing the learner leaves the timing draws' stream unchanged.

A robot that is removed leaves its leg, queue or server at once (the next robot in the
queue starts service) and its learner state is dropped. A trial continued from an
``end_state`` restores robots, Q-tables and positions: a robot whose last visit was a
source resumes the leg to that circuit's sink (its traversal clock keeps running); any
other robot makes a fresh decision at its last sink.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from tavc_sched._rng import RngLike
from tavc_sched.simulation._validate import check_seeds
from tavc_sched.simulation.backends import renamed_run_seeds
from tavc_sched.simulation.limits import trial_horizon_s
from tavc_sched.simulation.scenario import LearnerSpec, Scenario
from tavc_sched.simulation.trial.core import TrialCore
from tavc_sched.simulation.trial.log import TrialLog
from tavc_sched.simulation.trial.rules import breakdown_candidates, check_starts, trial_streams

__all__ = ["simulate", "run_seeds", "trial_streams", "check_starts", "breakdown_candidates"]



def simulate(
    scenario: Scenario,
    seed: RngLike,
    *,
    hours: float | None = None,
    start: Mapping[str, Any] | None = None,
    learner: LearnerSpec | None = None,
    fast: bool = True,
) -> TrialLog:
    """Simulate one trial of ``scenario`` with the queueing backend.

    The event loop is the compiled kernel of :mod:`~tavc_sched.simulation.backends.queueing.kernel`
    whatever the learner. A built-in learner that names its rule (``kernel_kind()``,
    see ``docs/architecture.md``) has its decisions taken in the kernel too; any other
    learner (WoLF-PHC, a plug-in, a subclass that changes ``choose``) is asked in Python
    at each decision, with the same loop around it.

    Parameters
    ----------
    scenario
        The scenario (circuits, robots, learner, events, ``[queueing]``).
    seed
        Trial seed (int or ``SeedSequence``); see :func:`trial_streams`.
    hours
        Trial length; default ``scenario.hours``.
    start
        ``end_state`` of an earlier trial to continue from: its robots (ids, Q-tables,
        positions) replace ``scenario.robots``; circuit values are the scenario's.
    learner
        Learner spec replacing ``scenario.learner``.
    fast
        ``False``: every decision is made by the learner object in Python, even one the
        kernel could take (the log is bit-identical; the reference of the pinned hashes
        in ``tests/simulation/backends/queueing/test_engine_identity.py``).

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 100.0, "source": [1, 1], "sink": [6, 1]}],
    ...     "robots": {"count": 1, "speed": 0.5},
    ...     "queueing": {"distribution": "deterministic",
    ...                  "service": {"a": {"source": 2.0, "sink": 2.0}}}})
    >>> log = simulate(sc, 1, hours=0.01)     # legs 4 m / 0.5 m/s = 8 s, services 1 s
    >>> float(log.traversals["duration_s"].iloc[1])   # 8 + 1 + 8 + 1
    18.0
    """
    # Imported here: numba loads only when a trial needs it (CLI start-up time).
    from tavc_sched.simulation.backends.queueing.kernel import QueueingStepper

    core = TrialCore(scenario, seed, horizon=trial_horizon_s(scenario, hours, start),
                     start=start, learner=learner)
    stepper = QueueingStepper(core, python_decisions=not fast)
    core.run(stepper)
    return core.log(stepper, now=core.horizon)


def run_seeds(
    scenario: Scenario,
    seeds: Sequence[RngLike],
    *,
    hours: float | None = None,
    starts: Sequence[Mapping[str, Any] | None] | None = None,
    learner: LearnerSpec | None = None,
) -> list[TrialLog]:
    """Run one trial per seed (the backend protocol of ``docs/architecture.md``).

    ``starts[i]`` (optional) is the ``end_state`` trial ``i`` continues from.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> logs = run_seeds(sc, [1, 2], hours=0.5)
    >>> [len(log.robots) for log in logs]
    [2, 2]
    """
    seeds = check_seeds(seeds)
    check_starts(seeds, starts)
    return [
        simulate(scenario, s, hours=hours, start=None if starts is None else starts[i], learner=learner)
        for i, s in enumerate(seeds)
    ]


#: The protocol's function under its name before there was one ``run_trials`` (warns).
run_trials = renamed_run_seeds(run_seeds)

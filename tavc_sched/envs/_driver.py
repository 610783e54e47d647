"""The trial core paused at every decision: what the environments step.

:class:`TrialDriver` builds a trial exactly as the backends' ``simulate`` does (a
:class:`~tavc_sched.simulation.trial.core.TrialCore` around the backend's stepper) and
runs it with the core's own loop, :meth:`TrialCore.run`. Only the decisions are taken
out of it: the stepper is wrapped in a :class:`_Pausing` stepper whose ``advance``
answers ``DONE`` when the real stepper stops with ``DECIDE``, keeping that stop. So
``core.run`` returns at each decision; the environment chooses, calls
:meth:`TrialDriver.dispatch`, and ``core.run`` goes on. Every other stop (an observed
traversal, an external event, a held breakdown, a Q-table snapshot, an input error) is
handled by the core's own code: there is one set of trial rules, not a second simulator.

The queueing stepper is built with ``python_decisions=True``: the kernel hands every
decision to Python (its fast path would decide inside numba, out of the agents' reach).

The core's learner. In ``simulate`` the learner both decides and stands for the robots
in the trial's rules: the breakdown rule reads its greedy policies (``dedicated_circuit``),
the Q-table snapshots and the end state read its tables. Here the agents decide, and the
core's learner is an :class:`AgentsLearner`: with ``inner=None`` a bare roster (no
greedy policy, no tables: a breakdown on a circuit takes a robot whose last target was
on it), else a toolkit learner that runs alongside, observing every traversal as it
would in ``simulate`` (the policies of :mod:`tavc_sched.envs.policies` decide with it).

Examples
--------
>>> from tavc_sched.simulation.scenario import Scenario
>>> sc = Scenario.from_mapping({
...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
...     "robots": {"count": 2, "speed": 0.25}})
>>> drv = TrialDriver(sc, 1, hours=0.1)
>>> stop = drv.next_decision()
>>> (stop.robot, stop.state, stop.now)
(0, -1, 0.0)
>>> drv.dispatch(0, 0); drv.next_decision().robot
1
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike
from tavc_sched.simulation.learners import LearnerSpec, observe_in
from tavc_sched.simulation.limits import trial_horizon_s
from tavc_sched.simulation.trial.core import DECIDE, DONE, OBSERVE, REMOVED, Stop, TrialCore
from tavc_sched.simulation.trial.log import TrialLog

__all__ = ["BACKENDS", "AgentsLearner", "TrialDriver"]

#: The backends an environment can run on.
BACKENDS = ("queueing", "spatial")


class AgentsLearner:
    """The core's learner when agents decide: the roster, and optionally a toolkit learner.

    Parameters
    ----------
    inner
        A toolkit learner observing every traversal (its tables serve the breakdown
        rule, the snapshots and the end state), or ``None``: a bare roster.
    opaque
        Robots whose policy the trial rules must not read from ``inner`` (a robot that
        learns outside the toolkit, as in :func:`~tavc_sched.envs.single_robot_env`).

    Examples
    --------
    >>> lrn = AgentsLearner(None)
    >>> lrn.add_robot(0); lrn.greedy(0, 1) is None, lrn.q_tables(), lrn.robot_state(0)
    (True, None, {'kind': 'agent'})
    """

    def __init__(self, inner: Any = None, opaque: frozenset[int] = frozenset()) -> None:
        self.inner, self.opaque = inner, opaque

    def choose(self, robot: int, state: int) -> int:
        raise RuntimeError("an environment's agents decide; the trial never asks its learner")

    def observe(self, robot: int, state: int, action: int, reward: float,
                next_state: int) -> None:
        if self.inner is not None:
            self.inner.observe(robot, state, action, reward, next_state)

    def add_robot(self, robot: int, state: Mapping[str, Any] | None = None) -> None:
        if self.inner is not None:
            self.inner.add_robot(robot, state)

    def remove_robot(self, robot: int) -> None:
        if self.inner is not None:
            self.inner.remove_robot(robot)

    def q_tables(self) -> Any:
        return None if self.inner is None else self.inner.q_tables()

    def robot_state(self, robot: int) -> dict[str, Any]:
        return {"kind": "agent"} if self.inner is None else self.inner.robot_state(robot)

    def greedy(self, robot: int, state: int) -> int | None:
        """The inner learner's greedy circuit, or ``None`` (no policy the rules can read)."""
        g = getattr(self.inner, "greedy", None)
        return None if g is None or robot in self.opaque else g(robot, state)


class _Pausing:
    """A stepper that pauses the core's loop at each decision (see the module docstring)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.decision: Stop | None = None
        self.horizon_stop: Stop | None = None
        #: What happened since the env last looked: (robot, state, circuit, reward, now),
        #: robots removed, robots added.
        self.observed: list[tuple[int, int, int, float, float]] = []
        self.removed: list[int] = []
        self.added: list[int] = []

    def advance(self, until: float) -> Stop:
        stop = self.inner.advance(until)
        kind = stop.kind
        if kind == DECIDE:
            self.decision = stop
            return Stop(DONE, stop.now)
        if kind == OBSERVE:
            self.observed.append((stop.robot, stop.state, stop.circuit, stop.reward, stop.now))
        elif kind == REMOVED:
            self.removed.append(stop.robot)
        elif kind == DONE:
            self.horizon_stop = stop
        return stop

    def add(self, robot: int, circuit: int, speed: float, now: float) -> None:
        self.added.append(robot)
        self.inner.add(robot, circuit, speed, now)

    def remove(self, robot: int) -> None:
        self.removed.append(robot)
        self.inner.remove(robot)

    def set_value(self, circuit: int, value: float) -> None:
        self.inner.set_value(circuit, value)

    def hold_breakdown(self, circuit: int, now: float) -> None:
        self.inner.hold_breakdown(circuit, now)

    def ask(self, robot: int) -> None:
        self.inner.ask(robot)

    def dispatch(self, robot: int, circuit: int) -> None:
        self.inner.dispatch(robot, circuit)

    def last_circuit(self, robot: int) -> int:
        return self.inner.last_circuit(robot)

    def pick(self, n: int) -> int:
        return self.inner.pick(n)

    def columns(self) -> dict[str, Any]:
        return self.inner.columns()


class TrialDriver:
    """One trial, run by the trial core and paused at each decision.

    Parameters
    ----------
    scenario
        The scenario.
    seed
        The trial seed (as for ``simulate``).
    backend
        ``"queueing"`` or ``"spatial"``.
    hours
        The trial's length (default the scenario's).
    start
        An ``end_state`` to continue from.
    learner
        ``None`` (a bare roster), or a :class:`LearnerSpec` for the toolkit learner that
        runs alongside (``scenario.learner`` to run the scenario's).
    opaque
        Robots the inner learner does not speak for (see :class:`AgentsLearner`).
    """

    def __init__(self, scenario: Any, seed: RngLike, *, backend: str = "queueing",
                 hours: float | None = None, start: Mapping[str, Any] | None = None,
                 learner: LearnerSpec | None = None,
                 opaque: frozenset[int] = frozenset()) -> None:
        if backend not in BACKENDS:
            raise ModelError(f"expected one of {', '.join(BACKENDS)}, got {backend!r}",
                             key="backend")
        self.backend = backend
        core = TrialCore(scenario, seed, horizon=trial_horizon_s(scenario, hours, start),
                         start=start, learner=learner)
        core.lrn = AgentsLearner(core.lrn if learner is not None else None, opaque)
        core.observe = observe_in(core.lrn, scenario.file)
        self.core = core
        if backend == "queueing":
            from tavc_sched.simulation.backends.queueing.kernel import QueueingStepper

            stepper: Any = QueueingStepper(core, python_decisions=True)
        else:
            from tavc_sched.simulation.backends.spatial.backend import SpatialStepper

            stepper = SpatialStepper(core)
        self.stepper = stepper
        self.pausing = _Pausing(stepper)
        self.now = 0.0
        self.done = False
        self._finished = False

    @property
    def learner(self) -> Any:
        """The toolkit learner running alongside, or ``None``."""
        return self.core.lrn.inner

    def next_decision(self) -> Stop | None:
        """Run the core to the next decision (its ``DECIDE`` stop), or ``None`` at the end."""
        if self.done:
            return None
        p = self.pausing
        p.decision = None
        self.core.run(p)
        stop = p.decision
        if stop is None:
            self.done = True
            self.now = self.core.horizon
            return None
        self.now = stop.now
        return stop

    def dispatch(self, robot: int, circuit: int) -> None:
        """Send ``robot`` (whose decision is due) on a traversal of ``circuit``."""
        self.stepper.dispatch(robot, circuit)

    def log(self) -> TrialLog:
        """The trial log so far (complete once :meth:`next_decision` returned ``None``).

        As the backends' ``simulate`` builds it; the spatial one records the last
        Q-table snapshot when it finishes (``SpatialTrial.finish``), so this does too.
        """
        if self.backend == "queueing":
            return self.core.log(self.stepper, now=self.now)
        if not self._finished:
            self._finished = True
            self.core.snapshot(self.now)
        return self.core.log(self.stepper, now=self.now, backend="spatial",
                             meta_extra={"spatial": self.stepper.params.to_mapping()})

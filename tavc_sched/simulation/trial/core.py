"""The trial core: the rules of a trial, written once for every backend.

A trial is robots choosing circuits, traversing them and learning from each traversal,
while external events change values, take robots away and bring new ones. What differs
between the backends is only how robots move and are served: the queueing backend's
exact interference network, the spatial backend's 2-D arena. So a backend implements a
:class:`Stepper` (motion and service) and :class:`TrialCore` owns everything else:

* the roster (ids, names, speeds, groups, when each robot came and went; ids are never
  reused, a continuation keeps its robots' ids and numbers new ones from ``next_robot``);
* the learner and its calls, in order: ``observe`` when a traversal ends, ``choose`` when
  the stepper asks for a decision;
* the external events (one rule for values, named removals, breakdowns, additions:
  :func:`~tavc_sched.simulation.trial.rules.breakdown_candidates`) and their log rows;
* the Q-table snapshot rows;
* the one typed end state it starts from (:func:`~tavc_sched.simulation.trial.rules.parse_end_state`)
  and the :class:`~tavc_sched.simulation.trial.log.TrialLog` it ends with.

The loop, in the spirit of SimPy's core: the stepper runs until Python is needed and
says why in a :class:`Stop`; the core acts on it (calling the stepper back) and asks
again, until the stop is ``DONE``. A stepper whose kernel knows the learner's rule (the
queueing backend with the built-in learners, ``learners.KERNEL_KINDS``) takes those
decisions itself and stops only for what it cannot do.

Examples
--------
>>> from tavc_sched.simulation.backends.queueing.engine import simulate
>>> from tavc_sched.simulation.scenario import Scenario
>>> sc = Scenario.from_mapping({
...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
...     "robots": {"count": 2, "speed": 0.25},
...     "events": [{"at_hours": 0.5, "kind": "remove_robot", "robot": "r1"}]})
>>> log = simulate(sc, 1, hours=1.0)       # a TrialCore around the queueing stepper
>>> log.events[["kind", "robot", "detail"]].values.tolist()
[['remove_robot', 0, 'robot=r1']]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple, Protocol

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike
from tavc_sched.simulation.learners import Learner, dedicated_circuit, make_learner, observe_in
from tavc_sched.simulation.trial.log import TrialLog
from tavc_sched.simulation.trial.rules import (
    RobotStart,
    _build_log,
    added_detail,
    breakdown_candidates,
    circuit_removal_detail,
    named_removal_detail,
    new_robot_name,
    parse_end_state,
    pending_removal_detail,
    trial_streams,
    value_detail,
)

__all__ = ["Stop", "Stepper", "TrialCore", "DECIDE", "OBSERVE", "EVENT", "REMOVED",
           "SNAPSHOT", "ZERO_TRAVERSAL", "DONE"]

# Why a stepper stopped (:attr:`Stop.kind`); the meaning of each is on :class:`Stop`.
DECIDE = 0
"""Stop kind: a robot needs a circuit."""
OBSERVE = 1
"""Stop kind: a robot finished a traversal (its reward is in the stop)."""
EVENT = 2
"""Stop kind: one of the scenario's events is due."""
REMOVED = 3
"""Stop kind: a held breakdown took the robot that visited its circuit."""
SNAPSHOT = 4
"""Stop kind: the Q-tables are to be recorded."""
ZERO_TRAVERSAL = 5
"""Stop kind: a traversal took no time (an input error)."""
DONE = 6
"""Stop kind: the horizon, or the time ``advance`` was asked to reach."""


class Stop(NamedTuple):
    """Why a :class:`Stepper` handed control back, and what the core needs to act.

    ``DECIDE``: ``robot`` (in learner state ``state``) needs a circuit.
    ``OBSERVE``: ``robot`` finished a traversal of ``circuit`` from state ``state``
    with ``reward`` (the stepper logged it and moved the robot to state ``circuit``).
    ``EVENT``: the scenario's event number ``index`` is due.
    ``REMOVED``: ``robot`` visited ``circuit``, where a breakdown held since ``since``
    was waiting for it, and the stepper took it out.
    ``SNAPSHOT``: the Q-tables are to be recorded (steppers whose kernel records them
    itself never stop for it). ``ZERO_TRAVERSAL``: a traversal of ``circuit`` took no
    time (an input error). ``DONE``: the horizon (or the ``until`` asked for).
    """

    kind: int
    now: float
    robot: int = -1
    circuit: int = -1
    state: int = -1
    reward: float = 0.0
    index: int = -1
    since: float = 0.0


class Stepper(Protocol):
    """How a backend moves and serves robots; :class:`TrialCore` does the rest.

    A stepper is built as ``Stepper(core, ...)``: it reads the trial's scenario, horizon,
    capacity and initial robots (:attr:`TrialCore.initial`) from the core, and asks for
    the initial decisions itself (a ``DECIDE`` stop or its kernel's own). The contract
    test :func:`~tavc_sched.simulation.contracts.check_stepper` checks an implementation.
    """

    def advance(self, until: float) -> Stop:
        """Run until the core is needed or time ``until`` (then ``DONE``)."""

    def add(self, robot: int, circuit: int, speed: float, now: float) -> None:
        """Robot ``robot`` (new, already in the learner) appears at the sink of ``circuit``."""

    def remove(self, robot: int) -> None:
        """Take ``robot`` out now (it leaves its leg, queue or place at once)."""

    def set_value(self, circuit: int, value: float) -> None:
        """Traversals of ``circuit`` that end from now on are worth ``value``."""

    def hold_breakdown(self, circuit: int, now: float) -> None:
        """A breakdown on ``circuit`` found nobody: remove the next robot to visit it
        (then stop with ``REMOVED``)."""

    def ask(self, robot: int) -> None:
        """``robot`` needs a decision now: stop with ``DECIDE`` next, or take it in the
        kernel if the kernel knows the learner's rule."""

    def dispatch(self, robot: int, circuit: int) -> None:
        """Send ``robot`` on a traversal of ``circuit`` (the answer to ``DECIDE``)."""

    def last_circuit(self, robot: int) -> int:
        """The circuit of ``robot``'s last target (for the breakdown rule)."""

    def pick(self, n: int) -> int:
        """A uniform index below ``n``, from the backend's timing stream."""

    def columns(self) -> dict[str, Any]:
        """The logs the stepper kept: ``visits``, ``traversals``, ``snapshots`` (rows its
        kernel wrote, else empty), and per robot ``state``, ``last``, ``circ``,
        ``tstart`` (see ``trial._build_log``), plus optional ``robot_extra``."""


class TrialCore:
    """One trial's roster, learner, events and snapshots, around a :class:`Stepper`.

    Parameters
    ----------
    scenario
        The scenario (circuits, robots, learner, events).
    seed
        The trial seed; :func:`~tavc_sched.simulation.trial.rules.trial_streams` gives the
        timing stream (:attr:`rng`, the stepper's) and the learner's.
    horizon
        The trial's length in seconds.
    start
        An ``end_state`` to continue from (its robots replace the scenario's).
    learner
        A learner spec replacing the scenario's.
    choose
        ``choose(robot, state) -> circuit`` replacing the learner's choice (the learner
        still observes every traversal; calibration dedicates robots with it).

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> core = TrialCore(sc, 3, horizon=60.0)
    >>> [(r.robot, r.name, r.last_circuit) for r in core.initial], core.next_id
    ([(0, 'r1', 0), (1, 'r2', 0)], 2)
    """

    def __init__(self, scenario: Any, seed: RngLike, *, horizon: float,
                 start: Mapping[str, Any] | None = None, learner: Any = None,
                 choose: Callable[[int, int], int] | None = None) -> None:
        self.scenario, self.seed, self.horizon = scenario, seed, float(horizon)
        self.spec = learner if learner is not None else scenario.learner
        timing_ss, learner_ss = trial_streams(seed)
        self.timing_ss = timing_ss
        self.names = scenario.circuit_names
        self.values = [c.value for c in scenario.circuits]
        self.events: list[tuple[float, str, int, str]] = []
        self.snapshots: list[tuple[float, int, int, int, float]] = []
        #: The replacement of the learner's choice, or ``None`` (a stepper whose kernel
        #: decides must then leave the decisions to the core).
        self.choose = choose
        # The roster: one entry per id (ids are never reused; a gap has name None).
        self.name: list[str | None] = []
        self.speed: list[float] = []
        self.group: list[str | None] = []
        self.added: list[float] = []
        self.removed: list[float] = []
        self.start_circuit: list[int] = []
        self.alive: list[bool] = []
        self.by_name: dict[str, int] = {}
        #: Whether the trial continues an end state (its robots are :attr:`initial`).
        self.continued = start is not None
        if start is None:
            self.initial = [
                RobotStart(robot=rid, name=rs.name, speed=rs.speed, group=rs.group, state=-1,
                           last_circuit=scenario.circuit_index(rs.start or self.names[0]),
                           resume=None, learner=None, pose=None)
                for rid, rs in enumerate(scenario.robots)]
            self.next_id = len(scenario.robots)
        else:
            end = parse_end_state(start, self.names)
            self.initial, self.next_id = list(end.robots), end.next_robot
        self.capacity = self.next_id + sum(ev.kind == "add_robot" for ev in scenario.events)
        for rob in self.initial:
            self._enrol(rob.robot, rob.name, rob.speed, rob.group, 0.0, rob.last_circuit)
        self.lrn: Learner = make_learner(self.spec, len(self.names), [],
                                         np.random.Generator(np.random.PCG64(learner_ss)))
        for rob in self.initial:
            saved = rob.learner
            self.lrn.add_robot(rob.robot, saved if saved is not None
                               and saved.get("kind") == self.spec.kind else None)
        self.observe = observe_in(self.lrn, scenario.file)  # stops on a non-finite Q

    def _enrol(self, rid: int, name: str, speed: float, group: str | None, now: float,
               circuit: int) -> None:
        while len(self.name) <= rid:
            for column, default in ((self.name, None), (self.speed, 1.0), (self.group, None),
                                    (self.added, now), (self.removed, math.nan),
                                    (self.start_circuit, 0), (self.alive, False)):
                column.append(default)
        self.name[rid], self.speed[rid], self.group[rid] = name, float(speed), group
        self.added[rid], self.start_circuit[rid], self.alive[rid] = now, int(circuit), True
        self.by_name[name] = rid

    # -- the loop ------------------------------------------------------------------------
    def run(self, stepper: Stepper, until: float | None = None) -> None:
        """Drive ``stepper`` to ``until`` (default the horizon), acting on each stop."""
        until = self.horizon if until is None else until
        while True:
            stop = stepper.advance(until)
            kind = stop.kind
            if kind == DONE:
                return
            if kind == OBSERVE:
                self.observe(stop.robot, stop.state, stop.circuit, stop.reward, stop.circuit)
            elif kind == DECIDE:
                k = (self.lrn.choose(stop.robot, stop.state) if self.choose is None
                     else self.choose(stop.robot, stop.state))
                stepper.dispatch(stop.robot, k)
            elif kind == EVENT:
                self.apply_event(stepper, stop.index, stop.now)
            elif kind == REMOVED:
                self._removed(stop.robot, stop.now,
                              pending_removal_detail(self.names[stop.circuit], stop.since))
            elif kind == SNAPSHOT:
                self.snapshot(stop.now)
            elif kind == ZERO_TRAVERSAL:
                raise ModelError(
                    f"circuit {self.names[stop.circuit]!r} has a zero-length traversal; give "
                    "it positive leg lengths or service times", file=self.scenario.file,
                    key="queueing.service")
            else:
                raise ValueError(f"unknown stop kind {kind!r}")

    def _removed(self, rid: int, now: float, detail: str) -> None:
        self.alive[rid] = False
        self.removed[rid] = now
        self.lrn.remove_robot(rid)
        self.events.append((now, "remove_robot", rid, detail))

    # -- external events: one rule for every backend --------------------------------------
    def apply_event(self, stepper: Stepper, index: int, now: float) -> None:
        """Apply the scenario's event ``index`` at ``now`` (log row, roster, learner)."""
        sc = self.scenario
        ev = sc.events[index]
        if ev.kind == "set_value":
            k = sc.circuit_index(ev.circuit)
            self.values[k] = float(ev.value)
            stepper.set_value(k, float(ev.value))
            self.events.append((now, ev.kind, -1, value_detail(ev)))
        elif ev.kind == "remove_robot":
            self._breakdown(stepper, ev, now)
        else:
            self._add(stepper, ev, now)

    def _breakdown(self, stepper: Stepper, ev: Any, now: float) -> None:
        if ev.robot is not None:
            # Names are unique: the robot is named, nothing is drawn.
            r = self.by_name.get(ev.robot, -1)
            present = r >= 0 and self.alive[r]
            detail = named_removal_detail(ev, present=present)
            if not present:
                self.events.append((now, ev.kind, -1, detail))
                return
        else:
            k = self.scenario.circuit_index(ev.circuit)
            alive = [i for i in range(len(self.name)) if self.alive[i]]
            cands, rule = breakdown_candidates(
                alive, k, lambda i: dedicated_circuit(self.lrn, i, len(self.names)),
                stepper.last_circuit)
            detail = circuit_removal_detail(ev, rule)
            if not cands:
                # Nobody serves the circuit now: the next robot to visit it breaks down.
                stepper.hold_breakdown(k, now)
                self.events.append((now, ev.kind, -1, detail))
                return
            r = cands[stepper.pick(len(cands))]
        stepper.remove(r)
        self._removed(r, now, detail)

    def _add(self, stepper: Stepper, ev: Any, now: float) -> None:
        rid = self.next_id
        self.next_id += 1
        name = new_robot_name(ev.name, rid, self.by_name)
        k = self.scenario.circuit_index(ev.circuit) if ev.circuit else 0
        self._enrol(rid, name, float(ev.speed), ev.group, now, k)
        self.lrn.add_robot(rid)
        stepper.add(rid, k, float(ev.speed), now)
        self.events.append((now, ev.kind, rid, added_detail(name, float(ev.speed), self.names[k])))
        stepper.ask(rid)

    # -- records ---------------------------------------------------------------------------
    def snapshot(self, now: float) -> None:
        """Record every Q-table entry of the learner at ``now`` (state ``-1``: initial)."""
        tables = self.lrn.q_tables() or {}  # None: a learner without Q-tables
        n_circ = len(self.names)
        for r in sorted(tables):
            q = tables[r]
            for s in range(q.shape[0]):
                state = -1 if s == n_circ else s
                for a in range(q.shape[1]):
                    self.snapshots.append((now, r, state, a, float(q[s, a])))

    def log(self, stepper: Stepper, *, now: float, backend: str = "queueing",
            meta_extra: Mapping[str, Any] | None = None) -> TrialLog:
        """The :class:`TrialLog` of the trial at ``now`` (after the last :meth:`run`)."""
        cols = stepper.columns()
        snapshots = cols["snapshots"]
        if self.snapshots:  # the core's rows (the kernel wrote none of its own then)
            snapshots = self.snapshots
        return _build_log(
            scenario=self.scenario, spec=self.spec, seed=self.seed, horizon=now, lrn=self.lrn,
            values=self.values,
            robots=(self.name, self.speed, self.group, self.added, self.removed,
                    self.start_circuit),
            alive=self.alive, state=cols["state"], last=cols["last"], circ=cols["circ"],
            tstart=cols["tstart"], visits=cols["visits"], traversals=cols["traversals"],
            snapshots=snapshots, events=self.events, next_id=self.next_id, backend=backend,
            robot_extra=cols.get("robot_extra"), meta_extra=meta_extra)

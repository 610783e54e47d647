"""Contract checks for plug-in learners, after scikit-learn's ``check_estimator``.

A learner registered with :func:`~tavc_sched.simulation.learners.register_learner`
must behave as the backends assume (``docs/architecture.md``, "Learners"):
:func:`check_learner` builds one from a spec and checks each promise in turn, raising
:class:`ContractError` with the promise it broke. Run it in your own tests::

    from tavc_sched.simulation.contracts import check_learner
    check_learner(LearnerSpec(kind="my-learner"))
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from tavc_sched._errors import TavcError
from tavc_sched.simulation.learners import (
    KERNEL_KINDS,
    Learner,
    LearnerSpec,
    make_learner,
)

__all__ = ["ContractError", "check_learner", "LEARNER_CHECKS", "check_stepper", "STEPPER_CHECKS"]


class ContractError(TavcError, AssertionError):
    """A learner (or a backend part) breaks a promise the toolkit relies on."""


def _fail(check: str, message: str) -> ContractError:
    return ContractError(f"{check}: {message}")


def _build(spec: LearnerSpec, n: int, robots: list[int], seed: int) -> Any:
    if spec.counts is not None and len(spec.counts) != n:
        # A hand-coded allocation per circuit: its counts repeated to n circuits.
        spec = replace(spec, counts=tuple(spec.counts[i % len(spec.counts)] for i in range(n)))
    return make_learner(spec, n, robots, rng=np.random.default_rng(seed))


def _episode(learner: Any, n: int, robots: list[int], steps: int, seed: int) -> list[int]:
    """Choices of a fixed sequence of decisions and rewards (the rewards from ``seed``)."""
    rewards = np.random.default_rng(seed).uniform(5.0, 50.0, size=steps)
    state = {r: -1 for r in robots}
    out = []
    for i in range(steps):
        r = robots[i % len(robots)]
        a = learner.choose(r, state[r])
        out.append(int(a))
        learner.observe(r, state[r], a, float(rewards[i]), a)
        state[r] = a
    return out


def _check_protocol(spec: LearnerSpec) -> None:
    learner = _build(spec, 2, [0, 1], 0)
    if not isinstance(learner, Learner):
        missing = [m for m in ("choose", "observe", "add_robot", "remove_robot", "q_tables",
                               "robot_state") if not callable(getattr(learner, m, None))]
        raise _fail("protocol", f"missing methods {missing}")


def _check_choices(spec: LearnerSpec) -> None:
    for n in (2, 3):
        learner = _build(spec, n, [0, 1, 2], 1)
        for a in _episode(learner, n, [0, 1, 2], 60, 2):
            if not 0 <= a < n:
                raise _fail("choices", f"chose circuit {a} of {n}")


def _check_determinism(spec: LearnerSpec) -> None:
    runs = [_episode(_build(spec, 3, [0, 1], 7), 3, [0, 1], 80, 8) for _ in range(2)]
    if runs[0] != runs[1]:
        raise _fail("determinism", "two learners from the same seed chose differently")


def _check_tables(spec: LearnerSpec) -> None:
    learner = _build(spec, 2, [0, 1, 2], 3)
    _episode(learner, 2, [0, 1, 2], 30, 4)
    learner.remove_robot(1)
    tables = learner.q_tables()
    if tables is None:
        return
    if set(tables) != {0, 2}:
        raise _fail("tables", f"q_tables() has robots {sorted(tables)} after removing 1 of "
                              "0, 1, 2")
    for r, q in tables.items():
        q = np.asarray(q)
        if q.shape != (3, 2) or not np.isfinite(q).all():
            raise _fail("tables", f"robot {r}'s table is not a finite 3 x 2 array "
                                  "(circuit states, then the initial state)")


def _check_state_round_trip(spec: LearnerSpec) -> None:
    learner = _build(spec, 2, [0, 1], 5)
    _episode(learner, 2, [0, 1], 30, 6)
    state = learner.robot_state(0)
    try:
        json.dumps(state)
    except TypeError as exc:
        raise _fail("state", f"robot_state is not JSON-able ({exc})") from None
    if state.get("kind") != getattr(learner, "kind", spec.kind):
        raise _fail("state", "robot_state names no kind, or another one")
    again = _build(spec, 2, [], 9)
    again.add_robot(0, state)
    if again.robot_state(0) != state:
        raise _fail("state", "a robot added from robot_state does not give that state back")


def _check_kernel_opt_in(spec: LearnerSpec) -> None:
    from tavc_sched.simulation.backends.queueing.engine import simulate
    from tavc_sched.simulation.scenario import Scenario

    learner = _build(spec, 2, [0], 0)
    opt_in = getattr(learner, "kernel_kind", None)
    kind = None if opt_in is None else opt_in()
    if kind is None:
        return
    if kind not in KERNEL_KINDS:
        raise _fail("kernel", f"kernel_kind() {kind!r} is none of {', '.join(KERNEL_KINDS)}")
    for method in ("to_arrays", "from_arrays"):
        if not callable(getattr(learner, method, None)):
            raise _fail("kernel", f"a learner the kernel decides needs {method}()")
    # The kernel's decisions must be the learner's own, draw for draw.
    sc = Scenario.from_mapping({
        "circuits": [{"name": "a", "value": 2.0, "source": [1, 1], "sink": [5, 1]},
                     {"name": "b", "value": 1.0, "source": [1, 5], "sink": [5, 5]}],
        "robots": {"count": 3, "speed": 0.25}, "queueing": {"congestion": 0.2},
        "learner": _spec_table(spec)})
    kernel, python = simulate(sc, 11, hours=1.0), simulate(sc, 11, hours=1.0, fast=False)
    for table in ("visits", "traversals", "q_snapshots", "robots"):
        if not getattr(kernel, table).equals(getattr(python, table)):
            raise _fail("kernel", f"kernel_kind() says {kind!r}, but the kernel's decisions "
                                  f"differ from the learner's own ({table} differ)")


def _spec_table(spec: LearnerSpec) -> dict[str, Any]:
    table = spec.to_mapping()
    if spec.counts is not None:
        table["counts"] = {"a": spec.counts[0], "b": spec.counts[1]}
    return table


#: The promises :func:`check_learner` checks, in order: name -> check.
LEARNER_CHECKS: dict[str, Callable[[LearnerSpec], None]] = {
    "protocol": _check_protocol,
    "choices": _check_choices,
    "determinism": _check_determinism,
    "tables": _check_tables,
    "state": _check_state_round_trip,
    "kernel": _check_kernel_opt_in,
}


def check_learner(spec: LearnerSpec) -> None:
    """Check that the learner ``spec`` builds keeps every promise of the toolkit.

    In order (:data:`LEARNER_CHECKS`): it has the :class:`~.learners.Learner` methods;
    it chooses a circuit in range for 2 and 3 circuits; the same seed gives the same
    choices; ``q_tables()`` (if it keeps tables) holds finite ``(circuits + 1) x
    circuits`` tables of the robots present only; ``robot_state`` is JSON-able, names
    the kind and restores the robot; and if ``kernel_kind()`` names a rule the compiled
    kernel decides, the kernel's trial equals the one the learner's own decisions give.
    A learner with ``counts`` (kind ``fixed``) gets them repeated to each number of
    circuits.

    Raises
    ------
    ContractError
        Naming the promise broken.

    Examples
    --------
    >>> check_learner(LearnerSpec(kind="q"))
    >>> check_learner(LearnerSpec(kind="fixed", counts=(2, 1)))
    """
    for check in LEARNER_CHECKS.values():
        check(spec)


# ---- steppers ------------------------------------------------------------------------------
#: The methods a :class:`~tavc_sched.simulation.trial.core.Stepper` has.
STEPPER_METHODS = ("advance", "add", "remove", "set_value", "hold_breakdown", "ask", "dispatch",
                   "last_circuit", "pick", "columns")

#: Most stops a check trial may take (a stepper that never ends is caught, not waited for).
_MAX_STOPS = 200_000


def _stepper_scenario(events: list[dict[str, Any]] = (), learner: dict[str, Any] | None = None,
                      robots: int = 3) -> Any:
    from tavc_sched.simulation.scenario import Scenario

    return Scenario.from_mapping({
        "circuits": [{"name": "a", "value": 2.0, "source": [2, 6], "sink": [2, 2]},
                     {"name": "b", "value": 1.0, "source": [6, 6], "sink": [6, 2]}],
        "robots": {"count": robots, "speed": 0.25}, "queueing": {"congestion": 0.2},
        "learner": learner or {"kind": "q"}, "events": list(events),
        "scenario": {"snapshot_minutes": 10}})


class _Recorder:
    """A stepper whose stops are recorded (and bounded in number)."""

    def __init__(self, inner: Any) -> None:
        self.inner, self.stops = inner, []

    def advance(self, until: float) -> Any:
        stop = self.inner.advance(until)
        self.stops.append(stop)
        if len(self.stops) > _MAX_STOPS:
            raise _fail("run", f"no DONE after {_MAX_STOPS} stops")
        return stop

    @property
    def now(self) -> float:
        """The time of the last stop (0 before the first)."""
        return self.stops[-1].now if self.stops else 0.0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def _stepper_trial(make: Callable[[Any], Any], scenario: Any, *, hours: float = 0.5,
                   seed: int = 4, choose_at: Callable[[float], int] | None = None,
                   **core_options: Any) -> tuple[Any, Any, Any]:
    """Run a trial of ``scenario`` on ``make(core)``: (core, recorder, log).

    ``choose_at(now) -> circuit`` replaces the learner's choice, by the time of the stop
    that asked for it.
    """
    from tavc_sched.simulation.trial.core import TrialCore

    recorder: _Recorder | None = None
    choose = None if choose_at is None else (lambda robot, state: choose_at(recorder.now))
    core = TrialCore(scenario, seed, horizon=hours * 3600.0, choose=choose, **core_options)
    recorder = _Recorder(make(core))
    core.run(recorder)
    return core, recorder, core.log(recorder, now=core.horizon)


def _check_stepper_protocol(make: Callable[[Any], Any]) -> None:
    from tavc_sched.simulation.trial.core import TrialCore

    stepper = make(TrialCore(_stepper_scenario(), 0, horizon=60.0))
    missing = [m for m in STEPPER_METHODS if not callable(getattr(stepper, m, None))]
    if missing:
        raise _fail("protocol", f"missing methods {missing}")


def _check_stepper_run(make: Callable[[Any], Any]) -> None:
    from tavc_sched.simulation.trial import core as C

    for learner in ({"kind": "q"}, {"kind": "wolf-phc"}):  # kernel and Python decisions
        core, rec, log = _stepper_trial(make, _stepper_scenario(learner=learner))
        times = [s.now for s in rec.stops]
        if any(s.kind not in range(C.DONE + 1) for s in rec.stops):
            raise _fail("run", "a stop of an unknown kind")
        if times != sorted(times) or not (0.0 <= times[0] and times[-1] <= core.horizon + 1e-9):
            raise _fail("run", "stop times go back, or leave [0, horizon]")
        if rec.advance(core.horizon).kind != C.DONE:
            raise _fail("run", "advance after DONE is not DONE again")
        n = len(core.name)
        cols = rec.columns()
        if any(len(cols[key]) != n for key in ("state", "last", "circ", "tstart")):
            raise _fail("log", f"columns() per-robot lists are not {n} long")
        tr = log.traversals
        if not len(tr) or (tr["duration_s"] <= 0).any() or (tr["end_s"] > core.horizon + 1e-9).any():
            raise _fail("log", "no traversals, or one of no length or past the horizon")
        if not np.allclose(tr["reward"], tr["value"] / tr["duration_s"]):
            raise _fail("log", "a traversal's reward is not value / duration")
        observed = [(s.robot, s.circuit, s.reward) for s in rec.stops if s.kind == C.OBSERVE]
        if observed and observed != list(zip(tr["robot"], tr["circuit"], tr["reward"],
                                             strict=True)):
            raise _fail("log", "the OBSERVE stops are not the logged traversals, in order")
        sinks = log.visits[log.visits["target"] == "sink"]
        ends = set(zip(sinks["robot"], sinks["circuit"], sinks["time_s"], strict=True))
        if not set(zip(tr["robot"], tr["circuit"], tr["end_s"], strict=True)) <= ends:
            raise _fail("log", "a traversal does not end with a visit to its sink")


def _check_stepper_determinism(make: Callable[[Any], Any]) -> None:
    sc = _stepper_scenario(events=[{"at_hours": 0.2, "kind": "remove_robot", "circuit": "a"}])
    a, b = (_stepper_trial(make, sc)[2] for _ in range(2))
    if not (a.traversals.equals(b.traversals) and a.visits.equals(b.visits)
            and a.events.equals(b.events)):
        raise _fail("determinism", "two trials from the same seed differ")


def _check_stepper_events(make: Callable[[Any], Any]) -> None:
    sc = _stepper_scenario(events=[
        {"at_hours": 0.25, "kind": "set_value", "circuit": "a", "value": 5.0},
        {"at_hours": 0.1, "kind": "remove_robot", "robot": "r2"},
        {"at_hours": 0.2, "kind": "add_robot", "name": "new", "speed": 0.25, "circuit": "b"}])
    core, _, log = _stepper_trial(make, sc)
    tr = log.traversals[log.traversals["circuit"] == 0]
    expect = np.where(tr["end_s"] > 900.0, 5.0, 2.0)
    if not np.array_equal(tr["value"].to_numpy(), expect):
        raise _fail("events", "set_value does not set the value of the traversals after it")
    v = log.visits
    if (v[v["robot"] == 1]["time_s"] > 360.0).any():
        raise _fail("events", "a removed robot still visits targets")
    new = v[v["robot"] == core.by_name["new"]]
    if not len(new) or (new["time_s"] < 720.0).any():
        raise _fail("events", "an added robot never moves, or moves before it is added")


def _check_stepper_held_breakdown(make: Callable[[Any], Any]) -> None:
    from tavc_sched.simulation.trial import core as C

    # Every robot is fixed to circuit a (so none is dedicated to b) until 0.3 h, then
    # goes to b: the breakdown on b at 0.1 h waits for the first of them to visit b.
    sc = _stepper_scenario(events=[{"at_hours": 0.1, "kind": "remove_robot", "circuit": "b"}],
                           learner={"kind": "fixed", "counts": {"a": 3, "b": 0}})
    switch = 1080.0
    core, rec, log = _stepper_trial(make, sc, choose_at=lambda now: int(now >= switch))
    removed = [s for s in rec.stops if s.kind == C.REMOVED]
    v = log.visits
    later = v[(v["circuit"] == 1) & (v["time_s"] >= 360.0)]
    if len(removed) != 1 or not len(later) or removed[0].robot != later["robot"].iloc[0] \
            or removed[0].since != 360.0:
        raise _fail("breakdown", "a held breakdown does not take the first robot to visit "
                                 "its circuit (one REMOVED stop, with the time it was held)")
    if (v[v["robot"] == removed[0].robot]["time_s"] > removed[0].now).any():
        raise _fail("breakdown", "the robot a held breakdown took still visits targets")


def _check_stepper_continuation(make: Callable[[Any], Any]) -> None:
    sc = _stepper_scenario()
    _, _, first = _stepper_trial(make, sc, hours=0.3)
    end = first.end_state
    core, _, log = _stepper_trial(make, sc, hours=0.3, seed=5, start=end)
    resumed = {r["robot"]: r["traversal"]["elapsed_s"] for r in end["robots"] if r["traversal"]}
    if sorted(log.robots["robot"]) != sorted(r["robot"] for r in end["robots"]):
        raise _fail("continuation", "a continued trial does not keep its robots' ids")
    tr = log.traversals
    for robot, elapsed in resumed.items():
        own = tr[tr["robot"] == robot]
        if len(own) and not np.isclose(own["start_s"].iloc[0], -elapsed):
            raise _fail("continuation", f"robot {robot}'s traversal does not resume "
                                        f"{elapsed:g} s in")


#: The promises :func:`check_stepper` checks, in order: name -> check.
STEPPER_CHECKS: dict[str, Callable[[Callable[[Any], Any]], None]] = {
    "protocol": _check_stepper_protocol,
    "run": _check_stepper_run,
    "events": _check_stepper_events,
    "breakdown": _check_stepper_held_breakdown,
    "continuation": _check_stepper_continuation,
    "determinism": _check_stepper_determinism,
}


def check_stepper(make: Callable[[Any], Any]) -> None:
    """Check that the stepper ``make(core)`` builds keeps every promise of the trial core.

    ``make`` is a :class:`~tavc_sched.simulation.trial.core.Stepper` class (or any callable
    taking a :class:`~tavc_sched.simulation.trial.core.TrialCore`). In order
    (:data:`STEPPER_CHECKS`): it has the stepper's methods; a trial on two circuits runs
    to ``DONE`` in order of time, with well-formed columns, rewards ``value /
    duration`` that end at a visit to the sink, and ``OBSERVE`` stops that are the
    logged traversals (with a learner the stepper's kernel decides and with one it does
    not); ``set_value``, ``remove`` and ``add`` take effect when their events are due; a
    breakdown that found nobody takes the first robot to visit its circuit; a continued
    trial keeps its robots' ids and resumes their traversals; the same seed gives the
    same trial.

    Raises
    ------
    ContractError
        Naming the promise broken (also when the trial raised: a stepper that, say, keeps
        a removed robot moving makes the learner observe a robot it no longer has).

    Examples
    --------
    >>> from tavc_sched.simulation.backends import get_stepper
    >>> check_stepper(get_stepper("queueing"))
    """
    for name, check in STEPPER_CHECKS.items():
        try:
            check(make)
        except ContractError:
            raise
        except Exception as exc:  # a stepper that breaks the core breaks a promise too
            raise _fail(name, f"the trial raised {type(exc).__name__}: {exc}") from exc

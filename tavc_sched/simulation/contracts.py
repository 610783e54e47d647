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

__all__ = ["ContractError", "check_learner", "LEARNER_CHECKS"]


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
    from tavc_sched.simulation.engine import simulate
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

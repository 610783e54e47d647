"""check_learner: every registered learner keeps the contract; broken ones are caught."""

from __future__ import annotations

import itertools

import pytest

from tavc_sched.simulation.contracts import ContractError, check_learner
from tavc_sched.simulation.learners import (
    LearnerSpec,
    QLearner,
    RandomLearner,
    learner_kinds,
    register_learner,
)

#: A spec of each built-in kind, the variants of q included (the kernel decides all).
SPECS = [LearnerSpec(kind="q"), LearnerSpec(kind="q", exploration="per-task", epsilon=0.2),
         LearnerSpec(kind="q", selection="softmax", tau=0.01), LearnerSpec(kind="random"),
         LearnerSpec(kind="fixed", counts=(2, 1)), LearnerSpec(kind="wolf-phc")]


def test_every_built_in_kind_is_covered():
    assert {s.kind for s in SPECS} >= {"q", "random", "fixed", "wolf-phc"}
    assert {"q", "random", "fixed", "wolf-phc"} <= set(learner_kinds())


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: f"{s.kind}-{s.selection}-{s.exploration}")
def test_built_in_learners_keep_the_contract(spec):
    check_learner(spec)


class _OutOfRange(RandomLearner):
    def choose(self, robot, state):
        return self.n_actions  # one past the last circuit


_counter = itertools.count()


class _Unseeded(RandomLearner):
    def choose(self, robot, state):
        return next(_counter) % self.n_actions  # ignores its seed: runs differ


class _Liar(QLearner):
    """Changes choose but claims the kernel may decide for it."""

    def choose(self, robot, state):
        return 0

    def kernel_kind(self):
        return "epsilon"


class _Forgetful(QLearner):
    def remove_robot(self, robot):
        pass  # keeps the removed robot's table


class _Opaque(RandomLearner):
    def robot_state(self, robot):
        return {"kind": self.kind, "rng": object()}


@pytest.mark.parametrize(("cls", "check"), [
    (_OutOfRange, "choices"), (_Unseeded, "determinism"), (_Forgetful, "tables"),
    (_Opaque, "state"), (_Liar, "kernel")])
def test_a_broken_learner_fails_the_promise_it_breaks(cls, check):
    name = f"contract-{cls.__name__.lower()}"
    register_learner(name, cls)
    with pytest.raises(ContractError, match=f"^{check}:"):
        check_learner(LearnerSpec(kind=name))


# ---- steppers: the motion and service of a backend, behind the shared trial core ------------
from tavc_sched.simulation import contracts  # noqa: E402
from tavc_sched.simulation.backends import BACKENDS, get_stepper  # noqa: E402
from tavc_sched.simulation.backends.queueing.kernel import QueueingStepper  # noqa: E402
from tavc_sched.simulation.backends.spatial.backend import SpatialStepper  # noqa: E402
from tavc_sched.simulation.contracts import check_stepper  # noqa: E402
from tavc_sched.simulation.trial.core import SNAPSHOT, Stop  # noqa: E402


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_every_registered_stepper_keeps_the_contract(backend):
    check_stepper(get_stepper(backend))


class _DeafToValues(QueueingStepper):
    def set_value(self, circuit, value):
        pass  # the kernel keeps paying the old value


class _Immortal(SpatialStepper):
    def remove(self, robot):
        pass  # the robot stays in the arena and goes on visiting


class _ForgetsHeld(SpatialStepper):
    def hold_breakdown(self, circuit, now):
        pass  # the breakdown that found nobody is lost


class _Endless(QueueingStepper):
    def advance(self, until):
        return Stop(SNAPSHOT, 0.0)  # never DONE


class _Late(QueueingStepper):
    def advance(self, until):
        stop = super().advance(until)
        return stop._replace(now=stop.now + 3600.0)  # in order, but past the horizon


class _Deaf(SpatialStepper):
    def dispatch(self, robot, circuit):
        super().dispatch(robot, 0)  # goes to circuit a whatever it was told


@pytest.mark.parametrize(("cls", "check"), [
    (_DeafToValues, "events"), (_Immortal, "events"), (_ForgetsHeld, "breakdown"),
    (_Endless, "run"), (_Late, "run")])
def test_a_broken_stepper_fails_the_promise_it_breaks(cls, check, monkeypatch):
    monkeypatch.setattr(contracts, "_MAX_STOPS", 2000)  # an endless stepper ends the check soon
    with pytest.raises(ContractError, match=f"^{check}:"):
        check_stepper(cls)


def test_a_stepper_that_ignores_the_decision_is_caught():
    # The calibration's decide hook sends every robot to b after 0.3 h; a stepper that
    # sends them to a instead never serves the breakdown held on b.
    with pytest.raises(ContractError, match="^breakdown:"):
        check_stepper(_Deaf)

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

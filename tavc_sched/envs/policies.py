"""Policies to drive an environment's agents with: TAVC, its frozen twin, random.

A policy is a callable ``policy(agent, observation) -> circuit``. The toolkit's own
learners decide through :class:`ToolkitPolicy`: the environment is built with the
learner running alongside (``aec_env(..., learner=learner_for(scenario, "tavc"))``),
which observes every traversal in the trial core, exactly as in ``simulate``; the policy
asks it to ``choose``. So TAVC driving every agent *is* the toolkit's trial
(``tests/envs/test_faithful.py``: the same trial log as ``simulate(..., fast=False)``).

* ``"tavc"``: the scenario's learner (TAVC Q-learning in the paper's scenarios);
* ``"frozen"``: its frozen twin, learning rate 0 (``alpha = 0``, the experiments' control:
  same seeds and draws, no learning);
* ``"random"``: random allocation (the toolkit's ``RandomLearner``).

Examples
--------
>>> from tavc_sched.envs import aec_env
>>> from tavc_sched.model import model_path
>>> from tavc_sched.simulation.scenario import load_scenario
>>> sc = load_scenario(model_path("scenarios/base.toml"))
>>> env = aec_env(sc, hours=0.2, learner=learner_for(sc, "frozen"))
>>> log = play(env, ToolkitPolicy(env), seed=4)
>>> log.meta["learner"]["alpha"], len(log.traversals) > 0
(0.0, True)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike
from tavc_sched.simulation.learners import LearnerSpec
from tavc_sched.simulation.trial.log import TrialLog

__all__ = ["POLICIES", "Policy", "learner_for", "ToolkitPolicy", "uniform_policy", "play"]

#: The toolkit's policies by name.
POLICIES = ("tavc", "frozen", "random")

#: ``policy(agent, observation) -> circuit``.
Policy = Callable[[str, Any], int]


def learner_for(scenario: Any, policy: str) -> LearnerSpec:
    """The learner spec of the toolkit's policy ``policy`` (:data:`POLICIES`).

    Examples
    --------
    >>> from tavc_sched.model import model_path
    >>> from tavc_sched.simulation.scenario import load_scenario
    >>> sc = load_scenario(model_path("scenarios/base.toml"))
    >>> learner_for(sc, "frozen").alpha, learner_for(sc, "random").kind
    (0.0, 'random')
    >>> learner_for(sc, "greedy")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: policy: expected one of 'tavc', 'frozen', 'random', got 'greedy'
    """
    spec = scenario.learner
    if policy == "tavc":
        return spec
    if policy == "frozen":
        return dataclasses.replace(spec, alpha=0.0)
    if policy == "random":
        return LearnerSpec(kind="random", reward_scale=spec.reward_scale)
    raise ModelError(f"expected one of {', '.join(map(repr, POLICIES))}, got {policy!r}",
                     key="policy")


class ToolkitPolicy:
    """Decide with the toolkit learner running alongside in ``env`` (``learner=``).

    Parameters
    ----------
    env
        A :class:`~tavc_sched.envs.TavcAECEnv` (or a wrapper of one) built with a
        ``learner``.
    """

    def __init__(self, env: Any) -> None:
        self.env = env.unwrapped

    def __call__(self, agent: str, observation: Any = None) -> int:
        env = self.env
        lrn = env.learner
        if lrn is None:
            raise ModelError("the environment runs no toolkit learner; build it with "
                             "learner='scenario' or learner=learner_for(scenario, policy)",
                             key="learner")
        return lrn.choose(env.robot(agent), env.learner_state(agent))


def uniform_policy(n_circuits: int, seed: RngLike = None) -> Policy:
    """A policy choosing circuits uniformly at random from its own generator.

    Examples
    --------
    >>> pol = uniform_policy(2, seed=0)
    >>> [pol("robot_0", 2) for _ in range(5)]
    [1, 1, 1, 0, 0]
    """
    rng = np.random.default_rng(seed)

    def policy(agent: str, observation: Any = None) -> int:
        return int(rng.integers(n_circuits))

    return policy


def play(env: Any, policy: Policy | Mapping[str, Policy], *, seed: RngLike = None) -> TrialLog:
    """Run one episode of ``env`` with ``policy`` (one for all, or one per agent).

    Returns the trial's :class:`~tavc_sched.simulation.trial.log.TrialLog`.
    """
    env.reset(seed=seed)
    per_agent = isinstance(policy, Mapping)
    for agent in env.agent_iter():
        obs, _reward, terminated, truncated, _info = env.last()
        if terminated or truncated:
            env.step(None)
            continue
        pol = policy[agent] if per_agent else policy
        env.step(pol(agent, obs))
    return env.unwrapped.trial_log()

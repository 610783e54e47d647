"""The single-agent view: one robot learns among robots driven by a given policy.

:class:`SingleRobotEnv` is a Gymnasium :class:`~gymnasium.Env` around the AEC
environment: ``step(action)`` dispatches the learning robot, then runs the other
robots' decisions with ``others`` until the learning robot's next decision (or its
breakdown, ``terminated``, or the horizon, ``truncated``). Its reward is what it earned
in between: ``w / t`` of the traversal it completed, scaled as in the AEC environment.

The others are the toolkit's learner (``"tavc"``: the scenario's, TAVC Q-learning in the
paper's scenarios), its frozen twin (``"frozen"``: learning rate 0), random allocation
(``"random"``), or any policy ``policy(agent, observation) -> circuit``. With a toolkit
learner the learning robot is *opaque* to it: the breakdown rule never reads a policy
for that robot from the learner's table (which only shadows it).

Examples
--------
>>> from tavc_sched.model import model_path
>>> from tavc_sched.simulation.scenario import load_scenario
>>> env = single_robot_env(load_scenario(model_path("scenarios/base.toml")), robot="r1",
...                        others="frozen", hours=0.2)
>>> obs, info = env.reset(seed=5)
>>> obs, reward, terminated, truncated, info = env.step(0)
>>> int(obs), reward > 0, terminated, truncated
(0, True, False, False)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike
from tavc_sched.envs.aec import TavcAECEnv
from tavc_sched.envs.policies import POLICIES, Policy, ToolkitPolicy, learner_for

__all__ = ["SingleRobotEnv", "single_robot_env"]


class SingleRobotEnv(gymnasium.Env):
    """One robot's view of a scenario (build it with :func:`single_robot_env`)."""

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(self, scenario: Any, *, robot: int | str = 0, others: str | Policy = "tavc",
                 backend: str = "queueing", seed: RngLike = None,
                 observation: str = "circuit", render_mode: str | None = None,
                 hours: float | None = None, start: Mapping[str, Any] | None = None,
                 reward_scale: float | None = None) -> None:
        if isinstance(others, str):
            learner = learner_for(scenario, others) if others in POLICIES else None
            if learner is None:
                raise ModelError(f"expected one of {', '.join(map(repr, POLICIES))} or a "
                                 f"policy(agent, observation), got {others!r}", key="others")
        elif callable(others):
            learner = None
        else:
            raise ModelError(f"expected one of {', '.join(map(repr, POLICIES))} or a "
                             f"policy(agent, observation), got {others!r}", key="others")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ModelError(f"expected None, 'ansi' or 'rgb_array', got {render_mode!r}",
                             key="render_mode")
        probe = TavcAECEnv(scenario, backend=backend, seed=seed, observation=observation,
                           hours=hours, start=start, reward_scale=reward_scale)
        rid = self._robot_id(scenario, probe, robot, start)
        self.aec = TavcAECEnv(scenario, backend=backend, seed=seed, observation=observation,
                              render_mode=render_mode, hours=hours, start=start,
                              learner=learner, reward_scale=reward_scale,
                              opaque=frozenset({rid}))
        self.robot = rid
        self.agent = self.aec.agent(rid)
        self.others = ToolkitPolicy(self.aec) if learner is not None else others
        self.render_mode = render_mode
        self.observation_space = self.aec.observation_space(self.agent)
        self.action_space = self.aec.action_space(self.agent)
        self._gone = False

    @staticmethod
    def _robot_id(scenario: Any, probe: TavcAECEnv, robot: int | str,
                  start: Mapping[str, Any] | None) -> int:
        if isinstance(robot, str):
            if robot in probe._ids:
                return probe.robot(robot)
            names = ([r.name for r in scenario.robots] if start is None else
                     [r.get("name") for r in start.get("robots", [])])
            ids = list(probe._ids.values())
            if robot in names:
                return ids[names.index(robot)]
        elif isinstance(robot, int | np.integer) and not isinstance(robot, bool):
            if int(robot) in probe._names:
                return int(robot)
        raise ModelError(f"expected a robot id, agent name (robot_<id>) or robot name of "
                         f"the scenario, got {robot!r}", key="robot")

    def _run_others(self) -> None:
        """Step the other agents until the learning robot decides or is done."""
        env, me, others = self.aec, self.agent, self.others
        while env.agents:
            a = env.agent_selection
            if a == me:
                return
            if env.terminations[a] or env.truncations[a]:
                env.step(None)
            else:
                env.step(others(a, env.observe(a)))
        self._gone = True

    def reset(self, *, seed: RngLike = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed if isinstance(seed, int) else None)
        self.aec.reset(seed=seed)
        self._gone = self.agent not in self.aec.agents  # broken down before it decided
        if not self._gone:
            self._run_others()
        info = {"removed_before_start": True} if self._gone else dict(
            self.aec.infos.get(self.agent, {}))
        return self.aec.observe(self.agent), info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        env, me = self.aec, self.agent
        if self._gone or env.terminations.get(me) or env.truncations.get(me):
            if not self._gone and me in env.agents and env.agent_selection == me:
                env.step(None)
            self._gone = True
            return env.observe(me), 0.0, True, False, {}
        env.step(action)
        self._run_others()
        if self._gone:  # every agent done without it deciding again: cannot happen
            return env.observe(me), 0.0, False, True, {}
        reward = float(env._cumulative_rewards[me])
        terminated, truncated = bool(env.terminations[me]), bool(env.truncations[me])
        return env.observe(me), reward, terminated, truncated, dict(env.infos[me])

    def render(self) -> Any:
        return self.aec.render()

    def close(self) -> None:
        self.aec.close()

    def trial_log(self) -> Any:
        """The trial's :class:`~tavc_sched.simulation.trial.log.TrialLog`."""
        return self.aec.trial_log()


def single_robot_env(scenario: Any, *, robot: int | str = 0, others: str | Policy = "tavc",
                     backend: str = "queueing", seed: RngLike = None,
                     observation: str = "circuit", render_mode: str | None = None,
                     hours: float | None = None, start: Mapping[str, Any] | None = None,
                     reward_scale: float | None = None) -> SingleRobotEnv:
    """A Gymnasium environment in which robot ``robot`` learns among ``others``.

    Parameters
    ----------
    scenario
        The scenario.
    robot
        The learning robot: its id, agent name (``"robot_0"``) or the scenario's name
        for it (``"r1"``).
    others
        ``"tavc"``, ``"frozen"``, ``"random"`` or a policy ``(agent, observation) -> circuit``.
    backend, seed, observation, render_mode, hours, start, reward_scale
        As for :func:`~tavc_sched.envs.aec_env` (``render_mode``: ``ansi``, ``rgb_array``).

    Examples
    --------
    >>> from tavc_sched.model import model_path
    >>> from tavc_sched.simulation.scenario import load_scenario
    >>> sc = load_scenario(model_path("scenarios/base.toml"))
    >>> single_robot_env(sc, robot="r9")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: robot: expected a robot id, agent name (robot_<id>) or robot name of the scenario, got 'r9'
    """
    return SingleRobotEnv(scenario, robot=robot, others=others, backend=backend, seed=seed,
                          observation=observation, render_mode=render_mode, hours=hours,
                          start=start, reward_scale=reward_scale)

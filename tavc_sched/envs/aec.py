"""The PettingZoo AEC environment of a scenario: robots deciding in simulated time.

Each robot is an agent (``robot_<id>``, the trial's robot id). A robot decides when it
finishes a traversal (and once at the start, or when an event adds it): the agent
selected is the robot whose decision is due next in simulated time, so ``agent_iter``
walks the trial's decisions in the order the trial core meets them. Its action is a
circuit (``Discrete(K)``); it is dispatched and the trial runs on, through every
traversal, event and snapshot in between, to the next decision.

Observation (``observation=``):

* ``"circuit"`` (default): what a TAVC robot sees, its learner state -- the circuit of
  its last completed traversal, ``K`` before the first (``Discrete(K + 1)``; the
  Q-learner's row index, ``learners.QLearner``);
* ``"rich"``: a ``Dict`` of that (``"circuit"``), the seconds since the robot's last
  decision (``"since_decision"``) and the duration of its last traversal
  (``"last_traversal"``), each a ``Box(0, horizon, (1,), float32)``.

Reward: when a robot's traversal of circuit ``k`` ends after ``t`` seconds it is paid
``w_k / t`` (the paper's Eq. 8; the trial core's ``OBSERVE`` stop, the reward every
learner observes) times ``reward_scale`` -- by default the scenario's
``learner.reward_scale``, the factor the toolkit's Q-learner multiplies it by, so an
agent's rewards are the numbers in the Q-learner's TD target. ``infos`` carry the plain
``reward_per_s`` (value per second, as the trial log's ``traversals.reward``).

Episode: the scenario's ``hours`` (or ``hours=``); at the horizon every agent is
truncated. A breakdown (``remove_robot``) terminates its robot's agent; ``add_robot``
adds an agent (listed in ``possible_agents`` from the start). Events apply on schedule,
by the toolkit's rules.

Examples
--------
>>> from tavc_sched.model import model_path
>>> from tavc_sched.simulation.scenario import load_scenario
>>> env = aec_env(load_scenario(model_path("scenarios/base.toml")), seed=3, hours=0.2,
...               render_mode="ansi")
>>> env.reset(seed=3)
>>> for agent in env.agent_iter():
...     obs, reward, terminated, truncated, info = env.last()
...     env.step(None if terminated or truncated else 0)   # everyone on circuit 0
>>> env.trial_log().traversals["circuit"].eq(0).all()
np.True_
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike
from tavc_sched.envs._driver import BACKENDS, TrialDriver
from tavc_sched.simulation.learners import LearnerSpec
from tavc_sched.simulation.limits import trial_horizon_s
from tavc_sched.simulation.trial.log import TrialLog
from tavc_sched.simulation.trial.rules import parse_end_state

__all__ = ["OBSERVATIONS", "RENDER_MODES", "TavcAECEnv", "aec_env", "episode_seed"]

#: The observation options.
OBSERVATIONS = ("circuit", "rich")
#: The render modes (``human`` prints the ``ansi`` line).
RENDER_MODES = ("ansi", "rgb_array", "human")


def episode_seed(base: RngLike, episode: int) -> RngLike:
    """The trial seed of episode ``episode`` after ``reset(seed=base)``.

    Episode 0 is the trial ``simulate(scenario, base)`` runs; later episodes (``reset()``
    without a seed) are children of ``base``.

    Examples
    --------
    >>> episode_seed(7, 0), episode_seed(7, 2).spawn_key
    (7, (2,))
    """
    if episode == 0 or base is None:  # None: fresh entropy for every episode
        return base
    if isinstance(base, np.random.SeedSequence):
        return np.random.SeedSequence(base.entropy, spawn_key=(*base.spawn_key, episode))
    return np.random.SeedSequence(int(base), spawn_key=(episode,))


def _choice(value: Any, allowed: tuple[str, ...], key: str) -> str:
    if value not in allowed:
        raise ModelError(f"expected one of {', '.join(map(repr, allowed))}, got {value!r}",
                         key=key)
    return value


def learner_spec(scenario: Any, learner: Any) -> LearnerSpec | None:
    """The learner the trial core runs alongside: ``None``, ``"scenario"`` or a spec.

    Examples
    --------
    >>> learner_spec(None, None) is None
    True
    >>> learner_spec(None, "tavc")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: learner: expected None, 'scenario' or a LearnerSpec, got 'tavc'
    """
    if learner is None or isinstance(learner, LearnerSpec):
        return learner
    if learner == "scenario":
        return scenario.learner
    raise ModelError(f"expected None, 'scenario' or a LearnerSpec, got {learner!r}",
                     key="learner")


class TavcAECEnv(AECEnv):
    """The AEC environment of one scenario (build it with :func:`aec_env`).

    Attributes beyond PettingZoo's: :attr:`driver` (the paused trial, after ``reset``),
    :attr:`learner` (the toolkit learner running alongside, or ``None``),
    :meth:`trial_log`, :meth:`robot` and :meth:`agent`.
    """

    metadata = {"name": "tavc_vacancy_chain_v0", "render_modes": list(RENDER_MODES),
                "is_parallelizable": False, "render_fps": 4}

    def __init__(self, scenario: Any, *, backend: str = "queueing", seed: RngLike = None,
                 observation: str = "circuit", render_mode: str | None = None,
                 hours: float | None = None, start: Mapping[str, Any] | None = None,
                 learner: Any = None, reward_scale: float | None = None,
                 opaque: frozenset[int] = frozenset()) -> None:
        super().__init__()
        self.scenario = scenario
        self.backend = _choice(backend, BACKENDS, "backend")
        self.observation_kind = _choice(observation, OBSERVATIONS, "observation")
        if render_mode is not None:
            _choice(render_mode, RENDER_MODES, "render_mode")
        self.render_mode = render_mode
        self.hours, self.start = hours, start
        self.horizon = trial_horizon_s(scenario, hours, start)  # checks hours
        self.spec_learner = learner_spec(scenario, learner)
        if reward_scale is None:
            reward_scale = (self.spec_learner or scenario.learner).reward_scale
        if (isinstance(reward_scale, bool) or not isinstance(reward_scale, int | float)
                or not math.isfinite(reward_scale) or reward_scale <= 0):
            raise ModelError(f"expected a positive number, got {reward_scale!r}",
                             key="reward_scale")
        self.reward_scale = float(reward_scale)
        self.opaque = frozenset(opaque)
        self._base_seed: RngLike = scenario.seed if seed is None else seed
        self._episode = 0
        self.n_circuits = k = len(scenario.circuits)
        self.circuit_names = tuple(scenario.circuit_names)
        if start is None:
            ids, next_id = list(range(len(scenario.robots))), len(scenario.robots)
        else:
            end = parse_end_state(start, self.circuit_names)
            ids, next_id = [r.robot for r in end.robots], end.next_robot
        n_add = sum(ev.kind == "add_robot" for ev in scenario.events)
        ids += list(range(next_id, next_id + n_add))
        self._names = {i: f"robot_{i}" for i in ids}
        self._ids = {name: i for i, name in self._names.items()}
        self.possible_agents = [self._names[i] for i in ids]
        top = np.float32(self.horizon)
        self._action_spaces = {a: spaces.Discrete(k) for a in self.possible_agents}

        def obs_space() -> spaces.Space:
            if self.observation_kind == "circuit":
                return spaces.Discrete(k + 1)
            return spaces.Dict({
                "circuit": spaces.Discrete(k + 1),
                "since_decision": spaces.Box(0.0, top, (1,), np.float32),
                "last_traversal": spaces.Box(0.0, top, (1,), np.float32)})

        self._observation_spaces = {a: obs_space() for a in self.possible_agents}
        self.driver: TrialDriver | None = None
        self._figure: Any = None

    # -- spaces ------------------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[agent]

    def robot(self, agent: str) -> int:
        """The trial's robot id of ``agent``."""
        return self._ids[agent]

    def agent(self, robot: int) -> str:
        """The agent name of robot id ``robot``."""
        return self._names[robot]

    def learner_state(self, agent: str) -> int:
        """``agent``'s learner state: its last traversal's circuit, ``-1`` before the first."""
        return self._state[self._ids[agent]]

    @property
    def learner(self) -> Any:
        """The toolkit learner running alongside (``learner=``), or ``None``."""
        return None if self.driver is None else self.driver.learner

    @property
    def now(self) -> float:
        """The simulated time (s) of the pending decision (the horizon at the end)."""
        return 0.0 if self.driver is None else self.driver.now

    # -- the episode ---------------------------------------------------------------------------
    def reset(self, seed: RngLike = None, options: dict | None = None) -> None:
        """Start a trial; ``seed`` as ``simulate``'s (``options`` is accepted, unused)."""
        if seed is not None:
            self._base_seed, self._episode = seed, 0
        trial_seed = episode_seed(self._base_seed, self._episode)
        self._episode += 1
        self.trial_seed = trial_seed
        drv = TrialDriver(self.scenario, trial_seed, backend=self.backend, hours=self.hours,
                          start=self.start, learner=self.spec_learner, opaque=self.opaque)
        self.driver = drv
        core = drv.core
        cap = max(core.capacity, len(core.name), 1)
        self._state = [-1] * cap
        self._decided = [0.0] * cap  # when each robot last decided (or came)
        self._traversal = [0.0] * cap  # its last traversal's duration
        self._reward_per_s = [0.0] * cap
        self._target = [-1] * cap
        for rob in core.initial:
            self._state[rob.robot] = rob.state
        stop = drv.next_decision()
        p = drv.pausing
        # Before the first decision: an event at t = 0 may have taken a robot (it never
        # becomes an agent) or added one; a continued robot may have finished its
        # traversal (the learner alongside learns from it; no agent is paid).
        for r, _s, c, rew, _t in p.observed:
            self._state[r] = c
            self._reward_per_s[r] = rew
        for r in p.added:
            self._decided[r] = core.added[r]
        p.observed.clear(), p.removed.clear(), p.added.clear()
        self.agents = [self._names[i] for i in range(len(core.name)) if core.alive[i]]
        self.rewards = dict.fromkeys(self.agents, 0.0)
        self._cumulative_rewards = dict.fromkeys(self.agents, 0.0)
        self.terminations = dict.fromkeys(self.agents, False)
        self.truncations = dict.fromkeys(self.agents, False)
        self.infos = {a: {} for a in self.agents}
        self._skip_agent_selection = None
        self._decision = stop
        if stop is None:  # nothing to decide before the horizon
            self.truncations = dict.fromkeys(self.agents, True)
            self.agent_selection = self.agents[0] if self.agents else ""
        else:
            self._state[stop.robot] = stop.state
            self.agent_selection = self._names[stop.robot]
        if self.render_mode == "human":
            self.render()

    def observe(self, agent: str) -> Any:
        r = self._ids[agent]
        s = self._state[r]
        c = np.int64(self.n_circuits if s < 0 else s)
        if self.observation_kind == "circuit":
            return c
        now = self.driver.now if self.driver is not None else 0.0
        return {"circuit": c,
                "since_decision": np.array([max(0.0, now - self._decided[r])], np.float32),
                "last_traversal": np.array([self._traversal[r]], np.float32)}

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        k = self._check_action(action)
        drv = self.driver
        stop = self._decision
        r = stop.robot
        self._cumulative_rewards[agent] = 0.0
        self._target[r] = k
        self._decided[r] = stop.now
        drv.dispatch(r, k)
        nxt = drv.next_decision()
        p = drv.pausing
        names = self._names
        if p.added:
            for a in p.added:
                name = names[a]
                self.agents.append(name)
                self._cumulative_rewards[name] = 0.0
                self.terminations[name] = self.truncations[name] = False
                self.infos[name] = {}
                self._decided[a] = drv.core.added[a]
            p.added.clear()
        rewards = self.rewards = dict.fromkeys(self.agents, 0.0)
        scale = self.reward_scale
        for a, _s, c, rew, t in p.observed:
            name = names[a]
            rewards[name] += rew * scale
            self._state[a] = c
            self._traversal[a] = t - self._decided[a]
            self._reward_per_s[a] = rew
        p.observed.clear()
        dead = False
        if p.removed:
            for a in p.removed:
                name = names[a]
                if name in self.terminations:
                    self.terminations[name] = dead = True
                    self.infos[name] = {"removed_s": drv.now}
            p.removed.clear()
        self._decision = nxt
        if nxt is None:
            for name in self.agents:
                if not self.terminations[name]:
                    self.truncations[name] = True
            dead = True
        else:
            r2 = nxt.robot
            self._state[r2] = nxt.state
            self.infos[names[r2]] = {"time_s": nxt.now, "reward_per_s": self._reward_per_s[r2]}
        self._accumulate_rewards()
        if dead:
            self._skip_agent_selection = None if nxt is None else names[nxt.robot]
            self.agent_selection = next(a for a in self.agents
                                        if self.terminations[a] or self.truncations[a])
        else:
            self.agent_selection = names[nxt.robot]
        if self.render_mode == "human":
            self.render()

    def _check_action(self, action: Any) -> int:
        try:
            k = int(action)
        except (TypeError, ValueError):
            k = -1
            ok = False
        else:
            ok = k == action and not isinstance(action, bool)
        if not ok or not 0 <= k < self.n_circuits:
            raise ModelError(f"expected a circuit index 0..{self.n_circuits - 1} for "
                             f"{self.agent_selection}, got {action!r}", key="action")
        return k

    # -- records and pictures ----------------------------------------------------------------
    def trial_log(self) -> TrialLog:
        """The trial's :class:`TrialLog` (complete once every agent is done)."""
        if self.driver is None:
            raise RuntimeError("call reset() first")
        return self.driver.log()

    def state_label(self) -> str:
        """The state ``h:l``: robots present by the circuit of their last target."""
        drv = self.driver
        counts = [0] * self.n_circuits
        for r, alive in enumerate(drv.core.alive):
            if alive:
                counts[drv.stepper.last_circuit(r)] += 1
        return ":".join(map(str, counts))

    def render(self) -> Any:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; "
                                  "pass render_mode='ansi' or 'rgb_array' to aec_env")
            return None
        if self.driver is None:
            raise RuntimeError("call reset() first")
        if self.render_mode == "rgb_array":
            from tavc_sched.envs.render import rgb_array

            return rgb_array(self)
        line = self.ansi()
        if self.render_mode == "human":
            print(line)
            return None
        return line

    def ansi(self) -> str:
        """The state line: time, each robot's circuit (``x``: broken down), state h:l."""
        drv = self.driver
        parts = []
        for name in self.possible_agents:
            r = self._ids[name]
            if r >= len(drv.core.name) or drv.core.name[r] is None:
                continue
            k = self._target[r]
            parts.append(f"{name}={'x' if not drv.core.alive[r] else self.circuit_names[k] if k >= 0 else '-'}")
        return f"t={drv.now:9.1f} s  state {self.state_label()}  " + " ".join(parts)

    def close(self) -> None:
        self._figure = None


def aec_env(scenario: Any, *, backend: str = "queueing", seed: RngLike = None,
            observation: str = "circuit", render_mode: str | None = None,
            hours: float | None = None, start: Mapping[str, Any] | None = None,
            learner: Any = None, reward_scale: float | None = None) -> TavcAECEnv:
    """The vacancy-chain task of ``scenario`` as a PettingZoo AEC environment.

    Parameters
    ----------
    scenario
        A :class:`~tavc_sched.simulation.scenario.Scenario` (``load_scenario(path)``).
    backend
        ``"queueing"`` (the exact interference network) or ``"spatial"`` (the 2-D arena).
    seed
        The trial seed of the first ``reset()`` (default the scenario's ``seed``);
        ``reset(seed=s)`` runs the trial ``simulate(scenario, s)`` runs.
    observation
        ``"circuit"`` (``Discrete(K + 1)``) or ``"rich"`` (a ``Dict``; module docstring).
    render_mode
        ``None``, ``"ansi"``, ``"rgb_array"`` or ``"human"`` (prints the ansi line).
    hours
        The episode's length (default ``scenario.hours``).
    start
        An ``end_state`` of an earlier trial to continue from (as ``simulate``'s).
    learner
        A toolkit learner the trial runs alongside the agents: ``None`` (none: a
        breakdown on a circuit takes a robot whose last target was on it), ``"scenario"``
        (the scenario's learner), or a ``LearnerSpec``. It observes every traversal and
        serves the trial's rules (the breakdown rule's dedicated robots, the Q-table
        snapshots, the end state); :mod:`tavc_sched.envs.policies` decides with it.
    reward_scale
        The factor on ``w / t`` (default the learner's ``reward_scale``).

    Raises
    ------
    ValueError
        A :class:`~tavc_sched._errors.ModelError` naming the argument (``backend``,
        ``observation``, ``render_mode``, ``hours``, ``learner``, ``reward_scale``).

    Examples
    --------
    >>> from tavc_sched.model import model_path
    >>> from tavc_sched.simulation.scenario import load_scenario
    >>> sc = load_scenario(model_path("scenarios/base.toml"))
    >>> env = aec_env(sc, seed=1, hours=0.1, observation="rich")
    >>> env.reset()
    >>> sorted(env.observe("robot_0"))
    ['circuit', 'last_traversal', 'since_decision']
    >>> aec_env(sc, backend="gazebo")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: backend: expected one of 'queueing', 'spatial', got 'gazebo'
    """
    return TavcAECEnv(scenario, backend=backend, seed=seed, observation=observation,
                      render_mode=render_mode, hours=hours, start=start, learner=learner,
                      reward_scale=reward_scale)

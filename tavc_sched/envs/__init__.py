"""The vacancy-chain task as a PettingZoo environment (issue 31); needs the ``rl`` extra.

Any multi-agent learning library can try to beat TAVC on the paper's problem: robots
choose circuits, each when it finishes a traversal, and are rewarded ``w / t`` for the
traversal just completed (the paper's Eq. 8). The trial is the toolkit's own (the trial
core and a backend's stepper, :mod:`tavc_sched.envs._driver`), so a trial driven through
the environment by the toolkit's learner is the trial ``simulate`` runs.

* :func:`aec_env` -- the PettingZoo :class:`~pettingzoo.AECEnv` (:class:`TavcAECEnv`):
  agents are the scenario's robots, the agent selected is the robot whose decision is
  due next in simulated time.
* :func:`single_robot_env` -- a Gymnasium :class:`~gymnasium.Env`
  (:class:`SingleRobotEnv`): one robot learns among robots driven by the toolkit's
  learner, its frozen twin or random allocation.
* :mod:`tavc_sched.envs.policies` -- those policies, and :func:`~.policies.play` to run
  an episode with them.

No Parallel environment: decisions are asynchronous in continuous time (two robots
finish a traversal at the same instant with probability zero, except at the start), so
a Parallel step would be one robot's decision with every other robot's action ignored;
PettingZoo's Parallel contract (every live agent acts each step) and its conversions
(``aec_to_parallel``) would misread that, so it is left out rather than faked.

``docs/envs.md`` describes the spaces, the reward, the episode and how to plug in RLlib
or BenchMARL.

Examples
--------
>>> from tavc_sched.envs import aec_env
>>> from tavc_sched.model import model_path
>>> from tavc_sched.simulation.scenario import load_scenario
>>> env = aec_env(load_scenario(model_path("scenarios/base.toml")), seed=1, hours=0.05)
>>> env.reset(seed=1)
>>> env.agent_selection, env.num_agents, env.action_space("robot_0")
('robot_0', 6, Discrete(2))
"""

from __future__ import annotations

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as exc:  # pragma: no cover - exercised in a venv without the extra
    raise ImportError(
        "tavc_sched.envs needs PettingZoo and Gymnasium (the rl extra): "
        'pip install ".[rl]"  (or: pip install "pettingzoo>=1.24" "gymnasium>=1.0")'
    ) from exc

from tavc_sched.envs import policies
from tavc_sched.envs.aec import OBSERVATIONS, RENDER_MODES, TavcAECEnv, aec_env
from tavc_sched.envs.single import SingleRobotEnv, single_robot_env

__all__ = ["aec_env", "TavcAECEnv", "single_robot_env", "SingleRobotEnv", "policies",
           "OBSERVATIONS", "RENDER_MODES"]

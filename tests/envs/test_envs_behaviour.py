"""What an agent sees: decisions in time order, rewards, breakdowns, additions, errors."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("pettingzoo", reason='tavc_sched.envs needs the rl extra: pip install ".[rl]"')
pytest.importorskip("gymnasium", reason='tavc_sched.envs needs the rl extra: pip install ".[rl]"')

from tavc_sched._errors import ModelError  # noqa: E402
from tavc_sched.envs import aec_env, policies, single_robot_env  # noqa: E402
from tavc_sched.model import model_path  # noqa: E402
from tavc_sched.simulation.scenario import Scenario, load_scenario  # noqa: E402

EVENTS = Scenario.from_mapping({
    "circuits": [{"name": "a", "value": 100.0, "source": [1, 1], "sink": [6, 1]},
                 {"name": "b", "value": 50.0, "source": [1, 5], "sink": [6, 5]}],
    "robots": {"count": 3, "speed": 0.25},
    "events": [{"at_hours": 0.1, "kind": "remove_robot", "robot": "r2"},
               {"at_hours": 0.15, "kind": "add_robot", "speed": 0.25, "circuit": "b"}]})


@pytest.fixture(scope="module")
def base():
    return load_scenario(model_path("scenarios/base.toml"))


def _run(env, seed=1, action=lambda agent, obs: 0):
    """Play an episode; the (time, agent, obs, reward, terminated, truncated) of each turn."""
    env.reset(seed=seed)
    turns = []
    for agent in env.agent_iter():
        obs, reward, term, trunc, _info = env.last()
        turns.append((env.now, agent, obs, reward, term, trunc))
        env.step(None if term or trunc else action(agent, obs))
    return turns


def test_agents_decide_in_simulated_time_order(base):
    turns = [t for t in _run(aec_env(base, hours=0.3)) if not (t[4] or t[5])]
    times = [t[0] for t in turns]
    assert times == sorted(times) and times[-1] > 0
    assert {t[1] for t in turns[:6]} == {f"robot_{i}" for i in range(6)}  # all at t = 0
    assert all(t[2] == 2 for t in turns[:6])  # "none yet" is K = 2
    assert all(t[2] == 0 for t in turns[6:])  # every traversal was of circuit 0


def test_rewards_are_the_learners_rewards(base):
    env = aec_env(base, hours=0.5)
    paid = sum(t[3] for t in _run(env, action=lambda a, o: int(a[-1]) % 2))
    log = env.trial_log()
    scale = base.learner.reward_scale
    assert math.isclose(paid, log.traversals["reward"].sum() * scale, rel_tol=1e-12)
    w = log.traversals["value"] / log.traversals["duration_s"]
    assert np.allclose(w, log.traversals["reward"])  # Eq. 8: w / t per second
    raw = aec_env(base, hours=0.5, reward_scale=1.0)
    assert math.isclose(sum(t[3] for t in _run(raw, action=lambda a, o: int(a[-1]) % 2)),
                        log.traversals["reward"].sum(), rel_tol=1e-12)


def test_a_breakdown_terminates_and_an_addition_adds_an_agent():
    env = aec_env(EVENTS, hours=0.3, seed=2)
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2", "robot_3"]
    turns = _run(env)
    ends = {t[1]: t for t in turns if t[4] or t[5]}
    assert ends["robot_1"][4] and not ends["robot_1"][5]  # r2 broke down: terminated
    assert math.isclose(ends["robot_1"][0], 0.1 * 3600, abs_tol=60)
    assert all(ends[a][5] for a in ("robot_0", "robot_2", "robot_3"))  # truncated at horizon
    first = next(t for t in turns if t[1] == "robot_3")
    assert first[0] >= 0.15 * 3600 and first[2] == 2  # joins at 0.15 h, no state yet
    assert env.agents == []


def test_rich_observation_and_ansi(base):
    env = aec_env(base, hours=0.3, observation="rich", render_mode="ansi")
    turns = _run(env)
    later = [t for t in turns if t[0] > 0 and not (t[4] or t[5])]
    obs = later[0][2]
    assert obs["since_decision"][0] == pytest.approx(obs["last_traversal"][0], rel=1e-5)
    assert obs["last_traversal"][0] > 0
    line = env.render()
    assert line.startswith("t=") and "state" in line and "robot_5=" in line


def test_single_robot_view_pays_its_own_traversals(base):
    env = single_robot_env(base, robot="robot_2", others="random", hours=0.5)
    obs, _ = env.reset(seed=8)
    total, done = 0.0, False
    while not done:
        obs, reward, term, trunc, _ = env.step(1)
        total += reward
        done = term or trunc
    tr = env.trial_log().traversals
    mine = tr[tr["robot"] == 2]
    assert (mine["circuit"] == 1).all()
    assert math.isclose(total, mine["reward"].sum() * base.learner.reward_scale, rel_tol=1e-12)


def test_reset_seeds(base):
    env = aec_env(base, hours=0.2)
    a = [t[0] for t in _run(env, seed=3)]
    b = [t[0] for t in _run(env, seed=3)]
    env.reset()  # the next episode: another trial
    c = [t[0] for t in _run(env, seed=None)]
    assert a == b and a != c


@pytest.mark.parametrize(("kwargs", "key"), [
    ({"backend": "gazebo"}, "backend"), ({"observation": "pixels"}, "observation"),
    ({"render_mode": "window"}, "render_mode"), ({"hours": -1.0}, "hours"),
    ({"learner": "tavc"}, "learner"), ({"reward_scale": 0.0}, "reward_scale")])
def test_bad_arguments_name_their_key(base, kwargs, key):
    with pytest.raises(ValueError) as err:
        aec_env(base, **kwargs)
    assert isinstance(err.value, ModelError) and err.value.key == key


@pytest.mark.parametrize(("kwargs", "key"), [({"robot": "r9"}, "robot"),
                                             ({"others": "greedy"}, "others"),
                                             ({"others": 3}, "others")])
def test_bad_single_robot_arguments(base, kwargs, key):
    with pytest.raises(ModelError) as err:
        single_robot_env(base, **kwargs)
    assert err.value.key == key


def test_a_bad_action_names_the_key(base):
    env = aec_env(base, hours=0.1)
    env.reset(seed=0)
    for bad in (2, -1, "high", 0.5, None):
        with pytest.raises(ModelError) as err:
            env.step(bad)
        assert err.value.key == "action"
    env.step(np.int32(1))


def test_toolkit_policy_needs_a_learner(base):
    env = aec_env(base, hours=0.1)
    env.reset(seed=0)
    with pytest.raises(ModelError) as err:
        policies.ToolkitPolicy(env)("robot_0")
    assert err.value.key == "learner"


def test_without_pettingzoo_the_import_names_the_extra():
    code = ("import sys; sys.modules['pettingzoo'] = None\n"
            "try:\n    import tavc_sched.envs\nexcept ImportError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert 'pip install ".[rl]"' in out

"""The environment runs the toolkit's trial (issue 31): no second simulator.

The toolkit's own learner, driving every agent through the AEC environment with the
same seed (so the same initial Q-tables and draws), gives the trial ``simulate`` gives
with the decisions made in Python (``fast=False``): the same TrialLog, table by table
(``tests/trial_digest.py``). Every shipped queueing scenario is checked, a continued
trial (the vacancy experiment: base's end state, then a breakdown) and the spatial
backend too.
"""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("pettingzoo", reason='tavc_sched.envs needs the rl extra: pip install ".[rl]"')
pytest.importorskip("gymnasium", reason='tavc_sched.envs needs the rl extra: pip install ".[rl]"')

from trial_digest import log_digests  # noqa: E402

from tavc_sched.envs import aec_env, policies  # noqa: E402
from tavc_sched.simulation.analysis.metrics import state_time  # noqa: E402
from tavc_sched.simulation.backends.queueing.engine import simulate  # noqa: E402
from tavc_sched.simulation.backends.spatial.backend import simulate as spatial_simulate  # noqa: E402
from tavc_sched.simulation.scenario import load_scenario  # noqa: E402

SCENARIOS = sorted((Path(__file__).resolve().parents[2] / "models" / "scenarios").glob("*.toml"))


def _differ(a, b) -> list[str]:
    da, db = log_digests(a), log_digests(b)
    return [part for part in da if da[part] != db[part]]


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_toolkit_learner_through_the_env_is_simulate(path):
    sc = load_scenario(path)
    hours = 0.3 if sc.robots and len(sc.robots) > 20 else 1.0
    env = aec_env(sc, hours=hours, learner="scenario")
    log = policies.play(env, policies.ToolkitPolicy(env), seed=11)
    ref = simulate(sc, 11, hours=hours, fast=False)
    assert len(ref.traversals) > 0
    assert _differ(log, ref) == []
    # The same state-time table to the last digit, then (the digests say so already).
    assert state_time(log).equals(state_time(ref))


@pytest.mark.parametrize("policy", ["frozen", "random"])
def test_frozen_twin_and_random_through_the_env(policy):
    sc = load_scenario(SCENARIOS[[p.stem for p in SCENARIOS].index("base")])
    spec = policies.learner_for(sc, policy)
    env = aec_env(sc, hours=1.0, learner=spec)
    log = policies.play(env, policies.ToolkitPolicy(env), seed=5)
    assert _differ(log, simulate(sc, 5, hours=1.0, learner=spec, fast=False)) == []


def test_a_continued_trial_with_a_breakdown():
    names = [p.stem for p in SCENARIOS]
    base = load_scenario(SCENARIOS[names.index("base")])
    vacancy = load_scenario(SCENARIOS[names.index("vacancy")])
    start = simulate(base, 3, hours=1.0).end_state
    env = aec_env(vacancy, hours=0.5, start=start, learner="scenario")
    log = policies.play(env, policies.ToolkitPolicy(env), seed=4)
    ref = simulate(vacancy, 4, hours=0.5, start=start, fast=False)
    assert (ref.events["kind"] == "remove_robot").any()
    assert _differ(log, ref) == []


@pytest.mark.parametrize("name", ["spatial_base", "spatial_vacancy"])
def test_spatial_backend_through_the_env(name):
    sc = load_scenario(SCENARIOS[[p.stem for p in SCENARIOS].index(name)])
    env = aec_env(sc, backend="spatial", hours=0.05, learner="scenario")
    log = policies.play(env, policies.ToolkitPolicy(env), seed=2)
    ref = spatial_simulate(sc, 2, hours=0.05)
    assert len(ref.traversals) > 0
    assert _differ(log, ref) == []

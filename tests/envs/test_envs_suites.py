"""The field's own test suites on every shipped scenario (issue 31).

PettingZoo's ``api_test``, ``seed_test`` and ``render_test`` on the AEC environment and
Gymnasium's ``check_env`` on the single-robot view, for each ``models/scenarios/*.toml``
with the queueing backend, and the spatial ones with the spatial backend too. Horizons
are short (``hours=``) to keep the runtime modest; the suites are called as published,
not tuned. ``max_cycles_test`` does not apply: it needs a Parallel environment
(``parallel_env(max_cycles=...)``), which ``tavc_sched.envs`` deliberately does not
provide (decisions are asynchronous; see the package docstring).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

pytest.importorskip("pettingzoo", reason='tavc_sched.envs needs the rl extra: pip install ".[rl]"')
pytest.importorskip("gymnasium", reason='tavc_sched.envs needs the rl extra: pip install ".[rl]"')

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import api_test, render_test, seed_test  # noqa: E402

from tavc_sched.envs import aec_env, single_robot_env  # noqa: E402
from tavc_sched.simulation.scenario import load_scenario  # noqa: E402

SCENARIOS = sorted((Path(__file__).resolve().parents[2] / "models" / "scenarios").glob("*.toml"))
#: Short horizons: the queueing trials take milliseconds; the spatial ones step at dt.
HOURS = {"queueing": 0.2, "spatial": 0.05}


def _cases():
    for path in SCENARIOS:
        yield pytest.param(path, "queueing", id=f"{path.stem}-queueing")
        if path.stem.startswith("spatial"):
            yield pytest.param(path, "spatial", id=f"{path.stem}-spatial")


def test_the_glob_finds_the_scenarios():
    assert {"base", "vacancy", "no_vacancy", "spatial_base"} <= {p.stem for p in SCENARIOS}


@pytest.fixture(scope="module")
def scenarios():
    return {p: load_scenario(p) for p in SCENARIOS}


@pytest.mark.parametrize(("path", "backend"), list(_cases()))
def test_pettingzoo_api_test(path, backend, scenarios):
    api_test(aec_env(scenarios[path], backend=backend, hours=HOURS[backend]), num_cycles=100)


@pytest.mark.parametrize(("path", "backend"), list(_cases()))
def test_pettingzoo_seed_test(path, backend, scenarios):
    sc = scenarios[path]
    seed_test(lambda: aec_env(sc, backend=backend, hours=HOURS[backend]), num_cycles=100)


@pytest.mark.parametrize(("path", "backend"), list(_cases()))
def test_pettingzoo_render_test(path, backend, scenarios, capsys):
    sc = scenarios[path]
    render_test(lambda render_mode=None: aec_env(sc, backend=backend, hours=HOURS[backend],
                                                 render_mode=render_mode))
    assert "state" in capsys.readouterr().out  # the human mode prints the ansi line


@pytest.mark.parametrize("observation", ["circuit", "rich"])
def test_api_test_rich_observation(observation, scenarios):
    sc = scenarios[SCENARIOS[[p.stem for p in SCENARIOS].index("vacancy")]]
    api_test(aec_env(sc, hours=0.3, observation=observation), num_cycles=100)


def test_max_cycles_test_does_not_apply():
    import tavc_sched.envs as envs

    assert not hasattr(envs, "parallel_env")
    pytest.skip("max_cycles_test needs parallel_env(max_cycles=...): tavc_sched.envs has no "
                "Parallel environment (asynchronous decisions; see its docstring)")


@pytest.mark.parametrize(("path", "backend"), list(_cases()))
def test_gymnasium_check_env_single_robot(path, backend, scenarios):
    env = single_robot_env(scenarios[path], backend=backend, hours=HOURS[backend],
                           render_mode="rgb_array")
    with warnings.catch_warnings():
        # Gymnasium warns that a registered spec is needed to try other render modes.
        warnings.filterwarnings("ignore", message=".*alternative render modes.*")
        check_env(env, skip_render_check=False)


@pytest.mark.parametrize("others", ["tavc", "frozen", "random"])
def test_check_env_with_each_toolkit_policy(others, scenarios):
    sc = scenarios[SCENARIOS[[p.stem for p in SCENARIOS].index("base")]]
    check_env(single_robot_env(sc, others=others, hours=0.2, observation="rich"),
              skip_render_check=True)

"""Fixtures shared by every test folder."""

from __future__ import annotations

import pytest
from subprocesses import checkout_env, default_sigint


@pytest.fixture(name="checkout_env")
def checkout_env_fixture():
    """``checkout_env(**extra)``: a subprocess environment that imports this checkout."""
    return checkout_env


@pytest.fixture(name="default_sigint")
def default_sigint_fixture():
    """``default_sigint``: the ``preexec_fn`` that resets SIGINT in a subprocess."""
    return default_sigint

#: Two circuits, "high" (value 2200) and "low" (value 2000), as scenario TOML.
TWO_CIRCUITS = """
[[circuits]]
name = "high"
value = 2200.0
source = [2.0, 6.0]
sink = [2.5, 1.5]

[[circuits]]
name = "low"
value = 2000.0
source = [10.0, 6.0]
sink = [9.5, 1.5]
"""


def two_circuit_scenario(scenario: str, *, robots: int, queueing: str, arena: str | None = None) -> str:
    """Scenario TOML with the two circuits, ``robots`` robots at 0.25 m/s and a Q learner
    (epsilon 0.1); ``scenario``, ``arena`` and ``queueing`` are the bodies of those tables.
    """
    arena_table = "" if arena is None else f"\n[arena]\n{arena}\n"
    return f"""
[scenario]
{scenario}
{arena_table}{TWO_CIRCUITS}
[robots]
count = {robots}
speed = 0.25

[learner]
kind = "q"
epsilon = 0.1

[queueing]
{queueing}
"""


@pytest.fixture(name="two_circuit_scenario")
def two_circuit_scenario_fixture():
    """``two_circuit_scenario(scenario, robots=..., queueing=..., arena=None)``: TOML text."""
    return two_circuit_scenario

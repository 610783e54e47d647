"""Fixtures shared by every test folder."""

from __future__ import annotations

import pytest
from layouts import TWO_CIRCUITS
from subprocesses import checkout_env, default_sigint


@pytest.fixture(name="checkout_env")
def checkout_env_fixture():
    """``checkout_env(**extra)``: a subprocess environment that imports this checkout."""
    return checkout_env


@pytest.fixture(name="default_sigint")
def default_sigint_fixture():
    """``default_sigint``: the ``preexec_fn`` that resets SIGINT in a subprocess."""
    return default_sigint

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

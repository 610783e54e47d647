"""Bit-identity of the spatial backend: fixed seeds give fixed logs, byte for byte.

The digests below were computed before the kernel was optimised (issue 14, item 3)
and must never change by a speed-up: SHA-256 of ``traversals.to_csv()``,
``visits.to_csv()`` and the exact end poses (``float.hex``) of short trials. The
cases cover the paper's open-floor layout (``base.toml``, what ``tavc reproduce
--backend spatial`` runs), the corner layout (``spatial_base.toml``), an interior wall
with robots added and removed mid-trial and no sight needed for a pick-up, and a
crowded 100-robot hall (many robots per grid cell and in laser range).

A deliberate change of the simulation's semantics (a new behaviour rule, another
random-number order) changes these digests: recompute them with
``digest(name)`` and say so in the commit message.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from tavc_sched.simulation.scenario import Scenario, load_scenario
from tavc_sched.simulation.spatial.backend import simulate

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"

WALLED = {
    "scenario": {"name": "walled", "snapshot_minutes": 2.0},
    "arena": {"width": 12.0, "height": 8.0},
    "circuits": [{"name": "high", "value": 2200.0, "source": [2.0, 6.5], "sink": [2.0, 1.5]},
                 {"name": "low", "value": 2000.0, "source": [10.0, 6.5], "sink": [10.0, 1.5]}],
    "robots": {"count": 5, "speed": 0.3},
    "events": [{"at_hours": 0.02, "kind": "add_robot", "circuit": "low", "speed": 0.2},
               {"at_hours": 0.05, "kind": "remove_robot", "circuit": "high"}],
    "spatial": {"walls": [[6.0, 2.0, 6.0, 6.0], [3.5, 4.0, 4.5, 4.0]], "dwell": 2.0,
                "pickup_needs_sight": False},
}

#: name -> (scenario loader, seed, hours)
CASES = {
    "base": (lambda: load_scenario(SCENARIOS / "base.toml"), 11, 0.25),
    "spatial_base": (lambda: load_scenario(SCENARIOS / "spatial_base.toml"), 12, 0.25),
    "walled": (lambda: Scenario.from_mapping(WALLED), 13, 0.12),
    "large": (lambda: load_scenario(SCENARIOS / "spatial_large.toml"), 14, 0.03),
}

#: SHA-256 digests measured with the kernel before optimisation.
EXPECTED = {
    "base": "be2b964eb139fe9ed5e5fb2825d5d5604e4b4f5fbf2c289ca10f84d562ac9208",
    "spatial_base": "cdc233f933712493a3356acff2412d6fe3589134478538d3d18dc8fd9df13113",
    "walled": "2c907be8a1c1fb125eb0985de9f301f94f305b37843caac7c6a47cc1933751d9",
    "large": "40a4ded33c362155e7af43602ad7202586b396d231ab8e04dff254f14da9151c",
}


def digest(name: str) -> str:
    """SHA-256 over the traversals, visits and exact end poses of case ``name``."""
    load, seed, hours = CASES[name]
    log = simulate(load(), seed, hours=hours)
    h = hashlib.sha256()
    h.update(log.traversals.to_csv().encode())
    h.update(log.visits.to_csv().encode())
    for rob in log.end_state["robots"]:
        h.update(" ".join(float(v).hex() for v in rob["pose"]).encode())
    return h.hexdigest()


@pytest.mark.parametrize("name", sorted(CASES))
def test_same_seed_same_bytes(name):
    assert digest(name) == EXPECTED[name]

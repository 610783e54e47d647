"""The two-circuit layout most tests use, written once (as TOML and as a mapping).

"high" (value 2200) and "low" (value 2000): the paper's circuits in the coordinates of
``models/scenarios/paper_base.toml``. ``conftest.py`` offers the TOML through the
``two_circuit_scenario`` fixture.
"""

from __future__ import annotations

import copy
from typing import Any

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

_TWO = [{"name": "high", "value": 2200.0, "source": [2.0, 6.0], "sink": [2.5, 1.5]},
        {"name": "low", "value": 2000.0, "source": [10.0, 6.0], "sink": [9.5, 1.5]}]


def two_circuits() -> list[dict[str, Any]]:
    """The two circuits as a scenario mapping's ``circuits`` (a fresh copy each call)."""
    return copy.deepcopy(_TWO)

"""Large state spaces are reported by their visited states, never enumerated.

A hundred robots on twelve circuits have C(111, 11) = 4.7e14 states; listing them hung
``tavc simulate models/scenarios/spatial_large.toml`` after the trial had finished.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import pandas as pd
import pytest

from tavc_sched._errors import ModelError
from tavc_sched.simulation.analysis import metrics
from tavc_sched.simulation.analysis.metrics import MAX_LISTED_STATES, StateSpace, possible_states


def test_size_is_the_number_of_labels():
    # Compositions of n into k parts: C(n + k - 1, k - 1); 3 robots on 3 circuits: C(5, 2) = 10.
    space = StateSpace("circuit", 3)
    assert space.size({None: 3}) == math.comb(5, 2) == len(space.labels({None: 3}))
    # Groups 2 and 3 counted on one circuit: (2 + 1)(3 + 1) = 12 states.
    groups = StateSpace("group", 2, ("a", "b"))
    assert groups.size({"a": 2, "b": 3}) == 12 == len(groups.labels({"a": 2, "b": 3}))


def test_labels_match_the_brute_force_product():
    import itertools

    space = StateSpace("circuit", 4)
    brute = sorted(c for c in itertools.product(range(6), repeat=4) if sum(c) == 5)
    assert space.labels({None: 5}) == [":".join(map(str, c)) for c in brute]


def test_too_many_states_are_refused_not_enumerated():
    space = StateSpace("circuit", 12)
    assert space.size({None: 100}) > MAX_LISTED_STATES
    with pytest.raises(ModelError, match="too many to list"):
        space.labels({None: 100})
    with pytest.raises(ModelError, match="too many to list"):
        possible_states(["100"], space)


def test_large_trial_lists_only_visited_states():
    # 12 circuits, 20 robots: C(31, 11) = 8.5e7 states, two of them visited.
    n = 20
    visits = pd.DataFrame({
        "time_s": [0.0] * n + [50.0],
        "robot": [*range(n), 0],
        "circuit": [i % 12 for i in range(n)] + [1],
        "target": ["sink"] * (n + 1),
    })
    log = SimpleNamespace(
        robots=pd.DataFrame({"robot": range(n), "added_s": [0.0] * n}), visits=visits,
        traversals=pd.DataFrame(columns=["circuit", "value", "end_s"]), n_circuits=12,
        duration_s=100.0)
    out = metrics.state_time(log)
    # Robots 0..19 on circuits i % 12: circuits 0-7 hold two robots, 8-11 one; at 50 s
    # robot 0 moves from circuit 0 to 1.
    first = ":".join(["2"] * 8 + ["1"] * 4)
    second = ":".join(["1", "3"] + ["2"] * 6 + ["1"] * 4)
    assert dict(zip(out["state"], out["share_pct"], strict=True)) == {first: 50.0, second: 50.0}

"""Bit-identity of the spatial backend: fixed seeds give fixed logs, byte for byte.

The digests below were computed before the kernel was optimised (issue 14, item 3)
and must never change by a speed-up: per-table digests of the raw values of
``traversals`` and ``visits`` (``trial_digest.py``) and of the exact end poses
(``float.hex``) of short trials. The
cases cover the paper's open-floor layout (``base.toml``, what ``tavc reproduce
--backend spatial`` runs), the corner layout (``spatial_base.toml``), an interior wall
with robots added and removed mid-trial and no sight needed for a pick-up, and a
crowded 100-robot hall (many robots per grid cell and in laser range).

A deliberate change of the simulation's semantics (a new behaviour rule, another
random-number order) changes these digests: recompute them with
``digest(name)`` and say so in the commit message. They also assume this platform's
maths library (glibc on x86-64): another ``libm`` may round a sine differently, and
after a few thousand steps the trajectories part.

Below them, the fast paths are checked against the plain computations they replace,
value for value (``==`` on floats, not approx): the laser (:func:`scan` over
:func:`near_walls`, against one :func:`cast` per beam over every wall) and the
avoidance search of :func:`steer` (walk outwards from the goal, against a scan of
every beam for the least cost).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import pytest
from trial_digest import table_digest

from tavc_sched.simulation.backends.spatial.backend import simulate
from tavc_sched.simulation.backends.spatial.behaviours import (
    beam_angle,
    beam_directions,
    corridor_free,
    hit_points,
    steer,
)
from tavc_sched.simulation.backends.spatial.params import (
    P_AVOID_LOOKAHEAD,
    P_AVOID_MARGIN,
    P_LASER_FOV,
    P_LASER_RANGE,
    P_RADIUS,
    SpatialParams,
)
from tavc_sched.simulation.backends.spatial.sensing import (
    cast,
    line_of_sight_near,
    near_walls,
    scan,
)
from tavc_sched.simulation.scenario import Scenario, load_scenario

SCENARIOS = Path(__file__).resolve().parents[4] / "models" / "scenarios"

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

#: Digests (trial_digest.py: raw values, not pandas' CSV text) of each case's traversals,
#: visits and exact end poses (float.hex), taken when the earlier whole-case SHA-256
#: digests, measured with the kernel before it was optimised, still held.
EXPECTED = {
    "base": {"traversals": "9495d0103ee85537", "visits": "7b00d37128ae3a2f",
             "poses": "b543446cd725eb24"},
    "spatial_base": {"traversals": "a0a9f9ee6f1a441d", "visits": "44c3a68d7555027c",
                     "poses": "94930cfbb21a6622"},
    "walled": {"traversals": "8c3947fadf5be66a", "visits": "103f445128672361",
               "poses": "ed5106e45ef80c69"},
    "large": {"traversals": "80549c6b15c736e1", "visits": "0ec3e78d72e15fc1",
              "poses": "deef145099efb49b"},
}


def digest(name: str) -> dict[str, str]:
    """Digests of the traversals, visits and exact end poses of case ``name``."""
    load, seed, hours = CASES[name]
    log = simulate(load(), seed, hours=hours)
    poses = " ".join(float(v).hex() for rob in log.end_state["robots"] for v in rob["pose"])
    return {"traversals": table_digest(log.traversals), "visits": table_digest(log.visits),
            "poses": hashlib.sha256(poses.encode()).hexdigest()[:16]}


@pytest.mark.parametrize("name", sorted(CASES))
def test_same_seed_same_bytes(name):
    got = digest(name)
    assert got == EXPECTED[name], f"{name}: changed: {[k for k in got if got[k] != EXPECTED[name][k]]}"


# A 12 m x 8 m arena with interior walls, among them segments whose lines robots cross
# (grazing rays) and a zero-length one.
ARENA = np.array([[0, 0, 12, 0], [12, 0, 12, 8], [12, 8, 0, 8], [0, 8, 0, 0],
                  [6, 2, 6, 6], [3.5, 4, 4.5, 4], [1, 7, 11, 1], [9, 6.5, 9, 6.5]], float)


def test_laser_equals_cast_per_beam():
    rng = np.random.default_rng(5)
    n_b, radius, max_range = 31, 0.2333, 5.0
    cos_b, sin_b = np.empty(n_b), np.empty(n_b)
    beam_directions(math.pi, cos_b, sin_b)
    others = np.column_stack([rng.uniform(0.3, 11.7, 40), rng.uniform(0.3, 7.7, 40),
                              np.zeros(40)])
    idx, ranges = np.empty(len(ARENA), np.int64), np.empty(n_b)
    dxs, dys = np.empty(n_b), np.empty(n_b)
    points = [(rng.uniform(0.3, 11.7), rng.uniform(0.3, 7.7)) for _ in range(400)]
    # On the lines of interior walls, beyond their ends, and at a wall's end.
    points += [(1.0 + k * 0.5, 4.0) for k in range(6)] + [(6.0, 7.5), (6.0, 0.5), (3.5, 4.0)]
    for x, y in points:
        th = rng.uniform(-math.pi, math.pi)
        if rng.uniform() < 0.2:
            th = rng.integers(-4, 5) * math.pi / 4  # beams along the walls' directions
        cth, sth = math.cos(th), math.sin(th)
        dxs[:] = cth * cos_b - sth * sin_b
        dys[:] = sth * cos_b + cth * sin_b
        cands = rng.choice(40, size=rng.integers(0, 6), replace=False).astype(np.int64)
        nw = near_walls(x, y, max_range, ARENA, idx)
        scan(x, y, dxs, dys, max_range, ARENA, idx, nw, others, radius, cands, len(cands),
             ranges)
        want = [cast(x, y, dxs[b], dys[b], max_range, ARENA, others, radius, cands,
                     len(cands)) for b in range(n_b)]
        assert ranges.tolist() == want, (x, y, th)
        for tx, ty in [(2.0, 6.5), (10.0, 1.5), (9.0, 6.5)]:
            d = math.hypot(tx - x, ty - y)
            if d <= max_range and d > 1e-12:
                near = cast(x, y, (tx - x) / d, (ty - y) / d, d, ARENA, others, radius,
                            cands, len(cands)) >= d
                assert line_of_sight_near(x, y, tx, ty, ARENA, idx, nw, others, radius,
                                          cands, len(cands)) == near


def _least_cost_free_beam(goal, length, ranges, hx, hy, p):
    """The avoidance search as first written: every beam, least cost wins."""
    n, fov = len(ranges), p[P_LASER_FOV]
    best, heading = 1.0e30, None
    for b in range(n):
        a = beam_angle(b, n, fov)
        cost = abs(a - goal)
        if a < goal:
            cost -= 1e-9
        if cost < best and corridor_free(a, length, ranges, hx, hy, p[P_LASER_RANGE],
                                         p[P_RADIUS] + p[P_AVOID_MARGIN]):
            best, heading = cost, a
    return heading


def test_avoidance_picks_the_least_cost_free_beam():
    rng = np.random.default_rng(6)
    p = SpatialParams(avoid_margin=0.21).packed()
    n_b = 31
    cos_b, sin_b = np.empty(n_b), np.empty(n_b)
    beam_directions(p[P_LASER_FOV], cos_b, sin_b)
    hx, hy = np.empty(n_b), np.empty(n_b)
    beams = [beam_angle(b, n_b, p[P_LASER_FOV]) for b in range(n_b)]
    found = not_found = 0
    for _ in range(3000):
        ranges = np.full(n_b, p[P_LASER_RANGE])
        for _ in range(rng.integers(1, 6)):  # a few obstacles, some wide
            b0 = rng.integers(n_b)
            ranges[b0:b0 + rng.integers(1, 12)] = rng.uniform(0.3, 1.5)
        hit_points(ranges, cos_b, sin_b, hx, hy)
        k = rng.integers(n_b - 1)
        goal = rng.choice([rng.uniform(-0.5, 0.5) * p[P_LASER_FOV], beams[k],
                           # (nearly) the same cost for the beams either side
                           0.5 * (beams[k] + beams[k + 1]) + 5e-10])
        dist = rng.choice([1.0e30, rng.uniform(0.2, 3.0)])
        v, omega, avoided, heading = steer(goal, dist, ranges, hx, hy, cos_b, sin_b, 0.25, p)
        if not avoided:
            continue
        length = min(p[P_AVOID_LOOKAHEAD], dist) + p[P_RADIUS]
        want = _least_cost_free_beam(goal, length, ranges, hx, hy, p)
        if want is None:  # no free beam: turn on the spot
            assert v == 0.0 and abs(heading) == 0.5 * p[P_LASER_FOV]
            not_found += 1
        else:
            assert heading == want
            found += 1
    assert found > 500 and not_found > 20

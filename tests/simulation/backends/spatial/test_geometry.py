"""Geometry primitives against hand-derived values, and the grid against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tavc_sched.simulation.backends.spatial.behaviours import beam_directions
from tavc_sched.simulation.backends.spatial.sensing import (
    INF,
    build_grid,
    gather,
    laser_scan,
    line_of_sight,
    min_clearance,
    overlaps,
    point_segment_distance,
    ray_disc,
    ray_segment,
)

BOX = np.array([[0, 0, 4, 0], [4, 0, 4, 2], [4, 2, 0, 2], [0, 2, 0, 0]], dtype=float)
NONE = np.zeros(0, np.int64)


def test_ray_segment_hits_and_misses():
    # Ray from the origin along (1, 1)/sqrt 2 meets the vertical x = 3 at (3, 3): t = 3 sqrt 2.
    d = 1 / math.sqrt(2)
    assert ray_segment(0.0, 0.0, d, d, 3.0, 0.0, 3.0, 5.0) == pytest.approx(3 * math.sqrt(2))
    # Segment ends at y = 2 < 3: miss. Parallel: miss. Behind: miss.
    assert ray_segment(0.0, 0.0, d, d, 3.0, 0.0, 3.0, 2.0) == INF
    assert ray_segment(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 5.0, 1.0) == INF
    assert ray_segment(0.0, 0.0, -1.0, 0.0, 2.0, -1.0, 2.0, 1.0) == INF


def test_ray_disc_tangent_and_offset():
    # Disc at (3, 0.3) radius 0.5 along +x: first hit where y = 0, (x-3)^2 = 0.25 - 0.09,
    # x = 3 - 0.4 = 2.6.
    assert ray_disc(0.0, 0.0, 1.0, 0.0, 3.0, 0.3, 0.5) == pytest.approx(2.6)
    assert ray_disc(0.0, 0.0, 1.0, 0.0, 3.0, 0.6, 0.5) == INF
    assert ray_disc(0.0, 0.0, -1.0, 0.0, 3.0, 0.0, 0.5) == INF


def test_point_segment_distance_end_and_interior():
    assert point_segment_distance(3.0, 4.0, 0.0, 0.0, -1.0, 0.0) == pytest.approx(5.0)
    assert point_segment_distance(0.5, 2.0, 0.0, 0.0, 1.0, 0.0) == pytest.approx(2.0)


def test_laser_sees_walls_and_a_robot():
    # Robot at (1, 1) facing +x; another robot (r = 0.2) at (2.5, 1): beam 0 deg hits at
    # 2.5 - 0.2 - 1 = 1.3; +-90 deg hit the walls 1 m away; +-45 deg hit y = 0 / y = 2 at
    # sqrt 2 (the box is 4 m long, so x = 2 < 4).
    pose = np.array([[2.5, 1.0, 0.0]])
    r = np.empty(5)
    cos_b, sin_b = np.empty(5), np.empty(5)
    beam_directions(math.pi, cos_b, sin_b)   # -90, -45, 0, 45, 90 degrees
    laser_scan(1.0, 1.0, 1.0, 0.0, cos_b, sin_b, 5.0, BOX, pose, 0.2, np.array([0]), 1, r)
    assert r == pytest.approx([1.0, math.sqrt(2), 1.3, math.sqrt(2), 1.0])


def test_line_of_sight_blocked_by_robot_not_by_distance():
    pose = np.array([[2.0, 1.0, 0.0]])
    assert not line_of_sight(1.0, 1.0, 3.0, 1.0, BOX, pose, 0.2, np.array([0]), 1)
    assert line_of_sight(1.0, 1.0, 3.0, 1.5, BOX, pose, 0.2, np.array([0]), 1)
    assert line_of_sight(1.0, 1.0, 3.0, 1.0, BOX, pose, 0.2, NONE, 0)


def test_overlaps_walls_and_robots():
    pose = np.array([[1.0, 1.0, 0.0], [1.45, 1.0, 0.0]])
    active = np.array([True, True])
    cands = np.array([0, 1])
    # Robot 0 vs robot 1: centres 0.45 apart < 2 * 0.25: overlap; with r = 0.2: free.
    assert overlaps(1.0, 1.0, 0, 0.25, BOX, pose, active, cands, 2)
    assert not overlaps(1.0, 1.0, 0, 0.2, BOX, pose, active, cands, 2)
    assert overlaps(0.1, 1.0, -1, 0.2, BOX, pose, active, NONE, 0)  # wall x = 0
    assert min_clearance(pose, active, BOX, 0.2) == pytest.approx(0.05)


def test_grid_gather_is_a_superset_of_the_true_neighbours():
    rng = np.random.default_rng(4)
    n = 300
    pose = np.column_stack([rng.uniform(0, 40, n), rng.uniform(0, 30, n), np.zeros(n)])
    active = rng.random(n) < 0.9
    cell, nx, ny = 2.5, 16, 12
    start = np.zeros(nx * ny + 1, np.int64)
    items = np.zeros(n, np.int64)
    build_grid(pose, active, 0.0, 0.0, cell, nx, ny, start, items)
    out = np.zeros(n, np.int64)
    for i in range(0, n, 7):
        got = set(out[: gather(pose[i, 0], pose[i, 1], 3.0, i, 0.0, 0.0, cell, nx, ny,
                               start, items, out)].tolist())
        d = np.hypot(pose[:, 0] - pose[i, 0], pose[:, 1] - pose[i, 1])
        truth = {j for j in range(n) if j != i and active[j] and d[j] <= 3.0}
        assert truth <= got
        assert all(active[j] for j in got)
        # Not the whole population: the grid prunes.
        assert len(got) < active.sum() / 4

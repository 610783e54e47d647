"""Kinematics, blocking, behaviours and determinism of the kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tavc_sched.simulation.backends.spatial import kernel as K
from tavc_sched.simulation.backends.spatial.behaviours import MODE_LOCATION, MODE_WALL
from tavc_sched.simulation.backends.spatial.params import SpatialParams
from tavc_sched.simulation.backends.spatial.sensing import min_clearance
from tavc_sched.simulation.backends.spatial.world import World, place_robots

# Noise-free motion and odometry, so the geometry can be derived by hand.
QUIET = SpatialParams(motor_noise=0.0, odom_trans_sigma=0.0, odom_rot_sigma=0.0)


@pytest.mark.parametrize("speed", [0.2, 0.25, 0.3])
def test_straight_line_travel_time_is_distance_over_speed(harness, speed):
    # Robot at (1.013, 4) facing +x, source at (9, 4): it must come closer than reach = 1,
    # i.e. cover more than 6.987 m, with zero heading error and nothing in the way, so at
    # full speed the pick-up is at the end of step ceil(6.987 / (speed dt)) (the start is
    # chosen so that no speed lands exactly on the disc's edge).
    w = World.from_layout(12, 8, [((9.0, 4.0), (11.0, 7.0))])
    h = harness(w, [(1.013, 4.0, 0.0)], [0], speed=speed, params=QUIET)
    while not h.visits and h.step < 600:
        h.run(h.step + 1)
    t_pick = h.visits[0][0]
    expected = math.ceil(6.987 / (speed * QUIET.dt)) * QUIET.dt
    assert t_pick == pytest.approx(expected, abs=1e-9)
    assert h.pose[0, 1] == pytest.approx(4.0, abs=1e-12)  # never left the line
    assert h.pose[0, 0] == pytest.approx(1.013 + speed * t_pick, abs=1e-9)


def test_single_robot_traversal_time_matches_the_geometry(harness):
    # Source (3, 6.5), sink (3, 1.5): d = 5 m. Per leg the robot drives between the two
    # reach discs, d - 2 reach = 3 m at 0.25 m/s = 12 s, after turning round: with the
    # "turn first" rule it turns pi/2 on the spot at the turn-rate limit (1.5 s at
    # 60 deg/s) and then ramps up linearly over the next pi/3 (1 s), losing half of it
    # (0.5 s). Predicted traversal: 2 (12 + 1.5 + 0.5) = 28 s. Neglected, per leg: the
    # step quantisation of arrival (<= dt), of the ramp (<= dt), and the curvature of the
    # path while it ramps (at most the 0.125 m covered then, 0.5 s): tolerance
    # 2 (0.1 + 0.1 + 0.5) = 1.4 s.
    w = World.from_layout(12, 8, [((3.0, 6.5), (3.0, 1.5))])
    h = harness(w, [(3.0, 3.0, math.pi / 2)], [0], params=QUIET)
    h.run(int(600 / QUIET.dt))
    t = h.traversal_times()
    assert len(t) >= 15
    assert t.mean() == pytest.approx(28.0, abs=1.4)
    assert t.std() < 0.2  # alone, every traversal is the same


RECKLESS = SpatialParams(avoid_lookahead=0.01, avoid_margin=0.0, headway=0.001)


@pytest.mark.parametrize("p", [SpatialParams(), RECKLESS], ids=["default", "reckless"])
def test_no_overlap_ever_in_a_crowd(harness, p):
    # 24 robots on two circuits of a 6 m x 4 m arena. With the default behaviours they
    # crowd; "reckless" robots (no look-ahead, no headway) drive into each other, so only
    # the kernel's blocking keeps bodies apart. The invariant is checked after every step
    # with the independent O(R^2) clearance.
    w = World.from_layout(6, 4, [((1.0, 3.0), (5.0, 1.0)), ((1.0, 1.0), (5.0, 3.0))])
    ks = [i % 2 for i in range(24)]
    poses = place_robots(w, ks, p, np.random.default_rng(2))
    h = harness(w, poses, ks, params=p)
    active = np.ones(24, bool)
    worst = math.inf
    start = h.pose.copy()
    for s in range(1, 1501):
        h.run(s)
        worst = min(worst, min_clearance(h.pose, active, w.walls, p.radius))
        assert worst >= 0.0, f"overlap at step {s}"
    if p is RECKLESS:
        assert worst < 0.005  # bodies really were pressed together
    assert np.hypot(*(h.pose[:, :2] - start[:, :2]).T).mean() > 1.0  # and moved
    assert len(h.visits) > 10


def test_mean_traversal_time_rises_with_robots_on_a_circuit(harness):
    w = World.from_layout(12, 8, [((3.0, 6.5), (3.0, 1.5))])
    p = SpatialParams()
    means = []
    for n in (1, 3, 6):
        poses = place_robots(w, [0] * n, p, np.random.default_rng(n))
        h = harness(w, poses, [0] * n, params=p)
        h.run(int(1800 / p.dt))
        means.append(h.traversal_times().mean())
    assert means[0] < means[1] < means[2]
    assert means[2] > 1.2 * means[0]


def test_same_seed_same_trajectory_other_seed_other(harness):
    w = World.from_layout(12, 8, [((3.0, 6.5), (3.0, 1.5)), ((9.0, 6.5), (9.0, 1.5))])
    p = SpatialParams()
    poses = place_robots(w, [0, 0, 0, 1, 1, 1], p, np.random.default_rng(0))
    runs = []
    for seed in (5, 5, 6):
        h = harness(w, poses, [0, 0, 0, 1, 1, 1], params=p, seed=seed)
        h.run(int(300 / p.dt))
        runs.append((h.pose.copy(), h.visits))
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1] == runs[1][1]
    assert not np.array_equal(runs[0][0], runs[2][0])


def test_target_location_approach_when_out_of_range(harness):
    # Target 9 m away, laser range 5 m: not visible, the estimate is good -> location
    # approach, heading east.
    w = World.from_layout(12, 8, [((10.0, 4.0), (11.0, 7.0))])
    h = harness(w, [(1.0, 4.0, 0.3)], [0], params=QUIET)
    h.run(1)
    assert h.istate[0, K.I_MODE] == MODE_LOCATION
    assert h.istate[0, K.I_LOCALISED] == 1


def test_bad_estimate_triggers_wall_following_until_a_target_is_seen(harness):
    # True heading east, the estimate says west. The source (2, 4) is 4 m west: in view
    # from the estimate but behind the real robot, so not seen -> localisation deemed
    # inaccurate, wall following. Wall following eventually brings a target into view,
    # which resets the estimate to the true pose.
    w = World.from_layout(12, 8, [((2.0, 4.0), (11.0, 7.5))])
    h = harness(w, [(6.0, 4.0, 0.0)], [0], params=QUIET)
    h.est[0] = (6.0, 4.0, math.pi)
    h.run(1)
    assert h.istate[0, K.I_LOCALISED] == 0
    assert h.istate[0, K.I_MODE] == MODE_WALL
    modes = set()
    for s in range(2, int(300 / QUIET.dt)):
        h.run(s)
        modes.add(int(h.istate[0, K.I_MODE]))
        if h.istate[0, K.I_LOCALISED] == 1:
            break
    assert h.istate[0, K.I_LOCALISED] == 1
    # Reset to the true pose, then one step of (noisy) odometry.
    assert np.hypot(*(h.est[0, :2] - h.pose[0, :2])) < 0.01
    assert MODE_WALL in modes


def test_blocked_robot_backs_off_after_stuck_after_seconds(harness):
    # A 0.6 m corridor (y = 3.7 .. 4.3) with robot B parked at x = 3 (waiting for a
    # decision, so it never moves). A drives east from x = 1.5 towards a source beyond;
    # when B enters its look-ahead corridor and no direction is free (the corridor
    # walls) it stops and turns on the spot; after stuck_after = 4 s of no progress it
    # reverses at half speed for 1.5 s: at most 0.5 * 0.25 * 1.5 = 0.19 m back.
    p = SpatialParams(motor_noise=0.0, stuck_after=4.0)
    w = World.from_layout(12, 8, [((10.0, 4.0), (11.0, 7.0))],
                          walls=[(1.0, 3.7, 8.0, 3.7), (1.0, 4.3, 8.0, 4.3)])
    h = harness(w, [(1.5, 4.0, 0.0), (3.0, 4.0, 0.0)], [0, 0], params=p)
    h.istate[1, K.I_CIRCUIT] = -1
    xs = []
    for s in range(1, int(20 / p.dt)):
        h.run(s)
        xs.append(h.pose[0, 0])
    xs = np.array(xs)
    assert xs.max() < 3.0 - 2 * p.radius + 1e-9  # never into B
    stop = int(np.argmax(xs))  # where it first stood closest to B
    backed = np.nonzero(xs[stop:] < xs[stop] - 0.1)[0]
    assert len(backed) > 0, "never backed off"
    # It waited (no progress) at least stuck_after before backing off.
    assert backed[0] * p.dt >= p.stuck_after - 1.0
    first_back_off = stop + backed[0]
    episode = xs[stop: first_back_off + int(p.reverse_time / p.dt) + 1]
    assert episode.min() >= xs[stop] - 0.5 * 0.25 * p.reverse_time - 1e-9

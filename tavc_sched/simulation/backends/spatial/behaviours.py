"""The behaviour-based controller of paper §4.5, as numba functions.

Four low-level behaviours, arbitrated by priority every time step:

1. **obstacle avoidance** -- if the laser sees an obstacle in the corridor the robot's
   body would sweep along the desired heading (up to ``avoid_lookahead`` metres, or to
   the target if nearer), steer to the free beam direction closest to the desired one;
   if none is free, turn on the spot towards the more open side. The escape heading
   is kept (in world coordinates) for ``avoid_commit`` seconds: without that commitment
   a robot whose goal lies just outside its field of view alternates between turning
   to the goal and turning away from the obstacle, and two robots can lock each other
   forever;
2. **visible target approach** -- the desired target is in the laser's field of view,
   within range and in line of sight: head for it;
3. **target location approach** -- otherwise, while localisation is deemed accurate,
   head for the target's known location as seen from the odometry estimate;
4. **wall following** -- localisation is deemed inaccurate (the target should be
   visible from the estimated pose but is not): follow the wall on the right until any
   target is seen, which resets the estimate (done by the kernel).

Speed is limited by the heading error (turn first, then drive) and by a headway rule
(slow down when an obstacle is straight ahead). Waiting and manoeuvring around other
robots near targets is therefore what the bodies and these rules produce; nothing in
the controller knows how many robots share a circuit.
"""

from __future__ import annotations

import math

from numba import njit

from tavc_sched.simulation.backends.spatial.params import (
    P_AVOID_LOOKAHEAD,
    P_AVOID_MARGIN,
    P_HEADWAY,
    P_LASER_FOV,
    P_LASER_RANGE,
    P_RADIUS,
    P_TURN_GAIN,
    P_TURN_RATE,
    P_WALL_DISTANCE,
)

# Behaviour codes (the ``mode`` a robot is in; also used by pictures and tests).
MODE_WAIT = 0
MODE_AVOID = 1
MODE_VISIBLE = 2
MODE_LOCATION = 3
MODE_WALL = 4
MODE_NAMES = ("wait", "avoid", "visible target", "target location", "wall following")


@njit(cache=True)
def wrap(a):
    """Angle ``a`` wrapped to ``(-pi, pi]``.

    Examples
    --------
    >>> round(wrap(3 * 3.141592653589793 / 2), 6)
    -1.570796
    """
    two_pi = 2.0 * math.pi
    a = (a + math.pi) - two_pi * math.floor((a + math.pi) / two_pi)  # in [0, 2 pi)
    if a <= 0.0:
        a += two_pi
    return a - math.pi


@njit(cache=True)
def beam_angle(b, n, fov):
    """Angle (rad, robot frame) of beam ``b`` of ``n`` spread over ``fov``."""
    return -0.5 * fov + b * fov / (n - 1)


@njit(cache=True)
def beam_directions(fov, cos_b, sin_b):
    """Fill ``cos_b[b], sin_b[b]`` with the robot-frame unit vector of every beam."""
    n = cos_b.shape[0]
    for b in range(n):
        cos_b[b] = math.cos(beam_angle(b, n, fov))
        sin_b[b] = math.sin(beam_angle(b, n, fov))


@njit(cache=True)
def hit_points(ranges, cos_b, sin_b, hx, hy):
    """Robot-frame points ``(hx, hy)`` where the beams hit (``ranges * (cos, sin)``)."""
    for b in range(ranges.shape[0]):
        hx[b] = ranges[b] * cos_b[b]
        hy[b] = ranges[b] * sin_b[b]


@njit(cache=True)
def corridor_free(psi, length, ranges, hx, hy, max_range, half_width):
    """True if no laser return lies in the strip of ``half_width`` along heading ``psi``.

    The strip runs from the robot's centre ``length`` metres ahead along ``psi``
    (robot frame); ``(hx, hy)`` are the beams' hit points (:func:`hit_points`); returns
    at maximum range are free space, not obstacles.
    """
    return _strip_free(math.cos(psi), math.sin(psi), length, ranges, hx, hy, max_range,
                       half_width)


@njit(cache=True)
def _strip_free(ux, uy, length, ranges, hx, hy, max_range, half_width):
    """:func:`corridor_free` along the unit vector ``(ux, uy)`` (robot frame)."""
    # Count the returns in the strip rather than stop at the first: a loop without an
    # exit is one the compiler runs several beams at a time, and most strips are free.
    blocked = 0
    for b in range(ranges.shape[0]):
        along = hx[b] * ux + hy[b] * uy
        lateral = abs(hx[b] * uy - hy[b] * ux)
        blocked += ((ranges[b] < max_range) & (along > 0.0) & (along < length)
                    & (lateral < half_width))
    return blocked == 0


@njit(cache=True)
def free_ahead(ranges, hx, hy, max_range, half_width):
    """Free distance (m, from the centre) straight ahead within a strip of ``half_width``."""
    best = max_range
    for b in range(ranges.shape[0]):
        px = hx[b]
        if px > 0.0 and abs(hy[b]) < half_width and ranges[b] < max_range and px < best:
            best = px
    return best


@njit(cache=True)
def wall_follow_heading(ranges, hx, hy, p):
    """Desired heading (rad, robot frame) that keeps a wall ``wall_distance`` on the right."""
    n = ranges.shape[0]
    fov = p[P_LASER_FOV]
    max_range = p[P_LASER_RANGE]
    want = p[P_WALL_DISTANCE] + p[P_RADIUS]
    right = max_range
    for b in range(n):
        a = beam_angle(b, n, fov)
        # Right-hand side sector, from straight right to 40 degrees ahead of it.
        if a <= -0.5 * math.pi + 0.7 and ranges[b] < right:
            right = ranges[b] * abs(math.sin(a))
    front = free_ahead(ranges, hx, hy, max_range, p[P_RADIUS] + p[P_AVOID_MARGIN])
    if front < want + p[P_RADIUS]:
        return 0.5 * math.pi  # wall ahead: turn left, which puts it on the right
    if right >= max_range:
        return 0.0  # no wall in sight: go straight until one appears ahead
    # Proportional to the distance error, capped at 45 degrees (positive = left).
    err = want - right
    return max(-0.25 * math.pi, min(0.25 * math.pi, 1.5 * err))


@njit(cache=True)
def steer(goal_bearing, goal_distance, ranges, hx, hy, cos_b, sin_b, v_max, p):
    """Apply obstacle avoidance to a desired heading.

    Returns ``(v, omega, avoided, heading)``: the command, whether avoidance changed
    the heading, and the heading (robot frame) actually steered for. ``cos_b, sin_b``
    are the beams' unit vectors (:func:`beam_directions`; the cosine and sine of
    :func:`beam_angle`, so a beam's corridor is checked without trigonometry).

    ``goal_bearing`` is relative to the robot's heading. Directions outside the laser's
    field of view cannot be checked, so the robot turns on the spot towards them
    (turning a disc never collides).
    """
    fov = p[P_LASER_FOV]
    max_range = p[P_LASER_RANGE]
    radius = p[P_RADIUS]
    half_width = radius + p[P_AVOID_MARGIN]
    length = min(p[P_AVOID_LOOKAHEAD], goal_distance) + radius
    heading = goal_bearing
    avoided = False
    if abs(goal_bearing) <= 0.5 * fov:
        if not corridor_free(goal_bearing, length, ranges, hx, hy, max_range, half_width):
            avoided = True
            n = ranges.shape[0]
            # The free beam direction of least cost |a - goal_bearing|, ties to the lower
            # beam. Ties go to the right-hand side (lower beams, a < goal_bearing, cost
            # 1e-9 less), so two robots meeting head-on both swerve right and pass
            # instead of mirroring each other. Beams are tried in order of cost, walking
            # outwards from the goal bearing on both sides (beam angles increase with
            # the index), and the first free one is taken: the beam a scan of all beams
            # for the least cost would pick, found with few corridor checks.
            hi = 0
            while hi < n and beam_angle(hi, n, fov) < goal_bearing:
                hi += 1
            lo = hi - 1  # beams 0..lo lie right of the goal bearing, hi..n-1 left of it
            found = False
            while lo >= 0 or hi < n:
                take_lo = hi >= n
                if lo >= 0 and hi < n:
                    take_lo = (abs(beam_angle(lo, n, fov) - goal_bearing) - 1e-9
                               <= abs(beam_angle(hi, n, fov) - goal_bearing))
                b = lo if take_lo else hi
                if take_lo:
                    lo -= 1
                else:
                    hi += 1
                if _strip_free(cos_b[b], sin_b[b], length, ranges, hx, hy, max_range,
                               half_width):
                    heading = beam_angle(b, n, fov)
                    found = True
                    break
            if not found:
                left = 0.0
                right = 0.0
                for b in range(n):
                    if beam_angle(b, n, fov) > 0.0:
                        left += ranges[b]
                    else:
                        right += ranges[b]
                heading = 0.5 * fov if left > right else -0.5 * fov
                omega = p[P_TURN_RATE] if left > right else -p[P_TURN_RATE]
                return 0.0, omega, True, heading
    omega = max(-p[P_TURN_RATE], min(p[P_TURN_RATE], p[P_TURN_GAIN] * heading))
    # Turn first, then drive: full speed within 30 degrees, none beyond 90.
    err = abs(heading)
    v = v_max * max(0.0, min(1.0, (0.5 * math.pi - err) / (math.pi / 3.0)))
    # Headway: never closer (in time) than `headway` to what is straight ahead.
    ahead = free_ahead(ranges, hx, hy, max_range, half_width) - radius - p[P_AVOID_MARGIN]
    v = min(v, max(0.0, ahead) / p[P_HEADWAY])
    return v, omega, avoided, heading

"""The compiled time-stepping kernel of the spatial backend.

:func:`advance` moves every active robot of one trial step by step until a robot
delivers at a sink (it then needs the learner's decision, which is made in Python), the
visit buffer is nearly full, or a stop step is reached (an event, the end of the trial,
a frame of a picture). Decisions are rare (one per robot every ~70 s of simulated
time), so the Python round trip costs little.

One step, for each robot in turn (the starting robot rotates every step, so no robot
is always first):

1. gather nearby robots from the uniform grid; cast the laser;
2. look for targets (field of view, range, line of sight past walls and robots); seeing
   any resets the odometry estimate (paper §4.5);
3. arbitrate the behaviours (:mod:`behaviours`) to a speed and turn-rate command;
4. integrate the unicycle (a robot that has been stuck for ``stuck_after`` seconds
   backs off first); if the new disc would overlap a wall or a robot, the
   translation is cut back (bisection) to the last overlap-free point -- bodies block,
   nothing is ever teleported; the odometry integrates what was executed, with noise;
5. pick up or deliver when within ``reach`` of the desired target and (by default)
   seeing it -- the paper's targets were laser bar-codes.

Random numbers come from a SplitMix64 stream whose state is an array owned by the
trial (seeded from the trial's :class:`numpy.random.Generator`): no global state, and
the same seed gives the same trajectory.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tavc_sched.simulation.backends.spatial.behaviours import (
    MODE_AVOID,
    MODE_LOCATION,
    MODE_VISIBLE,
    MODE_WAIT,
    MODE_WALL,
    beam_directions,
    hit_points,
    steer,
    wall_follow_heading,
    wrap,
)
from tavc_sched.simulation.backends.spatial.params import (
    P_AVOID_COMMIT,
    P_BEAMS,
    P_CELL,
    P_DT,
    P_DWELL,
    P_LASER_FOV,
    P_LASER_RANGE,
    P_MOTOR_NOISE,
    P_NEEDS_SIGHT,
    P_ODOM_ROT,
    P_ODOM_TRANS,
    P_RADIUS,
    P_REACH,
    P_REVERSE_TIME,
    P_STUCK_AFTER,
    P_TURN_RATE,
)
from tavc_sched.simulation.backends.spatial.sensing import (
    build_grid,
    gather,
    line_of_sight,
    line_of_sight_near,
    near_walls,
    overlaps,
    scan,
)

# Columns of the integer robot state ``istate`` (R, N_ISTATE).
I_ACTIVE = 0     # 1 while the robot is in the arena
I_CIRCUIT = 1    # circuit of the current traversal; -1 while waiting for a decision
I_PHASE = 2      # 0: heading for the source, 1: heading for the sink
I_LOCALISED = 3  # 1 while the odometry estimate is deemed accurate
I_MODE = 4       # behaviour in control at the last step (behaviours.MODE_*)
I_LAST = 5       # circuit of the last target visited (-1: none yet)
N_ISTATE = 6

# Columns of the float robot memory ``memory`` (R, N_MEMORY); see new_memory().
M_COMMIT_UNTIL = 0   # obstacle avoidance keeps its escape heading until this step
M_COMMIT_HEADING = 1  # that heading (world frame, rad)
M_DWELL_UNTIL = 2    # a pick-up/delivery in progress completes at this step (-1: none)
M_STUCK_S = 3        # seconds the robot has hardly moved while trying to drive
M_REVERSE_UNTIL = 4  # backing off until this step
M_REVERSE_OMEGA = 5  # turn rate while backing off (rad/s)
N_MEMORY = 6


def new_memory(n: int) -> np.ndarray:
    """Fresh float memory for ``n`` robots (no commitment, no dwell, not stuck)."""
    memory = np.zeros((n, N_MEMORY))
    memory[:, M_DWELL_UNTIL] = -1.0
    return memory


# Kernel return statuses.
STOP_REACHED = 0
DECISION = 1
BUFFER_FULL = 2

# Columns of the visit buffer: step, robot, circuit, target (0 source, 1 sink).
N_VISIT = 4

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


@njit(cache=True)
def next_u64(state):
    """Advance the SplitMix64 stream in ``state[0]`` and return the next 64-bit word."""
    state[0] += _GOLDEN
    z = state[0]
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def uniform(state):
    """A double in ``[0, 1)`` from the stream (53 random bits)."""
    return float(next_u64(state) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def normal(state):
    """A standard normal draw (Box-Muller on two uniforms)."""
    u1 = 1.0 - uniform(state)
    u2 = uniform(state)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def _target_in_view(x, y, theta, tx, ty, fov, max_range):
    dx = tx - x
    dy = ty - y
    d = math.sqrt(dx * dx + dy * dy)
    if d > max_range:
        return False
    return abs(wrap(math.atan2(dy, dx) - theta)) <= 0.5 * fov


@njit(cache=True)
def _complete_visit(i, step, istate, visits, n_visits):
    """Log robot ``i``'s pick-up or delivery at ``step``; a delivery ends the traversal."""
    circuit = istate[i, I_CIRCUIT]
    phase = istate[i, I_PHASE]
    visits[n_visits, 0] = step
    visits[n_visits, 1] = i
    visits[n_visits, 2] = circuit
    visits[n_visits, 3] = phase
    istate[i, I_LAST] = circuit
    if phase == 0:
        istate[i, I_PHASE] = 1
    else:
        istate[i, I_CIRCUIT] = -1  # waits (in place) for the learner's decision
        istate[i, I_MODE] = MODE_WAIT
    return n_visits + 1


@njit(cache=True)
def grid_shape(walls, cell):
    """Origin and size ``(x0, y0, nx, ny)`` of the grid covering all walls."""
    x0 = min(walls[:, 0].min(), walls[:, 2].min())
    y0 = min(walls[:, 1].min(), walls[:, 3].min())
    x1 = max(walls[:, 0].max(), walls[:, 2].max())
    y1 = max(walls[:, 1].max(), walls[:, 3].max())
    nx = max(1, int(math.ceil((x1 - x0) / cell)))
    ny = max(1, int(math.ceil((y1 - y0) / cell)))
    return x0, y0, nx, ny


@njit(cache=True, nogil=True)
def advance(step, stop_step, pose, est, speed, istate, memory, targets, walls, p,
            rng_state, visits):
    """Run steps ``step, step + 1, ...`` until a decision is needed or ``stop_step``.

    Parameters
    ----------
    step, stop_step
        Current step index (time = step * dt) and the step at which to stop.
    pose, est
        ``(R, 3)`` true and odometry-estimated poses, updated in place.
    speed
        ``(R,)`` speed limit of each robot (m/s).
    istate
        ``(R, N_ISTATE)`` integer state, updated in place.
    memory
        ``(R, N_MEMORY)`` float memory (columns ``M_*``), updated in place.
    targets
        ``(K, 2, 2)`` target coordinates: ``targets[k, 0]`` source, ``targets[k, 1]`` sink.
    walls
        ``(W, 4)`` wall segments.
    p
        Packed parameters (:meth:`SpatialParams.packed`).
    rng_state
        ``(1,)`` uint64 SplitMix64 state, updated in place.
    visits
        ``(M, 4)`` int64 buffer; rows ``0..n-1`` are filled with this call's visits.

    Returns
    -------
    (step, n_visits, status)
        The step reached, the number of visit rows written and why the call stopped
        (``STOP_REACHED``, ``DECISION`` or ``BUFFER_FULL``).
    """
    n = pose.shape[0]
    dt = p[P_DT]
    radius = p[P_RADIUS]
    reach = p[P_REACH]
    fov = p[P_LASER_FOV]
    max_range = p[P_LASER_RANGE]
    cell = p[P_CELL]
    n_beams = int(p[P_BEAMS])
    commit_steps = int(round(p[P_AVOID_COMMIT] / dt))
    dwell_steps = int(round(p[P_DWELL] / dt))
    needs_sight = p[P_NEEDS_SIGHT] > 0.5
    reverse_steps = int(round(p[P_REVERSE_TIME] / dt))
    x0, y0, nx, ny = grid_shape(walls, cell)
    cell_start = np.zeros(nx * ny + 1, np.int64)
    items = np.zeros(max(n, 1), np.int64)
    cands = np.zeros(max(n, 1), np.int64)
    ranges = np.empty(n_beams)
    dxs = np.empty(n_beams)
    dys = np.empty(n_beams)
    wall_idx = np.empty(walls.shape[0], np.int64)
    hx = np.empty(n_beams)
    hy = np.empty(n_beams)
    cos_b = np.empty(n_beams)
    sin_b = np.empty(n_beams)
    beam_directions(fov, cos_b, sin_b)
    active = np.zeros(n, np.bool_)
    n_targets = targets.shape[0]
    n_visits = 0
    cap = visits.shape[0]
    while step < stop_step:
        for i in range(n):
            active[i] = istate[i, I_ACTIVE] == 1
        build_grid(pose, active, x0, y0, cell, nx, ny, cell_start, items)
        decided = False
        first = step % n if n > 0 else 0
        for q in range(n):
            i = first + q
            if i >= n:  # (first + q) % n without a division per robot
                i -= n
            if not active[i]:
                continue
            x = pose[i, 0]
            y = pose[i, 1]
            th = pose[i, 2]
            circuit = istate[i, I_CIRCUIT]
            if circuit < 0:
                istate[i, I_MODE] = MODE_WAIT
                continue
            if memory[i, M_DWELL_UNTIL] >= 0.0:
                # Handling a target: stand still until the dwell is over.
                istate[i, I_MODE] = MODE_WAIT
                if step + 1 >= memory[i, M_DWELL_UNTIL]:
                    memory[i, M_DWELL_UNTIL] = -1.0
                    n_visits = _complete_visit(i, step + 1, istate, visits, n_visits)
                    if istate[i, I_CIRCUIT] < 0:
                        decided = True
                continue
            nc = gather(x, y, max_range + radius, i, x0, y0, cell, nx, ny, cell_start,
                        items, cands)
            # Keep only robots the laser can reach (cells are a superset).
            reach2 = (max_range + radius) ** 2
            kept = 0
            for k in range(nc):
                j = cands[k]
                if (pose[j, 0] - x) ** 2 + (pose[j, 1] - y) ** 2 <= reach2:
                    cands[kept] = j
                    kept += 1
            nc = kept
            # Walls beyond the laser's range can neither return a beam nor hide a target.
            nw = near_walls(x, y, max_range, walls, wall_idx)
            # 1. laser (beam directions: the robot-frame unit vectors rotated by theta)
            cth = math.cos(th)
            sth = math.sin(th)
            for b in range(n_beams):
                dxs[b] = cth * cos_b[b] - sth * sin_b[b]
                dys[b] = sth * cos_b[b] + cth * sin_b[b]
            scan(x, y, dxs, dys, max_range, walls, wall_idx, nw, pose, radius, cands, nc,
                 ranges)
            hit_points(ranges, cos_b, sin_b, hx, hy)
            # 2. targets: seeing any target resets the estimate (a perfect fix).
            phase = istate[i, I_PHASE]
            tx = targets[circuit, phase, 0]
            ty = targets[circuit, phase, 1]
            desired_visible = False
            for k in range(n_targets):
                for s in range(2):
                    ax = targets[k, s, 0]
                    ay = targets[k, s, 1]
                    if _target_in_view(x, y, th, ax, ay, fov, max_range) and line_of_sight_near(
                            x, y, ax, ay, walls, wall_idx, nw, pose, radius, cands, nc):
                        est[i, 0] = x
                        est[i, 1] = y
                        est[i, 2] = th
                        istate[i, I_LOCALISED] = 1
                        if k == circuit and s == phase:
                            desired_visible = True
            # 3. behaviours
            v_max = speed[i]
            mode = MODE_WALL
            bearing = 0.0
            distance = 1.0e30
            if desired_visible:
                mode = MODE_VISIBLE
                bearing = wrap(math.atan2(ty - y, tx - x) - th)
                distance = math.sqrt((tx - x) ** 2 + (ty - y) ** 2)
            elif istate[i, I_LOCALISED] == 1:
                ex = est[i, 0]
                ey = est[i, 1]
                eth = est[i, 2]
                bearing = wrap(math.atan2(ty - ey, tx - ex) - eth)
                distance = math.sqrt((tx - ex) ** 2 + (ty - ey) ** 2)
                if _target_in_view(ex, ey, eth, tx, ty, fov, max_range) and line_of_sight(
                        ex, ey, tx, ty, walls, pose, radius, cands, 0):
                    # By the estimate the target is in view past every wall. Unless the
                    # laser shows something nearer in that direction (a robot hiding
                    # it), localisation is deemed inaccurate (paper §4.5).
                    b = int(round((bearing + 0.5 * fov) / fov * (n_beams - 1)))
                    b = min(n_beams - 1, max(0, b))
                    if ranges[b] >= distance - 2.0 * radius:
                        istate[i, I_LOCALISED] = 0
                if istate[i, I_LOCALISED] == 1:
                    mode = MODE_LOCATION
            if mode == MODE_WALL:
                bearing = wall_follow_heading(ranges, hx, hy, p)
                distance = 1.0e30
            committed = step < memory[i, M_COMMIT_UNTIL]
            if committed:
                bearing = wrap(memory[i, M_COMMIT_HEADING] - th)
                distance = 1.0e30
            v, omega, avoided, heading = steer(bearing, distance, ranges, hx, hy, cos_b, sin_b,
                                               v_max, p)
            if avoided and not committed:
                memory[i, M_COMMIT_UNTIL] = step + commit_steps
                memory[i, M_COMMIT_HEADING] = th + heading
            if avoided or committed:
                mode = MODE_AVOID
            reversing = step < memory[i, M_REVERSE_UNTIL]
            if reversing:
                v = -0.5 * v_max
                omega = memory[i, M_REVERSE_OMEGA]
                mode = MODE_AVOID
            istate[i, I_MODE] = mode
            omega += p[P_MOTOR_NOISE] * normal(rng_state)
            # 4. motion: midpoint unicycle step, translation blocked at first contact.
            omega = max(-p[P_TURN_RATE], min(p[P_TURN_RATE], omega))
            dth = omega * dt
            mid = th + 0.5 * dth
            mx = v * dt * math.cos(mid)
            my = v * dt * math.sin(mid)
            frac = 1.0
            if overlaps(x + mx, y + my, i, radius, walls, pose, active, cands, nc):
                lo = 0.0
                hi = 1.0
                for _ in range(10):
                    m = 0.5 * (lo + hi)
                    if overlaps(x + m * mx, y + m * my, i, radius, walls, pose, active,
                                cands, nc):
                        hi = m
                    else:
                        lo = m
                frac = lo
            pose[i, 0] = x + frac * mx
            pose[i, 1] = y + frac * my
            pose[i, 2] = wrap(th + dth)
            # Stuck detection: hardly any progress for stuck_after seconds -> back off.
            if not reversing:
                if frac * abs(v) < 0.25 * v_max:
                    memory[i, M_STUCK_S] += dt
                else:
                    memory[i, M_STUCK_S] = 0.0
                if memory[i, M_STUCK_S] >= p[P_STUCK_AFTER]:
                    memory[i, M_STUCK_S] = 0.0
                    memory[i, M_COMMIT_UNTIL] = 0.0
                    memory[i, M_REVERSE_UNTIL] = step + 1 + reverse_steps
                    sign = 1.0 if uniform(rng_state) < 0.5 else -1.0
                    memory[i, M_REVERSE_OMEGA] = 0.5 * sign * p[P_TURN_RATE]
            ds = frac * v * dt * (1.0 + p[P_ODOM_TRANS] * normal(rng_state))
            dth_est = dth + p[P_ODOM_ROT] * abs(frac * v * dt) * normal(rng_state)
            emid = est[i, 2] + 0.5 * dth_est
            est[i, 0] += ds * math.cos(emid)
            est[i, 1] += ds * math.sin(emid)
            est[i, 2] = wrap(est[i, 2] + dth_est)
            # 5. pick-up / delivery
            if ((pose[i, 0] - tx) ** 2 + (pose[i, 1] - ty) ** 2 < reach * reach
                    and (desired_visible or not needs_sight)):
                if dwell_steps > 0:
                    memory[i, M_DWELL_UNTIL] = step + 1 + dwell_steps
                else:
                    n_visits = _complete_visit(i, step + 1, istate, visits, n_visits)
                    if istate[i, I_CIRCUIT] < 0:
                        decided = True
        step += 1
        if decided:
            return step, n_visits, DECISION
        if n_visits > cap - n - 1:
            return step, n_visits, BUFFER_FULL
    return step, n_visits, STOP_REACHED


__all__ = ["advance", "MODE_AVOID", "MODE_LOCATION", "MODE_VISIBLE", "MODE_WAIT",
           "MODE_WALL"]

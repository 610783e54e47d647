"""Throughput of the spatial backend: robot-steps per second and real-time factor.

Usage::

    python benchmarks/bench_spatial.py [SCENARIO] [--trials N] [--hours H] [--workers W]
                                       [--repeat K] [--no-reference]
    python benchmarks/bench_spatial.py --scaling
    python benchmarks/bench_spatial.py --smoke

``--smoke``: the smallest size (1 trial of 0.01 h, one repeat), the same lines: does it
still run?

Runs ``N`` trials of ``H`` simulated hours through :func:`run_seeds` (default
scenario: ``models/scenarios/base.toml``, the base run of ``tavc reproduce --backend
spatial``) with the current kernel and with :func:`reference_advance`, the kernel as it
was before the speed-up of issue 14 item 3 (kept below), alternately ``K`` times, and
prints for each the median wall time, robot-steps per second (all threads together)
and real-time factor (simulated seconds per wall second, summed over trials), the
speed-up measured in this run, and whether the two kernels' logs are identical (they
must be: the speed-up changes no result). Before timing, one short trial per kernel
loads or compiles the numba code; the first of them is the start-up time printed (cold
when the numba cache is empty, e.g. ``NUMBA_CACHE_DIR`` pointing at an empty folder).

The issue's target: 20 trials x 10 h x 6 robots at dt = 0.1 s within 60 s on 2 cores,
i.e. at least 720,000 robot-steps/s.

``--scaling`` runs one thread on arenas of 2, 4, 8 and 16 circuits (6 m x 12 m of floor
and 8 robots per circuit: constant density) and prints the cost per robot-step, which
stays flat when neighbour and ray queries are local and would grow linearly with the
number of robots if they were all-pairs.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import statistics
import time
from pathlib import Path

import numpy as np
from numba import njit

from tavc_sched.simulation.backends.spatial import kernel
from tavc_sched.simulation.backends.spatial.backend import run_seeds
from tavc_sched.simulation.backends.spatial.behaviours import (
    beam_angle,
    beam_directions,
    free_ahead,
    hit_points,
    wall_follow_heading,
    wrap,
)
from tavc_sched.simulation.backends.spatial.kernel import (
    BUFFER_FULL,
    DECISION,
    I_ACTIVE,
    I_CIRCUIT,
    I_LOCALISED,
    I_MODE,
    I_PHASE,
    M_COMMIT_HEADING,
    M_COMMIT_UNTIL,
    M_DWELL_UNTIL,
    M_REVERSE_OMEGA,
    M_REVERSE_UNTIL,
    M_STUCK_S,
    MODE_AVOID,
    MODE_LOCATION,
    MODE_VISIBLE,
    MODE_WAIT,
    MODE_WALL,
    STOP_REACHED,
    _complete_visit,
    _target_in_view,
    grid_shape,
    normal,
    uniform,
)
from tavc_sched.simulation.backends.spatial.params import (
    P_AVOID_COMMIT,
    P_AVOID_LOOKAHEAD,
    P_AVOID_MARGIN,
    P_BEAMS,
    P_CELL,
    P_DT,
    P_DWELL,
    P_HEADWAY,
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
    P_TURN_GAIN,
    P_TURN_RATE,
    SpatialParams,
)
from tavc_sched.simulation.backends.spatial.sensing import (
    build_grid,
    cast,
    gather,
    line_of_sight,
    overlaps,
)
from tavc_sched.simulation.scenario import Scenario, load_scenario

DEFAULT = Path(__file__).resolve().parents[1] / "models" / "scenarios" / "base.toml"
TARGET_S = 60.0
TARGET_ROBOT_STEPS = 20 * 10 * 3600.0 / 0.1 * 6

# --------------------------------------------------------------------------------------
# The reference: the kernel before issue 14 item 3, verbatim but for names and
# docstrings. It shares every helper that the speed-up left as it was; the three
# functions that changed are copied here as they were: the laser (one `cast` per beam,
# every wall), the corridor check (stops at the first return) and the avoidance search
# (checks the corridor of every beam).


@njit(cache=True)
def _ref_laser_scan(x, y, cth, sth, cos_b, sin_b, max_range, walls, pose, radius, cands,
                    n_cands, ranges):
    """``sensing.laser_scan`` before: one :func:`cast` per beam."""
    for b in range(ranges.shape[0]):
        ranges[b] = cast(x, y, cth * cos_b[b] - sth * sin_b[b], sth * cos_b[b] + cth * sin_b[b],
                         max_range, walls, pose, radius, cands, n_cands)


@njit(cache=True)
def _ref_corridor_free(psi, length, ranges, hx, hy, max_range, half_width):
    """``behaviours.corridor_free`` before: stops at the first return in the strip."""
    ux = math.cos(psi)
    uy = math.sin(psi)
    for b in range(ranges.shape[0]):
        if ranges[b] >= max_range:
            continue
        along = hx[b] * ux + hy[b] * uy
        lateral = abs(hx[b] * uy - hy[b] * ux)
        if 0.0 < along < length and lateral < half_width:
            return False
    return True


@njit(cache=True)
def _ref_steer(goal_bearing, goal_distance, ranges, hx, hy, v_max, p):
    """``behaviours.steer`` before: checks the corridor of every beam."""
    fov = p[P_LASER_FOV]
    max_range = p[P_LASER_RANGE]
    radius = p[P_RADIUS]
    half_width = radius + p[P_AVOID_MARGIN]
    length = min(p[P_AVOID_LOOKAHEAD], goal_distance) + radius
    heading = goal_bearing
    avoided = False
    if abs(goal_bearing) <= 0.5 * fov:
        if not _ref_corridor_free(goal_bearing, length, ranges, hx, hy, max_range, half_width):
            avoided = True
            n = ranges.shape[0]
            best = 1.0e30
            found = False
            for b in range(n):
                a = beam_angle(b, n, fov)
                cost = abs(a - goal_bearing)
                # Ties go to the right-hand side, so two robots meeting head-on both
                # swerve right and pass instead of mirroring each other.
                if a < goal_bearing:
                    cost -= 1e-9
                if cost < best and _ref_corridor_free(a, length, ranges, hx, hy, max_range,
                                                      half_width):
                    best = cost
                    heading = a
                    found = True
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


@njit(cache=True, nogil=True)
def reference_advance(step, stop_step, pose, est, speed, istate, memory, targets, walls,
                      p, rng_state, visits):
    """The kernel before issue 14 item 3 (``kernel.advance``'s signature and results)."""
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
            i = (first + q) % n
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
            # 1. laser (beam directions: the robot-frame unit vectors rotated by theta)
            cth = math.cos(th)
            sth = math.sin(th)
            _ref_laser_scan(x, y, cth, sth, cos_b, sin_b, max_range, walls, pose, radius, cands,
                            nc, ranges)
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
                    if _target_in_view(x, y, th, ax, ay, fov, max_range) and line_of_sight(
                            x, y, ax, ay, walls, pose, radius, cands, nc):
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
            v, omega, avoided, heading = _ref_steer(bearing, distance, ranges, hx, hy, v_max,
                                                    p)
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


# --------------------------------------------------------------------------------------


@contextlib.contextmanager
def using(advance):
    """Run the spatial backend with ``advance`` as its kernel inside the block."""
    saved = kernel.advance
    kernel.advance = advance
    try:
        yield
    finally:
        kernel.advance = saved


def fingerprint(logs) -> list[str]:
    """What must not change: every trial's traversals and visits, as CSV text."""
    return [log.traversals.to_csv() + log.visits.to_csv() for log in logs]


def scaling() -> None:
    """Cost per robot-step at constant density for growing groups (one thread)."""
    print(f"{'circuits':>8} {'robots':>7} {'arena':>10} {'us/robot-step':>14}")
    for n_circ in (2, 4, 8, 16):
        width = 6.0 * n_circ
        circuits = [{"name": f"c{k}", "value": 2000.0, "source": [3.0 + 6.0 * k, 10.0],
                     "sink": [3.0 + 6.0 * k, 2.0]} for k in range(n_circ)]
        sc = Scenario.from_mapping({
            "scenario": {"name": f"scale{n_circ}", "seed": 1},
            "arena": {"width": width, "height": 12.0}, "circuits": circuits,
            "robots": {"count": 8 * n_circ, "speed": 0.25}})
        run_seeds(sc, [0], hours=0.002, workers=1)
        hours = 0.1
        t0 = time.perf_counter()
        run_seeds(sc, [1], hours=hours, workers=1)
        wall = time.perf_counter() - t0
        steps = hours * 3600.0 / 0.1 * 8 * n_circ
        print(f"{n_circ:8d} {8 * n_circ:7d} {width:6.0f} x 12 {1e6 * wall / steps:14.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=str(DEFAULT))
    ap.add_argument("--trials", type=int, default=4)
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--repeat", type=int, default=3,
                    help="timed runs per kernel, alternating; medians are printed")
    ap.add_argument("--no-reference", action="store_true",
                    help="time the current kernel only")
    ap.add_argument("--scaling", action="store_true", help="cost per robot-step vs group size")
    ap.add_argument("--smoke", action="store_true",
                    help="smallest size: --trials 1 --hours 0.01 --repeat 1")
    args = ap.parse_args()
    if args.smoke:
        args.trials, args.hours, args.repeat = 1, 0.01, 1
    if args.scaling:
        scaling()
        return
    sc = load_scenario(args.scenario)
    params = SpatialParams.from_mapping(sc.spatial, file=sc.file)
    kernels = {"current": kernel.advance}
    if not args.no_reference:
        kernels["reference"] = reference_advance
    startup = {}
    for name, advance in kernels.items():  # compile, or load the numba cache
        t0 = time.perf_counter()
        with using(advance):
            run_seeds(sc, [0], hours=0.01, workers=1)
        startup[name] = time.perf_counter() - t0
    seeds = list(range(1, args.trials + 1))
    walls: dict[str, list[float]] = {name: [] for name in kernels}
    prints: dict[str, list[str]] = {}
    traversals = 0
    for _ in range(max(1, args.repeat)):
        for name, advance in kernels.items():
            with using(advance):
                t0 = time.perf_counter()
                logs = run_seeds(sc, seeds, hours=args.hours, workers=args.workers)
                walls[name].append(time.perf_counter() - t0)
            prints.setdefault(name, fingerprint(logs))
            traversals = sum(len(log.traversals) for log in logs)
    robots = len(sc.robots)
    sim_s = args.trials * args.hours * 3600.0
    robot_steps = robots * sim_s / params.dt
    print(f"scenario {sc.name}: {robots} robots, dt = {params.dt} s, {args.trials} trials x "
          f"{args.hours} h, {args.workers or 'all'} workers, median of {args.repeat}")
    print(f"start-up (numba compile or cache load): {startup['current']:.1f} s")
    print(f"{'kernel':<10} {'wall s':>8} {'robot-steps/s':>14} {'real-time factor':>17} "
          f"{'20 x 10 h x 6 robots at this rate':>34}")
    for name in kernels:
        wall = statistics.median(walls[name])
        rate = robot_steps / wall
        print(f"{name:<10} {wall:8.2f} {rate:14,.0f} {sim_s / wall:15,.0f} x "
              f"{TARGET_ROBOT_STEPS / rate:32.0f} s")
    if "reference" in kernels:
        speedup = statistics.median(walls["reference"]) / statistics.median(walls["current"])
        same = prints["current"] == prints["reference"]
        print(f"speed-up {speedup:.2f} x; logs identical: {'yes' if same else 'NO'}")
    print(f"traversals {traversals} ({traversals / args.trials / args.hours:.0f} per "
          f"trial-hour); target: 20 x 10 h x 6 robots in <= {TARGET_S:.0f} s")


if __name__ == "__main__":
    main()

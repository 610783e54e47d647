"""The queueing engine's pure-Python event loop: the oracle of the compiled kernel.

This is the loop the pinned trial-log hashes of ``test_engine_identity.py`` were first
computed with, before the kernel existed, kept here (not in the library) so that the
kernel's logs can be checked against an independent, readable implementation of the
same rules: the network of ``queueing_model`` (legs with virtual clocks under
congestion, FCFS single-server targets), the learner called at each decision, external
events with the shared breakdown rule, Q-table snapshots, and the shared log builder.

How the rate semantics is simulated exactly. Every robot on a leg progresses at the same
rate in "base seconds" per second, ``1 / slowdown(n)``, whatever its own base time. So
each leg keeps a virtual clock ``V`` that advances by ``dt / slowdown(n)``; a robot that
enters at ``V0`` with base time ``b`` leaves when ``V`` reaches ``V0 + b``. When ``n``
changes, every robot's remaining work is progressed at once (by advancing ``V``) and the
leg's next completion time is recomputed; only that one event per leg sits in the global
heap, and a version counter invalidates stale ones (lazy deletion).
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.simulation.learners import dedicated_circuit, make_learner, observe_in
from tavc_sched.simulation.limits import trial_horizon_s
from tavc_sched.simulation.trial.log import TrialLog
from tavc_sched.simulation.trial.rules import (
    _BLOCK,
    _build_log,
    breakdown_candidates,
    parse_end_state,
    trial_streams,
)
from tavc_sched.simulation.trial.rules import EXTERNAL as _EXTERNAL
from tavc_sched.simulation.trial.rules import FREE_LEG as _FREE_LEG
from tavc_sched.simulation.trial.rules import GONE as _GONE
from tavc_sched.simulation.trial.rules import IN_SERVICE as _IN_SERVICE
from tavc_sched.simulation.trial.rules import LEG as _LEG
from tavc_sched.simulation.trial.rules import ON_LEG as _ON_LEG
from tavc_sched.simulation.trial.rules import QUEUED as _QUEUED
from tavc_sched.simulation.trial.rules import SERVICE as _SERVICE
from tavc_sched.simulation.trial.rules import SNAPSHOT as _SNAPSHOT
from tavc_sched.simulation.trial.rules import START as _START


def reference_simulate(scenario: Any, seed: Any, *, hours: float | None = None,
                       start: Mapping[str, Any] | None = None, learner: Any = None) -> TrialLog:
    """One trial of the queueing backend, event by event in Python (see the module
    docstring): the oracle of ``engine.simulate``."""
    params = scenario.queueing_params
    spec = learner if learner is not None else scenario.learner
    horizon = trial_horizon_s(scenario, hours, start)
    timing_ss, learner_ss = trial_streams(seed)
    rng = np.random.Generator(np.random.PCG64(timing_ss))
    names = scenario.circuit_names
    n_circ = len(names)

    # Targets: 2k = source of circuit k, 2k + 1 = its sink.
    points = [p for c in scenario.circuits for p in (c.source, c.sink)]
    values = [c.value for c in scenario.circuits]
    slow_beta = params.congestion
    free_legs = slow_beta == 0.0
    ref_speed = params.reference_speed

    # ---- random streams in blocks
    draws: list[float] = []
    draw_i = 0

    def unit() -> float:
        nonlocal draws, draw_i
        if draw_i == len(draws):
            draws = params.sample(1.0, rng, size=_BLOCK).tolist()
            draw_i = 0
        x = draws[draw_i]
        draw_i += 1
        return x

    uni: list[float] = []
    uni_i = 0

    def uniform() -> float:
        nonlocal uni, uni_i
        if uni_i == len(uni):
            uni = rng.random(256).tolist()
            uni_i = 0
        x = uni[uni_i]
        uni_i += 1
        return x

    # ---- legs, created on first use: (from target, to target) -> index
    leg_of: dict[tuple[int, int], int] = {}
    leg_dist: list[float] = []
    leg_to: list[int] = []
    leg_v: list[float] = []
    leg_t: list[float] = []
    leg_n: list[int] = []
    leg_heap: list[list[tuple[float, int, int, int]]] = []
    leg_ver: list[int] = []

    def leg_index(a: int, b: int) -> int:
        key = (a, b)
        i = leg_of.get(key)
        if i is None:
            i = leg_of[key] = len(leg_dist)
            leg_dist.append(params.leg_distance(points[a], points[b]))
            leg_to.append(b)
            leg_v.append(0.0)
            leg_t.append(0.0)
            leg_n.append(0)
            leg_heap.append([])
            leg_ver.append(0)
        return i

    # ---- targets
    n_targets = 2 * n_circ
    busy = [-1] * n_targets
    queue: list[deque[int]] = [deque() for _ in range(n_targets)]
    serv_ver = [0] * n_targets
    service_base = [
        params.service_mean(names[t >> 1], "sink" if t & 1 else "source", ref_speed)
        for t in range(n_targets)
    ]

    # ---- robots (lists indexed by robot id; ids never reused)
    r_name: list[str] = []
    r_speed: list[float] = []
    r_group: list[str | None] = []
    r_added: list[float] = []
    r_removed: list[float] = []
    r_start: list[int] = []
    r_phase: list[int] = []
    r_where: list[int] = []  # leg index or target index, by phase
    r_token: list[int] = []  # bumped on removal: invalidates its leg-heap entry
    r_pos: list[int] = []  # target it last left (leg origin)
    r_state: list[int] = []  # circuit of its last completed traversal, -1 initially
    r_circ: list[int] = []  # circuit of the traversal in progress
    r_tstart: list[float] = []
    r_last: list[int] = []  # its last visited target (start: its start sink)
    r_alive: list[bool] = []
    by_name: dict[str, int] = {}

    heap: list[tuple[float, int, int, int, int]] = []
    pending: list[list[float]] = [[] for _ in range(n_circ)]  # breakdowns waiting, by circuit
    seq = 0
    push = heapq.heappush
    pop = heapq.heappop

    visits: list[tuple[float, int, int]] = []
    traversals: list[tuple[int, int, float, float, float, float, float]] = []
    snapshots: list[tuple[float, int, int, int, float]] = []
    events_log: list[tuple[float, str, int, str]] = []

    def new_robot(rid: int, name: str, speed: float, group: str | None, now: float, circuit: int) -> None:
        while len(r_name) <= rid:
            for lst, default in (
                (r_name, None), (r_speed, 1.0), (r_group, None), (r_added, now),
                (r_removed, math.nan), (r_start, 0), (r_phase, _GONE), (r_where, -1),
                (r_token, 0), (r_pos, 0), (r_state, -1), (r_circ, 0), (r_tstart, now),
                (r_last, 0), (r_alive, False),
            ):
                lst.append(default)
        r_name[rid], r_speed[rid], r_group[rid] = name, speed, group
        r_added[rid], r_start[rid] = now, circuit
        r_pos[rid] = r_last[rid] = 2 * circuit + 1
        r_alive[rid] = True
        by_name[name] = rid

    # ---- leg mechanics
    def reschedule(leg: int, now: float) -> None:
        nonlocal seq
        leg_ver[leg] += 1
        h = leg_heap[leg]
        while h and h[0][3] != r_token[h[0][2]]:
            pop(h)  # entry of a removed robot
        if h:
            n = leg_n[leg]
            slow = 1.0 + slow_beta * (n - 1)
            seq += 1
            push(heap, (now + (h[0][0] - leg_v[leg]) * slow, seq, _LEG, leg, leg_ver[leg]))

    def advance(leg: int, now: float) -> None:
        n = leg_n[leg]
        if n:
            leg_v[leg] += (now - leg_t[leg]) / (1.0 + slow_beta * (n - 1))
        leg_t[leg] = now

    def enter_leg(r: int, a: int, b: int, now: float) -> None:
        nonlocal seq
        leg = leg_index(a, b)
        if free_legs:
            # Without congestion a leg is a pure delay: one event per robot, no clock.
            seq += 1
            push(heap, (now + leg_dist[leg] / r_speed[r] * unit(), seq, _FREE_LEG, r, r_token[r]))
            r_phase[r] = _ON_LEG
            r_where[r] = leg
            r_pos[r] = a
            return
        # advance the leg clock at the old load, join, reschedule (inlined: hot path)
        n = leg_n[leg]
        v = leg_v[leg]
        if n:
            v += (now - leg_t[leg]) / (1.0 + slow_beta * (n - 1))
            leg_v[leg] = v
        leg_t[leg] = now
        leg_n[leg] = n + 1
        seq += 1
        push(leg_heap[leg], (v + leg_dist[leg] / r_speed[r] * unit(), seq, r, r_token[r]))
        r_phase[r] = _ON_LEG
        r_where[r] = leg
        r_pos[r] = a
        reschedule(leg, now)

    def leg_done(leg: int, now: float) -> None:
        n = leg_n[leg]
        vf, _, r, _ = pop(leg_heap[leg])
        # The clock reaches vf exactly now; taking vf (not the recomputed sum) keeps
        # float rounding from accumulating in the virtual clock.
        leg_v[leg] = vf
        leg_t[leg] = now
        leg_n[leg] = n - 1
        reschedule(leg, now)
        arrive(r, leg_to[leg], now)

    # ---- targets
    def arrive(r: int, tg: int, now: float) -> None:
        if busy[tg] < 0:
            start_service(r, tg, now)
        else:
            queue[tg].append(r)
            r_phase[r] = _QUEUED
            r_where[r] = tg

    def start_service(r: int, tg: int, now: float) -> None:
        nonlocal seq
        busy[tg] = r
        serv_ver[tg] += 1
        r_phase[r] = _IN_SERVICE
        r_where[r] = tg
        seq += 1
        duration = service_base[tg] * ref_speed / r_speed[r] * unit()
        push(heap, (now + duration, seq, _SERVICE, tg, serv_ver[tg]))

    def free_server(tg: int, now: float) -> None:
        busy[tg] = -1
        serv_ver[tg] += 1
        if queue[tg]:
            start_service(queue[tg].popleft(), tg, now)

    def service_done(tg: int, now: float) -> None:
        r = busy[tg]
        k = tg >> 1
        visits.append((now, r, tg))
        r_last[r] = tg
        r_pos[r] = tg
        free_server(tg, now)
        if pending[k]:
            # A breakdown that found nobody on circuit k takes the first robot to visit it.
            since = pending[k].pop(0)
            r_phase[r] = _GONE  # it holds no leg, queue or server any more
            remove(r, now)
            events_log.append((now, "remove_robot", r,
                               f"circuit={names[k]} (first visit after the breakdown at {since:g} s)"))
            return
        if not tg & 1:  # picked up at a source: on to that circuit's sink
            enter_leg(r, tg, tg + 1, now)
            return
        duration = now - r_tstart[r]
        if duration <= 0.0:
            raise ModelError(
                f"circuit {names[k]!r} has a zero-length traversal; give it positive "
                "leg lengths or service times",
                file=scenario.file,
                key="queueing.service",
            )
        w = values[k]
        reward = w / duration
        traversals.append((r, k, r_tstart[r], now, duration, reward, w))
        observe(r, r_state[r], k, reward, k)
        r_state[r] = k
        decide(r, now)

    def decide(r: int, now: float) -> None:
        # r_pos is the sink the robot stands at: its start sink or its last delivery.
        k = choose(r, r_state[r])
        r_circ[r] = k
        r_tstart[r] = now
        enter_leg(r, r_pos[r], 2 * k, now)

    # ---- removal / addition / values
    def remove(r: int, now: float) -> None:
        phase, where = r_phase[r], r_where[r]
        r_alive[r] = False
        r_removed[r] = now
        r_token[r] += 1
        r_phase[r] = _GONE
        if phase == _ON_LEG and not free_legs:
            advance(where, now)
            leg_n[where] -= 1
            reschedule(where, now)
        elif phase == _QUEUED:
            queue[where].remove(r)
        elif phase == _IN_SERVICE:
            free_server(where, now)
        lrn.remove_robot(r)

    def external(ev_index: int, now: float) -> None:
        nonlocal next_id
        ev = scenario.events[ev_index]
        if ev.kind == "set_value":
            k = scenario.circuit_index(ev.circuit)
            values[k] = float(ev.value)
            events_log.append((now, ev.kind, -1, f"circuit={ev.circuit} value={ev.value:g}"))
        elif ev.kind == "remove_robot":
            if ev.robot is not None:
                r = by_name.get(ev.robot, -1)
                if r >= 0 and not r_alive[r]:
                    r = -1
                detail = f"robot={ev.robot}"
                if r < 0:
                    events_log.append((now, ev.kind, -1, detail + " (no such robot present; skipped)"))
                    return
            else:
                k = scenario.circuit_index(ev.circuit)
                alive = [i for i in range(len(r_alive)) if r_alive[i]]
                cands, rule = breakdown_candidates(
                    alive, k, lambda i: dedicated_circuit(lrn, i, n_circ), lambda i: r_last[i] >> 1)
                detail = f"circuit={ev.circuit} ({rule})"
                if not cands:
                    # Nobody serves the circuit now: the next robot to visit it breaks down.
                    pending[k].append(now)
                    events_log.append((now, ev.kind, -1, detail))
                    return
                r = cands[min(int(uniform() * len(cands)), len(cands) - 1)]
            remove(r, now)
            events_log.append((now, ev.kind, r, detail))
        else:  # add_robot
            rid = next_id
            next_id += 1
            name = ev.name or f"r{rid + 1}"
            while name in by_name:
                name += "'"
            k = scenario.circuit_index(ev.circuit) if ev.circuit else 0
            new_robot(rid, name, float(ev.speed), ev.group, now, k)
            lrn.add_robot(rid)
            events_log.append((now, ev.kind, rid, f"name={name} speed={ev.speed:g} circuit={names[k]}"))
            decide(rid, now)

    def snapshot(now: float) -> None:
        tables = lrn.q_tables()
        if not tables:
            return
        for r in sorted(tables):
            q = tables[r]
            for s in range(q.shape[0]):
                state = -1 if s == n_circ else s
                for a in range(q.shape[1]):
                    snapshots.append((now, r, state, a, float(q[s, a])))

    # ---- initial robots: from the scenario or from an end state
    next_id = 0
    restored: dict[int, Mapping[str, Any]] = {}
    resume: dict[int, tuple[int, float]] = {}
    if start is None:
        initial = list(range(len(scenario.robots)))
        for rid, rs in enumerate(scenario.robots):
            new_robot(rid, rs.name, rs.speed, rs.group, 0.0, scenario.circuit_index(rs.start or names[0]))
        next_id = len(scenario.robots)
    else:
        end = parse_end_state(start, names)  # the shared rule: ids kept, scenario's values
        for rob in end.robots:
            new_robot(rob.robot, rob.name, rob.speed, rob.group, 0.0, rob.last_circuit)
            r_state[rob.robot] = rob.state
            if rob.resume is not None:
                resume[rob.robot] = rob.resume
            if rob.learner is not None:
                restored[rob.robot] = rob.learner
        initial, next_id = [rob.robot for rob in end.robots], end.next_robot
    lrn = make_learner(spec, n_circ, [], np.random.Generator(np.random.PCG64(learner_ss)))
    observe, choose = observe_in(lrn, scenario.file), lrn.choose
    for rid in initial:
        state = restored.get(rid)
        lrn.add_robot(rid, state if state is not None and state.get("kind") == spec.kind else None)
    for i, ev in enumerate(scenario.events):
        if ev.at_s <= horizon:
            seq += 1
            push(heap, (ev.at_s, seq, _EXTERNAL, i, 0))
    for rid in initial:
        seq += 1
        push(heap, (0.0, seq, _START, rid, 0))
    step = scenario.snapshot_minutes * 60.0
    n_snap = int(math.ceil(horizon / step)) if step > 0 else 1
    for j in range(n_snap):
        seq += 1
        push(heap, (j * step if step > 0 else 0.0, seq, _SNAPSHOT, j, 0))

    # ---- the event loop
    while heap:
        now, _, code, a, ver = pop(heap)
        if now > horizon:
            break
        if code == _FREE_LEG:
            if ver == r_token[a]:
                arrive(a, leg_to[r_where[a]], now)
        elif code == _LEG:
            if ver == leg_ver[a]:
                leg_done(a, now)
        elif code == _SERVICE:
            if ver == serv_ver[a]:
                service_done(a, now)
        elif code == _START:
            if r_alive[a]:
                if a in resume:
                    k, elapsed = resume[a]
                    r_circ[a], r_tstart[a] = k, -elapsed
                    enter_leg(a, 2 * k, 2 * k + 1, 0.0)
                else:
                    decide(a, now)
        elif code == _EXTERNAL:
            external(a, now)
        else:
            snapshot(now)
    snapshot(horizon)

    return _build_log(
        scenario=scenario, spec=spec, seed=seed, horizon=horizon, lrn=lrn, values=values,
        robots=(r_name, r_speed, r_group, r_added, r_removed, r_start),
        alive=r_alive, state=r_state, last=r_last, circ=r_circ, tstart=r_tstart,
        visits=tuple(zip(*visits, strict=True)) if visits else ((), (), ()),
        traversals=traversals, snapshots=snapshots, events=events_log, next_id=next_id,
    )

"""The spatial backend: ``run_trials(scenario, seeds, ...) -> list[TrialLog]``.

Each trial is a :class:`SpatialTrial`: the compiled kernel (:mod:`.kernel`) moves the
robots until one delivers at a sink, an event or a Q-snapshot is due, or the trial
ends; Python then makes the learner calls (the same learners as the queueing backend,
from :func:`~tavc_sched.simulation.learners.make_learner`), applies events and logs, and
the kernel continues. Trials run in a thread pool: the kernel releases the GIL, so two
cores run two trials at once, and every trial has its own random streams
(:func:`~tavc_sched.simulation.engine.trial_streams`), so results do not depend on the
number of threads.

A traversal of circuit ``k`` runs from the robot's last delivery (or its start) to its
delivery at ``sink_k`` via a pick-up at ``source_k``; the learner observes reward
``w_k / t`` and chooses the next circuit, exactly as in the queueing backend.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike
from tavc_sched.simulation._validate import check_seeds
from tavc_sched.simulation.learners import Learner, dedicated_circuit, make_learner, observe_in
from tavc_sched.simulation.limits import trial_horizon_s
from tavc_sched.simulation.log import TrialLog
from tavc_sched.simulation.scenario import LearnerSpec, Scenario
from tavc_sched.simulation.spatial import kernel as K
from tavc_sched.simulation.spatial.params import SpatialParams
from tavc_sched.simulation.spatial.sensing import min_clearance
from tavc_sched.simulation.spatial.world import World, place_robots
from tavc_sched.simulation.trial import (
    EndState,
    _build_log,
    added_detail,
    breakdown_candidates,
    check_starts,
    circuit_removal_detail,
    named_removal_detail,
    new_robot_name,
    parse_end_state,
    pending_removal_detail,
    trial_streams,
    value_detail,
)

__all__ = ["run_trials", "simulate", "SpatialTrial"]

_TARGET = ("source", "sink")
_VISIT_BUFFER = 4096


class SpatialTrial:
    """One trial of the spatial simulation, advanced in chunks (for logs and pictures).

    Parameters
    ----------
    scenario
        Circuits, robots, learner, events and ``[spatial]`` parameters.
    seed
        Trial seed (int or ``SeedSequence``); timing and learner streams as in the
        queueing backend.
    hours
        Trial length (default ``scenario.hours``).
    start
        ``end_state`` of an earlier trial (either backend) to continue from.
    learner
        Learner spec replacing ``scenario.learner``.
    decide
        Optional ``decide(trial, robot, state) -> circuit`` replacing the learner's
        choice (used by calibration to dedicate robots to circuits); the learner still
        observes every traversal.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [2, 6], "sink": [2, 2]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> trial = SpatialTrial(sc, 1, hours=0.05)
    >>> trial.run_until(trial.horizon_step)
    >>> len(trial.finish().traversals) > 0
    True
    """

    def __init__(self, scenario: Scenario, seed: RngLike, *, hours: float | None = None,
                 start: Mapping[str, Any] | None = None, learner: LearnerSpec | None = None,
                 decide: Callable[[SpatialTrial, int, int], int] | None = None,
                 params: SpatialParams | None = None):
        self.scenario = scenario
        self.seed = seed
        self.params = params or SpatialParams.from_mapping(scenario.spatial, file=scenario.file)
        self.world = World.from_scenario(scenario, self.params)
        self.spec = learner if learner is not None else scenario.learner
        self._decide_hook = decide
        horizon = trial_horizon_s(scenario, hours, start)
        self.dt = self.params.dt
        self.horizon_step = int(round(horizon / self.dt))
        timing_ss, learner_ss = trial_streams(seed)
        place_ss, kernel_ss, event_ss = timing_ss.spawn(3)
        self._place_rng = np.random.Generator(np.random.PCG64(place_ss))
        self._event_rng = np.random.Generator(np.random.PCG64(event_ss))
        self.rng_state = np.array(
            [np.random.Generator(np.random.PCG64(kernel_ss)).integers(0, 2**63)], np.uint64)
        self.names = scenario.circuit_names
        self.values = [c.value for c in scenario.circuits]
        n_add = sum(1 for e in scenario.events if e.kind == "add_robot")
        self._end = None if start is None else parse_end_state(start, self.names)
        # Slot == robot id; a continuation keeps its robots' ids (trial.py's rule).
        self._next_id = len(scenario.robots) if self._end is None else self._end.next_robot
        self._cap = self._next_id + n_add
        cap = max(self._cap, 1)
        self.pose = np.zeros((cap, 3))
        self.est = np.zeros((cap, 3))
        self.speed = np.ones(cap)
        self.istate = np.zeros((cap, K.N_ISTATE), np.int64)
        self.istate[:, K.I_CIRCUIT] = -1
        self.istate[:, K.I_LAST] = -1
        self.memory = K.new_memory(cap)
        self._visit_buf = np.zeros((_VISIT_BUFFER + cap, K.N_VISIT), np.int64)
        self._packed = self.params.packed()
        # Per slot: robot id, learner state, traversal start (s); slot == robot id, and
        # an id no robot of this trial holds is None.
        self.rows: list[dict[str, Any] | None] = []
        self.lrn: Learner = make_learner(self.spec, len(self.names), [],
                                         np.random.Generator(np.random.PCG64(learner_ss)))
        self._observe = observe_in(self.lrn, scenario.file)  # stops on a non-finite Q
        self.state: list[int] = []
        self.tstart: list[float] = []
        self.visits: list[tuple[float, int, int, str]] = []
        self.traversals: list[tuple[int, int, float, float, float, float, float]] = []
        self.snapshots: list[tuple[float, int, int, int, float]] = []
        self.events: list[tuple[float, str, int, str]] = []
        self.step = 0
        self._pending_events = [e for e in scenario.events if e.at_s <= horizon]
        self._pending: list[list[float]] = [[] for _ in scenario.circuits]  # breakdowns waiting
        snap = scenario.snapshot_minutes * 60.0
        self._snap_every = int(round(snap / self.dt)) if snap > 0 else 0
        self._next_snap = 0
        if start is None:
            ks = [scenario.circuit_index(r.start or self.names[0]) for r in scenario.robots]
            poses = place_robots(self.world, ks, self.params, self._place_rng)
            for rid, (spec_r, k, pose) in enumerate(zip(scenario.robots, ks, poses, strict=True)):
                self._new_robot(rid, spec_r.name, spec_r.speed, spec_r.group, k, pose)
                self.lrn.add_robot(rid)
            for rid in range(len(self.rows)):
                self._decide(rid, -1)
        else:
            self._restore(self._end)

    # ------------------------------------------------------------------ robots
    def _new_robot(self, rid: int, name: str, speed: float, group: str | None, circuit: int,
                   pose: np.ndarray) -> int:
        while len(self.rows) <= rid:
            self.rows.append(None)
            self.state.append(-1)
            self.tstart.append(0.0)
        self.rows[rid] = {"robot": rid, "name": name, "speed": float(speed), "group": group,
                          "added_s": self.step * self.dt, "removed_s": math.nan,
                          "start_circuit": int(circuit)}
        self.state[rid] = -1
        self.tstart[rid] = self.step * self.dt
        self.pose[rid] = pose
        self.est[rid] = pose
        self.speed[rid] = speed
        self.istate[rid] = (1, -1, 0, 1, K.MODE_WAIT, circuit)
        self.memory[rid] = K.new_memory(1)[0]
        return rid

    def _restore(self, end: EndState) -> None:
        """Recreate the robots of an end state (ids kept; circuit values are this
        scenario's: trial.py's rule)."""
        resume: dict[int, tuple[int, float]] = {}
        fresh = []
        for rob in end.robots:
            pose = None if rob.pose is None else np.asarray(rob.pose, float)
            if pose is None or pose.shape != (3,) or self._overlapping(pose):
                n = len(self.rows)
                pose = place_robots(self.world, [rob.last_circuit], self.params,
                                    self._place_rng,
                                    occupied=self.pose[:n][self.istate[:n, K.I_ACTIVE] == 1])[0]
            rid = self._new_robot(rob.robot, rob.name, rob.speed, rob.group, rob.last_circuit,
                                  pose)
            self.state[rid] = rob.state
            saved = rob.learner
            self.lrn.add_robot(rid, saved if saved is not None and
                               saved.get("kind") == self.spec.kind else None)
            if rob.resume is not None:
                resume[rid] = rob.resume
            else:
                fresh.append(rid)
        for rid, (k, elapsed) in resume.items():
            self.istate[rid, K.I_CIRCUIT] = k
            self.istate[rid, K.I_PHASE] = 1
            self.tstart[rid] = -elapsed
        for rid in fresh:
            self._decide(rid, self.state[rid])

    def _overlapping(self, pose: np.ndarray) -> bool:
        n = len(self.rows)
        act = self.istate[:n, K.I_ACTIVE] == 1
        both = np.vstack([self.pose[:n][act], pose[None, :]])
        return min_clearance(both, np.ones(len(both), bool), self.world.walls,
                             self.params.radius) < 0.0

    def _decide(self, rid: int, state: int) -> None:
        k = (self._decide_hook(self, rid, state) if self._decide_hook is not None
             else self.lrn.choose(rid, state))
        self.istate[rid, K.I_CIRCUIT] = k
        self.istate[rid, K.I_PHASE] = 0
        self.tstart[rid] = self.step * self.dt

    # ------------------------------------------------------------------ stepping
    def run_until(self, stop_step: int) -> None:
        """Advance the trial to ``stop_step`` (capped at the horizon)."""
        stop_step = min(stop_step, self.horizon_step)
        while self.step < stop_step:
            nxt = stop_step
            if self._pending_events:
                nxt = min(nxt, int(round(self._pending_events[0].at_s / self.dt)))
            if self._snap_every and self._next_snap <= self.horizon_step:
                nxt = min(nxt, self._next_snap)
            if self.step >= nxt:
                self._due()
                if self.step >= stop_step:
                    break
                continue
            step, n_vis, _status = K.advance(
                self.step, nxt, self.pose, self.est, self.speed, self.istate, self.memory,
                self.world.targets, self.world.walls, self._packed, self.rng_state,
                self._visit_buf)
            self.step = int(step)
            self._handle_visits(n_vis)
            self._due()
        if self.step >= self.horizon_step:
            self._due()

    def _due(self) -> None:
        while self._pending_events and int(round(self._pending_events[0].at_s / self.dt)) <= self.step:
            self._apply_event(self._pending_events.pop(0))
        if self._snap_every and self._next_snap <= self.step and self._next_snap < self.horizon_step:
            self._snapshot(self._next_snap * self.dt)
            self._next_snap += self._snap_every

    def _handle_visits(self, n_vis: int) -> None:
        decisions = []
        for s, rid, k, target in self._visit_buf[:n_vis].tolist():
            now = s * self.dt
            if self.istate[rid, K.I_ACTIVE] != 1:
                continue  # broke down at an earlier visit of this chunk
            self.visits.append((now, rid, k, _TARGET[target]))
            if self._pending[k]:
                # A breakdown that found nobody on circuit k takes the first robot to visit
                # it; it leaves at the end of this kernel chunk (at most one delivery later).
                since = self._pending[k].pop(0)
                self._remove(rid, pending_removal_detail(self.names[k], since))
                continue
            if target == 1:
                t = now - self.tstart[rid]
                if t <= 0.0:
                    raise ModelError(
                        f"circuit {self.names[k]!r} has a zero-length traversal; give it "
                        "positive leg lengths or service times", file=self.scenario.file,
                        key="queueing.service")
                value = self.values[k]
                reward = value / t
                self.traversals.append((rid, k, self.tstart[rid], now, t, reward, value))
                self._observe(rid, self.state[rid], k, reward, k)
                self.state[rid] = k
                decisions.append(rid)
        for rid in decisions:
            if self.istate[rid, K.I_ACTIVE] == 1:
                self._decide(rid, self.state[rid])

    def _apply_event(self, ev) -> None:
        now = self.step * self.dt
        n = len(self.rows)
        active = self.istate[:n, K.I_ACTIVE] == 1
        if ev.kind == "set_value":
            k = self.scenario.circuit_index(ev.circuit)
            self.values[k] = float(ev.value)
            self.events.append((now, ev.kind, -1, value_detail(ev)))
        elif ev.kind == "remove_robot":
            if ev.robot is not None:
                matches = [r for r in range(n) if active[r] and self.rows[r]["name"] == ev.robot]
                detail = named_removal_detail(ev, present=bool(matches))
                if not matches:
                    self.events.append((now, ev.kind, -1, detail))
                    return
                # Names are unique: the robot is named, nothing is drawn (as in queueing).
                self._remove(matches[0], detail)
                return
            else:
                k = self.scenario.circuit_index(ev.circuit)
                matches, rule = breakdown_candidates(
                    [r for r in range(n) if active[r]], k,
                    lambda r: dedicated_circuit(self.lrn, r, len(self.names)),
                    lambda r: int(self.istate[r, K.I_LAST]))
                detail = circuit_removal_detail(ev, rule)
                if not matches:
                    # Nobody serves the circuit now: the next robot to visit it breaks down.
                    self._pending[k].append(now)
                    self.events.append((now, ev.kind, -1, detail))
                    return
            rid = matches[int(self._event_rng.integers(len(matches)))]
            self._remove(rid, detail)
        else:  # add_robot
            k = self.scenario.circuit_index(ev.circuit) if ev.circuit else 0
            pose = place_robots(self.world, [k], self.params, self._place_rng,
                                occupied=self.pose[:n][active])[0]
            names = {r["name"] for r in self.rows if r is not None}
            rid = self._next_id
            self._next_id += 1
            name = new_robot_name(ev.name, rid, names)
            self._new_robot(rid, name, float(ev.speed), ev.group, k, pose)
            self.lrn.add_robot(rid)
            self.events.append((now, ev.kind, rid, added_detail(name, float(ev.speed),
                                                                self.names[k])))
            self._decide(rid, -1)

    def _remove(self, rid: int, detail: str) -> None:
        now = self.step * self.dt
        self.istate[rid, K.I_ACTIVE] = 0  # leaves the arena: its body no longer blocks
        self.rows[rid]["removed_s"] = now
        self.lrn.remove_robot(rid)
        self.events.append((now, "remove_robot", rid, detail))

    def _snapshot(self, now: float) -> None:
        tables = self.lrn.q_tables()
        if not tables:
            return
        n_circ = len(self.names)
        for r in sorted(tables):
            q = tables[r]
            for s in range(q.shape[0]):
                state = -1 if s == n_circ else s
                for a in range(q.shape[1]):
                    self.snapshots.append((now, r, state, a, float(q[s, a])))

    # ------------------------------------------------------------------ output
    @property
    def active(self) -> np.ndarray:
        """Boolean mask of the robots (by id) still in the arena."""
        return self.istate[: len(self.rows), K.I_ACTIVE] == 1

    def finish(self) -> TrialLog:
        """The :class:`TrialLog` of the trial so far (call after the last ``run_until``),
        built by the log builder both backends share (``trial._build_log``)."""
        now = self.step * self.dt
        self._snapshot(now)
        n = len(self.rows)
        rows = [r if r is not None else {} for r in self.rows]
        last, circ, poses = [], [], {}
        for rid in range(n):
            k_last = int(self.istate[rid, K.I_LAST])
            circuit = int(self.istate[rid, K.I_CIRCUIT])
            # A robot between pick-up and delivery resumes that traversal.
            on_way_to_sink = circuit >= 0 and int(self.istate[rid, K.I_PHASE]) == 1 and \
                k_last == circuit
            last.append(2 * max(k_last, 0) + (0 if on_way_to_sink else 1))
            circ.append(circuit)
            poses[rid] = {"pose": [float(v) for v in self.pose[rid]]}
        column = lambda key: [r.get(key) for r in rows]  # noqa: E731
        visits = ([v[0] for v in self.visits], [v[1] for v in self.visits],
                  [2 * v[2] + (v[3] == "sink") for v in self.visits])
        return _build_log(
            scenario=self.scenario, spec=self.spec, seed=self.seed, horizon=now, lrn=self.lrn,
            values=self.values,
            robots=(column("name"), column("speed"), column("group"), column("added_s"),
                    column("removed_s"), column("start_circuit")),
            alive=[r is not None and self.istate[i, K.I_ACTIVE] == 1
                   for i, r in enumerate(self.rows)],
            state=self.state, last=last, circ=circ, tstart=self.tstart, visits=visits,
            traversals=self.traversals, snapshots=self.snapshots, events=self.events,
            next_id=self._next_id, backend="spatial", robot_extra=poses,
            meta_extra={"spatial": self.params.to_mapping()})


def simulate(scenario: Scenario, seed: RngLike, *, hours: float | None = None,
             start: Mapping[str, Any] | None = None,
             learner: LearnerSpec | None = None) -> TrialLog:
    """Simulate one trial of ``scenario`` with the spatial backend.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [2, 6], "sink": [2, 2]}],
    ...     "robots": {"count": 1, "speed": 0.25}})
    >>> log = simulate(sc, 3, hours=0.02)
    >>> sorted(set(log.visits["target"]))
    ['sink', 'source']
    """
    trial = SpatialTrial(scenario, seed, hours=hours, start=start, learner=learner)
    trial.run_until(trial.horizon_step)
    return trial.finish()


def run_trials(scenario: Scenario, seeds: Sequence[RngLike], *, hours: float | None = None,
               starts: Sequence[Mapping[str, Any] | None] | None = None,
               learner: LearnerSpec | None = None,
               workers: int | None = None) -> list[TrialLog]:
    """Run one spatial trial per seed (the backend protocol of ``docs/architecture.md``).

    ``starts[i]`` (optional) is the ``end_state`` trial ``i`` continues from. Trials run
    on ``workers`` threads (default: the number of CPUs); results do not depend on it.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [2, 6], "sink": [2, 2]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> logs = run_trials(sc, [1, 2], hours=0.02)
    >>> [len(log.robots) for log in logs]
    [2, 2]
    """
    seeds = check_seeds(seeds)
    check_starts(seeds, starts)

    def one(i: int) -> TrialLog:
        return simulate(scenario, seeds[i], hours=hours,
                        start=None if starts is None else starts[i], learner=learner)

    workers = workers or os.cpu_count() or 1
    if workers <= 1 or len(seeds) <= 1:
        return [one(i) for i in range(len(seeds))]
    with ThreadPoolExecutor(max_workers=min(workers, len(seeds))) as pool:
        return list(pool.map(one, range(len(seeds))))

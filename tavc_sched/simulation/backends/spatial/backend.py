"""The spatial backend: ``run_seeds(scenario, seeds, ...) -> list[TrialLog]``.

Each trial is a :class:`SpatialTrial`: the compiled kernel (:mod:`.kernel`) moves the
robots until one delivers at a sink, an event or a Q-snapshot is due, or the trial
ends; Python then makes the learner calls (the same learners as the queueing backend,
from :func:`~tavc_sched.simulation.learners.make_learner`), applies events and logs, and
the kernel continues. Trials run in a thread pool: the kernel releases the GIL, so two
cores run two trials at once, and every trial has its own random streams
(:func:`~tavc_sched.simulation.backends.queueing.engine.trial_streams`), so results do not depend on the
number of threads.

A traversal of circuit ``k`` runs from the robot's last delivery (or its start) to its
delivery at ``sink_k`` via a pick-up at ``source_k``; the learner observes reward
``w_k / t`` and chooses the next circuit, exactly as in the queueing backend.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from tavc_sched._rng import RngLike
from tavc_sched.simulation._validate import check_seeds
from tavc_sched.simulation.backends import renamed_run_seeds
from tavc_sched.simulation.backends.spatial import kernel as K
from tavc_sched.simulation.backends.spatial.params import SpatialParams
from tavc_sched.simulation.backends.spatial.sensing import min_clearance
from tavc_sched.simulation.backends.spatial.world import World, place_robots
from tavc_sched.simulation.limits import trial_horizon_s
from tavc_sched.simulation.scenario import LearnerSpec, Scenario
from tavc_sched.simulation.trial.core import (
    DECIDE,
    DONE,
    EVENT,
    OBSERVE,
    REMOVED,
    SNAPSHOT,
    ZERO_TRAVERSAL,
    Stop,
    TrialCore,
)
from tavc_sched.simulation.trial.log import TrialLog
from tavc_sched.simulation.trial.rules import check_starts

__all__ = ["run_seeds", "simulate", "SpatialTrial", "SpatialStepper"]

_TARGET = ("source", "sink")
_VISIT_BUFFER = 4096


class SpatialStepper:
    """The spatial backend's :class:`~tavc_sched.simulation.trial.core.Stepper`: the arena,
    the robots' bodies, and the compiled motion kernel (:mod:`.kernel`).

    The kernel moves every robot in steps of ``dt`` until a visit, a due event or
    snapshot, or ``until``; the visits of a chunk are then handled in their order (a
    held breakdown takes its robot, a delivery ends a traversal: its reward ``w_k / t``
    is logged and observed), and the robots that delivered decide.

    Parameters
    ----------
    core
        The trial's :class:`~tavc_sched.simulation.trial.core.TrialCore`.
    params
        The spatial parameters (default the scenario's ``[spatial]``).
    """

    def __init__(self, core: Any, params: SpatialParams | None = None):
        scenario = core.scenario
        self.core = core
        self.params = params or SpatialParams.from_mapping(scenario.spatial, file=scenario.file)
        self.world = World.from_scenario(scenario, self.params)
        self.dt = self.params.dt
        self.horizon_step = int(round(core.horizon / self.dt))
        place_ss, kernel_ss, event_ss = core.timing_ss.spawn(3)
        self._place_rng = np.random.Generator(np.random.PCG64(place_ss))
        self._event_rng = np.random.Generator(np.random.PCG64(event_ss))
        self.rng_state = np.array(
            [np.random.Generator(np.random.PCG64(kernel_ss)).integers(0, 2**63)], np.uint64)
        self.names = scenario.circuit_names
        self.values = list(core.values)
        cap = max(core.capacity, 1)
        self.pose = np.zeros((cap, 3))
        self.est = np.zeros((cap, 3))
        self.speed = np.ones(cap)
        self.istate = np.zeros((cap, K.N_ISTATE), np.int64)
        self.istate[:, K.I_CIRCUIT] = -1
        self.istate[:, K.I_LAST] = -1
        self.memory = K.new_memory(cap)
        self.state = np.full(cap, -1, np.int64)  # the learner state of each robot
        self.tstart = np.zeros(cap)  # when its traversal started (s)
        self._visit_buf = np.zeros((_VISIT_BUFFER + cap, K.N_VISIT), np.int64)
        self._packed = self.params.packed()
        self.visits: list[tuple[float, int, int, str]] = []
        self.traversals: list[tuple[int, int, float, float, float, float, float]] = []
        self.step = 0
        self._events = [(i, e) for i, e in enumerate(scenario.events) if e.at_s <= core.horizon]
        self._pending: list[list[float]] = [[] for _ in scenario.circuits]  # breakdowns held
        snap = scenario.snapshot_minutes * 60.0
        self._snap_every = int(round(snap / self.dt)) if snap > 0 else 0
        self._next_snap = 0
        self._front: list[Stop] = []  # stops due before the stepper goes on (asked decisions)
        self._until = 0
        self._stops = self._run(self._place_initial(core.initial, not core.continued))

    # ------------------------------------------------------------------ robots
    def _place_initial(self, robots: Sequence[Any], fresh_trial: bool) -> list[Stop]:
        """Place the initial robots; the decisions they need first."""
        if fresh_trial:
            ks = [rob.last_circuit for rob in robots]
            poses = place_robots(self.world, ks, self.params, self._place_rng)
            for rob, pose in zip(robots, poses, strict=True):
                self._new_robot(rob.robot, rob.last_circuit, rob.speed, pose, 0.0)
            return [Stop(DECIDE, 0.0, robot=rob.robot, state=-1) for rob in robots]
        fresh = []
        for rob in robots:  # a continuation: its poses where they are free, else placed
            pose = None if rob.pose is None else np.asarray(rob.pose, float)
            if pose is None or pose.shape != (3,) or self._overlapping(pose):
                pose = place_robots(self.world, [rob.last_circuit], self.params,
                                    self._place_rng, occupied=self.pose[self._active()])[0]
            self._new_robot(rob.robot, rob.last_circuit, rob.speed, pose, 0.0)
            self.state[rob.robot] = rob.state
            if rob.resume is None:
                fresh.append(rob.robot)
        for rob in robots:
            if rob.resume is not None:  # between pick-up and delivery: it goes on
                k, elapsed = rob.resume
                self.istate[rob.robot, K.I_CIRCUIT] = k
                self.istate[rob.robot, K.I_PHASE] = 1
                self.tstart[rob.robot] = -elapsed
        return [Stop(DECIDE, 0.0, robot=r, state=int(self.state[r])) for r in fresh]

    def _new_robot(self, rid: int, circuit: int, speed: float, pose: np.ndarray,
                   now: float) -> None:
        self.state[rid] = -1
        self.tstart[rid] = now
        self.pose[rid] = pose
        self.est[rid] = pose
        self.speed[rid] = speed
        self.istate[rid] = (1, -1, 0, 1, K.MODE_WAIT, circuit)
        self.memory[rid] = K.new_memory(1)[0]

    def _active(self) -> np.ndarray:
        return self.istate[:, K.I_ACTIVE] == 1

    def _overlapping(self, pose: np.ndarray) -> bool:
        both = np.vstack([self.pose[self._active()], pose[None, :]])
        return min_clearance(both, np.ones(len(both), bool), self.world.walls,
                             self.params.radius) < 0.0

    # ------------------------------------------------------------------ the protocol
    def advance(self, until: float) -> Stop:
        """The next stop before time ``until`` (rounded to a step), else ``DONE``."""
        self._until = int(round(until / self.dt))
        while True:
            stop = self._front.pop(0) if self._front else next(self._stops)
            if stop.kind != DECIDE or self.istate[stop.robot, K.I_ACTIVE] == 1:
                return stop  # (a robot taken out since it delivered decides nothing)

    def add(self, robot: int, circuit: int, speed: float, now: float) -> None:
        pose = place_robots(self.world, [circuit], self.params, self._place_rng,
                            occupied=self.pose[self._active()])[0]
        self._new_robot(robot, circuit, speed, pose, now)

    def remove(self, robot: int) -> None:
        self.istate[robot, K.I_ACTIVE] = 0  # leaves the arena: its body no longer blocks

    def set_value(self, circuit: int, value: float) -> None:
        self.values[circuit] = value

    def hold_breakdown(self, circuit: int, now: float) -> None:
        self._pending[circuit].append(now)

    def ask(self, robot: int) -> None:
        self._front.append(Stop(DECIDE, self.step * self.dt, robot=robot,
                                state=int(self.state[robot])))

    def dispatch(self, robot: int, circuit: int) -> None:
        self.istate[robot, K.I_CIRCUIT] = circuit
        self.istate[robot, K.I_PHASE] = 0
        self.tstart[robot] = self.step * self.dt

    def last_circuit(self, robot: int) -> int:
        return int(self.istate[robot, K.I_LAST])

    def pick(self, n: int) -> int:
        return int(self._event_rng.integers(n))

    # ------------------------------------------------------------------ stepping
    def _run(self, initial: list[Stop]) -> Iterator[Stop]:
        """The stops of the whole trial, in order (resumed by :meth:`advance`)."""
        yield from initial
        while True:
            stop_step = min(self._until, self.horizon_step)
            while self.step < stop_step:
                nxt = stop_step
                if self._events:
                    nxt = min(nxt, int(round(self._events[0][1].at_s / self.dt)))
                if self._snap_every and self._next_snap <= self.horizon_step:
                    nxt = min(nxt, self._next_snap)
                if self.step >= nxt:
                    yield from self._due()
                    if self.step >= stop_step:
                        break
                    continue
                step, n_vis, _status = K.advance(
                    self.step, nxt, self.pose, self.est, self.speed, self.istate, self.memory,
                    self.world.targets, self.world.walls, self._packed, self.rng_state,
                    self._visit_buf)
                self.step = int(step)
                yield from self._visits(n_vis)
                yield from self._due()
            if self.step >= self.horizon_step:
                yield from self._due()
            yield Stop(DONE, self.step * self.dt)

    def _due(self) -> Iterator[Stop]:
        while self._events and int(round(self._events[0][1].at_s / self.dt)) <= self.step:
            yield Stop(EVENT, self.step * self.dt, index=self._events.pop(0)[0])
        if self._snap_every and self._next_snap <= self.step and self._next_snap < self.horizon_step:
            yield Stop(SNAPSHOT, self._next_snap * self.dt)
            self._next_snap += self._snap_every

    def _visits(self, n_vis: int) -> Iterator[Stop]:
        delivered = []
        for s, rid, k, target in self._visit_buf[:n_vis].tolist():
            now = s * self.dt
            if self.istate[rid, K.I_ACTIVE] != 1:
                continue  # broke down at an earlier visit of this chunk
            self.visits.append((now, rid, k, _TARGET[target]))
            if self._pending[k]:
                # A breakdown that found nobody on circuit k takes the first robot to visit
                # it; it leaves at the end of this kernel chunk (at most one delivery later).
                since = self._pending[k].pop(0)
                self.remove(rid)
                yield Stop(REMOVED, now, robot=rid, circuit=k, since=since)
                continue
            if target == 1:
                t = now - float(self.tstart[rid])
                if t <= 0.0:
                    yield Stop(ZERO_TRAVERSAL, now, circuit=k)
                value = self.values[k]
                reward = value / t
                self.traversals.append((rid, k, float(self.tstart[rid]), now, t, reward, value))
                state = int(self.state[rid])
                self.state[rid] = k
                yield Stop(OBSERVE, now, robot=rid, circuit=k, state=state, reward=reward)
                delivered.append(rid)
        for rid in delivered:
            yield Stop(DECIDE, self.step * self.dt, robot=rid, state=int(self.state[rid]))

    # ------------------------------------------------------------------ output
    def columns(self) -> dict[str, Any]:
        """The logs and final robot state, as ``trial._build_log`` takes them."""
        n = len(self.core.name)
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
        visits = ([v[0] for v in self.visits], [v[1] for v in self.visits],
                  [2 * v[2] + (v[3] == "sink") for v in self.visits])
        return {"visits": visits, "traversals": self.traversals, "snapshots": [],
                "state": self.state[:n].tolist(), "last": last, "circ": circ,
                "tstart": self.tstart[:n].tolist(), "robot_extra": poses}


class SpatialTrial:
    """One trial of the spatial simulation, advanced in chunks (for logs and pictures):
    a :class:`~tavc_sched.simulation.trial.core.TrialCore` around a :class:`SpatialStepper`.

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
        choose = None if decide is None else (lambda robot, state: decide(self, robot, state))
        self.core = TrialCore(scenario, seed, horizon=trial_horizon_s(scenario, hours, start),
                              start=start, learner=learner, choose=choose)
        self.stepper = SpatialStepper(self.core, params)
        self.scenario, self.seed = scenario, seed
        self.params, self.world, self.dt = self.stepper.params, self.stepper.world, self.stepper.dt
        self.horizon_step = self.stepper.horizon_step
        self.names = scenario.circuit_names
        # The robots' arrays, shared with the stepper (pictures read them).
        self.pose, self.istate = self.stepper.pose, self.stepper.istate

    @property
    def step(self) -> int:
        """The current time step."""
        return self.stepper.step

    @property
    def n_robots(self) -> int:
        """The robot ids so far (``0 .. n_robots - 1``; a continuation's gaps included)."""
        return len(self.core.name)

    def start_circuit(self, robot: int) -> int:
        """The circuit at whose sink ``robot`` started."""
        return self.core.start_circuit[robot]

    def run_until(self, stop_step: int) -> None:
        """Advance the trial to ``stop_step`` (capped at the horizon)."""
        self.core.run(self.stepper, until=min(stop_step, self.horizon_step) * self.dt)

    @property
    def active(self) -> np.ndarray:
        """Boolean mask of the robots (by id) still in the arena."""
        return self.istate[: self.n_robots, K.I_ACTIVE] == 1

    def finish(self) -> TrialLog:
        """The :class:`TrialLog` of the trial so far (call after the last ``run_until``),
        built by the trial core both backends share."""
        now = self.step * self.dt
        self.core.snapshot(now)
        return self.core.log(self.stepper, now=now, backend="spatial",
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


def run_seeds(scenario: Scenario, seeds: Sequence[RngLike], *, hours: float | None = None,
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
    >>> logs = run_seeds(sc, [1, 2], hours=0.02)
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


#: The protocol's function under its name before there was one ``run_trials`` (warns).
run_trials = renamed_run_seeds(run_seeds)

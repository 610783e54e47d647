"""A SimPy model of the queueing circuit network: the reference for ``bench_engine.py``.

Same network and semantics as :mod:`tavc_sched.simulation.backends.queueing.engine` (see
``queueing_model.py``), written the way SimPy is meant to be used, so that its cost is
SimPy's and not ours:

* a robot is a process: ``yield`` a leg, ``yield server.request()``, ``yield
  env.timeout(service)``, and so on round its circuits;
* a target is a ``simpy.Resource(capacity=1)`` (FCFS);
* a congestion-free leg is a plain ``env.timeout``;
* a congested leg (``beta > 0``: every rider progresses at ``1 / (1 + beta (n - 1))``)
  keeps one virtual clock and wakes only the rider that finishes next, with one
  ``env.timeout`` per change of load (stale ones are ignored by a version number) --
  the textbook processor-sharing idiom; interrupting every rider at every change
  would cost O(n) SimPy events per change;
* random times are drawn in blocks of 4096 unit-mean variates, as the engine does
  (a NumPy call per draw would cost more than the SimPy event it times).

The learner, when there is one, is the toolkit's own (``make_learner``), called once
per traversal; ``learner=False`` gives the bare network: each robot keeps the circuit
a ``fixed`` learner assigns it, without calling any learner. Only used by
``benchmarks/bench_engine.py`` (SimPy is a bench-only dependency, ``pip install ".[bench]"``:
it is imported when a SimPy model first runs, so that this module, and the scripts that
import it, load without it and fail only on the missing SimPy).
"""

from __future__ import annotations

import heapq
import itertools
from typing import TYPE_CHECKING

import numpy as np

from tavc_sched.simulation.learners import FixedLearner, make_learner
from tavc_sched.simulation.scenario import LearnerSpec, Scenario

if TYPE_CHECKING:
    import simpy


class _Units:
    """Unit-mean random times, drawn in blocks (``next(units)``)."""

    def __init__(self, params, rng: np.random.Generator, block: int = 4096):
        self._draw = lambda: params.sample(1.0, rng, size=block).tolist()
        self._it = iter(())

    def __next__(self) -> float:
        try:
            return next(self._it)
        except StopIteration:
            self._it = iter(self._draw())
            return next(self._it)


class _CongestedLeg:
    """A directed leg on which ``n`` riders each progress at ``1 / (1 + beta (n - 1))``.

    A virtual clock ``v`` advances by ``dt / slowdown(n)``; a rider with base time ``b``
    joining at ``v0`` finishes when ``v`` reaches ``v0 + b``. Only the next finisher has
    a pending ``env.timeout``; a change of load reschedules it.
    """

    def __init__(self, env: simpy.Environment, beta: float, seq: itertools.count):
        self.env, self.beta, self.seq = env, beta, seq
        self.v = self.t = 0.0
        self.riders: list[tuple[float, int, simpy.Event]] = []
        self.version = 0

    def ride(self, work: float) -> simpy.Event:
        """The event that fires when a rider joining now with ``work`` base seconds is done."""
        n = len(self.riders)
        if n:
            self.v += (self.env.now - self.t) / (1.0 + self.beta * (n - 1))
        self.t = self.env.now
        done = self.env.event()
        heapq.heappush(self.riders, (self.v + work, next(self.seq), done))
        self._schedule()
        return done

    def _schedule(self) -> None:
        self.version += 1
        if self.riders:
            slow = 1.0 + self.beta * (len(self.riders) - 1)
            wake = self.env.timeout((self.riders[0][0] - self.v) * slow, self.version)
            wake.callbacks.append(self._finish)

    def _finish(self, wake: simpy.Event) -> None:
        if wake.value != self.version:
            return  # the load changed after this timeout was set
        v, _, done = heapq.heappop(self.riders)
        self.v, self.t = v, self.env.now
        self._schedule()
        done.succeed()


def simpy_trial(scenario: Scenario, seed: int, hours: float, *, learner: bool = True) -> dict[str, list]:
    """Run one trial of ``scenario`` in SimPy.

    Parameters
    ----------
    scenario
        Circuits, robots, ``[queueing]`` and (with ``learner``) ``[learner]``.
    seed
        Seed of this trial's random times (and learner).
    hours
        Trial length.
    learner
        ``False``: the bare network -- robots keep the circuits a ``fixed`` learner
        with ``scenario.learner.counts`` (default: as even as possible) assigns.

    Returns
    -------
    dict
        ``visits``: ``(time, robot, target)`` with target ``2k`` (source) or ``2k + 1``
        (sink); ``traversals``: ``(robot, circuit, duration)``.
    """
    import simpy

    params = scenario.queueing_params
    rng = np.random.default_rng(seed)
    units = _Units(params, rng)
    env = simpy.Environment()
    names = scenario.circuit_names
    points = [p for c in scenario.circuits for p in (c.source, c.sink)]
    servers = [simpy.Resource(env, capacity=1) for _ in points]
    values = [c.value for c in scenario.circuits]
    robots = range(len(scenario.robots))
    beta = params.congestion
    seq = itertools.count()
    legs = {(a, b): _CongestedLeg(env, beta, seq) for a in range(len(points)) for b in range(len(points))}
    dist = {(a, b): params.leg_distance(points[a], points[b]) for (a, b) in legs}
    out: dict[str, list] = {"visits": [], "traversals": []}
    visits, traversals = out["visits"], out["traversals"]
    if learner:
        lrn = make_learner(scenario.learner, len(names), robots, rng)
        choose, observe = lrn.choose, lrn.observe
    else:
        spec = scenario.learner
        counts = spec.counts or tuple(len(robots) // len(names) + (k < len(robots) % len(names))
                                      for k in range(len(names)))
        fixed = FixedLearner(LearnerSpec(kind="fixed", counts=counts), len(names), robots, rng)
        assigned = [fixed.choose(r, -1) for r in robots]

    def robot(r: int, speed: float, start: int):
        svc = [params.service_mean(names[tg >> 1], "sink" if tg & 1 else "source", speed)
               for tg in range(len(points))]
        pos, state = 2 * start + 1, -1
        while True:
            k = choose(r, state) if learner else assigned[r]
            t0 = env.now
            for a, b in ((pos, 2 * k), (2 * k, 2 * k + 1)):
                work = dist[a, b] / speed * next(units)
                yield env.timeout(work) if beta == 0.0 else legs[a, b].ride(work)
                req = servers[b].request()
                yield req
                yield env.timeout(svc[b] * next(units))
                servers[b].release(req)
                visits.append((env.now, r, b))
            pos = 2 * k + 1
            t = env.now - t0
            traversals.append((r, k, t))
            if learner:
                observe(r, state, k, values[k] / t, k)
            state = k

    for r, spec in enumerate(scenario.robots):
        env.process(robot(r, spec.speed, scenario.circuit_index(spec.start or names[0])))
    env.run(until=hours * 3600.0)
    return out


def simpy_cycle_rate(seconds: float = 0.5) -> float:
    """Events per second of a plain SimPy closed cycle (one process, ``yield timeout``),
    the ceiling of any SimPy model on this machine, measured now."""
    import time

    import simpy

    env = simpy.Environment()

    def cycle():
        while True:
            yield env.timeout(1.0)

    env.process(cycle())
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        n += 10_000
        env.run(until=n)
    return n / (time.perf_counter() - t0)

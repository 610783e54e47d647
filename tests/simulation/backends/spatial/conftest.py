"""Helpers for the spatial backend's tests: a bare kernel harness without learners."""

from __future__ import annotations

import numpy as np
import pytest

from tavc_sched.simulation.backends.spatial import kernel as K
from tavc_sched.simulation.backends.spatial.params import SpatialParams
from tavc_sched.simulation.backends.spatial.world import World


class Harness:
    """Robots on fixed circuits, stepped by the kernel; deliveries restart the circuit."""

    def __init__(self, world: World, poses, circuits, *, speed=0.25, params=None, seed=1):
        self.world = world
        self.p = params or SpatialParams()
        n = len(poses)
        self.pose = np.array(poses, dtype=float).reshape(n, 3)
        self.est = self.pose.copy()
        self.speed = np.broadcast_to(np.asarray(speed, float), (n,)).copy()
        self.istate = np.zeros((n, K.N_ISTATE), np.int64)
        self.istate[:, K.I_ACTIVE] = 1
        self.istate[:, K.I_CIRCUIT] = circuits
        self.istate[:, K.I_LOCALISED] = 1
        self.istate[:, K.I_LAST] = -1
        self.memory = K.new_memory(n)
        self.rng = np.array([seed], np.uint64)
        self.buf = np.zeros((4096, K.N_VISIT), np.int64)
        self.packed = self.p.packed()
        self.step = 0
        self.circuits = np.asarray(circuits)
        self.visits: list[tuple[float, int, int, int]] = []

    def run(self, stop_step: int) -> None:
        while self.step < stop_step:
            step, nv, _ = K.advance(self.step, stop_step, self.pose, self.est, self.speed,
                                    self.istate, self.memory, self.world.targets,
                                    self.world.walls, self.packed, self.rng, self.buf)
            self.step = int(step)
            for s, i, c, tg in self.buf[:nv].tolist():
                self.visits.append((s * self.p.dt, i, c, tg))
                if tg == 1:
                    self.istate[i, K.I_CIRCUIT] = self.circuits[i]
                    self.istate[i, K.I_PHASE] = 0

    def traversal_times(self) -> np.ndarray:
        """Per-robot delivery-to-delivery times, the first traversal of each dropped."""
        out = []
        last: dict[int, float] = {}
        for t, i, _c, tg in self.visits:
            if tg == 1:
                if i in last:
                    out.append(t - last[i])
                last[i] = t
        return np.array(out)


@pytest.fixture
def harness():
    return Harness

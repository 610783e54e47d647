"""The arena of the spatial backend: walls, targets, and where robots start.

A :class:`World` is the static part of a trial: the rectangular arena ``[0, width] x
[0, height]`` bounded by four walls (plus any interior walls of ``[spatial] walls``) and
each circuit's source and sink (targets are reflective markers the laser recognises,
not obstacles). Robot starting poses are found by :func:`place_robots`, which packs
discs on a lattice around the sink each robot starts at, never overlapping.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.simulation.backends.spatial.params import SpatialParams
from tavc_sched.simulation.backends.spatial.sensing import point_segment_distance


@dataclass(frozen=True)
class World:
    """Static geometry of a trial.

    Parameters
    ----------
    width, height
        Arena size (m).
    targets
        ``(K, 2, 2)`` array: ``targets[k, 0]`` is circuit k's source, ``targets[k, 1]``
        its sink (m).
    walls
        ``(W, 4)`` wall segments, the arena boundary first.
    names
        Circuit names in index order.

    Examples
    --------
    >>> w = World.from_layout(12.0, 8.0, [((2, 6), (2.5, 1.5))], names=["high"])
    >>> w.walls.shape, w.targets[0, 1].tolist()
    ((4, 4), [2.5, 1.5])
    """

    width: float
    height: float
    targets: np.ndarray
    walls: np.ndarray
    names: tuple[str, ...]

    def __post_init__(self) -> None:
        if not (self.width > 0 and self.height > 0):
            raise ModelError("arena width and height must be positive", key="arena")
        targets = np.asarray(self.targets, dtype=float)
        if targets.ndim != 3 or targets.shape[1:] != (2, 2) or len(targets) == 0:
            raise ModelError("expected at least one circuit with a source and a sink",
                             key="circuits")
        if len(self.names) != len(targets):
            raise ModelError("one name per circuit expected", key="circuits")
        object.__setattr__(self, "targets", targets)
        object.__setattr__(self, "walls", np.asarray(self.walls, dtype=float).reshape(-1, 4))

    @classmethod
    def from_layout(cls, width: float, height: float,
                    circuits: Sequence[tuple[Sequence[float], Sequence[float]]], *,
                    names: Sequence[str] | None = None,
                    walls: Sequence[Sequence[float]] = ()) -> World:
        """Build a world from arena size, ``(source, sink)`` pairs and interior walls."""
        w, h = float(width), float(height)
        boundary = [(0.0, 0.0, w, 0.0), (w, 0.0, w, h), (w, h, 0.0, h), (0.0, h, 0.0, 0.0)]
        targets = np.array([[list(src), list(snk)] for src, snk in circuits], dtype=float)
        names = tuple(names) if names is not None else tuple(f"c{k}" for k in range(len(targets)))
        return cls(w, h, targets, np.array(boundary + [tuple(x) for x in walls]), names)

    @classmethod
    def from_scenario(cls, scenario, params: SpatialParams | None = None) -> World:
        """Build the world of a :class:`~tavc_sched.simulation.scenario.Scenario`."""
        if params is None:
            params = SpatialParams.from_mapping(scenario.spatial, file=scenario.file)
        return cls.from_layout(scenario.arena.width, scenario.arena.height,
                               [(c.source, c.sink) for c in scenario.circuits],
                               names=scenario.circuit_names, walls=params.walls)

    def clearance(self, x: float, y: float) -> float:
        """Distance (m) from ``(x, y)`` to the nearest wall."""
        return min(point_segment_distance(x, y, *seg) for seg in self.walls)

    def inside(self, x: float, y: float) -> bool:
        """True if ``(x, y)`` lies inside the arena rectangle."""
        return 0.0 < x < self.width and 0.0 < y < self.height


def place_robots(world: World, circuits: Sequence[int], params: SpatialParams,
                 rng: np.random.Generator, *, occupied: np.ndarray | None = None) -> np.ndarray:
    """Starting poses ``(R, 3)``: robot ``i`` as near the sink of ``circuits[i]`` as fits.

    Candidate points form a hexagonal lattice (spacing: body diameter plus 0.1 m) around
    each sink, taken nearest first; a point is used if the disc keeps 0.05 m from every
    wall and from every robot already placed (and from the ``occupied`` poses). Headings
    are uniform random.

    Examples
    --------
    >>> w = World.from_layout(12.0, 8.0, [((2, 6), (2, 2))])
    >>> poses = place_robots(w, [0, 0, 0], SpatialParams(), np.random.default_rng(0))
    >>> bool(np.hypot(*(poses[0, :2] - [2, 2])) < 0.1)
    True
    """
    r = params.radius
    spacing = 2.0 * r + 0.1
    placed: list[tuple[float, float]] = []
    if occupied is not None:
        placed.extend((float(x), float(y)) for x, y in np.asarray(occupied)[:, :2])
    n_fixed = len(placed)
    lattice = _hex_lattice(spacing, max(world.width, world.height))
    out = np.empty((len(circuits), 3))
    for i, k in enumerate(circuits):
        sx, sy = world.targets[k, 1]
        for dx, dy in lattice:
            x, y = sx + dx, sy + dy
            if not world.inside(x, y) or world.clearance(x, y) < r + 0.05:
                continue
            if all(math.hypot(x - px, y - py) >= 2.0 * r + 0.05 for px, py in placed):
                break
        else:
            raise ModelError(f"no room for robot {i} in the arena "
                             f"({len(placed) - n_fixed} robots placed)", key="robots")
        placed.append((x, y))
        out[i] = (x, y, rng.uniform(-math.pi, math.pi))
    return out


def _hex_lattice(spacing: float, extent: float) -> list[tuple[float, float]]:
    """Lattice offsets within ``extent`` of the origin, nearest first."""
    n = int(extent / spacing) + 2
    pts = []
    for j in range(-n, n + 1):
        for i in range(-n, n + 1):
            x = (i + 0.5 * (j % 2)) * spacing
            y = j * spacing * math.sqrt(3.0) / 2.0
            if math.hypot(x, y) <= extent:
                pts.append((x, y))
    pts.sort(key=lambda p: (math.hypot(*p), math.atan2(p[1], p[0])))
    return pts

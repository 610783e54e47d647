"""Parameters of the 2-D spatial backend (the ``[spatial]`` table of a scenario).

Every physical number of the simulated robots, their laser, their odometry and their
behaviours lives here, with its unit, so that a scenario file can change it and a
calibration can record it. The numba kernel receives them packed into one float array
(:meth:`SpatialParams.packed`); the index constants below name the slots.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError

#: Pioneer 2DX footprint (m). The physics uses a disc of equal area (documented in
#: docs/spatial.md): sqrt(0.45 * 0.38 / pi) = 0.2333 m.
PIONEER_LENGTH = 0.45
PIONEER_WIDTH = 0.38
EQUAL_AREA_RADIUS = math.sqrt(PIONEER_LENGTH * PIONEER_WIDTH / math.pi)

# Slots of the packed parameter vector read by the kernel (order matters, see packed()).
P_DT = 0
P_RADIUS = 1
P_TURN_RATE = 2
P_REACH = 3
P_LASER_FOV = 4
P_LASER_RANGE = 5
P_ODOM_TRANS = 6
P_ODOM_ROT = 7
P_AVOID_LOOKAHEAD = 8
P_AVOID_MARGIN = 9
P_WALL_DISTANCE = 10
P_TURN_GAIN = 11
P_MOTOR_NOISE = 12
P_CELL = 13
P_HEADWAY = 14
P_BEAMS = 15
P_AVOID_COMMIT = 16
P_DWELL = 17
P_NEEDS_SIGHT = 18
P_STUCK_AFTER = 19
P_REVERSE_TIME = 20
N_PACKED = 21


@dataclass(frozen=True)
class SpatialParams:
    """Physical and behavioural parameters of the spatial simulation.

    Parameters
    ----------
    dt
        Time step (s). The speed requirement is stated for ``dt <= 0.1``.
    radius
        Radius (m) of the robot's disc footprint; default: the disc with the area of the
        Pioneer 2DX's 0.45 m x 0.38 m rectangle.
    turn_rate_deg
        Turn-rate limit (degrees per second) of the unicycle.
    reach
        A pick-up or delivery happens when the robot's centre is closer than ``reach``
        (m) to the target (paper: "a proximity of less than 1 meter").
    dwell
        Seconds a robot stands still within reach of a target to pick up or deliver
        (handling time; 0 = the paper's instantaneous pick-up). While it stands there
        its body is in the way of others -- the queueing at targets emerges from that.
    pickup_needs_sight
        A pick-up or delivery also needs the target in the laser's view (field of view
        and line of sight), as the paper's targets were laser bar-codes: a robot whose
        view is blocked by another robot at the target must wait or manoeuvre.
    laser_beams, laser_fov_deg, laser_range
        Simulated laser range finder: number of beams spread evenly over ``fov``
        degrees centred on the heading, maximum range (m). Targets are seen by it too.
    odom_trans_sigma
        Odometry: relative standard deviation of each step's measured distance.
    odom_rot_sigma
        Odometry: standard deviation (rad) of heading drift per metre travelled.
    avoid_lookahead
        Obstacle avoidance looks this far (m) along the desired path for obstacles.
    avoid_margin
        Extra lateral clearance (m) demanded beyond the body radius.
    avoid_commit
        Seconds an escape heading chosen by obstacle avoidance is kept.
    stuck_after, reverse_time
        A robot that has hardly moved (less than a quarter of its top speed) for
        ``stuck_after`` seconds while trying to drive backs off: it reverses at half
        speed, turning, for ``reverse_time`` seconds. Without it a group boxed in at a
        target (every robot's way blocked by another) can stay boxed in forever.
        ``0`` (default) means ``dwell`` plus a half turn at the turn-rate limit: a robot
        is patient for as long as another robot's handling at a target and turning
        round there explain (see :attr:`patience`).
    wall_distance
        Distance (m) that wall following keeps from the wall on its right.
    turn_gain
        Proportional gain (1/s) from heading error (rad) to turn-rate command.
    motor_noise
        Relative standard deviation of executed speed per step (breaks the exact
        symmetries that would otherwise deadlock identical robots head-on).
    cell_size
        Side (m) of the uniform grid used for neighbour and ray queries; 0 chooses
        ``max(laser_range / 2, 4 * radius)``.
    headway
        Time gap (s): the robot slows so that it would need at least this long to
        reach the nearest obstacle straight ahead at its current speed.
    walls
        Interior wall segments ``[x1, y1, x2, y2]`` (m) besides the arena's boundary.
    provenance
        How the numbers were chosen (free text, kept in the scenario file).
    calibration
        Record of the calibration that chose them (numbers and strings; for the
        reader, the simulation does not use it).

    Examples
    --------
    >>> p = SpatialParams()
    >>> round(p.radius, 4)
    0.2333
    >>> SpatialParams.from_mapping(p.to_mapping(), file=None) == p
    True
    """

    dt: float = 0.1
    radius: float = EQUAL_AREA_RADIUS
    turn_rate_deg: float = 60.0
    reach: float = 1.0
    dwell: float = 0.0
    pickup_needs_sight: bool = True
    laser_beams: int = 31
    laser_fov_deg: float = 180.0
    laser_range: float = 5.0
    odom_trans_sigma: float = 0.02
    odom_rot_sigma: float = 0.02
    avoid_lookahead: float = 0.8
    avoid_margin: float = 0.05
    avoid_commit: float = 1.5
    stuck_after: float = 0.0
    reverse_time: float = 1.5
    wall_distance: float = 0.6
    turn_gain: float = 2.0
    motor_noise: float = 0.05
    cell_size: float = 0.0
    headway: float = 1.0
    walls: tuple[tuple[float, float, float, float], ...] = ()
    provenance: str = ""
    calibration: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        positive = ("dt", "radius", "turn_rate_deg", "reach", "laser_fov_deg", "laser_range",
                    "avoid_lookahead", "wall_distance", "turn_gain", "headway", "reverse_time")
        for name in positive:
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise ModelError(f"expected a positive number, got {value!r}",
                                 key=f"spatial.{name}")
        for name in ("odom_trans_sigma", "odom_rot_sigma", "avoid_margin", "avoid_commit", "dwell",
                     "stuck_after",
                     "motor_noise",
                     "cell_size"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0:
                raise ModelError(f"expected a number >= 0, got {value!r}",
                                 key=f"spatial.{name}")
        walls = []
        for i, wall in enumerate(self.walls):
            if len(wall) != 4 or not all(
                    isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                    for v in wall):
                raise ModelError(f"expected [x1, y1, x2, y2] in metres, got {wall!r}",
                                 key=f"spatial.walls[{i}]")
            walls.append(tuple(float(v) for v in wall))
        object.__setattr__(self, "walls", tuple(walls))
        object.__setattr__(self, "calibration", dict(self.calibration))
        if self.laser_beams < 3:
            raise ModelError(f"expected at least 3 beams, got {self.laser_beams}",
                             key="spatial.laser_beams")
        if self.laser_fov_deg > 360:
            raise ModelError("expected a field of view of at most 360 degrees",
                             key="spatial.laser_fov_deg")
        if self.dt > 0.5:
            # A step must move a body much less than its radius, or sequential collision
            # checks could step over a thin obstacle.
            raise ModelError(f"expected dt <= 0.5 s, got {self.dt}", key="spatial.dt")

    @property
    def patience(self) -> float:
        """Seconds without progress before backing off (``stuck_after`` or its default).

        Examples
        --------
        >>> SpatialParams(dwell=7.0, turn_rate_deg=60.0).patience
        10.0
        """
        return self.stuck_after or self.dwell + 180.0 / self.turn_rate_deg

    @property
    def cell(self) -> float:
        """Grid cell side (m) actually used."""
        return self.cell_size or max(self.laser_range / 2.0, 4.0 * self.radius)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None, *, file: str | None,
                     key: str = "spatial") -> SpatialParams:
        """Build parameters from a ``[spatial]`` table; unknown keys are errors.

        Examples
        --------
        >>> SpatialParams.from_mapping({"dt": 0.05}, file="s.toml").dt
        0.05
        >>> SpatialParams.from_mapping({"dtt": 0.05}, file="s.toml")
        Traceback (most recent call last):
        ...
        tavc_sched._errors.ModelError: s.toml: spatial.dtt: unknown key
        """
        if mapping is None:
            return cls()
        if not isinstance(mapping, Mapping):
            raise ModelError("expected a table", file=file, key=key)
        known = {f.name: f for f in fields(cls)}
        kwargs: dict[str, Any] = {}
        for name, value in mapping.items():
            if name not in known:
                raise ModelError("unknown key", file=file, key=f"{key}.{name}")
            where = f"{key}.{name}"
            if name == "provenance":
                if not isinstance(value, str):
                    raise ModelError("expected a string", file=file, key=where)
            elif name == "calibration":
                if not isinstance(value, Mapping):
                    raise ModelError("expected a table", file=file, key=where)
            elif name == "walls":
                if not isinstance(value, list | tuple):
                    raise ModelError("expected an array of [x1, y1, x2, y2]", file=file,
                                     key=where)
            elif name == "pickup_needs_sight":
                if not isinstance(value, bool):
                    raise ModelError(f"expected true or false, got {value!r}", file=file,
                                     key=where)
            elif name == "laser_beams":
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ModelError(f"expected an integer, got {value!r}", file=file, key=where)
            elif isinstance(value, bool) or not isinstance(value, int | float):
                raise ModelError(f"expected a number, got {value!r}", file=file, key=where)
            else:
                value = float(value)
            kwargs[name] = value
        try:
            return cls(**kwargs)
        except ModelError as exc:
            raise ModelError(exc.reason, file=file, key=exc.key) from None

    def to_mapping(self) -> dict[str, Any]:
        """Return the ``[spatial]`` table (TOML-ready; defaults included, for provenance)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["walls"] = [list(w) for w in self.walls]
        out["calibration"] = dict(self.calibration)
        return out

    def packed(self) -> np.ndarray:
        """Return the float vector the numba kernel reads (slots ``P_*``).

        Examples
        --------
        >>> float(SpatialParams(dt=0.05).packed()[P_DT])
        0.05
        """
        out = np.empty(N_PACKED)
        out[P_DT] = self.dt
        out[P_RADIUS] = self.radius
        out[P_TURN_RATE] = math.radians(self.turn_rate_deg)
        out[P_REACH] = self.reach
        out[P_LASER_FOV] = math.radians(self.laser_fov_deg)
        out[P_LASER_RANGE] = self.laser_range
        out[P_ODOM_TRANS] = self.odom_trans_sigma
        out[P_ODOM_ROT] = self.odom_rot_sigma
        out[P_AVOID_LOOKAHEAD] = self.avoid_lookahead
        out[P_AVOID_MARGIN] = self.avoid_margin
        out[P_WALL_DISTANCE] = self.wall_distance
        out[P_TURN_GAIN] = self.turn_gain
        out[P_MOTOR_NOISE] = self.motor_noise
        out[P_CELL] = self.cell
        out[P_HEADWAY] = self.headway
        out[P_BEAMS] = self.laser_beams
        out[P_AVOID_COMMIT] = self.avoid_commit
        out[P_DWELL] = self.dwell
        out[P_NEEDS_SIGHT] = 1.0 if self.pickup_needs_sight else 0.0
        out[P_STUCK_AFTER] = self.patience
        out[P_REVERSE_TIME] = self.reverse_time
        return out

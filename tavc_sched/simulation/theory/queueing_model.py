"""The queueing interference model of the paper's robot circuits.

A traversal of circuit ``k`` is: leg from the robot's last sink to ``source_k``, FCFS
single-server service at ``source_k`` (pick-up), leg ``source_k -> sink_k``, FCFS
single-server service at ``sink_k`` (delivery). Legs take ``max(0, |p - q| - reach) /
speed`` seconds on average; while ``n`` robots share a directed leg each one progresses
at rate ``1 / (base * (1 + congestion * (n - 1)))`` (the rate semantics of DESIGN.md).
Target services have mean ``service[circuit][target] * reference_speed / speed``.

With exponential times the circuit is a closed product-form network: each leg is a
load-dependent station with completion rate ``mu(n) = n / (D (1 + beta (n - 1)))`` and
each target an FCFS queue, so Mean Value Analysis (:mod:`tavc_sched.simulation.theory.mva`)
gives ``c[k, n]`` and ``t[k, n]`` exactly; for other distributions it is the usual
product-form approximation (exact for the legs while ``congestion == 0``, by the
insensitivity of delay stations).

This module holds the parameter object :class:`QueueingParams` shared with the
discrete-event engine, the circuit-to-network mapping, and the first-principles
calibration of the paper scenario (:func:`first_principles_params`); the procedure is
documented in ``docs/mva.md``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched.simulation.limits import MAX_ARENA_M, MAX_SECONDS, SPEED_RANGE
from tavc_sched.simulation.theory.mva import ClosedNetwork, MVAResult, Station, mva, mva_sweep

#: Distributions of base leg and service times; every one is parametrised by its mean
#: and (except ``exponential`` and ``deterministic``) its coefficient of variation.
DISTRIBUTIONS = ("exponential", "lognormal", "gamma", "deterministic")

#: The two targets of a circuit, in traversal order.
TARGETS = ("source", "sink")

_PARAM_KEYS = (
    "distribution",
    "cv",
    "reach",
    "congestion",
    "reference_speed",
    "service",
    "provenance",
    "calibration",
)


def _number(value: Any, *, file: str | None, key: str, minimum: float = 0.0,
            strict: bool = False, maximum: float = math.inf) -> float:
    """Return ``value`` as a float ``>= minimum`` (``> minimum`` if strict) and
    ``<= maximum``, or raise."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ModelError(f"expected a finite number, got {value!r}", file=file, key=key)
    if value < minimum or (strict and value == minimum):
        relation = ">" if strict else ">="
        raise ModelError(f"expected a number {relation} {minimum:g}, got {value!r}",
                         file=file, key=key)
    if value > maximum:
        raise ModelError(f"expected a number <= {maximum:g}, got {value!r}", file=file, key=key)
    return float(value)


#: Upper bounds of the ``[queueing]`` numbers (``docs/scenario-format.md``, "Limits"):
#: beyond them a draw or a slowdown overflows, or a target is farther than any arena.
_MAXIMA = {"cv": 100.0, "reach": MAX_ARENA_M, "congestion": 1000.0,
           "reference_speed": SPEED_RANGE[1]}


@dataclass(frozen=True)
class QueueingParams:
    """Parameters of the queueing interference model (``[queueing]`` of a scenario).

    Parameters
    ----------
    distribution
        Distribution of base leg times and service times: ``exponential``,
        ``lognormal``, ``gamma`` or ``deterministic``; all draws keep the mean.
    cv
        Coefficient of variation of lognormal and gamma draws (ignored by
        ``exponential``, whose cv is 1, and ``deterministic``, whose cv is 0).
    reach
        Distance (m) at which a robot counts as at a target (paper: under 1 m).
    congestion
        ``beta`` of the leg slowdown ``1 + beta (n - 1)`` with ``n`` robots on a leg.
    reference_speed
        Speed (m/s) at which ``service`` times hold; slower robots manoeuvre slower.
    service
        Circuit name -> ``{"source": s, "sink": s}`` mean service seconds at the
        reference speed. A circuit or target left out gets :func:`target_service_time`.
    provenance
        How the numbers were obtained (free text, kept in the scenario file).
    calibration
        The inputs of the calibration that produced the numbers (free-form numbers,
        recorded for the reader; the model does not use them).

    Examples
    --------
    >>> p = QueueingParams(service={"high": {"source": 10.0, "sink": 12.0}})
    >>> p.leg_distance((0.0, 0.0), (3.0, 4.0))
    4.0
    >>> p.service_mean("high", "sink", speed=0.125)
    24.0
    >>> QueueingParams(congestion=0.5).slowdown(3)
    2.0
    """

    distribution: str = "lognormal"
    cv: float = 0.3
    reach: float = 1.0
    congestion: float = 0.0
    reference_speed: float = 0.25
    service: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    provenance: str = ""
    calibration: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.distribution not in DISTRIBUTIONS:
            raise ModelError(f"distribution must be one of {', '.join(DISTRIBUTIONS)}, "
                             f"got {self.distribution!r}", key="queueing.distribution")
        for name in ("cv", "reach", "congestion", "reference_speed"):
            _number(getattr(self, name), file=None, key=f"queueing.{name}",
                    strict=name == "reference_speed", maximum=_MAXIMA[name])
        frozen: dict[str, dict[str, float]] = {}
        for name, targets in self.service.items():
            if not isinstance(targets, Mapping):
                raise ModelError("expected a table {source = s, sink = s}",
                                 key=f"queueing.service.{name}")
            for target, value in targets.items():
                if target not in TARGETS:
                    raise ModelError(f"unknown target {target!r} (expected source or sink)",
                                     key=f"queueing.service.{name}.{target}")
                _number(value, file=None, key=f"queueing.service.{name}.{target}",
                        maximum=MAX_SECONDS)
            frozen[str(name)] = {t: float(v) for t, v in targets.items()}
        object.__setattr__(self, "service", frozen)
        object.__setattr__(self, "calibration", dict(self.calibration))

    # -- file round trip -------------------------------------------------------------
    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, file: str | None = None,
                     key: str = "queueing", circuits: Sequence[str] = ()) -> QueueingParams:
        """Build and validate parameters from a ``[queueing]`` table.

        ``circuits`` names the scenario's circuits: a ``service`` entry for any other
        name is an error (a typo would otherwise silently fall back to the default).

        Examples
        --------
        >>> QueueingParams.from_mapping({"cv": 0.5}, circuits=["high"]).cv
        0.5
        >>> QueueingParams.from_mapping({"cvv": 0.5}, file="s.toml")
        Traceback (most recent call last):
        ...
        tavc_sched._errors.ModelError: s.toml: queueing.cvv: unknown key (expected one of distribution, cv, reach, congestion, reference_speed, service, provenance, calibration)
        """
        if not isinstance(data, Mapping):
            raise ModelError("expected a table", file=file, key=key)
        for name in data:
            if name not in _PARAM_KEYS:
                raise ModelError(f"unknown key (expected one of {', '.join(_PARAM_KEYS)})",
                                 file=file, key=f"{key}.{name}")
        kwargs: dict[str, Any] = {}
        distribution = data.get("distribution", cls.distribution)
        if distribution not in DISTRIBUTIONS:
            raise ModelError(f"expected one of {', '.join(DISTRIBUTIONS)}, got {distribution!r}",
                             file=file, key=f"{key}.distribution")
        kwargs["distribution"] = distribution
        for name in ("cv", "reach", "congestion", "reference_speed"):
            if name in data:
                kwargs[name] = _number(data[name], file=file, key=f"{key}.{name}",
                                       strict=name == "reference_speed", maximum=_MAXIMA[name])
        service = data.get("service", {})
        if not isinstance(service, Mapping):
            raise ModelError("expected a table of circuit tables", file=file,
                             key=f"{key}.service")
        known = set(circuits)
        checked: dict[str, dict[str, float]] = {}
        for name, targets in service.items():
            where = f"{key}.service.{name}"
            if known and name not in known:
                raise ModelError(f"no circuit named {name!r} (circuits: {', '.join(circuits)})",
                                 file=file, key=where)
            if not isinstance(targets, Mapping):
                raise ModelError("expected a table {source = s, sink = s}", file=file, key=where)
            checked[name] = {}
            for target, value in targets.items():
                if target not in TARGETS:
                    raise ModelError("expected source or sink", file=file,
                                     key=f"{where}.{target}")
                checked[name][target] = _number(value, file=file, key=f"{where}.{target}",
                                                maximum=MAX_SECONDS)
        kwargs["service"] = checked
        provenance = data.get("provenance", "")
        if not isinstance(provenance, str):
            raise ModelError("expected a string", file=file, key=f"{key}.provenance")
        kwargs["provenance"] = provenance
        calibration = data.get("calibration", {})
        if not isinstance(calibration, Mapping):
            raise ModelError("expected a table of numbers", file=file, key=f"{key}.calibration")
        kwargs["calibration"] = {
            str(k): _number(v, file=file, key=f"{key}.calibration.{k}", minimum=-math.inf)
            for k, v in calibration.items()
        }
        return cls(**kwargs)

    def to_mapping(self) -> dict[str, Any]:
        """Return the ``[queueing]`` table (TOML-ready) that :meth:`from_mapping` reads.

        Examples
        --------
        >>> p = QueueingParams(cv=0.2)
        >>> QueueingParams.from_mapping(p.to_mapping()) == p
        True
        """
        return {
            "distribution": self.distribution,
            "cv": self.cv,
            "reach": self.reach,
            "congestion": self.congestion,
            "reference_speed": self.reference_speed,
            "service": {name: dict(t) for name, t in self.service.items()},
            "provenance": self.provenance,
            "calibration": dict(self.calibration),
        }

    # -- the model ---------------------------------------------------------------------
    def leg_distance(self, p: Sequence[float], q: Sequence[float]) -> float:
        """Effective distance (m) of the leg from ``p`` to ``q``: ``max(0, |p-q| - reach)``.

        Examples
        --------
        >>> QueueingParams().leg_distance((0, 0), (0.5, 0))
        0.0
        """
        return max(0.0, math.dist(p, q) - self.reach)

    def service_mean(self, circuit: str, target: str, speed: float) -> float:
        """Mean service seconds at ``target`` of ``circuit`` for a robot of ``speed`` m/s.

        Examples
        --------
        >>> round(QueueingParams().service_mean("any", "source", 0.25), 3)
        8.3
        """
        if target not in TARGETS:
            raise ModelError(f"target must be source or sink, got {target!r}")
        if speed <= 0:
            raise ModelError(f"speed must be positive, got {speed!r}")
        base = self.service.get(circuit, {}).get(target)
        if base is None:
            base = target_service_time(speed=self.reference_speed)
        return base * self.reference_speed / speed

    def slowdown(self, n: int) -> float:
        """Leg slowdown factor ``1 + congestion * (n - 1)`` with ``n >= 1`` robots on it.

        Examples
        --------
        >>> QueueingParams().slowdown(4)
        1.0
        """
        if n < 1:
            raise ValueError(f"n must be at least 1, got {n}")
        return 1.0 + self.congestion * (n - 1)

    def sample(self, mean: float | np.ndarray, rng: np.random.Generator,
               size: int | tuple[int, ...] | None = None) -> np.ndarray:
        """Draw mean-preserving times with this distribution and ``cv``.

        ``mean`` may be an array (broadcast against ``size``); a zero mean gives zero.

        Examples
        --------
        >>> g = np.random.default_rng(1)
        >>> x = QueueingParams(distribution="gamma", cv=0.5).sample(2.0, g, size=200_000)
        >>> bool(abs(x.mean() - 2.0) < 0.01 and abs(x.std() / x.mean() - 0.5) < 0.01)
        True
        """
        mean = np.asarray(mean, dtype=float)
        if np.any(mean < 0):
            raise ValueError("mean times must be non-negative")
        shape = np.broadcast_shapes(mean.shape, () if size is None else np.atleast_1d(size))
        if self.distribution == "deterministic" or (self.cv == 0 and
                                                    self.distribution != "exponential"):
            return np.broadcast_to(mean, shape).copy()
        if self.distribution == "exponential":
            return rng.exponential(1.0, size=shape) * mean
        if self.distribution == "gamma":
            shape_k = 1.0 / self.cv**2
            return rng.gamma(shape_k, 1.0 / shape_k, size=shape) * mean
        sigma2 = math.log1p(self.cv**2)  # lognormal: E = exp(mu + s^2/2), cv^2 = e^{s^2} - 1
        return rng.lognormal(-sigma2 / 2.0, math.sqrt(sigma2), size=shape) * mean


# ---------------------------------------------------------------------------------------
# Circuits as closed networks
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CircuitGeometry:
    """A circuit's name, value and target positions (m), independent of any scenario.

    Examples
    --------
    >>> CircuitGeometry("a", (0.0, 0.0), (3.0, 4.0)).length
    5.0
    """

    name: str
    source: tuple[float, float]
    sink: tuple[float, float]
    value: float = 1.0

    def __post_init__(self) -> None:
        for label in ("source", "sink"):
            point = tuple(float(v) for v in getattr(self, label))
            if len(point) != 2 or not all(math.isfinite(v) for v in point):
                raise ModelError(f"expected [x, y] in metres, got {getattr(self, label)!r}",
                                 key=f"circuits.{self.name}.{label}")
            object.__setattr__(self, label, point)

    @property
    def length(self) -> float:
        """Centre-to-centre distance source-sink (m)."""
        return math.dist(self.source, self.sink)


@dataclass(frozen=True)
class CircuitLayout:
    """What the queueing model needs from a scenario: circuits, parameters, speeds.

    Build one from a :class:`~tavc_sched.simulation.scenario.Scenario`, a raw scenario
    mapping, or directly (see :func:`as_layout`).
    """

    circuits: tuple[CircuitGeometry, ...]
    params: QueueingParams = field(default_factory=QueueingParams)
    speeds: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "circuits", tuple(self.circuits))
        object.__setattr__(self, "speeds", tuple(float(s) for s in self.speeds))
        if not self.circuits:
            raise ModelError("a layout needs at least one circuit", key="circuits")

    def index(self, circuit: int | str) -> int:
        """Index of a circuit given by index or name."""
        if isinstance(circuit, str):
            for k, c in enumerate(self.circuits):
                if c.name == circuit:
                    return k
            raise ModelError(f"no circuit named {circuit!r}", key="circuits")
        if not 0 <= circuit < len(self.circuits):
            raise ModelError(f"circuit index {circuit} out of range", key="circuits")
        return int(circuit)

    def common_speed(self, speed: float | None) -> float:
        """``speed`` if given, else the one speed all robots share, else the reference."""
        if speed is not None:
            if speed <= 0:
                raise ModelError(f"speed must be positive, got {speed!r}")
            return float(speed)
        distinct = sorted(set(self.speeds))
        if len(distinct) > 1:
            raise ModelError(f"robots have several speeds {distinct}; pass speed= or use "
                             "mixed_circuit_mva", key="robots")
        return distinct[0] if distinct else self.params.reference_speed


def _field(row: Any, name: str) -> Any:
    return row.get(name) if isinstance(row, Mapping) else getattr(row, name, None)


def as_layout(scenario: Any) -> CircuitLayout:
    """The :class:`CircuitLayout` of a Scenario, a raw scenario mapping or a layout.

    Examples
    --------
    >>> lay = as_layout({"circuits": [{"name": "a", "source": [1, 1], "sink": [4, 5]}],
    ...                  "robots": {"count": 2, "speed": 0.3}})
    >>> lay.circuits[0].length, lay.speeds
    (5.0, (0.3, 0.3))
    """
    if isinstance(scenario, CircuitLayout):
        return scenario
    file = _field(scenario, "file") if not isinstance(scenario, Mapping) else None
    rows = _field(scenario, "circuits")
    if not rows:
        raise ModelError("expected at least one [[circuits]] table", file=file, key="circuits")
    circuits = []
    for i, row in enumerate(rows):
        name = _field(row, "name")
        if not isinstance(name, str) or not name:
            raise ModelError("expected a circuit name", file=file, key=f"circuits[{i}].name")
        for label in ("source", "sink"):
            point = _field(row, label)
            if not isinstance(point, Sequence) or len(point) != 2:
                raise ModelError("expected [x, y] in metres", file=file,
                                 key=f"circuits[{i}].{label}")
        value = _field(row, "value")
        circuits.append(CircuitGeometry(name, tuple(_field(row, "source")),
                                        tuple(_field(row, "sink")),
                                        1.0 if value is None else float(value)))
    names = [c.name for c in circuits]
    params = getattr(scenario, "queueing_params", None)
    if not isinstance(params, QueueingParams):
        raw = _field(scenario, "queueing")
        params = raw if isinstance(raw, QueueingParams) else QueueingParams.from_mapping(
            raw or {}, file=file, circuits=names)
    robots = _field(scenario, "robots")
    if isinstance(robots, Mapping):   # [robots] count = n, speed = v
        speeds = [float(robots.get("speed", params.reference_speed))] * int(robots.get("count", 0))
    else:
        speeds = [float(_field(r, "speed")) for r in robots or ()]
    return CircuitLayout(tuple(circuits), params, tuple(speeds))


#: Station names of a circuit network, in traversal order.
CIRCUIT_STATIONS = ("to_source", "source", "to_sink", "sink")


def leg_multiplier(congestion: float, max_n: int) -> np.ndarray:
    """``alpha(n) = n / (1 + beta (n - 1))``, ``n = 1..max_n``: a congested leg's speed-up.

    With ``n`` robots on a leg each progresses at ``1 / (D (1 + beta (n - 1)))``, so the
    leg completes robots at ``n / (D (1 + beta (n - 1)))`` = ``alpha(n) / D``.

    Examples
    --------
    >>> leg_multiplier(0.5, 3).round(3).tolist()
    [1.0, 1.333, 1.5]
    """
    n = np.arange(1, max(1, int(max_n)) + 1, dtype=float)
    return n / (1.0 + congestion * (n - 1.0))


def circuit_network(scenario: Any, circuit: int | str, speeds: Sequence[float] | None = None,
                    *, max_robots: int = 32) -> ClosedNetwork:
    """The closed network of robots dedicated to one circuit; one class per speed.

    Stations (in order): ``to_source`` (leg sink -> source), ``source`` (FCFS pick-up),
    ``to_sink`` (leg source -> sink), ``sink`` (FCFS delivery). Legs are delay stations
    when ``congestion == 0``, else load-dependent with :func:`leg_multiplier` sized for
    ``max_robots`` robots. Classes are named ``v=<speed>``.

    Examples
    --------
    >>> lay = CircuitLayout((CircuitGeometry("a", (0, 0), (3, 0)),),
    ...                     QueueingParams(service={"a": {"source": 10, "sink": 10}}))
    >>> circuit_network(lay, "a").demands[:, 0].tolist()
    [8.0, 10.0, 8.0, 10.0]
    """
    lay = as_layout(scenario)
    k = lay.index(circuit)
    geo, params = lay.circuits[k], lay.params
    if speeds is None:
        speeds = [lay.common_speed(None)] if len(set(lay.speeds)) <= 1 else sorted(set(lay.speeds))
    speeds = [float(v) for v in speeds]
    if not speeds or any(v <= 0 for v in speeds) or len(set(speeds)) != len(speeds):
        raise ModelError(f"speeds must be distinct positive numbers, got {speeds!r}")
    speeds_arr = np.array(speeds)
    leg = params.leg_distance(geo.source, geo.sink)
    alpha = leg_multiplier(params.congestion, max_robots) if params.congestion > 0 else None
    kind = "ld" if alpha is not None else "delay"

    def service(target: str) -> Station:
        return Station(target, "fcfs",
                       demand=[params.service_mean(geo.name, target, v) for v in speeds])

    stations = [
        Station("to_source", kind, demand=leg / speeds_arr, rate_multiplier=alpha),
        service("source"),
        Station("to_sink", kind, demand=leg / speeds_arr, rate_multiplier=alpha),
        service("sink"),
    ]
    return ClosedNetwork(stations, classes=[f"v={v:g}" for v in speeds], name=geo.name)


def circuit_sweep(scenario: Any, circuit: int | str, max_robots: int, *,
                  speed: float | None = None) -> list[MVAResult]:
    """Exact MVA of a circuit with ``n = 1..max_robots`` identical robots."""
    lay = as_layout(scenario)
    net = circuit_network(lay, circuit, [lay.common_speed(speed)], max_robots=max_robots)
    return mva_sweep(net, max_robots, method="exact")


def completion_frequencies(scenario: Any, max_robots: int, *,
                           speed: float | None = None) -> np.ndarray:
    """``c[k, n]``: completions per hour of circuit ``k`` with ``n`` identical robots.

    Shape ``(K, max_robots + 1)``, ``c[:, 0] = 0``; by exact MVA of each circuit.
    ``speed`` defaults to the scenario robots' common speed.

    Examples
    --------
    >>> lay = CircuitLayout((CircuitGeometry("a", (0, 0), (2, 0)),),
    ...                     QueueingParams(service={"a": {"source": 1, "sink": 1}}))
    >>> completion_frequencies(lay, 1).tolist()     # 4 m at 0.25 m/s + 2 s = 10 s
    [[0.0, 360.0]]
    """
    if int(max_robots) != max_robots or max_robots < 1:
        raise ModelError(f"max_robots must be a positive whole number, got {max_robots!r}")
    lay = as_layout(scenario)
    c = np.zeros((len(lay.circuits), int(max_robots) + 1))
    for k in range(len(lay.circuits)):
        c[k, 1:] = [3600.0 * r.throughput[0]
                    for r in circuit_sweep(lay, k, int(max_robots), speed=speed)]
    return c


def traversal_times(scenario: Any, max_robots: int, *, speed: float | None = None) -> np.ndarray:
    """``t[k, n] = n / X_k(n)`` seconds, shape ``(K, max_robots + 1)``, ``t[:, 0] = nan``.

    Examples
    --------
    >>> lay = CircuitLayout((CircuitGeometry("a", (0, 0), (2, 0)),),
    ...                     QueueingParams(service={"a": {"source": 1, "sink": 1}}))
    >>> traversal_times(lay, 2).round(3).tolist()
    [[nan, 10.0, 10.2]]
    """
    c = completion_frequencies(scenario, max_robots, speed=speed)
    t = np.full(c.shape, np.nan)
    n = np.arange(1, c.shape[1])
    t[:, 1:] = 3600.0 * n / c[:, 1:]
    return t


def mixed_circuit_mva(scenario: Any, circuit: int | str, counts: Mapping[float, int]
                      ) -> MVAResult:
    """Multi-class MVA of a circuit served by robots of several speeds.

    ``counts`` maps speed (m/s) -> number of robots of that speed on the circuit. The
    result's classes are ``v=<speed>`` in increasing speed; a robot of class ``c``
    traverses in ``cycle_time[c]`` seconds on average.

    Examples
    --------
    >>> lay = CircuitLayout((CircuitGeometry("a", (0, 0), (3, 0)),),
    ...                     QueueingParams(service={"a": {"source": 5, "sink": 5}}))
    >>> res = mixed_circuit_mva(lay, "a", {0.25: 1})
    >>> float(res.cycle_time[0])     # 2 x 8 s of legs + 2 x 5 s of service
    26.0
    """
    speeds = sorted(float(v) for v, n in counts.items() if n > 0)
    if not speeds:
        raise ModelError("counts must place at least one robot on the circuit")
    pop = [int(counts[v]) for v in speeds]
    net = circuit_network(scenario, circuit, speeds, max_robots=max(1, sum(pop)))
    return mva(net, pop, method="auto")


# ---------------------------------------------------------------------------------------
# First-principles calibration (procedure and numbers in docs/mva.md)
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotPhysics:
    """Physical figures of a robot that set how long it holds a target.

    ``speed``, ``length``, ``width`` are the paper's (Pioneer 2DX, 250 mm/s, about
    0.45 m x 0.38 m). ``accel``, ``turn_rate_deg`` and ``safety_gap`` are not in the
    paper; the defaults are stated assumptions (see ``docs/mva.md``), not fitted values.
    """

    speed: float = 0.25           # m/s, paper section 5.3
    length: float = 0.45          # m, paper: Pioneer 2DX footprint
    width: float = 0.38           # m
    accel: float = 0.5            # m/s^2, assumed braking and starting acceleration
    turn_rate_deg: float = 45.0   # deg/s, assumed turning rate on the spot
    safety_gap: float = 0.5       # m, assumed stand-off of laser obstacle avoidance

    def __post_init__(self) -> None:
        for name in ("speed", "length", "width", "accel", "turn_rate_deg", "safety_gap"):
            _number(getattr(self, name), file=None, key=f"physics.{name}",
                    strict=name != "safety_gap")


def target_service_time(physics: RobotPhysics | None = None, *, extra: float = 0.0,
                        speed: float | None = None) -> float:
    """Mean seconds a robot holds a target (pick-up or delivery), from first principles.

    The robot arrives at the edge of the target's reach disc (where the leg time ends),
    the pick-up or delivery registers, and the target is free for the next robot once
    the first has

    1. braked to a stop and later started again: ``v / (2a)`` lost each, ``v / a``;
    2. turned round on the spot to face the other target: ``pi / omega``;
    3. driven its own length plus the avoidance stand-off away, which is when the
       next robot's obstacle avoidance lets it in: ``(length + safety_gap) / v``;

    plus ``extra`` seconds of manoeuvring the first three terms do not cover (the one
    fitted term of :func:`first_principles_params`). The reach does not enter: the disc
    is counted in the legs' effective distances. ``speed`` overrides ``physics.speed``.

    Examples
    --------
    >>> round(target_service_time(), 3)      # 0.5 + 4.0 + 3.8 s
    8.3
    """
    ph = physics or RobotPhysics()
    v = ph.speed if speed is None else float(speed)
    if v <= 0:
        raise ModelError(f"speed must be positive, got {v!r}")
    if extra < 0:
        raise ModelError(f"extra must be non-negative, got {extra!r}")
    stop_start = v / ph.accel
    turn = math.pi / math.radians(ph.turn_rate_deg)
    clear = (ph.length + ph.safety_gap) / v
    return stop_start + turn + clear + extra


def circuit_geometries(circuits: Sequence[Any]) -> tuple[CircuitGeometry, ...]:
    """The geometry of a scenario's circuits (anything with ``name``, ``source``,
    ``sink`` and ``value``, such as :attr:`Scenario.circuits`).

    Examples
    --------
    >>> from tavc_sched.simulation.experiments.running import SCENARIO_DIR
    >>> from tavc_sched.simulation.scenario import load_scenario
    >>> sc = load_scenario(SCENARIO_DIR / "paper_base.toml")   # the paper's layout
    >>> [(c.name, c.value) for c in circuit_geometries(sc.circuits)]
    [('high', 2200.0), ('low', 2000.0)]
    """
    return tuple(CircuitGeometry(c.name, c.source, c.sink, c.value) for c in circuits)


def first_principles_params(circuits: Sequence[CircuitGeometry], *,
                            physics: RobotPhysics | None = None, reach: float = 1.0,
                            target_traversal_s: float | None = None,
                            robots_per_circuit: int = 3,
                            distribution: str = "exponential", cv: float = 1.0,
                            congestion: float = 0.0) -> QueueingParams:
    """Queueing parameters of a circuit scenario derived from robot physics and geometry.

    1. Leg base times: effective distance ``|p - q| - reach`` at ``physics.speed``.
    2. Target service: :func:`target_service_time` (brake/start, half turn, clearing).
    3. If ``target_traversal_s`` is given, one extra manoeuvring time (the same at every
       target) is fitted so that the mean traversal time with ``robots_per_circuit``
       robots per circuit, by exact MVA, equals it (the paper: about 3000 traversals by
       six robots in 10 h, i.e. 72 s with three per circuit). Without it, or if the
       first-principles times alone exceed the target, ``extra = 0``.

    Everything else (Eqs. 10 and 11, ``t[k, 4] / t[k, 3]``) is then a prediction; check
    it with :func:`check_eq10_eq11`. The inputs and results are in ``calibration`` and
    ``provenance`` of the returned parameters.

    Examples
    --------
    The paper's layout, fitted to its ~3000 traversals by six robots in 10 h (72 s):

    >>> from tavc_sched.simulation.experiments.running import SCENARIO_DIR
    >>> from tavc_sched.simulation.scenario import load_scenario
    >>> sc = load_scenario(SCENARIO_DIR / "paper_base.toml")
    >>> p = first_principles_params(circuit_geometries(sc.circuits), target_traversal_s=72.0)
    >>> round(p.calibration["extra_s"], 2), round(p.calibration["t3_s"], 1)
    (5.78, 72.0)
    """
    ph = physics or RobotPhysics()
    circuits = tuple(circuits)
    base = target_service_time(ph)

    def params(extra: float) -> QueueingParams:
        s = base + extra
        return QueueingParams(
            distribution=distribution, cv=cv, reach=reach, congestion=congestion,
            reference_speed=ph.speed,
            service={c.name: {"source": s, "sink": s} for c in circuits})

    n = int(robots_per_circuit)

    def mean_t(extra: float) -> float:
        lay = CircuitLayout(circuits, params(extra), (ph.speed,))
        return float(np.mean(traversal_times(lay, n)[:, n]))

    t_phys = mean_t(0.0)
    extra = 0.0
    if target_traversal_s is not None and t_phys < target_traversal_s:
        # t(extra) is increasing and at least linear in extra; bisect on [0, target].
        from scipy.optimize import brentq

        extra = float(brentq(lambda e: mean_t(e) - target_traversal_s, 0.0,
                             float(target_traversal_s), xtol=1e-9))
    final = params(extra)
    lay = CircuitLayout(circuits, final, (ph.speed,))
    t = traversal_times(lay, max(n + 1, 4))
    t3, t4 = float(np.mean(t[:, 3])), float(np.mean(t[:, 4]))
    calibration = {
        "speed": ph.speed, "length": ph.length, "width": ph.width, "accel": ph.accel,
        "turn_rate_deg": ph.turn_rate_deg, "safety_gap": ph.safety_gap, "reach": reach,
        "service_physics_s": base, "extra_s": extra, "service_s": base + extra,
        "fit_robots": float(n), "t_fit_physics_s": t_phys,
        "target_traversal_s": float("nan") if target_traversal_s is None
        else float(target_traversal_s),
        "t3_s": t3, "t4_s": t4, "t4_over_t3": t4 / t3,
    }
    fitted = (f"extra manoeuvring {extra:.2f} s per target fitted so that t[k,{n}] = "
              f"{target_traversal_s:g} s"
              if extra > 0 else "nothing fitted")
    provenance = (
        "first_principles_params (tavc_sched.simulation.theory.queueing_model, docs/mva.md): "
        f"legs = (|p-q| - {reach:g} m) / {ph.speed:g} m/s; target service = v/a "
        f"({ph.speed / ph.accel:.2f} s, a = {ph.accel:g} m/s^2 assumed) + half turn "
        f"({math.pi / math.radians(ph.turn_rate_deg):.2f} s at {ph.turn_rate_deg:g} deg/s "
        f"assumed) + clearing (length {ph.length:g} m + stand-off {ph.safety_gap:g} m "
        f"assumed) / v = {base:.2f} s; {fitted}; exact MVA gives t3 = {t3:.1f} s, "
        f"t4 = {t4:.1f} s, t4/t3 = {t4 / t3:.3f} ({distribution} times)."
    )
    return QueueingParams(distribution=final.distribution, cv=final.cv, reach=reach,
                          congestion=congestion, reference_speed=ph.speed,
                          service=final.service, provenance=provenance,
                          calibration=calibration)


def check_eq10_eq11(t: np.ndarray, values: Sequence[float], *, n: int = 3,
                    preferred: int | None = None) -> dict[str, Any]:
    """Check the paper's Eqs. 10 and 11 with average rewards ``r[k, j] = w_k / t[k, j]``.

    Eq. 10: ``r[x, n + 1] < r[y, n]`` for all circuits ``x, y`` (being the (n+1)-th robot
    anywhere is worse than being the n-th anywhere, so ``n : n`` is an equilibrium).
    Eq. 11: ``r[x, n] < r[p, n]`` for every ``x != p``, ``p`` the preferred circuit
    (default: the highest value), so a vacancy on ``p`` gets filled.

    Uses ``w / E[t]`` for the average reward (the MVA gives mean times); the learners
    average ``w / t``, which is larger by Jensen's inequality -- see ``docs/mva.md``.

    Examples
    --------
    >>> t = np.array([[np.nan, 40, 50, 60, 70], [np.nan, 40, 50, 60, 70]])
    >>> out = check_eq10_eq11(t, [2200, 2000])
    >>> out["eq10"], out["eq11"], round(float(out["t4_over_t3"][0]), 3)
    (True, True, 1.167)
    """
    t = np.asarray(t, dtype=float)
    w = np.asarray(values, dtype=float)
    if t.ndim != 2 or t.shape[0] != w.size or t.shape[1] < n + 2:
        raise ModelError(f"t must have shape (K, >= {n + 2}) with K = len(values)")
    p = int(np.argmax(w)) if preferred is None else int(preferred)
    # The inequalities are those of tavc_sched.games.rewards, the owner of Eqs. 10/11
    # (imported here, as in sweeps.outcomes, to keep tavc_sched.games off the import
    # path of the simulation); each margin is the smallest right side over the largest
    # left side.
    from tavc_sched.games.rewards import eq10_checks, eq11_checks

    r = w[:, None] / t
    eq10 = eq10_checks(r, n)
    eq10_margin = float(np.min([c.rhs for c in eq10]) / np.max([c.lhs for c in eq10]))
    eq11 = eq11_checks(r, p, n)
    eq11_margin = float(eq11[0].rhs / np.max([c.lhs for c in eq11])) if eq11 else math.inf
    return {
        "reward": r,
        "eq10": bool(eq10_margin > 1.0),
        "eq10_margin": eq10_margin,          # > 1 holds: min_y r[y,n] / max_x r[x,n+1]
        "eq11": bool(eq11_margin > 1.0),
        "eq11_margin": eq11_margin,          # > 1 holds: r[p,n] / max_{x != p} r[x,n]
        "t4_over_t3": t[:, n + 1] / t[:, n],
        "value_ratio": float(w.max() / w.min()),
        "preferred": p,
    }


def mixed_traversal_table(scenario: Any, max_per_speed: Mapping[float, int] | None = None
                          ) -> pd.DataFrame:
    """Multi-class MVA of every circuit for every mix of robot speeds.

    ``max_per_speed`` maps speed -> largest count (default: the scenario's robots by
    speed). One row per circuit, mix and speed present in the mix: ``circuit``,
    ``n_<speed>`` columns (the mix), ``speed``, ``robots`` (of that speed),
    ``traversal_s`` (mean traversal of one such robot) and ``completions_per_hour``
    (by all robots of that speed).

    Examples
    --------
    >>> lay = CircuitLayout((CircuitGeometry("a", (0, 0), (3, 0)),),
    ...                     QueueingParams(service={"a": {"source": 5, "sink": 5}}))
    >>> mixed_traversal_table(lay, {0.25: 1, 0.5: 1})[["n_0.25", "n_0.5", "speed",
    ...                                                "traversal_s"]]
       n_0.25  n_0.5  speed  traversal_s
    0       1      0   0.25    26.000000
    1       0      1   0.50    13.000000
    2       1      1   0.25    27.923077
    3       1      1   0.50    13.961538
    """
    lay = as_layout(scenario)
    if max_per_speed is None:
        max_per_speed = {v: lay.speeds.count(v) for v in sorted(set(lay.speeds))}
    speeds = sorted(float(v) for v in max_per_speed)
    if not speeds:
        raise ModelError("no robots: pass max_per_speed={speed: count}", key="robots")
    counts = [range(int(max_per_speed[v]) + 1) for v in speeds]
    mixes = sorted((m for m in itertools.product(*counts) if sum(m) > 0),
                   key=lambda m: (sum(m), m[::-1]))
    rows = []
    for k, circuit in enumerate(lay.circuits):
        for mix in mixes:
            res = mixed_circuit_mva(lay, k, dict(zip(speeds, mix, strict=True)))
            present = [v for v, n in zip(speeds, mix, strict=True) if n > 0]
            for c, v in enumerate(present):
                row: dict[str, Any] = {"circuit": circuit.name}
                row.update({f"n_{s:g}": n for s, n in zip(speeds, mix, strict=True)})
                row.update({"speed": v, "robots": mix[speeds.index(v)],
                            "traversal_s": float(res.cycle_time[c]),
                            "completions_per_hour": 3600.0 * float(res.throughput[c])})
                rows.append(row)
    return pd.DataFrame(rows)

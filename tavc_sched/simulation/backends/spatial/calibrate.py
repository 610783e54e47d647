"""Calibration both ways between the spatial simulation and the queueing model.

1. **Layout to the paper** (:func:`tune_dwell`, :func:`tune_layout`). The paper reports
   about 3000 traversals by six robots in 10 h, i.e. ``t[k, 3] = 6 * 36000 / 3000 = 72 s``
   in the 3:3 state, and chose w = 2200 / 2000 so that Eqs. 10 and 11 hold, which needs
   ``t[k, 4] / t[k, 3] > 1.1``. It gives neither its layout nor its handling times. Two
   spatial parameters carry what it leaves out: ``[spatial] dwell`` (the robot stands
   still within reach while it picks up or delivers), which adds the same time to every
   traversal, and ``avoid_margin`` (personal space), which changes how much robots hinder
   each other. :func:`tune_dwell` finds the dwell by Brent's method so that ``t[k, 3]``
   is on target; :func:`tune_layout` wraps it in an outer Brent search on the margin for
   a target ratio ``t[k, 4] / t[k, 3]``. Both use common random numbers (the same seeds
   for every candidate), so the measured function is nearly smooth. Eq. 10 is thus a
   calibration target of the spatial layout, as it was of the paper's reward values;
   the ratio to aim at (default 1.14) is the first-principles queueing model's
   prediction for the paper's geometry (``docs/mva.md``), not a free choice.

2. **Simulation to the queueing model** (:func:`measure_circuits`, :func:`fit_queueing`).
   For ``n = 1..N`` robots dedicated to one circuit alone in the arena, measure
   completions per hour ``c[k, n]`` and the traversal-time distribution in the spatial
   simulation; then fit the queueing model's per-circuit target service time, leg
   congestion and (for lognormal and gamma times) coefficient of variation by least
   squares (:func:`scipy.optimize.least_squares`) of the relative error between the
   measured ``c[k, n]`` and the model's. The model's ``c[k, n]`` come from exact MVA for
   exponential times; for any other distribution MVA is only an approximation, so the
   fit runs the queueing discrete-event backend itself (:func:`measure_circuits` with
   ``backend="queueing"``, common random numbers), i.e. it fits the model that the
   experiments then run. Either way the fitted model is validated by the queueing
   backend on fresh seeds, mean and spread of the traversal times per ``n``.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import brentq, least_squares

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike, as_seed_sequence
from tavc_sched.simulation.backends import get_backend
from tavc_sched.simulation.backends.queueing.engine import simulate
from tavc_sched.simulation.backends.spatial.backend import SpatialTrial
from tavc_sched.simulation.backends.spatial.params import SpatialParams
from tavc_sched.simulation.scenario import Scenario
from tavc_sched.simulation.theory.queueing_model import (
    CircuitLayout,
    QueueingParams,
    circuit_geometries,
    completion_frequencies,
)

__all__ = [
    "CircuitMeasurement",
    "QueueingFit",
    "dedicated_scenario",
    "measure_dedicated",
    "measure_circuits",
    "fit_queueing",
    "with_queueing",
    "tune_dwell",
    "tune_layout",
]


def _version() -> str:
    try:
        return importlib.metadata.version("tavc-sched")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover
        return "unknown"


def dedicated_scenario(scenario: Scenario, counts: Sequence[int], *,
                       spatial: dict[str, Any] | None = None) -> Scenario:
    """A copy of ``scenario`` with ``counts[k]`` robots standing at circuit k's sink.

    Robots take the speed of the scenario's first robot (0.25 m/s if it has none); no
    events; the learner is the hand-coded ``fixed`` allocation ``counts``, so both
    backends keep every robot on its circuit. ``spatial`` entries override ``[spatial]``.

    Examples
    --------
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [2, 6], "sink": [2, 2]},
    ...                  {"name": "b", "value": 1.0, "source": [9, 6], "sink": [9, 2]}],
    ...     "robots": {"count": 1, "speed": 0.3}})
    >>> [(r.start, r.speed) for r in dedicated_scenario(sc, [0, 2]).robots]
    [('b', 0.3), ('b', 0.3)]
    """
    if len(counts) != len(scenario.circuits):
        raise ModelError(f"expected {len(scenario.circuits)} counts, got {len(counts)}")
    speed = scenario.robots[0].speed if scenario.robots else 0.25
    data = scenario.to_mapping()
    data["robots"] = [{"name": f"d{k}_{i}", "speed": speed, "start": c.name}
                      for k, c in enumerate(scenario.circuits) for i in range(counts[k])]
    data["events"] = []
    data["spatial"] = {**data.get("spatial", {}), **(spatial or {})}
    data["learner"] = {"kind": "fixed", "counts": [int(n) for n in counts]}
    return Scenario.from_mapping(data, file=scenario.file)


def _stay(trial: SpatialTrial, robot: int, state: int) -> int:
    # Dedicated robots: each keeps the circuit whose sink it started at.
    return trial.start_circuit(robot)


def measure_dedicated(scenario: Scenario, counts: Sequence[int], *, hours: float,
                      seeds: Sequence[RngLike], warmup_s: float = 300.0,
                      spatial: dict[str, Any] | None = None,
                      workers: int = 2, backend: str = "spatial") -> pd.DataFrame:
    """Traversals of robots dedicated to circuits (``counts[k]`` on circuit k).

    Runs one trial per seed (spatial trials in threads; the numba kernel releases the
    GIL) and returns the traversals that started after ``warmup_s`` (the start
    positions are packed around the sinks, which is not the steady state), with a
    ``trial`` column. ``backend="queueing"`` measures the queueing model instead, with
    the scenario's ``[queueing]`` parameters.

    Examples
    --------
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [3, 6.5], "sink": [3, 1.5]}],
    ...     "robots": {"count": 1, "speed": 0.25}})
    >>> df = measure_dedicated(sc, [1], hours=0.1, seeds=[1], warmup_s=60)
    >>> bool(df["duration_s"].between(25, 35).all())
    True
    """
    get_backend(backend)  # an unknown name is a ModelError naming the backends
    sc = dedicated_scenario(scenario, counts, spatial=spatial)

    def one(i: int) -> pd.DataFrame:
        if backend == "queueing":
            df = simulate(sc, seeds[i], hours=hours).traversals
        else:
            trial = SpatialTrial(sc, seeds[i], hours=hours, decide=_stay)
            trial.run_until(trial.horizon_step)
            df = trial.finish().traversals
        df = df[df["start_s"] >= warmup_s].copy()
        df["trial"] = i
        return df

    if backend == "queueing":  # pure Python: threads would only contend for the GIL
        frames = [one(i) for i in range(len(seeds))]
    else:
        with ThreadPoolExecutor(max_workers=max(1, min(workers, len(seeds)))) as pool:
            frames = list(pool.map(one, range(len(seeds))))
    return pd.concat(frames, ignore_index=True)


@dataclass(frozen=True)
class CircuitMeasurement:
    """Completion frequencies and traversal times measured in the spatial simulation.

    ``c[k, n]`` completions per hour of circuit k with n dedicated robots (``c[:, 0] =
    0``), ``t[k, n]`` mean traversal seconds, ``sd[k, n]`` their standard deviation,
    ``count[k, n]`` the number of traversals measured; ``traversals`` the raw table
    (columns circuit, n, trial, duration_s).
    """

    c: np.ndarray
    t: np.ndarray
    sd: np.ndarray
    count: np.ndarray
    traversals: pd.DataFrame
    hours: float
    seed: int | None
    warmup_s: float
    backend: str = "spatial"

    def table(self, names: Sequence[str]) -> pd.DataFrame:
        """Tidy table: circuit, n, c_per_hour, t_mean_s, t_sd_s, count."""
        rows = [(names[k], n, self.c[k, n], self.t[k, n], self.sd[k, n], int(self.count[k, n]))
                for k in range(self.c.shape[0]) for n in range(1, self.c.shape[1])]
        return pd.DataFrame(rows, columns=["circuit", "n", "c_per_hour", "t_mean_s", "t_sd_s",
                                           "count"])


def measure_circuits(scenario: Scenario, max_robots: int, *, hours: float = 2.0,
                     trials: int = 2, rng: int | np.random.SeedSequence | None = None,
                     warmup_s: float = 300.0, workers: int = 2, backend: str = "spatial",
                     progress: Callable[[str], None] | None = None) -> CircuitMeasurement:
    """Measure ``c[k, n]`` and ``t[k, n]`` for ``n = 1..max_robots`` on every circuit.

    Each circuit is measured alone (its robots are the only ones in the arena), which
    is the definition of ``c[k, n]`` for spatially classifiable circuits. Completions
    per hour are ``n * 3600 / t[k, n]``: each robot completes one traversal per mean
    traversal time (this uses every measured traversal, unlike counting deliveries in
    a window, which has edge effects). ``backend="queueing"`` measures the scenario's
    queueing model the same way (same seeds, same warm-up), so the two compare like
    with like.

    Examples
    --------
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [3, 6.5], "sink": [3, 1.5]}],
    ...     "robots": {"count": 1, "speed": 0.25}})
    >>> m = measure_circuits(sc, 2, hours=0.1, trials=1, rng=1, warmup_s=60)
    >>> m.c.shape, bool(m.t[0, 2] > m.t[0, 1])
    ((1, 3), True)
    """
    if max_robots < 1:
        raise ModelError(f"max_robots must be at least 1, got {max_robots}")
    get_backend(backend)
    ss = as_seed_sequence(rng)
    n_circ = len(scenario.circuits)
    shape = (n_circ, max_robots + 1)
    c, t, sd, count = np.zeros(shape), np.full(shape, np.nan), np.full(shape, np.nan), \
        np.zeros(shape, int)
    frames = []
    children = ss.spawn(n_circ * max_robots)
    for k in range(n_circ):
        for n in range(1, max_robots + 1):
            counts = [0] * n_circ
            counts[k] = n
            seeds = children[k * max_robots + n - 1].spawn(trials)
            df = measure_dedicated(scenario, counts, hours=hours, seeds=seeds,
                                   warmup_s=warmup_s, workers=workers, backend=backend)
            if len(df) == 0:
                raise ModelError(f"no traversal of circuit {scenario.circuits[k].name!r} with "
                                 f"{n} robots in {hours} h; run longer", key="hours")
            d = df["duration_s"].to_numpy()
            t[k, n], sd[k, n], count[k, n] = d.mean(), d.std(ddof=1) if len(d) > 1 else 0.0, len(d)
            c[k, n] = n * 3600.0 / t[k, n]
            frames.append(pd.DataFrame({"circuit": k, "n": n, "trial": df["trial"],
                                        "duration_s": d}))
            if progress:
                progress(f"{scenario.circuits[k].name} n={n}: t = {t[k, n]:.1f} s "
                         f"(sd {sd[k, n]:.1f}, {len(d)} traversals), c = {c[k, n]:.1f}/h")
    return CircuitMeasurement(c, t, sd, count, pd.concat(frames, ignore_index=True), hours,
                              None if isinstance(rng, np.random.SeedSequence) else rng,
                              warmup_s, backend)


@dataclass(frozen=True)
class QueueingFit:
    """Result of :func:`fit_queueing`.

    ``params`` the fitted model; ``predicted`` its ``c[k, n]`` as the fit saw them
    (exact MVA, or the queueing backend with the fit's seeds); ``measured`` the
    spatial ``c[k, n]``; ``relative_error`` ``(predicted - measured) / measured``;
    ``validation`` the fitted model measured by the queueing backend on fresh seeds
    (mean and spread of the traversal times, ``None`` if not asked for).
    """

    params: QueueingParams
    predicted: np.ndarray
    measured: np.ndarray
    relative_error: np.ndarray
    rms_relative_error: float
    extra: dict[str, Any] = field(default_factory=dict)
    validation: CircuitMeasurement | None = None

    def table(self, names: Sequence[str]) -> pd.DataFrame:
        """Tidy table: circuit, n, measured_c, predicted_c, rel_error and, with a
        validation, model_c, model_t_s, model_sd_s and model_rel_error."""
        rows = []
        for k in range(self.measured.shape[0]):
            for n in range(1, self.measured.shape[1]):
                row = {"circuit": names[k], "n": n, "measured_c": self.measured[k, n],
                       "predicted_c": self.predicted[k, n],
                       "rel_error": self.relative_error[k, n]}
                if self.validation is not None:
                    v = self.validation
                    row.update(model_c=v.c[k, n], model_t_s=v.t[k, n], model_sd_s=v.sd[k, n],
                               model_rel_error=(v.c[k, n] - self.measured[k, n])
                               / self.measured[k, n])
                rows.append(row)
        return pd.DataFrame(rows)


def _robot_speed(scenario: Scenario, params: QueueingParams) -> float:
    """The speed calibration assumes: the first robot's, else ``params.reference_speed``."""
    return scenario.robots[0].speed if scenario.robots else params.reference_speed


def _layout(scenario: Scenario, params: QueueingParams) -> CircuitLayout:
    return CircuitLayout(circuit_geometries(scenario.circuits), params,
                         (_robot_speed(scenario, params),))


def with_queueing(scenario: Scenario, params: QueueingParams) -> Scenario:
    """A copy of ``scenario`` whose ``[queueing]`` table is ``params``."""
    data = scenario.to_mapping()
    data["queueing"] = params.to_mapping()
    return Scenario.from_mapping(data, file=scenario.file)


def _calibration_record(names: Sequence[str], measurement: CircuitMeasurement,
                        rel: np.ndarray, rms: float, validation: CircuitMeasurement | None,
                        val_seed: int) -> dict[str, Any]:
    """``[queueing.calibration]`` of a fit: its errors, the validation run's times and
    the measurement itself, so that the record can be refitted from the file alone."""
    n_circ, width = measurement.c.shape
    cells = [(k, n) for k in range(n_circ) for n in range(1, width)]
    calibration: dict[str, Any] = {"hours_per_n": measurement.hours,
                                   "warmup_s": measurement.warmup_s,
                                   "rms_relative_error": rms}
    if measurement.seed is not None:
        calibration["seed"] = int(measurement.seed)
    for k, n in cells:
        calibration[f"rel_error_{names[k]}_n{n}"] = float(rel[k, n])
    if validation is not None:
        calibration["validation_seed"] = val_seed
        for k, n in cells:
            calibration[f"model_t_{names[k]}_n{n}"] = float(validation.t[k, n])
            calibration[f"model_sd_{names[k]}_n{n}"] = float(validation.sd[k, n])
    for k, n in cells:
        calibration[f"measured_t_{names[k]}_n{n}"] = float(measurement.t[k, n])
        calibration[f"measured_c_{names[k]}_n{n}"] = float(measurement.c[k, n])
        calibration[f"measured_sd_{names[k]}_n{n}"] = float(measurement.sd[k, n])
    return calibration


def fit_queueing(scenario: Scenario, measurement: CircuitMeasurement, *,
                 distribution: str = "exponential", reach: float | None = None,
                 hours: float = 10.0, trials: int = 2, rng: int | None = 0,
                 validate: bool = True,
                 progress: Callable[[str], None] | None = None) -> QueueingFit:
    """Fit the queueing model to completion frequencies ``c[k, n]`` measured in the
    spatial simulation.

    Unknowns: ``s_k`` (mean seconds per target visit of circuit k at the reference
    speed; source and sink get the same value, since completion frequencies cannot
    tell them apart), ``congestion`` (``beta >= 0``) and, for ``lognormal`` and
    ``gamma`` times, ``cv``. Residuals: ``(c_model - c) / c`` for every circuit and
    ``n``, minimised by :func:`scipy.optimize.least_squares` with bounds.

    ``c_model`` is exact MVA for ``exponential`` times. MVA uses means only and
    assumes exponential service, so for the other distributions it would fit a model
    that the queueing backend does not run: there the MVA solution is only the start,
    and the fit itself measures the queueing backend (``trials`` x ``hours`` per
    ``n``, the same seeds for every candidate). The spread of the traversal times is
    not a residual: a single ``cv`` for every stage cannot give the spatial
    simulation's almost deterministic lone robot together with its interference-driven
    spread at ``n >= 3`` (``docs/spatial.md``), so it is reported by the validation
    (``validate``: the fitted model on the queueing backend with fresh seeds).

    Examples
    --------
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [3, 6.5], "sink": [3, 1.5]}],
    ...     "robots": {"count": 1, "speed": 0.25}})
    >>> m = measure_circuits(sc, 2, hours=0.1, trials=1, rng=1, warmup_s=60)
    >>> fit = fit_queueing(sc, m, hours=0.5, trials=1)
    >>> fit.predicted.shape, fit.params.congestion >= 0.0, fit.params.distribution
    ((1, 3), True, 'exponential')
    >>> bool(abs(fit.validation.t[0, 1] - m.t[0, 1]) < 3.0)   # seconds, one robot
    True
    """
    names = [c.name for c in scenario.circuits]
    base = scenario.queueing_params
    reach = base.reach if reach is None else reach
    n_circ, width = measurement.c.shape
    speed = _robot_speed(scenario, base)
    free_cv = distribution in ("lognormal", "gamma")
    fit_seed, val_seed = (int(x) for x in as_seed_sequence(rng).generate_state(2))

    def params_of(theta: np.ndarray, **extra: Any) -> QueueingParams:
        # theta = (s_1, ..., s_K, beta[, cv]); cv is free only for lognormal and gamma.
        cv = float(theta[n_circ + 1]) if free_cv else float(distribution == "exponential")
        return QueueingParams(
            distribution=distribution, cv=cv, reach=reach, congestion=float(theta[n_circ]),
            reference_speed=speed,
            service={names[k]: {"source": float(theta[k]), "sink": float(theta[k])}
                     for k in range(n_circ)}, **extra)

    def des(theta: np.ndarray, seed: int) -> CircuitMeasurement:
        return measure_circuits(with_queueing(scenario, params_of(theta)), width - 1,
                                hours=hours, trials=trials, rng=seed,
                                warmup_s=measurement.warmup_s, backend="queueing")

    meas = measurement.c

    def relative(pred: np.ndarray) -> np.ndarray:
        return ((pred - meas)[:, 1:] / meas[:, 1:]).ravel()

    # Start: services that make the single-robot prediction exact, no congestion; a
    # first fit by MVA (exponential times, where it is exact; MVA ignores cv).
    leg_distance = QueueingParams(reach=reach).leg_distance
    legs = np.array([2 * leg_distance(c.source, c.sink) / speed for c in scenario.circuits])
    s0 = np.maximum(0.0, (measurement.t[:, 1] - legs) / 2.0)
    x0 = np.concatenate([s0, [0.05], [1.0] if free_cv else []])
    sol = least_squares(
        lambda th: relative(completion_frequencies(_layout(scenario, params_of(th)),
                                                   width - 1, speed=speed)),
        x0, bounds=(0.0, np.inf), x_scale="jac")
    method = "exact MVA"
    if distribution != "exponential":
        evaluations = []

        def residuals(th: np.ndarray) -> np.ndarray:
            r = relative(des(th, fit_seed).c)
            evaluations.append(float(np.sqrt(np.mean(r**2))))
            if progress:
                progress(f"fit evaluation {len(evaluations)}: rms relative error "
                         f"{evaluations[-1]:.4f}")
            return r

        upper = [np.inf] * (n_circ + 1) + ([3.0] if free_cv else [])
        # Finite differences of 5 %: well above the seed noise of a trials x hours run.
        sol = least_squares(residuals, sol.x, bounds=(0.0, upper), diff_step=0.05,
                            max_nfev=60)
        method = (f"the queueing backend ({trials} x {hours:g} h per n, seed {fit_seed}, "
                  f"{len(evaluations)} evaluations)")
    # An estimate on its bound comes back as 1e-20 or so; write the bound itself.
    theta = np.where(sol.x < 1e-9, 0.0, sol.x)
    # sol.fun holds the relative errors at the solution: no need to run the model again.
    rel = np.zeros_like(meas)
    rel[:, 1:] = sol.fun.reshape(n_circ, width - 1)
    pred = meas * (1.0 + rel)
    rms = float(np.sqrt(np.mean(rel[:, 1:] ** 2)))
    validation = des(theta, val_seed) if validate else None
    calibration = _calibration_record(names, measurement, rel, rms, validation, val_seed)
    check = ""
    if validation is not None:
        check = (f"; checked on the queueing backend ({trials} x {hours:g} h per n, fresh "
                 f"seed {val_seed}): rms relative error "
                 f"{float(np.sqrt(np.mean(relative(validation.c)**2))):.3f}")
    provenance = (
        f"tavc calibrate (tavc-sched {_version()}): least-squares fit of per-circuit target "
        f"service{', leg congestion and cv' if free_cv else ' and leg congestion'} to "
        f"completion frequencies "
        f"c[k, n], n = 1..{width - 1}, measured in the spatial simulation "
        f"({measurement.hours:g} h per n, warm-up {measurement.warmup_s:g} s, seed "
        f"{measurement.seed}), the model's c[k, n] by {method}; {distribution} times; rms "
        f"relative error {rms:.3f}{check}.")
    params = params_of(theta, provenance=provenance, calibration=calibration)
    return QueueingFit(params, pred, meas, rel, rms,
                       {"success": bool(sol.success), "cost": float(sol.cost),
                        "method": method}, validation)


def tune_dwell(scenario: Scenario, *, target_s: float, n: int = 3,
               hours: float = 2.0, trials: int = 2, rng: int | None = 0,
               bounds: tuple[float, float] = (0.0, 30.0), xtol: float = 0.01,
               workers: int = 2, spatial: dict[str, Any] | None = None,
               progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Find ``[spatial] dwell`` so that ``n`` robots per circuit average ``target_s``.

    All circuits are populated at once (``n`` robots dedicated to each), as in the
    paper's 3:3 state. Brent's method on ``dwell`` over ``bounds`` with the same seeds
    for every evaluation; candidates are rounded to whole time steps (the kernel's
    resolution), so the result is a multiple of ``dt``. Returns the dwell, the measured mean at it, and every
    evaluation (for the provenance record).

    Examples
    --------
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [3, 6.5], "sink": [3, 1.5]}],
    ...     "robots": {"count": 1, "speed": 0.25}})
    >>> out = tune_dwell(sc, target_s=40.0, n=1, hours=0.2, trials=1, bounds=(0, 10))
    >>> bool(abs(out["t_s"] - 40.0) < 1.0)
    True
    """
    ss = as_seed_sequence(rng)
    seeds = ss.spawn(trials)
    counts = [n] * len(scenario.circuits)
    evaluations: list[tuple[float, float]] = []
    cache: dict[float, float] = {}
    dt = SpatialParams.from_mapping(scenario.spatial, file=scenario.file).dt

    def mean_time(dwell: float) -> float:
        # The kernel counts dwell in whole steps, so candidates are rounded to steps.
        dwell = round(dwell / dt) * dt
        if dwell in cache:
            return cache[dwell] - target_s
        df = measure_dedicated(scenario, counts, hours=hours, seeds=seeds,
                               spatial={**(spatial or {}), "dwell": float(dwell)},
                               workers=workers)
        if len(df) == 0:
            raise ModelError(f"no traversal after the warm-up with dwell = {dwell:g} s; "
                             "use more hours", key="hours")
        value = float(df["duration_s"].mean())
        cache[dwell] = value
        evaluations.append((float(dwell), value))
        if progress:
            progress(f"dwell {dwell:.3f} s -> mean t = {value:.2f} s")
        return value - target_s

    lo, hi = bounds
    f_lo = mean_time(lo)
    if f_lo > 0:
        raise ModelError(f"even with dwell = {lo} s the mean traversal time is "
                         f"{f_lo + target_s:.1f} s > {target_s:.1f} s; shorten the circuits")
    dwell = round(brentq(mean_time, lo, hi, xtol=xtol) / dt) * dt
    t_s = mean_time(dwell) + target_s
    return {"dwell": float(dwell), "t_s": t_s, "evaluations": evaluations,
            "target_s": target_s, "n": n, "hours": hours, "trials": trials,
            "seed": rng}


def tune_layout(scenario: Scenario, *, target_s: float,
                target_ratio: float = 1.14, n: int = 3, hours: float = 2.0, trials: int = 4,
                rng: int | None = 0, margin_bounds: tuple[float, float] = (0.05, 0.35),
                workers: int = 2,
                progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Choose ``dwell`` and ``avoid_margin`` so that ``t[k, n] = target_s`` and
    ``t[k, n + 1] / t[k, n] = target_ratio``.

    ``avoid_margin`` (the lateral clearance robots keep from obstacles, their personal
    space) changes how much robots hinder each other but hardly a lone robot's time;
    ``dwell`` adds the same time to every traversal. So the two equations separate: an
    outer Brent search on the margin for the ratio, and for every candidate margin an
    inner search (:func:`tune_dwell`) for the dwell that keeps ``t[k, n]`` on target.
    Both use the same seeds throughout (common random numbers).

    Returns the chosen values, the measured ``t[k, n]``, ``t[k, n + 1]`` and every
    evaluation.
    """
    ss = as_seed_sequence(rng)
    seeds = ss.spawn(trials)
    inner_rng = int(ss.generate_state(1)[0])
    outer: list[dict[str, float]] = []
    counts = [n + 1] * len(scenario.circuits)

    done: dict[float, float] = {}

    def ratio_gap(margin: float) -> float:
        margin = round(float(margin), 3)
        if margin in done:
            return done[margin]
        inner = tune_dwell(scenario, target_s=target_s, n=n, hours=hours, trials=trials,
                           rng=inner_rng, workers=workers, spatial={"avoid_margin": margin})
        df = measure_dedicated(scenario, counts, hours=hours, seeds=seeds,
                               spatial={"avoid_margin": margin, "dwell": inner["dwell"]},
                               workers=workers)
        t_next = float(df["duration_s"].mean())
        row = {"avoid_margin": margin, "dwell": inner["dwell"], "t_n": inner["t_s"],
               "t_next": t_next, "ratio": t_next / inner["t_s"]}
        outer.append(row)
        if progress:
            progress(", ".join(f"{k} = {v:.3f}" for k, v in row.items()))
        done[margin] = row["ratio"] - target_ratio
        return done[margin]

    lo, hi = margin_bounds
    g_lo, g_hi = ratio_gap(lo), ratio_gap(hi)
    if g_lo > 0 or g_hi < 0:
        raise ModelError(f"the ratio t{n + 1}/t{n} = {target_ratio} is not bracketed by "
                         f"avoid_margin in {margin_bounds} (gaps {g_lo:.3f}, {g_hi:.3f})")
    margin = round(brentq(ratio_gap, lo, hi, xtol=0.005), 3)
    ratio_gap(margin)  # cached unless Brent returned a point it did not evaluate
    best = next(r for r in outer if r["avoid_margin"] == margin)
    return {**best, "target_s": target_s, "target_ratio": target_ratio, "n": n,
            "hours": hours, "trials": trials, "seed": rng, "evaluations": outer}

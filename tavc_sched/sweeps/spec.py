"""Sweep files: what to vary, how often to repeat it, and what to record.

A sweep file (TOML) names a base scenario and a set of *points*, each a mapping of
dotted scenario keys (those :meth:`Scenario.with_overrides` understands, such as
``learner.epsilon``, ``circuits.high.value``, ``robots.count``,
``queueing.congestion``) to values. The points are a cartesian ``[grid]`` or a seeded
random ``[sample]``; every point is run ``trials`` times for ``hours`` hours::

    [sweep]
    name = "three-three-map"
    base = "../scenarios/paper_base.toml"    # relative to this file
    seed = 20261213
    trials = 4
    hours = 3.0
    convergence_hours = 1.0                  # start of the stable window
    backend = "queueing"                     # or "spatial"
    outcomes = ["modal_state", "predicted_share", "state_time", "performance", "convergence"]

    [set]                                    # optional: the same override at every point
    "queueing.congestion" = 0.3

    [grid]                                   # or [sample], not both
    "learner.epsilon" = [0.05, 0.1, 0.2]
    "circuits.high.value" = [2000.0, 2200.0, 2400.0]

    # [sample]
    # n = 30
    # "learner.epsilon" = { dist = "uniform", low = 0.0, high = 0.3 }
    # "learner.tau" = { dist = "loguniform", low = 0.001, high = 0.05 }
    # "robots.count" = { dist = "integers", low = 4, high = 8 }       # inclusive
    # "learner.selection" = { dist = "choice", values = ["epsilon", "softmax"] }

    [convergence]                            # optional, see tavc_sched.sweeps.outcomes
    window_hours = 1.0
    band_pct = 10.0

Every point is validated up front by building its scenario, so a bad key or value is
reported (file and key) before any trial runs.

A point's identity is a stable hash of its parameters (:func:`point_id`); the seed of
trial ``i`` of a point is ``SeedSequence([seed, point hash], spawn_key=(i,))``
(:func:`trial_seed`), so a result never depends on where, when or in which order the
trial ran, nor on which other points the sweep has.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.simulation._validate import _check_keys, _integer, _number, _table
from tavc_sched.simulation.backends import BACKENDS
from tavc_sched.simulation.experiments.spec import shipped_experiments
from tavc_sched.simulation.scenario import Scenario, load_scenario, read_toml

__all__ = [
    "OUTCOMES",
    "DISTRIBUTIONS",
    "Distribution",
    "ConvergenceSpec",
    "SweepPoint",
    "SweepSpec",
    "load_sweep",
    "sweep_from_mapping",
    "point_id",
    "trial_seed",
    "canonical_json",
    "chain_experiments",
    "SweepSize",
    "estimate_size",
]



def chain_experiments() -> dict[str, tuple[str, ...]]:
    """The experiments a sweep can record (``[sweep] experiment``), each with the learning
    runs its chain records (:attr:`ExperimentSpec.learning_chain`; :mod:`.chains` runs
    them): every shipped experiment with a learning run.

    Examples
    --------
    >>> chain_experiments()["vacancy"]
    ('base', 'vacancy')
    """
    return {name: spec.learning_chain for name, spec in shipped_experiments().items()
            if spec.learning_chain}

#: What a sweep can record per trial (see :mod:`tavc_sched.sweeps.outcomes`).
OUTCOMES = ("modal_state", "predicted_share", "state_time", "performance", "convergence")

#: Distributions of a ``[sample]`` parameter.
DISTRIBUTIONS = ("uniform", "loguniform", "integers", "choice")

_SWEEP_KEYS = (
    "name",
    "description",
    "base",
    "seed",
    "trials",
    "hours",
    "convergence_hours",
    "backend",
    "outcomes",
    "experiment",
)
_TOP_KEYS = ("sweep", "set", "grid", "sample", "convergence")

#: The grid axis of an experiment sweep that is the training horizon (hours): every run of
#: the chain that long, as ``tavc experiment NAME --hours H`` runs it.
HORIZON_KEY = "hours"


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no spaces: the text every hash of this package is taken of.

    Examples
    --------
    >>> canonical_json({"b": 1, "a": [1.0, "x"]})
    '{"a":[1.0,"x"],"b":1}'
    """
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _plain(value: Any) -> Any:
    # numpy scalars from a random sample must hash and serialise like TOML values.
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.str_):
        return str(value)
    return value


def point_id(params: Mapping[str, Any]) -> str:
    """Stable identifier of a sweep point: 16 hex digits of SHA-256 of its parameters.

    Integers and floats hash differently (``2`` is not ``2.0``), as TOML keeps them apart.

    Examples
    --------
    >>> point_id({"learner.epsilon": 0.1}) == point_id({"learner.epsilon": 0.1})
    True
    >>> point_id({"learner.epsilon": 0.1}) == point_id({"learner.epsilon": 0.2})
    False
    >>> len(point_id({}))
    16
    """
    text = canonical_json({str(k): _plain(v) for k, v in params.items()})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def trial_seed(sweep_seed: int, point: str, index: int) -> np.random.SeedSequence:
    """The seed of trial ``index`` of sweep point ``point`` (a :func:`point_id`).

    Entropy is ``[sweep_seed, int(point, 16)]`` and the spawn key ``(index,)``, so the
    stream is fixed by the sweep seed, the point's parameters and the trial index alone.

    Examples
    --------
    >>> s = trial_seed(7, "00000000000000ff", 3)
    >>> s.entropy, s.spawn_key
    ([7, 255], (3,))
    >>> int(trial_seed(7, "ff", 3).generate_state(1)[0]) == int(s.generate_state(1)[0])
    True
    """
    if index < 0:
        raise ModelError(f"trial index must be non-negative, got {index}", key="trials")
    return np.random.SeedSequence([int(sweep_seed), int(point, 16)], spawn_key=(int(index),))


@dataclass(frozen=True)
class Distribution:
    """How a ``[sample]`` parameter is drawn.

    ``uniform`` and ``loguniform`` draw floats in ``[low, high)``, ``integers`` whole
    numbers in ``[low, high]`` (inclusive), ``choice`` one of ``values`` uniformly.

    Examples
    --------
    >>> d = Distribution("integers", low=4, high=8)
    >>> rng = np.random.default_rng(0)
    >>> sorted({d.draw(rng) for _ in range(200)})
    [4, 5, 6, 7, 8]
    """

    dist: str
    low: float | None = None
    high: float | None = None
    values: tuple[Any, ...] = ()

    def __post_init__(self) -> None:
        if self.dist not in DISTRIBUTIONS:
            raise ModelError(f"expected one of {', '.join(DISTRIBUTIONS)}, got {self.dist!r}",
                             key="dist")
        if self.dist == "choice":
            if not self.values:
                raise ModelError("choice needs a non-empty 'values' array", key="values")
            return
        if self.low is None or self.high is None:
            raise ModelError(f"{self.dist} needs 'low' and 'high'", key="low")
        if not self.low <= self.high:
            raise ModelError(f"expected low <= high, got {self.low!r} > {self.high!r}", key="high")
        if self.dist == "loguniform" and self.low <= 0:
            raise ModelError(f"loguniform needs low > 0, got {self.low!r}", key="low")
        if self.dist == "integers" and (int(self.low) != self.low or int(self.high) != self.high):
            raise ModelError("integers needs whole-number low and high", key="low")

    def draw(self, rng: np.random.Generator) -> Any:
        """One value, drawn with ``rng``."""
        if self.dist == "uniform":
            return float(rng.uniform(self.low, self.high))
        if self.dist == "loguniform":
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        if self.dist == "integers":
            return int(rng.integers(int(self.low), int(self.high), endpoint=True))
        return _plain(self.values[int(rng.integers(len(self.values)))])


@dataclass(frozen=True)
class ConvergenceSpec:
    """Parameters of the convergence time (see :func:`tavc_sched.sweeps.outcomes.convergence_time`).

    Examples
    --------
    >>> ConvergenceSpec().window_hours, ConvergenceSpec().band_pct
    (1.0, 10.0)
    """

    window_hours: float = 1.0
    band_pct: float = 10.0
    step_hours: float | None = None

    def __post_init__(self) -> None:
        if not (self.window_hours > 0 and math.isfinite(self.window_hours)):
            raise ModelError(f"expected a positive number, got {self.window_hours!r}",
                             key="convergence.window_hours")
        if not (0 < self.band_pct <= 100):
            raise ModelError(f"expected a number in (0, 100], got {self.band_pct!r}",
                             key="convergence.band_pct")
        if self.step_hours is not None and not self.step_hours > 0:
            raise ModelError(f"expected a positive number, got {self.step_hours!r}",
                             key="convergence.step_hours")

    @property
    def step(self) -> float:
        """Grid step of the windowed share, hours (default a tenth of the window)."""
        return self.window_hours / 10.0 if self.step_hours is None else self.step_hours


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep: its parameters, its id and its validated scenario."""

    id: str
    params: Mapping[str, Any]
    scenario: Scenario = field(repr=False, compare=False)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (build with :func:`load_sweep` or :func:`sweep_from_mapping`).

    ``points`` holds every expanded point in file order (grid: the last key varies
    fastest; sample: draw order). ``fixed`` are the ``[set]`` overrides applied at every
    point before the point's own.
    """

    name: str
    base: Scenario = field(repr=False)
    base_path: str
    seed: int
    trials: int
    hours: float
    convergence_hours: float
    backend: str
    outcomes: tuple[str, ...]
    fixed: Mapping[str, Any]
    parameters: tuple[str, ...]
    points: tuple[SweepPoint, ...] = field(repr=False)
    convergence: ConvergenceSpec = ConvergenceSpec()
    mode: str = "grid"
    description: str = ""
    file: str | None = None
    source: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)
    experiment: str | None = None

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ModelError(f"expected at least 1 trial, got {self.trials}", file=self.file,
                             key="sweep.trials")
        if self.backend not in BACKENDS:
            raise ModelError(f"expected one of {', '.join(BACKENDS)}, got {self.backend!r}",
                             file=self.file, key="sweep.backend")
        ids = [p.id for p in self.points]
        if len(set(ids)) != len(ids):
            raise ModelError("two points have the same parameters", file=self.file,
                             key=f"sweep.{self.mode}")

    @property
    def n_trials(self) -> int:
        """Trials of the whole sweep (points times trials)."""
        return len(self.points) * self.trials

    def fingerprint(self) -> dict[str, Any]:
        """What a stored result depends on besides the point: a resumed store must match it.

        Points are not part of it: a grid may grow and the store keeps its old points.
        """
        return {
            "base_scenario": self.base.to_mapping(),
            "seed": self.seed,
            "hours": self.hours,
            "convergence_hours": self.convergence_hours,
            "backend": self.backend,
            "outcomes": list(self.outcomes),
            "fixed": {k: _plain(v) for k, v in self.fixed.items()},
            "convergence": {
                "window_hours": self.convergence.window_hours,
                "band_pct": self.convergence.band_pct,
                "step_hours": self.convergence.step,
            },
            **({} if self.experiment is None else {"experiment": self.experiment}),
        }

    def with_trials(self, trials: int) -> SweepSpec:
        """The same sweep with another number of trials per point."""
        return replace(self, trials=int(trials))


# --------------------------------------------------------------------------------------
# Size, before the work


@dataclass(frozen=True)
class SweepSize:
    """How much a sweep runs: ``points`` x ``trials`` per point x ``runs`` per trial.

    ``runs`` is 1 for a scenario sweep and the number of simulations of one chain trial
    (each learning run and its frozen twin) for an experiment sweep. :attr:`total` is
    what ``tavc sweep --max-trials`` limits: every simulation counts once.

    Examples
    --------
    >>> size = SweepSize(points=240, trials=20, runs=6)
    >>> size.total, size.text()
    (28800, '240 points x 20 trials x 6 runs = 28,800 trials')
    >>> SweepSize(points=4, trials=3).text()
    '4 points x 3 trials = 12 trials'
    """

    points: int
    trials: int
    runs: int = 1

    @property
    def total(self) -> int:
        """Simulations of the whole sweep: points x trials x runs."""
        return self.points * self.trials * self.runs

    def text(self) -> str:
        """The size for people: its factors and their product."""
        from tavc_sched._text import plural

        parts = [plural(self.points, "point", thousands=True),
                 plural(self.trials, "trial", thousands=True)]
        if self.runs != 1:
            parts.append(plural(self.runs, "run"))
        return " x ".join(parts) + f" = {plural(self.total, 'trial', thousands=True)}"


def _count(value: Any, default: int = 1) -> int:
    """A positive whole count from a file's value, else ``default`` (validation, later,
    reports what is wrong with the value)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        return default
    return value


def estimate_size(path: str | Path, *, trials: int | None = None) -> SweepSize:
    """The size of the sweep file at ``path`` from its axes, without building a point.

    Reading and validating a sweep (:func:`load_sweep`) builds every point's scenario:
    about 0.6 ms and 12 kB a point, a minute and a gigabyte for 100,000 points. This
    reads only the lengths of the ``[grid]`` axes (their product is the number of
    points), ``[sample] n``, ``[sweep] trials`` (or ``trials``, ``--trials``'s override)
    and, for an experiment sweep, the runs of its chain, so a command can say how big
    the work is, or refuse it, before doing it. Malformed values count as one (the
    validation that follows names them); an unreadable file raises its
    :class:`~tavc_sched._errors.ModelError` here.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> _ = open(os.path.join(d, "big.toml"), "w").write('''
    ... [sweep]
    ... base = "missing.toml"
    ... trials = 2
    ... [grid]
    ... "learner.epsilon" = [0.0, 0.1, 0.2, 0.3]
    ... "learner.gamma" = [0.5, 0.8, 0.9, 0.95, 0.99]
    ... ''')
    >>> estimate_size(os.path.join(d, "big.toml"))
    SweepSize(points=20, trials=2, runs=1)
    >>> estimate_size(os.path.join(d, "big.toml"), trials=10).total
    200
    """
    data = read_toml(Path(path))
    head = data.get("sweep", {}) if isinstance(data.get("sweep", {}), Mapping) else {}
    if "sample" in data and isinstance(data["sample"], Mapping):
        points = _count(data["sample"].get("n"))
    else:
        grid = data.get("grid", {})
        points = 1
        if isinstance(grid, Mapping):
            for values in grid.values():
                points *= len(values) if isinstance(values, list) and values else 1
    per_point = trials if trials is not None else _count(head.get("trials", 1))
    runs = 1
    experiment = head.get("experiment")
    if isinstance(experiment, str):
        # An experiment sweep's trial runs each learning run of the chain and its frozen
        # twin (chains.chain_runs).
        runs = 2 * len(chain_experiments().get(experiment, ())) or 1
    return SweepSize(points=points, trials=per_point, runs=runs)


# --------------------------------------------------------------------------------------
# Reading


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> _ = open(os.path.join(d, "s.toml"), "w").write('''
    ... [[circuits]]
    ... name = "a"
    ... value = 1.0
    ... source = [1.0, 1.0]
    ... sink = [3.0, 1.0]
    ... [robots]
    ... count = 2
    ... speed = 0.25
    ... ''')
    >>> _ = open(os.path.join(d, "w.toml"), "w").write('''
    ... [sweep]
    ... base = "s.toml"
    ... hours = 0.5
    ... [grid]
    ... "learner.epsilon" = [0.0, 0.1]
    ... "robots.count" = [2, 3]
    ... ''')
    >>> spec = load_sweep(os.path.join(d, "w.toml"))
    >>> [dict(p.params) for p in spec.points][:2]
    [{'learner.epsilon': 0.0, 'robots.count': 2}, {'learner.epsilon': 0.0, 'robots.count': 3}]
    >>> spec.n_trials                      # 4 points x 1 trial
    4
    """
    path = Path(path)
    data = read_toml(path)
    try:
        return sweep_from_mapping(data, file=str(path), base_dir=path.parent)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ModelError):
            raise
        # A value validation let through (e.g. `inf` in a grid, which has no JSON point
        # id): still an input error naming the file, not a traceback.
        raise ModelError(f"malformed sweep: {exc}", file=str(path)) from None


def _plain_file_name(name: str) -> bool:
    """Whether ``name`` can be the last part of a path and nothing else.

    Examples
    --------
    >>> [_plain_file_name(n) for n in ("vacancy-chains", "my sweep", "../../x", "a/b", "..")]
    [True, True, False, False, False]
    """
    return (name not in (".", "..") and not any(c in name for c in "/\\")
            and all(c.isprintable() for c in name) and len(name) <= 200)


def _type_error(expected: str, value: Any, *, file: str | None, key: str) -> ModelError:
    return ModelError(f"expected {expected}, got {value!r}", file=file, key=key)


def _positive(value: Any, *, file: str | None, key: str) -> float:
    return _number(value, file=file, key=key, minimum=0.0, strict=True)


def _value_key(key: str) -> str:
    # Sweep keys are dotted scenario keys; quote them in messages so "sweep.grid.a.b"
    # cannot be misread as nested tables.
    return f'"{key}"'


def sweep_from_mapping(data: Mapping[str, Any], *, file: str | None = None,
                       base_dir: str | Path | None = None) -> SweepSpec:
    """Validate a sweep mapping (as read from TOML) and expand its points.

    ``base`` is resolved relative to ``base_dir`` (default: the directory of ``file``,
    else the working directory).

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> _ = open(os.path.join(d, "s.toml"), "w").write('''
    ... [[circuits]]
    ... name = "a"
    ... value = 1.0
    ... source = [1.0, 1.0]
    ... sink = [3.0, 1.0]
    ... [robots]
    ... count = 2
    ... speed = 0.25
    ... ''')
    >>> spec = sweep_from_mapping({"sweep": {"base": "s.toml", "hours": 1.0, "seed": 3},
    ...     "sample": {"n": 3, "learner.epsilon": {"dist": "uniform", "low": 0, "high": 0.5}}},
    ...     base_dir=d)
    >>> len(spec.points), all(0 <= p.params["learner.epsilon"] < 0.5 for p in spec.points)
    (3, True)
    """
    data = _table(data, file=file, key="")
    _check_keys(data, _TOP_KEYS, file=file, key="")
    head = _table(data.get("sweep", {}), file=file, key="sweep")
    _check_keys(head, _SWEEP_KEYS, file=file, key="sweep")
    base_path = _base_path(head, file=file, base_dir=base_dir)
    base = load_scenario(base_path)

    name = head.get("name", Path(file).stem if file else base.name)
    if not isinstance(name, str) or not name.strip():
        raise _type_error("a non-empty string", name, file=file, key="sweep.name")
    if not _plain_file_name(name):
        # The name makes the default store directory (sweep-<name>): never a path.
        raise _type_error("a plain file name (no /, \\, .. or control characters)", name,
                          file=file, key="sweep.name")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise _type_error("a string", description, file=file, key="sweep.description")
    seed = head.get("seed", base.seed if base.seed is not None else 0)
    seed = _integer(seed, file=file, key="sweep.seed", minimum=0)
    trials = _integer(head.get("trials", 1), file=file, key="sweep.trials", minimum=1)
    hours = _positive(head.get("hours", base.hours), file=file, key="sweep.hours")
    if "convergence_hours" in head:
        conv = _number(head["convergence_hours"], file=file, key="sweep.convergence_hours")
        origin = ""
    else:
        # The base's convergence period keeps its share of the trial, as with
        # `tavc experiment --hours` (experiments.stable_window).
        conv = base.convergence_hours * hours / base.hours
        origin = (f" (the default: the base scenario's convergence_hours = "
                  f"{base.convergence_hours:g} of its {base.hours:g} h, scaled to hours = "
                  f"{hours:g}; set [sweep] convergence_hours)")
    if not 0 <= conv < hours:
        raise ModelError(f"expected 0 <= convergence_hours < hours = {hours:g}, got {conv:g}"
                         + origin, file=file, key="sweep.convergence_hours")
    backend = head.get("backend", "queueing")
    if backend not in BACKENDS:
        raise _type_error(f"one of {', '.join(BACKENDS)}", backend, file=file,
                          key="sweep.backend")
    experiment, outcomes = _experiment_and_outcomes(head, file=file)
    convergence = _convergence(data.get("convergence", {}), file=file)

    fixed = dict(_table(data.get("set", {}), file=file, key="set"))
    has_grid, has_sample = "grid" in data, "sample" in data
    if has_grid and has_sample:
        raise ModelError("give either [grid] or [sample], not both", file=file, key="sample")
    if has_sample:
        mode = "sample"
        points = _sample(data["sample"], seed=seed, file=file)
    else:
        mode = "grid"
        points = _grid(data.get("grid", {}), file=file)
    parameters = tuple(points[0]) if points else ()
    _check_axes(fixed, parameters, mode=mode, experiment=experiment, file=file)

    expanded = tuple(
        _point(base, fixed, params, hours=hours, conv=conv, file=file, mode=mode)
        for params in points
    )
    return SweepSpec(
        name=name, base=base, base_path=str(base_path), seed=seed, trials=trials, hours=hours,
        convergence_hours=conv, backend=backend, outcomes=tuple(outcomes), fixed=fixed,
        parameters=parameters, points=expanded, convergence=convergence, mode=mode,
        description=description, file=file, source=copy.deepcopy(dict(data)),
        experiment=experiment,
    )


def _base_path(head: Mapping[str, Any], *, file: str | None,
               base_dir: str | Path | None) -> Path:
    """The sweep's base scenario file (``[sweep] base``), resolved and checked."""
    if "base" not in head:
        raise ModelError("missing required key (the base scenario file)", file=file,
                         key="sweep.base")
    if not isinstance(head["base"], str) or not head["base"].strip():
        raise _type_error("a path to a scenario file", head["base"], file=file, key="sweep.base")
    if base_dir is None:
        base_dir = Path(file).parent if file else Path.cwd()
    base_path = (Path(base_dir) / head["base"]).resolve()
    if not base_path.is_file():
        raise ModelError(f"no such scenario file {str(base_path)!r}", file=file, key="sweep.base")
    return base_path


def _experiment_and_outcomes(head: Mapping[str, Any], *, file: str | None
                             ) -> tuple[str | None, list[str]]:
    """``[sweep] experiment`` (a chain to record, or none) and ``outcomes``."""
    experiment = head.get("experiment")
    if experiment is not None:
        if experiment not in chain_experiments():
            raise _type_error(f"one of {', '.join(chain_experiments())}", experiment,
                              file=file, key="sweep.experiment")
        if "outcomes" in head:
            raise ModelError("an experiment sweep records its chain's outcomes; drop outcomes",
                             file=file, key="sweep.outcomes")
    outcomes = head.get("outcomes", list(OUTCOMES))
    if not isinstance(outcomes, list) or not outcomes:
        raise _type_error("a non-empty array of outcome names", outcomes, file=file,
                          key="sweep.outcomes")
    for i, o in enumerate(outcomes):
        if o not in OUTCOMES:
            raise _type_error(f"one of {', '.join(OUTCOMES)}", o, file=file,
                              key=f"sweep.outcomes[{i}]")
    return experiment, outcomes


def _check_axes(fixed: Mapping[str, Any], parameters: Sequence[str], *, mode: str,
                experiment: str | None, file: str | None) -> None:
    """No trial length among the scenario keys, the horizon only as an experiment
    sweep's axis, and no key both fixed and varied."""
    for key in (*fixed, *parameters):
        if key in ("scenario.hours", "scenario.convergence_hours"):
            raise ModelError("set trial length in [sweep] hours / convergence_hours",
                             file=file, key=f"{mode if key in parameters else 'set'}."
                             f"{_value_key(key)}")
        if key == HORIZON_KEY and (experiment is None or key in fixed):
            raise ModelError("the training horizon is an axis of experiment sweeps only "
                             "([sweep] experiment = ..., [grid] hours = [...]); set a fixed "
                             "length in [sweep] hours", file=file,
                             key=f"{mode if key in parameters else 'set'}.{key}")
    clash = set(fixed) & set(parameters)
    if clash:
        raise ModelError("a key both fixed in [set] and varied", file=file,
                         key=f"set.{_value_key(sorted(clash)[0])}")


def _convergence(raw: Any, *, file: str | None) -> ConvergenceSpec:
    raw = _table(raw, file=file, key="convergence")
    _check_keys(raw, ("window_hours", "band_pct", "step_hours"), file=file, key="convergence")
    kwargs = {k: _positive(v, file=file, key=f"convergence.{k}") for k, v in raw.items()}
    try:
        return ConvergenceSpec(**kwargs)
    except ModelError as exc:
        raise ModelError(exc.reason, file=file, key=exc.key) from None


def _grid(raw: Any, *, file: str | None) -> list[dict[str, Any]]:
    raw = _table(raw, file=file, key="grid")
    axes: list[tuple[str, list[Any]]] = []
    for key, values in raw.items():
        where = f"grid.{_value_key(key)}"
        if isinstance(values, Mapping):
            raise ModelError("expected an array of values (quote dotted keys: \"a.b\" = [...])",
                             file=file, key=where)
        if not isinstance(values, list) or not values:
            raise _type_error("a non-empty array of values", values, file=file, key=where)
        seen = [canonical_json(v) for v in values]
        if len(set(seen)) != len(seen):
            raise ModelError("repeated value", file=file, key=where)
        axes.append((key, values))
    if not axes:
        return [{}]
    names = [k for k, _ in axes]
    return [dict(zip(names, combo, strict=True))
            for combo in itertools.product(*(v for _, v in axes))]


def _sample(raw: Any, *, seed: int, file: str | None) -> list[dict[str, Any]]:
    raw = _table(raw, file=file, key="sample")
    if "n" not in raw:
        raise ModelError("missing required key (number of points)", file=file, key="sample.n")
    n = _integer(raw["n"], file=file, key="sample.n", minimum=1)
    dists: list[tuple[str, Distribution]] = []
    for key, spec in raw.items():
        if key == "n":
            continue
        where = f"sample.{_value_key(key)}"
        spec = _table(spec, file=file, key=where)
        _check_keys(spec, ("dist", "low", "high", "values"), file=file, key=where)
        if "dist" not in spec:
            raise ModelError("missing required key", file=file, key=f"{where}.dist")
        low, high = spec.get("low"), spec.get("high")
        values = spec.get("values", [])
        if not isinstance(values, list):
            raise _type_error("an array", values, file=file, key=f"{where}.values")
        try:
            dists.append((key, Distribution(
                spec["dist"],
                None if low is None else _number(low, file=file, key=f"{where}.low"),
                None if high is None else _number(high, file=file, key=f"{where}.high"),
                tuple(values))))
        except ModelError as exc:
            if exc.file is not None:
                raise
            raise ModelError(exc.reason, file=file, key=f"{where}.{exc.key}") from None
    if not dists:
        raise ModelError("expected at least one parameter to sample", file=file, key="sample")
    # The sample has its own stream (spawn key "sample"), independent of trial seeds.
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(2**32 - 1,)))
    return [{key: d.draw(rng) for key, d in dists} for _ in range(n)]


def point_hours(spec: SweepSpec, params: Mapping[str, Any]) -> tuple[float, float]:
    """The trial length and stable-window start of a point: the sweep's, or the point's
    training horizon (an experiment sweep's ``hours`` axis), with the convergence period
    keeping its share of the trial as ``tavc experiment --hours`` does.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> point_hours(SimpleNamespace(hours=10.0, convergence_hours=2.5), {"hours": 50.0})
    (50.0, 12.5)
    """
    if HORIZON_KEY not in params:
        return spec.hours, spec.convergence_hours
    h = float(params[HORIZON_KEY])
    return h, spec.convergence_hours * h / spec.hours


def _point(base: Scenario, fixed: Mapping[str, Any], params: Mapping[str, Any], *, hours: float,
           conv: float, file: str | None, mode: str) -> SweepPoint:
    if HORIZON_KEY in params:
        h = params[HORIZON_KEY]
        if isinstance(h, bool) or not isinstance(h, int | float) or not 0 < float(h) <= 1e4:
            raise ModelError(f"expected a training horizon in hours, > 0 and at most 10000, "
                             f"got {h!r}", file=file, key=f"{mode}.{HORIZON_KEY}")
        params_for_scenario = {k: v for k, v in params.items() if k != HORIZON_KEY}
        overrides = {**fixed, **params_for_scenario, "scenario.hours": hours,
                     "scenario.convergence_hours": conv}
    else:
        overrides = {**fixed, **params, "scenario.hours": hours, "scenario.convergence_hours": conv}
    try:
        scenario = base.with_overrides(overrides)
    except ModelError as exc:
        key = exc.key or ""
        table = "set" if any(key.startswith(k) for k in fixed) else mode
        where = next((k for k in (*params, *fixed) if key == k or key.startswith(k)), key)
        label = ", ".join(f"{k} = {v!r}" for k, v in params.items()) or "the base point"
        raise ModelError(f"at point {label}: {exc.reason}", file=file,
                         key=f"{table}.{_value_key(where)}" if where else table) from None
    params = {k: _plain(v) for k, v in params.items()}
    return SweepPoint(point_id(params), params, scenario)

"""The paper's experiments (sections 5.3, 5.4, 6) as named, ready-made runs.

An experiment is a set of *runs* (a scenario file in ``models/scenarios/`` run for a
number of trials) and the analysis the paper does on them:

=================  =====================================================================
``base``           six TAVC robots vs six random robots (Table 1, Figs. 4, 5)
``vacancy``        continue from base, remove a high-circuit robot (Table 2, Figs. 6, 7)
``no-vacancy``     continue from base, remove a low-circuit robot (Table 3, Fig. 8)
``hand-coded``     fixed 3:3 allocation, then a high-circuit breakdown, kept (Fig. 7)
``heterogeneous``  3 fast + 3 slow robots, softmax tau 0.005 (Table 4, Fig. 9)
=================  =====================================================================

Continuation runs (``vacancy``, ``no-vacancy``, ``hand-coded-breakdown``) start trial
``i`` from the ``end_state`` of trial ``i`` of the run they continue. Every run is
analysed over its *stable period* ``[convergence_hours, hours]``; when ``hours`` is
overridden the convergence period keeps its share of the trial.

:func:`run_experiment` returns an :class:`ExperimentResult` with tidy frames (per-trial
state-time distributions, their mean and s.d., performance in the stable period and over
time, statistics, the paper's claims checked) and :meth:`ExperimentResult.figures`.
Column meanings are listed in ``docs/experiments.md``.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched._io import save_figure, write_text, write_with
from tavc_sched._plot import pyplot
from tavc_sched.simulation.analysis import metrics, policies, stats
from tavc_sched.simulation.batch.runner import run_trials, scenario_hash, shared_executor
from tavc_sched.simulation.experiments.spec import (
    ClaimSpec,
    ExperimentSpec,
    RunSpec,
    experiment_spec,
    frozen_name,
    shipped_experiments,
    shipped_runs,
)

__all__ = [
    "RunSpec",
    "ExperimentSpec",
    "ExperimentResult",
    "RUNS",
    "EXPERIMENTS",
    "SCENARIO_DIR",
    "experiment_names",
    "run_experiment",
    "run_experiments",
    "run_summary",
    "stable_window",
    "state_time_figure",
    "performance_figure",
    "difference_figure",
]

#: Where the ready-made scenario files live (``models/scenarios`` of the repository).
SCENARIO_DIR = Path(__file__).resolve().parents[2] / "models" / "scenarios"


#: The paper's experiments, read from ``models/experiments/*.toml`` (see
#: :mod:`.experiment_spec` for the format; ``tavc experiment FILE`` runs any other file).
EXPERIMENTS: dict[str, ExperimentSpec] = shipped_experiments()

#: Every run of the paper's experiments, and the frozen twin of every learning run.
RUNS: dict[str, RunSpec] = shipped_runs()


def experiment_names() -> list[str]:
    """Names accepted by :func:`run_experiment`.

    Examples
    --------
    >>> experiment_names()
    ['base', 'vacancy', 'no-vacancy', 'hand-coded', 'heterogeneous']
    """
    return list(EXPERIMENTS)


# --------------------------------------------------------------------------------------
# Windows and per-run summaries


def stable_window(scenario: Any, hours: float | None = None) -> tuple[float, float]:
    """The stable period ``(start_h, end_h)`` of a scenario's trials.

    With an ``hours`` override the convergence period is scaled in proportion.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> sc = SimpleNamespace(hours=10.0, convergence_hours=2.5)
    >>> stable_window(sc), stable_window(sc, 2.0)
    ((2.5, 10.0), (0.5, 2.0))
    """
    total = float(scenario.hours)
    conv = float(scenario.convergence_hours)
    if hours is None or hours == total:
        return conv, total
    return conv * float(hours) / total, float(hours)


def run_summary(logs: Sequence[Any], window: tuple[float, float]) -> dict[str, Any]:
    """The public JSON summary of a run (keys used by ``tavc simulate --json``).

    Returns a dict with ``state_time_distribution`` (state -> ``{"mean", "sd",
    "median", "modal_trials", "majority_trials"}``: percent over trials, and in how many
    trials the state is modal or holds over half the window), ``modal_state``,
    ``performance`` (``{"mean", "sd"}`` value per hour in the window), ``traversals``
    (mean traversals per trial over the whole trial), ``trials``, ``window_hours`` and
    ``per_trial``: ``{"state_share_pct": {state: [share of trial 0, 1, ...]},
    "value_per_hour": [...]}``, the figures every test of the run is computed from.
    """
    start_h, end_h = window
    dist = metrics.state_time_distribution(logs, start_h=start_h, end_h=end_h)
    summary = metrics.summarize_state_time(dist)
    perf = metrics.performance(logs, start_h=start_h, end_h=end_h)["value_per_hour"]
    return _summary_json(logs, window, summary, perf, dist)


def _summary_json(logs: Sequence[Any], window: tuple[float, float], summary: pd.DataFrame,
                  perf: pd.Series, dist: pd.DataFrame) -> dict[str, Any]:
    """:func:`run_summary` from a run's state-time summary, value per hour and its
    per-trial state shares ``dist`` (``trial, state, share_pct``)."""
    start_h, end_h = window
    n_trav = [len(log.traversals) for log in logs]
    wide = metrics.trial_shares(dist)
    return {
        "trials": len(logs),
        "window_hours": [start_h, end_h],
        "state_time_distribution": {
            str(r.state): {"mean": _num(r.mean), "sd": _num(r.sd), "median": _num(r.median),
                           "modal_trials": int(r.modal_trials),
                           "majority_trials": int(r.majority_trials)}
            for r in summary.itertuples(index=False)
        },
        "modal_state": metrics.modal_state(summary) if len(summary) else None,
        "performance": {"mean": _num(perf.mean()), "sd": _num(perf.std(ddof=1))},
        "traversals": _num(np.mean(n_trav)) if n_trav else None,
        "per_trial": {
            "state_share_pct": {str(st): [float(v) for v in wide[st]] for st in summary["state"]
                                if st in wide.columns},
            "value_per_hour": [float(v) for v in perf],
        },
    }


def _num(x: Any) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


# --------------------------------------------------------------------------------------
# Result


@dataclass
class ExperimentResult:
    """Everything an experiment produced (frames described in ``docs/experiments.md``).

    Attributes
    ----------
    state_time
        ``run, trial, state, time_s, share_pct`` over each run's stable period.
    summary
        ``run, state, mean, sd, n_trials`` (percent).
    baseline
        ``state, binomial_pct``: Eq. 12 (or Eq. 13 for groups) for the main run.
    performance
        ``run, trial, deliveries, value, hours, value_per_hour`` in the stable period.
    performance_over_time
        ``line, run, trial, bin_start_h, bin_end_h, value_per_hour``; runs of a line are
        drawn one after the other.
    statistics
        One row per test: ``claim`` plus the columns of :mod:`stats`.
    checks
        ``claim, expected, observed, holds``: the paper's claims as measured.
    traversal_times
        ``run, circuit, n_on_circuit, count, mean_s, sd_s, median_s, p10_s, p90_s`` in
        the stable period (the measured ``t[k, n]``).
    eq9
        ``run, trial, circuit, throughput, sum_avg_reward, ratio``: Eq. 9 measured.
    learning_effect
        The main run against its frozen twin (:func:`learning_effects`).
    census
        Learning run -> its policy census (:func:`policies.policy_census`).
    """

    spec: ExperimentSpec
    logs: dict[str, list[Any]]
    windows: dict[str, tuple[float, float]]
    state_time: pd.DataFrame
    summary: pd.DataFrame
    baseline: pd.DataFrame
    performance: pd.DataFrame
    performance_over_time: pd.DataFrame
    statistics: pd.DataFrame
    checks: pd.DataFrame
    traversal_times: pd.DataFrame = field(default_factory=pd.DataFrame)
    eq9: pd.DataFrame = field(default_factory=pd.DataFrame)
    learning_effect: dict[str, dict[str, Any]] = field(default_factory=dict)
    census: dict[str, pd.DataFrame] = field(default_factory=dict)
    runtime_s: float = 0.0
    run_runtime_s: dict[str, float] = field(default_factory=dict)
    parameters: str = "paper"
    seed: int | None = None
    convergence: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The experiment's name."""
        return self.spec.name

    def run_table(self, run: str) -> pd.DataFrame:
        """Summary of one run's states (``state, mean, sd, n_trials``)."""
        return self.summary[self.summary["run"] == run].drop(columns="run").reset_index(drop=True)

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-able data: what :meth:`to_json` gives (the name every
        result type of the toolkit shares)."""
        return self.to_json()

    def to_json(self) -> dict[str, Any]:
        """JSON-able dict: the main run's public keys, then every run, stats and checks."""
        # The frames analyse() built hold what run_summary would recompute.
        runs = {
            name: _summary_json(
                logs, self.windows[name], self.run_table(name),
                self.performance.loc[self.performance["run"] == name, "value_per_hour"],
                self.state_time[self.state_time["run"] == name])
            for name, logs in self.logs.items()
        }
        out = {"experiment": self.name, "title": self.spec.title, "paper": self.spec.paper,
               "main": self.spec.main, "control": self.spec.control}
        out.update(runs[self.spec.main])
        out["runs"] = runs
        out["baseline"] = {str(s): float(v) for s, v in
                           self.baseline[["state", "binomial_pct"]].itertuples(index=False)}
        if len(self.traversal_times):
            main_times = self.traversal_times[self.traversal_times["run"] == self.spec.main]
            c = metrics._completion_frequencies_from_summary(main_times, self.logs[self.spec.main])
            out["measured_c"] = [[_num(x) for x in row] for row in c]
        else:  # a lean analysis (a learning-curve point) has no traversal-time table
            out["measured_c"] = None
        twin = frozen_name(self.spec.main)
        if twin in runs:
            frozen = runs[twin]
            out["controls"] = {"frozen": {
                "run": twin,
                "state_time_distribution": frozen["state_time_distribution"],
                "modal_state": frozen["modal_state"],
                "performance": frozen["performance"],
            }}
        out["learning_effect"] = self.learning_effect
        out["policy_census"] = {run: policies.census_to_dict(c) for run, c in self.census.items()}
        out["parameters"] = self.parameters
        out["seed"] = self.seed
        out["convergence"] = self.convergence
        out["statistics"] = _records(self.statistics)
        out["checks"] = _records(self.checks)
        out["runtime_s"] = self.runtime_s
        out["run_runtime_s"] = dict(self.run_runtime_s)
        return out

    def figures(self, paper: Mapping[str, float] | None = None) -> dict[str, Any]:
        """Matplotlib figures: ``state_time`` (Figs. 4, 6; ``paper`` maps states to the
        paper's TAVC means, drawn as markers), ``performance`` (Figs. 5, 7, 8), for group
        states ``difference`` (Fig. 9), and ``policy_census``."""
        spec = self.spec
        bars = {_label(spec, spec.main): self.run_table(spec.main)}
        if frozen_name(spec.main) in self.logs:
            bars[_label(spec, frozen_name(spec.main))] = self.run_table(frozen_name(spec.main))
        bars[_label(spec, spec.control)] = self.run_table(spec.control)
        figs = {
            "state_time": state_time_figure(
                bars, baseline=self.baseline.set_index("state")["binomial_pct"],
                title=self.spec.title, paper=paper,
            ),
            "performance": performance_figure(self.performance_over_time, title=self.spec.title,
                                              breaks_h=_breaks(self)),
        }
        if self.state_time.attrs.get("by") == "group":
            figs["difference"] = difference_figure(
                self.run_table(self.spec.main), self.run_table(self.spec.control),
                title=self.spec.title)
        if self.census:
            figs["policy_census"] = policies.census_figure(
                self.census, title=f"{self.spec.title}: greedy policies")
        return figs

    def save(self, directory: str | os.PathLike[str]) -> list[Path]:
        """Write CSV tables, PNG figures and ``result.json`` into ``directory``."""
        import matplotlib.pyplot as plt

        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        for name in ("state_time", "summary", "baseline", "performance",
                     "performance_over_time", "statistics", "checks", "traversal_times",
                     "eq9"):
            frame = getattr(self, name)
            written.append(write_with(out / f"{name}.csv",
                                      lambda tmp, frame=frame: frame.to_csv(tmp, index=False)))
        for name, fig in self.figures().items():
            written.append(save_figure(fig, out / f"{name}.png", dpi=120, bbox_inches="tight"))
            plt.close(fig)
        written.append(write_text(out / "result.json", json.dumps(self.to_json(), indent=1)))
        return written


def _records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    out = []
    for row in frame.to_dict(orient="records"):
        clean = {}
        for k, v in row.items():
            if isinstance(v, np.generic):
                v = v.item()
            if isinstance(v, float) and not np.isfinite(v):
                v = None
            clean[str(k)] = v
        out.append(clean)
    return out


def _label(spec: ExperimentSpec, run: str) -> str:
    return {"tavc": "TAVC", "frozen": "Frozen (α = 0)", "random": "Random",
            "hand-coded": "Hand-coded"}[spec.run(run).role]


def _breaks(result: ExperimentResult) -> list[float]:
    breaks = set()
    for _, chain in result.spec.lines:
        t = 0.0
        for run in chain[:-1]:
            t += result.windows[run][1]
            breaks.add(t)
    return sorted(breaks)


# --------------------------------------------------------------------------------------
# Running


def _load(spec: ExperimentSpec, run: str, overrides: Mapping[str, Mapping[str, Any]],
          scenario_dir: Path | None = None) -> Any:
    """The scenario of ``run`` (a learning run's with the parameter set's overrides)."""
    from tavc_sched.simulation.scenario import load_scenario

    scenario = load_scenario(spec.scenario_path(run, scenario_dir))
    if spec.run(run).role in ("tavc", "frozen"):
        changes = overrides.get(scenario.learner.selection, {})
        if changes:
            scenario = scenario.with_overrides(changes)
    return scenario


#: Parameter sets of the learners: the paper's as printed; ``paper-horizon``, the paper's
#: learners trained for longer (``models/parameters/paper-horizon.toml``: only the
#: training horizon changes, chosen by ``paper_checks.horizon``); and the working set
#: chosen by the vacancy-chain sweep (``models/parameters/working.toml``,
#: ``docs/learning.md``).
PARAMETER_SETS = ("paper", "paper-horizon", "working")

#: The longest training horizon a parameter set may ask for (hours).
MAX_HORIZON_H = 10_000.0

#: Where parameter-set files live (``models/parameters`` of the repository).
PARAMETERS_DIR = SCENARIO_DIR.parent / "parameters"


def parameter_overrides(name: str = "paper",
                        directory: str | os.PathLike[str] | None = None) -> dict[str, dict[str, Any]]:
    """The learner overrides of parameter set ``name``, by selection rule.

    ``paper`` changes nothing. Any other name reads ``models/parameters/<name>.toml``,
    whose tables ``[epsilon]`` and ``[softmax]`` hold dotted scenario overrides (as
    :meth:`Scenario.with_overrides` takes them) for the learning runs whose learners
    select by that rule; the frozen twins get the same overrides. Its ``[horizon]``
    table gives, per selection rule, a training horizon in hours: an experiment whose
    learners select by that rule runs every run (controls included) that long, as
    ``tavc experiment --hours H`` does.

    Examples
    --------
    >>> parameter_overrides("paper")
    {'epsilon': {}, 'softmax': {}, 'horizon': {}}
    """
    if name == "paper":
        return {"epsilon": {}, "softmax": {}, "horizon": {}}

    path = Path(PARAMETERS_DIR if directory is None else directory) / f"{name}.toml"
    if not path.is_file():
        raise ModelError(f"no parameter set {name!r} (expected {path.name} in "
                         f"{path.parent}); known: {', '.join(PARAMETER_SETS)}", key="parameters")
    return load_parameter_set(path)


def load_parameter_set(path: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """Read and check a parameter-set file: its ``[epsilon]`` and ``[softmax]`` overrides.

    Each override table is applied to the scenario of a learning run of that selection
    rule (``base.toml`` and ``heterogeneous.toml``) to check it: an unknown key or a bad
    value is a ``ModelError`` naming the file and key.
    """
    from tavc_sched.simulation.scenario import load_scenario, read_toml

    data = read_toml(path)
    out: dict[str, dict[str, Any]] = {"epsilon": {}, "softmax": {}, "horizon": {}}
    for key, table in data.items():
        if key == "parameters":
            _check_record(table, path)
            continue
        if key not in out or not isinstance(table, Mapping):
            raise ModelError("expected the tables [parameters], [epsilon], [softmax] and "
                             "[horizon]", file=str(path), key=key)
        out[key] = dict(table)
    for rule, hours in out["horizon"].items():
        if rule not in ("epsilon", "softmax"):
            raise ModelError("expected a horizon per selection rule: epsilon = H, softmax = H",
                             file=str(path), key=f"horizon.{rule}")
        if (isinstance(hours, bool) or not isinstance(hours, int | float)
                or not 0 < float(hours) <= MAX_HORIZON_H):
            raise ModelError(f"expected a training horizon in hours, > 0 and at most "
                             f"{MAX_HORIZON_H:g}, got {hours!r}", file=str(path),
                             key=f"horizon.{rule}")
        out["horizon"][rule] = float(hours)
    for selection, scenario in (("epsilon", "base.toml"), ("softmax", "heterogeneous.toml")):
        if out[selection]:
            try:
                load_scenario(SCENARIO_DIR / scenario).with_overrides(out[selection])
            except ModelError as exc:
                raise ModelError(exc.reason, file=str(path),
                                 key=f"{selection}.{exc.key}" if exc.key else selection) from None
    return out


#: Keys of a parameter set's ``[parameters]`` record (written by
#: ``tavc results --working-set``, ``paper_checks.softmax_scale`` and
#: ``paper_checks.horizon``); the tables ``paper``, ``calibration``, ``softmax``,
#: ``horizons``, ``onsets`` and ``validation`` in it are free-form records of the procedures.
PARAMETER_RECORD_KEYS = ("name", "description", "rule", "sweep", "calibration_seed", "points",
                         "points_holding", "paper", "changed", "calibration", "softmax",
                         "procedure", "candidates_h", "candidates_softmax_h", "horizons",
                         "onsets", "validation")


def _check_record(record: Any, path: str | os.PathLike[str]) -> None:
    """The ``[parameters]`` record: a table of known keys (a typo is not a silent no-op)."""
    if not isinstance(record, Mapping):
        raise ModelError("expected a table", file=str(path), key="parameters")
    for key in record:
        if key not in PARAMETER_RECORD_KEYS:
            raise ModelError(f"unknown key; expected one of {', '.join(PARAMETER_RECORD_KEYS)}",
                             file=str(path), key=f"parameters.{key}")
    for key in ("name", "description", "rule", "sweep", "procedure"):
        if key in record and not isinstance(record[key], str):
            raise ModelError(f"expected a string, got {record[key]!r}", file=str(path),
                             key=f"parameters.{key}")


def run_seed(scenario: Any, seed: int | None) -> Any:
    """The root seed of a run: the scenario's own, or one derived from ``seed``.

    With ``seed`` (``tavc experiment --seed N``) every run gets the root
    ``SeedSequence([N, scenario.seed])``: a fresh seed set, still different per run and
    the same for a run and its frozen twin.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> run_seed(SimpleNamespace(seed=5), None), run_seed(SimpleNamespace(seed=5), 7).entropy
    (5, [7, 5])
    """
    if seed is None:
        return scenario.seed
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ModelError(f"expected a non-negative integer seed, got {seed!r}", key="seed")
    return np.random.SeedSequence([int(seed), int(scenario.seed or 0)])


def _store_tag(parameters: str, seed: int | None) -> str:
    parts = [] if parameters == "paper" else [parameters]
    if seed is not None:
        parts.append(f"seed-{seed}")
    return "-".join(parts)


def run_experiment(
    name: str,
    *,
    backend: str = "queueing",
    trials: int | None = None,
    hours: float | None = None,
    jobs: int | None = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool | TextIO = True,
    scenario_dir: str | os.PathLike[str] | None = None,
    cache: dict[tuple, list[Any]] | None = None,
    bin_h: float = 0.5,
    executor: Any = None,
    parameters: str | Mapping[str, Mapping[str, Any]] = "paper",
    seed: int | None = None,
    premade: Mapping[str, Sequence[Any]] | None = None,
    lean: bool = False,
    census: bool | None = None,
) -> ExperimentResult:
    """Run (or resume) one of the paper's experiments and analyse it.

    Parameters
    ----------
    name
        One of :func:`experiment_names`.
    trials, hours
        Overrides of the paper's trial count and of every run's trial length.
    jobs
        Worker processes (default all cores; 1: in this process).
    out
        Directory for resumable trial stores (``out/runs/<run>/``); ``None`` keeps
        everything in memory.
    cache
        A dict shared between calls in one process, so experiments that need the same
        runs (base is needed by vacancy and no-vacancy) run them once.
    executor
        A process pool to use (see :func:`runner.make_executor`); default: the
        process's shared pool of ``jobs`` workers (:func:`runner.shared_executor`), or
        none for runs short enough to be cheaper in this process (:func:`runner.run_trials`).
    parameters
        The learners' parameter set, one of :data:`PARAMETER_SETS` (see
        :func:`parameter_overrides`), or a mapping ``{"epsilon": {...}, "softmax": {...}}``
        of overrides (a calibration procedure's candidate).
    seed
        A fresh seed set for every run (:func:`run_seed`); default the scenarios' seeds.
    premade
        Logs to use instead of running some runs (run name -> one log per trial), for
        example the controls of a learning curve cut from one long run
        (:meth:`TrialLog.truncated`). They are analysed over the same windows as a run.
    lean
        Only what the claims need (distributions, performance, statistics, checks and
        learning effects): no traversal-time table, Eq. 9, policy census or performance
        over time. A learning curve analyses each horizon this way.
    census
        Whether to take the policy census of the learning runs (default: unless ``lean``).

    Notes
    -----
    Each learning run has a frozen twin (same seeds, learning rate 0): learning is told apart.

    Examples
    --------
    >>> r = run_experiment("base", trials=2, hours=0.2, jobs=1, progress=False)
    >>> r.summary.columns.tolist()
    ['run', 'state', 'mean', 'sd', 'n_trials', 'median', 'modal_trials', 'majority_trials']
    """
    spec = experiment_spec(name)
    n_trials = spec.trials if trials is None else int(trials)
    if n_trials < 2:
        raise ModelError(f"the statistics need at least 2 trials, got {n_trials}", key="trials")
    sdir = None if scenario_dir is None else Path(scenario_dir)
    parameters, overrides = _parameter_set(parameters)
    if hours is None and spec.run(spec.main).learns and overrides.get("horizon"):
        # The set's training horizon for this experiment's learners (their selection rule).
        selection = _load(spec, spec.main, {}, sdir).learner.selection
        hours = overrides["horizon"].get(selection)
    premade = {} if premade is None else dict(premade)
    cache = {} if cache is None else cache
    t0 = time.perf_counter()
    logs: dict[str, list[Any]] = {}
    windows: dict[str, tuple[float, float]] = {}
    runtimes: dict[str, float] = {}
    for run in spec.runs:
        scenario = _load(spec, run, overrides, sdir)
        windows[run] = stable_window(scenario, hours)
        role = spec.run(run).role
        if run in premade:
            logs[run], runtimes[run] = _premade(premade[run], run, n_trials), 0.0
            continue
        # Keyed by what the run is (its scenario after the set's overrides), not by the
        # set's name: controls are shared between parameter sets, and so are learning
        # runs that two sets define alike (paper-horizon at H is the paper's run at H).
        key = (run, backend, n_trials, hours, scenario_hash(scenario), seed)
        if key in cache:
            logs[run] = cache[key]
            runtimes[run] = 0.0
            continue
        dep = spec.run(run).depends_on
        starts = None if dep is None else [log.end_state for log in logs[dep]]
        learner = replace(scenario.learner, alpha=0.0) if role == "frozen" else None
        store = None if out is None else _run_store(Path(out), run, role, parameters, seed,
                                                    hours)
        t1 = time.perf_counter()
        logs[run] = run_trials(
            scenario, trials=n_trials, seed=run_seed(scenario, seed), backend=backend,
            hours=hours, starts=starts, learner=learner, jobs=jobs, out=store,
            depends_on=dep, progress=progress, label=run, executor=executor,
        )
        runtimes[run] = time.perf_counter() - t1
        cache[key] = logs[run]
    convergence = {run: {"fixed_h": w[0], "measured_h": None} for run, w in windows.items()}
    if spec.measured_convergence:
        windows, convergence = _measured_windows(spec, logs, windows)
    result = analyse(spec, logs, windows, bin_h=bin_h, lean=lean,
                     census=not lean if census is None else census)
    result.convergence = convergence
    result.runtime_s = time.perf_counter() - t0
    result.run_runtime_s = runtimes
    result.parameters, result.seed = parameters, seed
    return result


def _premade(logs: Sequence[Any], run: str, n_trials: int) -> list[Any]:
    out = list(logs)[:n_trials]
    if len(out) < n_trials:
        raise ModelError(f"premade run {run!r} has {len(out)} trials, need {n_trials}",
                         key="premade")
    return out


def _parameter_set(parameters: str | Mapping[str, Mapping[str, Any]]
                   ) -> tuple[str, dict[str, dict[str, Any]]]:
    """``(name, overrides)`` of a named parameter set, or of an ad-hoc mapping (a
    calibration procedure's candidate), which is named by its hash."""
    if isinstance(parameters, Mapping):
        overrides = {k: dict(parameters.get(k, {})) for k in ("epsilon", "softmax", "horizon")}
        name = "custom-" + hashlib.sha256(
            json.dumps(overrides, sort_keys=True).encode()).hexdigest()[:10]
        return name, overrides
    return parameters, parameter_overrides(parameters)


def _run_store(out: Path, run: str, role: str, parameters: str, seed: int | None,
               hours: float | None) -> Path:
    """Where a run's trials are stored under ``out``: ``runs/<tag>/<run>``.

    Learning runs and their twins go under their set's tag. Controls are shared between
    parameter sets (``runs/<seed tag>/``); another set run at another length (its
    horizon, or reproduce --quick's scaled one) keeps its controls in a folder named by
    that length, so no store mixes lengths.
    """
    if role in ("tavc", "frozen"):
        return out / "runs" / _store_tag(parameters, seed) / run
    control_tag = _store_tag("paper", seed)
    if hours is not None and parameters != "paper":
        control_tag = "-".join(t for t in (control_tag, f"h{hours:g}") if t)
    return out / "runs" / control_tag / run


def _measured_windows(spec: ExperimentSpec, logs: Mapping[str, list[Any]],
                      windows: Mapping[str, tuple[float, float]]
                      ) -> tuple[dict[str, tuple[float, float]], dict[str, dict[str, Any]]]:
    """Windows starting at the main run's measured convergence (every run as long as it).

    The learning run's performance decides, as in the paper; its twin and its controls
    get the same window, so the comparisons stay like for like.
    """
    from tavc_sched.simulation.analysis.convergence import CONVERGENCE_RULE, measured_convergence

    end = windows[spec.main][1]
    measured = measured_convergence(logs[spec.main], end_h=end)
    out, record = dict(windows), {}
    for run, (start, stop) in windows.items():
        same = stop == end
        out[run] = (measured, stop) if same else (start, stop)
        record[run] = {"fixed_h": start, "measured_h": measured if same else None,
                       "rule": CONVERGENCE_RULE}
    return out, record


def run_experiments(
    names: Sequence[str] | None = None,
    *,
    jobs: int | None = None,
    **options: Any,
) -> dict[str, ExperimentResult]:
    """Run several experiments (default: all) sharing runs and one worker pool.

    ``options`` are those of :func:`run_experiment`. Shared runs (``base`` for
    ``vacancy`` and ``no-vacancy``, ``vacancy`` for ``no-vacancy``, ...) run once.

    Examples
    --------
    >>> rs = run_experiments(["base", "vacancy"], trials=2, hours=0.2, jobs=1, progress=False)
    >>> list(rs), rs["vacancy"].run_runtime_s["base"]   # base was reused
    (['base', 'vacancy'], 0.0)
    """
    names = experiment_names() if names is None else list(names)
    cache = options.pop("cache", None)
    cache = {} if cache is None else cache
    executor = None if jobs == 1 else shared_executor(jobs)
    return {
        name: run_experiment(name, jobs=jobs, cache=cache, executor=executor, **options)
        for name in names
    }


# --------------------------------------------------------------------------------------
# Analysis


def analyse(
    spec: ExperimentSpec,
    logs: Mapping[str, list[Any]],
    windows: Mapping[str, tuple[float, float]],
    *,
    bin_h: float = 0.5,
    lean: bool = False,
    census: bool | None = None,
) -> ExperimentResult:
    """Tables, statistics and claims of an experiment from its runs' logs.

    ``lean`` leaves out what no claim needs (see :func:`run_experiment`); ``census``
    (default: unless ``lean``) takes the policy census of the learning runs.
    """
    dists, summaries, perfs, travs, eq9 = {}, [], [], [], []
    for run, run_logs in logs.items():
        m = _run_metrics(run_logs, windows[run], lean=lean)
        if not lean:
            travs.append(m["traversal_times"].assign(run=run))
            eq9.append(m["eq9"].assign(run=run))
        dists[run] = m["distribution"].copy()
        s = m["summary"].copy()
        s.insert(0, "run", run)
        summaries.append(s)
        p = m["performance"].copy()
        p.insert(0, "run", run)
        perfs.append(p)
    by = metrics.state_space(logs[spec.main][0]).by
    state_time = pd.concat([d.assign(run=r) for r, d in dists.items()], ignore_index=True)
    state_time = state_time[["run", "trial", "state", "time_s", "share_pct"]]
    state_time.attrs["by"] = by
    summary = pd.concat(summaries, ignore_index=True)
    performance = pd.concat(perfs, ignore_index=True)
    baseline = _baseline(logs[spec.main][0], by).reset_index()

    pot = []
    for label, chain in ([] if lean else _lines_with_twins(spec)):
        offset = 0.0
        for run in chain:
            frame = _memo(("performance_over_time", bin_h, windows[run][1], offset), logs[run],
                          lambda run=run, offset=offset: metrics.performance_over_time(
                              logs[run], bin_h=bin_h, end_h=windows[run][1],
                              offset_h=offset)).copy()
            frame.insert(0, "run", run)
            frame.insert(0, "line", label)
            pot.append(frame)
            offset += windows[run][1]
    performance_over_time = (pd.concat(pot, ignore_index=True) if pot else pd.DataFrame(
        columns=["line", "run", "trial", "bin_start_h", "bin_end_h", "value_per_hour"]))

    effects = learning_effects(spec, dists, performance, logs)
    statistics, checks = _claims(spec, dists, performance, baseline, logs, windows, effects)
    traversal_times = _run_first(pd.concat(travs, ignore_index=True)) if travs else pd.DataFrame()
    eq9_table = _run_first(pd.concat(eq9, ignore_index=True)) if eq9 else pd.DataFrame()
    take_census = not lean if census is None else census
    census = {run: _census(spec, run, logs, windows) for run in logs
              if spec.run(run).learns} if take_census else {}
    return ExperimentResult(spec, dict(logs), dict(windows), state_time, summary, baseline,
                            performance, performance_over_time, statistics, checks,
                            traversal_times, eq9_table, learning_effect=effects, census=census)


def _census(spec: ExperimentSpec, run: str, logs: Mapping[str, list[Any]],
            windows: Mapping[str, tuple[float, float]]) -> pd.DataFrame:
    """The policy census of a learning run at the experiment's census hours and at its
    end, against the tables its chain started from."""
    first = run
    while spec.run(first).depends_on is not None and spec.run(first).depends_on in logs:
        first = spec.run(first).depends_on
    end = windows[run][1]
    times = sorted({t for t in spec.census_hours if t <= end} | {end})
    return _memo(("census", tuple(times)), logs[run], lambda: policies.policy_census(
        logs[run], times, initial=logs[first]), logs[first]).copy()


#: Per-run analysis already done in this process (see :func:`_memo`), held by the first
#: log of a run so that it goes when the run's logs go.
#: ``id(first log) -> (weak reference to it, {key: (weak references to the logs, value)})``
#: (trial logs are dataclasses, unhashable, so no WeakKeyDictionary).
_MEMO: dict[int, tuple[Any, dict[tuple, Any]]] = {}


def _forget(ref: Any, key: int) -> None:
    if key in _MEMO and _MEMO[key][0] is ref:
        del _MEMO[key]


def _memo(what: tuple, run_logs: Sequence[Any], compute: Any, *more: Sequence[Any]) -> Any:
    """``compute()`` once per run's logs (the same log objects, in order) and ``what``.

    The experiments of one process share runs (``base`` is analysed by ``base``,
    ``vacancy`` and ``no-vacancy``; the controls by every parameter set), and every
    per-run metric depends only on the run's logs and window, so each is computed once.
    An entry is found by the identities of the logs (checked through weak references,
    so an id reused by a new log never matches) and dropped with the run's first log;
    callers copy a frame before changing it.

    Examples
    --------
    >>> from tavc_sched.simulation.trial.log import TrialLog
    >>> logs = [TrialLog.empty()]
    >>> _memo(("x",), logs, lambda: 1), _memo(("x",), logs, lambda: 2)
    (1, 1)
    >>> _memo(("x",), [TrialLog.empty()], lambda: 3)   # other logs
    3
    """
    every = [log for group in (run_logs, *more) for log in group]
    if not every:
        return compute()
    first = every[0]
    slot = _MEMO.get(id(first))
    if slot is None or slot[0]() is not first:
        try:
            first_id = id(first)
            ref = weakref.ref(first, lambda r: _forget(r, first_id))
        except TypeError:  # a log that takes no weak reference: no memo
            return compute()
        slot = _MEMO[id(first)] = (ref, {})
    entries = slot[1]
    key = (*what, tuple(len(group) for group in (run_logs, *more)), tuple(map(id, every)))
    hit = entries.get(key)
    if hit is not None and all(ref() is log for ref, log in zip(hit[0], every, strict=True)):
        return hit[1]
    value = compute()
    try:
        entries[key] = ([weakref.ref(log) for log in every], value)
    except TypeError:
        pass
    return value


def _run_metrics(run_logs: Sequence[Any], window: tuple[float, float], *,
                 lean: bool = False) -> dict[str, pd.DataFrame]:
    """The per-run frames of :func:`analyse` over the run's stable ``window`` (memoised).

    ``lean``: only the distribution, its summary and the performance.
    """
    a, b = window

    def core() -> dict[str, pd.DataFrame]:
        dist = metrics.state_time_distribution(run_logs, start_h=a, end_h=b)
        return {
            "distribution": dist,
            "summary": metrics.summarize_state_time(dist),
            "performance": metrics.performance(run_logs, start_h=a, end_h=b),
        }

    frames = _memo(("run", float(a), float(b)), run_logs, core)
    if lean:
        return frames
    extra = _memo(("run-extra", float(a), float(b)), run_logs, lambda: {
        "traversal_times": metrics.traversal_time_summary(run_logs, start_h=a, end_h=b),
        "eq9": metrics.eq9_check(run_logs, start_h=a, end_h=b),
    })
    return {**frames, **extra}


def _lines_with_twins(spec: ExperimentSpec) -> list[tuple[str, tuple[str, ...]]]:
    """The figure lines, plus a frozen line beside every all-learning TAVC line."""
    lines = list(spec.lines)
    for label, chain in spec.lines:
        if label == "TAVC" and all(spec.run(r).learns for r in chain):
            lines.append(("Frozen (α = 0)", tuple(frozen_name(r) for r in chain)))
    return lines


def _run_first(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[["run", *[c for c in frame.columns if c != "run"]]]


def _baseline(log: Any, by: str) -> pd.Series:
    robots = log.robots
    present = robots[robots["removed_s"].isna()] if "removed_s" in robots else robots
    if by == "group":
        space = metrics.state_space(log)
        sizes = [int((present["group"] == g).sum()) for g in space.groups]
        return metrics.group_binomial_baseline(sizes)
    return metrics.binomial_baseline(len(present), metrics._n_circuits(log))


def _perf(performance: pd.DataFrame, run: str) -> np.ndarray:
    return performance.loc[performance["run"] == run, "value_per_hour"].to_numpy(float)


def _share(dist: pd.DataFrame, state: str) -> np.ndarray:
    wide = dist.pivot(index="trial", columns="state", values="share_pct")
    return wide[state].to_numpy(float) if state in wide.columns else np.zeros(len(wide))


#: The per-state comparisons of a learning run with its frozen twin in ``statistics``:
#: claim text -> alternative (one-sided, learning against frozen).
TWIN_STATE_TESTS = {"state shares: main > frozen twin (paired)": "greater",
                    "state shares: main < frozen twin (paired)": "less"}


#: What a claim about the learners needs besides the paper's criterion (the report
#: states it before the numbers): the learning run differs from its frozen twin in the
#: claimed direction, tested over the pairs (trial i and its twin) at 90 %.
LEARNING_CRITERION = ("and learning > frozen twin (same seeds, α = 0), Wilcoxon signed-rank "
                      "over the trial pairs, one-sided, 90 %")

#: What "modal" means in a claim: the predicted state's share beats the runner-up's
#: within trials, significantly (a mean that merely comes out on top is not enough).
MODAL_CRITERION = ("predicted state above the runner-up state, Wilcoxon signed-rank over "
                   "trials (within-trial differences), one-sided, 90 %")


def _effect_text(effect: Mapping[str, Any], unit: str = " %") -> str:
    return (f"learning {effect['learning_mean']:.4g}{unit} vs frozen "
            f"{effect['frozen_mean']:.4g}{unit}, {stats.p_text(effect['p'])}, "
            f"{effect['n_positive']} of {effect['n_nonzero']} differing pairs higher")


def _modal_text(m: Mapping[str, Any]) -> str:
    if m["runner_up"] is None:
        return f"{m['state']} is the only state"
    return (f"{m['state']} {m['mean']:.4g} % vs runner-up {m['runner_up']} "
            f"{m['runner_up_mean']:.4g} %, "
            + stats.p_text(m["p"], names=(m["state"], m["runner_up"])))


def learning_effects(spec: ExperimentSpec, dists: Mapping[str, pd.DataFrame],
                     performance: pd.DataFrame, logs: Mapping[str, list[Any]]
                     ) -> dict[str, dict[str, Any]]:
    """Learning effects of the main run: its predicted state's share and its performance.

    Each is :func:`stats.learning_effect` of the main run against its frozen twin
    (one-sided: learning above frozen). Empty when the main run does not learn. A
    ``group_gap`` claim of groups ``(a, b)`` adds ``a_minus_b_gap``: the per-trial gap
    of :func:`_trial_gaps`.
    """
    main = spec.main
    if not spec.run(main).learns:
        return {}
    twin = frozen_name(main)
    out: dict[str, dict[str, Any]] = {}
    # (learning_effects is also what tavc experiment --json reports as learning_effect.)
    if spec.predicted is not None:
        out["predicted_share"] = {"state": spec.predicted, **stats.learning_effect(
            _share(dists[main], spec.predicted), _share(dists[twin], spec.predicted))}
    out["performance"] = stats.learning_effect(_perf(performance, main), _perf(performance, twin))
    for claim in spec.claims:
        if claim.kind == "group_gap" and claim.groups is not None:
            gap = _trial_gaps(logs[main], claim.groups), _trial_gaps(logs[twin], claim.groups)
            if all(len(g) >= 2 for g in gap):
                out[_gap_effect(claim.groups)] = stats.learning_effect(*gap)
    return out


def _gap_effect(groups: Sequence[str]) -> str:
    return f"{groups[0]}_minus_{groups[1]}_gap"


def _trial_gaps(logs: Sequence[Any], groups: Sequence[str]) -> np.ndarray:
    """Per trial: group ``a``'s mean Q(high) - Q(low) minus group ``b``'s (§6.2 compares
    fast robots with slow ones).

    Circuit-state rows only (the initial-state row is used once per robot); empty
    unless the trials have both groups.
    """
    # What metrics.q_summary([log], states="circuits") gives per log, for every log at
    # once: the same per-robot gaps (metrics.q_per_robot), averaged per trial and group.
    a, b = groups
    if not logs:
        return np.asarray([])
    first = logs[0].robots
    if "group" not in first.columns or not {a, b} <= set(first["group"].dropna()):
        return np.array([])  # (the first log's summary has no rows of the two groups)
    _, diff = metrics.q_per_robot(logs, states="circuits")
    if diff.empty:
        return np.array([])
    present = set(zip(diff.index.get_level_values("group"), diff.index.get_level_values("trial"),
                      strict=True))
    gaps = []
    for trial in range(len(logs)):
        if not {(a, trial), (b, trial)} <= present:
            return np.array([])
        gaps.append(float(diff.loc[(a, trial)].mean() - diff.loc[(b, trial)].mean()))
    return np.asarray(gaps)


@dataclass
class _Judged:
    """What an experiment's claims are judged on, and the rows they add: the tests
    (``statistics``) and the verdicts (``checks``)."""

    spec: ExperimentSpec
    dists: Mapping[str, pd.DataFrame]
    performance: pd.DataFrame
    baseline: pd.DataFrame
    logs: Mapping[str, list[Any]]
    windows: Mapping[str, tuple[float, float]]
    effects: Mapping[str, dict[str, Any]]
    rows: list[pd.DataFrame] = field(default_factory=list)
    checks: list[dict[str, Any]] = field(default_factory=list)
    #: The standard tests every claim may use (:func:`_standard_tests`).
    standard: dict[str, pd.DataFrame] = field(default_factory=dict)

    def add(self, claim: str, frame: pd.DataFrame) -> pd.DataFrame:
        frame = frame.copy()
        frame.insert(0, "claim", claim)
        self.rows.append(frame)
        return frame

    def check(self, claim: str, expected: str, observed: str, holds: bool,
              effect: Mapping[str, Any] | None = None, unit: str = " %",
              p: float | None = None, state: str | None = None) -> None:
        # A claim about the learners needs its learning effect too (LEARNING_CRITERION).
        # ``p`` is the criterion's one-sided p where it is a test, ``effect_p`` the
        # learning effect's: a selection over many claims corrects them (Holm).
        # ``state`` names the state a claim about one state tested (None: no one state).
        row = {"claim": claim, "state": state, "expected": expected, "observed": observed,
               "paper_criterion": bool(holds), "learning_effect": None, "holds": bool(holds),
               "p": None if p is None or not np.isfinite(p) else float(p), "effect_p": None,
               "effect": None}
        if effect is not None:
            row["expected"] = f"{expected}; {LEARNING_CRITERION}"
            row["observed"] = f"{observed}; {_effect_text(effect, unit)}"
            row["learning_effect"] = bool(effect["significant"])
            row["holds"] = bool(holds) and bool(effect["significant"])
            row["effect_p"] = effect["p"]
            row["effect"] = next((k for k, v in self.effects.items() if v is effect), None)
        self.checks.append(row)

    def perf(self, run: str) -> np.ndarray:
        return _perf(self.performance, run)


def _standard_tests(j: _Judged) -> None:
    """The tests of every experiment, whichever claims it makes: states and performance
    against the control, against the frozen twin (paired, per state), the modal state
    against every other, and the control against the binomial baseline."""
    main, control = j.spec.main, j.spec.control
    d_main, d_ctrl = j.dists[main], j.dists[control]
    j.add("state shares: main vs random (Student)",
          stats.compare_states(d_main, d_ctrl, names=(main, control)))
    if j.spec.run(main).learns:
        # Trial i and its twin are a pair: per state, the paired test in each direction.
        for claim, alternative in TWIN_STATE_TESTS.items():
            j.add(claim, stats.compare_states_paired(d_main, j.dists[frozen_name(main)],
                                                     names=(main, frozen_name(main)),
                                                     alternative=alternative))
    # The predicted state against each other state: the claim names that state, so the
    # test is of that state, not of whichever state has the largest mean.
    j.standard["modal"] = j.add(f"{j.spec.predicted} above every other state (paired)",
                                stats.modal_state_test(d_main, state=j.spec.predicted,
                                                       name=main))
    j.standard["baseline"] = j.add(
        "random vs binomial (one-sample)",
        stats.compare_to_baseline(d_ctrl, j.baseline.set_index("state")["binomial_pct"],
                                  name=control))
    j.standard["performance"] = j.add("performance: main > random (Student)",
                                      stats.two_sample_test(j.perf(main), j.perf(control),
                                                            alternative="greater",
                                                            names=(main, control)))
    j.add("performance: main > random (Welch)", stats.two_sample_test(
        j.perf(main), j.perf(control), equal_var=False, alternative="greater",
        names=(main, control)))


def _judge_modal(j: _Judged, c: ClaimSpec) -> None:
    predicted = j.spec.predicted
    margin = stats.modal_margin(j.dists[j.spec.main], predicted)
    modal = metrics.modal_state(metrics.summarize_state_time(j.dists[j.spec.main]))
    j.check(c.claim or "modal state", f"{predicted}; {MODAL_CRITERION}",
            f"largest mean {modal}; {_modal_text(margin)}", margin["holds"],
            j.effects.get("predicted_share"), p=margin["p"] if margin["largest"] else 1.0,
            state=predicted)


def _judge_share_above_control(j: _Judged, c: ClaimSpec) -> None:
    main, control, predicted = j.spec.main, j.spec.control, j.spec.predicted
    t = j.add(c.statistic or f"{predicted}: main > random (Student)", stats.two_sample_test(
        _share(j.dists[main], predicted), _share(j.dists[control], predicted),
        alternative="greater", names=(main, control), state=predicted))
    j.check(c.claim or f"{predicted} share above random (90 %)", "p < 0.10",
            f"p = {t['p'].iloc[0]:.3g}", bool(t["significant"].iloc[0]),
            j.effects.get("predicted_share"), p=float(t["p"].iloc[0]), state=predicted)


def _judge_modal_above_all(j: _Judged, c: ClaimSpec) -> None:
    predicted = j.spec.predicted
    modal_rows = j.standard["modal"]
    n_sig = int(modal_rows["significant"].sum())
    modal = metrics.modal_state(metrics.summarize_state_time(j.dists[j.spec.main]))
    below = modal_rows.loc[~modal_rows["significant"], "state"].astype(str).tolist()
    observed = f"above {n_sig} of {len(modal_rows)}; largest mean {modal}"
    if below:
        observed += f"; not above {', '.join(below[:3])}" + (" ..." if len(below) > 3 else "")
    # Every comparison must hold, so the claim's p is the largest of them.
    j.check(c.claim or f"{predicted} significantly above every other state",
            f"{predicted} above each of the {len(modal_rows)} other states (paired, 90 %)",
            observed, n_sig == len(modal_rows), j.effects.get("predicted_share"),
            p=float(modal_rows["p"].max()) if len(modal_rows) else None, state=predicted)


def _judge_performance_above_control(j: _Judged, c: ClaimSpec) -> None:
    t = j.standard["performance"]
    j.check(c.claim or "performance above random (90 %)", "p < 0.10",
            f"{t['mean_a'].iloc[0]:.0f} vs {t['mean_b'].iloc[0]:.0f} value/h, "
            f"p = {t['p'].iloc[0]:.3g}", bool(t["significant"].iloc[0]),
            j.effects.get("performance"), unit=" value/h", p=float(t["p"].iloc[0]))


def _judge_control_matches_baseline(j: _Judged, c: ClaimSpec) -> None:
    ctrl_mean = metrics.summarize_state_time(j.dists[j.spec.control]).set_index("state")["mean"]
    tv = metrics.total_variation(ctrl_mean.to_dict(),
                                 j.baseline.set_index("state")["binomial_pct"].to_dict())
    base_rows = j.standard["baseline"]
    n_diff = int(base_rows["significant"].sum())
    j.check(c.claim or "random matches the binomial baseline",
            f"total-variation distance < {c.tv_below:g} points",
            f"TV = {tv:.2f} points; {n_diff} of {len(base_rows)} states differ at 90 %",
            tv < c.tv_below)


def _judge_breakdown_removed(j: _Judged, c: ClaimSpec) -> None:
    for run in j.logs:
        if j.spec.run(run).depends_on is None:
            continue
        removed = [int(log.robots["removed_s"].notna().sum()) for log in j.logs[run]]
        missed = sum(1 for n in removed if n == 0)
        j.check(f"breakdown removed a robot in every trial of {run}", "0 trials without removal",
                f"{missed} of {len(removed)} trials without removal", missed == 0)


def _judge_performance_above(j: _Judged, c: ClaimSpec) -> None:
    main, other = j.spec.main, c.against
    t = j.add(c.statistic or f"performance: {main} > {other} (Student)", stats.two_sample_test(
        j.perf(main), j.perf(other), alternative="greater", names=(main, other)))
    j.check(c.claim or f"performance above {other} (90 %)", "p < 0.10",
            f"{t['mean_a'].iloc[0]:.0f} vs {t['mean_b'].iloc[0]:.0f} value/h, "
            f"p = {t['p'].iloc[0]:.3g}", bool(t["significant"].iloc[0]),
            j.effects.get("performance"), unit=" value/h", p=float(t["p"].iloc[0]))


def _judge_performance_drop(j: _Judged, c: ClaimSpec) -> None:
    main, ref = j.spec.main, c.reference
    drop = _period_perf(j.logs[main], 0.0, j.windows[main][0])
    t = j.add(c.statistic or f"performance drop: {main} convergence < {ref} stable (Student)",
              stats.two_sample_test(drop, j.perf(ref), alternative="less",
                                    names=(f"{main}-convergence", ref)))
    j.check(c.claim or "performance drops after the breakdown", "p < 0.10",
            f"{t['mean_a'].iloc[0]:.0f} vs {t['mean_b'].iloc[0]:.0f} value/h",
            bool(t["significant"].iloc[0]))


def _judge_states_not_different(j: _Judged, c: ClaimSpec) -> None:
    main, other = j.spec.main, c.against
    t = j.add(c.statistic or f"state shares: {main} vs {other} (Student)",
              stats.compare_states(j.dists[main], j.dists[other], names=(main, other)))
    n_sig = int(t["significant"].sum())
    j.check(c.claim or f"state distribution not different from {other}",
            "0 states differ at 90 %", f"{n_sig} of {len(t)} states differ", n_sig == 0,
            state="every state")


def _judge_performance_not_different(j: _Judged, c: ClaimSpec) -> None:
    main, other = j.spec.main, c.against
    t = j.add(c.statistic or f"performance: {main} vs {other} (Student)",
              stats.two_sample_test(j.perf(main), j.perf(other), names=(main, other)))
    j.check(c.claim or f"performance not different from {other}", "p >= 0.10",
            f"p = {t['p'].iloc[0]:.3g}", not bool(t["significant"].iloc[0]))


def _judge_performance_stable(j: _Judged, c: ClaimSpec) -> None:
    main = j.spec.main
    conv = _period_perf(j.logs[main], 0.0, j.windows[main][0])
    t = j.add(c.statistic or f"performance: {main} convergence vs stable (paired)",
              stats.paired_test(conv, j.perf(main), names=("convergence", "stable")))
    j.check(c.claim or "performance same in convergence and stable periods", "p >= 0.10",
            f"p = {t['p'].iloc[0]:.3g}", not bool(t["significant"].iloc[0]))


def _judge_group_gap(j: _Judged, c: ClaimSpec) -> None:
    a, b = c.groups
    gaps = _trial_gaps(j.logs[j.spec.main], c.groups)
    if not len(gaps):
        return
    # Per trial, group a's mean Q(high) - Q(low) minus group b's: the two groups of a
    # trial share its history, so the trials are the pairs (signed-rank, one-sided: a > b).
    w = stats.signed_rank_test(gaps, alternative="greater")
    q = metrics.q_summary(j.logs[j.spec.main], states="circuits")
    gap = q[q["action"] == "high-minus-rest"].set_index("group")["q_mean"]
    j.check(c.claim or f"{a} robots value the high-value task more than {b} robots",
            f"Q(high) - Q(low) over the circuit states: {a} > {b}, paired over trials, "
            "one-sided p < 0.10",
            f"{a} {gap.get(a, float('nan')):.4g}, {b} {gap.get(b, float('nan')):.4g}; "
            f"{w['n_positive']} of {w['n_nonzero']} trials {a} larger, "
            f"{stats.p_text(w['p'], names=(a, b))}", bool(w["p"] < stats.ALPHA),
            j.effects.get(_gap_effect(c.groups)), unit="", p=float(w["p"]))


def _judge_largest_relative_increase(j: _Judged, c: ClaimSpec) -> None:
    predicted = j.spec.predicted
    main = metrics.summarize_state_time(j.dists[j.spec.main])
    control = metrics.summarize_state_time(j.dists[j.spec.control])
    best, value = largest_relative_increase(main, control)
    diff = _differences(main, control).set_index("state")["relative"]
    ours = float(diff.get(predicted, float("nan")))
    j.check(c.claim or f"{predicted} has the largest relative increase over random",
            f"{predicted} largest (mu_a - mu_r) / mu_r of the {len(diff)} states",
            f"{predicted} {ours:+.2f}; largest {best} {value:+.2f}",
            best == predicted, j.effects.get("predicted_share"), state=predicted)


#: How each claim kind of :data:`experiment_spec.CLAIM_KINDS` is judged.
_JUDGES = {
    "modal": _judge_modal,
    "share_above_control": _judge_share_above_control,
    "modal_above_all": _judge_modal_above_all,
    "largest_relative_increase": _judge_largest_relative_increase,
    "performance_above_control": _judge_performance_above_control,
    "control_matches_baseline": _judge_control_matches_baseline,
    "breakdown_removed": _judge_breakdown_removed,
    "performance_above": _judge_performance_above,
    "performance_drop": _judge_performance_drop,
    "states_not_different": _judge_states_not_different,
    "performance_not_different": _judge_performance_not_different,
    "performance_stable": _judge_performance_stable,
    "group_gap": _judge_group_gap,
}


def _claims(spec: ExperimentSpec, dists: Mapping[str, pd.DataFrame], performance: pd.DataFrame,
            baseline: pd.DataFrame, logs: Mapping[str, list[Any]],
            windows: Mapping[str, tuple[float, float]], effects: Mapping[str, dict[str, Any]]
            ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(statistics, checks)``: the standard tests, then each claim of the spec in order."""
    judged = _Judged(spec, dists, performance, baseline, logs, windows, effects)
    _standard_tests(judged)
    for i, claim in enumerate(spec.claims):
        before = len(judged.checks)
        _JUDGES[claim.kind](judged, claim)
        # Which claim of the file each row judges: what the paper's own figures are
        # judged against (experiments.published) and what a report groups by.
        for row in judged.checks[before:]:
            row.update(kind=claim.kind, claim_index=i)
    return pd.concat(judged.rows, ignore_index=True), pd.DataFrame(judged.checks)


def largest_relative_increase(main: pd.DataFrame, control: pd.DataFrame) -> tuple[str, float]:
    """The state with the largest ``(mu_a - mu_r) / mu_r`` (Fig. 9 b) and that value.

    Examples
    --------
    >>> import pandas as pd
    >>> a = pd.DataFrame({"state": ["0:1", "1:0"], "mean": [40.0, 60.0], "sd": [1.0, 1.0]})
    >>> r = pd.DataFrame({"state": ["0:1", "1:0"], "mean": [50.0, 50.0], "sd": [1.0, 1.0]})
    >>> largest_relative_increase(a, r)
    ('1:0', 0.2)
    """
    diff = _differences(main, control)
    i = diff["relative"].idxmax()
    return str(diff.loc[i, "state"]), float(diff.loc[i, "relative"])


def _period_perf(logs: Sequence[Any], start_h: float, end_h: float) -> np.ndarray:
    return metrics.performance(logs, start_h=start_h, end_h=end_h)["value_per_hour"].to_numpy()


def _differences(a: pd.DataFrame, r: pd.DataFrame) -> pd.DataFrame:
    """Fig. 9: ``mu_a - mu_r`` and ``(mu_a - mu_r) / mu_r`` per state."""
    m = a.set_index("state")["mean"].to_frame("mean_a").join(
        r.set_index("state")["mean"].rename("mean_r"), how="outer").fillna(0.0)
    m["difference"] = m["mean_a"] - m["mean_r"]
    with np.errstate(divide="ignore", invalid="ignore"):
        m["relative"] = np.where(m["mean_r"] > 0, m["difference"] / m["mean_r"], np.nan)
    return m.reindex(list(a["state"])).reset_index()


# --------------------------------------------------------------------------------------
# Figures


def state_time_figure(
    summaries: Mapping[str, pd.DataFrame],
    *,
    baseline: pd.Series | None = None,
    title: str = "",
    paper: Mapping[str, float] | None = None,
) -> Any:
    """Grouped bars of mean state shares with s.d. error bars (the paper's Figs. 4, 6).

    ``summaries`` maps a legend label to a frame with ``state, mean, sd``; ``baseline``
    and ``paper`` (state -> percent: Eq. 12/13 and the paper's TAVC means) are drawn as
    markers. Error bars stop at 0 % (a share cannot be negative).

    Examples
    --------
    >>> import pandas as pd
    >>> s = pd.DataFrame({"state": ["0:1", "1:0"], "mean": [40.0, 60.0], "sd": [5.0, 5.0]})
    >>> fig = state_time_figure({"TAVC": s})
    >>> len(fig.axes)
    1
    """
    plt = pyplot()
    states: list[str] = []
    for s in summaries.values():
        states.extend(x for x in s["state"] if x not in states)
    x = np.arange(len(states))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * len(states) + 3), 4))
    width = 0.8 / max(1, len(summaries))
    for i, (label, s) in enumerate(summaries.items()):
        s = s.set_index("state").reindex(states)
        mean, sd = s["mean"].fillna(0.0).to_numpy(), s["sd"].fillna(0.0).to_numpy()
        ax.bar(x + (i - (len(summaries) - 1) / 2) * width, mean, width,
               yerr=[np.minimum(sd, mean), sd], capsize=3, label=label)
    if baseline is not None:
        ax.plot(x, [baseline.get(s, np.nan) for s in states], "k_", markersize=14,
                label="Binomial (Eq. 12/13)")
    if paper is not None:
        ax.plot(x, [paper.get(s, np.nan) for s in states], "rx", markersize=8,
                label="Paper (TAVC mean)")
    ax.set_xticks(x, states, rotation=45 if len(states) > 8 else 0)
    ax.set_xlabel("state")
    ax.set_ylabel("time in state (% of stable period)")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    return fig


def performance_figure(
    performance_over_time: pd.DataFrame, *, title: str = "", breaks_h: Sequence[float] = ()
) -> Any:
    """Mean value-weighted delivery frequency over time per line (Figs. 5, 7, 8).

    TAVC is drawn thick and solid, random dashed, hand-coded thin (as in the paper);
    ``breaks_h`` marks breakdowns with vertical dotted lines.

    Examples
    --------
    >>> import pandas as pd
    >>> p = pd.DataFrame({"line": "TAVC", "run": "base", "trial": [0, 0],
    ...                   "bin_start_h": [0.0, 1.0], "bin_end_h": [1.0, 2.0],
    ...                   "value_per_hour": [100.0, 120.0]})
    >>> len(performance_figure(p).axes[0].lines)
    1
    """
    plt = pyplot()
    styles = {"TAVC": {"lw": 2.5, "ls": "-"}, "Random": {"lw": 1.5, "ls": "--"},
              "Hand-coded": {"lw": 1.0, "ls": "-"}}
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, frame in performance_over_time.groupby("line", sort=False):
        mean = frame.groupby("bin_start_h")["value_per_hour"].mean()
        ax.plot(mean.index, mean.to_numpy(), label=label, color="k" if label == "TAVC" else None,
                **styles.get(str(label), {}))
    for b in breaks_h:
        ax.axvline(b, color="grey", ls=":", lw=1)
    ax.set_xlabel("time (h)")
    ax.set_ylabel("performance (value-weighted deliveries per hour)")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    return fig


def difference_figure(main: pd.DataFrame, control: pd.DataFrame, *, title: str = "") -> Any:
    """Fig. 9: a) ``mu_a - mu_r`` and b) ``(mu_a - mu_r) / mu_r`` per state.

    Examples
    --------
    >>> import pandas as pd
    >>> a = pd.DataFrame({"state": ["0:1", "1:0"], "mean": [40.0, 60.0], "sd": [1.0, 1.0]})
    >>> r = pd.DataFrame({"state": ["0:1", "1:0"], "mean": [50.0, 50.0], "sd": [1.0, 1.0]})
    >>> len(difference_figure(a, r).axes)
    2
    """
    plt = pyplot()
    d = _differences(main, control)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    x = np.arange(len(d))
    ax1.bar(x, d["difference"])
    ax1.set_title("a) difference (percentage points)")
    ax2.bar(x, d["relative"].fillna(0.0))
    ax2.set_title("b) relative difference")
    for ax in (ax1, ax2):
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(x, d["state"], rotation=90)
        ax.set_xlabel("state")
    fig.suptitle(title)
    fig.tight_layout()
    return fig

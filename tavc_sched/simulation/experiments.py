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

import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched.simulation import metrics, stats
from tavc_sched.simulation.runner import make_executor, run_trials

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
SCENARIO_DIR = Path(__file__).resolve().parents[1] / "models" / "scenarios"


@dataclass(frozen=True)
class RunSpec:
    """One run: a scenario file, its role, and the run whose end states it continues.

    Examples
    --------
    >>> RunSpec("vacancy", "vacancy.toml", "tavc", depends_on="base").depends_on
    'base'
    """

    name: str
    scenario: str
    role: str
    depends_on: str | None = None

    def __post_init__(self) -> None:
        if self.role not in ("tavc", "random", "hand-coded"):
            raise ModelError(f"unknown run role {self.role!r}", key=f"runs.{self.name}.role")


@dataclass(frozen=True)
class ExperimentSpec:
    """A named experiment: runs, the main run and its random control, figure lines.

    ``lines`` maps a legend label to a chain of runs drawn one after the other in the
    performance figure (``("base", "vacancy")``: the base trial, then its continuation).
    """

    name: str
    title: str
    trials: int
    main: str
    control: str
    lines: tuple[tuple[str, tuple[str, ...]], ...]
    extra: tuple[str, ...] = ()
    paper: str = ""

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ModelError(f"an experiment needs at least one trial, got {self.trials}")
        for run in self.runs:
            if run not in RUNS:
                raise ModelError(f"experiment {self.name!r} names an unknown run {run!r}")

    @property
    def runs(self) -> tuple[str, ...]:
        """Every run needed, dependencies first."""
        wanted = [self.main, self.control, *self.extra]
        for _, chain in self.lines:
            wanted.extend(chain)
        order: list[str] = []

        def visit(name: str) -> None:
            dep = RUNS[name].depends_on if name in RUNS else None
            if dep is not None:
                visit(dep)
            if name not in order:
                order.append(name)

        for name in wanted:
            visit(name)
        return tuple(order)


#: Every run of the paper's experiments.
RUNS: dict[str, RunSpec] = {
    r.name: r
    for r in (
        RunSpec("base", "base.toml", "tavc"),
        RunSpec("base-random", "base_random.toml", "random"),
        RunSpec("vacancy", "vacancy.toml", "tavc", "base"),
        RunSpec("vacancy-random", "vacancy_random.toml", "random", "base-random"),
        RunSpec("no-vacancy", "no_vacancy.toml", "tavc", "base"),
        RunSpec("no-vacancy-random", "no_vacancy_random.toml", "random", "base-random"),
        RunSpec("hand-coded", "hand_coded.toml", "hand-coded"),
        RunSpec("hand-coded-breakdown", "hand_coded_breakdown.toml", "hand-coded", "hand-coded"),
        RunSpec("heterogeneous", "heterogeneous.toml", "tavc"),
        RunSpec("heterogeneous-random", "heterogeneous_random.toml", "random"),
    )
}

#: The paper's experiments with the paper's trial counts.
EXPERIMENTS: dict[str, ExperimentSpec] = {
    e.name: e
    for e in (
        ExperimentSpec(
            "base", "Base distribution: six robots", 20, "base", "base-random",
            (("TAVC", ("base",)), ("Random", ("base-random",))),
            paper="Table 1, Figs. 4-5",
        ),
        ExperimentSpec(
            "vacancy", "Filling a vacancy: high-circuit breakdown", 20, "vacancy",
            "vacancy-random",
            (("TAVC", ("base", "vacancy")), ("Random", ("base-random", "vacancy-random")),
             ("Hand-coded", ("hand-coded", "hand-coded-breakdown"))),
            paper="Table 2, Figs. 6-7",
        ),
        ExperimentSpec(
            "no-vacancy", "Breakdown without vacancy: low-circuit breakdown", 20, "no-vacancy",
            "no-vacancy-random",
            (("TAVC", ("base", "no-vacancy")),
             ("Random", ("base-random", "no-vacancy-random"))),
            extra=("vacancy",),
            paper="Table 3, Fig. 8",
        ),
        ExperimentSpec(
            "hand-coded", "Hand-coded 3:3 allocation and a high-circuit breakdown", 20,
            "hand-coded-breakdown", "vacancy-random",
            (("Hand-coded", ("hand-coded", "hand-coded-breakdown")),
             ("Random", ("base-random", "vacancy-random"))),
            paper="Fig. 7 (thin line)",
        ),
        ExperimentSpec(
            "heterogeneous", "Heterogeneous robots: 3 fast + 3 slow, softmax", 15,
            "heterogeneous", "heterogeneous-random",
            (("TAVC", ("heterogeneous",)), ("Random", ("heterogeneous-random",))),
            paper="Table 4, Fig. 9",
        ),
    )
}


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

    Returns a dict with ``state_time_distribution`` (state -> ``{"mean", "sd"}`` in
    percent over trials), ``modal_state``, ``performance`` (``{"mean", "sd"}`` value
    per hour in the window), ``traversals`` (mean traversals per trial over the whole
    trial), ``trials`` and ``window_hours``.
    """
    start_h, end_h = window
    dist = metrics.state_time_distribution(logs, start_h=start_h, end_h=end_h)
    summary = metrics.summarize_state_time(dist)
    perf = metrics.performance(logs, start_h=start_h, end_h=end_h)["value_per_hour"]
    return _summary_json(logs, window, summary, perf)


def _summary_json(logs: Sequence[Any], window: tuple[float, float], summary: pd.DataFrame,
                  perf: pd.Series) -> dict[str, Any]:
    """:func:`run_summary` from a run's state-time summary and value per hour."""
    start_h, end_h = window
    n_trav = [len(log.traversals) for log in logs]
    return {
        "trials": len(logs),
        "window_hours": [start_h, end_h],
        "state_time_distribution": {
            str(s): {"mean": _num(m), "sd": _num(sd)}
            for s, m, sd in summary[["state", "mean", "sd"]].itertuples(index=False)
        },
        "modal_state": metrics.modal_state(summary) if len(summary) else None,
        "performance": {"mean": _num(perf.mean()), "sd": _num(perf.std(ddof=1))},
        "traversals": _num(np.mean(n_trav)) if n_trav else None,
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
    runtime_s: float = 0.0
    run_runtime_s: dict[str, float] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The experiment's name."""
        return self.spec.name

    def run_table(self, run: str) -> pd.DataFrame:
        """Summary of one run's states (``state, mean, sd, n_trials``)."""
        return self.summary[self.summary["run"] == run].drop(columns="run").reset_index(drop=True)

    def to_json(self) -> dict[str, Any]:
        """JSON-able dict: the main run's public keys, then every run, stats and checks."""
        # The frames analyse() built hold what run_summary would recompute.
        runs = {
            name: _summary_json(
                logs, self.windows[name], self.run_table(name),
                self.performance.loc[self.performance["run"] == name, "value_per_hour"])
            for name, logs in self.logs.items()
        }
        out = {"experiment": self.name, "title": self.spec.title, "paper": self.spec.paper,
               "main": self.spec.main, "control": self.spec.control}
        out.update(runs[self.spec.main])
        out["runs"] = runs
        out["baseline"] = {str(s): float(v) for s, v in
                           self.baseline[["state", "binomial_pct"]].itertuples(index=False)}
        main_times = self.traversal_times[self.traversal_times["run"] == self.spec.main]
        c = metrics._completion_frequencies_from_summary(main_times, self.logs[self.spec.main])
        out["measured_c"] = [[_num(x) for x in row] for row in c]
        out["statistics"] = _records(self.statistics)
        out["checks"] = _records(self.checks)
        out["runtime_s"] = self.runtime_s
        out["run_runtime_s"] = dict(self.run_runtime_s)
        return out

    def figures(self) -> dict[str, Any]:
        """Matplotlib figures: ``state_time`` (Figs. 4, 6), ``performance`` (Figs. 5, 7,
        8) and, for group states, ``difference`` (Fig. 9)."""
        figs = {
            "state_time": state_time_figure(
                {_label(self.spec.main): self.run_table(self.spec.main),
                 _label(self.spec.control): self.run_table(self.spec.control)},
                baseline=self.baseline.set_index("state")["binomial_pct"],
                title=self.spec.title,
            ),
            "performance": performance_figure(self.performance_over_time, title=self.spec.title,
                                              breaks_h=_breaks(self)),
        }
        if self.state_time.attrs.get("by") == "group":
            figs["difference"] = difference_figure(
                self.run_table(self.spec.main), self.run_table(self.spec.control),
                title=self.spec.title)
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
            path = out / f"{name}.csv"
            getattr(self, name).to_csv(path, index=False)
            written.append(path)
        for name, fig in self.figures().items():
            path = out / f"{name}.png"
            fig.savefig(path, dpi=120, bbox_inches="tight")
            plt.close(fig)
            written.append(path)
        path = out / "result.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(self.to_json(), indent=1), encoding="utf-8")
        os.replace(tmp, path)
        written.append(path)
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


def _label(run: str) -> str:
    return {"tavc": "TAVC", "random": "Random", "hand-coded": "Hand-coded"}[RUNS[run].role]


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


def _load(run: str, scenario_dir: Path) -> Any:
    from tavc_sched.simulation.scenario import load_scenario

    return load_scenario(scenario_dir / RUNS[run].scenario)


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
        A process pool to use (see :func:`runner.make_executor`); default: one of
        ``jobs`` workers for this call.

    Examples
    --------
    >>> r = run_experiment("base", trials=2, hours=0.2, jobs=1, progress=False)
    >>> r.summary.columns.tolist()
    ['run', 'state', 'mean', 'sd', 'n_trials']
    """
    if name not in EXPERIMENTS:
        raise ModelError(f"unknown experiment {name!r}; expected one of "
                         f"{', '.join(experiment_names())}", key="experiment")
    spec = EXPERIMENTS[name]
    n_trials = spec.trials if trials is None else int(trials)
    if n_trials < 2:
        raise ModelError(f"the statistics need at least 2 trials, got {n_trials}", key="trials")
    sdir = SCENARIO_DIR if scenario_dir is None else Path(scenario_dir)
    cache = {} if cache is None else cache
    t0 = time.perf_counter()
    logs: dict[str, list[Any]] = {}
    windows: dict[str, tuple[float, float]] = {}
    runtimes: dict[str, float] = {}
    own = executor is None
    try:
        for run in spec.runs:
            scenario = _load(run, sdir)
            windows[run] = stable_window(scenario, hours)
            key = (run, backend, n_trials, hours, str(sdir))
            if key in cache:
                logs[run] = cache[key]
                runtimes[run] = 0.0
                continue
            if executor is None and (jobs is None or jobs != 1):
                executor = make_executor(jobs)
            dep = RUNS[run].depends_on
            starts = None if dep is None else [log.end_state for log in logs[dep]]
            t1 = time.perf_counter()
            logs[run] = run_trials(
                scenario, trials=n_trials, backend=backend, hours=hours, starts=starts,
                jobs=jobs, out=None if out is None else Path(out) / "runs" / run,
                depends_on=dep, progress=progress, label=run, executor=executor,
            )
            runtimes[run] = time.perf_counter() - t1
            cache[key] = logs[run]
    finally:
        if own and executor is not None:
            executor.shutdown(wait=True, cancel_futures=True)
    result = analyse(spec, logs, windows, bin_h=bin_h)
    result.runtime_s = time.perf_counter() - t0
    result.run_runtime_s = runtimes
    return result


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
    executor = None if jobs == 1 else make_executor(jobs)
    try:
        return {
            name: run_experiment(name, jobs=jobs, cache=cache, executor=executor, **options)
            for name in names
        }
    finally:
        if executor is not None:
            executor.shutdown(wait=True, cancel_futures=True)


# --------------------------------------------------------------------------------------
# Analysis


def analyse(
    spec: ExperimentSpec,
    logs: Mapping[str, list[Any]],
    windows: Mapping[str, tuple[float, float]],
    *,
    bin_h: float = 0.5,
) -> ExperimentResult:
    """Tables, statistics and claims of an experiment from its runs' logs."""
    dists, summaries, perfs, travs, eq9 = {}, [], [], [], []
    for run, run_logs in logs.items():
        a, b = windows[run]
        travs.append(metrics.traversal_time_summary(run_logs, start_h=a, end_h=b)
                     .assign(run=run))
        eq9.append(metrics.eq9_check(run_logs, start_h=a, end_h=b).assign(run=run))
        d = metrics.state_time_distribution(run_logs, start_h=a, end_h=b)
        dists[run] = d
        s = metrics.summarize_state_time(d)
        s.insert(0, "run", run)
        summaries.append(s)
        p = metrics.performance(run_logs, start_h=a, end_h=b)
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
    for label, chain in spec.lines:
        offset = 0.0
        for run in chain:
            frame = metrics.performance_over_time(logs[run], bin_h=bin_h, end_h=windows[run][1],
                                                  offset_h=offset)
            frame.insert(0, "run", run)
            frame.insert(0, "line", label)
            pot.append(frame)
            offset += windows[run][1]
    performance_over_time = pd.concat(pot, ignore_index=True)

    statistics, checks = _claims(spec, dists, performance, baseline, logs, windows)
    traversal_times = _run_first(pd.concat(travs, ignore_index=True))
    eq9_table = _run_first(pd.concat(eq9, ignore_index=True))
    return ExperimentResult(spec, dict(logs), dict(windows), state_time, summary, baseline,
                            performance, performance_over_time, statistics, checks,
                            traversal_times, eq9_table)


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


def _claims(spec, dists, performance, baseline, logs, windows):
    main, control = spec.main, spec.control
    rows: list[pd.DataFrame] = []
    checks: list[dict[str, Any]] = []

    def add(claim: str, frame: pd.DataFrame) -> pd.DataFrame:
        frame = frame.copy()
        frame.insert(0, "claim", claim)
        rows.append(frame)
        return frame

    def check(claim: str, expected: str, observed: str, holds: bool) -> None:
        checks.append({"claim": claim, "expected": expected, "observed": observed,
                       "holds": bool(holds)})

    d_main, d_ctrl = dists[main], dists[control]
    summ_main = metrics.summarize_state_time(d_main)
    modal = metrics.modal_state(summ_main)

    add("state shares: main vs random (Student)",
        stats.compare_states(d_main, d_ctrl, names=(main, control)))
    modal_rows = add("modal state above every other state (paired)",
                     stats.modal_state_test(d_main, name=main))
    base_rows = add("random vs binomial (one-sample)",
                    stats.compare_to_baseline(d_ctrl, baseline.set_index("state")["binomial_pct"],
                                              name=control))
    perf_student = add("performance: main > random (Student)", stats.two_sample_test(
        _perf(performance, main), _perf(performance, control), alternative="greater",
        names=(main, control)))
    add("performance: main > random (Welch)", stats.two_sample_test(
        _perf(performance, main), _perf(performance, control), equal_var=False,
        alternative="greater", names=(main, control)))

    expected_modal = {"base": "3:3", "vacancy": "3:2", "no-vacancy": "3:2",
                      "hand-coded": "2:3"}.get(spec.name)
    if expected_modal is not None:
        check("modal state", expected_modal, modal, modal == expected_modal)
        t = add(f"{expected_modal}: main > random (Student)", stats.two_sample_test(
            _share(d_main, expected_modal), _share(d_ctrl, expected_modal),
            alternative="greater", names=(main, control), state=expected_modal))
        check(f"{expected_modal} share above random (90 %)", "p < 0.10",
              f"p = {t['p'].iloc[0]:.3g}", bool(t["significant"].iloc[0]))
    if spec.name != "hand-coded":
        n_sig = int(modal_rows["significant"].sum())
        check("modal state significantly above every other state", f"all {len(modal_rows)}",
              f"{n_sig} of {len(modal_rows)}", n_sig == len(modal_rows))
    check("performance above random (90 %)", "p < 0.10",
          f"{perf_student['mean_a'].iloc[0]:.0f} vs {perf_student['mean_b'].iloc[0]:.0f} "
          f"value/h, p = {perf_student['p'].iloc[0]:.3g}",
          bool(perf_student["significant"].iloc[0]))

    ctrl_mean = metrics.summarize_state_time(d_ctrl).set_index("state")["mean"]
    tv = metrics.total_variation(ctrl_mean.to_dict(),
                                 baseline.set_index("state")["binomial_pct"].to_dict())
    n_diff = int(base_rows["significant"].sum())
    check("random matches the binomial baseline", "total-variation distance < 5 points",
          f"TV = {tv:.2f} points; {n_diff} of {len(base_rows)} states differ at 90 %", tv < 5.0)

    for run in logs:
        if RUNS[run].depends_on is None:
            continue
        removed = [int(log.robots["removed_s"].notna().sum()) for log in logs[run]]
        missed = sum(1 for n in removed if n == 0)
        check(f"breakdown removed a robot in every trial of {run}", "0 trials without removal",
              f"{missed} of {len(removed)} trials without removal", missed == 0)

    if spec.name == "vacancy":
        hc = "hand-coded-breakdown"
        t = add("performance: vacancy > hand-coded (Student)", stats.two_sample_test(
            _perf(performance, main), _perf(performance, hc), alternative="greater",
            names=(main, hc)))
        check("performance above hand-coded (90 %)", "p < 0.10",
              f"{t['mean_a'].iloc[0]:.0f} vs {t['mean_b'].iloc[0]:.0f} value/h, "
              f"p = {t['p'].iloc[0]:.3g}", bool(t["significant"].iloc[0]))
        drop = _period_perf(logs["vacancy"], 0.0, windows["vacancy"][0])
        t = add("performance drop: vacancy convergence < base stable (Student)",
                stats.two_sample_test(drop, _perf(performance, "base"), alternative="less",
                                      names=("vacancy-convergence", "base")))
        check("performance drops after the breakdown", "p < 0.10",
              f"{t['mean_a'].iloc[0]:.0f} vs {t['mean_b'].iloc[0]:.0f} value/h",
              bool(t["significant"].iloc[0]))
    if spec.name == "no-vacancy":
        t = add("state shares: no-vacancy vs vacancy (Student)",
                stats.compare_states(d_main, dists["vacancy"], names=(main, "vacancy")))
        n_sig = int(t["significant"].sum())
        check("state distribution not different from vacancy", "0 states differ at 90 %",
              f"{n_sig} of {len(t)} states differ", n_sig == 0)
        t = add("performance: no-vacancy vs vacancy (Student)", stats.two_sample_test(
            _perf(performance, main), _perf(performance, "vacancy"), names=(main, "vacancy")))
        check("performance not different from vacancy", "p >= 0.10",
              f"p = {t['p'].iloc[0]:.3g}", not bool(t["significant"].iloc[0]))
        conv = _period_perf(logs[main], 0.0, windows[main][0])
        t = add("performance: no-vacancy convergence vs stable (paired)", stats.paired_test(
            conv, _perf(performance, main), names=("convergence", "stable")))
        check("performance same in convergence and stable periods", "p >= 0.10",
              f"p = {t['p'].iloc[0]:.3g}", not bool(t["significant"].iloc[0]))
    if spec.name == "heterogeneous":
        diff = _differences(summ_main, metrics.summarize_state_time(d_ctrl))
        top = str(diff.loc[diff["relative"].idxmax(), "state"])
        check("largest relative increase over random", "3:0 (model); paper text says 0:3",
              top, top == "3:0")
        t = add("3:0: main > random (Student)", stats.two_sample_test(
            _share(d_main, "3:0"), _share(d_ctrl, "3:0"), alternative="greater",
            names=(main, control), state="3:0"))
        check("3:0 share above random (90 %)", "p < 0.10", f"p = {t['p'].iloc[0]:.3g}",
              bool(t["significant"].iloc[0]))
        q = metrics.q_summary(logs[main])
        if len(q):
            gap = q[q["action"] == "high-minus-rest"].set_index("group")["q_mean"]
            if {"fast", "slow"} <= set(gap.index):
                check("fast robots value the high-value task more than slow robots",
                      "Q(high) - Q(low): fast > slow",
                      f"fast {gap['fast']:.4g}, slow {gap['slow']:.4g}",
                      gap["fast"] > gap["slow"])
    return pd.concat(rows, ignore_index=True), pd.DataFrame(checks)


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


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def state_time_figure(
    summaries: Mapping[str, pd.DataFrame],
    *,
    baseline: pd.Series | None = None,
    title: str = "",
) -> Any:
    """Grouped bars of mean state shares with s.d. error bars (the paper's Figs. 4, 6).

    ``summaries`` maps a legend label to a frame with ``state, mean, sd``; ``baseline``
    (state -> percent) is drawn as markers.

    Examples
    --------
    >>> import pandas as pd
    >>> s = pd.DataFrame({"state": ["0:1", "1:0"], "mean": [40.0, 60.0], "sd": [5.0, 5.0]})
    >>> fig = state_time_figure({"TAVC": s})
    >>> len(fig.axes)
    1
    """
    plt = _pyplot()
    states: list[str] = []
    for s in summaries.values():
        states.extend(x for x in s["state"] if x not in states)
    x = np.arange(len(states))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * len(states) + 3), 4))
    width = 0.8 / max(1, len(summaries))
    for i, (label, s) in enumerate(summaries.items()):
        s = s.set_index("state").reindex(states)
        ax.bar(x + (i - (len(summaries) - 1) / 2) * width, s["mean"].fillna(0.0), width,
               yerr=s["sd"].fillna(0.0), capsize=3, label=label)
    if baseline is not None:
        ax.plot(x, [baseline.get(s, np.nan) for s in states], "k_", markersize=14,
                label="Binomial (Eq. 12/13)")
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
    plt = _pyplot()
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
    plt = _pyplot()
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

"""Learning curves: an experiment's claims as a function of training time.

With the paper's parameters the learners' effect appears only after 20-30 h (the explored
action is updated about once per 20 visits of its state; ``docs/learning.md``), so a
claim checked at the paper's 10 h is one point of a curve. :func:`learning_curve` runs
an experiment at several **horizons** H, each exactly what ``tavc experiment NAME
--hours H`` runs (every run of the chain H hours long, analysed over its stable period,
whose convergence part keeps its share of the trial), and reports per horizon:

* the predicted state's share and the performance of the learning run, its frozen twin
  and the random control, with 90 % confidence bands of the mean over trials;
* the paired learning effect and the modal margin (:mod:`stats`), and every claim of the
  experiment (``checks``);
* for breakdown experiments, the structure of the base end states the breakdown acts on.

**Which runs, and why the curve is not biased.** Learning runs and their twins are run
at every horizon (a continuation needs its base trial's end state at exactly H). The
controls do not learn: random robots and the hand-coded allocation are run once, at the
longest horizon, and cut at each H (:meth:`TrialLog.truncated`). A trial's first H
hours do not depend on how long it runs (the engine draws its random numbers as events
happen; ``tests/simulation/experiments/test_curves.py`` checks it), so a cut control *is* the
control that a run of H hours gives; the controls' own dependencies (base-random before
vacancy-random) run at the shortest horizon, so the curve's first point is exactly the
experiment at that horizon. The horizons are fixed before any run (default
:data:`DEFAULT_HORIZONS`, the issue's 10-100 h), every horizon is analysed the same way,
and a learning run and its twin always share seeds, windows and tests.

**Onset.** A claim's onset is the shortest horizon from which it holds at every longer
horizon of the curve: one chance pass at a short horizon does not count, and a claim
that fails at the longest horizon has none.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pandas as pd
from scipy import stats as sps

from tavc_sched._errors import ModelError
from tavc_sched._io import save_figure, write_text, write_with

__all__ = ["DEFAULT_HORIZONS", "LearningCurve", "learning_curve", "onsets", "curve_figure",
           "end_structure"]

#: Horizons of a curve when none are given (hours).
DEFAULT_HORIZONS = (10.0, 20.0, 30.0, 50.0, 100.0)

#: Confidence level of the bands (the paper's 90 %).
BAND_LEVEL = 0.90


@dataclass
class LearningCurve:
    """A learning curve (see the module docstring).

    Attributes
    ----------
    points
        ``horizon_h, run, role, quantity, mean, sd, n, lo, hi, state``: per horizon and
        run (learning, frozen twin, random control), the predicted state's share (%) and
        the performance (value per hour), with the 90 % band of the mean; role
        ``runner-up`` is the learning run's share of the state its predicted state is
        tested against (``state``; 2:3 after a high-circuit breakdown).
    effects
        ``horizon_h, quantity, learning_mean, frozen_mean, difference, p, n_nonzero,
        n_positive, significant, test``: the paired learning effects.
    modal
        ``horizon_h, state, mean, runner_up, runner_up_mean, margin, p, holds``.
    claims
        ``horizon_h`` plus the experiment's ``checks`` columns, per horizon.
    onset
        ``claim, onset_h, holds_at_h``: see :func:`onsets`.
    structure
        Breakdown experiments: per horizon, the base trials whose end holds the
        predicted structure (see :func:`end_structure`) and the rule of each breakdown.
    convergence
        ``horizon_h, run, fixed_h, measured_h, window_start_h``: the fixed convergence
        period beside the measured one (:func:`convergence.measured_convergence`), and
        where the stable window starts (the measured one where the experiment says so).
    """

    experiment: str
    predicted: str | None
    horizons: tuple[float, ...]
    parameters: str
    seed: int | None
    points: pd.DataFrame
    effects: pd.DataFrame
    modal: pd.DataFrame
    claims: pd.DataFrame
    onset: pd.DataFrame
    structure: pd.DataFrame = field(default_factory=pd.DataFrame)
    convergence: pd.DataFrame = field(default_factory=pd.DataFrame)
    results: dict[float, Any] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-able data: what :meth:`to_json` gives (the name every
        result type of the toolkit shares)."""
        return self.to_json()

    def to_json(self) -> dict[str, Any]:
        """JSON-able dict: settings, then every table as a list of records."""
        from tavc_sched.simulation.experiments.running import _records

        return {
            "experiment": self.experiment, "predicted": self.predicted,
            "horizons_h": list(self.horizons), "parameters": self.parameters, "seed": self.seed,
            "band_level": BAND_LEVEL,
            **{name: _records(getattr(self, name)) for name in
               ("points", "effects", "modal", "claims", "onset", "structure", "convergence")},
        }

    def figure(self, *, paper: Mapping[str, float] | None = None) -> Any:
        """The curve figure (:func:`curve_figure`)."""
        return curve_figure(self, paper=paper)

    def save(self, directory: str | os.PathLike[str]) -> list[Path]:
        """Write ``curve_<table>.csv``, ``curve.png`` and ``curve.json`` into ``directory``."""
        import json

        from tavc_sched._plot import pyplot

        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        for name in ("points", "effects", "modal", "claims", "onset", "structure", "convergence"):
            frame = getattr(self, name)
            written.append(write_with(out / f"curve_{name}.csv",
                                      lambda tmp, frame=frame: frame.to_csv(tmp, index=False)))
        fig = self.figure()
        written.append(save_figure(fig, out / "curve.png", dpi=110, bbox_inches="tight"))
        pyplot().close(fig)
        from tavc_sched._json import jsonable

        written.append(write_text(out / "curve.json",
                                  json.dumps(jsonable(self.to_json()), indent=1)))
        return written


def _band(values: np.ndarray) -> tuple[float, float, float, float]:
    """Mean, s.d., and the two-sided :data:`BAND_LEVEL` t-interval of the mean."""
    v = np.asarray(values, dtype=float)
    mean = float(v.mean())
    if len(v) < 2:
        return mean, math.nan, math.nan, math.nan
    sd = float(v.std(ddof=1))
    half = float(sps.t.ppf(0.5 + BAND_LEVEL / 2, len(v) - 1)) * sd / math.sqrt(len(v))
    return mean, sd, mean - half, mean + half


def onsets(claims: pd.DataFrame) -> pd.DataFrame:
    """Per claim: the shortest horizon from which it holds at every longer horizon.

    ``claims`` has ``horizon_h, claim, holds``. ``onset_h`` is NaN when the claim fails
    at the longest horizon; ``holds_at_h`` lists every horizon where it holds.

    Examples
    --------
    >>> c = pd.DataFrame({"horizon_h": [10, 20, 30] * 2, "claim": ["a"] * 3 + ["b"] * 3,
    ...                   "holds": [True, False, True, False, True, False]})
    >>> onsets(c)[["claim", "onset_h"]].values.tolist()
    [['a', 30.0], ['b', nan]]
    """
    rows = []
    for claim, sub in claims.groupby("claim", sort=False):
        sub = sub.sort_values("horizon_h")
        holds = sub["holds"].astype(bool).to_numpy()
        hs = sub["horizon_h"].to_numpy(float)
        onset = math.nan
        for i in range(len(hs) - 1, -1, -1):
            if not holds[i]:
                break
            onset = float(hs[i])
        rows.append({"claim": claim, "onset_h": onset,
                     "holds_at_h": [float(h) for h, ok in zip(hs, holds, strict=True) if ok]})
    return pd.DataFrame(rows, columns=["claim", "onset_h", "holds_at_h"])


def end_structure(base_logs: Sequence[Any], predicted: str, *, at_h: float) -> dict[str, Any]:
    """How many base trials end with the predicted structure of dedicated robots.

    The vacancy experiment assumes a base whose robots are dedicated as the predicted
    state says (3:3: three robots dedicated to the high circuit and three to the low
    one). Per trial, the greedy policies at ``at_h`` are counted per circuit; the trial
    has the structure when the dedicated counts equal the predicted state.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> def log(greedy):   # one robot per entry: its greedy circuit in both states
    ...     rows = [(0.0, r, s, a, 1.0 if a == g else 0.0) for r, g in enumerate(greedy)
    ...             for s in (0, 1) for a in (0, 1)]
    ...     q = pd.DataFrame(rows, columns=["time_s", "robot", "state", "action", "q"])
    ...     return SimpleNamespace(q_snapshots=q, meta={"circuits": ["high", "low"]})
    >>> end_structure([log([0, 0, 1]), log([0, 1, 1])], "2:1", at_h=0.0)["trials_with"]
    1
    """
    from tavc_sched.simulation.analysis.policies import greedy_policies

    want = [int(x) for x in predicted.split(":")]
    census = greedy_policies(base_logs, at_h)
    with_structure = 0
    dedicated_total = 0
    for i, log in enumerate(base_logs):
        names = list(log.meta.get("circuits", []))
        sub = census[census["trial"] == i]
        counts = [int((sub["policy"] == f"dedicated-{n}").sum()) for n in names]
        dedicated_total += sum(counts)
        with_structure += int(counts == want)
    return {"trials": len(base_logs), "trials_with": with_structure,
            "dedicated_per_trial": dedicated_total / max(1, len(base_logs))}


def _breakdown_rules(logs: Sequence[Any]) -> dict[str, int]:
    """How many breakdowns each rule picked (``engine.breakdown_candidates``)."""
    out = {"dedicated": 0, "last target": 0, "next visitor": 0}
    for log in logs:
        for detail in log.events.loc[log.events["kind"] == "remove_robot", "detail"]:
            text = str(detail)
            if "next to visit" in text:
                out["next visitor"] += 1
            elif "last target" in text:
                out["last target"] += 1
            elif "dedicated" in text:
                out["dedicated"] += 1
    return out


def _control_logs(spec: Any, *, horizons: Sequence[float], trials: int, backend: str,
                  seed: int | None, jobs: int | None, out: Path | None, progress: Any,
                  executor: Any, scenario_dir: Path | None,
                  cache: dict[tuple, list[Any]]) -> dict[str, list[Any]]:
    """The controls (random, hand-coded) run once at the longest horizon (module docstring).

    ``cache`` shares them between the curves of one process (the vacancy and no-vacancy
    curves have base-random in common).
    """
    from tavc_sched.simulation.batch.runner import run_trials
    from tavc_sched.simulation.experiments.running import _load, run_seed

    short, long_h = min(horizons), max(horizons)
    controls = [r for r in spec.runs if spec.run(r).role in ("random", "hand-coded")]
    done: dict[str, list[Any]] = {}      # each control at the longest horizon
    ends: dict[str, list[Any]] = {}      # dependencies at the shortest horizon
    for run in controls:
        key = ("curve-control", run, short, long_h, trials, backend, seed,
               str(spec.scenario_path(run, scenario_dir)))
        if key in cache:
            done[run] = cache[key]
            continue
        scenario = _load(spec, run, {}, scenario_dir)
        dep = spec.run(run).depends_on
        starts = None
        if dep is not None:
            if dep not in ends:
                dep_sc = _load(spec, dep, {}, scenario_dir)
                ends[dep] = run_trials(
                    dep_sc, trials=trials, seed=run_seed(dep_sc, seed), backend=backend,
                    hours=short, jobs=jobs, progress=progress, label=f"{dep} ({short:g} h)",
                    executor=executor,
                    out=None if out is None else out / f"h{short:g}" / dep)
            starts = [log.end_state for log in ends[dep]]
        done[run] = run_trials(
            scenario, trials=trials, seed=run_seed(scenario, seed), backend=backend,
            hours=long_h, starts=starts, jobs=jobs, progress=progress,
            label=f"{run} ({long_h:g} h)", executor=executor, depends_on=dep,
            out=None if out is None else out / f"long-h{long_h:g}" / run)
        cache[key] = done[run]
    return done


def _structure_rows(spec: Any, result: Any, h: float) -> list[dict[str, Any]]:
    """The structure of the base end states a continuation started from, and which rule
    picked each breakdown (none unless the main run continues the main run of a shipped
    experiment with a predicted state)."""
    from tavc_sched.simulation.experiments.running import EXPERIMENTS

    dep = spec.run(spec.main).depends_on
    if dep is None:
        return []
    # The predicted state of the experiment whose main run this one continues.
    base_spec = next((e for e in EXPERIMENTS.values() if e.main == dep
                      and e.scenario_path(dep) == spec.scenario_path(dep)), None)
    if base_spec is None or base_spec.predicted is None:
        return []
    s = end_structure(result.logs[dep], base_spec.predicted, at_h=result.windows[dep][1])
    return [{"horizon_h": h, "base": dep, "predicted": base_spec.predicted, **s,
             **{f"rule_{k}": v for k, v in _breakdown_rules(result.logs[spec.main]).items()}}]


def _convergence_rows(result: Any, runs: Sequence[str], h: float) -> list[dict[str, Any]]:
    """Each run's fixed convergence period beside the measured one."""
    from tavc_sched.simulation.analysis.convergence import measured_convergence

    rows = []
    for run in runs:
        record = result.convergence.get(run, {})
        measured = record.get("measured_h")
        if measured is None:  # the window is the fixed one: measure beside it
            measured = measured_convergence(result.logs[run], end_h=result.windows[run][1])
        rows.append({"horizon_h": h, "run": run,
                     "fixed_h": record.get("fixed_h", result.windows[run][0]),
                     "measured_h": measured, "window_start_h": result.windows[run][0]})
    return rows


def learning_curve(
    name: str | os.PathLike[str] | Any,
    *,
    horizons: Sequence[float] | None = None,
    parameters: str | Mapping[str, Mapping[str, Any]] = "paper",
    seed: int | None = None,
    trials: int | None = None,
    backend: str = "queueing",
    jobs: int | None = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool | TextIO = True,
    cache: dict[tuple, list[Any]] | None = None,
    executor: Any = None,
    scenario_dir: str | os.PathLike[str] | None = None,
) -> LearningCurve:
    """Run experiment ``name`` at every horizon and return its :class:`LearningCurve`.

    Parameters
    ----------
    name
        An experiment whose main run learns: a name (:func:`experiments.experiment_names`),
        an experiment file or an :class:`~.spec.ExperimentSpec`.
    horizons
        Trial lengths in hours (default :data:`DEFAULT_HORIZONS`).
    parameters, seed, trials, backend, jobs, progress, cache, executor, scenario_dir
        As for :func:`experiments.run_experiment`.
    out
        Directory for resumable trial stores: ``out/h<H>/`` per horizon and
        ``out/long-h<H>/`` for the controls.

    Examples
    --------
    >>> c = learning_curve("base", horizons=(0.5, 1.0), trials=2, jobs=1, progress=False)
    >>> sorted(c.points["horizon_h"].unique().tolist()), list(c.onset.columns)
    ([0.5, 1.0], ['claim', 'onset_h', 'holds_at_h'])
    """
    from tavc_sched.simulation.analysis.stats import modal_margin
    from tavc_sched.simulation.experiments.running import (
        _load,
        _perf,
        _share,
        frozen_name,
        run_experiment,
    )
    from tavc_sched.simulation.experiments.spec import experiment_spec

    spec = experiment_spec(name)
    if not spec.run(spec.main).learns:
        raise ModelError(f"experiment {spec.name!r} has no learning run to draw a curve of",
                         key="experiment")
    sdir = None if scenario_dir is None else Path(scenario_dir)
    main_scenario = _load(spec, spec.main, {}, sdir)
    if horizons is None:
        horizons = sorted({*DEFAULT_HORIZONS, float(main_scenario.hours)})
    hs = _check_horizons(horizons)
    n_trials = spec.trials if trials is None else int(trials)
    out_path = None if out is None else Path(out)
    cache = {} if cache is None else cache
    controls = _control_logs(spec, horizons=hs, trials=n_trials, backend=backend, seed=seed,
                             jobs=jobs, out=out_path, progress=progress, executor=executor,
                             scenario_dir=sdir, cache=cache)
    twin = frozen_name(spec.main)
    points, effects, modal, claims, structure, conv = [], [], [], [], [], []
    results: dict[float, Any] = {}
    for h in hs:
        premade = {run: [log.truncated(h) for log in logs] for run, logs in controls.items()}
        result = run_experiment(
            spec, backend=backend, trials=n_trials,
            hours=None if h == float(main_scenario.hours) else h, jobs=jobs,
            out=None if out_path is None else out_path / f"h{h:g}", progress=progress,
            scenario_dir=sdir, cache=cache, executor=executor, parameters=parameters,
            seed=seed, premade=premade, lean=True)
        results[h] = result
        dists = {run: result.state_time[result.state_time["run"] == run] for run in result.logs}
        for run in (spec.main, twin, spec.control):
            role = spec.run(run).role
            quantities = {"performance": _perf(result.performance, run)}
            if spec.predicted is not None:
                quantities["predicted_share"] = _share(dists[run], spec.predicted)
            for quantity, values in quantities.items():
                mean, sd, lo, hi = _band(values)
                points.append({"horizon_h": h, "run": run, "role": role, "quantity": quantity,
                               "mean": mean, "sd": sd, "n": len(values), "lo": lo, "hi": hi,
                               "state": spec.predicted if quantity == "predicted_share" else None})
        for quantity, eff in result.learning_effect.items():
            effects.append({"horizon_h": h, "quantity": quantity,
                            **{k: eff.get(k) for k in ("learning_mean", "frozen_mean",
                                                       "difference", "p", "n_nonzero",
                                                       "n_positive", "significant", "test")}})
        if spec.predicted is not None and any(c.kind == "modal" for c in spec.claims):
            m = modal_margin(dists[spec.main], spec.predicted)
            modal.append({"horizon_h": h, **{k: m.get(k) for k in (
                "state", "mean", "runner_up", "runner_up_mean", "margin", "p", "holds")}})
            if m["runner_up"] is not None:
                mean, sd, lo, hi = _band(_share(dists[spec.main], m["runner_up"]))
                points.append({"horizon_h": h, "run": spec.main, "role": "runner-up",
                               "quantity": "predicted_share", "mean": mean, "sd": sd,
                               "n": n_trials, "lo": lo, "hi": hi, "state": m["runner_up"]})
        claims.append(result.checks.assign(horizon_h=h))
        structure.extend(_structure_rows(spec, result, h))
        conv.extend(_convergence_rows(result, (spec.main, twin), h))
    claims_frame = pd.concat(claims, ignore_index=True)
    claims_frame = claims_frame[["horizon_h", *[c for c in claims_frame.columns
                                                 if c != "horizon_h"]]]
    return LearningCurve(
        experiment=spec.name, predicted=spec.predicted, horizons=tuple(hs),
        parameters=results[hs[0]].parameters, seed=seed,
        points=pd.DataFrame(points), effects=pd.DataFrame(effects), modal=pd.DataFrame(modal),
        claims=claims_frame, onset=onsets(claims_frame), structure=pd.DataFrame(structure),
        convergence=pd.DataFrame(conv), results=results)


def _check_horizons(horizons: Sequence[float]) -> list[float]:
    if isinstance(horizons, str | bytes) or not isinstance(horizons, Sequence | np.ndarray):
        raise TypeError(f"horizons must be a sequence of hours, got {type(horizons).__name__}")
    hs = []
    for h in horizons:
        if isinstance(h, bool) or not isinstance(h, int | float | np.integer | np.floating):
            raise TypeError(f"a horizon is a number of hours, got {h!r}")
        if not (math.isfinite(float(h)) and float(h) > 0):
            raise ModelError(f"expected positive finite horizons in hours, got {h!r}",
                             key="horizons")
        hs.append(float(h))
    if not hs:
        raise ModelError("expected at least one horizon", key="horizons")
    return sorted(set(hs))


def curve_figure(curve: LearningCurve, *, paper: Mapping[str, float] | None = None) -> Any:
    """The predicted share and the performance over training time, with 90 % bands.

    Learning (solid), frozen twin (dashed) and random (dotted); ``paper`` maps
    ``"predicted_share"`` / ``"performance"`` to the paper's figure, drawn at its
    horizon as a cross (``"horizon_h"`` key, default 10).

    Examples
    --------
    >>> pts = pd.DataFrame({"horizon_h": [10.0, 20.0] * 2, "run": ["b", "b", "f", "f"],
    ...                     "role": ["tavc", "tavc", "frozen", "frozen"],
    ...                     "quantity": "performance", "mean": [1.0, 2.0, 1.0, 1.0],
    ...                     "sd": 0.1, "n": 5, "lo": 0.9, "hi": 2.1})
    >>> c = LearningCurve("base", "3:3", (10.0, 20.0), "paper", None, pts, pd.DataFrame(),
    ...                   pd.DataFrame(), pd.DataFrame(), pd.DataFrame())
    >>> len(curve_figure(c).axes)
    1
    """
    from tavc_sched._plot import pyplot

    plt = pyplot()
    quantities = [q for q in ("predicted_share", "performance")
                  if q in set(curve.points["quantity"])]
    fig, axes = plt.subplots(1, len(quantities), figsize=(5.2 * len(quantities), 3.8),
                             squeeze=False)
    styles = {"tavc": ("-", "k", "learning"), "frozen": ("--", "tab:blue", "frozen twin (α = 0)"),
              "runner-up": ("-", "tab:grey", "learning: runner-up state"),
              "random": (":", "tab:orange", "random"), "hand-coded": ("-.", "tab:green", "hand-coded")}
    for ax, quantity in zip(axes[0], quantities, strict=True):
        sub = curve.points[curve.points["quantity"] == quantity]
        for role, frame in sub.groupby("role", sort=False):
            ls, color, label = styles.get(str(role), ("-", None, str(role)))
            frame = frame.sort_values("horizon_h")
            ax.plot(frame["horizon_h"], frame["mean"], ls, color=color, marker="o", ms=3,
                    label=label)
            ax.fill_between(frame["horizon_h"], frame["lo"], frame["hi"], color=color, alpha=0.15)
        if paper and quantity in paper:
            ax.plot([paper.get("horizon_h", 10.0)], [paper[quantity]], "rx", ms=9, mew=2,
                    label="paper")
        ax.set_xlabel("training horizon H (h)")
        ax.set_ylabel(f"{curve.predicted} share (% of stable period)" if quantity == "predicted_share"
                      else "performance (value per hour)")
        ax.set_xscale("log")
        ax.set_xticks(list(curve.horizons), [f"{h:g}" for h in curve.horizons])
        ax.minorticks_off()
        ax.legend(fontsize=8)
    fig.suptitle(f"{curve.experiment}: learning curve ({curve.parameters} parameters; "
                 f"bands: {BAND_LEVEL:.0%} interval of the mean)", fontsize=10)
    fig.tight_layout()
    return fig

"""Experiment sweeps: where, in parameter space, the learners produce vacancy chains.

A sweep file with ``[sweep] experiment = NAME`` runs, at each point and for each trial
index, the *learning chain* of that experiment (``tavc_sched.simulation.experiments.running``):
its learning runs in dependency order (for ``no-vacancy``: base, then the vacancy and
the no-vacancy continuations of that base trial) and the frozen twin of each (same
scenario and seeds, learning rate 0). The point's overrides apply to every run of the
chain. Seeds are common random numbers: trial ``i`` of every point uses the streams that
``tavc experiment NAME --seed <sweep seed>`` gives its trial ``i``, so points differ
only by their parameters, and a chosen point can be rerun exactly.

Per trial and run the row records (columns ``<run>__<what>``, twins as
``<run>-frozen__<what>``): the modal state, the share of the run's *predicted* state
(the experiment's ``predicted``: 3:3 for base, 3:2 after either breakdown), the share of
the state the breakdown *left* (2:3 after a high-circuit breakdown: the vacancy not
filled), the value per hour, the whole distribution (JSON) and, for learning runs, the
share of robots whose greedy policy is dedicated to one circuit at 10 h.

:func:`chain_table` aggregates the trials of each point: means, the learning effects
(Student's t of learning against frozen, one-sided, 90 %), whether the predicted state
is modal, and ``all_hold``. :func:`select_working_set` picks the point nearest the
paper's parameters at which every claim and learning effect holds.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched._io import write_text
from tavc_sched._rng import child_seeds
from tavc_sched.simulation.experiments.spec import frozen_name, shipped_experiments
from tavc_sched.sweeps.spec import HORIZON_KEY, chain_experiments, load_sweep

__all__ = ["chain_runs", "chain_trial", "chain_table", "select_working_set", "chain_heatmaps",
           "working_set", "write_working_set", "census_at_h", "WORKING_SET_RULE"]

def census_at_h(experiment: str) -> float:
    """When a sweep reads a run's dedicated-policy share: the experiment file's last
    census hour (``[experiment] census_hours``; 10 h in the paper's files), or the
    run's end if the file names none (capped at the run's end in any case).

    Examples
    --------
    >>> census_at_h("vacancy")
    10.0
    """
    hours = shipped_experiments()[experiment].census_hours
    return max(hours) if hours else math.inf


def chain_runs(experiment: str) -> tuple[str, ...]:
    """The runs of an experiment's learning chain, twins included, dependencies first.

    Examples
    --------
    >>> chain_runs("vacancy")
    ('base', 'base-frozen', 'vacancy', 'vacancy-frozen')
    """
    chains = chain_experiments()
    if experiment not in chains:
        raise ModelError(f"expected one of {', '.join(chains)}, got {experiment!r}",
                         key="sweep.experiment")
    return tuple(r for run in chains[experiment] for r in (run, frozen_name(run)))


def _predicted(run: str) -> str | None:
    for spec in shipped_experiments().values():
        if spec.main == run:
            return spec.predicted
    return None


def _left_state(base_state: str | None, scenario: Any) -> str | None:
    """The state a breakdown at time 0 leaves behind: ``base_state`` minus the removed robot."""
    if base_state is None:
        return None
    counts = [int(x) for x in base_state.split(":")]
    for ev in scenario.events:
        if ev.kind == "remove_robot" and ev.at_hours == 0.0 and ev.circuit is not None:
            counts[scenario.circuit_index(ev.circuit)] -= 1
    return ":".join(str(c) for c in counts)


def chain_trial(experiment: str, overrides: Mapping[str, Any], seed: int, index: int, *,
                backend: str = "queueing", hours: float | None = None) -> dict[str, Any]:
    """Run trial ``index`` of ``experiment``'s learning chain at one sweep point.

    ``hours`` (the sweep's ``hours``) replaces every run's trial length, and each run's
    stable window keeps its share of the trial (:func:`experiments.stable_window`), as
    ``tavc experiment --hours`` does. Returns the row's outcome columns (see the module
    docstring).

    Examples
    --------
    >>> row = chain_trial("base", {"scenario.hours": 0.2, "scenario.convergence_hours": 0.05},
    ...                   7, 0)
    >>> sorted(k for k in row if k.startswith("base__"))[:3]
    ['base__dedicated_pct', 'base__left_pct', 'base__modal']
    """
    from dataclasses import replace

    from tavc_sched.simulation.analysis import metrics, policies
    from tavc_sched.simulation.backends import get_backend
    from tavc_sched.simulation.experiments.running import run_seed, stable_window
    from tavc_sched.simulation.scenario import load_scenario
    run_backend = get_backend(backend)
    experiment_spec = shipped_experiments()[experiment]
    runs = experiment_spec.run_specs
    row: dict[str, Any] = {}
    ends: dict[str, Any] = {}
    for run in chain_runs(experiment):
        spec = runs[run]
        learning = spec.twin_of or run
        scenario = load_scenario(experiment_spec.scenario_path(run))
        # The training-horizon axis is not a scenario key: it arrives as ``hours``.
        changes = {k: v for k, v in overrides.items() if k != HORIZON_KEY}
        if changes:
            scenario = scenario.with_overrides(changes)
        trial_seed = child_seeds(run_seed(scenario, seed), index + 1)[index]
        learner = replace(scenario.learner, alpha=0.0) if spec.role == "frozen" else None
        start = None if spec.depends_on is None else ends[spec.depends_on]
        kwargs: dict[str, Any] = {"starts": None if start is None else [start], "hours": hours}
        if learner is not None:
            kwargs["learner"] = learner
        (log,) = run_backend.run_seeds(scenario, [trial_seed], **kwargs)
        ends[run] = log.end_state
        a, b = stable_window(scenario, hours)
        dist = metrics.state_time_distribution([log], start_h=a, end_h=b)
        share = dict(zip(dist["state"], dist["share_pct"], strict=True))
        predicted = _predicted(learning)
        base = runs[learning].depends_on
        base_predicted = _predicted(base) if base else None
        left = _left_state(base_predicted, scenario) if base_predicted else predicted
        modal = max(share, key=share.get) if share else ""
        row[f"{run}__modal"] = modal
        row[f"{run}__predicted_pct"] = float(share.get(predicted, 0.0)) if predicted else math.nan
        row[f"{run}__left_pct"] = float(share.get(left, 0.0)) if left else math.nan
        row[f"{run}__value_per_hour"] = float(
            metrics.performance([log], start_h=a, end_h=b)["value_per_hour"].iloc[0])
        row[f"{run}__state_time_json"] = json.dumps({s: float(v) for s, v in share.items()})
        census = policies.greedy_policies([log], min(census_at_h(experiment), b))
        dedicated = census["policy"].str.startswith("dedicated-").mean() if len(census) else math.nan
        row[f"{run}__dedicated_pct"] = 100.0 * float(dedicated)
    return row


def _runs_in(results: pd.DataFrame) -> list[str]:
    runs = []
    for col in results.columns:
        if col.endswith("__modal") and not col[: -len("__modal")].endswith("-frozen"):
            runs.append(col[: -len("__modal")])
    return runs


def _modal_of_mean(texts: Sequence[str]) -> str:
    """The modal state of the mean distribution over trials (shares missing count 0)."""
    dists = [json.loads(t) for t in texts if isinstance(t, str) and t]
    states = sorted({s for d in dists for s in d})
    if not states:
        return ""
    means = {s: float(np.mean([d.get(s, 0.0) for d in dists])) for s in states}
    return max(means, key=means.get)


def _distribution(texts: Sequence[str]) -> pd.DataFrame:
    """Per-trial ``trial, state, share_pct`` from the trials' JSON distributions."""
    rows = [(i, s, float(v)) for i, t in enumerate(texts) if isinstance(t, str) and t
            for s, v in json.loads(t).items()]
    return pd.DataFrame(rows, columns=["trial", "state", "share_pct"])


def chain_table(results: pd.DataFrame, parameters: Sequence[str], *,
                alpha: float = 0.10) -> pd.DataFrame:
    """One row per sweep point of an experiment sweep (the trials' rows aggregated).

    For each learning run ``r`` of the chain: ``r_predicted_pct`` and
    ``r_frozen_predicted_pct`` (mean shares of the predicted state), ``r_left_pct``
    (the state the breakdown left), ``r_modal`` (modal state of the mean distribution),
    ``r_runner_up`` and ``r_modal_p`` (the predicted state against its runner-up, paired
    within trials: :func:`stats.modal_margin`), ``r_effect_p`` (the paired learning
    effect: :func:`stats.learning_effect`), ``r_dedicated_pct`` (robots with a dedicated
    greedy policy at 10 h).

    The many tests of a sweep are corrected: each family of p-values (one per run and
    claim, over the points) is adjusted by Benjamini-Hochberg (``r_modal_q``,
    ``r_effect_q``). ``r_predicted_modal`` is whether the predicted state has the largest
    mean and ``r_modal_q < alpha``; ``r_effect`` is ``r_effect_q < alpha``; ``all_hold``
    is true where both hold for every run.

    Examples
    --------
    Two points, five trials each; at gamma 0 learning lifts 3:3 in every pair (p = 1/32,
    2/32 after the correction over two points), at 0.9 it does not.

    >>> rows = [{"learner.gamma": g, "base__modal": "3:3", "base__predicted_pct": p + i,
    ...          "base__left_pct": p + i, "base__dedicated_pct": 50.0,
    ...          "base__state_time_json": '{"3:3": %f, "2:4": %f}' % (p + i, 100 - p - i),
    ...          "base-frozen__predicted_pct": 30.0 + i % 2, "base-frozen__modal": "3:3"}
    ...         for g, p in ((0.0, 60.0), (0.9, 30.0)) for i in range(5)]
    >>> t = chain_table(pd.DataFrame(rows), ["learner.gamma"])
    >>> t[["learner.gamma", "base_effect", "all_hold"]].values.tolist()
    [[0.0, True, True], [0.9, False, False]]
    """
    from tavc_sched.simulation.analysis.stats import (
        benjamini_hochberg,
        learning_effect,
        modal_margin,
    )

    runs = _runs_in(results)
    out = []
    for key, sub in results.groupby(list(parameters), sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        row: dict[str, Any] = dict(zip(parameters, key, strict=True))
        row["n_trials"] = len(sub)
        for r in runs:
            learn = sub[f"{r}__predicted_pct"].to_numpy(float)
            frozen = sub[f"{r}-frozen__predicted_pct"].to_numpy(float)
            row[f"{r}_predicted_pct"] = float(np.mean(learn))
            row[f"{r}_frozen_predicted_pct"] = float(np.mean(frozen))
            row[f"{r}_left_pct"] = float(np.mean(sub[f"{r}__left_pct"]))
            if f"{r}-frozen__left_pct" in sub:
                row[f"{r}_frozen_left_pct"] = float(np.mean(sub[f"{r}-frozen__left_pct"]))
            predicted = _predicted(r)
            largest, modal_p, runner = False, math.nan, None
            if f"{r}__state_time_json" in sub:
                texts = sub[f"{r}__state_time_json"].tolist()
                row[f"{r}_modal"] = _modal_of_mean(texts)
                dist = _distribution(texts)
                if predicted is not None and len(dist) and len(sub) >= 2:
                    m = modal_margin(dist, predicted, alpha=alpha)
                    largest, modal_p, runner = m["largest"], float(m["p"]), m["runner_up"]
            else:
                row[f"{r}_modal"] = str(sub[f"{r}__modal"].mode().iloc[0])
                largest = row[f"{r}_modal"] == predicted
            row[f"{r}_largest"] = bool(largest)
            row[f"{r}_runner_up"] = runner
            row[f"{r}_modal_p"] = modal_p
            eff = (learning_effect(learn, frozen, alpha=alpha) if len(sub) >= 2
                   else {"p": math.nan})
            row[f"{r}_effect_p"] = math.nan if eff["p"] is None else float(eff["p"])
            row[f"{r}_dedicated_pct"] = float(np.mean(sub[f"{r}__dedicated_pct"]))
        out.append(row)
    table = pd.DataFrame(out)
    holds = np.ones(len(table), dtype=bool)
    for r in runs:
        for claim in ("modal", "effect"):
            q = benjamini_hochberg(table[f"{r}_{claim}_p"].tolist())
            table[f"{r}_{claim}_q"] = q
        table[f"{r}_predicted_modal"] = table[f"{r}_largest"] & (
            np.nan_to_num(table[f"{r}_modal_q"], nan=1.0) < alpha)
        table[f"{r}_effect"] = np.nan_to_num(table[f"{r}_effect_q"], nan=1.0) < alpha
        holds &= table[f"{r}_predicted_modal"].to_numpy(bool) & table[f"{r}_effect"].to_numpy(bool)
    table["all_hold"] = holds
    return table


#: How :func:`select_working_set` chooses (stated in the parameter file and the report).
WORKING_SET_RULE = (
    "Among the points where every run's predicted state has the largest mean share and "
    "beats its runner-up within trials, and every learning effect holds (both paired "
    "Wilcoxon signed-rank tests, one-sided, each family of tests corrected over the "
    "sweep's points by Benjamini-Hochberg at a false-discovery rate of 10 %: all_hold): "
    "(1) fewest parameters changed from the paper's (the training horizon counts as one); "
    "(2) then the smallest sum, over the changed parameters, of grid steps from the "
    "paper's value (a value not on the grid counts as one step); (3) then the smallest "
    "largest adjusted p of the chain's tests (the most clear-cut).")


def select_working_set(table: pd.DataFrame, paper: Mapping[str, Any],
                       axes: Mapping[str, Sequence[Any]]) -> pd.Series | None:
    """The point nearest the paper's parameters at which every claim holds (``all_hold``).

    The rule is :data:`WORKING_SET_RULE`. ``None`` when no point holds.

    Examples
    --------
    >>> t = pd.DataFrame({"g": [0.0, 0.5, 0.95], "e": [0.1, 0.1, 0.2], "all_hold": [True, True, True],
    ...                   "base_effect_p": [0.01, 0.02, 0.03]})
    >>> float(select_working_set(t, {"g": 0.95, "e": 0.1}, {"g": [0.0, 0.5, 0.95], "e": [0.1, 0.2]})["g"])
    0.5
    """
    ok = table[table["all_hold"]]
    if ok.empty:
        return None
    p_cols = [c for c in table.columns if c.endswith(("_effect_q", "_modal_q"))] or [
        c for c in table.columns if c.endswith("_effect_p")]

    def steps(name: str, value: Any) -> int:
        values = list(axes.get(name, []))
        if value == paper[name]:
            return 0
        if paper[name] in values and value in values:
            return abs(values.index(value) - values.index(paper[name]))
        return 1

    def rank(row: pd.Series) -> tuple[int, int, float]:
        changed = [k for k in paper if row[k] != paper[k]]
        worst_p = max((float(row[c]) for c in p_cols), default=0.0)
        return len(changed), sum(steps(k, row[k]) for k in changed), worst_p

    ranks = [rank(r) for _, r in ok.iterrows()]
    best = min(range(len(ranks)), key=lambda i: ranks[i])
    return ok.iloc[best]


def chain_heatmaps(table: pd.DataFrame, x: str, y: str, facets: Sequence[str], *,
                   title: str = "") -> Any:
    """Heatmaps of an experiment sweep over ``x`` by ``y``, one row of panels per facet
    combination: base 3:3 share (and learning effect), vacancy 3:2 minus 2:3 (boxed
    where 3:2 is modal), no-vacancy 3:2 share (boxed where it stays modal), and the
    share of dedicated policies at 10 h. ``*`` marks a significant learning effect.

    Examples
    --------
    >>> t = pd.DataFrame({"g": [0.0, 0.5], "e": [0.1, 0.1], "f": ["u", "u"],
    ...                   "base_predicted_pct": [40.0, 30.0], "base_effect": [True, False],
    ...                   "base_predicted_modal": [True, True], "base_dedicated_pct": [90.0, 20.0]})
    >>> len(chain_heatmaps(t, "g", "e", ["f"]).axes) >= 2
    True
    """
    from tavc_sched._plot import pyplot

    plt = pyplot()
    panels = []
    if "base_predicted_pct" in table:
        panels.append(("base: 3:3 share (%)", "base_predicted_pct", "base_effect",
                       "base_predicted_modal", "magma"))
    if "vacancy_predicted_pct" in table:
        table = table.assign(_fill=table["vacancy_predicted_pct"] - table["vacancy_left_pct"])
        panels.append(("vacancy: 3:2 minus 2:3 (points)", "_fill", "vacancy_effect",
                       "vacancy_predicted_modal", "PuOr_r"))
    if "no-vacancy_predicted_pct" in table:
        panels.append(("no-vacancy: 3:2 share (%)", "no-vacancy_predicted_pct",
                       "no-vacancy_effect", "no-vacancy_predicted_modal", "magma"))
    if "base_dedicated_pct" in table:
        panels.append(("base: dedicated policies at 10 h (%)", "base_dedicated_pct", None, None,
                       "viridis"))
    groups = list(table.groupby(list(facets), sort=True)) if facets else [((), table)]
    fig, axes = plt.subplots(len(groups), len(panels), squeeze=False,
                             figsize=(4.2 * len(panels), 3.3 * len(groups)), constrained_layout=True)
    for gi, (key, sub) in enumerate(groups):
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join(f"{f.removeprefix('learner.')} {v:g}" if isinstance(v, float) else
                          f"{f.removeprefix('learner.')} {v}"
                          for f, v in zip(facets, key, strict=True))
        for pi, (head, col, mark, box, cmap) in enumerate(panels):
            ax = axes[gi][pi]
            grid = sub.pivot_table(index=y, columns=x, values=col, aggfunc="first")
            vals = grid.to_numpy(float)
            bound = float(np.nanmax(np.abs(vals))) if np.isfinite(vals).any() else 1.0
            vmin, vmax = (-bound, bound) if cmap == "PuOr_r" else (0.0, max(bound, 1e-9))
            ax.imshow(vals, origin="lower", cmap=cmap, vmin=vmin, vmax=vmax, aspect="auto")
            for i, yv in enumerate(grid.index):
                for j, xv in enumerate(grid.columns):
                    cell = sub[(sub[x] == xv) & (sub[y] == yv)]
                    if cell.empty or not np.isfinite(vals[i, j]):
                        continue
                    star = "*" if mark and bool(cell[mark].iloc[0]) else ""
                    ax.text(j, i, f"{vals[i, j]:.0f}{star}", ha="center", va="center", fontsize=8,
                            color="black" if cmap == "PuOr_r" or vals[i, j] > 0.55 * vmax else "white")
                    if box and bool(cell[box].iloc[0]):
                        ax.add_patch(plt.Rectangle((j - 0.45, i - 0.45), 0.9, 0.9, fill=False,
                                                   ec="cyan", lw=1.5))
            ax.set_xticks(range(len(grid.columns)), [f"{v:g}" for v in grid.columns])
            ax.set_yticks(range(len(grid.index)), [f"{v:g}" for v in grid.index])
            ax.set_xlabel(x.removeprefix("learner."))
            ax.set_ylabel(y.removeprefix("learner."))
            ax.set_title(f"{head}\n{label}" if label else head, fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def _paper_value(scenario: Any, key: str) -> Any:
    """The base scenario's value of a dotted sweep key (learner keys from the spec; the
    training-horizon axis ``hours``: the scenario's own length, the paper's 10 h)."""
    if key == HORIZON_KEY:
        return float(scenario.hours)
    head, _, name = key.partition(".")
    if head == "learner" and hasattr(scenario.learner, name):
        value = getattr(scenario.learner, name)
        return list(value) if isinstance(value, tuple) else value
    node: Any = scenario.to_mapping()
    for part in key.split("."):
        node = node[part]
    return node


def working_set(sweep_file: str | Path, store: str | Path) -> dict[str, Any]:
    """Select the working parameter set from an experiment sweep (the documented procedure).

    Loads the sweep and its results store, aggregates the trials (:func:`chain_table`)
    and applies :func:`select_working_set` with the base scenario's values as the
    paper's. Returns the ``[parameters]`` record and the ``[epsilon]`` overrides (only
    the parameters that differ from the paper's), or raises ``ModelError`` when no point
    holds.

    Examples
    --------
    >>> working_set("models/sweeps/vacancy_chains.toml", "no-such-store")  # doctest: +SKIP
    """
    from tavc_sched.sweeps.store import ResultStore

    spec = load_sweep(sweep_file)
    if spec.experiment is None:
        raise ModelError("not an experiment sweep ([sweep] experiment = ...)", file=str(sweep_file),
                         key="sweep.experiment")
    results = ResultStore(store).read()
    table = chain_table(results, spec.parameters)
    paper = {p: _paper_value(spec.base, p) for p in spec.parameters}
    axes = {p: list(spec.source.get("grid", {}).get(p, [])) for p in spec.parameters}
    row = select_working_set(table, paper, axes)
    if row is None:
        raise ModelError(f"no point of {len(table)} has every claim and learning effect holding",
                         file=str(sweep_file))
    changed = {p: _plain_value(row[p]) for p in spec.parameters if row[p] != paper[p]}
    horizon = changed.pop(HORIZON_KEY, None)
    measured = {c: _plain_value(row[c]) for c in table.columns
                if c.endswith(("_predicted_pct", "_left_pct", "_effect_p", "_effect_q", "_modal_p",
                               "_modal_q", "_runner_up", "_dedicated_pct", "_modal"))
                or c == "n_trials"}
    record = {
        "name": "working",
        "description": ("The sweep point nearest the paper's parameters at which the base, "
                        "vacancy and no-vacancy claims and their learning effects all hold"),
        "rule": WORKING_SET_RULE,
        "sweep": Path(sweep_file).as_posix(),
        "calibration_seed": int(spec.seed),
        "points": len(table),
        "points_holding": int(table["all_hold"].sum()),
        "paper": {k: _plain_value(v) for k, v in paper.items()},
        "changed": sorted([*changed, *([HORIZON_KEY] if horizon is not None else [])]),
        "calibration": measured,
    }
    out = {"parameters": record, "epsilon": changed}
    if horizon is not None:
        out["horizon"] = {"epsilon": float(horizon)}
    return out


def _plain_value(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    return v


def write_working_set(sweep_file: str | Path, store: str | Path, out: str | Path) -> Path:
    """Write :func:`working_set` as a parameter-set file, keeping its ``[softmax]`` table.

    Examples
    --------
    >>> write_working_set("models/sweeps/vacancy_chains.toml", "store", "w.toml")  # doctest: +SKIP
    """
    import tomli_w

    from tavc_sched.model.kinds import read_toml

    data = working_set(sweep_file, store)
    out = Path(out)
    if out.is_file():
        old = read_toml(out)  # the one TOML reader: a damaged file is an error naming it
        if "softmax" in old:
            data["softmax"] = old["softmax"]
            data["parameters"]["softmax"] = old.get("parameters", {}).get("softmax", {})
    text = ("# The working parameter set (tavc experiment NAME --parameters working).\n"
            "# Written by `tavc results STORE --working-set FILE` from the experiment sweep\n"
            "# named below ([epsilon]) and by paper_checks.softmax_scale ([softmax]); see\n"
            "# docs/learning.md. Do not edit by hand: rerun the procedures.\n")
    return write_text(out, text + tomli_w.dumps(data))

"""Replication probability: how often an experiment's claims hold on fresh seed sets.

A claim judged on one seed set (the paper's 20 trials) holds or fails by chance as well
as by design: the vacancy claim of Table 2 (3:2 over 2:3 at 90 %, paired, with its
learning effect) held on 3 of 6 fresh seed sets at 50 h and on 5 of 5 at 100 h. The
honest statement is a probability: :func:`replicate` runs an experiment (or several,
sharing their runs) on K independent seed sets at one or more training horizons and
reports, per claim and horizon, the fraction of sets on which it holds, with a
Clopper-Pearson ("exact") binomial interval at 90 % (:func:`binomial_interval`).

**Seed sets.** The K sets of a root R are the integers R, R + 1, ..., R + K - 1
(:func:`replication_seeds`); on set N every run of the experiment gets the root
``SeedSequence([N, scenario seed])``, exactly what ``tavc experiment NAME --seed N``
runs (:func:`~.running.run_seed`), so any one set can be rerun alone. The sets are
reproducible (the same K and root give the same sets, and K + 1 sets extend the K
ones), independent (``SeedSequence`` hashes its entropy: neighbouring integers give
unrelated streams), never the scenarios' own seeds, and independent of the number of
processes (a trial's numbers depend only on its seed).

**Each set is a learning curve.** At every horizon the set runs the experiment as
:func:`~.curves.learning_curve` does (the controls once, at the longest horizon, cut at
each H): at one horizon that is the experiment of ``tavc experiment NAME --hours H
--seed SET``.

**Resuming.** With ``out``, every trial is stored as it finishes
(``out/trials/seed-<SET>/<experiment>/``, the curve's stores) and every finished set's
judged claims in ``out/sets/seed-<SET>.json`` (written atomically). A rerun reads the
finished sets and the finished trials and runs only what is missing. A set's claims are
re-judged from its stored trials when the judging code changed since they were
written (:func:`judges_fingerprint`), so a fix of a judge needs no new trials.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched._io import save_figure, write_text, write_with

__all__ = ["REPLICATION_ROOT", "LEVEL", "CI_METHOD", "ReplicationResult", "replicate",
           "replication_seeds", "binomial_interval", "summarise", "replicated_onsets",
           "replication_figure", "judges_fingerprint"]

#: Root of the seed sets of ``tavc experiment NAME --replicate K`` when ``--seed`` does
#: not give one (fixed; far from the paper-horizon procedure's calibration and
#: validation sets, ``paper_checks.horizon``, and from the small ``--seed`` values).
REPLICATION_ROOT = 1_000_000
#: Confidence level of the replication probability's interval.
LEVEL = 0.90
#: The interval: Clopper-Pearson, from the binomial distribution itself (never narrower
#: than the level promises; ``scipy.stats.binomtest(...).proportion_ci(method="exact")``).
CI_METHOD = "Clopper-Pearson (exact)"
#: Seconds to wait for a Dask scheduler given by address.
CONNECT_TIMEOUT_S = 10
#: Columns of :attr:`ReplicationResult.table` and :attr:`ReplicationResult.summary`.
TABLE_COLUMNS = ("experiment", "claim", "horizon_h", "seed_set", "holds", "learning_effect",
                 "p", "effect_p")
SUMMARY_COLUMNS = ("experiment", "claim", "horizon_h", "k", "held", "probability", "ci_low",
                   "ci_high")
#: Version of the per-set files (``out/sets/seed-<SET>.json``).
_SET_FORMAT = 1


def replication_seeds(k: int, root: int = REPLICATION_ROOT) -> list[int]:
    """The first ``k`` seed sets of ``root``: ``root, root + 1, ..., root + k - 1``.

    Each is a ``--seed`` of ``tavc experiment`` (module docstring: why neighbouring
    integers are independent sets).

    Examples
    --------
    >>> replication_seeds(3, root=7)
    [7, 8, 9]
    >>> replication_seeds(2) == replication_seeds(5)[:2]
    True
    """
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
        raise ModelError(f"expected a positive number of seed sets, got {k!r}", key="replicate")
    if isinstance(root, bool) or not isinstance(root, int | np.integer) or root < 0:
        raise ModelError(f"expected a non-negative integer root, got {root!r}", key="seed")
    return [int(root) + i for i in range(int(k))]


def binomial_interval(held: int, k: int, level: float = LEVEL) -> tuple[float, float]:
    """The two-sided Clopper-Pearson interval of a proportion ``held / k`` at ``level``.

    Examples
    --------
    9 of 10: the lower bound solves P(X >= 9 | p) = 0.05, i.e.
    10 p^9 (1 - p) + p^10 = 0.05, p = 0.6058; the upper solves P(X <= 9 | p) = 0.05,
    1 - p^10 = 0.05, p = 0.95 ** (1/10) = 0.99488.

    >>> lo, hi = binomial_interval(9, 10)
    >>> round(lo, 4), round(hi, 5)
    (0.6058, 0.99488)
    >>> binomial_interval(10, 10)[1]
    1.0
    """
    from scipy.stats import binomtest

    if k < 1 or not 0 <= held <= k:
        raise ValueError(f"expected 0 <= held <= k and k >= 1, got {held} of {k}")
    ci = binomtest(int(held), int(k)).proportion_ci(confidence_level=level, method="exact")
    return float(ci.low), float(ci.high)


def summarise(table: pd.DataFrame, level: float = LEVEL) -> pd.DataFrame:
    """Per experiment, claim and horizon: ``k`` sets, ``held``, ``probability`` and its interval.

    Examples
    --------
    >>> t = pd.DataFrame({"experiment": "x", "claim": "c", "horizon_h": 10.0,
    ...                   "seed_set": [1, 2, 3, 4], "holds": [True, True, True, False]})
    >>> s = summarise(t)
    >>> int(s["k"].iloc[0]), int(s["held"].iloc[0]), float(s["probability"].iloc[0])
    (4, 3, 0.75)
    """
    rows = []
    if table.empty:
        return pd.DataFrame(columns=list(SUMMARY_COLUMNS))
    for (experiment, claim, h), sub in table.groupby(["experiment", "claim", "horizon_h"],
                                                     sort=False):
        k, held = len(sub), int(sub["holds"].astype(bool).sum())
        lo, hi = binomial_interval(held, k, level)
        rows.append({"experiment": experiment, "claim": claim, "horizon_h": float(h), "k": k,
                     "held": held, "probability": held / k, "ci_low": lo, "ci_high": hi})
    return (pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
            .sort_values(["experiment", "horizon_h"], kind="stable", ignore_index=True))


def replicated_onsets(summary: pd.DataFrame, threshold: float = 0.9) -> pd.DataFrame:
    """Per claim, the shortest horizon from which its probability is at least ``threshold``
    at every longer horizon (the curve's onset, :func:`~.curves.onsets`, of "replicates").

    Examples
    --------
    >>> s = pd.DataFrame({"experiment": "x", "claim": "c", "horizon_h": [10.0, 50.0, 100.0],
    ...                   "probability": [0.95, 0.5, 0.9]})
    >>> replicated_onsets(s)[["claim", "onset_h"]].values.tolist()
    [['c', 100.0]]
    """
    from tavc_sched.simulation.experiments.curves import onsets

    frames = []
    for experiment, sub in summary.groupby("experiment", sort=False):
        frames.append(onsets(sub.assign(holds=sub["probability"] >= threshold - 1e-12))
                      .assign(experiment=experiment))
    if not frames:
        return pd.DataFrame(columns=["experiment", "claim", "onset_h", "holds_at_h"])
    return pd.concat(frames, ignore_index=True)[["experiment", "claim", "onset_h", "holds_at_h"]]


def judges_fingerprint() -> str:
    """A hash of the code that judges the claims (the experiment module and the tests).

    A finished set's stored claims are reused only while it is unchanged.

    Examples
    --------
    >>> len(judges_fingerprint())
    16
    """
    from tavc_sched.simulation.analysis import stats
    from tavc_sched.simulation.experiments import curves, running, spec

    digest = hashlib.sha256()
    for module in (running, stats, curves, spec):
        digest.update(Path(module.__file__).read_bytes())
    return digest.hexdigest()[:16]


@dataclass
class ReplicationResult:
    """The claims of one or more experiments on K seed sets at one or more horizons.

    Attributes
    ----------
    table
        ``experiment, claim, horizon_h, seed_set, holds, learning_effect, p, effect_p``:
        one row per experiment, claim, horizon and seed set (the claim's verdict on that
        set, as ``tavc experiment NAME --hours H --seed SET`` judges it).
    summary
        ``experiment, claim, horizon_h, k, held, probability, ci_low, ci_high``: the
        replication probability ``held / k`` and its :data:`LEVEL` interval
        (:data:`CI_METHOD`).
    """

    experiments: tuple[str, ...]
    horizons: tuple[float, ...]
    parameters: str
    trials: dict[str, int]
    backend: str
    root: int | None
    seed_sets: list[int]
    table: pd.DataFrame
    summary: pd.DataFrame
    level: float = LEVEL
    ci_method: str = CI_METHOD
    resumed: list[int] = field(default_factory=list)

    @property
    def k(self) -> int:
        """The number of seed sets."""
        return len(self.seed_sets)

    def onsets(self, threshold: float = 0.9) -> pd.DataFrame:
        """:func:`replicated_onsets` of the summary."""
        return replicated_onsets(self.summary, threshold)

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-able data: what :meth:`to_json` gives."""
        return self.to_json()

    def to_json(self) -> dict[str, Any]:
        """JSON-able dict: the settings, then ``summary`` and ``table`` as lists of records.

        Keys: ``experiments``, ``horizons_h``, ``parameters``, ``trials`` (per experiment),
        ``backend``, ``k``, ``seed_root`` (``None`` when the sets were given), ``seed_sets``,
        ``level``, ``ci_method``, ``summary`` (records of :attr:`summary`) and ``table``
        (records of :attr:`table`).
        """
        from tavc_sched.simulation.experiments.running import _records

        return {"experiments": list(self.experiments), "horizons_h": list(self.horizons),
                "parameters": self.parameters, "trials": dict(self.trials),
                "backend": self.backend, "k": self.k, "seed_root": self.root,
                "seed_sets": list(self.seed_sets), "level": self.level,
                "ci_method": self.ci_method, "summary": _records(self.summary),
                "table": _records(self.table)}

    def figure(self, *, onset: tuple[float, float] | None = None) -> Any:
        """The replication figure (:func:`replication_figure`)."""
        return replication_figure(self, onset=onset)

    def save(self, directory: str | os.PathLike[str]) -> list[Path]:
        """Write ``replication_table.csv``, ``replication_summary.csv``, ``replication.json``
        and ``replication.png`` into ``directory``."""
        from tavc_sched._json import jsonable
        from tavc_sched._plot import pyplot

        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        written = [write_with(out / f"replication_{name}.csv",
                              lambda tmp, f=frame: f.to_csv(tmp, index=False))
                   for name, frame in (("table", self.table), ("summary", self.summary))]
        written.append(write_text(out / "replication.json",
                                  json.dumps(jsonable(self.to_json()), indent=1)))
        fig = self.figure()
        written.append(save_figure(fig, out / "replication.png", dpi=110, bbox_inches="tight"))
        pyplot().close(fig)
        return written


def replication_figure(result: ReplicationResult, *,
                       onset: tuple[float, float] | None = None) -> Any:
    """Replication probability against training time: one line per claim, its interval a band.

    ``onset`` (hours, low and high) shades a predicted onset of learning beside the
    curves (``docs/learning.md``, "The mechanism": 26-31 h for the paper's learners).

    Examples
    --------
    >>> t = pd.DataFrame({"experiment": "x", "claim": "c", "horizon_h": [10.0, 10.0, 20.0, 20.0],
    ...                   "seed_set": [1, 2, 1, 2], "holds": [True, False, True, True]})
    >>> r = ReplicationResult(("x",), (10.0, 20.0), "paper", {"x": 2}, "queueing", 0, [1, 2],
    ...                       t, summarise(t))
    >>> len(replication_figure(r).axes)
    1
    """
    from tavc_sched._plot import pyplot

    plt = pyplot()
    experiments = list(dict.fromkeys(result.summary["experiment"])) or list(result.experiments)
    n = max(1, len(experiments))
    cols = min(n, 2)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.2 * cols, 3.6 * rows), squeeze=False,
                             sharey=True)
    for ax, experiment in zip(axes.flat, experiments, strict=False):
        sub_all = result.summary[result.summary["experiment"] == experiment]
        for claim, sub in sub_all.groupby("claim", sort=False):
            _claim_line(ax, sub.sort_values("horizon_h"), str(claim))
        _replication_axes(ax, result, onset)
        ax.set_title(str(experiment), fontsize=9)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(f"Claims holding on {result.k} seed sets ({result.parameters} parameters; "
                 f"bands: {result.level:.0%} {result.ci_method} interval)", fontsize=9)
    fig.tight_layout()
    return fig


def _claim_line(ax: Any, sub: pd.DataFrame, label: str) -> None:
    """One claim's probability against the horizon, its interval as a band (or bars)."""
    line, = ax.plot(sub["horizon_h"], sub["probability"], marker="o", ms=3,
                    label=label if len(label) <= 48 else label[:45] + "...")
    if len(sub) > 1:
        ax.fill_between(sub["horizon_h"], sub["ci_low"], sub["ci_high"],
                        color=line.get_color(), alpha=0.08)
    else:
        ax.errorbar(sub["horizon_h"], sub["probability"],
                    yerr=[sub["probability"] - sub["ci_low"], sub["ci_high"] - sub["probability"]],
                    color=line.get_color(), capsize=3, ls="none")


def _replication_axes(ax: Any, result: ReplicationResult,
                      onset: tuple[float, float] | None) -> None:
    """The 90 % line, the predicted onset, the axes' scales, labels and legend."""
    ax.axhline(0.9, color="grey", lw=0.8, ls="--")
    if onset is not None:
        ax.axvspan(onset[0], onset[1], color="tab:orange", alpha=0.18, lw=0,
                   label=f"predicted onset {onset[0]:.0f}-{onset[1]:.0f} h")
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel("training horizon H (h)")
    ax.set_ylabel(f"replication probability (of {result.k})")
    horizons = sorted(result.summary["horizon_h"].unique()) or list(result.horizons)
    if len(horizons) > 1:
        ax.set_xscale("log")
        ax.set_xticks(list(horizons), [f"{h:g}" for h in horizons])
        ax.minorticks_off()
    ax.legend(fontsize=6.5, loc="lower right")


def _executor_of(scheduler: Any) -> tuple[Any, Any]:
    """``(executor, client to close)`` of a scheduler address or a ``distributed.Client``."""
    if scheduler is None:
        return None, None
    if isinstance(scheduler, str):
        from distributed import Client

        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ModelError(f"cannot reach a Dask scheduler at {scheduler} within "
                             f"{CONNECT_TIMEOUT_S} s ({reason}); start one with `dask "
                             "scheduler` or leave --scheduler out for local processes",
                             key="--scheduler") from None
        return client.get_executor(), client
    if hasattr(scheduler, "get_executor"):
        return scheduler.get_executor(), None
    raise TypeError(f"expected a scheduler address or a distributed.Client, got {scheduler!r}")


def _default_horizon(spec: Any, parameters: Any, scenario_dir: Path | None) -> float:
    """The length ``tavc experiment NAME`` runs the experiment at (the set's horizon, if any)."""
    from tavc_sched.simulation.experiments.running import _load, _parameter_set

    _, overrides = _parameter_set(parameters)
    scenario = _load(spec, spec.main, {}, scenario_dir)
    hours = (overrides.get("horizon") or {}).get(scenario.learner.selection)
    return float(scenario.hours if hours is None else hours)


def _key_claims(checks: pd.DataFrame) -> pd.DataFrame:
    """The checks with a claim name unique within the experiment (a repeated wording gets
    `` #2``, `` #3``...; the wording is the key, as in a learning curve)."""
    seen: dict[tuple[float, str], int] = {}
    names = []
    for h, claim in zip(checks["horizon_h"], checks["claim"], strict=True):
        n = seen[(h, claim)] = seen.get((h, claim), 0) + 1
        names.append(claim if n == 1 else f"{claim} #{n}")
    return checks.assign(claim=names)


def _set_rows(curve: Any, seed_set: int) -> list[dict[str, Any]]:
    claims = _key_claims(curve.claims)
    rows = []
    for row in claims.to_dict(orient="records"):
        effect = row.get("learning_effect")
        rows.append({"experiment": curve.experiment, "claim": str(row["claim"]),
                     "horizon_h": float(row["horizon_h"]), "seed_set": int(seed_set),
                     "holds": bool(row["holds"]),
                     "learning_effect": None if effect is None or pd.isna(effect) else bool(effect),
                     "p": _float(row.get("p")), "effect_p": _float(row.get("effect_p"))})
    return rows


def _float(v: Any) -> float | None:
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _say(progress: bool | TextIO, text: str) -> None:
    if progress is False:
        return
    stream = sys.stderr if progress is True else progress
    print(text, file=stream, flush=True)


def replicate(
    name: str | os.PathLike[str] | Any | Sequence[Any],
    *,
    seed_sets: int | Sequence[int],
    horizons: Sequence[float] | None = None,
    trials: int | None = None,
    parameters: str | Mapping[str, Mapping[str, Any]] = "paper",
    backend: str = "queueing",
    jobs: int | None = None,
    scheduler: Any = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool | TextIO = True,
    root: int = REPLICATION_ROOT,
    scenario_dir: str | os.PathLike[str] | None = None,
    keep_trials: bool = True,
) -> ReplicationResult:
    """Run experiment(s) ``name`` on K seed sets at every horizon; judge each claim on each.

    Parameters
    ----------
    name
        An experiment (a name, a file or an :class:`~.spec.ExperimentSpec`) or a sequence
        of them; the experiments of one seed set share their runs (vacancy and no-vacancy
        continue the same base trials).
    seed_sets
        K (the first K sets of ``root``, :func:`replication_seeds`) or the sets themselves.
    horizons
        Training horizons in hours (every run of the experiment that long); default the
        length ``tavc experiment NAME`` runs (the parameter set's horizon, if it has one).
    trials
        Trials per run on each set (default each experiment's, the paper's count).
    parameters, backend, scenario_dir
        As for :func:`~.running.run_experiment`.
    jobs
        Worker processes of the local pool (default all cores; 1: in this process).
    scheduler
        A Dask scheduler address (``tcp://host:8786``) or a ``distributed.Client``: the
        trials run on its workers instead of the local pool.
    out
        Directory for resumable stores (module docstring); ``None``: nothing stored.
    progress
        ``True``: a line per set and the trials' progress on stderr; ``False``: silent;
        or a stream.
    root
        Root of the seed sets when ``seed_sets`` is a count.
    keep_trials
        With ``out``: keep every set's trial logs (the default; a changed judge then
        re-judges them without running them again), or delete a set's logs once its
        verdicts are stored, so that the store holds one set's logs at most (a
        100-h replication writes about 370 MB of logs per set of the vacancy
        experiment). An interrupted set resumes trial by trial either way.

    Returns
    -------
    ReplicationResult

    Examples
    --------
    >>> r = replicate("base", seed_sets=2, horizons=(0.3,), trials=2, jobs=1, progress=False)
    >>> r.k, list(r.summary.columns)[:4]
    (2, ['experiment', 'claim', 'horizon_h', 'k'])
    """
    from tavc_sched.simulation.experiments.curves import _check_horizons
    from tavc_sched.simulation.experiments.running import _parameter_set
    from tavc_sched.simulation.experiments.spec import experiment_spec

    many = isinstance(name, Sequence) and not isinstance(name, str | bytes)
    specs = [experiment_spec(n) for n in (name if many else [name])]
    if not specs:
        raise ModelError("expected at least one experiment", key="experiment")
    sets, set_root = _seed_sets(seed_sets, root)
    sdir = None if scenario_dir is None else Path(scenario_dir)
    if horizons is None:
        hs_of = {s.name: [_default_horizon(s, parameters, sdir)] for s in specs}
    else:
        hs = _check_horizons(horizons)
        hs_of = {s.name: hs for s in specs}
    n_trials = {s.name: s.trials if trials is None else int(trials) for s in specs}
    set_name, _ = _parameter_set(parameters)
    base = None if out is None else Path(out)
    header = {"format": _SET_FORMAT, "experiments": [s.name for s in specs],
              "horizons_h": {k: list(v) for k, v in hs_of.items()}, "trials": n_trials,
              "backend": backend, "parameters": set_name, "judges": judges_fingerprint()}
    executor, client = _executor_of(scheduler)
    rows: list[dict[str, Any]] = []
    resumed: list[int] = []
    try:
        for i, seed in enumerate(sets, 1):
            path = None if base is None else base / "sets" / f"seed-{seed}.json"
            stored = _read_set(path, header)
            if stored is not None:
                rows.extend(stored)
                resumed.append(seed)
                _say(progress, f"replication: seed set {i}/{len(sets)} ({seed}) already done")
                continue
            _say(progress, f"replication: seed set {i}/{len(sets)} ({seed})")
            trials_at = None if base is None else base / "trials" / f"seed-{seed}"
            these = _one_set(specs, seed, trials_at, hs_of=hs_of, n_trials=n_trials,
                             parameters=parameters, backend=backend, jobs=jobs,
                             progress=progress, executor=executor, scenario_dir=sdir)
            if path is not None:
                path.parent.mkdir(parents=True, exist_ok=True)
                write_text(path, json.dumps({**header, "seed_set": seed, "rows": these},
                                            indent=1))
                if not keep_trials:  # the verdicts are stored: the logs are not needed
                    shutil.rmtree(trials_at, ignore_errors=True)
            rows.extend(these)
    finally:
        if client is not None:
            client.close()
    table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    all_h = sorted({h for v in hs_of.values() for h in v})
    return ReplicationResult(
        experiments=tuple(s.name for s in specs), horizons=tuple(all_h), parameters=set_name,
        trials=n_trials, backend=backend, root=set_root, seed_sets=sets, table=table,
        summary=summarise(table), resumed=resumed)


def _seed_sets(seed_sets: int | Sequence[int], root: int) -> tuple[list[int], int | None]:
    """The seed sets :func:`replicate` runs, and their root (None when given one by one)."""
    if isinstance(seed_sets, int | np.integer) and not isinstance(seed_sets, bool):
        return replication_seeds(int(seed_sets), root), int(root)
    sets = [int(s) for s in seed_sets]
    if not sets or len(set(sets)) != len(sets) or min(sets) < 0:
        raise ModelError(f"expected distinct non-negative seed sets, got {seed_sets!r}",
                         key="seed_sets")
    return sets, None


def _one_set(specs: Sequence[Any], seed: int, trials_at: Path | None, **options: Any
             ) -> list[dict[str, Any]]:
    """The verdict rows of every experiment of ``specs`` on seed set ``seed``: each one's
    learning curve at its horizons, the experiments of the set sharing their runs."""
    from tavc_sched.simulation.experiments.curves import learning_curve

    cache: dict[tuple, list[Any]] = {}  # one set's runs; the next set shares none
    these: list[dict[str, Any]] = []
    for spec in specs:
        curve = learning_curve(
            spec, horizons=options["hs_of"][spec.name], parameters=options["parameters"],
            seed=seed, trials=options["n_trials"][spec.name], backend=options["backend"],
            jobs=options["jobs"], out=None if trials_at is None else trials_at / spec.name,
            progress=options["progress"], cache=cache, executor=options["executor"],
            scenario_dir=options["scenario_dir"])
        these.extend(_set_rows(curve, seed))
        del curve
    return these


def _read_set(path: Path | None, header: Mapping[str, Any]) -> list[dict[str, Any]] | None:
    """A finished set's rows, if stored under the same settings and judges; else None."""
    if path is None or not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if any(data.get(k) != v for k, v in header.items()):
        return None
    return list(data.get("rows", []))

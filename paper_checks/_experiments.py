"""Shared machinery of the checks of Tables 1-4: run the experiments once, compare.

The experiments run once per ``tavc reproduce`` (shared through the context) and their
trials are stored under ``DIR/trials/<backend>/``, so an interrupted run resumes trial by
trial. ``--quick`` uses fewer and shorter trials; the verdicts then carry less power and
the report says so.
"""

from __future__ import annotations

from collections.abc import Mapping, Set
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from paper_checks._framework import CheckResult, Claim, Context, models_fingerprint
from tavc_sched.simulation.metrics import total_variation

#: ``--quick``: trials per run and hours per trial (convergence scales in proportion).
QUICK_TRIALS = 5
QUICK_HOURS = {"base": 4.0, "vacancy": 4.0, "no-vacancy": 4.0, "hand-coded": 4.0, "heterogeneous": 8.0}


def trials_dir(ctx: Context, backend: str, *, cross: bool = False) -> Path:
    """Where the trials of ``backend`` are stored: ``DIR/trials/<backend>/<kind>-<fp>``.

    ``kind`` is ``quick`` or ``full`` for the reproduce run's own experiments and
    ``cross-quick`` or ``cross`` for the other backend's base run of the backends check,
    which has other trial counts and hours and so needs a directory of its own (a trial
    store refuses to resume a different run).

    Examples
    --------
    >>> from pathlib import Path
    >>> ctx = Context(out=Path("D"), quick=True)
    >>> [trials_dir(ctx, "spatial", cross=c).parent.as_posix() for c in (False, True)]
    ['D/trials/spatial', 'D/trials/spatial']
    >>> [trials_dir(ctx, "spatial", cross=c).name.rsplit("-", 1)[0] for c in (False, True)]
    ['quick', 'cross-quick']
    """
    mode = "quick" if ctx.quick else "full"
    if cross:
        mode = "cross-quick" if ctx.quick else "cross"
    return ctx.out / "trials" / backend / f"{mode}-{models_fingerprint()}"


def experiment(ctx: Context, name: str):
    """The :class:`~tavc_sched.simulation.experiments.ExperimentResult` of ``name``."""
    from tavc_sched.simulation.experiments import run_experiment

    cache = ctx.shared("experiment-cache", dict)

    def make():
        options = {"backend": ctx.backend, "jobs": ctx.jobs, "progress": True, "cache": cache,
                   "out": trials_dir(ctx, ctx.backend)}
        if ctx.quick:
            options.update(trials=QUICK_TRIALS, hours=QUICK_HOURS[name])
        return run_experiment(name, **options)

    return ctx.shared(f"experiment:{name}", make)


def side_by_side(result, run: str, paper: Mapping[str, list], prefix: str) -> pd.DataFrame:
    """Paper mean/s.d. beside ours for one run, state by state."""
    ours = result.run_table(run).set_index("state")
    states = paper["states"]
    frame = pd.DataFrame({"state": states})
    frame[f"paper_{prefix}_mean"] = paper[f"{prefix}_mu"]
    if f"{prefix}_sd" in paper:
        frame[f"paper_{prefix}_sd"] = paper[f"{prefix}_sd"]
    frame[f"ours_{prefix}_mean"] = [float(ours["mean"].get(s, 0.0)) for s in states]
    frame[f"ours_{prefix}_sd"] = [float(ours["sd"].get(s, 0.0)) for s in states]
    return frame


def tv_claim(source: str, what: str, frame: pd.DataFrame, prefix: str) -> Claim:
    paper = dict(zip(frame.state, frame[f"paper_{prefix}_mean"], strict=True))
    ours = dict(zip(frame.state, frame[f"ours_{prefix}_mean"], strict=True))
    tv = total_variation(paper, ours)
    return Claim(source, f"{what}: distance between the paper's distribution and ours", "-",
                 f"TV = {tv:.1f} points", "reported, no criterion", "info", must_hold=False)


def experiment_claims(source: str, result, *, skip: Set[str] = frozenset()) -> list[Claim]:
    """The experiment's own measured claims (``checks`` frame) as report claims.

    Claims whose text is in ``skip`` are left out (a check reporting two experiments
    drops those the other experiment already makes about the same runs).
    """
    claims = []
    for row in result.checks.itertuples(index=False):
        if str(row.claim) in skip:
            continue
        claims.append(
            Claim(source, str(row.claim), str(row.expected), str(row.observed),
                  "as stated (Student's t at 90 %)" if "p <" in str(row.expected) else "as stated",
                  "pass" if bool(row.holds) else "fail")
        )
    return claims


def save_figures(ctx: Context, result, name: str, captions: Mapping[str, str]) -> dict[str, str]:
    """Save the experiment's figures as PNGs; return caption -> path relative to the report."""
    out = {}
    for key, fig in result.figures().items():
        path = ctx.figure_path(f"{name}_{key}")
        fig.savefig(path, dpi=100, bbox_inches="tight")
        plt.close(fig)
        out[captions.get(key, f"{name}: {key}")] = str(path.relative_to(ctx.out))
    return out


def quick_note(ctx: Context) -> list[str]:
    if not ctx.quick:
        return []
    return [f"--quick: {QUICK_TRIALS} trials per run and shorter trials than the paper's; "
            "significance tests have less power than with the paper's counts."]


def table_check(ctx: Context, *, name: str, title: str, experiment_name: str, source: str,
                paper: Mapping[str, list], rows: tuple[tuple[str, str], ...],
                captions: Mapping[str, str]) -> CheckResult:
    """One check of Tables 1-4: paper beside ours, the measured claims, TV distances."""
    result = experiment(ctx, experiment_name)
    tables, claims = {}, []
    for run, prefix in rows:
        frame = side_by_side(result, run, paper, prefix)
        tables[f"{run}_vs_paper"] = frame
        claims.append(tv_claim(source, run, frame, prefix))
    claims = experiment_claims(source, result) + claims
    tables["statistics"] = result.statistics
    if len(result.traversal_times):
        tables["traversal_times"] = result.traversal_times
    figures = save_figures(ctx, result, name, captions)
    notes = quick_note(ctx)
    perf = result.performance.groupby("run")["value_per_hour"].agg(["mean", "std"])
    notes.append("Performance (value per hour, stable period): "
                 + "; ".join(f"{r} {m:,.0f} (s.d. {s:,.0f})" for r, (m, s) in perf.iterrows()))
    return CheckResult(name, title, claims, tables=tables, figures=figures, notes=notes)


def mean_share(result, run: str, state: str) -> float:
    table = result.run_table(run).set_index("state")
    return float(table["mean"].get(state, np.nan))

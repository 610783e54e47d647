"""Shared machinery of the checks of Tables 1-4: run the experiments once, compare.

The experiments run once per ``tavc reproduce`` (shared through the context) and their
trials are stored under ``DIR/trials/<backend>/``, so an interrupted run resumes trial by
trial. ``--quick`` uses fewer and shorter trials; the verdicts then carry less power and
the report says so.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence, Set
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


def experiment(ctx: Context, name: str, parameters: str = "paper", seed: int | None = None):
    """The :class:`~tavc_sched.simulation.experiments.ExperimentResult` of ``name``.

    ``parameters`` and ``seed`` as in :func:`~tavc_sched.simulation.experiments.run_experiment`;
    ``seed=None`` uses the scenarios' own seeds, offset by the reproduce run's ``--seed``.
    """
    from tavc_sched.simulation.experiments import run_experiment

    cache = ctx.shared("experiment-cache", dict)
    if seed is None:
        seed = ctx.run_seed

    def make():
        options = {"backend": ctx.backend, "jobs": ctx.jobs, "progress": not ctx.quiet,
                   "cache": cache, "out": trials_dir(ctx, ctx.backend),
                   "parameters": parameters, "seed": seed}
        if ctx.quick:
            options.update(trials=QUICK_TRIALS, hours=QUICK_HOURS[name])
        return run_experiment(name, **options)

    return ctx.shared(f"experiment:{name}:{parameters}:{seed}", make)


def parameter_sets(ctx: Context, extra_seeds: Sequence[int] = ()) -> list[tuple[str, str, int | None]]:
    """The (label, parameter set, seed) triples a table check reports.

    Always the paper's parameters on the run's seeds; when ``models/parameters/working.toml``
    exists, also the working set on the same (validation) seeds, which its selection never
    saw, on the calibration seeds it was selected on, and on each of ``extra_seeds``
    (further validation sets).
    """
    from tavc_sched.simulation.experiments import PARAMETERS_DIR

    sets = [("paper", "paper", None)]
    path = PARAMETERS_DIR / "working.toml"
    if path.is_file():
        from tavc_sched.simulation.scenario import read_toml

        cal = int(read_toml(path)["parameters"]["calibration_seed"])
        sets += [("working, validation seeds", "working", None),
                 ("working, calibration seeds", "working", cal)]
        sets += [(f"working, validation seeds {s}", "working", s) for s in extra_seeds]
    return sets


def learning_note() -> str:
    """The criterion every claim about the learners is judged by (stated before the numbers)."""
    from tavc_sched.simulation.experiments import LEARNING_CRITERION

    return ("Criterion for claims about the learners: the paper's criterion " + LEARNING_CRITERION
            + ". The frozen twin runs the same scenario with the same seeds and learning rate "
            "0 (its Q-tables keep their random initial values; selection is unchanged), so "
            "whatever it also shows is not caused by learning.")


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


def experiment_claims(source: str, result, *, skip: Set[str] = frozenset(),
                      must_hold: bool = True) -> list[Claim]:
    """The experiment's own measured claims (``checks`` frame) as report claims.

    Claims whose text is in ``skip`` are left out (a check reporting two experiments
    drops those the other experiment already makes about the same runs).
    """
    claims = []
    for row in result.checks.itertuples(index=False):
        if str(row.claim) in skip:
            continue
        criterion = "as stated (Student's t at 90 %)" if "p <" in str(row.expected) else "as stated"
        if getattr(row, "learning_effect", None) is not None and not pd.isna(row.learning_effect):
            criterion += " + learning effect"
        claims.append(Claim(source, str(row.claim), str(row.expected), str(row.observed),
                            criterion, "pass" if bool(row.holds) else "fail",
                            must_hold=must_hold))
    return claims


def frozen_table(result, run: str) -> pd.DataFrame:
    """Per state: the learning run beside its frozen twin, and the two-sided p of each."""
    from tavc_sched.simulation.experiments import frozen_name

    twin = frozen_name(run)
    learn = result.run_table(run).set_index("state")
    frozen = result.run_table(twin).set_index("state")
    stat = result.statistics[(result.statistics["claim"] == "state shares: main vs frozen twin "
                                                             "(Student)")].set_index("state")
    states = list(learn.index) + [s for s in frozen.index if s not in learn.index]
    return pd.DataFrame({
        "state": states,
        "learning_mean": [float(learn["mean"].get(s, 0.0)) for s in states],
        "learning_sd": [float(learn["sd"].get(s, 0.0)) for s in states],
        "frozen_mean": [float(frozen["mean"].get(s, 0.0)) for s in states],
        "frozen_sd": [float(frozen["sd"].get(s, 0.0)) for s in states],
        "p_two_sided": [float(stat["p"].get(s, np.nan)) if len(stat) else np.nan for s in states],
    })


def census_table(result) -> pd.DataFrame:
    """The policy census of every learning run: ``run, time_h, policy, robots``."""
    frames = [c.assign(run=run) for run, c in result.census.items()]
    if not frames:
        return pd.DataFrame(columns=["run", "time_h", "policy", "robots"])
    out = pd.concat(frames, ignore_index=True)
    return out[["run", "time_h", "policy", "robots"]]


def save_figures(ctx: Context, result, name: str, captions: Mapping[str, str],
                 paper: Mapping[str, float] | None = None) -> dict[str, str]:
    """Save the experiment's figures as PNGs; return caption -> path relative to the report."""
    out = {}
    for key, fig in result.figures(paper=paper).items():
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
                captions: Mapping[str, str], extra_seeds: Sequence[int] = ()) -> CheckResult:
    """One check of Tables 1-4: paper beside ours, the measured claims, TV distances."""
    tables, claims, figures = {}, [], {}
    notes = [learning_note(), *quick_note(ctx)]
    for label, parameters, seed in parameter_sets(ctx, extra_seeds):
        result = experiment(ctx, experiment_name, parameters, seed)
        tag = "" if parameters == "paper" else f" [{label}]"
        suffix = "" if parameters == "paper" else "__" + label.replace(", ", "_").replace(" ", "_")
        src = source + tag
        if parameters == "paper":
            for run, prefix in rows:
                frame = side_by_side(result, run, paper, prefix)
                tables[f"{run}_vs_paper"] = frame
                claims.append(tv_claim(source, run, frame, prefix))
            tables["statistics"] = result.statistics
            if len(result.traversal_times):
                tables["traversal_times"] = result.traversal_times
            figures.update(save_figures(ctx, result, name, captions,
                                        paper=dict(zip(paper["states"], paper["tavc_mu"],
                                                       strict=True))))
        claims = experiment_claims(src, result, must_hold=parameters == "paper") + claims
        if result.spec.main in result.census:
            tables[f"{result.spec.main}_vs_frozen{suffix}"] = frozen_table(result, result.spec.main)
            tables[f"policy_census{suffix}"] = census_table(result)
        perf = result.performance.groupby("run")["value_per_hour"].agg(["mean", "std"])
        notes.append(f"Performance{tag} (value per hour, stable period): "
                     + "; ".join(f"{r} {m:,.0f} (s.d. {s:,.0f})" for r, (m, s) in perf.iterrows()))
    return CheckResult(name, title, claims, tables=tables, figures=figures, notes=notes)


def mean_share(result, run: str, state: str) -> float:
    table = result.run_table(run).set_index("state")
    return float(table["mean"].get(state, np.nan))

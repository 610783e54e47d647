"""Replication probability: how often the claims of Tables 1-3 hold on fresh seed sets.

A verdict on one seed set of 20 trials is one draw; a claim that holds on it may fail on
the next. This check reports, per learner claim and training horizon, the fraction of
independent seed sets (each of the paper's trial count) on which the claim holds, with
its 90 % Clopper-Pearson interval (:mod:`tavc_sched.simulation.experiments.replication`):

* **recorded**, at K = 10: the calibration sets the paper-horizon rule chose H on
  (``models/parameters/paper-horizon.toml``, written by ``python -m paper_checks.horizon
  --sets 10 --write FILE``), and the five validation sets no choice saw, at H;
* **run here**, at a small K that keeps ``tavc reproduce`` within its budget: the vacancy
  experiment (Table 2, the claim the old single-set rule overfitted) on sets of its own.

Both figures shade the onset of learning predicted by the mechanism of
``docs/learning.md`` (about 44 updates of the explored action at 1.4-1.7 per hour).
"""

from __future__ import annotations

import pandas as pd

from paper_checks._experiments import QUICK_HOURS, QUICK_TRIALS, trials_dir
from paper_checks._framework import CheckResult, Claim, Context, timed

NAME = "replication"
TITLE = "Replication probability: the claims of Tables 1-3 on independent seed sets"

#: The run here: K seed sets of the vacancy experiment at these horizons (``--quick``:
#: fewer trials and shorter runs, a smoke run of the same machinery).
LIVE_K = 3
LIVE_HORIZONS = (10.0, 50.0, 100.0)
QUICK_K = 2
#: The explored action's update rate in a robot's main state, measured (docs/learning.md).
EXPLORED_RATE_PER_H = (1.4, 1.7)


def predicted_onset() -> tuple[float, float]:
    """The onset of learning the mechanism predicts: updates needed over the rate (h).

    Examples
    --------
    >>> lo, hi = predicted_onset()
    >>> round(lo), round(hi)
    (26, 31)
    """
    from types import SimpleNamespace

    from paper_checks.check_learning import updates_needed

    need = updates_needed(SimpleNamespace(alpha=0.1, gamma=0.95))
    return need / EXPLORED_RATE_PER_H[1], need / EXPLORED_RATE_PER_H[0]


def recorded() -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """The paper-horizon file's calibration summary, validation records and header."""
    from tavc_sched.simulation.experiments.running import PARAMETERS_DIR
    from tavc_sched.simulation.scenario import read_toml

    path = PARAMETERS_DIR / "paper-horizon.toml"
    data = read_toml(path) if path.is_file() else {}
    params = data.get("parameters", {})
    return (pd.DataFrame(params.get("calibration", [])),
            pd.DataFrame(params.get("validation", [])), data)


def _recorded_figure(summary: pd.DataFrame, k: int):
    from tavc_sched.simulation.experiments.replication import ReplicationResult

    rep = ReplicationResult(tuple(dict.fromkeys(summary["experiment"])),
                            tuple(sorted(summary["horizon_h"].unique())), "paper", {},
                            "queueing", None, list(range(k)), pd.DataFrame(), summary)
    return rep.figure(onset=predicted_onset())


def _recorded_claims(summary: pd.DataFrame, validation: pd.DataFrame, h: float | None
                     ) -> list[Claim]:
    rows = []
    for (experiment, claim), sub in summary.groupby(["experiment", "claim"], sort=False):
        at = sub.sort_values("horizon_h")
        curve = ", ".join(f"{r.horizon_h:g} h {r.held}/{r.k}" for r in at.itertuples())
        rows.append(Claim(f"replication [{experiment}, recorded]", claim,
                          "holds on >= 90 % of the calibration sets from H on",
                          curve, "recorded: K = 10 calibration seed sets (paper-horizon file)",
                          "info", must_hold=False))
    if len(validation) and h is not None:
        for (experiment, claim), sub in validation.groupby(["experiment", "claim"], sort=False):
            held = int(sub["holds"].astype(bool).sum())
            rows.append(Claim(f"replication [{experiment}, validation at H = {h:g} h]", claim,
                              "holds on seed sets the choice never saw",
                              f"{held} of {len(sub)} sets", "recorded by python -m "
                              "paper_checks.horizon --validate", "info", must_hold=False))
    return rows


def _live(ctx: Context):
    from tavc_sched.simulation.experiments.replication import replicate

    k = QUICK_K if ctx.quick else LIVE_K
    horizons = ((QUICK_HOURS["vacancy"], 2 * QUICK_HOURS["vacancy"]) if ctx.quick
                else LIVE_HORIZONS)
    return replicate("vacancy", seed_sets=k, horizons=horizons,
                     trials=QUICK_TRIALS if ctx.quick else None, backend=ctx.backend,
                     jobs=ctx.jobs, out=trials_dir(ctx, ctx.backend) / "replication",
                     progress=not ctx.quiet, keep_trials=False)


@timed
def run(ctx: Context) -> CheckResult:
    """The recorded K = 10 replication of Tables 1-3 and a small-K replication run here."""
    from tavc_sched.simulation.experiments.running import parameter_overrides

    tables, figures, claims = {}, {}, []
    onset = predicted_onset()
    notes = [f"Predicted onset of learning (docs/learning.md, 'The mechanism'): "
             f"{onset[0]:.0f}-{onset[1]:.0f} h, shaded in both figures."]
    summary, validation, _ = recorded()
    h = parameter_overrides("paper-horizon")["horizon"].get("epsilon")
    if len(summary):
        k = int(summary["k"].max())
        tables["recorded_calibration"] = summary
        if len(validation):
            tables["recorded_validation"] = validation
        fig = _recorded_figure(summary, k)
        figures[f"Replication probability on the {k} calibration seed sets (recorded; "
                f"paper-horizon H = {h:g} h)"] = ctx.save_figure(fig, "replication_recorded")
        claims += _recorded_claims(summary, validation, h)
    else:
        notes.append("The paper-horizon file records no calibration sets: no recorded figure.")
    live = _live(ctx)
    tables["live_summary"] = live.summary
    tables["live_table"] = live.table
    figures[f"Replication probability of the vacancy experiment on {live.k} seed sets, run "
            "here"] = ctx.save_figure(live.figure(onset=onset), "replication_live")
    for (experiment, claim), sub in live.summary.groupby(["experiment", "claim"], sort=False):
        at = sub.sort_values("horizon_h")
        claims.append(Claim(f"replication [{experiment}, run here, K = {live.k}]", claim,
                            "-", ", ".join(f"{r.horizon_h:g} h {r.held}/{r.k} "
                                           f"[{r.ci_low:.2f}, {r.ci_high:.2f}]"
                                           for r in at.itertuples()),
                            f"seed sets {live.seed_sets[0]}-{live.seed_sets[-1]}; 90 % "
                            f"{live.ci_method} interval", "info", must_hold=False))
    notes.append(f"Run here: the vacancy experiment on seed sets {live.seed_sets} at "
                 f"{', '.join(f'{x:g}' for x in live.horizons)} h (K = {live.k}, the most "
                 "this run's time budget allows; the recorded figure has K = 10).")
    return CheckResult(NAME, TITLE, claims, tables=tables, figures=figures, notes=notes)


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))

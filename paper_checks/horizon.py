"""Choose the training horizon of the ``paper-horizon`` parameter set (a documented procedure).

The paper's learners, with the paper's parameters unchanged, show their learning effect
only after 20-30 h (``docs/learning.md``, "The mechanism"). ``paper-horizon`` keeps every
learner parameter of the paper and changes one thing, the training horizon H: every run
of an experiment (base, the runs that continue from it, their frozen twins and the
controls) is H hours long, as ``tavc experiment NAME --hours H`` runs it.

Rule (:data:`RULE`), applied on the calibration seed sets only (K = :data:`CALIBRATION_SETS`
sets derived from :data:`CALIBRATION_SEED`, :func:`calibration_seeds`; the scenarios' own
seeds and the validation sets are never used here): run the experiments of Tables 1-3
(``base``, ``vacancy``, ``no-vacancy``, the paper's 20 trials each) at every candidate
horizon on each of the K sets (:func:`tavc_sched.simulation.experiments.replication.replicate`:
each set is a learning curve) and judge every claim on every set as ``tavc experiment NAME
--hours H --seed SET`` judges it. A claim's *replication probability* at H is the
fraction of the K sets on which it holds. H is the shortest candidate at which every
learner claim of the three experiments holds on at least :data:`THRESHOLD` (90 %) of
the K sets, and also at every longer candidate (:func:`horizon_from_replication`). A
learner claim is a claim about the allocation or performance the learners reach that
the report judges together with a paired learning effect (:func:`learner_claims`): the
predicted state modal (above its runner-up, paired), above every other state, above
random, and performance above random. The vacancy experiment's "performance above
hand-coded" also carries a learning effect but is left out of the rule: it compares the
learners with a different controller (a fixed allocation that never explores), not
learning with its absence, and it fails at every horizon we ran; the report shows it at
H beside the others. Claims without a learning effect (the random control against the
binomial, the breakdown bookkeeping, "no-vacancy not different from vacancy") are
reported at H and do not choose it. The replication probabilities and their 90 %
Clopper-Pearson intervals of every learner claim at every candidate are recorded in the
file (``calibration``).

History, kept because it is evidence: the first version of this rule judged each claim
on its own at 90 %, with no correction for the 18 tests behind "every claim holds",
and chose 50 h. Before its validation was complete, the correction the project requires
of every selection over many tests was added; the corrected rule chooses 50 h too (all
18 tests pass Holm at 50 h on the calibration seeds), so the validation stands for both.

Why the single-set rule was replaced: both versions chose H on **one** calibration seed
set of 20 trials, and one set overfits. A claim that holds on one set at H may have
held by luck: an audit on fresh seed sets found the vacancy claim (Table 2: 3:2 over
2:3 at 90 %, paired, with its learning effect) filled on 3 of 6 sets at 50 h and on 5 of
5 at 100 h, so "holds at 50 h" was a coin toss, not a property of 50 h. A horizon chosen
by a procedure should hold again when the procedure is rerun with other seeds; the
rule now asks for that directly: each learner claim must replicate on at least 90 % of
K >= 10 independent calibration sets, and the choice is then checked on
:data:`VALIDATION_SETS` further sets it never saw (:func:`validate`). The Holm
correction of the single-set rule (:func:`holds_corrected`, :func:`horizon_from`) is kept
for the record; with K sets a chance pass at one set no longer chooses H, which is what
the correction guarded against.

The same rule on Table 4's heterogeneous experiment (softmax) gives its horizon, if any
candidate passes; otherwise the set leaves Table 4 at the paper's length and says so.

Cost: K sets x the candidates is about K learning curves per experiment. ``--out DIR``
stores every trial as it finishes and every finished seed set, so a rerun (after a
Ctrl-C, or after a fix of a claim's judge: the stored trials are re-judged) resumes;
``--jobs N`` runs trials on N local processes, ``--scheduler ADDRESS`` on a Dask cluster.
The numbers do not depend on either.

Run as::

    .venv/bin/python -m paper_checks.horizon --sets 10 --jobs 2 --out horizon-calibration \\
        --write models/parameters/paper-horizon.toml
    .venv/bin/python -m paper_checks.horizon --validate --jobs 2 \\
        --write models/parameters/paper-horizon.toml
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

#: Candidate horizons in hours, fixed before any run: the learning curve's default
#: horizons and, beyond 100 h, two longer ones in case 100 h does not suffice.
CANDIDATES_H = (10.0, 20.0, 30.0, 50.0, 75.0, 100.0, 150.0, 200.0)
#: Candidates for Table 4 (its trials are 25 h long in the paper's reading).
CANDIDATES_SOFTMAX_H = (25.0, 50.0, 100.0, 150.0, 200.0)
#: The root of the calibration seed sets (the working set's calibration seed too; never
#: the scenarios' own seeds): set i is ``CALIBRATION_SEED + i`` (:func:`calibration_seeds`).
CALIBRATION_SEED = 20261216
#: How many calibration seed sets K the rule asks its claims to replicate on.
CALIBRATION_SETS = 10
#: The replication probability every learner claim must reach (at H and every longer
#: candidate).
THRESHOLD = 0.90
#: The root of the validation seed sets, fixed before the choice and far from the
#: calibration sets (:func:`validation_seeds`).
VALIDATION_SEED = CALIBRATION_SEED + 100_000
#: How many validation sets :func:`validate` runs.
VALIDATION_SETS = 5
#: Tables 1-3's experiments (epsilon-greedy learners).
EPSILON_EXPERIMENTS = ("base", "vacancy", "no-vacancy")
#: Learner claims left out of the rule (see the module docstring).
EXCLUDED = ("performance above hand-coded (90 %)",)
RULE = ("The shortest candidate horizon at which every learner claim of Tables 1-3 (base, "
        "vacancy, no-vacancy: predicted state modal over its runner-up, above every other "
        "state, above random, performance above random; each with its paired learning "
        "effect, judged at 90 % as the report judges it) holds on at least 90 % of "
        f"K = {CALIBRATION_SETS} calibration seed sets (sets {CALIBRATION_SEED} to "
        f"{CALIBRATION_SEED + CALIBRATION_SETS - 1}, 20 trials each), and also at every "
        "longer candidate; 'performance above hand-coded' is reported, not used (another "
        "controller, not learning against its absence). Validated on "
        f"{VALIDATION_SETS} further seed sets the choice never saw.")


def calibration_seeds(k: int = CALIBRATION_SETS) -> list[int]:
    """The K calibration seed sets: ``CALIBRATION_SEED, CALIBRATION_SEED + 1, ...``.

    Examples
    --------
    >>> calibration_seeds(3)
    [20261216, 20261217, 20261218]
    """
    from tavc_sched.simulation.experiments.replication import replication_seeds

    return replication_seeds(k, root=CALIBRATION_SEED)


def validation_seeds(k: int = VALIDATION_SETS) -> list[int]:
    """The validation seed sets: none is a calibration set or the scenarios' own seeds.

    Examples
    --------
    >>> v = validation_seeds()
    >>> len(v), set(v) & set(calibration_seeds(1000))
    (5, set())
    """
    from tavc_sched.simulation.experiments.replication import replication_seeds

    return replication_seeds(k, root=VALIDATION_SEED)


def learner_claims(claims: pd.DataFrame) -> pd.DataFrame:
    """The rows of a curve's ``claims`` that the rule uses.

    Examples
    --------
    >>> c = pd.DataFrame({"claim": ["modal state", "performance above hand-coded (90 %)",
    ...                             "random matches the binomial baseline"],
    ...                   "learning_effect": [True, False, None], "holds": [True, False, True]})
    >>> learner_claims(c)["claim"].tolist()
    ['modal state']
    """
    has_effect = claims["learning_effect"].map(lambda v: v is not None and not pd.isna(v))
    return claims[has_effect & ~claims["claim"].isin(EXCLUDED)]


def holds_corrected(claims: pd.DataFrame, alpha: float = 0.10) -> bool:
    """Whether every learner claim holds once the many tests behind them are corrected.

    The family is every distinct test behind the learner claims of one horizon: each
    claim's criterion (``p``) and each learning effect (``effect_p``, once per effect and
    experiment). Holm's correction at ``alpha`` (family-wise) must pass them all; a
    modal claim whose predicted state is not even the largest mean enters with p = 1.

    Examples
    --------
    Two criteria and one effect, p = 0.01, 0.02, 0.04: Holm multiplies by 3, 2 and 1,
    giving 0.03, 0.04, 0.04; all below 0.10. With a fourth test at 0.09 the smallest is
    multiplied by 4 and the 0.09 stays 0.09: still all below.

    >>> c = pd.DataFrame({"experiment": "base", "claim": ["a", "b"], "p": [0.01, 0.02],
    ...                   "effect": ["predicted_share"] * 2, "effect_p": [0.04, 0.04]})
    >>> holds_corrected(c)
    True
    >>> holds_corrected(c.assign(p=[0.01, 0.2]))
    False
    """
    from tavc_sched.simulation.analysis.stats import holm

    tests: dict[tuple, float] = {}
    for row in claims.itertuples(index=False):
        tests[(row.experiment, "criterion", row.claim)] = 1.0 if pd.isna(row.p) else float(row.p)
        tests[(row.experiment, "effect", row.effect)] = (
            1.0 if pd.isna(row.effect_p) else float(row.effect_p))
    if not tests:
        return False
    return bool((holm(list(tests.values())) < alpha).all())


def horizon_from(curves: Sequence[Any]) -> tuple[float | None, pd.DataFrame]:
    """The single-set rule (replaced, kept for the record) on learning curves: H and a table.

    The table has, per candidate horizon, ``learner_claims`` (how many), ``held``
    (holding one by one at 90 %) and ``holds_corrected`` (:func:`holds_corrected` over
    every experiment's learner claims at that horizon). H is the shortest horizon from
    which ``holds_corrected`` is true at every longer candidate.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> def claims(p):
    ...     return pd.DataFrame({"horizon_h": [10.0, 50.0], "claim": "modal state",
    ...                          "learning_effect": [True, True], "holds": [p[0] < 0.1, True],
    ...                          "p": p, "effect": "predicted_share", "effect_p": [0.01, 0.01]})
    >>> h, table = horizon_from([SimpleNamespace(experiment="base", claims=claims([0.5, 0.01]))])
    >>> h, table["holds_corrected"].tolist()
    (50.0, [False, True])
    """
    from tavc_sched.simulation.experiments.curves import onsets

    frames = [learner_claims(curve.claims).assign(experiment=curve.experiment)
              for curve in curves]
    every = pd.concat(frames, ignore_index=True)
    rows = []
    for h, sub in every.groupby("horizon_h", sort=True):
        rows.append({"horizon_h": float(h), "learner_claims": len(sub),
                     "held": int(sub["holds"].astype(bool).sum()),
                     "holds_corrected": holds_corrected(sub)})
    table = pd.DataFrame(rows, columns=["horizon_h", "learner_claims", "held",
                                        "holds_corrected"])
    if table.empty:
        return None, table
    onset = onsets(table.assign(claim="all", holds=table["holds_corrected"]))["onset_h"].iloc[0]
    return (None if pd.isna(onset) else float(onset)), table


def claim_onsets(curves: Sequence[Any]) -> pd.DataFrame:
    """Per experiment and learner claim, its onset on one curve (the single-set rule's report)."""
    from tavc_sched.simulation.experiments.curves import onsets

    rows = [onsets(learner_claims(c.claims)).assign(experiment=c.experiment) for c in curves]
    return pd.concat(rows, ignore_index=True)[["experiment", "claim", "onset_h", "holds_at_h"]]


def horizon_from_replication(table: pd.DataFrame, threshold: float = THRESHOLD
                             ) -> tuple[float | None, pd.DataFrame]:
    """The rule applied to per-set outcomes; returns H (or None) and a per-horizon table.

    ``table`` is a :class:`~tavc_sched.simulation.experiments.replication.ReplicationResult`
    's ``table`` (``experiment, claim, horizon_h, seed_set, holds, learning_effect``).
    Per candidate horizon: ``learner_claims`` (how many), ``replicated`` (how many hold on
    at least ``threshold`` of the sets), ``min_probability`` and ``all_replicate``. H is
    the shortest horizon at which ``all_replicate`` is true and stays true at every
    longer one.

    Examples
    --------
    Two claims on 10 sets at three horizons; claim b holds on 9 of 10 at 50 h (0.9 is
    enough), claim a on 10 of 10 at 20 h but on 8 of 10 at 50 h, so 20 h is not H:

    >>> def rows(claim, h, held):
    ...     return [{"experiment": "base", "claim": claim, "horizon_h": h, "seed_set": i,
    ...              "holds": i < held, "learning_effect": True} for i in range(10)]
    >>> t = pd.DataFrame(rows("a", 20.0, 10) + rows("b", 20.0, 9) + rows("a", 50.0, 8)
    ...                  + rows("b", 50.0, 9) + rows("a", 100.0, 10) + rows("b", 100.0, 10))
    >>> h, per = horizon_from_replication(t)
    >>> h, per["all_replicate"].tolist()
    (100.0, [True, False, True])
    """
    from tavc_sched.simulation.experiments.curves import onsets
    from tavc_sched.simulation.experiments.replication import summarise

    summary = summarise(learner_claims(table))
    rows = []
    for h, sub in summary.groupby("horizon_h", sort=True):
        ok = sub["probability"] >= threshold - 1e-12
        rows.append({"horizon_h": float(h), "learner_claims": len(sub),
                     "replicated": int(ok.sum()), "min_probability": float(sub["probability"].min()),
                     "all_replicate": bool(ok.all())})
    per = pd.DataFrame(rows, columns=["horizon_h", "learner_claims", "replicated",
                                      "min_probability", "all_replicate"])
    if per.empty:
        return None, per
    onset = onsets(per.assign(claim="all", holds=per["all_replicate"]))["onset_h"].iloc[0]
    return (None if pd.isna(onset) else float(onset)), per


def choose(*, out: str | Path | None = None, jobs: int | None = None, progress: bool = True,
           sets: int = CALIBRATION_SETS, trials: int | None = None,
           scheduler: Any = None, candidates: Sequence[float] | None = None,
           softmax_candidates: Sequence[float] | None = None, softmax: bool = True,
           experiments: Sequence[str] = EPSILON_EXPERIMENTS) -> dict[str, Any]:
    """Run the experiments on the calibration sets at every candidate and apply the rule.

    ``sets`` is K (at least 10 for the shipped file); ``trials`` overrides the paper's
    trial count (tests only); ``softmax=False`` leaves Table 4 out; ``candidates``
    (default :data:`CANDIDATES_H`), ``softmax_candidates`` (default
    :data:`CANDIDATES_SOFTMAX_H`) and ``experiments`` are for timing a part of the run. Returns ``epsilon``
    and ``softmax`` (H or None), ``horizons`` (the per-horizon tables), ``calibration`` (per
    learner claim and candidate: ``k, held, probability, ci_low, ci_high``), ``onsets``
    and ``replications`` (the :class:`ReplicationResult` objects).

    Examples
    --------
    >>> c = choose(sets=2, trials=2, candidates=(0.3,), softmax=False,
    ...            experiments=("base",), jobs=1, progress=False)
    >>> c["epsilon"], c["calibration"]["k"].unique().tolist()
    (None, [2])
    """
    from tavc_sched.simulation.experiments.replication import replicate, summarise

    base = None if out is None else Path(out)
    seeds = calibration_seeds(sets)
    if set(seeds) & set(validation_seeds()):
        raise ValueError("calibration and validation seed sets overlap")

    def run(names: Any, hs: Sequence[float], where: str) -> Any:
        return replicate(names, seed_sets=seeds, horizons=hs, trials=trials, jobs=jobs,
                         scheduler=scheduler, progress=progress,
                         out=None if base is None else base / where)

    reps = {"epsilon": run(list(experiments),
                           CANDIDATES_H if candidates is None else candidates, "epsilon")}
    if softmax:
        reps["softmax"] = run(["heterogeneous"], CANDIDATES_SOFTMAX_H
                              if softmax_candidates is None else softmax_candidates, "softmax")
    chosen, horizons, calibration, onsets_ = {}, [], [], []
    for rule, rep in reps.items():
        chosen[rule], per = horizon_from_replication(rep.table)
        horizons.append(per.assign(rule=rule))
        summary = summarise(learner_claims(rep.table))
        calibration.append(summary.assign(rule=rule))
        onsets_.append(replicated_claim_onsets(summary).assign(rule=rule))
    return {"epsilon": chosen["epsilon"], "softmax": chosen.get("softmax"),
            "sets": seeds,
            "horizons": pd.concat(horizons, ignore_index=True),
            "calibration": pd.concat(calibration, ignore_index=True),
            "onsets": pd.concat(onsets_, ignore_index=True),
            "replications": list(reps.values())}


def replicated_claim_onsets(summary: pd.DataFrame, threshold: float = THRESHOLD) -> pd.DataFrame:
    """Per experiment and learner claim: from which candidate it replicates (for the report).

    ``onset_h`` is the shortest candidate from which its probability is at least
    ``threshold`` at every longer one; ``holds_at_h`` the candidates where it is.

    Examples
    --------
    >>> s = pd.DataFrame({"experiment": "base", "claim": "modal state",
    ...                   "horizon_h": [10.0, 50.0], "probability": [0.4, 1.0]})
    >>> replicated_claim_onsets(s)["onset_h"].tolist()
    [50.0]
    """
    from tavc_sched.simulation.experiments.replication import replicated_onsets

    return replicated_onsets(summary, threshold)


def validate(*, parameters: str = "paper-horizon", seeds: Sequence[int] | None = None,
             jobs: int | None = None, progress: bool = True, out: str | Path | None = None,
             scheduler: Any = None, trials: int | None = None) -> pd.DataFrame:
    """Run Tables 1-3 with a parameter set on every validation seed set.

    ``seeds`` default :func:`validation_seeds` (never a calibration set, never the
    scenarios' own seeds). Each experiment runs at the set's horizon, as ``tavc
    experiment NAME --parameters paper-horizon --seed SET`` runs it. Returns one row per
    seed set, experiment and learner claim: ``seed_set``, ``experiment``, ``claim``,
    ``holds``, ``p`` and ``effect_p``; ``--validate --write`` records them in the
    parameter file and the report shows them as recorded (``tavc reproduce --seed N``
    reruns everything on set N).

    Examples
    --------
    >>> v = validate(seeds=[7], trials=2, jobs=1, progress=False)  # doctest: +SKIP
    >>> sorted(v["experiment"].unique())                            # doctest: +SKIP
    ['base', 'no-vacancy', 'vacancy']
    """
    from tavc_sched.simulation.experiments.replication import replicate

    seeds = validation_seeds() if seeds is None else list(seeds)
    rep = replicate(list(EPSILON_EXPERIMENTS), seed_sets=seeds, horizons=None,
                    parameters=parameters, trials=trials, jobs=jobs, scheduler=scheduler,
                    progress=progress, out=out)
    table = learner_claims(rep.table)
    return table[["seed_set", "experiment", "claim", "holds", "p", "effect_p"]].reset_index(
        drop=True)


def validation_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per experiment and learner claim: on how many validation sets it holds, with the
    90 % Clopper-Pearson interval of that fraction.

    Examples
    --------
    >>> t = pd.DataFrame({"seed_set": [1, 2], "experiment": "base", "claim": "c",
    ...                   "holds": [True, False]})
    >>> validation_summary(t)[["held", "k"]].values.tolist()
    [[1, 2]]
    """
    from tavc_sched.simulation.experiments.replication import summarise

    return summarise(table.assign(horizon_h=0.0)).drop(columns="horizon_h")


def _plain(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return "none"
    if hasattr(v, "item"):
        return _plain(v.item())
    if isinstance(v, list):
        return [_plain(x) for x in v]
    return v


def write_validation(table: pd.DataFrame, path: str | Path) -> Path:
    """Record :func:`validate`'s table in the parameter file's ``[parameters] validation``."""
    import tomllib

    import tomli_w

    from tavc_sched._io import write_text

    path = Path(path)
    text = path.read_text(encoding="utf-8")
    data = tomllib.loads(text)
    data["parameters"]["validation"] = [
        {k: _plain(v) for k, v in row.items() if not (isinstance(v, float) and pd.isna(v))}
        for row in table.to_dict(orient="records")]
    head = "".join(line + "\n" for line in text.splitlines() if line.startswith("#"))
    return write_text(path, head + tomli_w.dumps(data))


def write(choice: dict[str, Any], path: str | Path) -> Path:
    """Write the ``paper-horizon`` parameter-set file from :func:`choose`'s result."""
    import tomli_w

    from tavc_sched._io import write_text

    if choice["epsilon"] is None:
        raise SystemExit("no candidate horizon satisfies the rule for Tables 1-3; nothing written")
    horizon = {"epsilon": choice["epsilon"]}
    if choice["softmax"] is not None:
        horizon["softmax"] = choice["softmax"]
    def records(frame: pd.DataFrame) -> list[dict[str, Any]]:
        return [{k: _plain(v) for k, v in row.items()} for row in frame.to_dict(orient="records")]

    onsets, horizons = records(choice["onsets"]), records(choice["horizons"])
    calibration = records(choice["calibration"])
    data = {
        "parameters": {
            "name": "paper-horizon",
            "description": ("The paper's learner parameters unchanged; only the training "
                            "horizon is longer"),
            "procedure": (f"python -m paper_checks.horizon --sets {len(choice['sets'])} "
                          "--write FILE"),
            "rule": RULE,
            "calibration_seed": CALIBRATION_SEED,
            "candidates_h": list(CANDIDATES_H),
            "candidates_softmax_h": list(CANDIDATES_SOFTMAX_H),
            "softmax": ("chosen by the same rule on Table 4" if choice["softmax"] is not None
                        else "no candidate passes the rule on Table 4: its experiment keeps "
                             "the paper's length"),
            "horizons": horizons,
            "onsets": onsets,
            "calibration": calibration,
        },
        "horizon": horizon,
    }
    head = ("# The paper-horizon parameter set (tavc experiment NAME --parameters paper-horizon):\n"
            "# the paper's learners, trained longer. Written by `python -m paper_checks.horizon\n"
            "# --write FILE` on the calibration seed sets (see docs/learning.md). Do not edit by\n"
            "# hand: rerun the procedure.\n")
    return write_text(path, head + tomli_w.dumps(data))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_checks.horizon",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--write", metavar="FILE", help="parameter-set file to write")
    parser.add_argument("--out", metavar="DIR", help="resumable trial and seed-set stores")
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a Dask scheduler whose workers run the trials")
    parser.add_argument("--sets", type=int, default=CALIBRATION_SETS,
                        help=f"calibration seed sets K (default {CALIBRATION_SETS}; the rule "
                             "asks for at least 10)")
    parser.add_argument("--trials", type=int, default=None,
                        help="trials per run (default the paper's; other counts are for tests)")
    parser.add_argument("--validate", action="store_true",
                        help="instead of choosing H: run the set in --write on every validation "
                             "seed set and record the outcome in that file")
    args = parser.parse_args(argv)
    if args.sets < 1:
        parser.error("--sets must be positive")
    if args.write and not args.validate and args.sets < 10:
        parser.error("the rule asks for at least 10 calibration sets before --write")
    if args.validate:
        table = validate(jobs=args.jobs, scheduler=args.scheduler, trials=args.trials,
                         out=None if args.out is None else Path(args.out) / "validation")
        with pd.option_context("display.width", 200, "display.max_colwidth", 60):
            print(table.to_string(index=False))
            print(validation_summary(table).to_string(index=False))
        if args.write:
            print(f"wrote {write_validation(table, args.write)}")
        return 0
    choice = choose(out=args.out, jobs=args.jobs, sets=args.sets, trials=args.trials,
                    scheduler=args.scheduler)
    with pd.option_context("display.width", 200, "display.max_colwidth", 70):
        print(choice["calibration"].to_string(index=False))
        print(choice["onsets"].to_string(index=False))
        print(choice["horizons"].to_string(index=False))
    print(f"H (Tables 1-3, epsilon-greedy): {choice['epsilon']}; "
          f"H (Table 4, softmax): {choice['softmax']}")
    if args.out:
        for rep in choice["replications"]:
            rep.save(Path(args.out) / "-".join(rep.experiments))
    if args.write:
        print(f"wrote {write(choice, args.write)}")
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())

"""Choose the training horizon of the ``paper-horizon`` parameter set (a documented procedure).

The paper's learners, with the paper's parameters unchanged, show their learning effect
only after 20-30 h (``docs/learning.md``, "The mechanism"). ``paper-horizon`` keeps every
learner parameter of the paper and changes one thing, the training horizon H: every run
of an experiment (base, the runs that continue from it, their frozen twins and the
controls) is H hours long, as ``tavc experiment NAME --hours H`` runs it.

Rule (:data:`RULE`), applied on the calibration seed set only (the scenarios' own seeds
and the further validation sets are never used here): for each candidate horizon, run
the experiments of Tables 1-3 (``base``, ``vacancy``, ``no-vacancy``) as a learning curve
(:func:`tavc_sched.simulation.experiments.curves.learning_curve`). At each candidate, the *learner
claims* of the three experiments must all hold once their tests are corrected together
(:func:`holds_corrected`: Holm, family-wise 10 %, over every criterion and every learning
effect behind them: 18 tests). H is the shortest candidate from which that is true at
every longer candidate. A learner claim is a claim about the allocation or performance
the learners reach that the report judges together with a paired learning effect: the
predicted state modal (above its runner-up, paired), above every other state, above
random, and performance above random. The vacancy experiment's "performance above
hand-coded" also carries a learning effect but is left out of the rule: it compares the
learners with a different controller (a fixed allocation that never explores), not
learning with its absence, and it fails at every horizon we ran; the report shows it at
H beside the others. Claims without a learning effect (the random control against the
binomial, the breakdown bookkeeping, "no-vacancy not different from vacancy") are
reported at H and do not choose it.

History, kept because it is evidence: the first version of this rule judged each claim
on its own at 90 %, with no correction for the 18 tests behind "every claim holds",
and chose 50 h. Before its validation was complete, the correction the project requires
of every selection over many tests was added; the corrected rule chooses 50 h too (all
18 tests pass Holm at 50 h on the calibration seeds), so the validation stands for both.

The same rule on Table 4's heterogeneous experiment (softmax) gives its horizon, if any
candidate passes; otherwise the set leaves Table 4 at the paper's length and says so.

Run as::

    .venv/bin/python -m paper_checks.horizon --out horizon-calibration \\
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
#: The calibration seed set (the working set's too; never the scenarios' own seeds).
CALIBRATION_SEED = 20261216
#: Tables 1-3's experiments (epsilon-greedy learners).
EPSILON_EXPERIMENTS = ("base", "vacancy", "no-vacancy")
#: Learner claims left out of the rule (see the module docstring).
EXCLUDED = ("performance above hand-coded (90 %)",)
RULE = ("The shortest candidate horizon from which, at that candidate and at every longer "
        "one, every learner claim of Tables 1-3 (base, vacancy, no-vacancy: predicted state "
        "modal over its runner-up, above every other state, above random, performance above "
        "random; each with its paired learning effect) holds with all 18 tests behind them "
        "corrected together (Holm, family-wise 10 %), on the calibration seed set; "
        "'performance above hand-coded' is reported, not used (another controller, not "
        "learning against its absence).")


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
    """The rule applied to learning curves; returns H (or None) and a per-horizon table.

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
    """Per experiment and learner claim, its onset (one test at a time, for the report)."""
    from tavc_sched.simulation.experiments.curves import onsets

    rows = [onsets(learner_claims(c.claims)).assign(experiment=c.experiment) for c in curves]
    return pd.concat(rows, ignore_index=True)[["experiment", "claim", "onset_h", "holds_at_h"]]


def choose(*, out: str | Path | None = None, jobs: int | None = None, progress: bool = True,
           seed: int = CALIBRATION_SEED) -> dict[str, Any]:
    """Run the calibration curves and apply the rule (epsilon-greedy and softmax)."""
    from tavc_sched.simulation.experiments.curves import learning_curve

    base = None if out is None else Path(out)
    cache: dict = {}
    eps = [learning_curve(name, horizons=CANDIDATES_H, seed=seed, jobs=jobs, progress=progress,
                          cache=cache, out=None if base is None else base / name)
           for name in EPSILON_EXPERIMENTS]
    soft = learning_curve("heterogeneous", horizons=CANDIDATES_SOFTMAX_H, seed=seed, jobs=jobs,
                          progress=progress, cache=cache,
                          out=None if base is None else base / "heterogeneous")
    h_eps, table_eps = horizon_from(eps)
    h_soft, table_soft = horizon_from([soft])
    return {"epsilon": h_eps, "softmax": h_soft,
            "horizons": pd.concat([table_eps.assign(rule="epsilon"),
                                   table_soft.assign(rule="softmax")], ignore_index=True),
            "onsets": pd.concat([claim_onsets(eps).assign(rule="epsilon"),
                                 claim_onsets([soft]).assign(rule="softmax")], ignore_index=True),
            "curves": [*eps, soft]}


#: The validation seed sets, fixed before the choice: the scenarios' own (None) and
#: ``--seed 1`` to ``5``. None of them is the calibration set.
VALIDATION_SEEDS = (None, 1, 2, 3, 4, 5)


def validate(*, parameters: str = "paper-horizon", seeds: Sequence[int | None] = VALIDATION_SEEDS,
             jobs: int | None = None, progress: bool = True) -> pd.DataFrame:
    """Run Tables 1-3 with a parameter set on every validation seed set.

    Returns one row per seed set, experiment and learner claim: ``seed_set`` (``None``:
    the scenarios' own), ``experiment``, ``claim``, ``holds``, ``p``, ``effect_p`` and
    ``observed``. ``tavc reproduce`` reruns the scenarios' seeds; the other sets are
    recorded in the parameter file by ``--validate --write`` and shown in the report
    as recorded (``tavc reproduce --seed N`` reruns everything on set N).
    """
    from tavc_sched.simulation.experiments.running import run_experiments

    rows = []
    for seed in seeds:
        results = run_experiments(list(EPSILON_EXPERIMENTS), parameters=parameters, seed=seed,
                                  jobs=jobs, progress=progress, lean=True)
        for name, r in results.items():
            for row in learner_claims(r.checks).itertuples(index=False):
                rows.append({"seed_set": "scenarios" if seed is None else int(seed),
                             "experiment": name, "claim": row.claim, "holds": bool(row.holds),
                             "p": row.p, "effect_p": row.effect_p,
                             "observed": str(row.observed)})
    return pd.DataFrame(rows)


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
    onsets = [{k: _plain(v) for k, v in row.items()}
              for row in choice["onsets"].to_dict(orient="records")]
    horizons = [{k: _plain(v) for k, v in row.items()}
                for row in choice["horizons"].to_dict(orient="records")]
    data = {
        "parameters": {
            "name": "paper-horizon",
            "description": ("The paper's learner parameters unchanged; only the training "
                            "horizon is longer"),
            "procedure": "python -m paper_checks.horizon --write FILE",
            "rule": RULE,
            "calibration_seed": CALIBRATION_SEED,
            "candidates_h": list(CANDIDATES_H),
            "candidates_softmax_h": list(CANDIDATES_SOFTMAX_H),
            "softmax": ("chosen by the same rule on Table 4" if choice["softmax"] is not None
                        else "no candidate passes the rule on Table 4: its experiment keeps "
                             "the paper's length"),
            "horizons": horizons,
            "onsets": onsets,
        },
        "horizon": horizon,
    }
    head = ("# The paper-horizon parameter set (tavc experiment NAME --parameters paper-horizon):\n"
            "# the paper's learners, trained longer. Written by `python -m paper_checks.horizon\n"
            "# --write FILE` on the calibration seeds (see docs/learning.md). Do not edit by\n"
            "# hand: rerun the procedure.\n")
    return write_text(path, head + tomli_w.dumps(data))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_checks.horizon",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--write", metavar="FILE", help="parameter-set file to write")
    parser.add_argument("--out", metavar="DIR", help="resumable trial stores")
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--validate", action="store_true",
                        help="instead of choosing H: run the set in --write on every validation "
                             "seed set and record the outcome in that file")
    args = parser.parse_args(argv)
    if args.validate:
        table = validate(jobs=args.jobs)
        with pd.option_context("display.width", 200, "display.max_colwidth", 60):
            print(table.drop(columns="observed").to_string(index=False))
        if args.write:
            print(f"wrote {write_validation(table, args.write)}")
        return 0
    choice = choose(out=args.out, jobs=args.jobs)
    with pd.option_context("display.width", 200, "display.max_colwidth", 70):
        print(choice["onsets"].to_string(index=False))
        print(choice["horizons"].to_string(index=False))
    print(f"H (Tables 1-3, epsilon-greedy): {choice['epsilon']}; "
          f"H (Table 4, softmax): {choice['softmax']}")
    if args.out:
        for curve in choice["curves"]:
            curve.save(Path(args.out) / curve.experiment / "curve")
    if args.write:
        print(f"wrote {write(choice, args.write)}")
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())

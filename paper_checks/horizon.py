"""Choose the training horizon of the ``paper-horizon`` parameter set (a documented procedure).

The paper's learners, with the paper's parameters unchanged, show their learning effect
only after 20-30 h (``docs/learning.md``, "The mechanism"). ``paper-horizon`` keeps every
learner parameter of the paper and changes one thing, the training horizon H: every run
of an experiment (base, the runs that continue from it, their frozen twins and the
controls) is H hours long, as ``tavc experiment NAME --hours H`` runs it.

Rule (:data:`RULE`), applied on the calibration seed set only (the scenarios' own seeds
and the further validation sets are never used here): for each candidate horizon, run
the experiments of Tables 1-3 (``base``, ``vacancy``, ``no-vacancy``) as a learning curve
(:func:`tavc_sched.simulation.curves.learning_curve`); H is the shortest candidate from
which every *learner claim* of Tables 1-3 holds at that candidate and at every longer one
(its onset, :func:`~tavc_sched.simulation.curves.onsets`). A learner claim is a claim about
the allocation or performance the learners reach that the report judges together with a
paired learning effect: the predicted state modal (above its runner-up, paired), above
every other state, above random, and performance above random. The vacancy experiment's
"performance above hand-coded" also carries a learning effect but is left out of the rule:
it compares the learners with a different controller (a fixed allocation that never
explores), not learning with its absence, and it fails at every horizon we ran; the
report shows it at H beside the others. Claims without a learning effect (the random
control against the binomial, the breakdown bookkeeping, "no-vacancy not different from
vacancy") are reported at H and do not choose it.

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
RULE = ("The shortest candidate horizon from which every learner claim of Tables 1-3 "
        "(base, vacancy, no-vacancy: predicted state modal over its runner-up, above every "
        "other state, above random, performance above random; each with its paired "
        "learning effect) holds at that candidate and at every longer one, on the "
        "calibration seed set; 'performance above hand-coded' is reported, not used "
        "(another controller, not learning against its absence).")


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


def horizon_from(curves: Sequence[Any]) -> tuple[float | None, pd.DataFrame]:
    """The rule applied to learning curves; returns H (or None) and the per-claim onsets.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> claims = pd.DataFrame({"horizon_h": [10.0, 50.0, 10.0, 50.0],
    ...                        "claim": ["modal state"] * 2 + ["3:3 share above random (90 %)"] * 2,
    ...                        "learning_effect": [False, True, True, True],
    ...                        "holds": [False, True, True, True]})
    >>> h, table = horizon_from([SimpleNamespace(experiment="base", claims=claims)])
    >>> h, table["onset_h"].tolist()
    (50.0, [50.0, 10.0])
    """
    from tavc_sched.simulation.curves import onsets

    rows = []
    for curve in curves:
        table = onsets(learner_claims(curve.claims))
        rows.append(table.assign(experiment=curve.experiment))
    table = pd.concat(rows, ignore_index=True)[["experiment", "claim", "onset_h", "holds_at_h"]]
    if table.empty or table["onset_h"].isna().any():
        return None, table
    return float(table["onset_h"].max()), table


def choose(*, out: str | Path | None = None, jobs: int | None = None, progress: bool = True,
           seed: int = CALIBRATION_SEED) -> dict[str, Any]:
    """Run the calibration curves and apply the rule (epsilon-greedy and softmax)."""
    from tavc_sched.simulation.curves import learning_curve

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
    return {"epsilon": h_eps, "softmax": h_soft, "onsets": pd.concat(
        [table_eps.assign(rule="epsilon"), table_soft.assign(rule="softmax")],
        ignore_index=True), "curves": [*eps, soft]}


def _plain(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return "none"
    if hasattr(v, "item"):
        return _plain(v.item())
    if isinstance(v, list):
        return [_plain(x) for x in v]
    return v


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
    args = parser.parse_args(argv)
    choice = choose(out=args.out, jobs=args.jobs)
    with pd.option_context("display.width", 200, "display.max_colwidth", 70):
        print(choice["onsets"].to_string(index=False))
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

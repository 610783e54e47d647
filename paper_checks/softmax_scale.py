"""Choose the softmax reward scale for Table 4 (a documented calibration procedure).

Softmax compares ``Q / τ``, so τ = 0.005 means nothing until the reward's unit is fixed.
The paper's Q-tables start in ±0.1 *in the unit of its rewards*, so the reward scale and
the Q-init scale are one choice: candidate ``k`` multiplies both the reward scale (1e-3,
value per millisecond) and the Q-init range (±0.1) by ``k``; the ratio of initial spread
to reward stays the paper's. The scale is chosen on the calibration seed set so that two
things look like the paper's Table 4:

* the **state-time s.d.**: the largest s.d. over the 16 states (the paper's is 7.4 points)
  and the **performance gain** over random allocation (the paper's 0.081 against 0.078 of
  target value per 10 s, +3.8 %);
* subject to a **per-decision non-greedy probability** of the converged robots (at the end
  of the trial, averaged over robots and circuit states) between 5 % (ε/|A| of the
  validation runs) and 50 % (random choice): "significant without being overwhelming".

Rule (:data:`RULE`): among the candidates whose non-greedy probability lies in that band and
whose performance gain is positive, the one with the smallest
``|log(sd_max / 7.4)| + |log(gain / 3.8)|``. Run as::

    .venv/bin/python -m paper_checks.softmax_scale --write models/parameters/working.toml

which writes the ``[softmax]`` table of the working parameter set and its record.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from paper_checks import paper_data as P

#: Candidate factors k on the reward scale and the Q-init range together: half-decade
#: steps. (The first grid, 0.1 to 10, put the choice at its lower edge, so it was extended
#: down to 0.01; the rule did not change.)
CANDIDATES = (0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0)
#: The calibration seed set (never the scenarios' own seeds, the validation set).
CALIBRATION_SEED = 20261216
#: The band of per-decision non-greedy probabilities that counts as "significant without
#: being overwhelming".
BAND = (0.05, 0.5)
RULE = ("Among the candidates k (reward scale 1e-3 k and Q-init ±0.1 k) whose converged "
        "robots' mean non-greedy probability lies in [0.05, 0.5] and whose performance is "
        "above random, the one with the smallest |log(sd_max / 7.4)| + |log(gain / 3.8 %)|, "
        "on the calibration seed set.")


def overrides(k: float) -> dict[str, dict[str, Any]]:
    """The parameter-set overrides of candidate ``k``.

    Examples
    --------
    >>> overrides(10.0)["softmax"]
    {'learner.reward_scale': 0.01, 'learner.q_init': [-1.0, 1.0]}
    >>> overrides(0.1)["softmax"]["learner.q_init"]    # not -0.010000000000000002
    [-0.01, 0.01]
    """
    def clean(x: float) -> float:
        # The products of decimal factors, as the file shows them (12 digits).
        return float(f"{x:.12g}")

    return {"epsilon": {}, "softmax": {"learner.reward_scale": clean(1e-3 * k),
                                       "learner.q_init": [clean(-0.1 * k), clean(0.1 * k)]}}


def non_greedy_probability(logs: Sequence[Any], tau: float) -> float:
    """Mean over robots and circuit states of ``1 - max_a softmax(Q(s, .) / tau)`` at the end.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> q = pd.DataFrame({"time_s": [1.0] * 4, "robot": [0] * 4, "state": [0, 0, 1, 1],
    ...                   "action": [0, 1, 0, 1], "q": [0.0, 0.0, 0.0, 0.0]})
    >>> non_greedy_probability([SimpleNamespace(q_snapshots=q)], 0.005)
    0.5
    """
    values = []
    for log in logs:
        q = log.q_snapshots
        q = q[(q["time_s"] == q["time_s"].max()) & (q["state"] >= 0)]
        for _, sub in q.groupby(["robot", "state"]):
            z = sub["q"].to_numpy(float) / tau
            p = np.exp(z - z.max())
            values.append(1.0 - p.max() / p.sum())
    return float(np.mean(values)) if values else math.nan


def measure(result) -> dict[str, float]:
    """The procedure's three figures for one heterogeneous experiment result."""
    main = result.run_table("heterogeneous")
    perf = result.performance.groupby("run")["value_per_hour"].mean()
    tau = float(result.logs["heterogeneous"][0].meta["learner"]["tau"])
    return {"non_greedy": non_greedy_probability(result.logs["heterogeneous"], tau),
            "sd_max": float(main["sd"].max()), "sd_mean": float(main["sd"].mean()),
            "gain_pct": 100.0 * (perf["heterogeneous"] / perf["heterogeneous-random"] - 1.0)}


def score(m: dict[str, float]) -> float:
    """The rule's distance to the paper (``inf`` outside the band or without a gain)."""
    if not BAND[0] <= m["non_greedy"] <= BAND[1] or not m["gain_pct"] > 0:
        return math.inf
    paper_sd = max(P.TABLE4["tavc_sd"])
    paper_gain = 100.0 * (P.TABLE4["performance_tavc"] / P.TABLE4["performance_random"] - 1.0)
    return abs(math.log(m["sd_max"] / paper_sd)) + abs(math.log(m["gain_pct"] / paper_gain))


def choose(*, jobs: int | None = None, progress: bool = True,
           candidates: Sequence[float] = CANDIDATES, seed: int = CALIBRATION_SEED) -> pd.DataFrame:
    """Run the heterogeneous experiment at every candidate on the calibration seeds."""
    from tavc_sched.simulation.experiments.running import run_experiment

    rows = []
    for k in candidates:
        r = run_experiment("heterogeneous", parameters=overrides(k), seed=seed, jobs=jobs,
                           progress=progress)
        m = measure(r)
        rows.append({"k": k, **m, "score": score(m)})
    return pd.DataFrame(rows)


def write(table: pd.DataFrame, path: str | Path) -> Path:
    """Store the chosen candidate as the ``[softmax]`` table of a parameter-set file."""
    import tomllib

    import tomli_w

    path = Path(path)
    best = table.loc[table["score"].idxmin()]
    if not math.isfinite(best["score"]):
        raise SystemExit("no candidate satisfies the rule; nothing written")
    data = tomllib.loads(path.read_text(encoding="utf-8")) if path.is_file() else {"parameters": {}}
    data["softmax"] = overrides(float(best["k"]))["softmax"]
    data.setdefault("parameters", {})["softmax"] = {
        "procedure": "python -m paper_checks.softmax_scale --write FILE", "rule": RULE,
        "calibration_seed": CALIBRATION_SEED, "chosen_k": float(best["k"]),
        "candidates": [{k: (float(v) if isinstance(v, float | np.floating) else v)
                        for k, v in row.items()} for row in table.to_dict(orient="records")],
    }
    head = "".join(line + "\n" for line in path.read_text(encoding="utf-8").splitlines()
                   if line.startswith("#")) if path.is_file() else ""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(head + tomli_w.dumps(data), encoding="utf-8")
    tmp.replace(path)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_checks.softmax_scale",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--write", metavar="FILE", help="parameter-set file to update")
    parser.add_argument("--jobs", type=int, default=None)
    args = parser.parse_args(argv)
    table = choose(jobs=args.jobs)
    with pd.option_context("display.width", 160):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if args.write:
        print(f"wrote {write(table, args.write)}")
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())

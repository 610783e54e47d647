"""Paper §2.3 (Theorem 1) and §4.3: classical instances and their interaction-dependent images agree.

The proof of Theorem 1 rewrites an ``R||ΣwC`` instance as an ``R_ID||ΣwC`` instance whose
interaction function looks up the job's own machine in the allocation; §4.3 does the same
for ``P2||ΣwC -> P_ID2||ΣwC``. The reduction is only correct if the optimal values agree.
On random instances of both families we compute

* the classical optimum (pruned enumeration with Smith's rule),
* the MILP optimum of the classical instance (cvxpy + HiGHS),
* the branch-and-bound optimum of the reduced, interaction-dependent instance,
* a brute force over every schedule of the reduced instance (evaluated by the event sweep),

and check that all four agree.

``run(rng=..., n_instances=...)`` returns a plain dict (the Part 1 contract);
``run(ctx)`` with a :class:`paper_checks._framework.Context` returns a ``CheckResult``
for ``tavc reproduce``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from paper_checks._framework import CheckResult, Claim, Context, timed, verdict
from tavc_sched._rng import RngLike, as_generator
from tavc_sched.scheduling.brute_force import brute_force
from tavc_sched.scheduling.reductions import (
    identical_problem,
    to_interaction_dependent,
    unrelated_problem,
)
from tavc_sched.scheduling.solvers import solve

NAME = "theorem1"
TITLE = "Theorem 1 and §4.3: R||ΣwC -> R_ID||ΣwC and P2||ΣwC -> P_ID2||ΣwC preserve the optimum"

#: (family, machines, job counts drawn from): brute force over schedules limits n.
_FAMILIES = (("R||ΣwC", 2, (3, 4)), ("R||ΣwC", 3, (2, 3)), ("P2||ΣwC", 2, (3, 4)))
_TOL = 1e-7


def agreement(rng: RngLike = None, n_instances: int = 10) -> dict[str, Any]:
    """Solve ``n_instances`` random instances per family four ways; report whether they agree.

    Returns
    -------
    dict
        ``rows`` (one dict per instance: family, n, m, classical, milp, bnb_reduced,
        brute_force_reduced, agree), ``n_instances``, ``all_agree`` and ``families``.

    Examples
    --------
    >>> out = agreement(rng=1, n_instances=1)
    >>> out["all_agree"], len(out["rows"])
    (True, 3)
    """
    gen = as_generator(rng)
    rows = []
    for family, m, sizes in _FAMILIES:
        for k in range(n_instances):
            n = int(gen.choice(sizes))
            w = gen.integers(1, 10, n).astype(float)
            if family.startswith("R"):
                classical = unrelated_problem(gen.integers(1, 30, (n, m)).astype(float), w)
            else:
                classical = identical_problem(gen.integers(1, 30, n).astype(float), w, m=2)
            reduced = to_interaction_dependent(classical)
            values = {
                "classical": solve(classical, "enumerate").objective,
                "milp": solve(classical, "milp").objective,
                "bnb_reduced": solve(reduced, "bnb").objective,
                "brute_force_reduced": brute_force(reduced)[0],
            }
            ref = values["classical"]
            agree = all(abs(v - ref) <= _TOL * max(1.0, abs(ref)) for v in values.values())
            rows.append({"family": family, "instance": k, "n": n, "m": m, **values, "agree": agree})
    return {
        "rows": rows,
        "n_instances": n_instances,
        "families": sorted({f for f, _, _ in _FAMILIES}),
        "all_agree": all(r["agree"] for r in rows),
    }


def run(ctx: Any = None, *, rng: RngLike = None, n_instances: int | None = None) -> Any:
    """Without ``ctx``: :func:`agreement` as a dict. With a ``Context``: a ``CheckResult``."""
    if ctx is None:
        return agreement(rng=rng, n_instances=10 if n_instances is None else n_instances)
    return _check(ctx, rng=rng, n_instances=n_instances)


@timed
def _check(ctx: Context, *, rng: RngLike = None, n_instances: int | None = None) -> CheckResult:
    """The ``CheckResult`` of :func:`run` with a ``Context`` (timed by the framework)."""
    count = n_instances or (3 if ctx.quick else 10)
    out = agreement(rng=ctx.seed if rng is None else rng, n_instances=count)
    table = pd.DataFrame(out["rows"])
    claims = []
    for family in out["families"]:
        part = table[table["family"] == family]
        ok = bool(part["agree"].all())
        claims.append(
            Claim(
                "§2.3 Theorem 1" if family.startswith("R") else "§4.3",
                f"{family} and its interaction-dependent image have the same optimum",
                "equal optima",
                f"{int(part['agree'].sum())}/{len(part)} instances agree "
                "(enumeration, MILP, B&B on reduced, brute force on reduced)",
                "all four equal to 1e-7",
                verdict(ok),
            )
        )
    notes = [
        "The reduced instances use a 'function' interaction that reads the job's own machine "
        "from the allocation, so the solvers treat them as interaction-dependent (B&B).",
    ]
    return CheckResult(NAME, TITLE, claims, tables={"theorem1": table}, notes=notes)


def _report(out: dict[str, Any]) -> str:
    table = pd.DataFrame(out["rows"])
    cols = ["family", "n", "m", "classical", "milp", "bnb_reduced", "brute_force_reduced", "agree"]
    lines = [TITLE, table[cols].to_string(index=False), f"all agree: {out['all_agree']}"]
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    result = agreement(rng=np.random.SeedSequence(20040501), n_instances=5)
    print(_report(result))
    sys.exit(0 if result["all_agree"] else 1)

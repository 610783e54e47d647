"""Certificates of optimality for R‖ΣwC that a third party can recheck.

Branch and price proves an optimum with Lagrangian bounds: for *any* job duals ``π``,

    L(π) = Σ_i π_i + Σ_j min(0, F_j(π)),   F_j(π) = min over job sets S on machine j of
                                            (cost of S in Smith's order on j) − Σ_{i ∈ S} π_i,

is a lower bound on every schedule, because each machine runs one set of jobs and, on a
machine, Smith's order (WSPT) is optimal. A branching node restricts which machine a job
may use, which only raises ``F_j``, so a node's duals (or any ancestor's) bound every
schedule of that node. A certificate lists the search tree (each split: job ``i`` only on
machine ``j`` / not on ``j``) and per solved node its duals; it holds when

* the schedule is a schedule (each job once) of the stated objective,
* the tree's leaves cover every schedule (each inner node splits in the two ways), and
* every leaf's best bound is at least the objective (rounded up to an integer when times
  and weights are integers, as the objective then is).

:func:`check_certificate` checks all three with its own dynamic programme (numpy only,
nothing of the solver): it does not trust the search that wrote the certificate.

Examples
--------
>>> from tavc_sched.scheduling.reductions import unrelated_problem
>>> from tavc_sched.scheduling.solvers import solve
>>> problem = unrelated_problem([[4, 6], [2, 5], [6, 2]], [3, 1, 2])
>>> cert = certificate(problem, solve(problem, solver="branch_price"))
>>> check = check_certificate(cert)
>>> check.valid, check.bound, cert["objective"]
(True, 22.0, 22.0)
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError

__all__ = ["certificate", "check_certificate", "CertificateCheck", "FORMAT"]

#: The ``format`` of a certificate file.
FORMAT = "tavc-sched R||sum wC certificate 1"


def certificate(problem: Any, result: Any) -> dict[str, Any]:
    """The JSON-able certificate of an optimal branch-and-price ``result`` of ``problem``.

    Holds the data (times ``p[i][j]``, weights), the schedule (per machine, its jobs in
    order), the objective, its exact re-evaluation (``semantics.evaluate``) and the tree
    with its duals. Raises :class:`~tavc_sched._errors.ModelError` when the result has
    none (another solver, a limit hit, or times that are not integers).
    """
    from tavc_sched.scheduling.semantics import evaluate
    from tavc_sched.scheduling.solvers._common import classical_data

    if getattr(result, "certificate", None) is None:
        raise ModelError(
            "no certificate: one is written for an optimal result of solver 'branch_price' "
            f"with integer times (this run: solver {result.solver!r}, status "
            f"{result.status!r}); try --solver branch_price", key="--certificate")
    p, w = classical_data(problem, "certificate")
    machines = [[int(step.job) for step in seq] for seq in result.schedule.sequences]
    return {
        "format": FORMAT,
        "problem": problem.name,
        "times": p.tolist(),
        "weights": w.tolist(),
        "schedule": machines,
        "objective": float(result.objective),
        "evaluation": float(evaluate(problem, result.schedule).objective),
        "integral": bool(result.certificate["integral"]),
        "tree": result.certificate["nodes"],
    }


@dataclass(frozen=True)
class CertificateCheck:
    """What :func:`check_certificate` found: valid or not, the bound it proved, why."""

    valid: bool
    bound: float
    reason: str


def _machine_bound(p: np.ndarray, w: np.ndarray, pi: np.ndarray, jobs: np.ndarray) -> float:
    """``min(0, F_j)``: the best set of ``jobs`` on one machine (times ``p``), sequenced by
    Smith's rule, against the duals (a DP over the total time so far)."""
    if len(jobs) == 0:
        return 0.0
    order = jobs[np.lexsort((jobs, p[jobs] / w[jobs]))]
    horizon = int(p[jobs].sum())
    dp = np.full(horizon + 1, math.inf)
    dp[0] = 0.0
    t = np.arange(horizon + 1, dtype=float)
    for i in order:
        d = int(p[i])
        take = np.full(horizon + 1, math.inf)
        take[d:] = dp[: horizon + 1 - d] + w[i] * t[d:] - pi[i]  # it completes at t
        dp = np.minimum(dp, take)
    return min(0.0, float(dp.min()))


def _lagrangian(p: np.ndarray, w: np.ndarray, pi: np.ndarray, allowed: np.ndarray) -> float:
    return float(pi.sum()) + sum(_machine_bound(p[:, j], w, pi, np.flatnonzero(allowed[:, j]))
                                 for j in range(p.shape[1]))


def _schedule_cost(p: np.ndarray, w: np.ndarray, machines: Sequence[Sequence[int]]) -> float:
    total = 0.0
    for j, seq in enumerate(machines):
        if seq:
            total += float(w[list(seq)] @ np.cumsum(p[list(seq), j]))
    return total


def _tree(nodes: Sequence[Mapping[str, Any]], n: int, m: int) -> tuple[dict, dict]:
    """Nodes by id and children by parent, checked to be a tree of two-way splits."""
    by_id = {int(node["id"]): node for node in nodes}
    roots = [i for i, node in by_id.items() if node.get("parent") is None]
    if len(by_id) != len(nodes) or len(roots) != 1:
        raise ValueError("the tree needs unique node ids and exactly one root")
    children: dict[int, list[int]] = {}
    for i, node in by_id.items():
        if node.get("parent") is not None:
            if int(node["parent"]) not in by_id:
                raise ValueError(f"node {i}'s parent {node['parent']} is not in the tree")
            children.setdefault(int(node["parent"]), []).append(i)
    for parent, kids in children.items():
        splits = sorted(tuple(by_id[k]["branch"]) for k in kids)
        if (len(kids) != 2 or splits[0][:2] != splits[1][:2] or [s[2] for s in splits] != [0, 1]
                or not (0 <= splits[0][0] < n and 0 <= splits[0][1] < m)):
            raise ValueError(f"node {parent} does not split in two (job only on a machine / "
                             "not on it), so its children need not cover its schedules")
    return by_id, children


def check_certificate(cert: Mapping[str, Any]) -> CertificateCheck:
    """Recheck a certificate from its own data, trusting nothing of the search.

    Examples
    --------
    >>> bad = {"format": FORMAT, "times": [[1.0]], "weights": [1.0], "schedule": [[0]],
    ...        "objective": 1.0, "tree": [{"id": 0, "parent": None, "branch": None,
    ...                                    "duals": [0.5]}]}
    >>> check_certificate(bad)   # duals 0.5 only prove 0.5, rounded up to 1: that holds
    CertificateCheck(valid=True, bound=1.0, reason='every leaf of 1 is bounded by 1 or more')
    >>> check_certificate({**bad, "objective": 2.0}).reason
    'the schedule costs 1, not the objective 2'
    """
    try:
        p = np.asarray(cert["times"], dtype=float)
        w = np.asarray(cert["weights"], dtype=float)
        n, m = p.shape
        objective = float(cert["objective"])
        machines = [list(map(int, seq)) for seq in cert["schedule"]]
        if cert.get("format") != FORMAT or len(w) != n or len(machines) != m:
            raise ValueError("not a certificate of this format, or its sizes disagree")
        if not (np.isfinite(p).all() and (p > 0).all() and np.isfinite(w).all()
                and (w > 0).all()) or not np.array_equal(p, np.rint(p)):
            raise ValueError("times must be positive integers and weights positive")
        by_id, children = _tree(cert["tree"], n, m)
    except (KeyError, TypeError, ValueError) as exc:
        return CertificateCheck(False, -math.inf, f"malformed: {exc}")
    if sorted(i for seq in machines for i in seq) != list(range(n)):
        return CertificateCheck(False, -math.inf, "the schedule does not run every job once")
    cost = _schedule_cost(p, w, machines)
    if not math.isclose(cost, objective, rel_tol=1e-9, abs_tol=1e-9):
        return CertificateCheck(False, -math.inf,
                                f"the schedule costs {cost:g}, not the objective {objective:g}")
    integral = bool(np.array_equal(w, np.rint(w)))  # recomputed: the file's flag is not trusted
    leaves = [i for i in by_id if i not in children]
    bound = math.inf
    for leaf in leaves:
        bound = min(bound, _leaf_bound(p, w, by_id, leaf, integral))
    if bound < objective - 1e-9 * max(1.0, abs(objective)):
        return CertificateCheck(False, bound, f"a leaf is bounded by {bound:g} only, below the "
                                              f"objective {objective:g}")
    return CertificateCheck(True, bound, f"every leaf of {len(leaves)} is bounded by "
                                         f"{objective:g} or more")


def _leaf_bound(p: np.ndarray, w: np.ndarray, by_id: Mapping[int, Any], leaf: int,
                integral: bool) -> float:
    """The best bound of ``leaf``: its own or any ancestor's duals, on its restrictions."""
    n, m = p.shape
    allowed = np.ones((n, m), dtype=bool)
    duals, node = [], by_id[leaf]
    while True:
        if node.get("duals") is not None:
            duals.append(np.asarray(node["duals"], dtype=float))
        if node.get("parent") is None:
            break
        i, j, side = (int(v) for v in node["branch"])
        if side == 1:
            allowed[i, :] = False
        allowed[i, j] = side == 1
        node = by_id[int(node["parent"])]
    if not allowed.any(axis=1).all():
        return math.inf  # a job with no machine left: the leaf holds no schedule
    best = max((_lagrangian(p, w, pi, allowed) for pi in duals if len(pi) == n),
               default=-math.inf)
    if integral and math.isfinite(best):
        best = float(math.ceil(best - 1e-6 * max(1.0, abs(best))))
    return best


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m tavc_sched.scheduling.certificate FILE``: 0 valid, 1 not, 2 unreadable."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1:
        print("usage: python -m tavc_sched.scheduling.certificate CERTIFICATE.json",
              file=sys.stderr)
        return 2
    try:
        with open(args[0], encoding="utf-8") as fh:
            cert = json.load(fh)
    except (OSError, ValueError) as exc:
        print(f"{args[0]}: cannot read a certificate ({exc})", file=sys.stderr)
        return 2
    check = check_certificate(cert)
    print(f"{args[0]}: {'valid' if check.valid else 'NOT valid'}: {check.reason}")
    return 0 if check.valid else 1


if __name__ == "__main__":
    sys.exit(main())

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
nothing of the solver): it does not trust the search that wrote the certificate, nor the
file. It is sound against any input: it reads every number strictly (finite, not a
string or a boolean, an integer in range where it indexes, lists of the right lengths,
node ids unique, parents forming one tree), names the first field that fails
(``tree[3].duals[2]: expected a finite number, got nan``), writes each comparison that
accepts so that a NaN fails it, and subtracts a bound on the floating-point rounding of
each Lagrangian bound, so that huge, cancelling duals cannot round their way to a proof.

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
from fractions import Fraction
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError

__all__ = ["certificate", "check_certificate", "CertificateCheck", "FORMAT", "MAX_HORIZON"]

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
    """What :func:`check_certificate` found: valid or not, the bound it proved, why.

    Attributes
    ----------
    valid : bool
        Whether the certificate proves its objective optimal.
    bound : float
        The least leaf bound proved (``-inf`` when the file could not be read that far).
    reason : str
        Why, in one line; a field of the file that cannot be read is named first, as in
        ``tree[3].duals[2]: expected a finite number, got nan``.
    """

    valid: bool
    bound: float
    reason: str


#: The longest machine (sum of its times) whose DP the checker runs: the DP holds a few
#: arrays of this many floats, so a file of huge times would otherwise exhaust memory.
#: Refusing is sound (the certificate is merely not accepted).
MAX_HORIZON = 1 << 22

#: Twice the unit roundoff of a double (2**-52) and the least normal double (2**-1022):
#: the terms of the rounding-error bound of :func:`_lagrangian`.
_EPS = float(np.finfo(float).eps)
_TINY = float(np.finfo(float).tiny)

#: Above this size a bound's intermediates could overflow: it then proves nothing.
_HUGE = 1e300

#: Python and numpy numbers; ``bool`` (and ``numpy.bool_``) are excluded separately, since
#: ``True`` is an ``int`` to Python but never a number a certificate writes.
_REAL = (int, float, np.integer, np.floating)


class _Malformed(ValueError):
    """A field of the certificate that is not what the check needs (named in the text)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")


def _show(value: Any) -> str:
    """``value`` for a message: its repr, cut to 40 characters (a file can hold anything)."""
    if isinstance(value, (float, np.floating)):
        value = float(value)  # 'nan', not 'np.float64(nan)'
    try:
        text = repr(value)
    except Exception:  # an int of more digits than Python prints, or worse: still a message
        text = f"<{type(value).__name__} too large to show>"
    return text if len(text) <= 40 else text[:37] + "..."


def _number(value: Any, field: str) -> float:
    """``value`` as a finite float, or :class:`_Malformed` naming ``field``.

    Strings are refused although ``float("nan")`` would read them, and so are booleans.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, _REAL):
        raise _Malformed(field, f"expected a finite number, got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:  # a Python int beyond the doubles
        raise _Malformed(field, "expected a finite number, got an integer beyond the "
                                "doubles") from None
    if not math.isfinite(x):
        raise _Malformed(field, f"expected a finite number, got {_show(x)}")
    return x


def _integer(value: Any, field: str, size: int | None = None) -> int:
    """``value`` if it is an int (not a bool, not a float), in ``0 .. size - 1`` if given.

    Indices and ids are written as JSON integers; taking ``1.0`` or ``True`` for ``1``
    would only widen what has to be argued sound, so they are refused.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise _Malformed(field, f"expected an integer, got {_show(value)}")
    k = int(value)
    if not -(2**63) <= k < 2**63:  # no index is that large, and messages can print k
        raise _Malformed(field, "expected an integer, got one beyond 64 bits")
    if size is not None and not 0 <= k < size:
        raise _Malformed(field, f"expected an integer in 0..{size - 1}, got {k}")
    return k


def _list(value: Any, field: str, length: int | None = None) -> list[Any]:
    """``value`` if it is a list (or tuple) of ``length`` entries when given."""
    if not isinstance(value, (list, tuple)):
        raise _Malformed(field, f"expected a list, got {_show(value)}")
    if length is not None and len(value) != length:
        raise _Malformed(field, f"expected {length} entries, got {len(value)}")
    return list(value)


def _get(mapping: Mapping[str, Any], key: str, field: str) -> Any:
    if key not in mapping:
        raise _Malformed(field, "missing")
    return mapping[key]


@dataclass(frozen=True)
class _Node:
    """One node of the tree as read: ``branch`` is (job, machine, side), ``where`` its
    place in the file (``tree[k]``) for messages."""

    id: int
    parent: int | None
    branch: tuple[int, int, int] | None
    duals: np.ndarray | None
    where: str


@dataclass(frozen=True)
class _Data:
    """A certificate read and checked for types, shapes and ranges (not yet for truth)."""

    p: np.ndarray
    w: np.ndarray
    machines: list[list[int]]
    objective: float
    evaluation: float | None
    nodes: list[_Node]


def _read(cert: Any) -> _Data:
    """Every field the check uses, read strictly; raises :class:`_Malformed` at the first
    that is missing, of the wrong type or shape, not finite, or out of range."""
    if not isinstance(cert, Mapping):
        raise _Malformed("certificate", f"expected a JSON object, got {_show(cert)}")
    fmt = cert.get("format")
    if not (isinstance(fmt, str) and fmt == FORMAT):
        raise _Malformed("format", f"not a certificate of this format ({FORMAT!r}), "
                                   f"got {_show(fmt)}")
    rows = _list(_get(cert, "times", "times"), "times")
    if not rows:
        raise _Malformed("times", "expected at least one job")
    n, m = len(rows), len(_list(rows[0], "times[0]"))
    if m == 0:
        raise _Malformed("times[0]", "expected at least one machine")
    p = np.empty((n, m))
    for i, row in enumerate(rows):
        for j, v in enumerate(_list(row, f"times[{i}]", m)):
            x = _number(v, f"times[{i}][{j}]")
            # The DP indexes by total time: times must be integers, and positive.
            if not (x >= 1.0 and x.is_integer()):
                raise _Malformed(f"times[{i}][{j}]", f"times must be positive integers, "
                                                     f"got {x!r}")
            p[i, j] = x
    for j in range(m):
        horizon = float(p[:, j].sum())
        if not horizon <= MAX_HORIZON:
            raise _Malformed(f"times (machine {j})", f"the times sum to {horizon:g}, more "
                                                     f"than the {MAX_HORIZON} this checker "
                                                     "rechecks")
    w = np.empty(n)
    for i, v in enumerate(_list(_get(cert, "weights", "weights"), "weights", n)):
        x = _number(v, f"weights[{i}]")
        if not x > 0.0:  # Smith's rule and the bound need positive weights
            raise _Malformed(f"weights[{i}]", f"weights must be positive, got {x!r}")
        w[i] = x
    machines = [[_integer(v, f"schedule[{j}][{k}]", n) for k, v in
                 enumerate(_list(seq, f"schedule[{j}]"))]
                for j, seq in enumerate(_list(_get(cert, "schedule", "schedule"),
                                              "schedule", m))]
    objective = _number(_get(cert, "objective", "objective"), "objective")
    evaluation = (_number(cert["evaluation"], "evaluation")
                  if cert.get("evaluation") is not None else None)
    return _Data(p, w, machines, objective, evaluation, _read_tree(cert, n, m))


def _read_tree(cert: Mapping[str, Any], n: int, m: int) -> list[_Node]:
    """The nodes of ``cert["tree"]``, checked to form one tree: unique ids, one root, every
    parent present and no cycle of parents (a leaf's walk to the root then ends)."""
    entries = _list(_get(cert, "tree", "tree"), "tree")
    if not entries:
        raise _Malformed("tree", "expected at least the root")
    nodes: list[_Node] = []
    first: dict[int, str] = {}
    for k, entry in enumerate(entries):
        where = f"tree[{k}]"
        if not isinstance(entry, Mapping):
            raise _Malformed(where, f"expected an object, got {_show(entry)}")
        node_id = _integer(_get(entry, "id", f"{where}.id"), f"{where}.id")
        if node_id in first:
            raise _Malformed(f"{where}.id", f"node {node_id} appears twice (also "
                                            f"{first[node_id]})")
        first[node_id] = where
        parent = entry.get("parent")
        branch: tuple[int, int, int] | None = None
        if parent is not None:
            parent = _integer(parent, f"{where}.parent")
            decision = _list(entry.get("branch"), f"{where}.branch", 3)
            branch = (_integer(decision[0], f"{where}.branch[0]", n),   # the job
                      _integer(decision[1], f"{where}.branch[1]", m),   # the machine
                      _integer(decision[2], f"{where}.branch[2]", 2))   # 1: only on it
        elif entry.get("branch") is not None:
            raise _Malformed(f"{where}.branch", f"the root has no branching decision, got "
                                                f"{_show(entry['branch'])}")
        duals = entry.get("duals")
        if duals is not None:
            duals = np.array([_number(v, f"{where}.duals[{i}]") for i, v in
                              enumerate(_list(duals, f"{where}.duals", n))])
        nodes.append(_Node(node_id, parent, branch, duals, where))
    by_id = {node.id: node for node in nodes}
    roots = [node for node in nodes if node.parent is None]
    if len(roots) != 1:
        raise _Malformed("tree", f"expected exactly one root (a node without a parent), "
                                 f"got {len(roots)}")
    for node in nodes:
        if node.parent is not None and node.parent not in by_id:
            raise _Malformed(f"{node.where}.parent", f"node {node.parent} is not in the tree")
    below_root = {roots[0].id}  # nodes whose chain of parents is known to reach the root
    for node in nodes:
        chain: list[int] = []
        current = node
        while current.id not in below_root:
            if current.id in chain:
                raise _Malformed(f"{node.where}.parent", f"node {node.id} is on or below a "
                                                         "cycle of parents, not below the root")
            chain.append(current.id)
            current = by_id[current.parent]  # type: ignore[index]  # not the root: has one
        below_root.update(chain)
    return nodes


def _children(nodes: Sequence[_Node]) -> dict[int, list[_Node]]:
    """Children by parent id, each parent checked to split in the two ways of a decision:
    then the children's schedules are exactly the parent's, and the leaves cover all."""
    children: dict[int, list[_Node]] = {}
    for node in nodes:
        if node.parent is not None:
            children.setdefault(node.parent, []).append(node)
    where = {node.id: node.where for node in nodes}
    for parent, kids in children.items():
        splits = sorted(kid.branch for kid in kids)  # type: ignore[type-var]  # not roots
        if not (len(kids) == 2 and splits[0][:2] == splits[1][:2]
                and splits[0][2] == 0 and splits[1][2] == 1):
            raise _Malformed(where[parent], f"node {parent} does not split in two (a job only "
                                            "on a machine / not on it), so its children need "
                                            "not cover its schedules")
    return children


def _machine_bound(p: np.ndarray, w: np.ndarray, pi: np.ndarray, jobs: np.ndarray) -> float:
    """``min(0, F_j)``: the best set of ``jobs`` on one machine (times ``p``), sequenced by
    Smith's rule, against the duals (a DP over the total time so far).

    Parameters
    ----------
    p, w, pi : numpy.ndarray
        The machine's integer times, the weights and the duals, one per job (finite).
    jobs : numpy.ndarray
        The jobs allowed on the machine.

    Returns
    -------
    float
        The DP's value in floating point (:func:`_lagrangian` bounds its rounding); NaN
        stays NaN, so that a caller's finiteness check sees it.
    """
    if len(jobs) == 0:
        return 0.0
    # Smith's order compared exactly (a float ratio could tie two jobs that differ, and a
    # wrong order costs more, which would raise F_j above the true minimum: unsound).
    order = sorted((int(i) for i in jobs), key=lambda i: (Fraction(float(p[i]))
                                                          / Fraction(float(w[i])), i))
    horizon = int(p[jobs].sum())
    dp = np.full(horizon + 1, math.inf)
    dp[0] = 0.0
    t = np.arange(horizon + 1, dtype=float)
    for i in order:
        d = int(p[i])
        take = np.full(horizon + 1, math.inf)
        take[d:] = dp[: horizon + 1 - d] + w[i] * t[d:] - pi[i]  # it completes at t
        dp = np.minimum(dp, take)
    low = float(dp.min())
    return 0.0 if low >= 0.0 else low  # written so that a NaN is returned, not 0


def _lagrangian(p: np.ndarray, w: np.ndarray, pi: np.ndarray, allowed: np.ndarray) -> float:
    """A certified lower bound from duals ``pi`` on the schedules that ``allowed`` permits.

    The floating-point value ``L`` of ``Σ π + Σ_j min(0, F_j)`` minus a bound on its
    rounding error, or ``-inf`` (proves nothing) when that is not finite.

    Why the error bound holds: rounding to nearest is monotone and the DP only adds,
    subtracts and takes minima, so by induction the computed ``F_j`` is at most the
    floating-point value of its best job set's own chain of ``3 n`` operations (times a
    weight, plus, minus a dual); each rounds by at most ``u = 2**-53`` of a magnitude at
    most ``A_j = Σ_{i allowed on j} (w_i H_j + |π_i|)`` (``H_j`` the machine's total
    time). The sums of the duals and of the machines add ``n + m + 1`` roundings of
    magnitudes at most ``Σ|π| + Σ_j A_j``. So the computed value exceeds the exact one by
    at most ``(3 n m + n + m + 2) u S`` with ``S = Σ|π| + Σ_j A_j``; the bound subtracts
    twice that (``eps = 2u``, which also covers the rounding of ``S`` itself and the
    second-order terms) plus an allowance for underflow. Without it a certificate with
    huge, cancelling duals could gain whole units from rounding.
    """
    n, m = p.shape
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is caught just below
        size = float(np.abs(pi).sum()) + sum(
            float((w[allowed[:, j]] * p[allowed[:, j], j].sum()
                   + np.abs(pi[allowed[:, j]])).sum()) for j in range(m))
    if not size <= _HUGE:  # NaN-safe: the DP could overflow, so no bound is claimed
        return -math.inf
    total = float(pi.sum())
    for j in range(m):
        total += _machine_bound(p[:, j], w, pi, np.flatnonzero(allowed[:, j]))
    bound = total - 2.0 * (3 * n * m + n + m + 2) * (_EPS * size + _TINY)
    return bound if math.isfinite(bound) else -math.inf


def _schedule_cost(p: np.ndarray, w: np.ndarray, machines: Sequence[Sequence[int]]) -> float:
    """Σ w_i C_i of ``machines`` (per machine its jobs, in the order they run)."""
    total = 0.0
    with np.errstate(over="ignore", invalid="ignore"):  # inf is then refused as a cost
        for j, seq in enumerate(machines):
            if seq:
                total += float(w[list(seq)] @ np.cumsum(p[list(seq), j]))
    return total


def check_certificate(cert: Any) -> CertificateCheck:
    """Recheck a certificate from its own data, trusting nothing of the search.

    Sound against any input: every number read must be finite (and an integer where it
    indexes), every shape must fit, and each comparison that accepts is written so that
    a NaN fails it. ``valid`` then means that no schedule of the certificate's times and
    weights (as doubles) costs less than ``objective`` (up to a relative ``1e-9``; exactly,
    for integer data of costs below about ``10**8``).

    Parameters
    ----------
    cert : Mapping
        A certificate as :func:`certificate` writes it (or as read from its JSON); any
        other value is reported invalid, not raised on.

    Returns
    -------
    CertificateCheck
        Valid or not, the bound proved and the reason; a field that cannot be read is
        named (``tree[3].duals[2]: expected a finite number, got nan``).

    Examples
    --------
    >>> bad = {"format": FORMAT, "times": [[1.0]], "weights": [1.0], "schedule": [[0]],
    ...        "objective": 1.0, "tree": [{"id": 0, "parent": None, "branch": None,
    ...                                    "duals": [0.5]}]}
    >>> check_certificate(bad)   # duals 0.5 only prove 0.5, rounded up to 1: that holds
    CertificateCheck(valid=True, bound=1.0, reason='every leaf of 1 is bounded by 1 or more')
    >>> check_certificate({**bad, "objective": 2.0}).reason
    'the schedule costs 1, not the objective 2'
    >>> check_certificate({**bad, "tree": [{"id": 0, "duals": [float("nan")]}]}).reason
    'tree[0].duals[0]: expected a finite number, got nan'
    """
    try:
        data = _read(cert)
        children = _children(data.nodes)
    except _Malformed as exc:
        return CertificateCheck(False, -math.inf, str(exc))
    p, w, objective = data.p, data.w, data.objective
    n = p.shape[0]
    runs: dict[int, int] = {}
    for j, seq in enumerate(data.machines):
        for i in seq:
            if i in runs:
                return CertificateCheck(False, -math.inf, f"the schedule does not run every "
                                                          f"job once: job {i} is on machine "
                                                          f"{runs[i]} and again on {j}")
            runs[i] = j
    if len(runs) != n:
        missing = min(set(range(n)) - set(runs))
        return CertificateCheck(False, -math.inf, f"the schedule does not run every job "
                                                  f"once: job {missing} is on no machine")
    cost = _schedule_cost(p, w, data.machines)
    if not (math.isfinite(cost) and math.isclose(cost, objective, rel_tol=1e-9, abs_tol=1e-9)):
        return CertificateCheck(False, -math.inf,
                                f"the schedule costs {cost:g}, not the objective {objective:g}")
    if data.evaluation is not None and not math.isclose(data.evaluation, cost, rel_tol=1e-9,
                                                        abs_tol=1e-9):
        return CertificateCheck(False, -math.inf, f"evaluation: the file's re-evaluation "
                                                  f"{data.evaluation:g} is not the schedule's "
                                                  f"cost {cost:g}")
    integral = bool(np.array_equal(w, np.rint(w)))  # recomputed: the file's flag is not trusted
    by_id = {node.id: node for node in data.nodes}
    leaves = [node for node in data.nodes if node.id not in children]
    bound, weakest = math.inf, None
    for leaf in leaves:
        leaf_bound = _leaf_bound(p, w, by_id, leaf, integral)
        if leaf_bound is None:
            continue  # the leaf holds no schedule: nothing to bound
        if not leaf_bound >= bound:  # a min that keeps a NaN, should one ever come
            bound, weakest = leaf_bound, leaf
    if weakest is None:  # cannot happen for a covering tree: the schedule is in a leaf
        return CertificateCheck(False, -math.inf, "tree: no leaf holds a schedule")
    if not (math.isfinite(bound) and bound >= objective - 1e-9 * max(1.0, abs(objective))):
        why = "" if math.isfinite(bound) else ": no duals on its path give a finite bound"
        return CertificateCheck(False, bound, f"a leaf is bounded by {bound:g} only (node "
                                              f"{weakest.id}, {weakest.where}{why}), below "
                                              f"the objective {objective:g}")
    return CertificateCheck(True, bound, f"every leaf of {len(leaves)} is bounded by "
                                         f"{objective:g} or more")


def _leaf_bound(p: np.ndarray, w: np.ndarray, by_id: Mapping[int, _Node], leaf: _Node,
                integral: bool) -> float | None:
    """The best bound of ``leaf``: its own or any ancestor's duals, on its restrictions.

    ``None`` when the restrictions leave a job no machine (the leaf holds no schedule);
    otherwise a finite bound or ``-inf`` (no duals on the path prove anything).
    """
    n, m = p.shape
    allowed = np.ones((n, m), dtype=bool)
    duals: list[np.ndarray] = []
    node = leaf
    while True:  # ends: _read_tree refused cycles of parents
        if node.duals is not None:
            duals.append(node.duals)
        if node.parent is None or node.branch is None:
            break
        job, machine, side = node.branch
        # The leaf's schedules obey every decision on its path: intersect them all.
        row = np.zeros(m, dtype=bool) if side == 1 else np.ones(m, dtype=bool)
        row[machine] = side == 1
        allowed[job] &= row
        node = by_id[node.parent]
    if not allowed.any(axis=1).all():
        return None
    best = -math.inf
    for pi in duals:
        value = _lagrangian(p, w, pi, allowed)
        if value > best:  # a max that drops a NaN (it proves nothing), never takes it
            best = value
    if integral and math.isfinite(best):
        # Integer data, integer costs: the least cost is at least the bound rounded up
        # (lowered first by a hair, so that rounding never lifts it past an integer).
        best = float(math.ceil(best - 1e-6 * max(1.0, abs(best))))
    return best


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m tavc_sched.scheduling.certificate FILE``: 0 valid, 1 not, 2 unreadable.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``): one path.

    Returns
    -------
    int
        The exit code; a file that is not JSON (or not a file) is 2 with one line on
        stderr, any JSON that is not a valid certificate is 1.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1:
        print("usage: python -m tavc_sched.scheduling.certificate CERTIFICATE.json",
              file=sys.stderr)
        return 2
    try:
        with open(args[0], encoding="utf-8") as fh:
            cert = json.load(fh)
    except (OSError, ValueError, RecursionError) as exc:  # RecursionError: deep nesting
        message = " ".join(str(exc).split()) or type(exc).__name__  # one line
        print(f"{args[0]}: cannot read a certificate ({message})", file=sys.stderr)
        return 2
    check = check_certificate(cert)
    print(f"{args[0]}: {'valid' if check.valid else 'NOT valid'}: {check.reason}")
    return 0 if check.valid else 1


if __name__ == "__main__":
    sys.exit(main())

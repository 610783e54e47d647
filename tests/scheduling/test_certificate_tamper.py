"""The certificate checker is sound against any file (issue 28, item 6).

Tampered certificates of small instances (at most 3 machines x 6 jobs) are either
rejected or, if accepted, claim the true optimum of their own data, found here by an
independent oracle: every assignment of jobs to machines, each machine in Smith's order
(exact for R||ΣwC), in exact rational arithmetic.
"""

from __future__ import annotations

import copy
import functools
import itertools
import json
import math
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from tavc_sched.scheduling.certificate import FORMAT, certificate, check_certificate, main
from tavc_sched.scheduling.reductions import identical_problem, unrelated_problem
from tavc_sched.scheduling.solvers.branch_price.solver import solve_branch_price

# --------------------------------------------------------------------------- the oracle


def _exact(x: Any) -> Fraction:
    # Only plain numbers reach the oracle: a bool or a string in accepted data is a bug.
    assert type(x) is int or (type(x) is float and math.isfinite(x)), x
    return Fraction(x)


def _schedule_cost(times: list[list[Any]], weights: list[Any],
                   schedule: list[list[int]]) -> Fraction:
    """Σ w_i C_i of the schedule as written (its own order on each machine), exactly."""
    total = Fraction(0)
    for j, seq in enumerate(schedule):
        clock = Fraction(0)
        for i in seq:
            clock += _exact(times[i][j])
            total += _exact(weights[i]) * clock
    return total


def _optimum(times: list[list[Any]], weights: list[Any]) -> Fraction:
    """The least Σ w_i C_i over all assignments, each machine in Smith's order, exactly."""
    n, m = len(times), len(times[0])
    p = [[_exact(v) for v in row] for row in times]
    w = [_exact(v) for v in weights]
    # Smith's order is optimal on one machine, so a set's cost on a machine is that of its
    # jobs in order of p/w: tabulate it per machine and set, then try every assignment.
    cost = {}
    for j in range(m):
        order = sorted(range(n), key=lambda i: (p[i][j] / w[i], i))
        for mask in range(1 << n):
            clock = total = Fraction(0)
            for i in order:
                if mask >> i & 1:
                    clock += p[i][j]
                    total += w[i] * clock
            cost[j, mask] = total
    best = None
    for assign in itertools.product(range(m), repeat=n):
        masks = [0] * m
        for i, j in enumerate(assign):
            masks[j] |= 1 << i
        value = sum(cost[j, masks[j]] for j in range(m))
        if best is None or value < best:
            best = value
    assert best is not None
    return best


# ------------------------------------------------------------------ valid certificates


def _identical(seed: int):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(4, 7)), int(rng.integers(2, 4))
    return identical_problem(rng.integers(1, 6, n).astype(float),
                             rng.integers(1, 4, n).astype(float), m=m)


def _unrelated(seed: int):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 7)), int(rng.integers(1, 4))
    return unrelated_problem(rng.integers(1, 6, (n, m)).astype(float),
                             rng.integers(1, 4, n).astype(float))


#: Seeds (found by search) whose instances branch without heuristics: 6 x 2, 6 x 2 with
#: two levels, 6 x 3; and unrelated ones solved at the root, one of them on one machine.
_POOL = [(_identical, 3), (_identical, 91), (_identical, 354),
         (_unrelated, 1), (_unrelated, 2), (_unrelated, 4), (_unrelated, 9)]


@functools.cache
def _valid(k: int) -> str:
    """Certificate ``k`` of the pool, as JSON (each use parses a fresh copy)."""
    make, seed = _POOL[k]
    problem = make(seed)
    cert = certificate(problem, solve_branch_price(problem, heuristics=False))
    assert check_certificate(cert).valid
    return json.dumps(cert)


def _cert(k: int = 0) -> dict[str, Any]:
    return json.loads(_valid(k))


def test_the_pool_is_small_branches_and_is_optimal():
    for k in range(len(_POOL)):
        cert = _cert(k)
        assert len(cert["times"]) <= 6 and len(cert["times"][0]) <= 3
        assert cert["objective"] == _optimum(cert["times"], cert["weights"])
    assert len(_cert(1)["tree"]) == 5  # two levels of splits: the tree moves have room


# ------------------------------------------------------------------ non-finite duals


def _worse_claim(cert: dict[str, Any]) -> dict[str, Any]:
    """``cert`` claiming the schedule with every job on machine 0 (worse than optimal)."""
    bad = copy.deepcopy(cert)
    bad["schedule"] = [list(range(len(cert["times"])))] + [[] for _ in cert["times"][0][1:]]
    bad["objective"] = bad["evaluation"] = float(_schedule_cost(bad["times"], bad["weights"],
                                                                bad["schedule"]))
    assert bad["objective"] > cert["objective"]
    return bad


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_duals_are_rejected(value):
    """Duals all NaN (or all inf) prove nothing, even of the optimal schedule.

    Before issue 28 the checker accepted both, for the optimal and for a worse schedule
    alike (checked against ``git show b0062a6:tavc_sched/scheduling/certificate.py``, the
    module before this change, imported from a temporary folder): NaN (or inf − inf in
    its DP) made every leaf bound NaN or inf, ``min(inf, nan)`` kept inf, and
    ``bound < objective − tol`` is false for both.
    """
    for cert in (_cert(0), _worse_claim(_cert(0))):
        for node in cert["tree"]:
            if node["duals"] is not None:
                node["duals"] = [value] * len(node["duals"])
        check = check_certificate(cert)
        assert not check.valid
        assert check.reason == f"tree[0].duals[0]: expected a finite number, got {value!r}"


def test_one_nan_dual_is_named():
    cert = _cert(1)
    cert["tree"][3]["duals"][2] = math.nan
    assert check_certificate(cert).reason == \
        "tree[3].duals[2]: expected a finite number, got nan"


def test_huge_cancelling_duals_cannot_round_to_a_proof():
    """Duals near 1e17 gain whole units from rounding: the bound subtracts its error.

    One machine, times 1 and 2, unit weights: the optimum runs job 0 first (cost 4); the
    certificate claims the other order (cost 5). Exactly, any duals bound it by 4; in
    doubles these give 16, and the checker before issue 28 accepted the claim (checked
    against the b0062a6 module).
    """
    cert = {"format": FORMAT, "times": [[1], [2]], "weights": [1, 1], "schedule": [[1, 0]],
            "objective": 5, "tree": [{"id": 0, "parent": None, "branch": None,
                                      "duals": [2.2974365144767036e+16, 9.537845024235195e+16]}]}
    assert _optimum(cert["times"], cert["weights"]) == 4
    check = check_certificate(cert)
    assert not check.valid and check.bound <= 4 and "a leaf is bounded by" in check.reason


# ------------------------------------------------------------- malformed, field named


def _put(path: tuple[Any, ...], value: Any):
    def change(cert: dict[str, Any]) -> None:
        target = cert
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return change


def _cycle(cert: dict[str, Any]) -> None:
    # Node 1 (the root's child) below its own child 3: the root's split is left one-sided,
    # but the cycle is what must be found (a leaf's walk to the root would never end).
    cert["tree"][1]["parent"] = 3


@pytest.mark.parametrize(("change", "reason"), [
    (_put(("objective",), math.nan), "objective: expected a finite number, got nan"),
    (_put(("objective",), "22"), "objective: expected a finite number, got '22'"),
    (_put(("objective",), "nan"), "objective: expected a finite number, got 'nan'"),
    (_put(("objective",), None), "objective: expected a finite number, got None"),
    (_put(("objective",), True), "objective: expected a finite number, got True"),
    (_put(("evaluation",), math.inf), "evaluation: expected a finite number, got inf"),
    (_put(("times", 2, 1), -math.inf), "times[2][1]: expected a finite number, got -inf"),
    (_put(("times", 2, 1), 0), "times[2][1]: times must be positive integers, got 0.0"),
    (_put(("times", 2), [1.0]), "times[2]: expected 2 entries, got 1"),
    (_put(("times", 2), [[1.0], [2.0]]), "times[2][0]: expected a finite number, got [1.0]"),
    (_put(("times", 2, 1), 1e300), "times (machine 1): the times sum to 1e+300, more than "
                                   "the 4194304 this checker rechecks"),
    (_put(("weights", 0), False), "weights[0]: expected a finite number, got False"),
    (_put(("weights", 0), -1.0), "weights[0]: weights must be positive, got -1.0"),
    (_put(("weights",), [1.0]), "weights: expected 6 entries, got 1"),
    (_put(("schedule", 0, 0), -1), "schedule[0][0]: expected an integer in 0..5, got -1"),
    (_put(("schedule", 0, 0), 6), "schedule[0][0]: expected an integer in 0..5, got 6"),
    (_put(("schedule", 0, 0), 0.5), "schedule[0][0]: expected an integer, got 0.5"),
    (_put(("schedule", 0, 0), True), "schedule[0][0]: expected an integer, got True"),
    (_put(("schedule", 0, 0), 0.0), "schedule[0][0]: expected an integer, got 0.0"),
    (_put(("schedule",), [[0, 1, 2, 3, 4, 5]]), "schedule: expected 2 entries, got 1"),
    (_put(("tree", 2, "id"), 1), "tree[2].id: node 1 appears twice (also tree[1])"),
    (_put(("tree", 2, "id"), math.nan), "tree[2].id: expected an integer, got nan"),
    (_put(("tree", 2, "parent"), 7), "tree[2].parent: node 7 is not in the tree"),
    (_put(("tree", 2, "parent"), "0"), "tree[2].parent: expected an integer, got '0'"),
    (lambda c: c["tree"][0].update(parent=2, branch=[0, 0, 0]),
     "tree: expected exactly one root (a node without a parent), got 0"),
    (lambda c: c["tree"][2].update(parent=None, branch=None),
     "tree: expected exactly one root (a node without a parent), got 2"),
    (_cycle, "tree[1].parent: node 1 is on or below a cycle of parents, not below the root"),
    (_put(("tree", 2, "branch"), [0, 0]), "tree[2].branch: expected 3 entries, got 2"),
    (_put(("tree", 2, "branch", 0), 9), "tree[2].branch[0]: expected an integer in 0..5, "
                                        "got 9"),
    (_put(("tree", 2, "branch", 2), True), "tree[2].branch[2]: expected an integer, got True"),
    (_put(("tree", 0, "branch"), [0, 0, 1]), "tree[0].branch: the root has no branching "
                                             "decision, got [0, 0, 1]"),
    (_put(("tree", 0, "duals"), [1.0] * 4), "tree[0].duals: expected 6 entries, got 4"),
    (_put(("tree", 0, "duals"), "1,2,3,4,5"), "tree[0].duals: expected a list, got "
                                              "'1,2,3,4,5'"),
    (_put(("tree", 0, "duals", 1), 10**400), "tree[0].duals[1]: expected a finite number, "
                                             "got an integer beyond the doubles"),
    (_put(("tree", 1), [0, None]), "tree[1]: expected an object, got [0, None]"),
    (_put(("tree",), {}), "tree: expected a list, got {}"),
    (_put(("format",), None), "format: not a certificate of this format"),
])
def test_a_malformed_field_is_named(change, reason):
    cert = _cert(1)  # 6 jobs, 2 machines, a root split and a split of its child
    assert (len(cert["times"]), len(cert["times"][0])) == (6, 2)
    assert [n["parent"] for n in cert["tree"]] == [None, 0, 0, 1, 1]
    change(cert)
    check = check_certificate(cert)
    assert not check.valid and check.reason.startswith(reason), check.reason


def test_not_an_object_is_invalid_not_an_exception():
    for value in (None, [], "certificate", 3.0, math.nan):
        check = check_certificate(value)
        assert not check.valid and check.reason.startswith("certificate: expected a JSON object")


# -------------------------------------------------------------------- random tampering

_ODD = [math.nan, math.inf, -math.inf, "1", "nan", None, True, False, [], [1.0], {}]


def _number_paths(cert: dict[str, Any]) -> list[tuple[Any, ...]]:
    """Every place the checker reads a number."""
    paths: list[tuple[Any, ...]] = [("objective",), ("evaluation",)]
    paths += [("times", i, j) for i, row in enumerate(cert["times"]) for j in range(len(row))]
    paths += [("weights", i) for i in range(len(cert["weights"]))]
    paths += [("schedule", j, k) for j, seq in enumerate(cert["schedule"])
              for k in range(len(seq))]
    for k, node in enumerate(cert["tree"]):
        paths += [("tree", k, "id")]
        if node["parent"] is not None:
            paths += [("tree", k, "parent")]
        if isinstance(node["branch"], list):
            paths += [("tree", k, "branch", x) for x in range(len(node["branch"]))]
        if isinstance(node["duals"], list):
            paths += [("tree", k, "duals", x) for x in range(len(node["duals"]))]
    return paths


def _plain(x: Any) -> bool:
    """A number the tampering may do arithmetic on (not a bool, not an int of 400 digits)."""
    return type(x) is float or (type(x) is int and abs(x) < 2**53)


def _get(cert: dict[str, Any], path: tuple[Any, ...]) -> Any:
    for key in path:
        cert = cert[key]
    return cert


def _reclaim(cert: dict[str, Any]) -> None:
    """Make the objective (and evaluation) the schedule's cost again, where it has one:
    a tampering that keeps the file self-consistent is the dangerous kind."""
    try:
        cost = float(_schedule_cost(cert["times"], cert["weights"], cert["schedule"]))
    except (AssertionError, ArithmeticError, TypeError, IndexError, KeyError, ValueError):
        return
    cert["objective"] = cert["evaluation"] = cost


def _tamper(draw: Any, cert: dict[str, Any]) -> str:
    """Apply one random tampering to ``cert``; return its name (for the failure report)."""
    n, m = len(cert["times"]), len(cert["times"][0])
    move = draw(st.sampled_from(["number", "odd", "dual", "duals", "claim", "job", "instance",
                                 "branch", "drop", "duplicate", "reparent"]))
    paths = _number_paths(cert)
    inner = [k for k, node in enumerate(cert["tree"])
             if node["parent"] is not None and isinstance(node["branch"], list)]
    solved = [k for k, node in enumerate(cert["tree"]) if isinstance(node["duals"], list)]
    if move == "number":
        path = draw(st.sampled_from(paths))
        old = _get(cert, path)
        new = draw(st.sampled_from([0, -1, 1, 2, 0.5, 1e300, -1e300, 10**400]
                                   + ([old + 1, old - 1, 2 * old, -old]
                                      if _plain(old) else [])))
        _put(path, new)(cert)
    elif move == "odd":
        _put(draw(st.sampled_from(paths)), draw(st.sampled_from(_ODD)))(cert)
    elif move == "dual" and solved:
        duals = cert["tree"][draw(st.sampled_from(solved))]["duals"]
        x = draw(st.integers(0, len(duals) - 1)) if duals else None
        if x is not None and _plain(duals[x]):
            duals[x] += draw(st.sampled_from([-5.0, -0.5, 0.5, 1.0, 5.0, 1e6, 1e17]))
    elif move == "duals":
        factor = draw(st.sampled_from([0.5, 1.01, 1.1, 2.0, 1e6, 1e17, -1.0]))
        for k in solved:
            cert["tree"][k]["duals"] = [v * factor if _plain(v) else v
                                        for v in cert["tree"][k]["duals"]]
    elif move == "claim":
        # Another schedule (random assignment, random orders) claimed at its true cost.
        assign = draw(st.lists(st.integers(0, m - 1), min_size=n, max_size=n))
        order = draw(st.permutations(range(n)))
        cert["schedule"] = [[i for i in order if assign[i] == j] for j in range(m)]
        _reclaim(cert)
    elif move == "job":
        seq = draw(st.sampled_from(cert["schedule"]))
        if seq:
            seq[draw(st.integers(0, len(seq) - 1))] = draw(st.integers(0, n - 1))
        if draw(st.booleans()):
            _reclaim(cert)
    elif move == "instance":
        if draw(st.booleans()):
            cert["times"][draw(st.integers(0, n - 1))][draw(st.integers(0, m - 1))] = \
                draw(st.integers(1, 6))
        else:
            cert["weights"][draw(st.integers(0, n - 1))] = draw(st.sampled_from([1, 2, 3, 0.5,
                                                                                 1.5, 7.25]))
        _reclaim(cert)
    elif move == "branch" and inner:
        k = draw(st.sampled_from(inner))
        x = draw(st.integers(0, 2))
        value = draw(st.integers(-1, [n, m, 2][x]))
        siblings = [s for s in inner if cert["tree"][s]["parent"] == cert["tree"][k]["parent"]]
        # Both children of a split at once (x < 2) keeps it a split, on another decision.
        for s in siblings if x < 2 and draw(st.booleans()) else [k]:
            cert["tree"][s]["branch"][x] = value
    elif move == "drop" and len(cert["tree"]) > 1:
        del cert["tree"][draw(st.integers(0, len(cert["tree"]) - 1))]
    elif move == "duplicate":
        node = copy.deepcopy(draw(st.sampled_from(cert["tree"])))
        if draw(st.booleans()):
            node["id"] = 1 + max((v["id"] for v in cert["tree"] if type(v["id"]) is int),
                                 default=0)
        cert["tree"].append(node)
    elif move == "reparent" and inner:
        ids = [v["id"] for v in cert["tree"]]
        cert["tree"][draw(st.sampled_from(inner))]["parent"] = draw(st.sampled_from(ids))
    return move


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_a_tampered_certificate_is_rejected_or_its_objective_is_the_optimum(data):
    cert = _cert(data.draw(st.integers(0, len(_POOL) - 1), label="certificate"))
    moves = [_tamper(data.draw, cert) for _ in range(data.draw(st.integers(1, 3)))]
    check = check_certificate(cert)
    assert isinstance(check.reason, str) and check.reason
    # --hypothesis-show-statistics tells how often each kind of tampering got through.
    event("accepted" if check.valid else "rejected")
    if not check.valid:
        return
    # Accepted: the data must be plain numbers and the claim must be the true optimum.
    optimum = float(_optimum(cert["times"], cert["weights"]))
    cost = float(_schedule_cost(cert["times"], cert["weights"], cert["schedule"]))
    tol = 1e-9 * max(1.0, optimum)
    assert abs(cost - optimum) <= tol and abs(cert["objective"] - optimum) <= tol, moves
    assert check.bound <= optimum + tol, moves


# ----------------------------------------------------------------- the command line


def test_the_command_line_exits_1_naming_the_field_of_a_nan_certificate(tmp_path, capsys):
    cert = _cert(0)
    cert["tree"][1]["duals"][3] = math.nan
    path = tmp_path / "nan.json"
    path.write_text(json.dumps(cert))  # json writes NaN, and reads it back
    assert "NaN" in path.read_text()
    assert main([str(path)]) == 1
    out = capsys.readouterr().out
    assert out == f"{path}: NOT valid: tree[1].duals[3]: expected a finite number, got nan\n"


@pytest.mark.parametrize("text", ["{", "[" * 100_000, "\xff", ""])
def test_the_command_line_exits_2_with_one_line_for_what_is_not_json(tmp_path, capsys, text):
    path = tmp_path / "bad.json"
    path.write_bytes(text.encode("latin-1"))
    assert main([str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert captured.err.startswith(f"{path}: cannot read a certificate (")


def test_the_command_line_exits_2_for_what_is_not_a_file(tmp_path, capsys):
    for path in (tmp_path, tmp_path / "missing.json"):
        assert main([str(path)]) == 2
        assert capsys.readouterr().err.count("\n") == 1


def test_the_command_line_exits_1_for_json_that_is_no_certificate(tmp_path, capsys):
    path = tmp_path / "list.json"
    path.write_text("[1, 2]")
    assert main([str(path)]) == 1
    assert "certificate: expected a JSON object, got [1, 2]" in capsys.readouterr().out

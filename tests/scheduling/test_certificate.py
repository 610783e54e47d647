"""Certificates of optimality: written by branch and price, rechecked without the solver."""

from __future__ import annotations

import copy
import itertools
import json
import subprocess
import sys

import numpy as np
import pytest
from sched_oracles import BRANCHING_SEEDS, branching_instance
from subprocesses import checkout_env

from tavc_sched.cli import main
from tavc_sched.model.io import dump_problem
from tavc_sched.scheduling.certificate import _machine_bound, certificate, check_certificate
from tavc_sched.scheduling.solvers import solve
from tavc_sched.scheduling.solvers.branch_price.solver import solve_branch_price


def _brute_machine_bound(p, w, pi, jobs):
    # The oracle of the checker's DP: every subset, each sequenced by Smith's rule.
    best = 0.0
    for r in range(1, len(jobs) + 1):
        for subset in itertools.combinations(jobs, r):
            order = sorted(subset, key=lambda i: p[i] / w[i])
            completion = np.cumsum([p[i] for i in order])
            best = min(best, sum(w[i] * c - pi[i] for i, c in zip(order, completion, strict=True)))
    return best


@pytest.mark.parametrize("seed", range(5))
def test_the_checker_s_dp_is_the_best_subset(seed):
    rng = np.random.default_rng(seed)
    p = rng.integers(1, 8, size=7).astype(float)
    w = rng.integers(1, 9, size=7).astype(float)
    pi = rng.uniform(0, 60, size=7)
    jobs = np.flatnonzero(rng.random(7) < 0.8)
    assert _machine_bound(p, w, pi, jobs) == pytest.approx(_brute_machine_bound(p, w, pi, jobs))


def _branched(seed: int):
    # Without heuristics the incumbent comes from integral LPs only: the tree branches.
    problem = branching_instance(seed)
    return problem, solve_branch_price(problem, heuristics=False)


@pytest.mark.parametrize("seed", [*BRANCHING_SEEDS, 0, 1])
def test_a_certificate_proves_the_optimum_that_enumeration_finds(seed):
    problem, result = _branched(seed)
    cert = certificate(problem, result)
    check = check_certificate(cert)
    assert check.valid, check.reason
    assert check.bound == result.objective == solve(problem, solver="enumerate").objective
    assert cert["evaluation"] == cert["objective"]
    assert json.loads(json.dumps(cert)) == cert  # JSON-able as written


def _tree_that_branched():
    problem, result = _branched(BRANCHING_SEEDS[0])
    assert result.nodes > 1  # the tampering tests need a split
    return certificate(problem, result)


def test_weaker_duals_are_caught():
    cert = _tree_that_branched()
    bad = copy.deepcopy(cert)
    for node in bad["tree"]:
        if node["duals"] is not None:
            node["duals"] = [0.8 * v for v in node["duals"]]
    check = check_certificate(bad)
    assert not check.valid and "a leaf is bounded by" in check.reason


def test_a_tree_missing_a_branch_is_caught():
    cert = _tree_that_branched()
    bad = copy.deepcopy(cert)
    parents = {n["parent"] for n in bad["tree"]}
    leaf = next(n for n in bad["tree"] if n["parent"] is not None and n["id"] not in parents)
    bad["tree"].remove(leaf)  # its sibling no longer covers the parent's schedules alone
    assert "does not split in two" in check_certificate(bad).reason


@pytest.mark.parametrize(("change", "words"), [
    (lambda c: c["schedule"][0].append(c["schedule"][1][0] if c["schedule"][1] else 0),
     "every job once"),
    (lambda c: c.update(objective=c["objective"] - 1), "not the objective"),
    (lambda c: c["times"][0].__setitem__(0, 1.5), "positive integers"),
    (lambda c: c.update(format="something else"), "not a certificate"),
])
def test_a_false_or_malformed_certificate_is_caught(change, words):
    cert = _tree_that_branched()
    bad = copy.deepcopy(cert)
    change(bad)
    check = check_certificate(bad)
    assert not check.valid and words in check.reason


def test_the_command_line_writes_and_rechecks(tmp_path, capsys):
    problem, _ = _branched(BRANCHING_SEEDS[1])
    model = tmp_path / "r.toml"
    dump_problem(problem, model)
    cert = tmp_path / "c.json"
    assert main(["solve", str(model), "--solver", "branch_price", "--certificate", str(cert),
                 "--json"]) == 0
    capsys.readouterr()
    run = [sys.executable, "-m", "tavc_sched.scheduling.certificate", str(cert)]
    ok = subprocess.run(run, capture_output=True, text=True, env=checkout_env(), timeout=120)
    assert ok.returncode == 0 and "valid" in ok.stdout
    data = json.loads(cert.read_text())
    data["objective"] += 1
    cert.write_text(json.dumps(data))
    bad = subprocess.run(run, capture_output=True, text=True, env=checkout_env(), timeout=120)
    assert bad.returncode == 1 and "NOT valid" in bad.stdout
    # Another solver has no duals: the result is printed (exit 0), no certificate is
    # written, and stderr says why (at b0062a6: exit 2 and nothing on stdout).
    assert main(["solve", str(model), "--solver", "enumerate", "--certificate",
                 str(tmp_path / "none.json"), "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["status"] == "optimal"
    assert "no certificate written" in err and "'enumerate' gives none" in err
    assert not (tmp_path / "none.json").exists()


def test_an_unproven_result_gets_no_certificate(tmp_path, capsys):
    # A branch-and-price search stopped by a limit (or Ctrl-C) has no proof: no file is
    # written, stderr says so, and does not tell to use the solver that was used (at
    # b0062a6: exit 2, 0 bytes on stdout, "try --solver branch_price").
    from types import SimpleNamespace

    from tavc_sched.cli.scheduling import _write_certificate

    cert = tmp_path / "c.json"
    stopped = SimpleNamespace(solver="branch_price", status="time_limit", certificate=None)
    _write_certificate(SimpleNamespace(certificate=str(cert)), None, stopped)
    err = capsys.readouterr().err
    assert "no certificate written" in err and "ended time_limit (no proof" in err
    assert "try --solver" not in err and not cert.exists()


def test_version(capsys):
    # At b0062a6 `tavc --version` was a usage error (exit 2).
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == "tavc 0.1.0"

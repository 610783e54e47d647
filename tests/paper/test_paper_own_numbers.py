"""Every required claim's criterion passes on the paper's own figures (issue 28, item 2).

A criterion the paper's own table fails is not a required claim of the paper: the report
labels it and does not require it, and says per table how the criteria fare on the
paper's numbers.
"""

from __future__ import annotations

import pytest

from paper_checks._experiments import (
    STRICTER,
    experiment_claims,
    published_claims,
    published_verdicts,
)
from tavc_sched.simulation.experiments.running import run_experiment


@pytest.mark.parametrize("name", ["base", "vacancy", "no-vacancy", "heterogeneous"])
def test_no_required_claim_fails_on_the_papers_own_figures(name):
    result = run_experiment(name, trials=2, hours=0.3, jobs=1, progress=False)
    verdicts = published_verdicts(name, result.spec)
    failing = set(verdicts.loc[verdicts["holds"].eq(False), "claim_index"])
    claims = experiment_claims("T", result, verdicts=verdicts)
    assert len(claims) == len(result.checks)
    for claim, index in zip(claims, result.checks["claim_index"], strict=True):
        assert claim.must_hold is (index not in failing), claim.statement
        assert (STRICTER in claim.criterion) is (index in failing)
    rows, line = published_claims("Table X", verdicts, result.checks)
    assert line.startswith("Table X: criterion run on the paper's own numbers: ")
    assert f"{len(failing)} fail" in line
    assert all(r.verdict == "info" and not r.must_hold for r in rows)


def test_the_stricter_claims_are_the_ones_the_paper_fails():
    # What the computation gives (test_published.py derives each by hand): Table 1's
    # random control is 5.05 points from its baseline; Table 3's distribution differs
    # from Table 2's; Table 4's 3:0 is neither above every state nor significantly
    # above random. Every other criterion with figures passes.
    from tavc_sched.simulation.experiments.spec import experiment_spec

    fails = {}
    for name in ("base", "vacancy", "no-vacancy", "heterogeneous"):
        v = published_verdicts(name, experiment_spec(name))
        fails[name] = sorted(v.loc[v["holds"].eq(False), "kind"])
    assert fails == {"base": ["control_matches_baseline"], "vacancy": [],
                     "no-vacancy": ["states_not_different"],
                     "heterogeneous": ["modal_above_all", "share_above_control"]}

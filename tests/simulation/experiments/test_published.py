"""Claims judged on published summary figures (issue 28, item 2).

Oracles: hand-derived t statistics of the paper's own tables (the arithmetic in the
comments) and scipy's two-sample t-test on raw samples whose summary figures are fed in.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from paper_checks import paper_data as P
from paper_checks._experiments import published
from tavc_sched._errors import ModelError
from tavc_sched.simulation.experiments.published import (
    Published,
    PublishedRun,
    judge_published,
)
from tavc_sched.simulation.experiments.spec import experiment_spec


def _by_kind(name: str):
    return judge_published(experiment_spec(name), published(name)).set_index("kind")


def test_table4_optimal_state_is_not_significantly_above_random_on_its_own_figures():
    # 3:0: 2.7 +- 4.1 vs 1.7 +- 0.6, 15 trials each. Pooled s = sqrt((16.81 + 0.36) / 2)
    # = 2.930; standard error 2.930 * sqrt(2 / 15) = 1.070; t = 1.0 / 1.070 = 0.935 on
    # 28 d.f.: one-sided p = 0.18.
    r = _by_kind("heterogeneous")
    assert r.loc["share_above_control", "p"] == pytest.approx(0.179, abs=0.002)
    assert r.loc["share_above_control", "holds"] is False
    # 3:0 is not above 2:1 (19.4 %) at all, so "above every other state" fails too.
    assert r.loc["modal_above_all", "holds"] is False
    # Fig. 9 b: 3:0's relative increase (2.7 - 1.7) / 1.7 = +0.59 is the largest (the
    # printed rel_diff column says 0.78; the next is 2:0's (7.0 - 5.1) / 5.1 = +0.37).
    assert r.loc["largest_relative_increase", "holds"] is True
    assert "+0.59" in r.loc["largest_relative_increase", "observed"]
    # The paper prints performance means only (0.081 vs 0.078): not testable.
    assert r.loc["performance_above_control", "holds"] is None
    assert r.loc["group_gap", "holds"] is None


def test_table1_random_is_just_over_five_points_from_its_baseline():
    # |2.0-1.6| + |7.2-9.4| + |22.6-23.4| + |34.5-31.2| + |24.7-23.4| + |8.2-9.4|
    # + |0.7-1.6| = 0.4 + 2.2 + 0.8 + 3.3 + 1.3 + 1.2 + 0.9 = 10.1; TV = 10.1 / 2 = 5.05,
    # not below 5: the paper's own random control fails our 5-point criterion.
    r = _by_kind("base")
    assert "TV = 5.05" in r.loc["control_matches_baseline", "observed"]
    assert r.loc["control_matches_baseline", "holds"] is False
    # 3:3 41.8 +- 6.6 against 4:2 29.3 +- 9.0 (n = 20): t = 12.5 / sqrt((43.56 + 81) / 20)
    # = 12.5 / 2.496 = 5.01: the paper's modal claim passes its own figures.
    assert r.loc["modal", "holds"] is True and r.loc["modal", "state"] == "3:3"
    assert "t = 5.01" in r.loc["modal", "observed"]


def test_table3_differs_from_table2_on_its_own_figures():
    # 4:1: 10.5 +- 3.8 (Table 3) against 17.7 +- 5.9 (Table 2), n = 20 each:
    # t = -7.2 / sqrt((14.44 + 34.81) / 20) = -7.2 / 1.569 = -4.59, two-sided p < 1e-4.
    r = _by_kind("no-vacancy")
    assert r.loc["states_not_different", "holds"] is False
    assert "4:1" in r.loc["states_not_different", "observed"]
    # Table 3 prints no random control: the claims against it are not given.
    assert r.loc["share_above_control", "holds"] is None


def test_table2_passes_every_criterion_its_figures_allow():
    r = _by_kind("vacancy")
    given = r[r["holds"].notna()]
    assert set(given.index) == {"modal", "share_above_control", "modal_above_all",
                                "control_matches_baseline"}
    assert given["holds"].all()


def test_summary_t_equals_scipy_on_the_raw_samples():
    # The independent route: raw per-trial samples, scipy's t-test on them, against the
    # published-figures judge fed with their mean and sample s.d.
    rng = np.random.default_rng(7)
    a, b, c = rng.normal(40, 6, 20), rng.normal(34, 3, 20), rng.normal(30, 5, 20)
    spec = experiment_spec("base")
    runs = {"base": PublishedRun(("3:3", "4:2"), (a.mean(), c.mean()),
                                 (a.std(ddof=1), c.std(ddof=1)), 20),
            "base-random": PublishedRun(("3:3", "4:2"), (b.mean(), 30.0),
                                        (b.std(ddof=1), 1.0), 20)}
    r = judge_published(spec, Published(runs)).set_index("kind")
    want = sps.ttest_ind(a, b, alternative="greater").pvalue
    assert r.loc["share_above_control", "p"] == pytest.approx(want, rel=1e-9)
    want_modal = sps.ttest_ind(a, c, alternative="greater").pvalue
    assert r.loc["modal", "p"] == pytest.approx(want_modal, rel=1e-9)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -1.0])
def test_bad_published_figures_are_refused(bad):
    with pytest.raises(ModelError, match="finite numbers >= 0"):
        PublishedRun(("0:1", "1:0"), (50.0, bad), (1.0, 1.0), 20)


def test_the_paper_tables_cover_every_state_of_each_experiment():
    for name, table in (("base", P.TABLE1), ("vacancy", P.TABLE2), ("heterogeneous", P.TABLE4)):
        runs = published(name).runs
        assert all(r.states == tuple(table["states"]) for r in runs.values())

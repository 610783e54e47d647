"""t tests against hand arithmetic (statistic, df) and scipy's t distribution (p)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from tavc_sched._errors import ModelError
from tavc_sched.simulation.analysis import stats


def test_student_two_sample_by_hand():
    # a = 1,2,3; b = 4,5,6: means 2 and 5, variances 1 and 1, pooled s^2 = 1,
    # se = sqrt(1/3 + 1/3) = 0.8165, t = -3 / 0.8165 = -3.6742, df = 3 + 3 - 2 = 4.
    r = stats.two_sample_test([1, 2, 3], [4, 5, 6]).iloc[0]
    t = -3 / math.sqrt(2 / 3)
    assert r["statistic"] == pytest.approx(t)
    assert r["df"] == 4
    assert r["p"] == pytest.approx(2 * sps.t.sf(abs(t), 4))
    assert r["verdict"] == "a < b" and r["significant"]
    assert list(stats.two_sample_test([1, 2, 3], [4, 5, 6]).columns)[:4] == [
        "test", "a", "b", "state"]


def test_welch_by_hand():
    # a = 1,2,3,4: mean 2.5, s^2 = 5/3; b = 2,4,6: mean 4, s^2 = 4.
    # v_a = (5/3)/4 = 0.41667, v_b = 4/3; se = sqrt(1.75); t = -1.5 / 1.32288 = -1.1339
    # df = 1.75^2 / (v_a^2 / 3 + v_b^2 / 2) = 3.0625 / 0.94676 = 3.2347
    r = stats.two_sample_test([1, 2, 3, 4], [2, 4, 6], equal_var=False).iloc[0]
    va, vb = (5 / 3) / 4, 4 / 3
    df = (va + vb) ** 2 / (va**2 / 3 + vb**2 / 2)
    assert r["statistic"] == pytest.approx(-1.5 / math.sqrt(va + vb))
    assert r["df"] == pytest.approx(df)
    assert r["df"] == pytest.approx(3.2347, abs=1e-4)
    assert r["p"] == pytest.approx(2 * sps.t.sf(1.5 / math.sqrt(va + vb), df))
    assert r["verdict"] == "no significant difference" and r["test"] == "welch"


def test_one_sided_alternative_halves_p_in_the_right_direction():
    a, b = [5.0, 6.0, 7.0, 6.5], [4.0, 5.0, 4.5, 5.5]
    two = stats.two_sample_test(a, b).iloc[0]
    greater = stats.two_sample_test(a, b, alternative="greater").iloc[0]
    less = stats.two_sample_test(a, b, alternative="less").iloc[0]
    assert greater["p"] == pytest.approx(two["p"] / 2)
    assert less["p"] == pytest.approx(1 - two["p"] / 2)
    assert greater["verdict"] == "a > b" and less["verdict"] == "no significant difference"


def test_one_sample_and_paired_by_hand():
    # mean 32, s = 2, n = 3: t = (32 - 31.25) / (2 / sqrt 3) = 0.6495, df 2
    r = stats.one_sample_test([30.0, 32.0, 34.0], 31.25).iloc[0]
    assert r["statistic"] == pytest.approx(0.75 / (2 / math.sqrt(3)))
    assert r["df"] == 2
    # differences 10, 11, 9: mean 10, s = 1 -> t = 10 / (1 / sqrt 3) = 17.3205
    r = stats.paired_test([40, 42, 44], [30, 31, 35], alternative="greater").iloc[0]
    assert r["statistic"] == pytest.approx(10 * math.sqrt(3))
    assert r["p"] == pytest.approx(sps.t.sf(10 * math.sqrt(3), 2))


def test_paper_alpha_is_ninety_percent():
    # p between 0.05 and 0.10 is significant at the paper's level, not at 95 %.
    # a = 1..5 (s^2 = 2.5), b = a + 1.6: se = sqrt(2.5/5 + 2.5/5) = 1, t = -1.6, df 8;
    # t quantiles with 8 df: 0.90 -> 1.397, 0.95 -> 1.860, so 0.05 < p < 0.10.
    a = [1.0, 2.0, 3.0, 4.0, 5.0]
    b = [x + 1.6 for x in a]
    r = stats.two_sample_test(a, b, alternative="less").iloc[0]
    assert r["statistic"] == pytest.approx(-1.6)
    assert 0.05 < r["p"] < 0.10
    assert stats.two_sample_test(a, b, alternative="less").iloc[0]["significant"]
    assert not stats.two_sample_test(a, b, alternative="less", alpha=0.05).iloc[0]["significant"]


def dist(rows):
    """Per-trial distribution frame from {trial: {state: share}}."""
    return pd.DataFrame([(t, s, v) for t, d in rows.items() for s, v in d.items()],
                        columns=["trial", "state", "share_pct"])


def test_modal_state_test_pairs_over_trials():
    d = dist({0: {"2:4": 30.0, "3:3": 45.0, "4:2": 25.0},
              1: {"2:4": 25.0, "3:3": 40.0, "4:2": 35.0},
              2: {"2:4": 20.0, "3:3": 50.0, "4:2": 30.0},
              3: {"2:4": 20.0, "3:3": 38.0, "4:2": 42.0}})
    r = stats.modal_state_test(d)
    assert set(r["a"]) == {"3:3"} and r["state"].tolist() == ["2:4", "4:2"]
    # 3:3 - 2:4 = 15, 15, 30, 18: all four positive, W+ = 1 + 2 + 3 + 4 = 10, the largest
    # of the 2^4 sign patterns: p = 1/16.
    assert r.iloc[0]["statistic"] == 10.0 and r.iloc[0]["p"] == pytest.approx(1 / 16)
    # 3:3 - 4:2 = 20, 5, 20, -4: ranks of |d| are 3.5, 2, 3.5, 1 (mid-ranks for the tie);
    # W+ = 9 of 10. Sign patterns with W+ >= 9: all four positive (10), or only the rank-1
    # difference negative (9): 2 of 16, p = 0.125, not significant at 90 %.
    assert r.iloc[1]["statistic"] == 9.0 and r.iloc[1]["p"] == pytest.approx(2 / 16)
    assert r["significant"].tolist() == [True, False]


def _brute_signed_rank_p(d):
    """P(W+ >= observed) over every sign pattern of the non-zero |d| (the definition)."""
    import itertools

    nz = np.asarray([x for x in d if x != 0.0])
    ranks = sps.rankdata(np.abs(nz))
    observed = ranks[nz > 0].sum()
    hits = sum(ranks[np.array(signs, bool)].sum() >= observed - 1e-9
               for signs in itertools.product([0, 1], repeat=len(nz)))
    return hits / 2 ** len(nz)


@pytest.mark.parametrize("d", [
    [3.0, -1.0, 2.0, 5.0, 4.0, -0.5, 6.0],                  # no ties, no zeros
    [0.0, 0.0, 2.0, 2.0, -2.0, 1.0, 0.0, 3.0, 3.0, -1.0],   # ties and zeros
    [0.0] * 12 + [0.4, 0.4, 0.4],                            # a frozen twin mostly identical
])
def test_signed_rank_is_exact(d):
    # Oracle 1: enumeration of all sign patterns (the permutation distribution).
    assert stats.signed_rank_test(d)["p"] == pytest.approx(_brute_signed_rank_p(d))
    # Oracle 2: scipy's exact Wilcoxon, where it is exact (no zeros, no ties).
    nz = [x for x in d if x != 0.0]
    if len(set(map(abs, nz))) == len(nz):
        ref = sps.wilcoxon(nz, alternative="greater", method="exact").pvalue
        assert stats.signed_rank_test(d)["p"] == pytest.approx(ref)


def test_signed_rank_directions_and_degenerate_cases():
    d = [1.0, 2.0, 3.0, -0.5, 4.0]
    g, le, two = (stats.signed_rank_test(d, alternative=a)["p"] for a in ("greater", "less", "two-sided"))
    assert two == pytest.approx(2 * min(g, le))
    # P(W+ >= 13.5 ...) and P(W+ <= ...) overlap at the observed value: they sum to 1 + P(W+ = w).
    assert g + le > 1.0
    # No differences at all: no evidence, p = 1.
    assert stats.signed_rank_test([0.0, 0.0])["p"] == 1.0
    with pytest.raises(ModelError):
        stats.signed_rank_test([1.0, float("nan")])


def test_large_sample_uses_the_normal_approximation():
    rng = np.random.default_rng(3)
    d = rng.normal(0.1, 1.0, 800)
    ref = sps.wilcoxon(d, alternative="greater", method="approx", correction=True).pvalue
    assert stats.signed_rank_test(d)["p"] == pytest.approx(ref, rel=1e-6)


def test_modal_margin_uses_the_runner_up():
    # 3:2 has the largest mean, 2:3 is second; 4:1 is ignored even though 3:2 beats it too.
    d = dist({t: {"3:2": 40.0 + t, "2:3": 38.0, "4:1": 22.0 - t} for t in range(5)})
    m = stats.modal_margin(d, "3:2")
    # differences 2, 3, 4, 5, 6: all positive, p = 1/32.
    assert m["runner_up"] == "2:3" and m["p"] == pytest.approx(1 / 32) and m["holds"]
    m = stats.modal_margin(d, "2:3")   # not the largest: the runner-up is 3:2, and it fails
    assert m["runner_up"] == "3:2" and not m["largest"] and not m["holds"]


def test_holm_and_benjamini_hochberg():
    p = [0.01, 0.04, 0.03, 0.005, None]
    # Holm, sorted 0.005, 0.01, 0.03, 0.04 (m = 4): 0.02, 0.03, 0.06, 0.06 (running max).
    assert np.allclose(stats.holm(p)[:4], [0.03, 0.06, 0.06, 0.02])
    assert np.isnan(stats.holm(p)[4])
    # BH against scipy's implementation (an independent oracle).
    ref = sps.false_discovery_control([0.01, 0.04, 0.03, 0.005])
    assert np.allclose(stats.benjamini_hochberg(p)[:4], ref)


def test_compare_states_fills_missing_states_with_zero():
    a = dist({0: {"0:1": 20.0, "1:0": 80.0}, 1: {"0:1": 30.0, "1:0": 70.0}})
    b = dist({0: {"0:1": 50.0, "1:0": 50.0, "2:0": 0.0}, 1: {"0:1": 60.0, "1:0": 40.0, "2:0": 0.0}})
    r = stats.compare_states(a, b)
    assert r["state"].tolist() == ["0:1", "1:0", "2:0"]
    # 0:1: means 25 vs 55, both s^2 = 50 -> t = -30 / sqrt(50/2 + 50/2) = -4.243
    assert r.iloc[0]["statistic"] == pytest.approx(-30 / math.sqrt(50.0))
    assert r.iloc[2]["mean_a"] == 0.0


def test_compare_states_paired_is_the_signed_rank_test_of_each_state():
    # Five pairs, each state's differences distinct and non-zero: the exact Wilcoxon of
    # scipy (an independent oracle) must give the same one-sided p in each direction.
    rng = np.random.default_rng(5)
    learn = {t: {"0:2": 30.0 + d, "1:1": 40.0 - d, "2:0": 30.0}
             for t, d in enumerate(rng.permutation([-3.0, 1.5, 4.0, 6.5, 8.0]))}
    frozen = {t: {"0:2": 30.0, "1:1": 40.0, "2:0": 30.0} for t in range(5)}
    a, b = dist(learn), dist(frozen)
    for alternative in ("greater", "less"):
        r = stats.compare_states_paired(a, b, alternative=alternative).set_index("state")
        for state in ("0:2", "1:1"):
            d = np.array([learn[t][state] - 30.0 - (state == "1:1") * 10.0 for t in range(5)])
            ref = sps.wilcoxon(d, alternative=alternative, method="exact").pvalue
            assert r.loc[state, "p"] == pytest.approx(ref), (alternative, state)
        # A state the pairs never differ in: no evidence either way.
        assert r.loc["2:0", "p"] == 1.0 and r.loc["2:0", "df"] == 0.0
    with pytest.raises(ModelError, match="same trials"):
        stats.compare_states_paired(a, dist({0: {"0:2": 1.0}}))


def test_compare_to_baseline():
    d = dist({0: {"0:1": 45.0, "1:0": 55.0}, 1: {"0:1": 47.0, "1:0": 53.0},
              2: {"0:1": 46.0, "1:0": 54.0}})
    r = stats.compare_to_baseline(d, pd.Series({"0:1": 50.0, "1:0": 50.0}))
    # 0:1: mean 46, s = 1 -> t = -4 / (1/sqrt 3) = -6.928
    assert r.iloc[0]["statistic"] == pytest.approx(-4 * math.sqrt(3))
    assert r["verdict"].tolist() == ["a < b", "a > b"]


def test_bad_input_is_a_model_error():
    with pytest.raises(ModelError):
        stats.two_sample_test([1.0], [2.0, 3.0])
    with pytest.raises(ModelError):
        stats.paired_test([1.0, 2.0], [1.0, 2.0, 3.0])
    with pytest.raises(ModelError):
        stats.two_sample_test([1.0, 2.0], [2.0, 3.0], alpha=1.5)

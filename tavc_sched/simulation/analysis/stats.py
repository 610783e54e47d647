"""Significance tests on per-trial values, as the paper uses them (section 6).

The paper tests "with respect to a 90 % confidence level" with Student's t; we default
to ``alpha = 0.10`` and also offer Welch's t (unequal variances), which is the safer
choice when, as in Table 1, the TAVC and random s.d. differ by a factor of two or more.
Independent samples (learning against random robots, which have other seeds) get
Student's t as in the paper; paired samples (a learning trial and its frozen twin, two
states within a trial) get the exact Wilcoxon signed-rank test (:data:`PAIRED_TEST`,
:func:`signed_rank_test`). Many tests at once (a sweep, a parameter selection) are
corrected with :func:`holm` or :func:`benjamini_hochberg`, as each use states.

Every test returns a tidy frame with one row per comparison and the columns
``test, a, b, state, mean_a, mean_b, statistic, df, p, alpha, alternative, significant,
verdict``. ``verdict`` reads as a sentence fragment about ``a`` versus ``b``:
``"a > b"``, ``"a < b"`` or ``"no significant difference"``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from contextlib import contextmanager
from typing import Any, Literal

import numpy as np
import pandas as pd
from scipy import stats as sps

from tavc_sched._errors import ModelError

__all__ = [
    "ALPHA",
    "PAIRED_TEST",
    "two_sample_test",
    "one_sample_test",
    "paired_test",
    "signed_rank_test",
    "compare_states",
    "compare_states_paired",
    "compare_to_baseline",
    "modal_state_test",
    "modal_margin",
    "learning_effect",
    "holm",
    "benjamini_hochberg",
    "p_text",
    "t_interval",
]

#: The paper's significance level (90 % confidence).
ALPHA = 0.10

Alternative = Literal["two-sided", "greater", "less"]

_COLUMNS = [
    "test", "a", "b", "state", "mean_a", "mean_b", "statistic", "df", "p", "alpha",
    "alternative", "significant", "verdict",
]


def _verdict(significant: bool, diff: float) -> str:
    if not significant or not np.isfinite(diff) or diff == 0:
        return "no significant difference"
    return "a > b" if diff > 0 else "a < b"


def _row(test: str, a: str, b: str, state: str | None, mean_a: float, mean_b: float,
         statistic: float, df: float, p: float, alpha: float, alternative: str) -> dict:
    significant = bool(np.isfinite(p) and p < alpha)
    return {
        "test": test, "a": a, "b": b, "state": state, "mean_a": mean_a, "mean_b": mean_b,
        "statistic": statistic, "df": df, "p": p, "alpha": alpha, "alternative": alternative,
        "significant": significant, "verdict": _verdict(significant, mean_a - mean_b),
    }


def _result(test: str, names: tuple[str, str], state: str | None, mean_a: float, mean_b: float,
            res: Any, alpha: float, alternative: str) -> dict:
    """The row of a scipy t-test result ``res``."""
    return _row(test, names[0], names[1], state, mean_a, mean_b,
                float(res.statistic), float(res.df), float(res.pvalue), alpha, alternative)


def _frame(rows: list[dict]) -> pd.DataFrame:
    # One frame from the rows: a frame per row and a concat cost 2 ms a row.
    return pd.DataFrame(rows, columns=_COLUMNS)


def _values(x: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 1 or len(arr) < 2:
        raise ModelError(f"need at least two per-trial values, got {arr.size}", key=name)
    return arr


@contextmanager
def _quiet():
    # Identical samples (a hand-coded run spends 100 % in one state in every trial) make
    # scipy warn about precision loss; the statistic is then +-inf or NaN, which the
    # verdict handles, so the warning only adds noise to experiment output.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=RuntimeWarning)
        yield


def _check(alpha: float, alternative: str) -> None:
    if not 0 < alpha < 1:
        raise ModelError(f"alpha must be in (0, 1), got {alpha}", key="alpha")
    if alternative not in ("two-sided", "greater", "less"):
        raise ModelError(f"unknown alternative {alternative!r}", key="alternative")


def two_sample_test(
    a: Sequence[float],
    b: Sequence[float],
    *,
    equal_var: bool = True,
    alternative: Alternative = "two-sided",
    alpha: float = ALPHA,
    names: tuple[str, str] = ("a", "b"),
    state: str | None = None,
) -> pd.DataFrame:
    """Student's (``equal_var=True``) or Welch's t test of two independent samples.

    Examples
    --------
    >>> r = two_sample_test([1, 2, 3], [4, 5, 6])
    >>> round(float(r["statistic"].iloc[0]), 4), float(r["df"].iloc[0]), r["verdict"].iloc[0]
    (-3.6742, 4.0, 'a < b')
    """
    _check(alpha, alternative)
    return _frame([_two_sample_row(a, b, equal_var, alternative, alpha, names, state)])


def _two_sample_row(a: Sequence[float], b: Sequence[float], equal_var: bool, alternative: str,
                    alpha: float, names: tuple[str, str], state: str | None) -> dict:
    x, y = _values(a, names[0]), _values(b, names[1])
    with _quiet():
        res = sps.ttest_ind(x, y, equal_var=equal_var, alternative=alternative)
    test = "student" if equal_var else "welch"
    return _result(test, names, state, float(x.mean()), float(y.mean()), res, alpha, alternative)


def one_sample_test(
    a: Sequence[float],
    mu: float,
    *,
    alternative: Alternative = "two-sided",
    alpha: float = ALPHA,
    names: tuple[str, str] = ("a", "mu"),
    state: str | None = None,
) -> pd.DataFrame:
    """One-sample t test of the mean of ``a`` against a fixed value ``mu``.

    Examples
    --------
    >>> r = one_sample_test([30.0, 32.0, 34.0], 31.25)   # mean 32, s = 2, t = 0.75/(2/sqrt 3)
    >>> round(float(r["statistic"].iloc[0]), 4), int(r["df"].iloc[0])
    (0.6495, 2)
    """
    _check(alpha, alternative)
    return _frame([_one_sample_row(a, mu, alternative, alpha, names, state)])


def _one_sample_row(a: Sequence[float], mu: float, alternative: str, alpha: float,
                    names: tuple[str, str], state: str | None) -> dict:
    x = _values(a, names[0])
    with _quiet():
        res = sps.ttest_1samp(x, float(mu), alternative=alternative)
    return _result("one-sample", names, state, float(x.mean()), float(mu), res, alpha, alternative)


def paired_test(
    a: Sequence[float],
    b: Sequence[float],
    *,
    alternative: Alternative = "two-sided",
    alpha: float = ALPHA,
    names: tuple[str, str] = ("a", "b"),
    state: str | None = None,
) -> pd.DataFrame:
    """Paired t test (per-trial differences ``a - b`` against zero).

    Examples
    --------
    >>> r = paired_test([40, 42, 44], [30, 31, 35], alternative="greater")
    >>> round(float(r["statistic"].iloc[0]), 4), r["verdict"].iloc[0]   # d = 10, 11, 9
    (17.3205, 'a > b')
    """
    _check(alpha, alternative)
    x, y = _values(a, names[0]), _values(b, names[1])
    if len(x) != len(y):
        raise ModelError(f"paired samples differ in length ({len(x)} vs {len(y)})")
    with _quiet():
        res = sps.ttest_rel(x, y, alternative=alternative)
    return _frame([_result("paired", names, state, float(x.mean()), float(y.mean()), res, alpha,
                           alternative)])



def t_interval(values: Sequence[float], level: float = 0.9) -> tuple[float, float, float, int]:
    """Mean, lower and upper bound of the two-sided Student-t interval, and n.

    NaNs are dropped; with fewer than two values the bounds are NaN.

    Examples
    --------
    >>> m, lo, hi, n = t_interval([1.0, 2.0, 3.0], level=0.9)
    >>> m, n, round(hi - m, 4)         # t(0.95, 2) = 2.919986 times 1 / sqrt(3)
    (2.0, 3, 1.6859)
    """
    if not 0 < level < 1:
        raise ModelError(f"expected a confidence level in (0, 1), got {level!r}", key="level")
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    mean = float(x.mean())
    if n < 2:
        return mean, math.nan, math.nan, n
    half = float(sps.t.ppf((1 + level) / 2, n - 1) * x.std(ddof=1) / math.sqrt(n))
    return mean, mean - half, mean + half, n


def _wide(distribution: pd.DataFrame) -> pd.DataFrame:
    order = list(pd.unique(distribution["state"]))
    wide = distribution.pivot(index="trial", columns="state", values="share_pct")
    return wide.reindex(columns=order)


def _aligned(a: pd.DataFrame, b: pd.DataFrame) -> tuple[list[str], pd.DataFrame, pd.DataFrame]:
    """Both distributions wide (trial x state) over the union of their states, a state
    missing from one side at 0 %."""
    wa, wb = _wide(a), _wide(b)
    states = list(wa.columns) + [s for s in wb.columns if s not in wa.columns]
    return (states, wa.reindex(columns=states, fill_value=0.0).fillna(0.0),
            wb.reindex(columns=states, fill_value=0.0).fillna(0.0))


def compare_states(
    a: pd.DataFrame,
    b: pd.DataFrame,
    *,
    names: tuple[str, str] = ("a", "b"),
    equal_var: bool = True,
    alternative: Alternative = "two-sided",
    alpha: float = ALPHA,
) -> pd.DataFrame:
    """Per-state two-sample t tests of two per-trial state-time distributions.

    ``a`` and ``b`` are frames of :func:`metrics.state_time_distribution`
    (``trial, state, share_pct``); states missing from one side count as 0 %.

    Examples
    --------
    >>> import pandas as pd
    >>> a = pd.DataFrame({"trial": [0, 0, 1, 1], "state": ["0:1", "1:0"] * 2,
    ...                   "share_pct": [20.0, 80.0, 30.0, 70.0]})
    >>> b = pd.DataFrame({"trial": [0, 0, 1, 1], "state": ["0:1", "1:0"] * 2,
    ...                   "share_pct": [50.0, 50.0, 60.0, 40.0]})
    >>> compare_states(a, b)["verdict"].tolist()
    ['a < b', 'a > b']
    """
    _check(alpha, alternative)
    states, wa, wb = _aligned(a, b)
    return _frame([_two_sample_row(wa[s], wb[s], equal_var, alternative, alpha, names, s)
                   for s in states])


def compare_states_paired(
    a: pd.DataFrame,
    b: pd.DataFrame,
    *,
    names: tuple[str, str] = ("a", "b"),
    alternative: Alternative = "greater",
    alpha: float = ALPHA,
) -> pd.DataFrame:
    """Per-state paired tests of two distributions whose trial ``i`` are a pair.

    For a learning run against its frozen twin (trial ``i`` and twin ``i`` share seeds
    and initial tables): each state's per-pair differences ``a - b`` by
    :func:`signed_rank_test` (:data:`PAIRED_TEST`), one-sided in the direction of
    ``alternative`` (``"greater"``: the state has more time in ``a``). ``df`` holds the
    number of non-zero pairs; states missing from one side count as 0 %.

    Examples
    --------
    Three pairs: state 1:0 gains 5, 6 and 7 points in ``a``, state 0:1 loses them, so
    for 1:0 the gains are the most extreme of 2^3 sign patterns (p = 1/8), and for 0:1
    "greater" has every pattern at least as large (p = 1):

    >>> import pandas as pd
    >>> a = pd.DataFrame({"trial": [0, 0, 1, 1, 2, 2], "state": ["0:1", "1:0"] * 3,
    ...                   "share_pct": [45.0, 55.0, 44.0, 56.0, 43.0, 57.0]})
    >>> b = pd.DataFrame({"trial": [0, 0, 1, 1, 2, 2], "state": ["0:1", "1:0"] * 3,
    ...                   "share_pct": [50.0, 50.0] * 3})
    >>> r = compare_states_paired(a, b)
    >>> r["state"].tolist(), r["p"].tolist()
    (['0:1', '1:0'], [1.0, 0.125])
    >>> compare_states_paired(a, b, alternative="less")["p"].tolist()
    [0.125, 1.0]
    """
    _check(alpha, alternative)
    states, wa, wb = _aligned(a, b)
    if list(wa.index) != list(wb.index):
        raise ModelError(f"paired distributions need the same trials ({len(wa)} vs {len(wb)})")
    rows = []
    for s in states:
        x, y = wa[s].to_numpy(float), wb[s].to_numpy(float)
        r = signed_rank_test(x - y, alternative=alternative)
        rows.append(_row(PAIRED_TEST, names[0], names[1], s, float(x.mean()), float(y.mean()),
                         r["statistic"], float(r["n_nonzero"]), r["p"], alpha, alternative))
    return _frame(rows)


def compare_to_baseline(
    distribution: pd.DataFrame,
    baseline: pd.Series,
    *,
    name: str = "a",
    baseline_name: str = "binomial",
    alpha: float = ALPHA,
) -> pd.DataFrame:
    """Per-state one-sample t tests of measured shares against expected percentages.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"trial": [0, 0, 1, 1, 2, 2], "state": ["0:1", "1:0"] * 3,
    ...                   "share_pct": [49.0, 51.0, 51.0, 49.0, 50.0, 50.0]})
    >>> compare_to_baseline(d, pd.Series({"0:1": 50.0, "1:0": 50.0}))["significant"].tolist()
    [False, False]
    """
    _check(alpha, "two-sided")
    wide = _wide(distribution)
    rows = []
    for state, expected in baseline.items():
        values = wide[state].fillna(0.0) if state in wide.columns else np.zeros(len(wide))
        rows.append(_one_sample_row(values, float(expected), "two-sided", alpha,
                                    (name, baseline_name), str(state)))
    return _frame(rows)


def modal_state_test(
    distribution: pd.DataFrame, *, state: str | None = None, alpha: float = ALPHA,
    name: str = "a",
) -> pd.DataFrame:
    """Is ``state``'s share significantly above every other state's? (paired)

    ``state`` is the state the claim names (an experiment's predicted state); without
    it, the state with the largest mean share is tested, which answers a different
    question ("is *some* state modal?") and must not stand in for a claim about a named
    state. Each other state is compared with ``state`` by a one-sided Wilcoxon
    signed-rank test of the per-trial differences ``share(state) - share(other)``
    (:data:`PAIRED_TEST`: the shares of one trial are not independent, so pairing is the
    right test). ``df`` holds the number of non-zero differences. ``significant`` is
    per comparison; the claim holds when every row is significant. A state that no
    trial visited has share 0 in every trial (it is tested, and loses).

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"trial": [0, 0, 1, 1, 2, 2, 3, 3], "state": ["0:1", "1:0"] * 4,
    ...                   "share_pct": [30.0, 70.0, 35.0, 65.0, 20.0, 80.0, 45.0, 55.0]})
    >>> r = modal_state_test(d, state="1:0")   # 1:0 above in 4 of 4 trials: p = 1/16
    >>> r["a"].iloc[0], r["state"].tolist(), float(r["p"].iloc[0])
    ('1:0', ['0:1'], 0.0625)
    >>> r = modal_state_test(d, state="0:1")   # 0:1 below in 4 of 4 trials: p = 1
    >>> float(r["p"].iloc[0]), bool(r["significant"].iloc[0])
    (1.0, False)
    """
    wide = _wide(distribution).fillna(0.0)
    tested = str(wide.mean().idxmax()) if state is None else str(state)
    if tested not in wide.columns:
        wide[tested] = 0.0
    rows = []
    for s in wide.columns:
        if s == tested:
            continue
        x, y = wide[tested].to_numpy(float), wide[s].to_numpy(float)
        w = signed_rank_test(x - y, alternative="greater")
        rows.append(_row(f"modal-signed-rank ({name})", tested, str(s), str(s), float(x.mean()),
                         float(y.mean()), w["statistic"], float(w["n_nonzero"]), w["p"], alpha,
                         "greater"))
    return _frame(rows)


#: The paired test of every within-pair comparison (a learning trial and its frozen twin;
#: two states of the same trial), named in every result that uses it.
PAIRED_TEST = "Wilcoxon signed-rank, paired, exact (zero differences dropped)"


def signed_rank_test(differences: Sequence[float], *,
                     alternative: Alternative = "greater") -> dict[str, Any]:
    """Wilcoxon's signed-rank test of paired differences, exact, zero differences dropped.

    Why this test for the frozen-twin design: a learning trial and its twin share seeds
    and initial tables, so they are pairs, and where learning never changed a choice the
    two are identical (a zero difference: no evidence either way, so it is dropped, as
    Wilcoxon proposed). The non-zero differences are far from normal (a trial either
    diverged or did not), which rules out the paired t; the sign test would ignore how
    large each difference is. Under "learning has no systematic effect" a difference is
    as likely positive as negative with the same size, which is the signed-rank null.

    The p-value is exact: the permutation distribution of ``W+`` (the sum of the ranks
    of the positive differences, mid-ranks for ties) over all ``2^n`` sign patterns,
    counted by dynamic programming; beyond 500 non-zero differences the normal
    approximation with the tie correction.

    Returns a dict with ``statistic`` (``W+``), ``p`` (in the direction of
    ``alternative``: ``"greater"`` means the differences tend to be positive),
    ``n_pairs``, ``n_nonzero`` and ``n_positive``. ``p`` is 1 when every difference is 0.

    Examples
    --------
    Three positive differences out of three: the most extreme of 2^3 sign patterns, so
    p = 1/8, whatever how many zero pairs come with them.

    >>> r = signed_rank_test([0.0] * 17 + [5.0, 6.0, 7.0])
    >>> r["p"], r["n_nonzero"], r["n_positive"]
    (0.125, 3, 3)
    """
    d = np.asarray(differences, dtype=float)
    if d.ndim != 1 or len(d) < 1:
        raise ModelError(f"need per-pair differences, got {d.size} values", key="differences")
    if not np.isfinite(d).all():
        raise ModelError("paired differences must be finite", key="differences")
    if alternative not in ("two-sided", "greater", "less"):
        raise ModelError(f"unknown alternative {alternative!r}", key="alternative")
    nz = d[d != 0.0]
    n = len(nz)
    out = {"statistic": 0.0, "p": 1.0, "n_pairs": int(len(d)), "n_nonzero": int(n),
           "n_positive": int((nz > 0).sum())}
    if n == 0:
        return out
    ranks = sps.rankdata(np.abs(nz))            # mid-ranks for ties
    w_plus = float(ranks[nz > 0].sum())
    out["statistic"] = w_plus
    if n <= 500:
        doubled = np.rint(2.0 * ranks).astype(np.int64)   # integers, even with mid-ranks
        counts = np.zeros(int(doubled.sum()) + 1)
        counts[0] = 1.0
        for r in doubled:                        # each rank in or out of W+, p = 1/2 each
            counts[r:] = counts[r:] + counts[: len(counts) - r].copy()
        probs = counts / counts.sum()
        w2 = int(round(2.0 * w_plus))
        upper = float(probs[w2:].sum())           # P(W+ >= observed)
        lower = float(probs[: w2 + 1].sum())      # P(W+ <= observed)
    else:
        mean = n * (n + 1) / 4.0
        _, tie_counts = np.unique(ranks, return_counts=True)
        var = n * (n + 1) * (2 * n + 1) / 24.0 - float((tie_counts**3 - tie_counts).sum()) / 48.0
        z_hi, z_lo = (w_plus - 0.5 - mean) / np.sqrt(var), (w_plus + 0.5 - mean) / np.sqrt(var)
        upper, lower = float(sps.norm.sf(z_hi)), float(sps.norm.cdf(z_lo))
    p = {"greater": upper, "less": lower, "two-sided": min(1.0, 2.0 * min(upper, lower))}
    out["p"] = min(1.0, p[alternative])
    return out


def learning_effect(
    learning: Sequence[float],
    frozen: Sequence[float],
    *,
    alternative: Alternative = "greater",
    alpha: float = ALPHA,
) -> dict[str, Any]:
    """The learning effect: a learning run against its frozen twin (DESIGN.md, "Controls").

    Trial ``i`` and its twin are a pair (same seeds, same initial tables), so the test
    is :func:`signed_rank_test` of the per-trial differences learning − frozen, one-sided
    in the claimed direction ``alternative`` (``p``), at the paper's 90 %. The two-sided
    p is kept beside it (``p_two_sided``) for scripts that read it; reports quote ``p``,
    with the alternative named (:func:`p_text`).

    Returns ``test`` (:data:`PAIRED_TEST`), ``learning_mean``, ``frozen_mean``,
    ``difference`` (mean of the differences), ``p``, ``p_two_sided``, ``alternative``,
    ``alpha``, ``significant``, ``n_pairs``, ``n_nonzero`` (pairs that differ) and
    ``n_positive`` (pairs where learning is higher).

    Examples
    --------
    Three pairs, all higher with learning: p = 1/8 one-sided (not below 0.10), 1/4
    two-sided; a fourth positive pair gives 1/16.

    >>> e = learning_effect([40.0, 42.0, 44.0], [30.0, 31.0, 35.0])
    >>> e["difference"], e["p"], e["p_two_sided"], e["significant"]
    (10.0, 0.125, 0.25, False)
    >>> learning_effect([40.0, 42.0, 44.0, 41.0], [30.0, 31.0, 35.0, 32.0])["p"]
    0.0625
    """
    _check(alpha, alternative)
    x, y = _values(learning, "learning"), _values(frozen, "frozen")
    if len(x) != len(y):
        raise ModelError(f"a learning run and its frozen twin are pairs: got {len(x)} and "
                         f"{len(y)} trials", key="frozen")
    one = signed_rank_test(x - y, alternative=alternative)
    two = signed_rank_test(x - y, alternative="two-sided")
    return {
        "test": PAIRED_TEST,
        "learning_mean": float(x.mean()),
        "frozen_mean": float(y.mean()),
        "difference": float((x - y).mean()),
        "p": one["p"],
        "p_two_sided": two["p"],
        "alternative": alternative,
        "alpha": alpha,
        "significant": bool(one["p"] < alpha),
        "n_pairs": one["n_pairs"],
        "n_nonzero": one["n_nonzero"],
        "n_positive": one["n_positive"],
    }


def modal_margin(distribution: pd.DataFrame, state: str, *, alpha: float = ALPHA) -> dict[str, Any]:
    """Is ``state`` modal: its share above the runner-up's, significantly, within trials?

    The runner-up is the other state with the largest mean share. "Modal" means more
    than the largest mean: under random choice 2:3 and 3:2 tie at 31.25 %, so a mean can
    come out on top by chance. The test is :func:`signed_rank_test` of the per-trial
    differences ``share(state) − share(runner-up)``, one-sided (``state`` above), at
    ``alpha``. ``holds`` is ``largest and significant``.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"trial": [0, 0, 1, 1, 2, 2, 3, 3], "state": ["3:2", "2:3"] * 4,
    ...                   "share_pct": [60.0, 40.0, 55.0, 45.0, 70.0, 30.0, 52.0, 48.0]})
    >>> m = modal_margin(d, "3:2")
    >>> m["runner_up"], m["margin"], m["p"], m["holds"]   # 59.25 - 40.75; 4 of 4 above: 1/16
    ('2:3', 18.5, 0.0625, True)
    """
    _check(alpha, "greater")
    wide = _wide(distribution).fillna(0.0)
    if state not in wide.columns:
        wide[state] = 0.0
    means = wide.mean()
    others = means.drop(state)
    out: dict[str, Any] = {"test": PAIRED_TEST, "state": state, "mean": float(means[state]),
                           "runner_up": None, "runner_up_mean": None, "margin": None,
                           "p": None, "alternative": "greater", "alpha": alpha,
                           "largest": True, "significant": False, "holds": False}
    if others.empty:
        out.update(significant=True, holds=True, p=0.0)
        return out
    runner = str(others.idxmax())
    r = signed_rank_test((wide[state] - wide[runner]).to_numpy(float), alternative="greater")
    largest = bool(means[state] > others.max())
    out.update(runner_up=runner, runner_up_mean=float(means[runner]),
               margin=float(means[state] - means[runner]), p=r["p"], largest=largest,
               significant=bool(r["p"] < alpha), n_nonzero=r["n_nonzero"],
               n_positive=r["n_positive"])
    out["holds"] = bool(largest and out["significant"])
    return out


def _finite_order(p: Sequence[float | None]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``p`` as floats (``None`` as NaN), an all-NaN result array, and the positions of
    the finite values in ascending order (ties in input order): what both corrections
    start from. An empty ``order`` leaves the result all NaN."""
    arr = np.array([np.nan if v is None else float(v) for v in p], dtype=float)
    ok = np.flatnonzero(np.isfinite(arr))
    return arr, np.full(arr.shape, np.nan), ok[np.argsort(arr[ok], kind="stable")]


def holm(p: Sequence[float | None]) -> np.ndarray:
    """Holm's step-down adjusted p-values (family-wise error control); NaN stays NaN.

    Examples
    --------
    Sorted 0.01, 0.02, 0.04 get 3 × 0.01, 2 × 0.02 and 1 × 0.04, each at least the one
    before it:

    >>> holm([0.04, 0.01, 0.02]).round(4).tolist()
    [0.04, 0.03, 0.04]
    """
    arr, out, order = _finite_order(p)
    m = len(order)
    adjusted = np.maximum.accumulate((m - np.arange(m)) * arr[order])
    out[order] = np.minimum(adjusted, 1.0)
    return out


def benjamini_hochberg(p: Sequence[float | None]) -> np.ndarray:
    """Benjamini-Hochberg adjusted p-values (false-discovery-rate control); NaN stays NaN.

    Examples
    --------
    Sorted 0.01, 0.02, 0.03, 0.5 of four: 4/1 × 0.01, 4/2 × 0.02, 4/3 × 0.03, then the
    running minimum from the top: 0.04, 0.04, 0.04, 0.5.

    >>> benjamini_hochberg([0.01, 0.02, 0.03, 0.5]).round(4).tolist()
    [0.04, 0.04, 0.04, 0.5]
    """
    arr, out, order = _finite_order(p)
    m = len(order)
    scaled = arr[order] * m / np.arange(1, m + 1)
    out[order] = np.minimum(np.minimum.accumulate(scaled[::-1])[::-1], 1.0)
    return out


def p_text(p: float | None, alternative: str = "greater", *,
           names: tuple[str, str] = ("learning", "frozen")) -> str:
    """The one way reports quote a p-value: one-sided, with the alternative named.

    Examples
    --------
    >>> p_text(0.0123)
    'p = 0.0123 (one-sided, learning > frozen)'
    >>> p_text(None, "less", names=("a", "b"))
    'p = n/a (one-sided, a < b)'
    """
    sign = {"greater": ">", "less": "<", "two-sided": "≠"}[alternative]
    side = "two-sided" if alternative == "two-sided" else "one-sided"
    value = "n/a" if p is None or not np.isfinite(p) else f"{p:.3g}"
    return f"p = {value} ({side}, {names[0]} {sign} {names[1]})"

"""Significance tests on per-trial values, as the paper uses them (section 6).

The paper tests "with respect to a 90 % confidence level" with Student's t; we default
to ``alpha = 0.10`` and also offer Welch's t (unequal variances), which is the safer
choice when, as in Table 1, the TAVC and random s.d. differ by a factor of two or more.

Every test returns a tidy frame with one row per comparison and the columns
``test, a, b, state, mean_a, mean_b, statistic, df, p, alpha, alternative, significant,
verdict``. ``verdict`` reads as a sentence fragment about ``a`` versus ``b``:
``"a > b"``, ``"a < b"`` or ``"no significant difference"``.
"""

from __future__ import annotations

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
    "two_sample_test",
    "one_sample_test",
    "paired_test",
    "compare_states",
    "compare_to_baseline",
    "modal_state_test",
    "learning_effect",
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
            res: Any, alpha: float, alternative: str) -> pd.DataFrame:
    """The one-row frame of a scipy t-test result ``res``."""
    row = _row(test, names[0], names[1], state, mean_a, mean_b,
               float(res.statistic), float(res.df), float(res.pvalue), alpha, alternative)
    return pd.DataFrame([row], columns=_COLUMNS)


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
    return _result("paired", names, state, float(x.mean()), float(y.mean()), res, alpha, alternative)


def _wide(distribution: pd.DataFrame) -> pd.DataFrame:
    order = list(pd.unique(distribution["state"]))
    wide = distribution.pivot(index="trial", columns="state", values="share_pct")
    return wide.reindex(columns=order)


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
    wa, wb = _wide(a), _wide(b)
    states = list(wa.columns) + [s for s in wb.columns if s not in wa.columns]
    wa = wa.reindex(columns=states, fill_value=0.0).fillna(0.0)
    wb = wb.reindex(columns=states, fill_value=0.0).fillna(0.0)
    frames = [
        two_sample_test(wa[s], wb[s], equal_var=equal_var, alternative=alternative,
                        alpha=alpha, names=names, state=s)
        for s in states
    ]
    return pd.concat(frames, ignore_index=True)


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
    wide = _wide(distribution)
    frames = []
    for state, expected in baseline.items():
        values = wide[state].fillna(0.0) if state in wide.columns else np.zeros(len(wide))
        frames.append(one_sample_test(values, float(expected), alpha=alpha,
                                      names=(name, baseline_name), state=str(state)))
    return pd.concat(frames, ignore_index=True)


def modal_state_test(
    distribution: pd.DataFrame, *, alpha: float = ALPHA, name: str = "a"
) -> pd.DataFrame:
    """Is the modal state's share significantly above every other state's? (paired)

    The modal state is the one with the largest mean share; each other state is compared
    with it by a one-sided paired t test over trials (the shares of one trial are not
    independent, so pairing is the right test). ``significant`` is per comparison; the
    claim holds when every row is significant.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"trial": [0, 0, 1, 1, 2, 2], "state": ["0:1", "1:0"] * 3,
    ...                   "share_pct": [30.0, 70.0, 35.0, 65.0, 20.0, 80.0]})
    >>> r = modal_state_test(d)
    >>> r["a"].iloc[0], r["state"].tolist(), bool(r["significant"].all())
    ('1:0', ['0:1'], True)
    """
    wide = _wide(distribution).fillna(0.0)
    modal = str(wide.mean().idxmax())
    frames = [
        paired_test(wide[modal], wide[s], alternative="greater", alpha=alpha,
                    names=(modal, str(s)), state=str(s))
        for s in wide.columns if s != modal
    ]
    out = pd.concat(frames, ignore_index=True)
    out["test"] = f"modal-paired ({name})"
    return out


def learning_effect(
    learning: Sequence[float],
    frozen: Sequence[float],
    *,
    alternative: Alternative = "greater",
    alpha: float = ALPHA,
) -> dict[str, Any]:
    """The learning effect: a learning run against its frozen twin (DESIGN.md, "Controls").

    Student's t over trials, as the paper tests (90 %), one-sided in the claimed
    direction ``alternative`` (``p``), with the two-sided p beside it. ``significant``
    is whether the learning run differs from the frozen one in that direction.

    Examples
    --------
    >>> e = learning_effect([40.0, 42.0, 44.0], [30.0, 31.0, 35.0])
    >>> e["difference"], e["significant"], e["p"] < e["p_two_sided"]
    (10.0, True, True)
    """
    one = two_sample_test(learning, frozen, alternative=alternative, alpha=alpha,
                          names=("learning", "frozen")).iloc[0]
    two = two_sample_test(learning, frozen, alpha=alpha, names=("learning", "frozen")).iloc[0]
    p = float(one["p"])
    return {
        "learning_mean": float(one["mean_a"]),
        "frozen_mean": float(one["mean_b"]),
        "difference": float(one["mean_a"] - one["mean_b"]),
        "p": p if np.isfinite(p) else None,
        "p_two_sided": float(two["p"]) if np.isfinite(two["p"]) else None,
        "alternative": alternative,
        "alpha": alpha,
        "significant": bool(one["significant"]),
    }

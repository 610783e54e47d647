"""When has a run converged? The paper's convergence period, measured by a stated rule.

The paper "defined a convergence period and a stable period according to the stability
of the system performance" and printed 2.5 h (Tables 1-3) and 15 h (Table 4), without
the rule. We measure it with the **marginal standard error rule** (MSER, White 1997;
the standard truncation rule for the initial transient of simulation output): for the
mean performance series over trials ``x_1 .. x_n`` (value per hour in bins of ``bin_h``),
truncate the first ``d`` bins where

    MSER(d) = Σ_{i > d} (x_i − x̄_d)² / (n − d)²

is smallest (``x̄_d`` the mean of the bins after ``d``), searching ``d <= n / 2`` as
the rule prescribes (the second half is never truncated). MSER trades bias (a transient
left in) against variance (data thrown away), so a flat series gives ``d = 0`` and a
series that climbs for its first hours gives the end of the climb.

Examples
--------
>>> import numpy as np
>>> x = np.r_[np.linspace(0.0, 9.0, 10), np.full(30, 10.0) + np.tile([0.1, -0.1], 15)]
>>> mser_truncation(x)
10
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.simulation.analysis import metrics

__all__ = ["mser_truncation", "mser_statistics", "measured_convergence", "CONVERGENCE_RULE"]

#: The rule as the report states it.
CONVERGENCE_RULE = ("MSER (White 1997): the truncation d minimising Σ_{i>d}(x_i − x̄_d)² / (n − d)² "
                    "over d <= n/2, x the mean performance over trials in 0.5-h bins")


def mser_statistics(series: Sequence[float]) -> np.ndarray:
    """``MSER(d)`` for ``d = 0 .. n - 2`` (the last bins alone have no spread).

    Examples
    --------
    >>> mser_statistics([1.0, 3.0, 3.0]).round(4).tolist()   # d=0: var 8/3 / 9; d=1: 0
    [0.2963, 0.0]
    """
    x = np.asarray(series, dtype=float)
    if x.ndim != 1 or len(x) < 2 or not np.isfinite(x).all():
        raise ModelError(f"expected a finite series of at least 2 values, got {x.size}",
                         key="series")
    n = len(x)
    # Suffix sums give every d at once: Σ (x - m)^2 = Σ x^2 - (Σ x)^2 / k over the last k.
    rev = x[::-1]
    s1 = np.cumsum(rev)[::-1]
    s2 = np.cumsum(rev**2)[::-1]
    k = n - np.arange(n)
    ss = np.maximum(s2 - s1**2 / k, 0.0)
    return (ss / k**2)[: n - 1]


def mser_truncation(series: Sequence[float]) -> int:
    """The number of leading values MSER truncates (``d <= n / 2``; ties to the smallest).

    See the module docstring for an example.
    """
    stat = mser_statistics(series)
    limit = len(np.asarray(series)) // 2
    return int(np.argmin(stat[: limit + 1]))


def measured_convergence(logs: Sequence[Any], *, end_h: float, bin_h: float = 0.5) -> float:
    """The convergence period of a run in hours: MSER on its mean performance over trials.

    Examples
    --------
    >>> from tavc_sched.simulation.experiments.running import run_experiment
    >>> r = run_experiment("base", trials=2, hours=2.0, jobs=1, progress=False, lean=True)
    >>> 0.0 <= measured_convergence(r.logs["base"], end_h=2.0) <= 1.0
    True
    """
    if not logs:
        raise ModelError("no trials to measure", key="logs")
    frame = metrics.performance_over_time(logs, bin_h=bin_h, end_h=end_h)
    mean = frame.groupby("bin_start_h")["value_per_hour"].mean().sort_index()
    if len(mean) < 2:
        return 0.0
    return float(mean.index[mser_truncation(mean.to_numpy(float))])

"""An experiment's claims judged on published summary figures (mean, s.d., trial count).

A criterion is only sound if the published numbers it is meant to reproduce pass it
too: a claim the paper makes, judged by a test its own table fails, tests something
stricter than the paper showed. This module runs each claim kind of an experiment file
on a paper's per-state means and standard deviations, as a normal approximation with
the paper's trial counts -- the only reading summary figures allow:

* state comparisons (``modal``, ``modal_above_all``, ``share_above_control``,
  ``states_not_different``) are Student's t from the summary figures
  (:func:`scipy.stats.ttest_ind_from_stats`, equal variances, as the paper's own
  tests), one-sided where the claim has a direction. Our own runs compare states within
  trials (paired); summary figures cannot be paired, so the published reading is the
  unpaired test, which is the weaker of the two when shares of one trial are negatively
  correlated;
* ``largest_relative_increase`` and ``control_matches_baseline`` are computed from the
  means as our judges compute them;
* a claim whose figures the paper does not give (performance with no s.d., the breakdown
  bookkeeping, Q-tables) is *not given* (``holds`` is None), never a pass.

Examples
--------
>>> from tavc_sched.simulation.experiments.spec import experiment_spec
>>> spec = experiment_spec("base")
>>> runs = {"base": PublishedRun(("2:4", "3:3", "4:2"), (19.0, 41.8, 29.3),
...                              (7.7, 6.6, 9.0), 20)}
>>> r = judge_published(spec, Published(runs))
>>> r.set_index("kind").loc["modal", ["state", "holds"]].tolist()
['3:3', True]
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from tavc_sched._errors import ModelError
from tavc_sched.simulation.analysis.metrics import total_variation
from tavc_sched.simulation.analysis.stats import ALPHA
from tavc_sched.simulation.experiments.spec import ClaimSpec, ExperimentSpec

__all__ = ["PublishedRun", "Published", "judge_published", "PUBLISHED_METHOD"]

#: How the published figures are tested, named in every row that tests.
PUBLISHED_METHOD = ("Student's t from the published mean and s.d. with the paper's trial "
                    "count (normal approximation; unpaired: no per-trial figures are published)")


@dataclass(frozen=True)
class PublishedRun:
    """One run's published state-time figures: per state its mean and s.d. (percent).

    Examples
    --------
    >>> PublishedRun(("0:1", "1:0"), (40.0, 60.0), (5.0, 5.0), 20).mean_of("1:0")
    60.0
    """

    states: tuple[str, ...]
    mean: tuple[float, ...]
    sd: tuple[float, ...] | None
    trials: int

    def __post_init__(self) -> None:
        n = len(self.states)
        if len(self.mean) != n or (self.sd is not None and len(self.sd) != n):
            raise ModelError(f"expected {n} means and s.d.s, one per state", key="published")
        values = list(self.mean) + list(self.sd or ())
        if not all(isinstance(v, (int, float)) and np.isfinite(v) and v >= 0 for v in values):
            raise ModelError("published means and s.d.s must be finite numbers >= 0",
                             key="published")
        if int(self.trials) < 2:
            raise ModelError(f"expected at least 2 trials, got {self.trials}", key="published")

    def mean_of(self, state: str) -> float:
        """The mean share of ``state`` (0 for a state the table does not list)."""
        return float(self.mean[self.states.index(state)]) if state in self.states else 0.0

    def sd_of(self, state: str) -> float | None:
        """The s.d. of ``state``'s share, or None where the table gives none."""
        if self.sd is None:
            return None
        return float(self.sd[self.states.index(state)]) if state in self.states else 0.0


@dataclass(frozen=True)
class Published:
    """A paper's figures for one experiment, keyed by the experiment's run names.

    ``baseline`` is the binomial state distribution the paper prints (percent);
    ``performance`` each run's published mean performance (any unit), where given.
    """

    runs: Mapping[str, PublishedRun]
    baseline: Mapping[str, float] | None = None
    performance: Mapping[str, float] = field(default_factory=dict)


def _t_test(a: PublishedRun, sa: str, b: PublishedRun, sb: str,
            alternative: str) -> tuple[float, float]:
    """Student's t and p of ``a``'s share of ``sa`` against ``b``'s share of ``sb``."""
    res = sps.ttest_ind_from_stats(a.mean_of(sa), a.sd_of(sa), int(a.trials),
                                   b.mean_of(sb), b.sd_of(sb), int(b.trials),
                                   equal_var=True, alternative=alternative)
    return float(res.statistic), float(res.pvalue)


def _row(c: ClaimSpec, index: int, state: str | None, criterion: str, observed: str,
         holds: bool | None, p: float | None = None, method: str = "") -> dict[str, Any]:
    return {"claim_index": index, "kind": c.kind, "state": state, "criterion": criterion,
            "method": method, "observed": observed, "holds": holds,
            "p": None if p is None or not np.isfinite(p) else float(p)}


def _not_given(c: ClaimSpec, i: int, what: str) -> dict[str, Any]:
    return _row(c, i, None, "-", f"not given: {what}", None)


def _main(spec: ExperimentSpec, pub: Published) -> PublishedRun | None:
    run = pub.runs.get(spec.main)
    return run if run is not None and run.sd is not None else None


def _modal(spec: ExperimentSpec, pub: Published, c: ClaimSpec, i: int,
           alpha: float) -> dict[str, Any]:
    main, state = _main(spec, pub), spec.predicted
    if main is None:
        return _not_given(c, i, "the paper gives no s.d. of the main run's shares")
    others = {s: main.mean_of(s) for s in main.states if s != state}
    runner = max(others, key=others.get)
    t, p = _t_test(main, state, main, runner, "greater")
    largest = main.mean_of(state) > others[runner]
    return _row(c, i, state, f"{state} above the runner-up, one-sided p < {alpha:g}",
                f"{state} {main.mean_of(state):g} % vs runner-up {runner} {others[runner]:g} %, "
                f"t = {t:.2f}, p = {p:.3g}", bool(largest and p < alpha), p, PUBLISHED_METHOD)


def _modal_above_all(spec: ExperimentSpec, pub: Published, c: ClaimSpec, i: int,
                     alpha: float) -> dict[str, Any]:
    main, state = _main(spec, pub), spec.predicted
    if main is None:
        return _not_given(c, i, "the paper gives no s.d. of the main run's shares")
    ps = {s: _t_test(main, state, main, s, "greater")[1] for s in main.states if s != state}
    below = [s for s, p in ps.items() if not p < alpha]
    worst = max(ps, key=ps.get)
    observed = (f"above {len(ps) - len(below)} of {len(ps)}; weakest {worst}: "
                f"{main.mean_of(state):g} vs {main.mean_of(worst):g} %, p = {ps[worst]:.3g}")
    return _row(c, i, state, f"{state} above each other state, one-sided p < {alpha:g}",
                observed, not below, max(ps.values()), PUBLISHED_METHOD)


def _share_above_control(spec: ExperimentSpec, pub: Published, c: ClaimSpec, i: int,
                         alpha: float) -> dict[str, Any]:
    main, ctrl, state = _main(spec, pub), pub.runs.get(spec.control), spec.predicted
    if main is None or ctrl is None or ctrl.sd is None:
        return _not_given(c, i, "the paper gives no figures of the random control")
    t, p = _t_test(main, state, ctrl, state, "greater")
    return _row(c, i, state, f"{state}: main above random, one-sided p < {alpha:g}",
                f"{main.mean_of(state):g} +- {main.sd_of(state):g} vs {ctrl.mean_of(state):g} +- "
                f"{ctrl.sd_of(state):g} %, n = {main.trials}, {ctrl.trials}: t = {t:.2f}, "
                f"p = {p:.3g}", bool(p < alpha), p, PUBLISHED_METHOD)


def _largest_relative_increase(spec: ExperimentSpec, pub: Published, c: ClaimSpec, i: int,
                               alpha: float) -> dict[str, Any]:
    main, ctrl, state = pub.runs.get(spec.main), pub.runs.get(spec.control), spec.predicted
    if main is None or ctrl is None:
        return _not_given(c, i, "the paper gives no figures of the random control")
    rel = {s: (main.mean_of(s) - ctrl.mean_of(s)) / ctrl.mean_of(s) for s in main.states
           if ctrl.mean_of(s) > 0}
    best = max(rel, key=rel.get)
    return _row(c, i, state, f"{state} has the largest (mu_a - mu_r) / mu_r",
                f"{state} {rel.get(state, float('nan')):+.2f}; largest {best} {rel[best]:+.2f}",
                best == state, None, "computed from the published means")


def _control_matches_baseline(spec: ExperimentSpec, pub: Published, c: ClaimSpec, i: int,
                              alpha: float) -> dict[str, Any]:
    ctrl = pub.runs.get(spec.control)
    if ctrl is None or pub.baseline is None:
        return _not_given(c, i, "the paper gives no figures of the random control")
    tv = total_variation(dict(zip(ctrl.states, ctrl.mean, strict=True)), dict(pub.baseline))
    return _row(c, i, None, f"total-variation distance < {c.tv_below:g} points",
                f"TV = {tv:.2f} points (the paper's random means against its printed baseline)",
                bool(tv < c.tv_below), None, "computed from the published means")


def _states_not_different(spec: ExperimentSpec, pub: Published, c: ClaimSpec, i: int,
                          alpha: float) -> dict[str, Any]:
    main, other = _main(spec, pub), pub.runs.get(str(c.against))
    if main is None or other is None or other.sd is None:
        return _not_given(c, i, f"the paper gives no s.d.s of {c.against}")
    ps = {s: _t_test(main, s, other, s, "two-sided")[1] for s in main.states}
    differ = [s for s, p in ps.items() if p < alpha]
    observed = f"{len(differ)} of {len(ps)} states differ at 90 %" + (
        ": " + ", ".join(f"{s} (p = {ps[s]:.2g})" for s in differ) if differ else "")
    return _row(c, i, "every state", f"0 states differ, two-sided p < {alpha:g} each",
                observed, not differ, min(ps.values()), PUBLISHED_METHOD)


def _performance_above_control(spec: ExperimentSpec, pub: Published, c: ClaimSpec, i: int,
                               alpha: float) -> dict[str, Any]:
    a, b = pub.performance.get(spec.main), pub.performance.get(spec.control)
    if a is None or b is None:
        return _not_given(c, i, "the paper gives no performance figures")
    return _row(c, i, None, "-", f"not given: means {a:g} vs {b:g} "
                f"({'above' if a > b else 'not above'}), but no s.d. is published", None)


#: The kinds the published figures can judge; every other kind is "not given".
_PUBLISHED_JUDGES: dict[str, Callable[..., dict[str, Any]]] = {
    "modal": _modal,
    "modal_above_all": _modal_above_all,
    "share_above_control": _share_above_control,
    "largest_relative_increase": _largest_relative_increase,
    "control_matches_baseline": _control_matches_baseline,
    "states_not_different": _states_not_different,
    "performance_above_control": _performance_above_control,
}

_COLUMNS: Sequence[str] = ("claim_index", "kind", "state", "criterion", "method", "observed",
                           "holds", "p")


def judge_published(spec: ExperimentSpec, published: Published, *,
                    alpha: float = ALPHA) -> pd.DataFrame:
    """Each claim of ``spec`` judged on ``published`` figures: one row per claim.

    Returns a frame with ``claim_index`` (the claim's position in ``spec.claims``, as in
    the experiment's ``checks``), ``kind``, ``state`` (the state the claim is about),
    ``criterion``, ``method``, ``observed``, ``holds`` (True, False, or None where the
    paper gives no figures for the claim) and ``p`` (where a test ran).

    Examples
    --------
    Table 4's 3:0 share above random: 2.7 +- 4.1 against 1.7 +- 0.6 over 15 trials each.
    Pooled s = sqrt((4.1^2 + 0.6^2) / 2) = 2.93, standard error 2.93 sqrt(2/15) = 1.07,
    t = 1.0 / 1.07 = 0.93 on 28 d.f.: one-sided p = 0.18, not significant at 90 %.

    >>> from tavc_sched.simulation.experiments.spec import experiment_spec
    >>> spec = experiment_spec("heterogeneous")
    >>> runs = {"heterogeneous": PublishedRun(("0:0", "3:0"), (97.3, 2.7), (4.1, 4.1), 15),
    ...         "heterogeneous-random": PublishedRun(("0:0", "3:0"), (98.3, 1.7), (0.6, 0.6),
    ...                                              15)}
    >>> r = judge_published(spec, Published(runs)).set_index("kind")
    >>> round(float(r.loc["share_above_control", "p"]), 2), r.loc["share_above_control", "holds"]
    (0.18, False)
    """
    rows = []
    for i, claim in enumerate(spec.claims):
        judge = _PUBLISHED_JUDGES.get(claim.kind)
        if judge is None:
            rows.append(_not_given(claim, i, "the paper publishes no figures for this claim"))
        else:
            rows.append(judge(spec, published, claim, i, alpha))
    return pd.DataFrame(rows, columns=list(_COLUMNS))

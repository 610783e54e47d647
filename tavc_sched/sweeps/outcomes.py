"""What a sweep records per trial, and what the model predicts per sweep point.

Prediction (per point, :func:`predict`). ``c[k, n]`` comes from exact MVA of the
scenario's circuits (:func:`tavc_sched.simulation.theory.queueing_model.completion_frequencies`)
for the robots present when the stable window starts (robots of the scenario plus
``add_robot`` minus ``remove_robot`` events up to then). From it,
:mod:`tavc_sched.games.slots` gives the *slot-optimal* allocation (largest
``sum_k w_k c[k, n_k]``) and the pure *equilibria* of the average-reward game (no robot
earns more on average, ``w_k c[k, n] / n``, by moving). The two are kept apart
(DESIGN.md: equilibrium is not slot optimality). Robots of several speeds have no
single ``c[k, n]``; their points get no prediction (empty state, NaN shares).

Outcomes (per trial, :func:`trial_outcomes`). States are ``h:l`` counts of robots per
circuit by the circuit of their last target (``by="circuit"`` of
:mod:`tavc_sched.simulation.analysis.metrics`, also for groups of robots). Over the stable window
``[convergence_hours, hours)``:

* ``modal_state`` — the state with the largest share of time;
* ``optimal_state`` / ``optimal_share_pct`` — the slot-optimal state and the percentage
  of time spent in it; ``equilibrium_states`` (``|``-joined) / ``equilibrium_share_pct``
  — the same for the set of equilibrium states (time in any of them);
* ``state_time_json`` — the whole state-time distribution (percent per state) as JSON
  text, so trials with different robot counts share one column schema;
* ``deliveries`` / ``value_per_hour`` — the performance: value-weighted deliveries per
  hour (a delivery counts when its traversal ends in the window);
* ``convergence_h`` / ``converged`` — the settling time of the windowed share of the
  modal state, :func:`convergence_time`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from tavc_sched.simulation.analysis import metrics
from tavc_sched.sweeps.spec import ConvergenceSpec

#: The default convergence parameters (1-hour window, 10-point band).
DEFAULT_CONVERGENCE = ConvergenceSpec()

__all__ = ["Prediction", "predict", "convergence_time", "trial_outcomes", "state_label",
           "OUTCOME_COLUMNS"]

#: Columns each outcome adds to a trial row.
OUTCOME_COLUMNS: dict[str, tuple[str, ...]] = {
    "modal_state": ("modal_state",),
    "predicted_share": ("optimal_state", "optimal_share_pct", "equilibrium_states",
                        "equilibrium_share_pct"),
    "state_time": ("state_time_json",),
    "performance": ("deliveries", "value_per_hour"),
    "convergence": ("convergence_h", "converged"),
}


def state_label(counts: Sequence[int]) -> str:
    """The ``h:l`` label of a count vector (robots per circuit, circuit order).

    Examples
    --------
    >>> state_label((3, 3))
    '3:3'
    """
    return ":".join(str(int(n)) for n in counts)


@dataclass(frozen=True)
class Prediction:
    """The model's prediction for a sweep point.

    ``optimal`` is the slot-optimal state (``None`` without a prediction),
    ``equilibria`` the pure average-reward equilibrium states, ``c`` the MVA table
    ``c[k, n]`` (completions per hour) it was computed from, ``reason`` why there is no
    prediction when there is none.
    """

    n_robots: int
    optimal: str | None
    equilibria: tuple[str, ...] = ()
    c: tuple[tuple[float, ...], ...] | None = None
    reason: str = ""

    def __post_init__(self) -> None:
        if self.n_robots < 0:
            raise ValueError(f"n_robots must be non-negative, got {self.n_robots}")

    def to_mapping(self) -> dict[str, Any]:
        """JSON-able form (for the manifest)."""
        return {"n_robots": self.n_robots, "optimal": self.optimal,
                "equilibria": list(self.equilibria),
                "c": None if self.c is None else [list(r) for r in self.c],
                "reason": self.reason}

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> Prediction:
        """Inverse of :meth:`to_mapping`."""
        c = data.get("c")
        return cls(int(data["n_robots"]), data.get("optimal"), tuple(data.get("equilibria", ())),
                   None if c is None else tuple(tuple(float(x) for x in r) for r in c),
                   str(data.get("reason", "")))


def _robots_at(scenario: Any, hours: float) -> tuple[int, list[float]]:
    speeds = [float(r.speed) for r in scenario.robots]
    n = len(speeds)
    for ev in scenario.events:
        if ev.at_hours > hours:
            break
        if ev.kind == "add_robot":
            n += 1
            speeds.append(float(ev.speed))
        elif ev.kind == "remove_robot":
            n -= 1
    return n, speeds


def predict(scenario: Any, *, at_hours: float | None = None) -> Prediction:
    """Slot-optimal and equilibrium states of a scenario, from ``c[k, n]`` by exact MVA.

    ``at_hours`` (default the scenario's ``convergence_hours``) fixes which robots are
    counted: those present after the events up to then.

    Examples
    --------
    Two identical circuits worth 2200 and 2000, six robots of one speed:

    >>> from tavc_sched.simulation.scenario import Scenario
    >>> from tavc_sched.simulation.theory.queueing_model import CircuitGeometry, first_principles_params
    >>> circuits = [{"name": "high", "value": 2200.0, "source": [2, 6], "sink": [2.5, 1.5]},
    ...             {"name": "low", "value": 2000.0, "source": [10, 6], "sink": [9.5, 1.5]}]
    >>> model = first_principles_params([CircuitGeometry(**c) for c in circuits],
    ...                                 target_traversal_s=72.0, congestion=0.3)
    >>> sc = Scenario.from_mapping({"circuits": circuits, "robots": {"count": 6, "speed": 0.25},
    ...                             "queueing": model.to_mapping()})
    >>> p = predict(sc)
    >>> p.optimal, p.equilibria
    ('3:3', ('3:3',))
    """
    from tavc_sched.games.slots import equilibrium_allocations, optimal_allocation
    from tavc_sched.simulation.theory.queueing_model import completion_frequencies

    at = scenario.convergence_hours if at_hours is None else float(at_hours)
    n, speeds = _robots_at(scenario, at)
    if n <= 0:
        return Prediction(max(n, 0), None, reason="no robots")
    if len(set(speeds)) > 1:
        return Prediction(n, None, reason="robots of several speeds have no single c[k, n]")
    c = completion_frequencies(scenario, n, speed=speeds[0])
    w = [float(ci.value) for ci in scenario.circuits]
    opt = optimal_allocation(c, w, n)
    eq = equilibrium_allocations(c, w, n)
    return Prediction(n, state_label(opt.counts), tuple(state_label(e) for e in eq),
                      tuple(tuple(float(x) for x in row) for row in c))


def _cumulative(iv: pd.DataFrame, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Breakpoints and cumulative seconds of the masked intervals (piecewise linear)."""
    starts = iv["start_s"].to_numpy(float)
    ends = iv["end_s"].to_numpy(float)
    # Flat between intervals and across unmasked ones; slope 1 within masked ones.
    xs = np.column_stack([starts, ends]).ravel()
    gain = np.where(mask, ends - starts, 0.0)
    after = np.cumsum(gain)
    ys = np.column_stack([after - gain, after]).ravel()
    return xs, ys


def convergence_time(
    intervals: pd.DataFrame,
    target: str,
    *,
    level_pct: float,
    end_h: float,
    spec: ConvergenceSpec = DEFAULT_CONVERGENCE,
) -> float:
    """Settling time (hours) of the windowed share of time in state ``target``.

    Definition. ``r(t)`` is the percentage of the (defined) time in ``[t - W, t]`` spent
    in ``target``, ``W = spec.window_hours``, evaluated at ``t = W, W + step, ...,
    end_h``. The convergence time is the first such ``t`` from which ``r`` stays within
    ``spec.band_pct`` percentage points of ``level_pct`` (the share over the stable
    window) up to the end of the trial; NaN if even the last window is outside the band.
    It cannot be resolved below ``W``: a trial in band from the first window on gets
    ``W``. Sweeps use the stable window's modal state as ``target``.

    ``intervals`` is :func:`tavc_sched.simulation.analysis.metrics.state_intervals` of the trial.

    Examples
    --------
    A trial that is in state "a" only from 2 h on, with 1-hour windows:

    >>> import pandas as pd
    >>> iv = pd.DataFrame({"start_s": [0.0, 7200.0], "end_s": [7200.0, 18000.0],
    ...                    "state": ["b", "a"]})
    >>> convergence_time(iv, "a", level_pct=100.0, end_h=5.0,
    ...                  spec=ConvergenceSpec(window_hours=1.0, band_pct=5.0))
    3.0
    """
    W = spec.window_hours * 3600.0
    end = float(end_h) * 3600.0
    if end < W or len(intervals) == 0:
        return math.nan
    states = intervals["state"].to_numpy(object)
    defined = np.array([s is not None and not (isinstance(s, float) and math.isnan(s))
                        for s in states])
    in_target = defined & (states == target)
    xt, yt = _cumulative(intervals, in_target)
    xd, yd = _cumulative(intervals, defined)
    n_steps = int(math.floor((end - W) / (spec.step * 3600.0) + 1e-9))
    t = W + spec.step * 3600.0 * np.arange(n_steps + 1)
    if t[-1] < end - 1e-6:
        t = np.r_[t, end]
    hit = np.interp(t, xt, yt) - np.interp(t - W, xt, yt)
    den = np.interp(t, xd, yd) - np.interp(t - W, xd, yd)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(den > 0, 100.0 * hit / den, np.nan)
    inside = np.abs(r - level_pct) <= spec.band_pct + 1e-9
    if not inside[-1]:
        return math.nan
    # The last index at which r is outside the band; convergence is the next grid time.
    outside = np.flatnonzero(~inside)
    first = 0 if outside.size == 0 else int(outside[-1]) + 1
    return float(t[first] / 3600.0)


def _n_circuits(log: Any) -> int:
    return metrics.state_space(log, "circuit").n_circuits


def _window_shares(iv: pd.DataFrame, a: float, b: float, n_circuits: int) -> dict[str, float]:
    """Percent of the defined time in ``[a, b]`` per state, every possible state listed.

    The same distribution as :func:`tavc_sched.simulation.analysis.metrics.state_time` over that
    window (tested), from intervals already computed for the whole trial.
    """
    lo = np.maximum(iv["start_s"].to_numpy(float), a)
    hi = np.minimum(iv["end_s"].to_numpy(float), b)
    keep = (hi > lo) & iv["state"].notna().to_numpy()
    if not keep.any():
        return {}
    time_s = pd.Series(hi[keep] - lo[keep]).groupby(iv["state"].to_numpy(object)[keep]).sum()
    labels = metrics.possible_states(iv["present"].to_numpy(object)[keep],
                                     metrics.StateSpace("circuit", n_circuits),
                                     observed=time_s.index)
    total = float(time_s.sum())
    return {x: 100.0 * float(time_s.get(x, 0.0)) / total for x in labels}


def trial_outcomes(
    log: Any,
    *,
    prediction: Prediction,
    stable_from_h: float,
    end_h: float,
    outcomes: Sequence[str],
    convergence: ConvergenceSpec = DEFAULT_CONVERGENCE,
) -> dict[str, Any]:
    """The outcome columns (:data:`OUTCOME_COLUMNS`) of one trial log.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> log = SimpleNamespace(
    ...     robots=pd.DataFrame({"robot": [0, 1], "added_s": [0.0, 0.0]}),
    ...     visits=pd.DataFrame({"time_s": [0.0, 0.0, 900.0], "robot": [0, 1, 1],
    ...                          "circuit": [0, 1, 0], "target": ["sink"] * 3}),
    ...     traversals=pd.DataFrame({"circuit": [0], "value": [2.0], "end_s": [900.0]}),
    ...     n_circuits=2, duration_s=3600.0)
    >>> out = trial_outcomes(log, prediction=Prediction(2, "1:1", ("2:0",)),
    ...                      stable_from_h=0.0, end_h=1.0,
    ...                      outcomes=["modal_state", "predicted_share", "performance"])
    >>> out["modal_state"], out["optimal_share_pct"], out["equilibrium_share_pct"]
    ('2:0', 25.0, 75.0)
    >>> out["value_per_hour"]
    2.0
    """
    out: dict[str, Any] = {}
    # One pass over the log: the whole trial's intervals serve both the stable-window
    # distribution and the convergence time.
    iv = metrics.state_intervals(log, start_h=0.0, end_h=end_h, by="circuit")
    share = _window_shares(iv, stable_from_h * 3600.0, end_h * 3600.0, _n_circuits(log))
    valid = bool(share) and all(math.isfinite(v) for v in share.values())
    modal = max(share, key=lambda s: share[s]) if valid else ""
    if "modal_state" in outcomes:
        out["modal_state"] = modal
    if "predicted_share" in outcomes:
        opt = prediction.optimal
        out["optimal_state"] = opt or ""
        out["optimal_share_pct"] = float(share.get(opt, 0.0)) if opt and valid else math.nan
        eq = prediction.equilibria
        out["equilibrium_states"] = "|".join(eq)
        out["equilibrium_share_pct"] = (float(sum(share.get(s, 0.0) for s in eq))
                                        if eq and valid else math.nan)
    if "state_time" in outcomes:
        out["state_time_json"] = json.dumps({s: float(v) for s, v in share.items()},
                                            allow_nan=True)
    if "performance" in outcomes:
        perf = metrics.performance([log], start_h=stable_from_h, end_h=end_h).iloc[0]
        out["deliveries"] = int(perf["deliveries"])
        out["value_per_hour"] = float(perf["value_per_hour"])
    if "convergence" in outcomes:
        conv = math.nan
        if valid:
            conv = convergence_time(iv, modal, level_pct=float(share[modal]), end_h=end_h,
                                    spec=convergence)
        out["convergence_h"] = conv
        out["converged"] = bool(np.isfinite(conv))
    return out

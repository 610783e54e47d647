"""Per-trial outcomes and per-point predictions, against direct computations."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from tavc_sched.simulation.scenario import load_scenario
from tavc_sched.simulation.theory.queueing_model import completion_frequencies
from tavc_sched.simulation.trial.log import TrialLog, frame
from tavc_sched.sweeps.outcomes import Prediction, convergence_time, predict, trial_outcomes
from tavc_sched.sweeps.spec import ConvergenceSpec


def _oracle_settling(states_per_second, target, level, end_s, window_s, step_s, band):
    """Windowed share by counting whole seconds, then the settling time by a plain loop."""
    hit = np.array([s == target for s in states_per_second], dtype=float)
    defined = np.array([s is not None for s in states_per_second], dtype=float)
    times = list(range(window_s, end_s + 1, step_s))
    r = []
    for t in times:
        d = defined[t - window_s:t].sum()
        r.append(100.0 * hit[t - window_s:t].sum() / d if d else math.nan)
    ok = [abs(x - level) <= band for x in r]
    if not ok[-1]:
        return math.nan
    j = len(ok) - 1
    while j > 0 and ok[j - 1]:
        j -= 1
    return times[j] / 3600.0


def _random_case(seed):
    rng = np.random.default_rng(seed)
    end_s, window_s, step_s = 7200, 600, 60
    # Random piecewise-constant states on whole seconds, settling into "a" late on.
    cuts = np.sort(rng.choice(np.arange(10, end_s, 10), size=500, replace=False))
    edges = np.r_[0, cuts, end_s]
    bias = np.linspace(0.2, 0.95, len(edges) - 1)
    states = [None if rng.random() < 0.05 else ("a" if rng.random() < b else "b") for b in bias]
    iv = pd.DataFrame({"start_s": edges[:-1].astype(float), "end_s": edges[1:].astype(float),
                       "state": states})
    per_second = [s for s, a, b in zip(states, edges[:-1], edges[1:], strict=True)
                  for _ in range(a, b)]
    # The level is the last hour's share, as a sweep's stable-window level would be.
    last = [s for s in per_second[-3600:] if s is not None]
    level = 100.0 * sum(s == "a" for s in last) / len(last)
    band = float(rng.uniform(8.0, 25.0))
    spec = ConvergenceSpec(window_hours=window_s / 3600, band_pct=band, step_hours=step_s / 3600)
    got = convergence_time(iv, "a", level_pct=level, end_h=end_s / 3600, spec=spec)
    want = _oracle_settling(per_second, "a", level, end_s, window_s, step_s, band)
    return got, want


@pytest.mark.parametrize("seed", range(8))
def test_convergence_time_matches_a_second_by_second_count(seed):
    got, want = _random_case(seed)
    if math.isnan(want):
        assert math.isnan(got)
    else:
        assert got == pytest.approx(want, abs=1e-9)


def test_random_cases_include_settled_and_unsettled_trials():
    wants = [_random_case(seed)[1] for seed in range(8)]
    assert 2 <= sum(math.isfinite(w) for w in wants) <= 6


def test_convergence_time_is_nan_when_the_last_window_is_out_of_band():
    iv = pd.DataFrame({"start_s": [0.0, 3000.0], "end_s": [3000.0, 3600.0], "state": ["a", "b"]})
    spec = ConvergenceSpec(window_hours=0.1, band_pct=10.0)
    assert math.isnan(convergence_time(iv, "a", level_pct=90.0, end_h=1.0, spec=spec))
    assert convergence_time(iv, "a", level_pct=100.0, end_h=0.8, spec=spec) == pytest.approx(0.1)


def _log():
    # Two robots, two circuits; the state is (robots on circuit 0):(robots on circuit 1).
    # 0-1000 s 1:1, 1000-2500 s 2:0, 2500-3600 s 1:1 (robot 1 back on circuit 1).
    robots = frame("robots", [(0, "r1", 0.25, None, 0.0, np.nan, 0),
                              (1, "r2", 0.25, None, 0.0, np.nan, 1)])
    visits = frame("visits", [(1000.0, 1, 0, "source"), (2500.0, 1, 1, "sink")])
    trav = frame("traversals", [(0, 0, 0.0, 500.0, 500.0, 4.0, 2000.0),
                                (0, 0, 500.0, 1900.0, 1400.0, 1.4, 2000.0),
                                (1, 1, 1000.0, 2500.0, 1500.0, 1.0, 1500.0)])
    empty = TrialLog.empty()
    return TrialLog(robots, visits, trav, empty.q_snapshots, empty.events,
                    meta={"hours": 1.0, "circuits": [{"name": "a", "value": 2000.0},
                                                     {"name": "b", "value": 1500.0}]})


def test_trial_outcomes_by_hand():
    pred = Prediction(2, "1:1", ("2:0", "0:2"))
    out = trial_outcomes(_log(), prediction=pred, stable_from_h=0.0, end_h=1.0,
                         outcomes=["modal_state", "predicted_share", "state_time", "performance"])
    share = json.loads(out["state_time_json"])
    assert share == pytest.approx({"0:2": 0.0, "1:1": 100 * 2100 / 3600, "2:0": 100 * 1500 / 3600})
    assert out["modal_state"] == "1:1"
    assert out["optimal_share_pct"] == pytest.approx(100 * 2100 / 3600)
    assert out["equilibrium_states"] == "2:0|0:2"
    assert out["equilibrium_share_pct"] == pytest.approx(100 * 1500 / 3600)
    assert (out["deliveries"], out["value_per_hour"]) == (3, pytest.approx(5500.0))
    assert "convergence_h" not in out


def test_trial_outcomes_stable_window_excludes_the_convergence_period():
    out = trial_outcomes(_log(), prediction=Prediction(2, None), stable_from_h=1200 / 3600,
                         end_h=1.0, outcomes=["modal_state", "predicted_share", "performance"])
    # 1200-3600 s: 2:0 for 1300 s, 1:1 for 1100 s; deliveries ending in the window: 1900, 2500.
    assert out["modal_state"] == "2:0"
    assert math.isnan(out["optimal_share_pct"]) and out["optimal_state"] == ""
    assert out["value_per_hour"] == pytest.approx(3500 / (2400 / 3600))


def _brute(c, w, n):
    best, eqs = None, []
    for h in range(n + 1):
        counts = (h, n - h)
        t = sum(w[k] * c[k, counts[k]] for k in range(2))
        if best is None or t > best[0] + 1e-9:
            best = (t, counts)
        avg = [w[k] * c[k, counts[k]] / counts[k] if counts[k] else None for k in range(2)]
        join = [w[k] * c[k, counts[k] + 1] / (counts[k] + 1) if counts[k] < n else -1
                for k in range(2)]
        if all(avg[k] is None or avg[k] >= join[1 - k] - 1e-9 for k in range(2)):
            eqs.append(f"{counts[0]}:{counts[1]}")
    return f"{best[1][0]}:{best[1][1]}", tuple(eqs)


@pytest.mark.parametrize("high", [2000.0, 2300.0, 2600.0, 3400.0])
def test_predict_matches_enumeration_over_allocations(sweep_dir, high):
    sc = load_scenario(sweep_dir / "base.toml").with_overrides({"circuits.high.value": high})
    c = completion_frequencies(sc, 4)
    want_opt, want_eq = _brute(c, [high, 2000.0], 4)
    got = predict(sc)
    assert (got.optimal, got.equilibria, got.n_robots) == (want_opt, want_eq, 4)


def test_predict_counts_robots_after_events_and_declines_mixed_speeds(sweep_dir):
    sc = load_scenario(sweep_dir / "base.toml")
    gone = sc.with_overrides({"events": [{"at_hours": 0.0, "kind": "remove_robot",
                                          "circuit": "high"}]})
    assert predict(gone).n_robots == 3
    assert predict(gone, at_hours=0.0).optimal.count(":") == 1
    mixed = sc.with_overrides({"robots": [{"name": "f", "speed": 0.3}, {"name": "s", "speed": 0.2}]})
    p = predict(mixed)
    assert p.optimal is None and p.equilibria == () and "speeds" in p.reason


def test_stable_window_distribution_equals_metrics_state_time_on_a_simulated_trial(sweep_dir):
    from tavc_sched.simulation.analysis import metrics
    from tavc_sched.simulation.backends import get_backend

    sc = load_scenario(sweep_dir / "base.toml").with_overrides(
        {"events": [{"at_hours": 0.4, "kind": "remove_robot", "circuit": "high"}]})
    (log,) = get_backend("queueing").run_seeds(sc, [3], hours=1.0)
    out = trial_outcomes(log, prediction=predict(sc), stable_from_h=0.25, end_h=1.0,
                         outcomes=["modal_state", "state_time", "convergence"])
    want = metrics.state_time(log, start_h=0.25, end_h=1.0, by="circuit")
    got = json.loads(out["state_time_json"])
    assert list(got) == want["state"].tolist()       # 4-robot and 3-robot states, in order
    assert list(got.values()) == pytest.approx(want["share_pct"].tolist())
    assert out["modal_state"] == want.loc[want["share_pct"].idxmax(), "state"]

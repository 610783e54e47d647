"""Learning curves: cut controls equal separate runs; the first point is the experiment.

The curve's controls are run once at the longest horizon and cut at each horizon. That is
only sound if a trial's first H hours do not depend on how long it runs; these tests
check it against separate runs (the oracle), for a run from scratch and for a
continuation, and check the curve's numbers against ``run_experiment`` at a horizon.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tavc_sched._errors import ModelError
from tavc_sched.simulation.analysis import metrics
from tavc_sched.simulation.analysis.convergence import mser_statistics, mser_truncation
from tavc_sched.simulation.batch.runner import run_trials
from tavc_sched.simulation.experiments.curves import _band, learning_curve, onsets
from tavc_sched.simulation.experiments.running import SCENARIO_DIR, run_experiment
from tavc_sched.simulation.scenario import load_scenario


def _same_tables(a, b):
    for name in ("visits", "traversals", "events"):
        pd.testing.assert_frame_equal(getattr(a, name).reset_index(drop=True),
                                      getattr(b, name).reset_index(drop=True))


@pytest.mark.parametrize("scenario", ["base.toml", "base_random.toml"])
def test_a_cut_run_is_the_shorter_run(scenario):
    sc = load_scenario(SCENARIO_DIR / scenario)
    short = run_trials(sc, trials=3, seed=11, hours=1.5, jobs=1, progress=False)
    long = run_trials(sc, trials=3, seed=11, hours=4.0, jobs=1, progress=False)
    for s, lg in zip(short, long, strict=True):
        cut = lg.truncated(1.5)
        _same_tables(s, cut)
        assert metrics.state_time(s, start_h=0.5).equals(metrics.state_time(cut, start_h=0.5))
        assert cut.end_state == {} and cut.meta["truncated_from_hours"] == 4.0


def test_a_cut_continuation_is_the_shorter_continuation():
    base = load_scenario(SCENARIO_DIR / "base_random.toml")
    vac = load_scenario(SCENARIO_DIR / "vacancy_random.toml")
    starts = [log.end_state for log in run_trials(base, trials=2, seed=3, hours=1.0, jobs=1,
                                                  progress=False)]
    short = run_trials(vac, trials=2, seed=5, hours=1.0, starts=starts, jobs=1, progress=False)
    long = run_trials(vac, trials=2, seed=5, hours=3.0, starts=starts, jobs=1, progress=False)
    for s, lg in zip(short, long, strict=True):
        _same_tables(s, lg.truncated(1.0))
        # The breakdown at time 0 is kept; the robot it removed stays removed.
        assert lg.truncated(1.0).robots["removed_s"].notna().sum() == 1


def test_truncated_refuses_bad_hours():
    log = run_trials(load_scenario(SCENARIO_DIR / "base.toml"), trials=1, seed=1, hours=0.2,
                     jobs=1, progress=False)[0]
    with pytest.raises(ModelError):
        log.truncated(float("nan"))


def test_the_curve_at_a_horizon_is_the_experiment_at_that_horizon():
    curve = learning_curve("vacancy", horizons=(1.0, 2.0), trials=3, jobs=1, progress=False)
    alone = run_experiment("vacancy", trials=3, hours=2.0, jobs=1, progress=False)
    own = curve.points[curve.points["role"] != "runner-up"]
    pts = own[own["horizon_h"] == 2.0].set_index(["run", "quantity"])
    # The learning run and its twin are the same runs; the random control was cut from a
    # longer run whose base-random ran for the shortest horizon (1 h), so compare it with
    # the experiment at 1 h, where the chains coincide.
    for run in ("vacancy", "vacancy-frozen"):
        share = alone.state_time[alone.state_time["run"] == run]
        want = metrics.summarize_state_time(share).set_index("state")["mean"].get("3:2", 0.0)
        assert pts.loc[(run, "predicted_share"), "mean"] == pytest.approx(want)
    first = run_experiment("vacancy", trials=3, hours=1.0, jobs=1, progress=False)
    pts1 = own[own["horizon_h"] == 1.0].set_index(["run", "quantity"])
    for run in ("vacancy", "vacancy-frozen", "vacancy-random"):
        perf = first.performance.loc[first.performance["run"] == run, "value_per_hour"]
        assert pts1.loc[(run, "performance"), "mean"] == pytest.approx(perf.mean())
    # The effects are the experiment's paired effects, horizon by horizon.
    eff = curve.effects.set_index(["horizon_h", "quantity"])
    assert eff.loc[(2.0, "predicted_share"), "p"] == pytest.approx(
        alone.learning_effect["predicted_share"]["p"])
    # The runner-up line is the learning run's share of the state 3:2 is tested against.
    runner = curve.points[curve.points["role"] == "runner-up"].set_index("horizon_h")
    modal = curve.modal.set_index("horizon_h")
    assert (runner["state"] == modal["runner_up"]).all()
    assert runner["mean"].to_numpy() == pytest.approx(modal["runner_up_mean"].to_numpy())
    assert set(curve.structure.columns) >= {"trials_with", "rule_dedicated"}
    assert (curve.structure["trials"] == 3).all()


def test_curve_arguments_are_checked():
    with pytest.raises(ModelError, match="no learning run"):
        learning_curve("hand-coded", horizons=(1.0,), trials=2, jobs=1, progress=False)
    with pytest.raises(TypeError):
        learning_curve("base", horizons="10", trials=2, jobs=1, progress=False)
    with pytest.raises(ModelError):
        learning_curve("base", horizons=(0.0,), trials=2, jobs=1, progress=False)


def test_onset_needs_every_longer_horizon():
    c = pd.DataFrame({"horizon_h": [10, 20, 30, 50] * 2, "claim": ["a"] * 4 + ["b"] * 4,
                      "holds": [True, True, False, True, False, True, True, True]})
    got = onsets(c).set_index("claim")
    # a: a chance pass at 10-20 h does not count, only 50 h holds from there on.
    assert got.loc["a", "onset_h"] == 50.0 and got.loc["a", "holds_at_h"] == [10.0, 20.0, 50.0]
    assert got.loc["b", "onset_h"] == 20.0


def test_band_is_the_t_interval():
    # Mean 2, s.d. 1 over 4 values: half-width t(0.95, 3) / 2 = 2.3534 / 2.
    mean, sd, lo, hi = _band(np.array([1.0, 2.0, 2.0, 3.0]) * 1.0)
    assert mean == 2.0 and sd == pytest.approx(np.sqrt(2 / 3))
    from scipy import stats as sps

    half = sps.t.ppf(0.95, 3) * np.sqrt(2 / 3) / 2
    assert (lo, hi) == pytest.approx((2 - half, 2 + half))


def test_mser_against_the_definition():
    rng = np.random.default_rng(2)
    x = np.r_[np.linspace(-5, 0, 8), rng.normal(0, 0.3, 40)]
    stat = mser_statistics(x)
    for d in (0, 3, 8, 20):
        tail = x[d:]
        assert stat[d] == pytest.approx(((tail - tail.mean()) ** 2).sum() / len(tail) ** 2)
    # The truncation is the definition's argmin over d <= n / 2 (= 24 here).
    brute = min(range(25), key=lambda d: ((x[d:] - x[d:].mean()) ** 2).sum() / (48 - d) ** 2)
    assert mser_truncation(x) == brute
    # A step: two low bins, then flat. MSER(2) = 0 and every d < 2 is positive.
    assert mser_truncation([0.0, 0.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0]) == 2
    # A transient longer than half the series is never cut past n / 2 (the rule's bound).
    assert mser_truncation([0.0] * 6 + [1.0, 2.0]) <= 4
    with pytest.raises(ModelError):
        mser_statistics([1.0])

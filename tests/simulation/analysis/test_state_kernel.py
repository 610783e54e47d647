"""state_time's compiled pass agrees with the interval table it replaced (the oracle).

The oracle is the definition: :func:`metrics.state_intervals` (one row per interval with
its label, built with numpy arrays of one row per change), summed per state with pandas,
every possible state listed. The compiled path must give the same frame, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tavc_sched.simulation.analysis import metrics
from tavc_sched.simulation.batch.runner import run_trials
from tavc_sched.simulation.experiments.running import SCENARIO_DIR
from tavc_sched.simulation.scenario import load_scenario


def _oracle(log, start_h=0.0, end_h=None):
    space = metrics.state_space(log)
    iv = metrics.state_intervals(log, start_h=start_h, end_h=end_h, by=space.by,
                                 circuit=space.circuit)
    defined = iv[iv["state"].notna()]
    times = defined.groupby("state")["duration_s"].sum()
    labels = metrics.possible_states(defined["present"], space, observed=times.index)
    time_s = np.array([float(times.get(label, 0.0)) for label in labels])
    total = time_s.sum()
    share = 100.0 * time_s / total if total > 0 else np.full(len(labels), np.nan)
    out = pd.DataFrame({"state": labels, "time_s": time_s, "share_pct": share})
    return out, float(iv.loc[iv["state"].isna(), "duration_s"].sum())


def _logs(scenario, hours, starts=None, seed=7, trials=3, backend="queueing"):
    sc = load_scenario(SCENARIO_DIR / scenario)
    return run_trials(sc, trials=trials, seed=seed, hours=hours, starts=starts, jobs=1,
                      progress=False, backend=backend)


@pytest.mark.parametrize("window", [(0.0, None), (0.5, 2.0), (1.9, 2.0)])
@pytest.mark.parametrize("scenario", ["base.toml", "heterogeneous.toml", "hand_coded.toml"])
def test_same_as_the_interval_table(scenario, window):
    for log in _logs(scenario, 2.0):
        want, undefined = _oracle(log, *window)
        got = metrics.state_time(log, start_h=window[0], end_h=window[1])
        pd.testing.assert_frame_equal(got, want)
        assert got.attrs["undefined_s"] == undefined


def test_same_after_a_breakdown():
    base = _logs("base.toml", 1.0)
    for log in _logs("vacancy.toml", 1.0, starts=[b.end_state for b in base]):
        want, _ = _oracle(log, 0.2)
        pd.testing.assert_frame_equal(metrics.state_time(log, start_h=0.2), want)


def test_same_on_the_spatial_backend():
    for log in _logs("spatial_base.toml", 0.05, trials=1, backend="spatial"):
        want, undefined = _oracle(log)
        got = metrics.state_time(log)
        pd.testing.assert_frame_equal(got, want)
        assert got.attrs["undefined_s"] == undefined

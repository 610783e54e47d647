"""The faster analysis gives the same answers: labels, greedy policies, memo, shared pool."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from layouts import two_circuits

from tavc_sched.simulation.analysis import metrics, policies
from tavc_sched.simulation.batch import runner
from tavc_sched.simulation.experiments import running as experiments
from tavc_sched.simulation.scenario import Scenario


def _naive_labels(table: np.ndarray) -> list[str]:
    return [":".join(map(str, row)) for row in table.tolist()]


@pytest.mark.parametrize("shape", [(0, 2), (1, 1), (50, 2), (200, 3), (30, 16)])
def test_row_labels_equal_one_join_per_row(shape):
    rng = np.random.default_rng(sum(shape))
    table = rng.integers(0, 7, size=shape)
    assert metrics._row_labels(table).tolist() == _naive_labels(table)


def test_row_labels_wide_values_fall_back():
    table = np.array([[10**9, 0, 3, 10**9], [1, 2, 3, 4], [10**9, 0, 3, 10**9]])
    assert metrics._row_labels(table).tolist() == _naive_labels(table)


def _greedy_by_robot(log, at_h: float) -> list[tuple]:
    """The definition: per robot, argmax of each circuit-state row of its last snapshot."""
    names = [str(c) for c in log.meta["circuits"]]
    n = len(names)
    q = log.q_snapshots
    q = q[(q["time_s"] <= at_h * 3600.0 + 1e-6) & (q["state"] >= 0) & (q["state"] < n)]
    out = []
    for robot, sub in q.groupby("robot", sort=True):
        sub = sub[sub["time_s"] == sub["time_s"].max()]
        table = np.full((n, n), -np.inf)
        for s, a, v in sub[["state", "action", "q"]].itertuples(index=False):
            table[int(s), int(a)] = float(v)
        greedy = tuple(int(a) for a in table.argmax(axis=1))
        out.append((int(robot), policies.classify_policy(greedy, names), greedy))
    return out


@pytest.fixture(scope="module")
def base_result():
    return experiments.run_experiment("base", trials=3, hours=1.0, jobs=1, progress=False)


def test_greedy_policies_match_the_definition(base_result):
    logs = base_result.logs["base"]
    for at in (0.0, 0.5, float("inf")):
        got = policies.greedy_policies(logs, at)
        for trial, log in enumerate(logs):
            rows = got[got["trial"] == trial]
            mine = list(zip(rows["robot"], rows["policy"], rows["greedy"], strict=True))
            assert mine == _greedy_by_robot(log, at)


def test_analyse_memo_gives_equal_frames_and_does_not_leak(base_result):
    r = base_result
    first = experiments.analyse(r.spec, r.logs, r.windows)
    first.summary.loc[:, "mean"] = -1.0  # a caller changing its frames ...
    first.performance.loc[:, "value_per_hour"] = -1.0
    again = experiments.analyse(r.spec, r.logs, r.windows)
    experiments._MEMO.clear()
    fresh = experiments.analyse(r.spec, r.logs, r.windows)
    for name in ("state_time", "summary", "performance", "performance_over_time",
                 "statistics", "checks", "traversal_times", "eq9"):
        pd.testing.assert_frame_equal(getattr(again, name), getattr(fresh, name),
                                      check_exact=True)  # ... changes no later result
    for run in fresh.census:
        pd.testing.assert_frame_equal(again.census[run], fresh.census[run], check_exact=True)


def test_memo_does_not_match_other_logs_of_the_same_length(base_result):
    r = base_result
    calls = []
    experiments._memo(("probe",), r.logs["base"], lambda: calls.append(1))
    experiments._memo(("probe",), r.logs["base-frozen"], lambda: calls.append(2))
    experiments._memo(("probe",), list(r.logs["base"]), lambda: calls.append(3))  # same logs
    assert calls == [1, 2]


def test_shared_pool_is_reused_and_gives_the_in_process_logs():
    sc = Scenario.from_mapping({
        "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
        "robots": {"count": 2, "speed": 0.25}})
    assert runner.shared_executor(2) is runner.shared_executor(2)
    alone = runner.run_trials(sc, trials=3, seed=4, hours=0.2, jobs=1, progress=False)
    pooled = [runner.run_trials(sc, trials=3, seed=4, hours=0.2, jobs=2, progress=False)
              for _ in range(2)]
    for logs in pooled:
        for a, b in zip(alone, logs, strict=True):
            pd.testing.assert_frame_equal(a.visits, b.visits, check_exact=True)
            pd.testing.assert_frame_equal(a.q_snapshots, b.q_snapshots, check_exact=True)


def test_memo_entry_goes_with_the_logs():
    import gc

    from tavc_sched.simulation.trial.log import TrialLog

    logs = [TrialLog.empty()]
    experiments._memo(("gone",), logs, lambda: 1)
    key = id(logs[0])
    assert key in experiments._MEMO
    del logs
    gc.collect()
    assert key not in experiments._MEMO


def _per_trial_distribution(logs, **window):
    """The definition: each trial's state_time, stacked over the union of states in
    state order, zero where a trial lacks a state (what the distribution was built as)."""
    frames = []
    for i, log in enumerate(logs):
        one = metrics.state_time(log, **window)
        one.insert(0, "trial", i)
        frames.append(one)
    order = list(dict.fromkeys(s for f in frames for s in f["state"]))
    by = frames[0].attrs["by"]
    order.sort(key=lambda s: (sum(map(int, s.split(":"))) if by == "circuit" else 0,
                              [int(x) for x in s.split(":")]))
    full = pd.concat(frames, ignore_index=True)
    index = pd.MultiIndex.from_product([range(len(frames)), order], names=["trial", "state"])
    full = full.set_index(["trial", "state"]).reindex(index)
    return full.fillna({"time_s": 0.0, "share_pct": 0.0}).reset_index()


_GROUPS = Scenario.from_mapping({
    "scenario": {"snapshot_minutes": 10.0},
    "circuits": two_circuits(),
    "robots": [{"name": "f1", "speed": 0.3, "group": "fast"},
               {"name": "f2", "speed": 0.3, "group": "fast"},
               {"name": "s1", "speed": 0.2, "group": "slow"}],
    "events": [{"at_hours": 0.3, "kind": "remove_robot", "robot": "s1"}]})


@pytest.mark.parametrize("window", [{}, {"start_h": 0.1, "end_h": 0.4}, {"start_h": 0.04},
                                    {"start_h": 2.0, "end_h": 3.0}])
@pytest.mark.parametrize("by", [None, "circuit"])
def test_distribution_equals_the_per_trial_state_times_bit_for_bit(window, by):
    # Robots of two groups (group states by default), one removed mid-trial, windows
    # inside, across and beyond the trial: every float must be the per-trial one.
    from tavc_sched.simulation.backends.queueing.engine import simulate

    logs = [simulate(_GROUPS, seed, hours=0.5) for seed in range(4)]
    logs.append(logs[0].truncated(0.05))  # a short trial: states the others lack
    got = metrics.state_time_distribution(logs, by=by, **window)
    want = _per_trial_distribution(logs, by=by, **window)
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    assert got.attrs == want.attrs

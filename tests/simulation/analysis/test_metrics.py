"""Metrics against hand-built trial logs whose answers are worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from layouts import two_circuits
from scipy import stats as sps

from tavc_sched.simulation.analysis import metrics
from tavc_sched.simulation.trial.log import TrialLog, frame

H = 1 / 3600.0  # one second, in hours (windows are given in hours)


def make_log(robots, visits, traversals=(), *, duration_s=100.0, values=(2200.0, 2000.0),
             q=()) -> TrialLog:
    """A TrialLog from short row lists.

    robots: (robot, group, start_circuit, added_s, removed_s); visits: (time_s, robot,
    circuit); traversals: (robot, circuit, start_s, end_s).
    """
    rob = frame("robots", [(r, f"r{r}", 0.25, g, a, rm, sc) for r, g, sc, a, rm in robots])
    vis = frame("visits", [(t, r, c, "sink") for t, r, c in visits])
    trav = frame("traversals", [
        (r, c, s, e, e - s, values[c] / (e - s), values[c]) for r, c, s, e in traversals])
    qs = frame("q_snapshots", list(q))
    return TrialLog(rob, vis, trav, qs, frame("events", []),
                    meta={"hours": duration_s / 3600.0, "circuits": ["high", "low"],
                          "values": list(values)})


def two_robot_log() -> TrialLog:
    # r0 starts on high (0), r1 on low (1).
    # t=30 r0 reaches low -> 0:2; t=60 r1 reaches high -> 1:1; t=80 r0 reaches high -> 2:0.
    # Intervals: [0,30) 1:1, [30,60) 0:2, [60,80) 1:1, [80,100) 2:0.
    return make_log(
        [(0, None, 0, 0.0, np.nan), (1, None, 1, 0.0, np.nan)],
        [(30.0, 0, 1), (60.0, 1, 0), (80.0, 0, 0)],
    )


def shares(st: pd.DataFrame) -> dict[str, float]:
    return dict(zip(st["state"], st["share_pct"].round(6), strict=True))


def test_state_time_whole_trial_by_hand():
    st = metrics.state_time(two_robot_log())
    # 1:1 = 30 + 20 = 50 s, 0:2 = 30 s, 2:0 = 20 s of 100 s.
    assert shares(st) == {"0:2": 30.0, "1:1": 50.0, "2:0": 20.0}
    assert st["time_s"].sum() == pytest.approx(100.0)


def test_state_time_window_clips_intervals():
    st = metrics.state_time(two_robot_log(), start_h=20 * H, end_h=90 * H)
    # window [20, 90): 1:1 = 10 + 20 = 30 s, 0:2 = 30 s, 2:0 = 10 s; total 70 s.
    assert shares(st) == pytest.approx({"0:2": 300 / 7, "1:1": 300 / 7, "2:0": 100 / 7})


def test_removed_robot_leaves_the_count_and_all_states_are_listed():
    # r0 on high, r1 and r2 on low; r2 is removed at t=40; r0 moves to low at t=70.
    # [0,40) 1:2, [40,70) 1:1, [70,100) 0:2.
    log = make_log(
        [(0, None, 0, 0.0, np.nan), (1, None, 1, 0.0, np.nan), (2, None, 1, 0.0, 40.0)],
        [(70.0, 0, 1)],
    )
    st = metrics.state_time(log)
    # two-robot states first, then three-robot states, each in h order
    assert list(st["state"]) == ["0:2", "1:1", "2:0", "0:3", "1:2", "2:1", "3:0"]
    assert shares(st) == {"0:2": 30.0, "1:1": 30.0, "2:0": 0.0, "0:3": 0.0, "1:2": 40.0,
                          "2:1": 0.0, "3:0": 0.0}
    # after the breakdown window only two-robot states remain
    assert list(metrics.state_time(log, start_h=50 * H)["state"]) == ["0:2", "1:1", "2:0"]


def test_group_states_count_per_group_on_the_high_circuit():
    # fast r0 (high), fast r1 (low), slow r2 (high). High = circuit 0 (value 2200).
    # f:s = fast on high : slow on high.
    # [0,50) 1:1; t=50 r1 -> high: 2:1 until 75; t=75 r2 -> low: 2:0 until 100.
    log = make_log(
        [(0, "fast", 0, 0.0, np.nan), (1, "fast", 1, 0.0, np.nan), (2, "slow", 0, 0.0, np.nan)],
        [(50.0, 1, 0), (75.0, 2, 1)],
    )
    st = metrics.state_time(log)
    assert st.attrs["by"] == "group"
    assert list(st["state"]) == ["0:0", "0:1", "1:0", "1:1", "2:0", "2:1"]
    assert shares(st) == {"0:0": 0.0, "0:1": 0.0, "1:0": 0.0, "1:1": 50.0, "2:0": 25.0,
                          "2:1": 25.0}


def test_group_state_counts_the_high_value_circuit_whatever_its_index():
    # Same log but circuit 1 is worth more: now f:s counts robots on circuit 1.
    # [0,50) fast r1 on 1, slow none -> 1:0; [50,75) 0:0; [75,100) slow r2 on 1 -> 0:1.
    log = make_log(
        [(0, "fast", 0, 0.0, np.nan), (1, "fast", 1, 0.0, np.nan), (2, "slow", 0, 0.0, np.nan)],
        [(50.0, 1, 0), (75.0, 2, 1)],
        values=(2000.0, 2200.0),
    )
    got = shares(metrics.state_time(log))
    assert {k: v for k, v in got.items() if v} == {"1:0": 50.0, "0:0": 25.0, "0:1": 25.0}


def test_time_before_a_robots_first_target_has_no_state():
    # r1 has no known start circuit and first visits low at t=20: [0,20) undefined.
    # Then 1:1 until 100. Defined time = 80 s, all in 1:1.
    log = make_log([(0, None, 0, 0.0, np.nan), (1, None, -1, 0.0, np.nan)], [(20.0, 1, 1)])
    st = metrics.state_time(log)
    assert st.attrs["undefined_s"] == pytest.approx(20.0)
    assert shares(st)["1:1"] == 100.0


def test_distribution_and_summary_over_trials():
    # trial 0: 1:1 50 %, 0:2 30 %, 2:0 20 %; trial 1: everyone stays -> 1:1 100 %.
    t1 = make_log([(0, None, 0, 0.0, np.nan), (1, None, 1, 0.0, np.nan)], [])
    d = metrics.state_time_distribution([two_robot_log(), t1])
    assert list(d.columns) == ["trial", "state", "time_s", "share_pct"]
    wide = d.pivot(index="trial", columns="state", values="share_pct")
    assert wide.loc[1].to_dict() == {"0:2": 0.0, "1:1": 100.0, "2:0": 0.0}
    s = metrics.summarize_state_time(d).set_index("state")
    # 1:1: mean (50 + 100) / 2 = 75, s.d. = |100 - 50| / sqrt(2) = 35.355
    assert s.loc["1:1", "mean"] == pytest.approx(75.0)
    assert s.loc["1:1", "sd"] == pytest.approx(50 / math.sqrt(2))
    assert metrics.modal_state(s.reset_index()) == "1:1"


def test_performance_in_window_and_bins():
    # deliveries: high at 10 s and 1900 s, low at 3700 s, high at 7100 s; trial 2 h.
    log = make_log([(0, None, 0, 0.0, np.nan)], [],
                   [(0, 0, 0.0, 10.0), (0, 0, 1800.0, 1900.0), (0, 1, 3600.0, 3700.0),
                    (0, 0, 7000.0, 7100.0)], duration_s=7200.0)
    p = metrics.performance([log], start_h=0.5, end_h=2.0)
    # window [1800, 7200): 2200 + 2000 + 2200 = 6400 over 1.5 h = 4266.67 per hour
    assert p["value_per_hour"].iloc[0] == pytest.approx(6400 / 1.5)
    assert p["deliveries"].iloc[0] == 3
    b = metrics.performance_over_time([log], bin_h=1.0)
    # hour 0: 2200 + 2200 = 4400; hour 1: 2000 + 2200 = 4200
    assert b["value_per_hour"].tolist() == [4400.0, 4200.0]
    b = metrics.performance_over_time([log], bin_h=0.75, offset_h=10.0)
    # bins [0, .75), [.75, 1.5), [1.5, 2): 4400/.75, 2000/.75, 2200/.5; shifted by 10 h
    assert b["value_per_hour"].tolist() == pytest.approx([4400 / 0.75, 2000 / 0.75, 2200 / 0.5])
    assert b["bin_start_h"].tolist() == pytest.approx([10.0, 10.75, 11.5])


def three_robots_traversing() -> TrialLog:
    # r0, r1 dedicated to high (circuit 0), r2 switches from low to high at t=0.
    # r0: traversals [0,40], [40,80]; r1: [0,60]; r2: high traversal [0,50] starting
    # at the low sink, so at t=0 it counts as low.
    visits = [(0.0, 0, 0), (0.0, 1, 0), (0.0, 2, 1), (40.0, 0, 0), (50.0, 2, 0),
              (60.0, 1, 0), (80.0, 0, 0)]
    trav = [(0, 0, 0.0, 40.0), (0, 0, 40.0, 80.0), (1, 0, 0.0, 60.0), (2, 0, 0.0, 50.0)]
    return make_log([(0, None, 0, 0.0, np.nan), (1, None, 0, 0.0, np.nan),
                     (2, None, 1, 0.0, np.nan)], visits, trav)


def test_traversal_counts_robots_on_the_circuit_at_start():
    t = metrics.traversal_table([three_robots_traversing()]).sort_values(["robot", "start_s"])
    # at t=0: high has r0, r1 (2 robots); r2 is on low but joins high -> 3 for it,
    # r0 and r1 see 2 (r2 still counts on low). At t=40 (r0's second): r0, r1 on high
    # and r2 still on low until 50 -> 2.
    assert t["n_on_circuit"].tolist() == [2, 2, 2, 3]


def test_measured_traversal_times_and_frequencies():
    log = three_robots_traversing()
    tt = metrics.measured_traversal_times([log])
    # n = 2: traversals 40, 40, 60 -> mean 46.667; n = 3: 50
    assert tt[0, 2] == pytest.approx(140 / 3)
    assert tt[0, 3] == pytest.approx(50.0)
    assert np.isnan(tt[0, 1]) and np.isnan(tt[1]).all()
    c = metrics.measured_completion_frequencies([log])
    # c = 3600 n / t: 3600 * 2 / 46.667 = 154.29; 3600 * 3 / 50 = 216
    assert c[0, 2] == pytest.approx(7200 / (140 / 3))
    assert c[0, 3] == pytest.approx(216.0)
    assert c[0, 0] == 0.0


def test_completion_frequency_time_method_by_hand():
    # One robot alone on high delivering at 25, 75, ..., 975 s: 20 completions in the
    # window [0, 1000) s with n = 1 -> 20 / (1000/3600) = 72 per hour. (A delivery at
    # exactly the window's end would belong to the next window: windows are [a, b).)
    trav = [(0, 0, max(0.0, 50.0 * i - 25.0), 50.0 * i + 25.0) for i in range(20)]
    visits = [(50.0 * i + 25.0, 0, 0) for i in range(20)]
    log = make_log([(0, None, 0, 0.0, np.nan)], visits, trav, duration_s=1000.0)
    c = metrics.measured_completion_frequencies([log], method="time")
    assert c[0, 1] == pytest.approx(72.0)
    assert np.isnan(c[1, 1])  # never observed: low had nobody on it for any time


def test_measured_frequencies_match_mva_for_dedicated_exponential_robots():
    """Independent oracle: exact MVA of the same closed network (exponential times)."""
    from tavc_sched.simulation.backends import get_backend
    from tavc_sched.simulation.scenario import Scenario
    from tavc_sched.simulation.theory.queueing_model import completion_frequencies

    sc = Scenario.from_mapping({
        "scenario": {"hours": 10.0},
        "circuits": two_circuits(),
        "robots": [{"name": f"r{i}", "speed": 0.25, "start": "high" if i < 3 else "low"}
                   for i in range(6)],
        "learner": {"kind": "fixed", "counts": {"high": 3, "low": 3}},
        "queueing": {"distribution": "exponential",
                     "service": {"high": {"source": 8.0, "sink": 8.0},
                                 "low": {"source": 8.0, "sink": 8.0}}},
    })
    logs = get_backend("queueing").run_seeds(sc, [11, 12, 13, 14, 15, 16])
    per_trial = np.array([metrics.measured_completion_frequencies([lg], start_h=0.5)[:, 3]
                          for lg in logs])
    mva = completion_frequencies(sc, 3)[:, 3]
    mean = per_trial.mean(axis=0)
    se = per_trial.std(axis=0, ddof=1) / math.sqrt(len(logs))
    # 99.9 % two-sided t interval with 5 df: the measured mean must cover MVA's value.
    half = sps.t.ppf(0.9995, len(logs) - 1) * se
    assert np.all(np.abs(mean - mva) <= half), (mean, mva, half)


def test_eq9_identity_exact_with_constant_times_and_jensen_gap_otherwise():
    # Constant 50 s traversals of high for 100 s: throughput 4400/100 = 44 per s;
    # sum of average rewards = share 1.0 * 2200/50 = 44.
    log = make_log([(0, None, 0, 0.0, np.nan)], [], [(0, 0, 0.0, 50.0), (0, 0, 50.0, 100.0)])
    row = metrics.eq9_check([log]).iloc[0]
    assert row["throughput"] == pytest.approx(44.0)
    assert row["ratio"] == pytest.approx(1.0)
    # 50 s and 100 s over a 150 s window: throughput 4400/150 = 29.333; mean reward
    # (44 + 22) / 2 = 33 with share 1 -> ratio 33 / 29.333 = 1.125 (Jensen).
    log = make_log([(0, None, 0, 0.0, np.nan)], [], [(0, 0, 0.0, 50.0), (0, 0, 50.0, 150.0)],
                   duration_s=150.0)
    row = metrics.eq9_check([log]).iloc[0]
    assert row["throughput"] == pytest.approx(4400 / 150)
    assert row["ratio"] == pytest.approx(1.125)


def test_q_tables_final_and_summary():
    q = [(0.0, 0, 0, 0, 0.1), (0.0, 0, 0, 1, 0.0), (9.0, 0, 0, 0, 0.5), (9.0, 0, 0, 1, 0.2),
         (9.0, 1, 0, 0, 0.1), (9.0, 1, 0, 1, 0.3)]
    log = make_log([(0, "fast", 0, 0.0, np.nan), (1, "slow", 1, 0.0, np.nan)], [], q=q)
    final = metrics.final_q_tables([log])
    assert final.set_index(["robot", "action"])["q"].to_dict() == {
        (0, 0): 0.5, (0, 1): 0.2, (1, 0): 0.1, (1, 1): 0.3}
    s = metrics.q_summary([log]).set_index(["group", "action"])["q_mean"]
    # high = circuit 0: fast 0.5 - 0.2 = 0.3; slow 0.1 - 0.3 = -0.2
    assert s[("fast", "high-minus-rest")] == pytest.approx(0.3)
    assert s[("slow", "high-minus-rest")] == pytest.approx(-0.2)


def test_delivery_log_is_ordered_with_hours():
    log = make_log([(0, None, 0, 0.0, np.nan)], [], [(0, 0, 3600.0, 7200.0), (0, 1, 0.0, 1800.0)])
    d = metrics.delivery_log([log])
    assert d["time_h"].tolist() == [0.5, 2.0]


def test_binomial_baselines():
    # Table 1 row T (6 robots): C(6, h) / 64 in percent
    assert metrics.binomial_baseline(6).round(1).tolist() == [1.6, 9.4, 23.4, 31.2, 23.4, 9.4, 1.6]
    # Table 2 row C (5 robots): 1/32, 5/32, 10/32 ... = 3.125, 15.625, 31.25
    assert metrics.binomial_baseline(5).tolist() == pytest.approx(
        [3.125, 15.625, 31.25, 31.25, 15.625, 3.125])
    three = metrics.binomial_baseline(3, n_circuits=3)
    # 3 robots on 3 circuits: "1:1:1" has 3! = 6 of 27 outcomes; "3:0:0" 1 of 27
    assert three["1:1:1"] == pytest.approx(600 / 27)
    assert three["3:0:0"] == pytest.approx(100 / 27)
    assert three.sum() == pytest.approx(100.0)
    g = metrics.group_binomial_baseline([3, 3])
    # Eq. 13: C(3,f) C(3,s) / 64; 1:2 = 3 * 3 / 64 = 14.0625, 3:3 = 1/64
    assert len(g) == 16 and g["1:2"] == pytest.approx(900 / 64) and g["3:3"] == pytest.approx(100 / 64)
    assert g.sum() == pytest.approx(100.0)


def test_bad_window_is_a_model_error():
    from tavc_sched._errors import ModelError

    with pytest.raises(ModelError):
        metrics.state_time(two_robot_log(), start_h=2.0, end_h=1.0)

"""Summaries: t intervals against scipy's, per-point tables, the results command."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from tavc_sched.cli import main
from tavc_sched.sweeps.store import ResultStore
from tavc_sched.sweeps.summary import (
    point_table,
    random_share,
    state_table,
    t_interval,
    write_summary,
)


@pytest.mark.parametrize("level", [0.8, 0.9, 0.95])
def test_t_interval_matches_scipy(level):
    x = np.random.default_rng(2).normal(3.0, 2.0, size=7)
    mean, lo, hi, n = t_interval(list(x) + [float("nan")], level)
    want = stats.t.interval(level, len(x) - 1, loc=x.mean(), scale=stats.sem(x))
    assert n == 7 and mean == pytest.approx(x.mean())
    assert (lo, hi) == pytest.approx(want)


def test_t_interval_of_one_value_has_no_bounds():
    mean, lo, hi, n = t_interval([4.0])
    assert (mean, n) == (4.0, 1) and np.isnan(lo) and np.isnan(hi)


def _results():
    # Two points, three trials each; point "b" robots sit mostly in 2:0.
    rows = []
    shares = {"a": [(60, 30, 10), (50, 40, 10), (70, 20, 10)],
              "b": [(10, 30, 60), (0, 20, 80), (20, 10, 70)]}
    for point, trials in shares.items():
        for i, (s0, s1, s2) in enumerate(trials):
            dist = {"0:2": float(s0), "1:1": float(s1), "2:0": float(s2)}
            rows.append({"point": point, "trial": i, "learner.epsilon": 0.1,
                         "circuits.high.value": 2000.0 if point == "a" else 3000.0,
                         "modal_state": max(dist, key=dist.get), "optimal_state": "1:1",
                         "equilibrium_states": "2:0", "optimal_share_pct": float(s1),
                         "equilibrium_share_pct": float(s2), "state_time_json": json.dumps(dist),
                         "value_per_hour": 100.0 + i, "deliveries": 10 + i,
                         "convergence_h": [1.0, float("nan"), 2.0][i],
                         "converged": i != 1})
    manifest = {"parameters": ["circuits.high.value", "learner.epsilon"],
                "points": {"a": {"values": {"high": 2000.0, "low": 2000.0}},
                           "b": {"values": {"high": 3000.0, "low": 2000.0}}}}
    return pd.DataFrame(rows), manifest


def test_point_table_by_hand():
    df, manifest = _results()
    t = point_table(df, manifest, level=0.9).set_index("point")
    assert t.loc["a", "modal_state"] == "0:2" and t.loc["b", "modal_state"] == "2:0"
    assert t.loc["b", "w1/w2"] == pytest.approx(1.5) and t.loc["a", "w1/w2"] == 1.0
    assert t.loc["a", "optimal_share_pct_mean"] == pytest.approx(30.0)
    half = stats.t.ppf(0.95, 2) * 10.0 / np.sqrt(3)          # s.d. of (30, 40, 20) = 10
    assert t.loc["a", "optimal_share_pct_ci_high"] == pytest.approx(30.0 + half)
    assert t.loc["a", "converged_pct"] == pytest.approx(200 / 3)
    assert t.loc["a", "convergence_h_mean"] == pytest.approx(1.5)   # over converged trials
    assert t.loc["a", "modal_is_optimal_pct"] == 0.0
    assert list(t["n_trials"]) == [3, 3]
    # Robots on the first circuit: trial means 0.5, 0.6, 0.4 for "a" (e.g. 30 % x 1 + 10 % x 2).
    assert t.loc["a", "robots_first_mean"] == pytest.approx(0.5)
    # Random choice puts 2 robots on 1:1 half the time: "a" (30 +- 16.9) is below 50.
    assert t.loc["a", "optimal_random_pct"] == pytest.approx(50.0)
    assert t.loc["a", "optimal_vs_random"] == -1
    # "b" spends 70 % in 2:0 (random: 25 %), s.d. 10: above.
    assert t.loc["b", "equilibrium_random_pct"] == pytest.approx(25.0)
    assert t.loc["b", "equilibrium_vs_random"] == 1


def test_random_share_is_the_multinomial_of_uniform_choices():
    from math import comb

    assert random_share("3:3") == pytest.approx(100 * comb(6, 3) / 64)
    assert random_share("1:0:1") == pytest.approx(100 * 2 / 9)
    assert random_share("0:4|4:0") == pytest.approx(100 * 2 / 16)
    assert np.isnan(random_share(""))


def test_state_table_orders_states_and_averages_shares():
    df, _ = _results()
    st = state_table(df)
    b = st[st["point"] == "b"]
    assert b["state"].tolist() == ["0:2", "1:1", "2:0"]
    assert b["mean"].tolist() == pytest.approx([10.0, 20.0, 70.0])


def test_summary_writes_tables_and_heatmaps(tmp_path, capsys):
    df, manifest = _results()
    store = ResultStore(tmp_path / "store")
    # A 2 x 2 grid: copy the two points to a second epsilon.
    df2 = df.assign(point=df["point"] + "2", **{"learner.epsilon": 0.3})
    for row in pd.concat([df, df2]).to_dict("records"):
        store.write_trial(row["point"], row["trial"], row)
    manifest["points"].update({k + "2": v for k, v in manifest["points"].items()})
    manifest.update(kind="tavc-sweep", format=1, name="toy")
    store.manifest_path.write_text(json.dumps(manifest))
    written = write_summary(tmp_path / "store", tmp_path / "sum", x="learner.epsilon",
                            y="circuits.high.value")
    assert set(written) == {"points", "states", "heatmaps"}
    table = pd.read_csv(tmp_path / "sum" / "points.csv")
    assert len(table) == 4 and set(table["learner.epsilon"]) == {0.1, 0.3}
    png = (tmp_path / "sum" / "heatmaps.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    # The command prints the table; an unknown axis is refused before any plotting.
    assert main(["results", str(tmp_path / "store"), "--out", str(tmp_path / "s1"),
                 "--no-plots"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "w1/w2" in out[0] and "modal_state" in out[0] and len(out) == 5
    assert sorted(p.name for p in (tmp_path / "s1").iterdir()) == ["points.csv", "states.csv"]
    assert main(["results", str(tmp_path / "store"), "--out", str(tmp_path / "s2"),
                 "--x", "learner.tau"]) == 2
    assert "learner.tau" in capsys.readouterr().err
    assert not (tmp_path / "s2" / "heatmaps.png").exists()


def test_random_samples_are_drawn_as_scatter_plots():
    from tavc_sched.sweeps.summary import _scattered, plot_scatter

    rng = np.random.default_rng(0)
    t = pd.DataFrame({"queueing.cv": rng.uniform(0, 1, 14), "learner.epsilon": rng.uniform(0, 1, 14),
                      "modal_state": ["3:3", "4:2"] * 7, "optimal_state": "3:3",
                      "optimal_share_pct_mean": rng.uniform(20, 40, 14),
                      "optimal_random_pct": 31.25})
    grid = pd.DataFrame({"a": [1, 1, 2, 2], "b": [1, 2, 1, 2]})
    assert _scattered(t, "queueing.cv", "learner.epsilon") and not _scattered(grid, "a", "b")
    fig = plot_scatter(t, "queueing.cv", "learner.epsilon")
    left = fig.axes[0]
    labels = [a.get_text() for a in left.texts]
    assert labels == t["modal_state"].tolist()
    bold = [a.get_text() for a in left.texts if a.get_fontweight() == "bold"]
    assert set(bold) == {"3:3"} and len(fig.axes) == 4      # two panels and their colour bars


def test_a_heatmap_axis_with_one_value_is_refused(tmp_path, capsys):
    # _results(): learner.epsilon is 0.1 at both points, circuits.high.value varies.
    df, manifest = _results()
    store = ResultStore(tmp_path / "store")
    for row in df.to_dict("records"):
        store.write_trial(row["point"], row["trial"], row)
    manifest.update(kind="tavc-sweep", format=1, name="toy")
    store.manifest_path.write_text(json.dumps(manifest))
    assert main(["results", str(tmp_path / "store"), "--out", str(tmp_path / "s"),
                 "--x", "learner.epsilon", "--y", "circuits.high.value"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == ("tavc results: error: --x: 'learner.epsilon' has one value in this store "
                    "(0.1); a heatmap axis must vary: expected one of circuits.high.value, w1/w2")
    assert not (tmp_path / "s" / "heatmaps.png").exists()

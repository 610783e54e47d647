"""Tests of the trial log: schema, Arrow/JSON round trip, earlier Parquet stores, atomic
replacement."""

from __future__ import annotations

import json
import os

import numpy as np
import pandas as pd
import pytest
from layouts import two_circuits

from tavc_sched._errors import ModelError
from tavc_sched.simulation.backends.queueing.engine import simulate
from tavc_sched.simulation.scenario import Scenario
from tavc_sched.simulation.trial.log import COLUMNS, TrialLog, frame

SC = Scenario.from_mapping(
    {
        "scenario": {"snapshot_minutes": 10.0},
        "circuits": two_circuits(),
        "robots": [
            {"name": "f", "speed": 0.3, "group": "fast"},
            {"name": "s", "speed": 0.2, "group": "slow"},
            {"name": "plain", "speed": 0.25},
        ],
        "events": [{"at_hours": 0.2, "kind": "remove_robot", "robot": "s"}],
    }
)


@pytest.fixture(scope="module")
def log():
    return simulate(SC, 3, hours=0.5)


def test_schema(log):
    for name, cols in COLUMNS.items():
        df = getattr(log, name)
        assert list(df.columns) == list(cols)
        assert {c: str(t) for c, t in df.dtypes.items()} == cols
    assert set(log.visits.target) == {"source", "sink"}
    assert log.robots.group.tolist() == ["fast", "slow", None]
    assert np.isnan(log.robots.removed_s.iloc[0]) and log.robots.removed_s.iloc[1] == 720.0
    # q snapshots every 10 min + the end: times 0, 600, 1200, 1800
    assert sorted(log.q_snapshots.time_s.unique()) == [0.0, 600.0, 1200.0, 1800.0]
    # 3 robots (2 after removal) x 3 states x 2 actions
    assert log.q_snapshots.groupby("time_s").size().tolist() == [18, 18, 12, 12]
    json.dumps(log.end_state)  # JSON-able as it is


def test_save_load_round_trip(log, tmp_path):
    d = tmp_path / "t0"
    log.save(d)
    back = TrialLog.load(d)
    for name in COLUMNS:
        pd.testing.assert_frame_equal(getattr(back, name), getattr(log, name))
    assert back.end_state == json.loads(json.dumps(log.end_state))
    assert back.meta == json.loads(json.dumps(log.meta))
    # a trial continued from the loaded end state equals one continued from the original
    a = simulate(SC, 4, hours=0.2, start=log.end_state)
    b = simulate(SC, 4, hours=0.2, start=back.end_state)
    pd.testing.assert_frame_equal(a.traversals, b.traversals)


def test_save_replaces_atomically_and_leaves_no_temporaries(log, tmp_path):
    d = tmp_path / "trial"
    TrialLog.empty(meta={"n": 1}).save(d)
    log.save(d)
    assert TrialLog.load(d).meta == json.loads(json.dumps(log.meta))
    assert os.listdir(tmp_path) == ["trial"]
    assert sorted(os.listdir(d)) == sorted(
        [f"{n}.arrow" for n in COLUMNS] + ["end_state.json", "meta.json"]
    )


def test_a_table_file_is_arrow_that_pandas_reads(log, tmp_path):
    # The stored tables are a standard format: pandas reads them without this toolkit
    # (text comes back dictionary-encoded, as pandas' categorical).
    log.save(tmp_path / "t")
    visits = pd.read_feather(tmp_path / "t" / "visits.arrow")
    assert visits["time_s"].tolist() == log.visits["time_s"].tolist()
    assert visits["target"].astype(str).tolist() == log.visits["target"].tolist()


def test_a_trial_stored_as_parquet_by_an_earlier_version_still_loads(log, tmp_path):
    # Version 0.x stores wrote one Parquet file per table (DataFrame.to_parquet): a rerun
    # of such a store must load its finished trials, not refuse or rerun them.
    d = tmp_path / "old"
    d.mkdir()
    for name in COLUMNS:
        getattr(log, name).to_parquet(d / f"{name}.parquet", index=False)
    for name in ("end_state", "meta"):
        (d / f"{name}.json").write_text(json.dumps(getattr(log, name)), encoding="utf-8")
    back = TrialLog.load(d)
    for name in COLUMNS:
        pd.testing.assert_frame_equal(getattr(back, name), getattr(log, name))


def test_a_damaged_table_file_names_the_file(log, tmp_path):
    log.save(tmp_path / "t")
    (tmp_path / "t" / "traversals.arrow").write_bytes(b"ARROW1 not really")
    with pytest.raises(ModelError, match="traversals.arrow.*damaged|damaged.*traversals"):
        TrialLog.load(tmp_path / "t")


def test_failed_save_keeps_the_old_log(tmp_path):
    d = tmp_path / "trial"
    TrialLog.empty(meta={"n": 1}).save(d)
    bad = TrialLog.empty(meta={"n": object()})  # not JSON-able: fails mid-save
    with pytest.raises(TypeError):
        bad.save(d)
    assert TrialLog.load(d).meta == {"n": 1}
    assert os.listdir(tmp_path) == ["trial"]


def test_load_errors_and_validation(tmp_path):
    with pytest.raises(ModelError):
        TrialLog.load(tmp_path / "nothing")
    (tmp_path / "half").mkdir()
    with pytest.raises(ModelError, match="missing table"):
        TrialLog.load(tmp_path / "half")
    with pytest.raises(ModelError, match="visits"):
        TrialLog(
            robots=frame("robots", []), visits=pd.DataFrame({"x": [1]}),
            traversals=frame("traversals", []), q_snapshots=frame("q_snapshots", []),
            events=frame("events", []),
        )


def test_a_trial_saved_by_two_processes_at_once_keeps_one_whole_copy(log, tmp_path):
    # Two runs sharing a store (tavc reproduce's checks in two processes) may finish the
    # same trial together: the second rename finds the first's trial in place.
    from tavc_sched.simulation.trial.log import _move_in

    target = tmp_path / "trial_0000"
    log.save(target)
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    late = tmp_path / f".trial_0000.{os.getpid()}.late"
    log.save(late)
    _move_in(late, target)
    assert {p.name: p.read_bytes() for p in target.iterdir()} == before
    assert sorted(os.listdir(tmp_path)) == ["trial_0000"]


def test_a_loaded_log_is_the_caller_s_to_edit_and_keeps_added_columns(log, tmp_path):
    # Arrow's buffers are read-only; a loaded log must not be. A column a caller added
    # is kept, as the Parquet format kept it.
    visits = log.visits.assign(extra=np.arange(len(log.visits), dtype=float))
    TrialLog(log.robots, visits, log.traversals, log.q_snapshots, log.events,
             end_state=log.end_state, meta=log.meta).save(tmp_path / "t")
    back = TrialLog.load(tmp_path / "t")
    back.traversals.loc[0, "reward"] = 0.0
    back.visits.iloc[0, 0] = -1.0
    assert back.traversals.loc[0, "reward"] == 0.0
    assert back.visits["extra"].tolist() == list(range(len(log.visits)))


def test_save_without_replace_keeps_the_log_in_place(log, tmp_path):
    TrialLog.empty(meta={"n": 1}).save(tmp_path / "t")
    log.save(tmp_path / "t", replace=False)
    assert TrialLog.load(tmp_path / "t").meta == {"n": 1}
    assert os.listdir(tmp_path) == ["t"]

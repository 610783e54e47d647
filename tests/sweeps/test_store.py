"""The results store: one atomic file per trial, never rewritten; manifest checks."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest
from subprocesses import checkout_env

from tavc_sched._errors import ModelError
from tavc_sched.sweeps.run import predictions
from tavc_sched.sweeps.spec import load_sweep
from tavc_sched.sweeps.store import ResultStore, load_manifest


def test_each_trial_is_one_file_written_once(tmp_path):
    store = ResultStore(tmp_path)
    assert store.write_trial("aa", 2, {"x": 1.0, "s": "3:3"})
    assert not store.write_trial("aa", 2, {"x": 2.0, "s": "0:6"})
    assert store.write_trial("aa", 0, {"x": 3.0, "s": "2:4"})
    assert store.write_trial("bb", 0, {"x": 4, "s": "1:5"})     # an int where others are floats
    files = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file())
    assert files == ["points/point=aa/trial-000000.parquet", "points/point=aa/trial-000002.parquet",
                     "points/point=bb/trial-000000.parquet"]
    assert pq.read_table(tmp_path / files[1]).to_pylist() == [
        {"point": "aa", "trial": 2, "x": 1.0, "s": "3:3"}]
    df = store.read()
    assert df[["point", "trial", "x"]].values.tolist() == [["aa", 0, 3.0], ["aa", 2, 1.0],
                                                           ["bb", 0, 4.0]]
    assert store.finished("aa") == {0, 2} and store.finished("cc") == set()


def test_a_failed_write_leaves_no_file(tmp_path, monkeypatch):
    store = ResultStore(tmp_path)

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("tavc_sched.sweeps.store.os.replace", boom)
    with pytest.raises(OSError):
        store.write_trial("aa", 0, {"x": 1.0})
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []


def test_temporaries_are_cleaned_and_never_read(tmp_path):
    store = ResultStore(tmp_path)
    store.write_trial("aa", 0, {"x": 1.0})
    stale = store.point_dir("aa") / ".trial-000001.parquet.123.abc.tmp"
    stale.write_bytes(b"half a file")
    assert store.finished("aa") == {0} and len(store.read()) == 1
    assert store.clean_temporaries() == 1 and not stale.exists()


def test_manifest_records_points_seeds_and_refuses_another_sweep(sweep_dir, write, tmp_path):
    spec = load_sweep(sweep_dir / "sweep.toml")
    store = ResultStore(tmp_path / "out")
    preds = {k: v.to_mapping() for k, v in predictions(spec).items()}
    manifest = store.open_for(spec, preds)
    on_disk = load_manifest(tmp_path / "out")
    assert on_disk == json.loads(json.dumps(manifest))
    assert set(on_disk["points"]) == {p.id for p in spec.points}
    first = spec.points[0]
    entry = on_disk["points"][first.id]
    assert entry["params"] == dict(first.params)
    assert entry["seed"]["entropy"] == [11, int(first.id, 16)]
    assert entry["values"] == {"high": 2000.0, "low": 2000.0}
    assert entry["prediction"]["n_robots"] == 4

    # More points (a grown grid) extend the store; another trial length is refused.
    grown = (sweep_dir / "sweep.toml").read_text().replace("[2000.0, 2600.0]",
                                                           "[2000.0, 2600.0, 3000.0]")
    spec2 = load_sweep(write(sweep_dir / "grown.toml", grown))
    assert len(store.open_for(spec2, {})["points"]) == 6
    other = (sweep_dir / "sweep.toml").read_text().replace("hours = 0.5", "hours = 0.6")
    with pytest.raises(ModelError) as info:
        store.open_for(load_sweep(write(sweep_dir / "other.toml", other)), {})
    assert "hours" in str(info.value) and info.value.key == "fingerprint"


def test_a_directory_without_manifest_is_not_a_store(tmp_path):
    with pytest.raises(ModelError, match="not a sweep store"):
        load_manifest(tmp_path)


def test_read_unifies_columns_and_falls_back_for_clashing_types(tmp_path):
    store = ResultStore(tmp_path / "a")
    store.write_trial("aa", 0, {"x": 1.5})
    store.write_trial("bb", 0, {"x": 4, "y": "3:3"})            # int x, and a new column
    df = store.read()
    assert df["x"].tolist() == [1.5, 4.0] and df["y"].isna().tolist() == [True, False]
    clash = ResultStore(tmp_path / "b")
    clash.write_trial("aa", 0, {"x": 1.5})
    clash.write_trial("bb", 0, {"x": "softmax"})                # no common Arrow type
    assert clash.read()["x"].tolist() == [1.5, "softmax"]


def test_a_second_sweep_of_another_name_or_grid_is_not_mixed_into_a_store(sweep_dir, write,
                                                                         tmp_path):
    store = ResultStore(tmp_path / "out")
    store.open_for(load_sweep(sweep_dir / "sweep.toml"), {})
    text = (sweep_dir / "sweep.toml").read_text()
    renamed = write(sweep_dir / "renamed.toml", text.replace('"tiny-sweep"', '"other"'))
    with pytest.raises(ModelError) as info:
        store.open_for(load_sweep(renamed), {})
    assert info.value.key == "fingerprint"
    assert info.value.file == str(tmp_path / "out" / "manifest.json")
    assert 'differs in name; name: "tiny-sweep" here, "other" requested' in str(info.value)
    assert f"delete {tmp_path / 'out'}" in str(info.value)
    # another varied key (the same name): its points' rows would mix with these
    regrid = write(sweep_dir / "regrid.toml", text.replace('"circuits.high.value"',
                                                           '"learner.alpha"').replace(
        "[2000.0, 2600.0]", "[0.1, 0.2]"))
    with pytest.raises(ModelError, match=r"differs in axes; axes: "
                                         r'\["circuits.high.value","learner.epsilon"\] here'):
        store.open_for(load_sweep(regrid), {})
    assert load_manifest(tmp_path / "out")["name"] == "tiny-sweep"  # nothing was changed


def test_a_damaged_trial_file_is_an_input_error_naming_it(tmp_path):
    import subprocess
    import sys

    store = ResultStore(tmp_path)
    store.write_trial("aa", 0, {"x": 1.0})
    store.write_trial("aa", 1, {"x": 2.0})
    bad = store.trial_path("aa", 1)
    bad.write_bytes(b"PAR1 not really parquet")
    with pytest.raises(ModelError) as info:
        store.read()
    assert info.value.file == str(bad) and "damaged trial file" in str(info.value)
    # tavc results: exit 2 and one line naming the file (it was exit 3, an internal error)
    (tmp_path / "manifest.json").write_text(json.dumps({"kind": "tavc-sweep", "format": 1}))
    proc = subprocess.run([sys.executable, "-m", "tavc_sched", "results", str(tmp_path),
                           "--no-plots"], capture_output=True, text=True, timeout=120,
                          env=checkout_env())
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"tavc results: error: {bad}: damaged trial file (")

"""Running sweeps on Dask: placement-independent rows, resuming, a killed worker."""

from __future__ import annotations

import os
import signal
import time

import pandas as pd
import pytest

from tavc_sched.cli import main
from tavc_sched.sweeps.run import local_client, predictions, run_sweep, run_trial, trial_tasks
from tavc_sched.sweeps.spec import load_sweep
from tavc_sched.sweeps.store import TIMING_COLUMNS, ResultStore

pytest.importorskip("distributed")


def _rows(df: pd.DataFrame) -> pd.DataFrame:
    return (df.drop(columns=[c for c in TIMING_COLUMNS if c in df.columns])
              .sort_values(["point", "trial"]).reset_index(drop=True))


def _reference(spec) -> pd.DataFrame:
    """Every trial run in this process, one after the other: no Dask at all."""
    preds = predictions(spec)
    rows = [{"point": t.point, "trial": t.index, **run_trial(t)} for t in trial_tasks(spec, preds)]
    return _rows(pd.DataFrame(rows))


@pytest.fixture(scope="module")
def client2():
    client = local_client(2)
    yield client
    cluster = client.cluster
    client.close()
    cluster.close()


def test_one_and_two_workers_give_the_rows_of_a_plain_loop(sweep_dir, client2, tmp_path, capsys):
    spec = load_sweep(sweep_dir / "sweep.toml")
    want = _reference(spec)
    one, two = tmp_path / "one", tmp_path / "two"
    assert main(["sweep", str(sweep_dir / "sweep.toml"), "--local", "1", "--out", str(one)]) == 0
    err = capsys.readouterr().err
    assert "12/12" in err and "trials/s" in err and "ETA" in err
    # The same sweep on an existing cluster, by its scheduler's address.
    address = client2.scheduler.address
    assert main(["sweep", str(sweep_dir / "sweep.toml"), "--scheduler", address,
                 "--out", str(two), "--quiet"]) == 0
    assert "12 trials run" in capsys.readouterr().err
    run = ResultStore(two).manifest()["runs"][-1]
    assert (run["trials_run"], run["workers"], run["scheduler"]) == (12, 2, address)
    assert len(client2.scheduler_info()["workers"]) == 2       # the cluster was left running
    got_one, got_two = ResultStore(one).read(), ResultStore(two).read()
    # The two workers really shared the work, and the single worker did it all.
    assert got_two["worker"].nunique() == 2 and got_one["worker"].nunique() == 1
    pd.testing.assert_frame_equal(_rows(got_one), want, check_dtype=False)
    pd.testing.assert_frame_equal(_rows(got_two), want, check_dtype=False)
    # The points differ from one another (the check above is not comparing constants).
    assert want["value_per_hour"].nunique() > 6


def test_a_resumed_sweep_runs_only_missing_trials(sweep_dir, client2, tmp_path):
    spec = load_sweep(sweep_dir / "sweep.toml")
    out = tmp_path / "store"
    first = run_sweep(spec.with_trials(2), out, client=client2, progress=False)
    assert (first.ran, first.skipped) == (8, 0)
    store = ResultStore(out)
    stamps = {p: p.stat().st_mtime_ns for p in store.trial_files()}
    again = run_sweep(spec, out, client=client2, progress=False)
    assert (again.ran, again.skipped, again.total) == (4, 8, 12)
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps      # old trials untouched
    df = store.read()
    assert len(df) == 12 and not df.duplicated(["point", "trial"]).any()
    assert run_sweep(spec, out, client=client2, progress=False).ran == 0
    runs = store.manifest()["runs"]
    assert [r["trials_run"] for r in runs] == [8, 4, 0] and runs[1]["complete"]


def test_an_interrupted_sweep_keeps_its_trials_and_resumes(sweep_dir, client2, tmp_path):
    spec = load_sweep(sweep_dir / "sweep.toml")
    out = tmp_path / "store"

    def interrupt(point, index, row):
        if len(ResultStore(out).trial_files()) == 5:
            raise KeyboardInterrupt          # what Ctrl-C in the driving process raises

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, client=client2, progress=False, on_trial=interrupt)
    store = ResultStore(out)
    assert len(store.trial_files()) == 5
    first = store.manifest()["runs"][0]
    assert (first["trials_run"], first["complete"]) == (5, False)
    # Nothing of the interrupted sweep is left on the cluster (cancelling takes a moment).
    deadline = time.monotonic() + 10
    while any(client2.processing().values()) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(client2.processing().values())
    again = run_sweep(spec, out, client=client2, progress=False)
    assert (again.ran, again.skipped) == (7, 5)
    df = store.read()
    assert len(df) == 12 and not df.duplicated(["point", "trial"]).any()


def test_a_worker_killed_mid_sweep_loses_nothing(sweep_dir, write, client2, tmp_path):
    # Uses the shared cluster last: its nanny restarts the killed worker afterwards.
    text = (sweep_dir / "sweep.toml").read_text().replace("trials = 3", "trials = 6")
    text = text.replace("hours = 0.5", "hours = 0.25")
    spec = load_sweep(write(sweep_dir / "long.toml", text))
    killed: list[int] = []

    def kill_one(point, index, row):
        if not killed:
            # Both workers hold queued trials (8 per worker are in flight) when one dies.
            victim = sorted(client2.run(os.getpid).values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    run = run_sweep(spec, tmp_path / "store", client=client2, progress=False, on_trial=kill_one)
    alive = set(client2.run(os.getpid).values())
    assert killed and killed[0] not in alive
    df = ResultStore(tmp_path / "store").read()
    assert run.ran == 24 and len(df) == 24 and not df.duplicated(["point", "trial"]).any()
    pd.testing.assert_frame_equal(_rows(df), _reference(spec), check_dtype=False)


def test_cli_reports_a_bad_sweep_file_in_one_line(sweep_dir, write, capsys):
    bad = write(sweep_dir / "bad.toml", '[sweep]\nbase = "base.toml"\n[grid]\n'
                                        '"learner.epsilon" = [0.1, 1.5]\n')
    assert main(["sweep", str(bad), "--out", str(sweep_dir / "never")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'grid."learner.epsilon"' in err[0] and str(bad) in err[0]
    assert not (sweep_dir / "never").exists()


def test_task_keys_differ_between_sweeps_sharing_points(sweep_dir, write):
    # Dask returns a finished task's result to any later task of the same key.
    spec = load_sweep(sweep_dir / "sweep.toml")
    other = load_sweep(write(sweep_dir / "s2.toml",
                             (sweep_dir / "sweep.toml").read_text().replace("seed = 11", "seed = 12")))
    keys = [t.key for t in trial_tasks(spec, predictions(spec))]
    assert [p.id for p in spec.points] == [p.id for p in other.points]
    assert len(set(keys)) == 12
    assert not set(keys) & {t.key for t in trial_tasks(other, predictions(other))}
    assert keys == [t.key for t in trial_tasks(spec, predictions(spec))]


def test_local_0_names_the_local_option(capsys):
    from tavc_sched.cli import main

    assert main(["sweep", "models/sweeps/three_three_map.toml", "--local", "0"]) == 2
    err = capsys.readouterr().err
    assert ("argument --local: expected a positive integer number of worker processes "
            "(leave --local out for one per core), got '0'") in err
    # --local is the alias of --jobs (the usage line shows --jobs): the error speaks of
    # the option that was typed.
    assert "--jobs" not in err.strip().splitlines()[-1]

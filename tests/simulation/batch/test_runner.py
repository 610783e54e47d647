"""The trial runner: worker-independent results, atomic trial files, resume after a kill."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest
from layouts import two_circuits
from subprocesses import checkout_env, default_sigint

from tavc_sched._errors import ModelError
from tavc_sched.simulation.backends import get_backend
from tavc_sched.simulation.batch import runner
from tavc_sched.simulation.scenario import Scenario

MAPPING = {
    "scenario": {"name": "runner-test", "hours": 1.0, "convergence_hours": 0.25, "seed": 99},
    "circuits": two_circuits(),
    "robots": {"count": 4, "speed": 0.25},
    "learner": {"kind": "q", "epsilon": 0.1},
    "queueing": {"distribution": "lognormal", "cv": 0.3,
                 "service": {"high": {"source": 10.0, "sink": 10.0},
                             "low": {"source": 10.0, "sink": 10.0}}},
}


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return Scenario.from_mapping(MAPPING)


def same_logs(a, b) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for name in ("robots", "visits", "traversals", "q_snapshots", "events"):
            pd.testing.assert_frame_equal(getattr(x, name).reset_index(drop=True),
                                          getattr(y, name).reset_index(drop=True))
        assert x.end_state == y.end_state


def test_trial_seeds_are_prefix_stable_and_distinct():
    a, b = runner.trial_seeds(5, 3), runner.trial_seeds(5, 5)
    assert [s.spawn_key for s in a] == [s.spawn_key for s in b[:3]]
    draws = [np.random.default_rng(s).integers(1 << 62) for s in b]
    assert len(set(draws)) == 5
    # the same as SeedSequence(5).spawn(5), the documented streams
    spawned = np.random.SeedSequence(5).spawn(5)
    assert [np.random.default_rng(s).integers(1 << 62) for s in spawned] == draws


def test_results_do_not_depend_on_the_number_of_workers(scenario):
    one = runner.run_trials(scenario, trials=4, jobs=1, progress=False)
    two = runner.run_trials(scenario, trials=4, jobs=2, progress=False)
    same_logs(one, two)
    # and trial i is the backend's trial with stream i, run on its own
    direct = get_backend("queueing").run_seeds(scenario, [runner.trial_seeds(99, 4)[2]])
    same_logs([one[2]], direct)


def test_resume_skips_finished_trials_and_extends(tmp_path, scenario):
    out = tmp_path / "run"
    first = runner.run_trials(scenario, trials=2, jobs=1, out=out, progress=False)
    stamp = {p.name: p.stat().st_mtime_ns for p in out.glob("trial_*/*.arrow")}
    manifest = json.loads((out / runner.MANIFEST).read_text())
    assert manifest["scenario_hash"] == runner.scenario_hash(scenario)
    assert set(manifest["trials"]) == {"0", "1"}
    more = runner.run_trials(scenario, trials=3, jobs=1, out=out, progress=False)
    same_logs(first, more[:2])
    after = {p.name: p.stat().st_mtime_ns for p in out.glob("trial_000[01]/*.arrow")}
    assert after == {k: v for k, v in stamp.items()}  # not rewritten
    same_logs(more, runner.run_trials(scenario, trials=3, jobs=1, progress=False))
    same_logs(more, runner.load_run(out))


def test_a_directory_of_another_run_is_refused(tmp_path, scenario):
    out = tmp_path / "run"
    runner.run_trials(scenario, trials=1, jobs=1, out=out, progress=False)
    with pytest.raises(ModelError, match="different run"):
        runner.run_trials(scenario.with_overrides({"learner.epsilon": 0.2}), trials=1, jobs=1,
                          out=out, progress=False)
    with pytest.raises(ModelError, match="different run"):
        runner.run_trials(scenario, trials=1, jobs=1, out=out, progress=False, seed=1)


def test_continuations_record_their_start_states(tmp_path, scenario):
    base = runner.run_trials(scenario, trials=2, jobs=1, progress=False)
    starts = [log.end_state for log in base]
    out = tmp_path / "cont"
    cont = runner.run_trials(scenario, trials=2, jobs=1, starts=starts, out=out, progress=False)
    direct = get_backend("queueing").run_seeds(
        scenario, [runner.trial_seeds(99, 2)[1]], starts=[starts[1]])
    same_logs([cont[1]], direct)
    with pytest.raises(ModelError, match="different start"):
        runner.run_trials(scenario, trials=2, jobs=1, starts=starts[::-1], out=out,
                          progress=False)


def test_progress_line_counts_trials(scenario):
    stream = io.StringIO()
    runner.run_trials(scenario, trials=2, jobs=1, progress=stream)
    text = stream.getvalue()
    assert "0/2" in text and "2/2" in text and "ETA" in text


KILL_SCRIPT = textwrap.dedent("""
    import sys
    from tavc_sched.simulation.batch.runner import run_trials
    from tavc_sched.simulation.scenario import Scenario
    import json
    if __name__ == "__main__":
        sc = Scenario.from_mapping(json.loads(sys.argv[1]))
        run_trials(sc, trials=int(sys.argv[3]), jobs=1, out=sys.argv[2], progress=False)
""")


def test_interrupted_run_resumes_without_losing_finished_trials(tmp_path, scenario):
    # 200-h trials (about 0.1 s each with a warm kernel, 20 times that of the old 10 h,
    # which all finished between two polls in a fresh CI clone), so the kill lands mid-run.
    mapping = json.loads(json.dumps(MAPPING))
    mapping["scenario"]["hours"] = 200.0
    sc = Scenario.from_mapping(mapping)
    out = tmp_path / "killed"
    script = tmp_path / "run.py"
    script.write_text(KILL_SCRIPT)
    trials = 12  # the poll (every 20 ms) sees the 2nd finish long before the 12th
    proc = subprocess.Popen([sys.executable, str(script), json.dumps(mapping), str(out),
                             str(trials)], start_new_session=True, env=checkout_env(),
                            preexec_fn=default_sigint)
    try:
        deadline = time.monotonic() + 60
        while len(list(out.glob("trial_*"))) < 2 and time.monotonic() < deadline:
            if proc.poll() is not None:
                break
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    done = sorted(p.name for p in out.glob("trial_*"))
    assert 2 <= len(done) < trials, done
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("trial_*/traversals.arrow")}
    logs = runner.run_trials(sc, trials=trials, jobs=1, out=out, progress=False)
    assert len(logs) == trials
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps  # finished trials kept
    assert not list(out.glob(".trial_*"))  # no half-written leftovers
    # the resumed run equals an uninterrupted one (first finished and last new trial)
    seeds = runner.trial_seeds(sc.seed, trials)
    fresh = get_backend("queueing").run_seeds(sc, [seeds[0], seeds[-1]])
    same_logs([logs[0], logs[-1]], fresh)


def test_an_interrupted_pool_run_stops_its_workers_within_seconds(scenario):
    # Trials of 3000 h take seconds each. When the first is done, on_trial raises
    # KeyboardInterrupt (as a Ctrl-C there would) while the other worker is mid-trial.
    pool = runner.shared_executor(2)
    seen: dict[str, object] = {}

    def interrupt(index, log):
        seen["workers"] = list(pool._processes.values())
        seen["manager"] = pool._executor_manager_thread
        seen["at"] = time.monotonic()
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        runner.run_trials(scenario, trials=4, hours=3000.0, jobs=2, progress=False,
                          on_trial=interrupt)
    # Stopped at once, not after the trials in flight: no worker runs on for nobody,
    # and the interpreter's exit has no manager thread to wait for.
    assert time.monotonic() - seen["at"] < 5.0
    assert len(seen["workers"]) == 2
    assert all(not w.is_alive() for w in seen["workers"])
    assert not seen["manager"].is_alive()
    assert runner.shared_executor(2) is not pool  # the next run gets a fresh pool


@pytest.mark.parametrize("damaged", ["traversals.arrow", "end_state.json"])
def test_a_damaged_trial_file_is_an_input_error_naming_it(tmp_path, scenario, damaged):
    out = tmp_path / "run"
    runner.run_trials(scenario, trials=2, jobs=1, out=out, progress=False)
    bad = out / "trial_0001" / damaged
    bad.write_bytes(b"\x00 damaged \xff")
    with pytest.raises(ModelError) as info:  # the resumed run loads the stored trials
        runner.run_trials(scenario, trials=2, jobs=1, out=out, progress=False)
    assert info.value.file == str(bad)
    assert "damaged trial file" in str(info.value)
    assert f"delete {out / 'trial_0001'} and rerun" in str(info.value)


def test_cleaning_up_leaves_a_live_process_s_temporary_trial_alone(tmp_path, scenario):
    # A killed run's half-written trial is removed; one a live process is writing (a
    # second run on the same store) is not.
    out = tmp_path / "run"
    out.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    stale = out / f".trial_0000.{int(dead.stdout)}.x"
    live = out / f".trial_0001.{os.getppid()}.x"
    old_style = out / ".trial_0002.x"
    for d in (stale, live, old_style):
        d.mkdir()
    runner.run_trials(scenario, trials=1, jobs=1, out=out, progress=False)
    assert live.is_dir() and not stale.exists() and not old_style.exists()


def test_a_trial_whose_record_a_killed_run_never_wrote_is_recorded_on_resume(tmp_path, scenario):
    # The manifest is written at most every MANIFEST_EVERY_S: a run killed in between
    # leaves finished trials without a record. The resume loads them and records them,
    # so the start-state check covers them from then on.
    out = tmp_path / "run"
    runner.run_trials(scenario, trials=2, jobs=1, out=out, progress=False)
    manifest = json.loads((out / runner.MANIFEST).read_text())
    recorded = dict(manifest["trials"])
    del manifest["trials"]["1"]
    (out / runner.MANIFEST).write_text(json.dumps(manifest))
    runner.run_trials(scenario, trials=2, jobs=1, out=out, progress=False)
    assert json.loads((out / runner.MANIFEST).read_text())["trials"] == recorded

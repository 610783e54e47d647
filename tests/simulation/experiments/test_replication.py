"""The replication probability (``replication.replicate``) and ``tavc experiment --replicate``."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pandas as pd
import pytest
from scipy.stats import binomtest

from tavc_sched.cli import main
from tavc_sched.simulation.experiments import curves
from tavc_sched.simulation.experiments import replication as rep
from tavc_sched.simulation.experiments.replication import (
    binomial_interval,
    replicate,
    replication_seeds,
    summarise,
)

TINY = {"trials": 2, "horizons": (0.3,), "progress": False}


# ----------------------------------------------------------------------- the interval


def test_interval_matches_hand_computed_clopper_pearson():
    # 9 of 10 at 90 %: the upper bound solves P(X <= 9 | p) = 1 - p**10 = 0.05, so
    # p = 0.95 ** (1/10) = 0.994884; the lower solves P(X >= 9 | p) = 0.05, i.e.
    # 10 p^9 (1 - p) + p^10 = 0.05: at p = 0.6058, 10 * 0.01098 * 0.3942 + 0.00665 = 0.0499.
    lo, hi = binomial_interval(9, 10)
    assert hi == pytest.approx(0.95 ** 0.1, abs=1e-9)
    assert lo == pytest.approx(0.6058, abs=1e-4)
    assert 10 * lo**9 * (1 - lo) + lo**10 == pytest.approx(0.05, abs=1e-9)
    # 10 of 10: the lower bound solves p**10 = 0.05, p = 0.741134; the upper is 1.
    assert binomial_interval(10, 10) == pytest.approx((0.05 ** 0.1, 1.0))
    # 0 of 5: the upper bound solves (1 - p)**5 = 0.05, p = 1 - 0.05 ** (1/5) = 0.450720.
    assert binomial_interval(0, 5) == pytest.approx((0.0, 1 - 0.05 ** 0.2))


@pytest.mark.parametrize(("held", "k"), [(0, 1), (3, 7), (6, 6), (17, 20)])
def test_interval_is_scipy_s_exact_interval(held, k):
    ci = binomtest(held, k).proportion_ci(confidence_level=0.90, method="exact")
    assert binomial_interval(held, k) == pytest.approx((ci.low, ci.high))
    wider = binomial_interval(held, k, level=0.99)
    assert wider[0] <= ci.low and wider[1] >= ci.high


def test_interval_refuses_impossible_counts():
    for held, k in ((3, 2), (-1, 4), (0, 0)):
        with pytest.raises(ValueError):
            binomial_interval(held, k)


# ----------------------------------------------------------------------- the seed sets


def test_seed_sets_are_reproducible_and_extend():
    assert replication_seeds(3, root=40) == [40, 41, 42]
    assert replication_seeds(10)[:4] == replication_seeds(4)
    assert replication_seeds(2) == replication_seeds(2)


@pytest.mark.parametrize("k", [0, -2, 2.5, True])
def test_seed_sets_refuse_a_bad_count(k):
    with pytest.raises(Exception, match="seed sets"):
        replication_seeds(k)


# ----------------------------------------------------------------------- the fraction


def _fake_curve(holds_on):
    """A learning_curve stand-in: claim 'a' holds on the sets ``holds_on(seed, h)``,
    claim 'b' always, and 'b' again (a repeated wording)."""
    calls = []

    def fake(spec, *, horizons, seed, **_):
        calls.append(seed)
        rows = [{"horizon_h": h, "claim": c, "holds": ok, "learning_effect": True, "p": 0.01,
                 "effect_p": 0.02}
                for h in horizons
                for c, ok in (("a", holds_on(seed, h)), ("b", True), ("b", False))]
        return SimpleNamespace(experiment=spec.name, claims=pd.DataFrame(rows))

    return fake, calls


def test_fraction_on_a_known_case(monkeypatch):
    # Sets 100..109; 'a' holds on the even ones at 10 h and on all but 107 at 20 h.
    fake, calls = _fake_curve(lambda s, h: s % 2 == 0 if h == 10 else s != 107)
    monkeypatch.setattr(curves, "learning_curve", fake)
    r = replicate("base", seed_sets=10, root=100, horizons=(20, 10), progress=False)
    assert calls == list(range(100, 110)) and r.seed_sets == calls
    s = r.summary.set_index(["claim", "horizon_h"])
    assert s.loc[("a", 10.0), ["k", "held"]].tolist() == [10, 5]
    assert s.loc[("a", 10.0), "probability"] == 0.5
    assert s.loc[("a", 20.0), "probability"] == 0.9
    assert s.loc[("a", 20.0), "ci_low"] == pytest.approx(binomial_interval(9, 10)[0])
    assert s.loc[("b", 20.0), "probability"] == 1.0
    assert s.loc[("b #2", 20.0), "probability"] == 0.0      # the repeat is its own claim
    assert len(r.table) == 10 * 2 * 3
    assert list(r.table.columns) == list(rep.TABLE_COLUMNS)
    onset = r.onsets().set_index("claim")["onset_h"]
    assert onset["a"] == 20.0 and onset["b"] == 10.0 and pd.isna(onset["b #2"])


def test_a_claim_that_always_holds_replicates_on_every_set():
    # The breakdown bookkeeping holds by construction; the real simulator, 3 sets.
    r = replicate("vacancy", seed_sets=3, **TINY)
    removed = r.summary[r.summary["claim"].str.startswith("breakdown removed")]
    assert len(removed) >= 2
    assert (removed["held"] == 3).all() and (removed["probability"] == 1.0).all()
    assert (r.table.groupby("claim").size() == 3).all()
    assert sorted(r.table["seed_set"].unique()) == replication_seeds(3)


def test_one_set_is_what_experiment_seed_runs():
    # A set's verdicts are those of run_experiment(--seed SET --hours H).
    from tavc_sched.simulation.experiments.running import run_experiment

    seed = replication_seeds(1)[0]
    r = replicate("base", seed_sets=1, jobs=1, **TINY)
    direct = run_experiment("base", trials=2, hours=0.3, seed=seed, jobs=1, progress=False)
    assert r.table["holds"].tolist() == direct.checks["holds"].tolist()
    assert r.table["claim"].tolist() == direct.checks["claim"].tolist()


# ----------------------------------------------------------------------- resuming


def _no_trials(monkeypatch):
    from tavc_sched.simulation.batch import runner

    def refuse(task):
        raise AssertionError(f"a resumed replication ran trial {task.index}")

    monkeypatch.setattr(runner, "_run_task", refuse)


def test_rerun_with_the_same_out_runs_no_trial(tmp_path, monkeypatch):
    first = replicate("vacancy", seed_sets=2, out=tmp_path, jobs=1, **TINY)
    assert sorted(p.name for p in (tmp_path / "sets").iterdir()) == [
        f"seed-{s}.json" for s in sorted(first.seed_sets)]
    _no_trials(monkeypatch)
    again = replicate("vacancy", seed_sets=2, out=tmp_path, jobs=1, **TINY)
    assert again.resumed == first.seed_sets
    pd.testing.assert_frame_equal(again.table, first.table)
    # A changed judge (another fingerprint) re-judges the stored trials: still no trial.
    monkeypatch.setattr(rep, "judges_fingerprint", lambda: "changed")
    rejudged = replicate("vacancy", seed_sets=2, out=tmp_path, jobs=1, **TINY)
    assert rejudged.resumed == []
    pd.testing.assert_frame_equal(rejudged.table, first.table)
    # The guard is live: a set never run needs trials, and is refused here.
    with pytest.raises(AssertionError, match="ran trial"):
        replicate("vacancy", seed_sets=3, out=tmp_path, jobs=1, **TINY)


def test_a_set_stored_under_other_settings_is_not_reused(tmp_path):
    replicate("base", seed_sets=1, out=tmp_path, jobs=1, **TINY)
    other = replicate("base", seed_sets=1, out=tmp_path, jobs=1, trials=3,
                      horizons=(0.3,), progress=False)
    assert other.resumed == [] and other.trials == {"base": 3}


def test_same_table_with_one_or_two_processes(tmp_path):
    one = replicate("vacancy", seed_sets=2, jobs=1, **TINY)
    two = replicate("vacancy", seed_sets=2, jobs=2, out=tmp_path, **TINY)
    pd.testing.assert_frame_equal(one.table, two.table)
    pd.testing.assert_frame_equal(one.summary, two.summary)


# ----------------------------------------------------------------------- the result


def test_json_and_save(tmp_path):
    r = replicate("base", seed_sets=2, jobs=1, **TINY)
    data = json.loads(json.dumps(r.to_json()))
    assert {"experiments", "horizons_h", "parameters", "trials", "backend", "k", "seed_root",
            "seed_sets", "level", "ci_method", "summary", "table"} <= set(data)
    assert data["k"] == 2 and data["level"] == 0.9 and data["seed_root"] == rep.REPLICATION_ROOT
    assert set(data["summary"][0]) == set(rep.SUMMARY_COLUMNS)
    written = r.save(tmp_path)
    assert {p.name for p in written} == {"replication_table.csv", "replication_summary.csv",
                                         "replication.json", "replication.png"}
    assert all(p.stat().st_size > 0 for p in written)


def test_summarise_of_an_empty_table():
    assert list(summarise(pd.DataFrame(columns=list(rep.TABLE_COLUMNS))).columns) == list(
        rep.SUMMARY_COLUMNS)


# ----------------------------------------------------------------------- the command


@pytest.mark.parametrize("k", ["0", "-1", "1.5", "two"])
def test_bad_replicate_exits_2(k, capsys):
    assert main(["experiment", "vacancy", "--replicate", k]) == 2
    assert "--replicate" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["--figure", "f.png"],                                   # without --replicate
    ["--scheduler", "tcp://localhost:1"],                    # without --replicate
    ["--replicate", "2", "--hours", "2", "--horizons", "1", "2"],
    ["--replicate", "2", "--curve"],
])
def test_replicate_flags_are_checked(argv, capsys):
    assert main(["experiment", "vacancy", *argv]) == 2
    assert capsys.readouterr().err


def test_command_prints_a_probability_per_claim(tmp_path, capsys):
    figure = tmp_path / "rep.png"
    argv = ["experiment", "vacancy", "--replicate", "2", "--trials", "3", "--hours", "2",
            "--jobs", "1", "--quiet", "--out", str(tmp_path / "out"), "--figure", str(figure)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "replication of vacancy on 2 seed sets" in out and "Clopper-Pearson" in out
    assert all(len(line) <= 100 for line in out.splitlines())
    assert "breakdown removed a robot in every trial of vacancy" in out and "2/2" in out
    assert figure.stat().st_size > 0
    assert (tmp_path / "out" / "vacancy" / "replication" / "replication.json").is_file()
    # --json, resumed from the store: the same numbers.
    assert main([*argv, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["k"] == 2 and data["horizons_h"] == [2.0] and data["trials"] == {"vacancy": 3}
    assert {row["claim"] for row in data["summary"]} >= {"modal state",
                                                          "performance drops after the breakdown"}


def test_without_keep_trials_only_the_verdicts_stay(tmp_path):
    # keep_trials=False: a set's logs go once its verdicts are stored; a rerun loads the
    # verdicts (no trial runs) and gives the same table.
    from tavc_sched.simulation.experiments.replication import replicate

    first = replicate("base", seed_sets=2, horizons=(0.3,), trials=2, jobs=1, progress=False,
                      out=tmp_path, keep_trials=False)
    assert not any((tmp_path / "trials").glob("seed-*/*"))
    assert sorted(p.name for p in (tmp_path / "sets").iterdir()) == [
        f"seed-{s}.json" for s in sorted(first.seed_sets)]
    again = replicate("base", seed_sets=2, horizons=(0.3,), trials=2, jobs=1, progress=False,
                      out=tmp_path, keep_trials=False)
    assert again.resumed == first.seed_sets
    assert again.table.equals(first.table)

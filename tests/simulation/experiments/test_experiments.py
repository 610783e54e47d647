"""The paper's experiments: scenario files, run wiring, result tables, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from cli_helpers import cli_json

from tavc_sched.cli import main
from tavc_sched.simulation.experiments import running as ex
from tavc_sched.simulation.scenario import load_scenario

matplotlib.use("Agg")


def scenario(run: str):
    return load_scenario(ex.SCENARIO_DIR / ex.RUNS[run].scenario)


def test_scenario_files_hold_the_papers_numbers():
    base = scenario("base")
    assert len(base.robots) == 6 and {r.speed for r in base.robots} == {0.25}
    assert (base.hours, base.convergence_hours) == (10.0, 2.5)
    assert (base.learner.kind, base.learner.selection, base.learner.epsilon) == ("q", "epsilon", 0.1)
    assert (base.learner.alpha, base.learner.gamma, base.learner.q_init) == (0.1, 0.95, (-0.1, 0.1))
    assert [c.value for c in base.circuits] == [2200.0, 2000.0]
    assert not base.events
    for run, circuit in (("vacancy", "high"), ("no-vacancy", "low"),
                         ("vacancy-random", "high"), ("no-vacancy-random", "low"),
                         ("hand-coded-breakdown", "high")):
        sc = scenario(run)
        assert [(e.kind, e.at_hours, e.circuit) for e in sc.events] == [
            ("remove_robot", 0.0, circuit)], run
        assert (sc.hours, sc.convergence_hours) == (10.0, 2.5)
    for run in ("base-random", "vacancy-random", "no-vacancy-random", "heterogeneous-random"):
        assert scenario(run).learner.kind == "random"
    assert scenario("hand-coded").learner.counts == (3, 3)
    het = scenario("heterogeneous")
    assert sorted((r.group, r.speed) for r in het.robots) == [("fast", 0.3)] * 3 + [("slow", 0.2)] * 3
    assert (het.learner.selection, het.learner.tau) == ("softmax", 0.005)
    assert het.convergence_hours == 15.0 and het.hours > 15.0
    own = [r for r, spec in ex.RUNS.items() if spec.role != "frozen"]
    seeds = [scenario(r).seed for r in own]
    assert len(set(seeds)) == len(seeds)  # every run has its own streams...
    for r, spec in ex.RUNS.items():  # ...but a frozen twin shares its learning run's
        if spec.role == "frozen":
            assert ex.RUNS[spec.twin_of].learns and scenario(r).seed == scenario(spec.twin_of).seed
    assert {r for r, spec in ex.RUNS.items() if spec.role == "frozen"} == {
        "base-frozen", "vacancy-frozen", "no-vacancy-frozen", "heterogeneous-frozen"}
    assert ex.RUNS["vacancy-frozen"].depends_on == "base-frozen"


def test_experiments_have_the_papers_trial_counts_and_dependencies_first():
    assert {n: e.trials for n, e in ex.EXPERIMENTS.items()} == {
        "base": 20, "vacancy": 20, "no-vacancy": 20, "hand-coded": 20, "heterogeneous": 15}
    for spec in ex.EXPERIMENTS.values():
        runs = list(spec.runs)
        for run in runs:
            dep = ex.RUNS[run].depends_on
            assert dep is None or runs.index(dep) < runs.index(run)
    assert ex.EXPERIMENTS["vacancy"].runs[:2] == ("base", "vacancy")


@pytest.fixture(scope="module")
def vacancy_result():
    return ex.run_experiment("vacancy", trials=2, hours=0.5, jobs=1, progress=False)


def test_continuation_trial_i_starts_from_base_trial_i(vacancy_result):
    base, vac = vacancy_result.logs["base"], vacancy_result.logs["vacancy"]
    for b, v in zip(base, vac, strict=True):
        # each robot joins the continuation on the circuit of its last base visit
        last = b.visits.sort_values("time_s").groupby("robot")["circuit"].last()
        names = b.robots.set_index("robot")["name"]
        want = {names[robot]: circuit for robot, circuit in last.items()}
        assert v.robots.set_index("name")["start_circuit"].to_dict() == want
        removed = v.robots[v.robots["removed_s"].notna()]
        assert removed["removed_s"].tolist() == [0.0]
        assert int(removed["start_circuit"].iloc[0]) == 0  # a high-circuit robot


def test_result_tables(vacancy_result):
    r = vacancy_result
    assert r.windows["vacancy"] == (0.125, 0.5)  # 2.5 h of 10 h, scaled to 0.5 h
    sums = r.summary.groupby("run")["mean"].sum()
    assert np.allclose(sums.to_numpy(), 100.0)
    # the hand-coded group keeps 2:3 after the breakdown in every trial
    hc = r.run_table("hand-coded-breakdown").set_index("state")["mean"]
    assert hc["2:3"] == pytest.approx(100.0)
    assert list(r.baseline["state"]) == ["0:5", "1:4", "2:3", "3:2", "4:1", "5:0"]
    # the vacancy line continues after the base line: bins from 0.5 h on
    line = r.performance_over_time
    tavc = line[line["line"] == "TAVC"]
    assert tavc.loc[tavc["run"] == "vacancy", "bin_start_h"].min() == pytest.approx(0.5)
    assert {"claim", "statistic", "p", "df", "verdict"} <= set(r.statistics.columns)
    assert r.checks["holds"].map(type).eq(bool).all()


def test_result_json_figures_and_files(vacancy_result, tmp_path):
    data = json.loads(json.dumps(vacancy_result.to_json()))
    for key in ("state_time_distribution", "modal_state", "performance", "traversals"):
        assert key in data
    assert set(data["state_time_distribution"]["3:2"]) == {
        "mean", "sd", "median", "modal_trials", "majority_trials"}
    # The per-trial figures every test is computed from, for every run (learning,
    # frozen, random): the mean of the per-trial shares is the published mean.
    for run in ("vacancy", "vacancy-frozen", "vacancy-random"):
        per = data["runs"][run]["per_trial"]
        shares = per["state_share_pct"]["3:2"]
        assert len(shares) == len(per["value_per_hour"]) == data["trials"]
        assert np.mean(shares) == pytest.approx(
            data["runs"][run]["state_time_distribution"]["3:2"]["mean"])
        assert np.mean(per["value_per_hour"]) == pytest.approx(
            data["runs"][run]["performance"]["mean"])
    assert set(data["runs"]) == set(ex.EXPERIMENTS["vacancy"].runs)
    # c[k, n] for 2 circuits and n = 0..6 (the robots table keeps the removed robot)
    assert [len(row) for row in data["measured_c"]] == [7, 7]
    assert [row[0] for row in data["measured_c"]] == [0.0, 0.0]
    t = vacancy_result.traversal_times
    assert t.columns[0] == "run" and (t["n_on_circuit"] >= 1).all()
    assert set(vacancy_result.eq9["circuit"]) == {0, 1}
    figs = vacancy_result.figures()
    assert set(figs) == {"state_time", "performance", "policy_census"}
    written = {p.name for p in vacancy_result.save(tmp_path / "vac")}
    assert {"summary.csv", "statistics.csv", "state_time.png", "performance.png",
            "result.json"} <= written


def test_heterogeneous_uses_group_states():
    r = ex.run_experiment("heterogeneous", trials=2, hours=1.0, jobs=1, progress=False)
    states = list(r.run_table("heterogeneous")["state"])
    assert len(states) == 16 and states[:4] == ["0:0", "0:1", "0:2", "0:3"]
    assert "difference" in r.figures()
    # Eq. 13: 1:1 = 3 * 3 / 64 = 14.0625 %
    assert r.baseline.set_index("state").loc["1:1", "binomial_pct"] == pytest.approx(14.0625)


def test_stable_window_scales_convergence():
    sc = scenario("heterogeneous")
    assert ex.stable_window(sc) == (15.0, sc.hours)
    assert ex.stable_window(sc, sc.hours / 5) == pytest.approx((3.0, sc.hours / 5))


_json = cli_json


def test_cli_simulate_json(capsys):
    path = str(ex.SCENARIO_DIR / "base.toml")
    data = _json(capsys, ["simulate", path, "--trials", "2", "--hours", "0.5", "--jobs", "1",
                          "--json", "--quiet"])
    dist = data["state_time_distribution"]
    assert list(dist) == ["0:6", "1:5", "2:4", "3:3", "4:2", "5:1", "6:0"]
    assert sum(v["mean"] for v in dist.values()) == pytest.approx(100.0)
    assert data["modal_state"] in dist
    assert data["performance"]["mean"] > 0 and data["traversals"] > 0


def test_cli_experiment_json_out_and_resume(capsys, tmp_path):
    argv = ["experiment", "base", "--trials", "2", "--hours", "0.3", "--jobs", "1", "--json",
            "--quiet", "--out", str(tmp_path)]
    first = _json(capsys, argv)
    assert first["experiment"] == "base" and first["modal_state"] in first["state_time_distribution"]
    assert (tmp_path / "runs" / "base" / "manifest.json").is_file()
    assert (tmp_path / "base" / "state_time.png").is_file()
    again = _json(capsys, argv)  # resumes: same trials loaded from disk
    assert again["state_time_distribution"] == first["state_time_distribution"]


def test_cli_experiment_list_and_errors(capsys):
    rows = _json(capsys, ["experiment", "list", "--json"])
    assert [r["name"] for r in rows] == ex.experiment_names()
    assert main(["experiment", "nonsense"]) == 2
    assert "unknown experiment" in capsys.readouterr().err
    assert main(["simulate", str(Path("no/such/file.toml"))]) == 2


def test_a_parameter_set_refuses_unknown_keys(tmp_path):
    from tavc_sched._errors import ModelError
    from tavc_sched.simulation.experiments.running import load_parameter_set

    path = tmp_path / "p.toml"
    path.write_text('[parameters]\nname = "mine"\nfoo = 1\n[epsilon]\n"learner.epsilon" = 0.2\n')
    with pytest.raises(ModelError) as info:
        load_parameter_set(path)
    assert info.value.file == str(path) and info.value.key == "parameters.foo"
    assert "unknown key" in str(info.value)
    path.write_text('[parameters]\nname = "mine"\n[epsilon]\n"learner.epsilon" = 0.2\n')
    assert load_parameter_set(path)["epsilon"] == {"learner.epsilon": 0.2}
    # the shipped set passes
    from tavc_sched.simulation.experiments.running import PARAMETERS_DIR

    working = load_parameter_set(PARAMETERS_DIR / "working.toml")
    assert working["epsilon"] or working["horizon"]   # the reselected set changes the horizon
    assert load_parameter_set(PARAMETERS_DIR / "paper-horizon.toml")["horizon"]["epsilon"] > 10

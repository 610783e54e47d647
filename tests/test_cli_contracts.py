"""The public interface the issues name: commands, flags and JSON keys users script against."""

import json
import subprocess
import sys

import pytest
from cli_helpers import cli_json
from subprocesses import checkout_env

from tavc_sched.cli import build_parser, main
from tavc_sched.model import model_path

COMMANDS = [
    "validate", "classify", "solve", "gantt", "nash", "response-graph", "slots",
    "design-rewards", "mva", "simulate", "experiment", "calibrate", "render", "sweep",
    "results", "reproduce",
]


_json = cli_json


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_exists_with_help(command):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert command in sub.choices


def test_console_script_runs():
    out = subprocess.run(
        [sys.executable, "-m", "tavc_sched.cli", "validate", str(model_path("paper/table5.toml"))],
        capture_output=True, text=True, check=True, env=checkout_env(),
    ).stdout
    assert "valid" in out


def test_solve_json_keys(capsys):
    data = _json(capsys, ["solve", str(model_path("teaching/idling.toml")), "--json"])
    for key in ("objective", "status", "solver", "schedule", "completion_times"):
        assert key in data
    # models/teaching/idling.toml: the optimum idles m2 until a completes, sum wC = 1 + 2 = 3.
    assert data["objective"] == pytest.approx(3.0)
    assert data["status"] == "optimal"
    assert set(data["schedule"]) == {"m1", "m2"}
    assert {"job", "start", "end"} <= set(data["schedule"]["m2"][0])
    assert data["completion_times"] == pytest.approx({"a": 1.0, "b": 2.0})


def test_nash_json_keys(capsys):
    data = _json(capsys, ["nash", str(model_path("paper/table5.toml")), "--payoff", "cost", "--json"])
    for key in (
        "pure_equilibria", "mixed_equilibria", "social_optimum", "price_of_anarchy",
        "price_of_stability", "cycles", "potential", "classification",
    ):
        assert key in data


def test_mva_json_keys(capsys, tmp_path):
    data = _json(capsys, ["mva", str(model_path("scenarios/paper_base.toml")), "--json"])
    text = json.dumps(data)
    for key in ("throughput", "response_time", "queue_length", "utilisation"):
        assert key in text


def test_experiment_replicate_json_keys(capsys):
    # docs/experiments.md, "Replication probability": the keys and the record columns.
    data = _json(capsys, ["experiment", "vacancy", "--trials", "3", "--hours", "2",
                          "--replicate", "2", "--jobs", "1", "--quiet", "--json"])
    for key in ("experiments", "horizons_h", "parameters", "trials", "backend", "k",
                "seed_root", "seed_sets", "level", "ci_method", "summary", "table"):
        assert key in data
    assert data["k"] == 2 and len(data["seed_sets"]) == 2 and data["level"] == 0.9
    assert set(data["summary"][0]) == {"experiment", "claim", "horizon_h", "k", "held",
                                       "probability", "ci_low", "ci_high"}
    assert {"experiment", "claim", "horizon_h", "seed_set", "holds"} <= set(data["table"][0])
    assert all(0 <= r["ci_low"] <= r["probability"] <= r["ci_high"] <= 1
               for r in data["summary"])


def test_simulate_json_keys(capsys, tmp_path):
    data = _json(
        capsys,
        ["simulate", str(model_path("scenarios/paper_base.toml")), "--trials", "2", "--hours", "1",
         "--jobs", "1", "--out", str(tmp_path / "sim"), "--json"],
    )
    for key in ("state_time_distribution", "modal_state", "performance", "traversals"):
        assert key in data
    dist = data["state_time_distribution"]
    assert set(next(iter(dist.values()))) >= {"mean", "sd"}
    assert sum(v["mean"] for v in dist.values()) == pytest.approx(100.0, abs=0.5)
    assert {"mean", "sd"} <= set(data["performance"])


def _one_point_sweep(tmp_path):
    # One point, one trial of 3 minutes: the smallest sweep there is.
    path = tmp_path / "one.toml"
    path.write_text(f'[sweep]\nname = "one"\nbase = "{model_path("scenarios/paper_base.toml")}"\n'
                    'trials = 1\nhours = 0.05\n\n[grid]\n"learner.epsilon" = [0.1]\n',
                    encoding="utf-8")
    return path


def test_sweep_and_results_json_keys(capsys, tmp_path):
    # docs/sweeps.md: `tavc sweep --json` (the run) and `tavc results --json` (the table).
    store = tmp_path / "store"
    data = _json(capsys, ["sweep", str(_one_point_sweep(tmp_path)), "--jobs", "1", "--out",
                          str(store), "--quiet", "--json"])
    assert set(data) == {"name", "store", "points", "trials_per_point", "runs_per_trial",
                         "total", "ran", "skipped", "elapsed_s", "workers", "throughput",
                         "scheduler"}
    assert (data["name"], data["store"], data["points"], data["trials_per_point"]) == (
        "one", str(store), 1, 1)
    assert (data["runs_per_trial"], data["total"], data["ran"], data["skipped"]) == (1, 1, 1, 0)
    assert data["workers"] == 1 and data["throughput"] > 0
    data = _json(capsys, ["results", str(store), "--no-plots", "--json"])
    assert set(data) == {"points", "files"}
    assert len(data["points"]) == 1 and data["points"][0]["learner.epsilon"] == 0.1
    assert {"n_trials", "modal_state"} <= set(data["points"][0])
    assert set(data["files"]) == {"points", "states"}
    assert data["files"]["points"] == str(store / "summary" / "points.csv")


def test_sweep_text_says_1_point_1_trial_1_worker(capsys, tmp_path):
    # The text output (stdout: the store; stderr: the tally), in the singular.
    status = main(["sweep", str(_one_point_sweep(tmp_path)), "--jobs", "1", "--out",
                   str(tmp_path / "store"), "--quiet"])
    out, err = capsys.readouterr()
    assert status == 0 and out.strip() == str(tmp_path / "store")
    assert "one: 1 trial run, 0 already done, 1 in all (1 point x 1 trial)" in err
    assert "on 1 worker;" in err


def test_sweep_takes_jobs_and_keeps_local_as_an_alias():
    parser = build_parser("sweep")
    assert parser.parse_args(["sweep", "f.toml", "--jobs", "3"]).jobs == 3
    assert parser.parse_args(["sweep", "f.toml", "--local", "2"]).jobs == 2
    sweep = parser._subparsers._group_actions[0].choices["sweep"]
    text = " ".join(sweep.format_help().split())
    assert "--jobs N" in text and "--local N is an alias" in text
    assert "--max-trials N" in text and "--json" in text


def test_reproduce_json_keys(capsys, tmp_path):
    # docs/experiments.md, "JSON": the tally, per check its verdicts and runtime, the report.
    data = _json(capsys, ["reproduce", "--only", "errata", "theorem1", "--out",
                          str(tmp_path / "r"), "--quiet", "--json"])
    assert set(data) == {"claims", "tally", "checks", "report", "runtime_s"}
    assert set(data["tally"]) == {"pass", "fail", "fail (not required)", "erratum", "info",
                                  "error"}
    assert [c["name"] for c in data["checks"]] == ["theorem1", "errata"]
    for check in data["checks"]:
        assert set(check) == {"name", "title", "verdicts", "runtime_s"}
        assert set(check["verdicts"]) == set(data["tally"])
    assert data["claims"] == sum(data["tally"].values()) == sum(
        sum(c["verdicts"].values()) for c in data["checks"])
    assert data["report"] == str(tmp_path / "r" / "report.md")


def test_reproduce_text_is_unchanged_without_json(capsys, tmp_path):
    assert main(["reproduce", "--only", "errata", "--out", str(tmp_path / "r"), "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == ("9 claims: 0 pass, 0 fail, 0 fail (not required), 9 erratum, 0 info, "
                        "0 error")
    assert lines[1].startswith(f"report: {tmp_path / 'r' / 'report.md'} (")

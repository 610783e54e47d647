"""The public interface the issues name: commands, flags and JSON keys users script against."""

import json
import subprocess
import sys

import pytest
from cli_helpers import cli_json
from subprocesses import checkout_env

from tavc_sched.cli import build_parser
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

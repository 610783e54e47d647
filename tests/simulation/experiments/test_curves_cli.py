"""``tavc experiment NAME --curve`` and the paired ``learning_effect`` of ``--json``."""

from __future__ import annotations

import json

from tavc_sched.cli import main


def test_curve_writes_tables_and_figure(tmp_path, capsys):
    argv = ["experiment", "base", "--curve", "--horizons", "0.5", "1", "--trials", "3",
            "--jobs", "1", "--quiet", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["horizons_h"] == [0.5, 1.0] and data["predicted"] == "3:3"
    out = tmp_path / "base" / "curve"
    for name in ("curve.png", "curve.json", "curve_points.csv", "curve_onset.csv"):
        assert (out / name).stat().st_size > 0, name
    # A rerun resumes from the stored trials and gives the same curve.
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["points"] == data["points"]


def test_curve_flags_are_checked(capsys):
    assert main(["experiment", "base", "--horizons", "10"]) == 2
    assert "--horizons goes with --curve" in capsys.readouterr().err
    assert main(["experiment", "base", "--curve", "--hours", "10"]) == 2
    assert "--horizons" in capsys.readouterr().err
    assert main(["experiment", "base", "--curve", "--horizons", "0"]) == 2


def test_parameter_sets_of_the_cli_are_the_library_s():
    from tavc_sched.cli.simulation import PARAMETER_SETS as cli
    from tavc_sched.simulation.experiments.running import PARAMETER_SETS

    assert cli == PARAMETER_SETS


def test_experiment_json_names_the_paired_test(capsys):
    assert main(["experiment", "base", "--trials", "3", "--hours", "0.3", "--jobs", "1",
                 "--quiet", "--json"]) == 0
    effect = json.loads(capsys.readouterr().out)["learning_effect"]["predicted_share"]
    assert effect["test"].startswith("Wilcoxon signed-rank") and effect["alternative"] == "greater"
    assert {"n_pairs", "n_nonzero", "n_positive", "p", "p_two_sided"} <= set(effect)

"""``tavc validate`` reads every kind of file the toolkit ships, with one file-kind rule."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tavc_sched.cli import main
from tavc_sched.model import model_path
from tavc_sched.model.kinds import KINDS, file_kind, kind_of_mapping

MODELS = Path(model_path("paper/table5.toml")).parents[1]
SHIPPED = sorted(MODELS.rglob("*.toml"))

#: The folder each shipped file lives in says what it is: an oracle for the kind rule.
FOLDER_KIND = {"paper": "problem", "teaching": "problem", "scenarios": "scenario",
               "networks": "network", "sweeps": "sweep", "parameters": "parameters",
               "experiments": "experiment"}


def test_models_folder_has_every_kind():
    assert len(SHIPPED) >= 30
    assert {p.parent.name for p in SHIPPED} == set(FOLDER_KIND)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_file_validates_as_its_kind(path, capsys):
    assert main(["validate", str(path), "--json"]) == 0, capsys.readouterr().err
    data = json.loads(capsys.readouterr().out)
    assert data["valid"] is True
    assert data["kind"] == FOLDER_KIND[path.parent.name] == file_kind(path)
    assert data["file"] == str(path)


def test_a_scenario_that_only_extends_a_base_validates(capsys):
    # models/scenarios/base.toml has `extends = "paper_base.toml"`; it used to be read as
    # a problem model and refused with "unknown key 'extends'".
    path = model_path("scenarios/base.toml")
    assert "extends" in path.read_text()
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{path}: valid scenario") and "2 circuits, 6 robots" in out


def test_text_output_of_each_kind(capsys):
    for rel, words in [("paper/table5.toml", "2 machines, 2 classes, 0 jobs"),
                       ("networks/two_class_batch.toml", "3 stations, 2 classes"),
                       ("sweeps/discount_grid.toml", "points x 20 trials"),
                       ("experiments/vacancy.toml",
                        "6 runs (and 2 frozen twins), 20 trials, 8 claims")]:
        assert main(["validate", str(model_path(rel))]) == 0
        assert words in capsys.readouterr().out


@pytest.mark.parametrize("body,key,reason", [
    ("[[machines]]\nname = 'm1'\nspeed = -1\n", "machines[0].speed", "positive finite"),
    ("[[circuits]]\nname = 'a'\nvalue = 1.0\nsource = [0.0, 0.0]\nsink = [1.0, 0.0]\n"
     "[robots]\ncount = 2\nspeed = 'fast'\n", "robots.speed", "finite number"),
    ("[[stations]]\nname = 'q'\ndemand = 1.0\ncolour = 'red'\n", "stations[0].colour", "unknown key"),
    ("[sweep]\nbase = 'nowhere.toml'\n", "sweep.base", "nowhere.toml"),
    ("", None, "cannot tell the kind of file"),
    ("x = [1,\n", None, "not valid TOML"),
])
def test_json_on_an_invalid_file_prints_an_error_object_and_exits_2(body, key, reason, capsys,
                                                                     tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    assert main(["validate", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["file"] == str(path) and data["valid"] is False
    assert data["key"] == key
    assert reason in data["error"]
    assert reason in captured.err and captured.err.startswith("tavc validate: error:")


def test_the_kind_rule_is_one_table():
    # A mark of each kind decides alone, and earlier kinds win over later ones.
    for kind, marks in KINDS.items():
        for mark in marks:
            assert kind_of_mapping({mark: {}}) == kind
    assert kind_of_mapping({"sweep": {}, "circuits": []}) == "sweep"
    assert kind_of_mapping({"stations": [], "machines": []}) == "network"


def test_mva_uses_the_same_rule(capsys):
    # A problem file is neither network nor scenario: mva says so instead of guessing.
    assert main(["mva", str(model_path("paper/table5.toml"))]) == 2
    assert "got a problem file" in capsys.readouterr().err
    assert main(["mva", str(model_path("scenarios/base.toml")), "--json"]) == 0
    assert "circuits" in json.loads(capsys.readouterr().out)

"""Experiment files are checked for meaning as well as form (issue 29).

At b0062a6 a ``group_gap`` claim naming groups the robots do not have passed ``tavc
validate`` and then crashed ``tavc experiment`` (exit 3) or vanished from its JSON, and a
predicted state of "7:0" for six robots on two circuits was judged as if it could occur.
Every test here fails on that code: the file must be refused with exit 2 naming the key.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tavc_sched.cli import main
from tavc_sched.simulation.experiments.spec import EXPERIMENTS_DIR, load_experiment

SCENARIOS = (EXPERIMENTS_DIR.parent / "scenarios").resolve()


def _file(tmp_path: Path, name: str, edit) -> Path:
    text = (EXPERIMENTS_DIR / f"{name}.toml").read_text(encoding="utf-8")
    text = text.replace("../scenarios/", SCENARIOS.as_posix() + "/")
    path = tmp_path / f"my-{name}.toml"
    path.write_text(edit(text), encoding="utf-8")
    return path


def _refused(capsys, path: Path, key: str, words: str) -> None:
    for command in (["validate", str(path)], ["experiment", str(path), "--trials", "2",
                                               "--hours", "0.1", "--json"]):
        assert main(command) == 2, command
        err = capsys.readouterr().err
        assert str(path) in err and key in err and words in err, err
        assert "Traceback" not in err


GROUPS = '\n[[claims]]\nkind = "group_gap"\ngroups = ["fast", "slow"]\n'


def test_a_group_the_robots_do_not_have(tmp_path, capsys):
    path = _file(tmp_path, "base", lambda t: t + GROUPS)
    _refused(capsys, path, "claims[5].groups", "no robots of group 'fast'")


def test_a_group_misspelt_in_a_grouped_experiment(tmp_path, capsys):
    path = _file(tmp_path, "heterogeneous", lambda t: t.replace('"fast", "slow"', '"fast", "slw"'))
    _refused(capsys, path, "claims[5].groups", "no robots of group 'slw'")


@pytest.mark.parametrize("state", ["7:0", "banana", "3:3:0", "3:-3", "3 : 3"])
def test_a_predicted_state_that_cannot_occur(tmp_path, capsys, state):
    path = _file(tmp_path, "base", lambda t: t.replace('predicted = "3:3"', f'predicted = "{state}"'))
    _refused(capsys, path, "experiment.predicted", f"state '{state}' does not exist")


def test_a_state_of_six_robots_after_a_breakdown_leaves_five(tmp_path, capsys):
    path = _file(tmp_path, "vacancy", lambda t: t.replace('predicted = "3:2"', 'predicted = "3:3"'))
    _refused(capsys, path, "experiment.predicted", "5 robots on 2 circuits")


def test_group_states_are_bounded_by_each_group(tmp_path, capsys):
    path = _file(tmp_path, "heterogeneous",
                 lambda t: t.replace('predicted = "3:0"', 'predicted = "4:0"'))
    _refused(capsys, path, "experiment.predicted", "state '4:0' does not exist")


def test_a_control_with_other_states(tmp_path, capsys):
    # base's six robots against a five-robot random control: no state-by-state test.
    path = _file(tmp_path, "base", lambda t: t.replace(
        'control = "base-random"', 'control = "vacancy-random"').replace(
        '[[runs]]\nname = "base-random"',
        '[[runs]]\nname = "vacancy-random"\nscenario = "'
        + (SCENARIOS / "vacancy_random.toml").as_posix() + '"\nrole = "random"\n'
        'depends_on = "base-random"\n\n[[runs]]\nname = "base-random"'))
    _refused(capsys, path, "experiment.control", "its states differ")


def test_a_role_its_scenario_does_not_play(tmp_path, capsys):
    path = _file(tmp_path, "base", lambda t: t.replace(
        'scenario = "' + (SCENARIOS / "base_random.toml").as_posix() + '"\nrole = "random"',
        'scenario = "' + (SCENARIOS / "base.toml").as_posix() + '"\nrole = "random"'))
    _refused(capsys, path, "runs.base-random.role", "expected random")


def test_every_shipped_experiment_means_what_it_says():
    for path in sorted(EXPERIMENTS_DIR.glob("*.toml")):
        load_experiment(path)

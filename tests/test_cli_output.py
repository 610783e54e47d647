"""What the commands print: strict JSON with units in key names, numbers rounded for people
in text, help without markup; and the Python API's names beside indices."""

from __future__ import annotations

import argparse
import re
from fractions import Fraction

import pytest
from cli_helpers import cli_json, strict_json

from tavc_sched.cli import build_parser, main
from tavc_sched.model import model_path

TABLE5 = str(model_path("paper/table5.toml"))
TABLE6 = str(model_path("paper/table6.toml"))
CIRCUITS = str(model_path("teaching/circuits_cn.toml"))

#: Commands whose files are tavc_sched/cli/{model,games,mva,spatial,sweeps}.py.
OWN = ("validate", "nash", "response-graph", "slots", "design-rewards", "mva", "calibrate",
       "render", "sweep", "results")


_strict = strict_json


def _json(capsys, argv):
    return cli_json(capsys, [*argv, "--json"])


def _text(capsys, argv):
    assert main(argv) == 0
    return capsys.readouterr().out


JSON_RUNS = [
    ["validate", TABLE5],
    ["nash", TABLE5, "--payoff", "cost"],
    ["nash", TABLE6, "--payoff", "cost"],
    ["nash", CIRCUITS],
    ["slots", CIRCUITS, "--robots", "6", "--remove", "high"],
    ["design-rewards", CIRCUITS, "--target", "3:3"],
    ["mva", str(model_path("scenarios/paper_base.toml"))],
    ["mva", str(model_path("scenarios/heterogeneous.toml"))],
    ["mva", str(model_path("networks/two_class_batch.toml"))],
]


@pytest.mark.parametrize("argv", JSON_RUNS, ids=lambda a: " ".join([a[0], a[1].rsplit("/", 1)[-1]]))
def test_json_is_strict_json(argv, capsys):
    data = _json(capsys, argv)   # no NaN / Infinity anywhere
    assert isinstance(data, dict)


def test_table6_mixed_strategies_are_floats_with_exact_fractions_beside(capsys):
    data = _json(capsys, ["nash", TABLE6, "--payoff", "cost"])
    (eq,) = data["mixed_equilibria"]
    # Table 6: each robot is indifferent when the other mixes 1/2 : 1/2 (2y + 4(1-y) = 4y + 2(1-y)).
    assert eq["probabilities_by_name"] == [{"k1": 0.5, "k2": 0.5}] * 2
    assert eq["strategies_exact"] == [{"k1": "1/2", "k2": "1/2"}] * 2
    assert eq["strategies"] == eq["strategies_exact"]          # the older key stays
    assert eq["probabilities"] == [[0.5, 0.5]] * 2
    assert all(float(Fraction(v)) == eq["probabilities_by_name"][i][k]
               for i, s in enumerate(eq["strategies_exact"]) for k, v in s.items())


def test_slots_frequencies_and_slot_values_have_matching_lengths(capsys):
    data = _json(capsys, ["slots", CIRCUITS, "--robots", "4"])
    assert data["n"] == [1, 2, 3, 4]
    for k in range(2):
        assert len(data["frequencies"][k]) == len(data["slot_values"][k]) == 4
        assert data["frequencies"][k] == data["completion_frequencies"][k][1:]
        assert data["completion_frequencies"][k][0] == 0
    # circuits_cn.toml: c = 3600 n / t with t = 55, 58, 63, 72 s
    expected = [3600 * n / t for n, t in zip((1, 2, 3, 4), (55, 58, 63, 72), strict=True)]
    assert data["frequencies"][0] == pytest.approx(expected)


def test_mva_scenario_json_names_its_units(capsys):
    data = _json(capsys, ["mva", str(model_path("scenarios/paper_base.toml"))])
    for rows in data["circuits"].values():
        for row in rows:
            assert row["c_per_h"] == row["c"] and row["t_s"] == row["t"]
            # n robots each doing one traversal per t seconds: c = 3600 n / t per hour
            assert row["c_per_h"] == pytest.approx(3600 * row["n"] / row["t_s"])
            for st in row["stations"].values():
                assert st["throughput_per_s"] == st["throughput"]
                assert st["response_time_s"] == st["response_time"]
                # every traversal passes each station once: flow in = flow out
                assert 3600 * st["throughput_per_s"] == pytest.approx(row["c_per_h"])


def test_text_output_rounds_numbers_for_people(capsys):
    text = _text(capsys, ["slots", CIRCUITS, "--robots", "6", "--remove", "high"])
    # low's third slot: 2000 * (3 * 3600 / 63 - 2 * 3600 / 58) = 94581.2808...
    assert "94581.28" in text and "94581.2808" not in text
    for argv in (["nash", CIRCUITS], ["design-rewards", CIRCUITS, "--target", "3:3"],
                 ["slots", CIRCUITS, "--robots", "6"], ["nash", TABLE6, "--payoff", "cost"]):
        text = _text(capsys, argv)
        long = re.findall(r"\d+\.\d{8,}", text)
        assert not long, f"{argv[0]} prints unrounded numbers: {long[:3]}"


def test_json_keeps_full_precision(capsys):
    data = _json(capsys, ["slots", CIRCUITS, "--robots", "6", "--remove", "high"])
    assert data["removal"]["least_occupied_slot_value"] == pytest.approx(94581.2808, abs=1e-3)
    assert data["removal"]["least_occupied_slot_value"] != round(
        data["removal"]["least_occupied_slot_value"], 2)


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return action.choices


@pytest.mark.parametrize("command", OWN)
def test_every_option_of_my_commands_is_described(command):
    sub = _subparsers(build_parser(command))[command]
    assert sub.description and len(sub.description) > 30, f"{command} has no description"
    for action in sub._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, f"{command} {action.option_strings or action.dest} has no help"


def test_no_rst_markup_in_any_help():
    parser = build_parser()
    texts = [parser.format_help()] + [p.format_help() for p in _subparsers(parser).values()]
    for text in texts:
        assert "``" not in text and not re.search(r":(mod|func|class|meth|data):`", text), text[:200]


def test_out_means_a_file_or_a_directory_and_says_which():
    # --out is a file (with its kinds) or a directory, and its metavar says which.
    subs = _subparsers(build_parser())
    metavars = {}
    for command in OWN:
        for action in subs[command]._actions:
            if "--out" in action.option_strings:
                metavars[command] = action.metavar
    assert metavars == {"response-graph": "IMAGE", "calibrate": "TOML", "render": "IMAGE",
                        "sweep": "DIR", "results": "DIR"}


# ------------------------------------------------------------------ Python API: names


def test_job_takes_a_class_name_or_index():
    from tavc_sched._errors import ModelError
    from tavc_sched.model import Job, Machine, Problem, TaskClass

    classes = (TaskClass("light"), TaskClass("heavy"))
    p = Problem(machines=(Machine("m1"),), classes=classes,
                jobs=(Job("a", cls="heavy"), Job("b", cls=0), Job("c", cls="light")))
    assert [j.cls for j in p.jobs] == [1, 0, 0]
    assert p.job_classes == ["heavy", "light", "light"]
    with pytest.raises(ModelError, match=r"jobs\[0\]\.class: unknown class 'medium'"):
        Problem(machines=(Machine("m1"),), classes=classes, jobs=(Job("a", cls="medium"),))


def test_schedules_read_by_name():
    from tavc_sched.model import load_problem
    from tavc_sched.scheduling.solvers import solve

    problem = load_problem(model_path("teaching/idling.toml"))
    result = solve(problem, "auto")
    named = result.schedule.names(problem)
    assert set(named) == {m.name for m in problem.machines}
    # every job once, and the names are the jobs at the schedule's indices
    assert sorted(j for js in named.values() for j in js) == sorted(j.name for j in problem.jobs)
    for j, seq in enumerate(result.schedule.sequences):
        assert named[problem.machines[j].name] == [problem.jobs[s.job].name for s in seq]


def test_equilibria_as_floats_unless_exact_and_by_name():
    from tavc_sched.games.bimatrix import all_equilibria
    from tavc_sched.games.game import Game

    # Rates 1/g of Table 6's times: float payoffs, so floats unless fractions are asked for;
    # Table 6's integer times themselves give fractions by default.
    g = Game.from_bimatrix([[1 / 2, 1 / 4], [1 / 4, 1 / 2]], [[1 / 2, 1.0], [1.0, 1 / 2]])
    exact = all_equilibria(g, exact=True)
    floats = all_equilibria(g)
    ints = all_equilibria(Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False))
    assert all(isinstance(p, Fraction) for e in ints.extreme for s in e.strategies for p in s)
    assert all(isinstance(p, Fraction) for e in exact.extreme for s in e.strategies for p in s)
    assert all(type(p) is float for e in floats.extreme for s in e.strategies for p in s)
    assert [e.as_floats() for e in exact.extreme] == [[list(s) for s in e.strategies]
                                                      for e in floats.extreme]
    mixed = [e for e in floats.extreme if not e.is_pure()]
    assert mixed and mixed[0].by_name[0] == dict(zip(g.strategy_names[0],
                                                     mixed[0].strategies[0], strict=True))


@pytest.mark.parametrize("name", ["base", "heterogeneous"])
def test_experiment_text_fits_a_terminal(name, capsys):
    # At b0062a6 the claims table of `tavc experiment` was 486 columns wide.
    assert main(["experiment", name, "--trials", "3", "--hours", "1"]) == 0
    out = capsys.readouterr().out
    too_wide = [line for line in out.splitlines() if len(line) > 100]
    assert not too_wide, too_wide[:3]
    # One block per claim: its verdict, its name and the state it tested.
    assert "claims (" in out and "[state " in out and "expected: " in out

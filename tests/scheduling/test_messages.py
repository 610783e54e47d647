"""Messages a new user meets: names instead of indices, and what a file is for.

The issue: "job 0 appears more than once (machines 0 and 1)" showed indices; ``evaluate``
on a problem without jobs printed "Empty DataFrame"; ``tavc validate table5.toml`` said
"0 jobs" without saying the file is a game model for nash/response-graph/...
"""

from __future__ import annotations

import json

import pytest

from tavc_sched.cli import main
from tavc_sched.model import load_problem, model_path
from tavc_sched.model.kinds import problem_uses

P2 = str(model_path("teaching/p2_wspt.toml"))  # machines M1, M2; jobs J1..J5


def _err(capsys, argv) -> str:
    assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize("body, key, where", [
    ('M1 = ["J1", "J2", "J3"]\nM2 = ["J4", "J5", "J1"]\n', "schedule.M2[2]", "machines M1 and M2"),
    ('M1 = ["J1", "J2", { job = "J1" }]\nM2 = ["J3", "J4", "J5"]\n', "schedule.M1[2]",
     "machine M1 twice"),
])
def test_repeated_job_is_named(capsys, tmp_path, body, key, where):
    sched = tmp_path / "s.toml"
    sched.write_text("[schedule]\n" + body)
    line = _err(capsys, ["evaluate", P2, "--schedule", str(sched)])
    assert f"{sched}: {key}: job 'J1' appears more than once (on {where})" in line
    assert "job 0" not in line and "machines 0" not in line


@pytest.mark.parametrize("argv", [["evaluate", "--schedule", "{s}"], ["solve"],
                                  ["gantt", "--out", "{g}"]])
def test_no_jobs_says_what_the_file_is(capsys, tmp_path, argv):
    sched = tmp_path / "s.toml"
    sched.write_text("[schedule]\n")
    argv = [a.format(s=sched, g=tmp_path / "g.png") for a in argv]
    table5 = str(model_path("paper/table5.toml"))
    line = _err(capsys, [argv[0], table5, *argv[1:]])
    assert f"{table5}: jobs: the problem has no jobs" in line
    assert "game/interaction model: use classify, nash, response-graph, design-rewards" in line
    assert "Empty DataFrame" not in line


@pytest.mark.parametrize("rel, holds, commands", [
    # Table 5: a 'table' interaction, no jobs -> classify (the machine environment) and the
    # games commands, not slots (slot values need count-based times).
    ("paper/table5.toml", "a game/interaction model with 2 machines and 2 classes, no jobs",
     ["classify", "nash", "response-graph", "design-rewards"]),
    ("teaching/circuits_cn.toml", "a game/interaction model with 6 machines and 2 classes, no jobs",
     ["classify", "nash", "response-graph", "design-rewards", "slots"]),
    ("teaching/p2_wspt.toml", "a scheduling problem with 2 machines and 5 jobs (1 class)",
     ["classify", "solve", "gantt", "evaluate", "nash", "response-graph", "design-rewards"]),
    ("teaching/synergy.toml", "a scheduling problem with 2 machines and 3 jobs (2 classes)",
     ["classify", "solve", "gantt", "evaluate", "nash", "response-graph", "design-rewards",
      "slots"]),
])
def test_validate_describes_what_the_file_holds(capsys, rel, holds, commands):
    path = str(model_path(rel))
    assert main(["validate", path]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[2] == f"  {holds}: for {', '.join(commands)}"
    assert main(["validate", path, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["commands"] == commands and d["holds"].startswith(holds)


@pytest.mark.parametrize("rel", ["paper/table5.toml", "paper/table6.toml", "paper/eq14.toml",
                                 "teaching/circuits_cn.toml", "teaching/classical_r.toml",
                                 "teaching/idling.toml", "teaching/interference.toml",
                                 "teaching/p2_wspt.toml", "teaching/synergy.toml"])
def test_the_commands_validate_names_accept_the_file(capsys, tmp_path, rel):
    # The second method: run every command validate lists (and only those) on the file.
    path = str(model_path(rel))
    problem = load_problem(path)
    _, uses = problem_uses(problem)
    sched = tmp_path / "s.toml"
    # A schedule for evaluate: every job on the first machine (an empty one without jobs).
    sched.write_text("[schedule]\n" + (f"{problem.machines[0].name} = "
                                       f"{[j.name for j in problem.jobs]}\n".replace("'", '"')
                                       if problem.n else ""))
    argv = {
        "classify": ["classify", path], "solve": ["solve", path, "--quiet"],
        "gantt": ["gantt", path, "--quiet", "--out", str(tmp_path / "g.png")],
        "evaluate": ["evaluate", path, "--schedule", str(sched)],
        "nash": ["nash", path],
        "response-graph": ["response-graph", path, "--out", str(tmp_path / "r.png")],
        "design-rewards": ["design-rewards", path, "--target",
                           ",".join([problem.classes[0].name] * problem.m)],
        "slots": ["slots", path, "--robots", "1"],
    }
    for cmd, args in argv.items():
        rc = main(args)
        capsys.readouterr()
        assert (rc == 0) == (cmd in uses), (cmd, rc)


def test_unrelated_class_without_jobs_names_file_and_class(capsys, tmp_path):
    f = tmp_path / "u.toml"
    f.write_text('[[machines]]\nname = "m1"\n[[machines]]\nname = "m2"\n'
                 '[[classes]]\nname = "a"\n[[classes]]\nname = "b"\n'
                 '[[jobs]]\nname = "J"\nclass = "a"\n'
                 '[interaction]\nkind = "unrelated"\n[interaction.times]\nJ = [1.0, 2.0]\n')
    line = _err(capsys, ["nash", str(f)])
    assert f"{f}: classes[1]: class 'b' has no jobs" in line
    _, uses = problem_uses(load_problem(f))
    assert "nash" not in uses and "solve" in uses


@pytest.mark.parametrize("flag, value, words", [
    ("--time-limit", "nan", "argument --time-limit: expected a positive number, got 'nan'"),
    ("--time-limit", "-1", "argument --time-limit: expected a positive number"),
    ("--node-limit", "0", "argument --node-limit: expected a positive integer, got '0'"),
])
def test_limit_flags_are_named(capsys, flag, value, words):
    # was: "time_limit: expected a finite number, got nan" (the Python argument's name)
    assert main(["solve", P2, flag, value]) == 2
    assert words in capsys.readouterr().err

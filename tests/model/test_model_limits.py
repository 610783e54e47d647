"""The magnitude limit (docs/model-format.md): every number 0 or within [1e-12, 1e12].

The issue: ``weight = work = 1e308`` validated, then ``solve`` and ``gantt`` reported
"schedule deadlocks at time 1e+308" or an infinite objective with numpy overflow
warnings; ``not_before = 1e308`` was accepted; unrelated times of 1e308 leaked a
RuntimeWarning. Now the file is refused with exit 2 and one line naming file and key,
and everything at the limit computes without a warning.
"""

from __future__ import annotations

import json

import pytest

from tavc_sched._errors import ModelError
from tavc_sched.cli import main
from tavc_sched.model import Job, Machine, Problem, TaskClass, problem_from_mapping

P2 = """
[[machines]]
name = "M1"
[[machines]]
name = "M2"
[[classes]]
name = "A"
value = {value}
[[jobs]]
name = "J1"
class = "A"
weight = {weight}
work = {work}
[[jobs]]
name = "J2"
class = "A"
"""

UNRELATED = """
[[machines]]
name = "M1"
[[machines]]
name = "M2"
[[jobs]]
name = "J1"
[[jobs]]
name = "J2"
[interaction]
kind = "unrelated"
[interaction.{field}]
J1 = [{a}, 1.0]
J2 = [1.0, 1.0]
"""

COUNT = """
[[machines]]
name = "r1"
[[machines]]
name = "r2"
[[classes]]
name = "A"
[interaction]
kind = "count"
[interaction.{field}]
A = [{a}, 1.0]
"""


def _refused(capsys, tmp_path, text: str, key: str, argv=("validate",)) -> str:
    f = tmp_path / "model.toml"
    f.write_text(text)
    assert main([*argv, str(f)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert f"{f}: {key}: " in lines[0] and "magnitude" in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("field, value", [("weight", "1e308"), ("work", "1e308"),
                                          ("weight", "1e13"), ("work", "1e-13")])
def test_job_numbers(capsys, tmp_path, field, value):
    nums = {"value": "1.0", "weight": "1.0", "work": "1.0", field: value}
    _refused(capsys, tmp_path, P2.format(**nums), f"jobs[0].{field}")


@pytest.mark.parametrize("command", [["solve"], ["gantt", "--out", "g.png"], ["classify"]])
def test_huge_job_is_refused_by_every_command(capsys, tmp_path, command):
    # was: solve/gantt "schedule deadlocks at time 1e+308" or Σ w C = inf
    text = P2.format(value="1.0", weight="1e308", work="1e308")
    if "--out" in command:
        command = ["gantt", "--out", str(tmp_path / "g.png")]
    _refused(capsys, tmp_path, text, "jobs[0].weight", argv=command)


def test_class_value(capsys, tmp_path):
    _refused(capsys, tmp_path, P2.format(value="-1e13", weight="1", work="1"), "classes[0].value")


@pytest.mark.parametrize("field, a, key", [
    ("times", "1e308", "interaction.times.J1[0]"),
    ("times", "1e-300", "interaction.times.J1[0]"),
    ("speeds", "1e-300", "interaction.speeds.J1[0]"),
    ("speeds", "1e-13", "interaction.speeds.J1[0]"),  # just below the limit
])
def test_unrelated(capsys, tmp_path, field, a, key):
    _refused(capsys, tmp_path, UNRELATED.format(field=field, a=a), key)


@pytest.mark.parametrize("field, a, key", [
    ("times", "1e300", "interaction.times.A[0]"),
    ("frequencies", "1e-300", "interaction.frequencies.A[0]"),
    ("frequencies", "1e13", "interaction.frequencies.A[0]"),
])
def test_count(capsys, tmp_path, field, a, key):
    _refused(capsys, tmp_path, COUNT.format(field=field, a=a), key)


def test_derived_time_from_a_frequency_names_the_frequency(capsys, tmp_path):
    # c[A, 2] = 1.5e-12 is within the limit, but the time 2 / c = 1.33e12 is not.
    text = COUNT.format(field="frequencies", a="1.0").replace("[1.0, 1.0]", "[1.0, 1.5e-12]")
    line = _refused(capsys, tmp_path, text, "interaction.frequencies.A[1]")
    assert "2/c" in line


def test_not_before_in_a_schedule(capsys, tmp_path):
    model = tmp_path / "p.toml"
    model.write_text(P2.format(value="1.0", weight="1.0", work="1.0"))
    sched = tmp_path / "s.toml"
    sched.write_text('[schedule]\nM1 = [{ job = "J1", not_before = 1e308 }]\nM2 = ["J2"]\n')
    assert main(["evaluate", str(model), "--schedule", str(sched)]) == 2
    line = capsys.readouterr().err.strip()
    assert f"{sched}: schedule.M1[0].not_before: " in line and "magnitude" in line


def test_api_dataclasses_apply_the_same_limit():
    with pytest.raises(ModelError, match="weight.*magnitude"):
        Job("J", weight=1e308)
    with pytest.raises(ModelError, match="speed.*magnitude"):
        Machine("m", speed=1e-13)
    with pytest.raises(ModelError, match="value.*magnitude"):
        TaskClass("k", value=1e13)
    # no silent coercion of strings into numbers
    with pytest.raises(ModelError, match="expected a number"):
        Job("J", weight="1")
    assert TaskClass("k", value=0.0).value == 0.0  # zero is not "tiny"


@pytest.mark.filterwarnings("error")  # no RuntimeWarning (overflow) may leak
@pytest.mark.parametrize("solver", ["auto", "enumerate", "milp", "bnb"])
def test_at_the_limit_everything_is_finite_and_exact(capsys, tmp_path, solver):
    # P2, J1 (w = work = 1e12) and J2 (w = work = 1): apart, C = 1e12 and 1, so
    # Σ w C = 1e12 * 1e12 + 1 * 1 = 1e24 + 1 (= 1e24 in floats); together it is 1e24 more.
    f = tmp_path / "max.toml"
    f.write_text(P2.format(value="1e12", weight="1e12", work="1e12"))
    assert main(["solve", str(f), "--solver", solver, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["objective"] == pytest.approx(1e24) and d["best_bound"] == pytest.approx(1e24)
    assert d["status"] == "optimal"
    assert main(["gantt", str(f), "--solver", solver, "--out", str(tmp_path / "g.png")]) == 0
    assert "1e+24" in capsys.readouterr().out  # not 999999999999999983222784
    assert main(["nash", str(f), "--json"]) == 0
    json.loads(capsys.readouterr().out)


@pytest.mark.filterwarnings("error")
def test_smallest_and_largest_together():
    # Tiny speed on a uniform machine: time = work / speed = 1e-12 / 1e-12 = 1 (and the
    # heavy job 1e12 / 1 = 1e12 on the other): no overflow, no warning.
    from tavc_sched.scheduling.semantics import evaluate
    from tavc_sched.scheduling.solvers import solve

    p = problem_from_mapping({
        "machines": [{"name": "m1", "speed": 1e-12}, {"name": "m2"}],
        "jobs": [{"name": "J1", "weight": 1e12, "work": 1e12}, {"name": "J2", "work": 1e-12}],
        "interaction": {"kind": "uniform"},
    })
    r = solve(p)
    # Best: J2 on m1 (C = 1e-12/1e-12 = 1, w 1) and J1 on m2 (C = 1e12, w 1e12): 1 + 1e24.
    assert r.objective == pytest.approx(1e24) and evaluate(p, r.schedule).objective == r.objective
    assert isinstance(p, Problem)

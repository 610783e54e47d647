"""The UPMSP-TWCT benchmark's .xlsx files: read, checked cell by cell, solved, converted.

Every workbook here is built by the test (the shared instances' licence is not stated).
"""

from __future__ import annotations

import builtins
import datetime
import importlib.util
import json
import sys
from pathlib import Path

import pytest

pytest.importorskip("openpyxl")
import openpyxl  # noqa: E402

from tavc_sched._errors import ModelError  # noqa: E402
from tavc_sched.cli import main  # noqa: E402
from tavc_sched.model import load_problem  # noqa: E402
from tavc_sched.model.io import problem_to_mapping  # noqa: E402
from tavc_sched.model.upmsp import read_result, size_of, write_instance  # noqa: E402
from tavc_sched.scheduling.solvers import solve  # noqa: E402

# Two machines, three jobs. Hand-derived optimum: J3 (w 2) is cheap only on M2 (p 2) and
# J2 (w 1) only on M1 (p 2); J1 (w 3, p 4 | 6). With J1 on M1: M1 runs J2 (ratio 2/1)
# then J1? Smith's rule orders by p/w: J1 4/3 = 1.33 < J2 2/1 = 2, so J1 (C 4) then
# J2 (C 6): 3*4 + 1*6 = 18; M2 runs J3 (C 2): 2*2 = 4; total 22. The alternatives are
# larger, e.g. J1 on M2 after J3 (2/2 = 1 < 6/3 = 2): J3 C 2, J1 C 8: 4 + 24 = 28, plus
# J2 alone on M1 (C 2): 2, total 30; all on M1: 12 + 6 + 2*12 = 42 -- so 22.
WEIGHTS = [3, 1, 2]
TIMES = [[4, 2, 6], [6, 5, 2]]
OPTIMUM = 22.0


@pytest.fixture()
def instance(tmp_path: Path) -> Path:
    path = tmp_path / "2_3_TWCT_1.xlsx"
    write_instance(path, weights=WEIGHTS, times=TIMES)
    return path


def test_an_instance_reads_as_the_unrelated_problem_it_describes(instance):
    problem = load_problem(instance)
    data = problem_to_mapping(problem)
    assert [m["name"] for m in data["machines"]] == ["M1", "M2"]
    assert [(j["name"], j["weight"]) for j in data["jobs"]] == [("J1", 3.0), ("J2", 1.0), ("J3", 2.0)]
    assert data["interaction"]["kind"] == "unrelated"
    assert data["interaction"]["times"] == {"J1": [4.0, 6.0], "J2": [2.0, 5.0], "J3": [6.0, 2.0]}
    assert problem_to_mapping(load_problem(instance)) == data  # load_problem takes it too


def test_the_hand_derived_optimum_by_two_solvers(instance):
    problem = load_problem(instance)
    assert solve(problem, solver="enumerate").objective == OPTIMUM
    assert solve(problem).objective == OPTIMUM


def test_solve_validate_and_convert_from_the_command_line(instance, tmp_path, capsys):
    assert main(["solve", str(instance), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["objective"] == OPTIMUM
    assert main(["validate", str(instance), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["valid"] and report["kind"] == "problem" and len(report["jobs"]) == 3
    out = tmp_path / "model.toml"
    assert main(["convert", str(instance), "--out", str(out)]) == 0
    capsys.readouterr()
    assert problem_to_mapping(load_problem(out)) == problem_to_mapping(load_problem(instance))


def _book_with(tmp_path: Path, change) -> Path:
    path = tmp_path / "bad.xlsx"
    write_instance(path, weights=WEIGHTS, times=TIMES)
    book = openpyxl.load_workbook(path)
    change(book)
    book.save(path)
    return path


@pytest.mark.parametrize(("change", "message"), [
    (lambda b: b["Processing times"].cell(3, 3, "x"),
     r"Processing times!C3: expected a positive processing time, got 'x'"),
    (lambda b: b["Processing times"].cell(2, 2, 0),
     r"Processing times!B2: expected a positive processing time, got 0"),
    (lambda b: b["Weights"].cell(3, 2, float("nan")), r"Weights!B3: expected a positive weight"),
    (lambda b: b["Weights"].cell(4, 1, 7), r"Weights!A4: expected the job number 3, got 7"),
    (lambda b: setattr(b["Processing times"].cell(1, 4), "value", None),
     r"Processing times!B1: expected the header to number the 3 jobs"),
    (lambda b: b.remove(b["Weights"]), r"no sheet 'Weights'"),
])
def test_a_bad_cell_is_named_with_what_was_expected(tmp_path, change, message):
    path = _book_with(tmp_path, change)
    with pytest.raises(ModelError, match=message) as err:
        load_problem(path)
    assert err.value.file == str(path)


def test_a_bad_file_exits_2_with_one_line(tmp_path, capsys):
    not_a_book = tmp_path / "notes.xlsx"
    not_a_book.write_text("not a workbook")
    (tmp_path / "dir.xlsx").mkdir()
    for path, words in ((not_a_book, "not a readable .xlsx workbook"),
                        (tmp_path / "dir.xlsx", "is a directory"),
                        (tmp_path / "none.xlsx", "no such file")):
        assert main(["solve", str(path)]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_without_openpyxl_the_error_says_which_extra_to_install(instance, monkeypatch):
    real = builtins.__import__

    def no_openpyxl(name, *args, **kwargs):
        if name == "openpyxl":
            raise ModuleNotFoundError("No module named 'openpyxl'", name="openpyxl")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_openpyxl)
    with pytest.raises(ModelError, match=r"tavc-sched\[benchmarks\]"):
        load_problem(instance)


def _result(path: Path, objective, seconds, sequences) -> Path:
    book = openpyxl.Workbook()
    ws = book.active
    ws.title = "Solution Details"
    ws.append(["Objective Value", objective])
    ws.append(["Total Running Time", seconds])
    seq = book.create_sheet("Processed Jobs")
    for i, s in enumerate(sequences, start=1):
        seq.append([f"Machine {i}", s])
    book.save(path)
    return path


def test_a_result_file_reads_and_a_bad_one_is_named(tmp_path):
    good = _result(tmp_path / "2_3_result_1.xlsx", 22, 0.25, ["1, 2", "3"])
    r = read_result(good)
    assert (r.objective, r.time_s, r.sequences) == (22.0, 0.25, ((1, 2), (3,)))
    bad = _result(tmp_path / "bad.xlsx", 22, 0.25, ["1, two", "3"])
    with pytest.raises(ModelError, match=r"Processed Jobs!B1: expected a comma-separated job list"):
        read_result(bad)
    assert read_result(bad, strict=False).sequences == (None, (3,))  # the objective still read
    dated = _result(tmp_path / "dated.xlsx", 22, 0.25, [datetime.datetime(2031, 3, 15), "3"])
    with pytest.raises(ModelError, match=r"Processed Jobs!B1"):
        read_result(dated)  # a list a spreadsheet turned into a date is no job list
    no_time = _result(tmp_path / "no_time.xlsx", 22, "fast", ["1"])
    with pytest.raises(ModelError, match=r"Solution Details!B2: expected a positive time"):
        read_result(no_time, strict=False)
    assert size_of(good) == (2, 3, 1) and size_of(tmp_path / "x.xlsx") is None


def _bench():
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_upmsp.py"
    spec = importlib.util.spec_from_file_location("bench_upmsp", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_upmsp"] = module
    spec.loader.exec_module(module)
    return module


def test_the_benchmark_runner_compares_resumes_and_summarises(tmp_path, capsys):
    bench = _bench()
    instances, results = tmp_path / "instances", tmp_path / "results"
    instances.mkdir()
    results.mkdir()
    write_instance(instances / "2_3_TWCT_1.xlsx", weights=WEIGHTS, times=TIMES)
    write_instance(instances / "2_3_TWCT_2.xlsx", weights=[1, 1, 1], times=[[1, 1, 1], [2, 2, 2]])
    _result(results / "2_3_result_1.xlsx", OPTIMUM, 3.0, ["1, 2", "3"])
    out = tmp_path / "runs.csv"
    argv = [str(instances), "--results", str(results), "--time-limit", "30", "--out", str(out)]
    assert bench.main(argv) == 0
    first = capsys.readouterr().out
    rows = bench._load(out)
    assert [r["instance"] for r in rows] == ["2_3_TWCT_1.xlsx", "2_3_TWCT_2.xlsx"]
    assert rows[0]["matches_published"] == "True" and float(rows[0]["published_s"]) == 3.0
    # The second instance by hand: M1 takes all three (p 1 each): C 1, 2, 3 -> 6, or two
    # on M1 (1 + 2) and one on M2 (2): 5; so 5.
    assert float(rows[1]["objective"]) == 5.0 and rows[1]["published_objective"] == ""
    assert "2x3" in first and "2/2" in first  # the class line: both proven
    assert bench.main([*argv, "--plot", str(tmp_path / "time.png")]) == 0
    assert "0 instances to run, 2 already in" in capsys.readouterr().out
    assert (tmp_path / "time.png").stat().st_size > 0
    # Another time limit is another run: nothing of it is done yet.
    assert bench.main([*argv[:-4], "--time-limit", "20", "--out", str(out)]) == 0
    assert "2 instances to run, 0 already in" in capsys.readouterr().out
    assert len(bench._load(out)) == 4

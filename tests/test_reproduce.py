"""`tavc reproduce --quick` end to end: every check runs, the report is written, reruns resume."""

import json

import pytest

from tavc_sched.cli import main
from tavc_sched.cli.reproduce import CHECKS


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    status = main(["reproduce", "--quick", "--out", str(out), "--jobs", "2"])
    return out, status


def test_quick_reproduce_writes_a_report(quick_run):
    out, status = quick_run
    # 0: every required claim held; 1: some paper claim failed (reported, not an error).
    assert status in (0, 1)
    report = (out / "report.md").read_text()
    assert "## Summary" in report and "erratum" in report
    for name in CHECKS:
        stored = out / "checks" / name.removeprefix("check_")
        assert (stored / "result.json").exists(), name
        meta = json.loads((stored / "result.json").read_text())
        assert meta["claims"], name
        # A check that crashed is reported as a failed "the check runs" claim: none may.
        assert all(c["statement"] != "the check runs" for c in meta["claims"]), meta["notes"]
    assert (out / "data" / "summary.csv").exists()
    for line in report.splitlines():
        if line.startswith("!["):
            assert (out / line.split("](")[1].rstrip(")")).exists(), line


def test_rerun_resumes_from_stored_results(quick_run, capsys):
    out, status = quick_run
    before = {n: (out / "checks" / n.removeprefix("check_") / "result.json").read_text() for n in CHECKS}
    again = main(["reproduce", "--quick", "--out", str(out), "--jobs", "1"])
    assert again == status
    # Every check is loaded, none re-run: one "stored result" line each, files untouched.
    assert capsys.readouterr().err.count("stored result") == len(CHECKS)
    for n, text in before.items():
        assert (out / "checks" / n.removeprefix("check_") / "result.json").read_text() == text

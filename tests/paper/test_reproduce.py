"""`tavc reproduce --quick` end to end: every check runs, the report is written, reruns resume."""

import json

import pytest

from paper_checks.report import select_checks
from tavc_sched.cli import main


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    status = main(["reproduce", "--quick", "--out", str(out), "--jobs", "2"])
    return out, status


@pytest.mark.slow
def test_quick_reproduce_writes_a_report(quick_run):
    out, status = quick_run
    # 0: the report is complete, whatever the verdicts (1 only with --strict; 3 on a crash).
    assert status == 0
    report = (out / "report.md").read_text()
    assert "## Summary" in report and "erratum" in report
    # The spatial backend runs only when asked: the backends check is left out, and said so.
    assert "Not run: `backends`" in report
    assert not (out / "checks" / "backends").exists() and not (out / "trials" / "spatial").exists()
    for name in select_checks(None):
        stored = out / "checks" / name.removeprefix("check_")
        assert (stored / "result.json").exists(), name
        meta = json.loads((stored / "result.json").read_text())
        assert meta["claims"], name
        # A check that crashed is reported with verdict "error": none may.
        assert all(c["verdict"] != "error" for c in meta["claims"]), meta["notes"]
    assert (out / "data" / "summary.csv").exists()
    for line in report.splitlines():
        if line.startswith("!["):
            assert (out / line.split("](")[1].rstrip(")")).exists(), line


@pytest.mark.slow
def test_rerun_resumes_from_stored_results(quick_run, capsys):
    out, status = quick_run
    before = {n: (out / "checks" / n.removeprefix("check_") / "result.json").read_text()
              for n in select_checks(None)}
    again = main(["reproduce", "--quick", "--out", str(out), "--jobs", "1"])
    assert again == status
    # Every check is loaded, none re-run: one "stored result" line each, files untouched.
    assert capsys.readouterr().err.count("stored result") == len(before)
    for n, text in before.items():
        assert (out / "checks" / n.removeprefix("check_") / "result.json").read_text() == text


# --------------------------------------------------------------------------- exit codes, store


def _errata_only(out, *extra):
    return main(["reproduce", "--only", "errata", "--out", str(out), "--quiet", *extra])


def test_check_names_of_the_parser_are_the_reports():
    from paper_checks.cli import CHECK_NAMES
    from paper_checks.report import check_names

    assert list(CHECK_NAMES) == check_names()


def test_exit_codes_strict_and_error(tmp_path, monkeypatch, capsys):
    import paper_checks.check_errata as errata
    from paper_checks._framework import CheckResult, Claim

    assert _errata_only(tmp_path / "ok") == 0
    assert "erratum" in capsys.readouterr().out

    def failing(ctx):
        return CheckResult("errata", errata.TITLE,
                           [Claim("Eq. 1", "a required claim", "x", "y", "equal", "fail")],
                           settings=ctx.settings())

    monkeypatch.setattr(errata, "run", failing)
    assert _errata_only(tmp_path / "f", "--fresh") == 0  # complete report: 0 whatever the verdicts
    assert _errata_only(tmp_path / "f", "--fresh", "--strict") == 1

    def crashing(ctx):
        raise RuntimeError("boom")

    monkeypatch.setattr(errata, "run", crashing)
    assert _errata_only(tmp_path / "e", "--fresh") == 3
    report = (tmp_path / "e" / "report.md").read_text()
    assert "| error |" in report and "the check crashed" in report
    assert "1 error" in capsys.readouterr().out


def test_another_configuration_is_refused_unless_fresh(tmp_path, capsys):
    assert _errata_only(tmp_path) == 0
    capsys.readouterr()
    assert _errata_only(tmp_path, "--seed", "5") == 2
    err = capsys.readouterr().err
    assert "another configuration" in err and "run_seed" in err and "reproduce.json" in err
    assert _errata_only(tmp_path, "--seed", "5", "--fresh") == 0


def test_report_header_and_tally(tmp_path):
    assert _errata_only(tmp_path) == 0
    report = (tmp_path / "report.md").read_text()
    head = report.split("## Summary")[0]
    assert "tavc-sched" in head and "git commit" in head and "Python" in head
    assert "**Tally:**" in head and "What does not come out" in head
    assert "Per check: errata" in head


def test_claims_fit_a_terminal(tmp_path, capsys):
    # The claims used to print as one pandas table about 250 columns wide.
    assert main(["reproduce", "--only", "errata", "theorem1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    claims = out[: out.index("")]
    assert len(claims) > 10
    assert max(map(len, claims)) <= 100, max(claims, key=len)
    assert any(line.startswith("  erratum  ") for line in claims)


@pytest.mark.slow
def test_checks_run_in_a_worker_give_what_they_give_in_this_process(tmp_path, capsys):
    # errata and slots run in a worker beside predictions with two jobs, in this process
    # with one; their claims and tables must be the same either way.
    only = ["--only", "errata", "slots", "predictions", "--quick", "--quiet"]
    assert main(["reproduce", *only, "--out", str(tmp_path / "two"), "--jobs", "2"]) == 0
    assert main(["reproduce", *only, "--out", str(tmp_path / "one"), "--jobs", "1"]) == 0
    for name in ("errata", "slots", "predictions"):
        two, one = (json.loads((tmp_path / d / "checks" / name / "result.json").read_text())
                    for d in ("two", "one"))
        assert two["claims"] == one["claims"], name
        for table in two["tables"]:
            assert ((tmp_path / "two" / "checks" / name / f"{table}.csv").read_text()
                    == (tmp_path / "one" / "checks" / name / f"{table}.csv").read_text())


def test_a_check_that_waits_for_the_worker_runs_after_it(tmp_path, monkeypatch):
    # The baselines read Table 4's runs: run_checks must collect the worker first.
    from paper_checks import report
    from paper_checks._framework import CheckResult, Context

    order = []

    class Future:
        def __init__(self, fn, ctx, names):
            self.fn, self.ctx, self.names = fn, ctx, names

        def done(self):
            return True

        def result(self):
            order.append(("worker", tuple(self.names)))
            return [CheckResult(n, n, []) for n in self.names]

    class Pool:
        def submit(self, fn, ctx, names):
            assert ctx.jobs == 1  # the worker runs its trials in itself
            return Future(fn, ctx, names)

    def run_one(ctx, name):
        order.append(("here", name))
        return CheckResult(name, name, [])

    monkeypatch.setattr("tavc_sched.simulation.batch.runner.shared_executor", lambda jobs: Pool())
    monkeypatch.setattr(report, "_run_one", run_one)
    ctx = Context(out=tmp_path, jobs=2, quiet=True)
    names = ["check_table1", "check_table4", "check_baselines", "check_errata"]
    results = report.run_checks(ctx, names, log=lambda s: None)
    assert [r.name for r in results] == names
    assert order == [("here", "check_table1"), ("worker", ("check_table4", "check_errata")),
                     ("here", "check_baselines")]


def _fake_pool(monkeypatch, future):
    class Pool:
        def submit(self, fn, ctx, names):
            return future(names) if callable(future) else future

    pool = Pool()
    monkeypatch.setattr("tavc_sched.simulation.batch.runner.shared_executor", lambda jobs: pool)
    return pool


def test_a_lost_worker_s_checks_run_here(tmp_path, monkeypatch):
    # A check here that stops the shared pool (run_trials does on any failure) ends the
    # worker too: its checks must still be reported, not crash the reproduce.
    from concurrent.futures.process import BrokenProcessPool

    from paper_checks import report
    from paper_checks._framework import CheckResult, Context

    class Lost:
        def done(self):
            return True

        def result(self):
            raise BrokenProcessPool("a process in the pool was terminated abruptly")

    _fake_pool(monkeypatch, Lost())
    ran = []

    def run_one(ctx, name):
        ran.append(name)
        return CheckResult(name, name, [])

    monkeypatch.setattr(report, "_run_one", run_one)
    ctx = Context(out=tmp_path, jobs=2, quiet=True)
    names = ["check_table1", "check_table4", "check_errata"]
    results = report.run_checks(ctx, names, log=lambda s: None)
    assert [r.name for r in results] == names
    assert ran == ["check_table1", "check_table4", "check_errata"]


def test_a_ctrl_c_while_the_worker_is_handed_its_checks_stops_the_pool(tmp_path, monkeypatch):
    # The pool holds Ctrl-C back while it starts a worker and raises it as submit ends,
    # after the work was queued: the pool must be stopped even with no future in hand.
    from paper_checks import report
    from paper_checks._framework import Context

    def interrupted(names):
        raise KeyboardInterrupt

    pool = _fake_pool(monkeypatch, interrupted)
    stopped = []
    monkeypatch.setattr("tavc_sched.simulation.batch.runner._abandon",
                        lambda p, futures: stopped.append(p))
    ctx = Context(out=tmp_path, jobs=2, quiet=True)
    with pytest.raises(KeyboardInterrupt):
        report.run_checks(ctx, ["check_table1", "check_errata"], log=lambda s: None)
    assert stopped == [pool]


def test_only_keeps_the_other_checks_of_the_directory_and_names_the_rest(tmp_path, capsys):
    # At b0062a6 `--only tables5_6` into a directory with a full report replaced it with
    # a report of that one check and no word of the others.
    out = str(tmp_path / "r")
    assert main(["reproduce", "--quick", "--out", out, "--only", "tables5_6", "slots",
                 "--quiet"]) == 0
    assert main(["reproduce", "--quick", "--out", out, "--only", "errata", "--quiet"]) == 0
    capsys.readouterr()
    report = (tmp_path / "r" / "report.md").read_text()
    assert "From an earlier run in this directory (`--only` did not name them): " \
           "`tables5_6`, `slots`." in report
    assert "Not run (`--only` named other checks" in report and "`table1`" in report
    for title in ("Tables 5", "slot"):
        assert title.lower() in report.lower()
    summary = (tmp_path / "r" / "data" / "summary.csv").read_text()
    assert "tables5_6" in summary and "slots" in summary and "errata" in summary


@pytest.mark.slow
def test_a_resumed_report_is_byte_identical_but_for_its_times(quick_run, tmp_path):
    # At b0062a6 a rerun (every check loaded from its stored result) reordered the
    # sub-tables and printed empty cells as nan, None or nothing. Here the report of the
    # resumed run and of a fresh run with one worker equal the first but for run times.
    import re

    out, _ = quick_run
    first = (out / "report.md").read_text()
    assert main(["reproduce", "--quick", "--out", str(out), "--quiet"]) == 0
    again = (out / "report.md").read_text()
    other = tmp_path / "one-worker"
    assert main(["reproduce", "--quick", "--out", str(other), "--jobs", "1", "--quiet"]) == 0
    fresh = (other / "report.md").read_text()

    def timeless(text: str) -> list[str]:
        return [re.sub(r"\d+(\.\d+)? s\b", "T s", line) for line in text.splitlines()]

    assert timeless(again) == timeless(first)
    assert timeless(fresh) == timeless(first)
    assert "| nan |" not in first and "| None |" not in first

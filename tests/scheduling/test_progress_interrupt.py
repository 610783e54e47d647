"""Progress reports, interrupts and limits of the searching solvers and of `tavc solve`."""

import json
import signal
import subprocess
import sys

import numpy as np
import pytest
from subprocesses import checkout_env, default_sigint

from tavc_sched.cli import main
from tavc_sched.scheduling.instances import random_count_problem, random_twct_problem
from tavc_sched.scheduling.reductions import unrelated_problem
from tavc_sched.scheduling.semantics import evaluate
from tavc_sched.scheduling.solvers import STATUSES, _common, solve


def write_unrelated(path, p, w):
    """A problem file for an R||ΣwC instance (the model format of docs/model-format.md)."""
    n, m = p.shape
    lines = ['[problem]\nname = "cli_test"\n']
    lines += [f'[[machines]]\nname = "M{j + 1}"\n' for j in range(m)]
    lines += [f'[[jobs]]\nname = "J{i + 1}"\nweight = {float(w[i])!r}\n' for i in range(n)]
    lines.append('[interaction]\nkind = "unrelated"\n\n[interaction.times]')
    lines += [f"J{i + 1} = [{', '.join(repr(float(x)) for x in p[i])}]" for i in range(n)]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


@pytest.fixture
def report_at_once(monkeypatch):
    monkeypatch.setattr(_common, "PROGRESS_AFTER", 0.0)
    monkeypatch.setattr(_common, "PROGRESS_EVERY", 0.0)


def interrupting_callback(seen):
    def callback(p):
        seen.append(p)
        raise KeyboardInterrupt

    return callback


@pytest.mark.parametrize(
    "solver, prob",
    [
        ("enumerate", unrelated_problem(*[np.random.default_rng(1).integers(1, 20, s) * 1.0
                                          for s in ((14, 3), 14)])),
        ("branch_price", random_twct_problem(np.random.default_rng(0), 40, 4)),
        ("bnb", random_count_problem(np.random.default_rng(2), 7, 3)),
        ("milp", random_twct_problem(np.random.default_rng(0), 20, 4)),
    ],
)
def test_keyboard_interrupt_from_progress_stops_with_incumbent_and_bound(
    report_at_once, solver, prob
):
    seen = []
    r = solve(prob, solver, progress=interrupting_callback(seen))
    assert "interrupted" in STATUSES
    assert seen and seen[0].solver == solver and seen[0].bound <= seen[0].incumbent
    if r.status == "interrupted":  # (a search that finishes before its first check is fine)
        assert r.schedule is not None and r.best_bound <= r.objective
        assert evaluate(prob, r.schedule).objective == pytest.approx(r.objective)
        opt = solve(prob, solver).objective
        assert r.best_bound <= opt + 1e-6 <= r.objective + 1e-6
    else:
        assert solver in ("bnb", "milp") and r.status == "optimal"


def test_progress_reports_monotone_bounds_for_branch_price(report_at_once):
    seen = []
    prob = random_twct_problem(np.random.default_rng(1), 30, 4)
    r = solve(prob, "branch_price", progress=seen.append)
    assert r.status == "optimal" and seen
    assert all(s.bound <= r.objective + 1e-6 <= s.incumbent + 1e-6 for s in seen)
    assert all(s.nodes >= 0 and s.elapsed >= 0 for s in seen)


def test_cli_json_full_precision_and_text_rounding(capsys, tmp_path):
    # One machine, two jobs: (p, w) = (1, 0.1) and (1, 0.2000001): WSPT puts the second
    # first: 0.2000001 * 1 + 0.1 * 2 = 0.4000001 exactly in JSON, "0.4" in text.
    path = write_unrelated(tmp_path / "p.toml", np.array([[1.0], [1.0]]), [0.1, 0.2000001])
    assert main(["solve", path, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["objective"] == pytest.approx(0.4000001, abs=1e-12)
    assert "runtime_s" in data and "runtime" not in data and data["gap"] == 0.0
    assert main(["solve", path]) == 0
    out = capsys.readouterr().out
    assert "Σ w C = 0.4  [optimal" in out and "0.4000001" not in out
    assert "optimal over:" in out


def test_cli_time_limit_prints_bound_and_gap_not_optimal_over(capsys, tmp_path):
    rng = np.random.default_rng(0)
    p = np.repeat(rng.integers(1, 31, (20, 1)), 4, axis=1).astype(float)  # identical: hard
    path = write_unrelated(tmp_path / "p.toml", p, rng.integers(1, 101, 20))
    status = main(["solve", path, "--solver", "enumerate", "--time-limit", "0.3", "--quiet"])
    out = capsys.readouterr().out
    assert status == 0 and "[time_limit, solver enumerate, bound " in out and "gap " in out
    assert "optimal over" not in out and "not proven optimal" in out


def test_cli_sigint_prints_best_schedule_exit_130(tmp_path):
    # Identical machines defeat the enumeration's bound (docs/scheduling.md, known limit),
    # so it is still searching when the progress lines start after 2 s.
    rng = np.random.default_rng(0)
    p = np.repeat(rng.integers(1, 31, (24, 1)), 4, axis=1).astype(float)
    path = write_unrelated(tmp_path / "p.toml", p, rng.integers(1, 101, 24))
    proc = subprocess.Popen(
        [sys.executable, "-m", "tavc_sched.cli", "solve", path, "--solver", "enumerate", "--time-limit", "100"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=checkout_env(PYTHONUNBUFFERED="1"),
        preexec_fn=default_sigint,
    )
    try:
        first = proc.stderr.readline()  # blocks until the first progress line
        assert "incumbent" in first and "bound" in first and "gap" in first
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130
    assert "Traceback" not in err
    assert "[interrupted, solver enumerate, bound " in out and "gap " in out
    assert "optimal over" not in out and "machine job" in out


@pytest.mark.parametrize("solver", ["milp", "branch_price"])
def test_no_highs_banner_on_stdout(solver):
    # In a fresh process (HiGHS prints its banner from C on the first instance, past
    # Python's sys.stdout, so capsys would not see it).
    from tavc_sched.model import model_path

    path = str(model_path("teaching/classical_r.toml"))
    out = subprocess.run(
        [sys.executable, "-m", "tavc_sched.cli", "solve", path, "--solver", solver, "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        env=checkout_env(),
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("\n") == 1 and "HiGHS" not in out.stdout + out.stderr
    assert json.loads(out.stdout)["objective"] == pytest.approx(44.0)

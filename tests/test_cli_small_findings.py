"""Issue 29, the first session's small findings: output people can read without a guide.

Mixed equilibria named per player, counts in the right number, no empty parentheses,
the Gantt chart's A1, A2 explained, a readable ``Classification``, a warning on a run
too short for a traversal, and the size of a sweep said (or refused) before the work.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tavc_sched.cli import build_parser, main
from tavc_sched.model import load_problem, model_path

ROOT = Path(__file__).resolve().parents[1]


def _run(capsys, argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


# ------------------------------------------------------------- 1. mixed equilibria


def test_nash_names_each_players_mixed_strategy(capsys):
    status, out, _ = _run(capsys, ["nash", str(model_path("paper/table6.toml"))])
    assert status == 0
    assert "m1 mixes k1 1/2, k2 1/2; m2 mixes k1 1/2, k2 1/2  payoffs m1 0.375, m2 0.75" in out
    assert "k1=" not in out  # was "k1=1/2, k2=1/2; k1=1/2, k2=1/2": whose?


def test_nash_marks_a_pure_equilibrium_among_the_mixed(capsys):
    status, out, _ = _run(capsys, ["nash", str(model_path("paper/table5.toml"))])
    assert status == 0
    # was "k1=0, k2=1; k1=0, k2=1"
    assert "m1 plays k2; m2 plays k2 (a pure equilibrium)  payoffs m1 0.25, m2 0.25" in out
    assert "k1=0" not in out


def test_a_player_that_plays_purely_in_a_mixed_equilibrium_is_marked():
    from tavc_sched.games.analysis import mixed_text

    e = {"strategies": [{"a": "1/3", "b": "2/3"}, {"a": "1", "b": "0"}],
         "probabilities_by_name": [{"a": 1 / 3, "b": 2 / 3}, {"a": 1.0, "b": 0.0}],
         "payoffs": [1.0, 2.5], "pure": False}
    assert mixed_text(["r1", "r2"], e) == ("r1 mixes a 1/3, b 2/3; r2 plays a (pure)  "
                                           "payoffs r1 1, r2 2.5")


# ----------------------------------------------------------------------- 2. plurals


def test_plural():
    from tavc_sched._text import plural

    assert [plural(n, "node") for n in (0, 1, 2)] == ["0 nodes", "1 node", "2 nodes"]
    assert plural(1, "worker") == "1 worker" and plural(2, "class") == "2 classes"


def test_solve_says_1_node(capsys):
    # MILP proves p2_wspt at the root: one node.
    status, out, _ = _run(capsys, ["solve", str(model_path("teaching/p2_wspt.toml")),
                                   "--solver", "milp", "--quiet"])
    assert status == 0
    assert "1 node," in out and "1 nodes" not in out


def test_simulate_says_1_trial(capsys):
    status, out, _ = _run(capsys, ["simulate", str(model_path("scenarios/base.toml")),
                                   "--hours", "0.05", "--quiet"])
    assert status == 0
    assert "base: 1 trial, queueing backend" in out and "trial(s)" not in out


#: Counts printed with a plural noun straight after them: "{n} nodes" reads "1 nodes".
_COUNT_THEN_PLURAL = re.compile(
    r"\{[^{}]*\}\s+(?:trial|point|worker|node|machine|job|class|claim|run|robot|player|"
    r"profile|station|circuit|seed set)e?s\b")


@pytest.mark.parametrize("path", sorted((ROOT / "tavc_sched" / "cli").glob("*.py"))
                         + [ROOT / "paper_checks" / "cli.py",
                            ROOT / "tavc_sched" / "games" / "analysis.py",
                            ROOT / "tavc_sched" / "simulation" / "analysis" / "equilibria.py"],
                         ids=lambda p: p.name)
def test_the_cli_prints_counts_through_the_plural_helper(path):
    text = path.read_text(encoding="utf-8")
    # A rate ("{x:.2f} trials/s"), a large constant (MAX_ROBOTS), a label before its
    # number ("gap {gap}  nodes {p.nodes}") and a class name ("{fast} robots") are no
    # counts before their noun.
    found = [m.group(0) for m in _COUNT_THEN_PLURAL.finditer(text)
             if text[m.end():m.end() + 2] != "/s" and "MAX_" not in m.group(0)
             and m.group(0) not in ("{gap}  nodes", "{missing[0][0]} robots")]
    assert found == [], f"{path.name}: use tavc_sched._text.plural for {found}"


# ------------------------------------------------------------ 3. no empty parentheses


def test_an_experiment_without_a_paper_reference_prints_no_empty_parentheses():
    from types import SimpleNamespace

    from tavc_sched._text import titled

    assert titled("My study", "") == "My study"
    assert titled("My study", None) == "My study"
    assert titled("Base", "Table 1") == "Base (Table 1)"
    # The experiment text's head line goes through it.
    from tavc_sched.cli import simulation

    spec = SimpleNamespace(title="My study", paper="")
    assert simulation._head(spec, trials=1, backend="queueing", runtime_s=0.1) == (
        "My study; 1 trial per run, queueing backend, 0.1 s")


# ---------------------------------------------------------------------- 4. gantt A1, A2


def test_gantt_help_says_what_a1_a2_are():
    from tavc_sched.cli import scheduling
    from tavc_sched.scheduling import gantt

    text = " ".join(build_parser("gantt")._subparsers._group_actions[0]
                    .choices["gantt"].format_help().split())
    assert "A1, A2, ...: the allocation slices" in text
    assert scheduling.SLICES_EXPLAINED == gantt.SLICES_EXPLAINED


def test_gantt_figure_explains_and_lists_the_slices():
    from tavc_sched.scheduling import evaluate, solve

    problem = load_problem(model_path("teaching/idling.toml"))
    fig = evaluate(problem, solve(problem, solver="bnb").schedule).figure()
    texts = [t.get_text() for t in fig.texts]
    assert any("A1, A2, ...: the allocation slices" in t for t in texts)
    assert any("A1 [0, 1): m1 a, m2 ∅;  A2 [1, 2): m1 ∅, m2 b" in t for t in texts)


# ------------------------------------------------------------------ 5. Classification


def test_classification_prints_for_people():
    from tavc_sched.scheduling.classify import classify

    text = str(classify(load_problem(model_path("teaching/idling.toml"))))
    assert not text.startswith("Classification(")
    assert text.splitlines()[0] == "R_ID2||ΣCj  (m = 2 machines, n = 2 jobs)"
    assert "complexity: " in text and "references: " in text


def test_example_03_prints_no_repr(tmp_path, checkout_env):
    done = subprocess.run([sys.executable, str(ROOT / "examples" /
                                               "03_scheduling_under_interference.py")],
                          cwd=tmp_path, env=checkout_env(MPLBACKEND="Agg"), capture_output=True,
                          text=True, timeout=300, check=True)
    assert "Classification(" not in done.stdout and "complexity: " in done.stdout


# ------------------------------------------------------------ 6. a run too short to say


def test_simulate_warns_when_no_traversal_can_complete(capsys):
    status, out, err = _run(capsys, ["simulate", str(model_path("scenarios/base.toml")),
                                     "--hours", "1e-9", "--quiet"])
    assert status == 0 and "traversals per trial: 0" in out
    assert "warning: a trial of 1e-09 h is shorter than one traversal of base" in err
    assert "4.53 m from source to sink at 0.25 m/s" in err


def test_simulate_warns_about_trials_without_a_traversal(capsys):
    # 0.006 h = 21.6 s: longer than the geometric bound (18.1 s), too short for a delivery.
    status, _, err = _run(capsys, ["simulate", str(model_path("scenarios/base.toml")),
                                   "--hours", "0.006", "--trials", "2", "--jobs", "1",
                                   "--quiet"])
    assert status == 0
    assert "trials (0.006 h each) that completed no traversal: base 2 of 2" in err


def test_experiment_warns_when_no_traversal_can_complete(capsys):
    status, _, err = _run(capsys, ["experiment", "base", "--hours", "1e-9", "--trials", "2",
                                   "--jobs", "1", "--quiet"])
    assert status == 0
    assert "tavc experiment: warning: a trial of 1e-09 h is shorter than one traversal" in err


def test_a_normal_run_has_no_warning(capsys):
    status, _, err = _run(capsys, ["simulate", str(model_path("scenarios/base.toml")),
                                   "--hours", "0.5", "--quiet"])
    assert status == 0 and "warning" not in err


# ------------------------------------------------------------- 8. the size of a sweep


def _big_sweep(tmp_path: Path, values: int = 10, axes: int = 5, trials: int = 2) -> Path:
    base = model_path("scenarios/paper_base.toml")
    keys = ["learner.epsilon", "learner.gamma", "learner.alpha", "circuits.high.value",
            "circuits.low.value"][:axes]
    grid = "\n".join(f'"{k}" = [{", ".join(str(0.01 * (i + 1)) for i in range(values))}]'
                     for k in keys)
    path = tmp_path / "big.toml"
    path.write_text(f'[sweep]\nname = "big"\nbase = "{base}"\ntrials = {trials}\n'
                    f"hours = 1.0\n\n[grid]\n{grid}\n", encoding="utf-8")
    return path


def test_the_size_is_estimated_from_the_axes_without_building_points(tmp_path, monkeypatch):
    from tavc_sched.sweeps import spec

    def no_points(*args, **kwargs):
        raise AssertionError("a point was built")

    monkeypatch.setattr(spec, "_point", no_points)
    size = spec.estimate_size(_big_sweep(tmp_path))
    assert (size.points, size.trials, size.runs, size.total) == (100_000, 2, 1, 200_000)
    chains = spec.estimate_size(model_path("sweeps/vacancy_chains.toml"))
    assert (chains.points, chains.trials, chains.runs) == (240, 20, 6)


def test_sweep_refuses_past_the_limit_before_building_a_point(tmp_path, capsys, monkeypatch):
    from tavc_sched.sweeps import spec

    monkeypatch.setattr(spec, "_point", lambda *a, **k: (_ for _ in ()).throw(
        AssertionError("a point was built")))
    status, out, err = _run(capsys, ["sweep", str(_big_sweep(tmp_path)),
                                     "--out", str(tmp_path / "store")])
    assert status == 2 and out == ""
    assert ("100,000 points x 2 trials = 200,000 trials, more than the limit of 100,000; "
            "run it with --max-trials 200000") in err
    assert not (tmp_path / "store").exists()


def test_sweep_warns_past_the_smaller_limit(tmp_path, capsys, monkeypatch):
    from tavc_sched.cli import sweeps

    path = _big_sweep(tmp_path, values=4, axes=2, trials=5)  # 16 points x 5 trials
    args = build_parser("sweep").parse_args(["sweep", str(path)])
    assert sweeps._checked_size(args).total == 80
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sweeps, "WARN_TRIALS", 50)
    sweeps._checked_size(args)
    assert ("tavc sweep: warning: " + str(path) + " is 16 points x 5 trials = 80 trials"
            in capsys.readouterr().err)


def test_validate_prints_the_size(capsys):
    status, out, _ = _run(capsys, ["validate", str(model_path("sweeps/vacancy_chains.toml"))])
    assert status == 0 and "240 points x 20 trials x 6 runs = 28,800 trials" in out


def test_validate_says_the_size_before_building_a_large_sweep(tmp_path, capsys, monkeypatch):
    from tavc_sched.sweeps import spec

    def stop(*args, **kwargs):
        raise KeyboardInterrupt  # what the size line must come before

    monkeypatch.setattr(spec, "load_sweep", stop)
    with pytest.raises(KeyboardInterrupt):
        from tavc_sched.cli.model import _sweep_summary

        _sweep_summary(str(_big_sweep(tmp_path, values=10, axes=3)))
    assert "1,000 points x 2 trials = 2,000 trials; building" in capsys.readouterr().err

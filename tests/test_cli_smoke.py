"""Every subcommand on every shipped model file of a kind it accepts: exit 0.

This is the test that would have caught ``tavc nash models/paper/table5.toml`` exiting 3:
the README showed ``nash`` only with ``--payoff cost`` and the unit tests went through
the API, so no test ran the command as a new user does, with its default flags, on the
paper's own files.

Flags: every command runs with its defaults and any required output path. The only
other flags are size flags (``--trials``, ``--hours``, ``--max-robots``) on the commands
whose defaults run the paper's full experiments (minutes each); they change how long a
run is, not which code paths it takes. ``reproduce`` runs with its defaults in full.

Which files a command accepts is decided from the file itself (its kind, whether it
has jobs, whether its interaction is count-based), not from a list kept by hand, so a
new model file joins the matrix by being shipped.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tavc_sched.cli import main
from tavc_sched.model import load_problem
from tavc_sched.model.kinds import file_kind
from tavc_sched.simulation.analysis.equilibria import MAX_STATES, count_states
from tavc_sched.simulation.experiments.running import experiment_names
from tavc_sched.simulation.scenario import load_scenario

MODELS = Path(__file__).resolve().parents[1] / "models"
#: Every shipped model file: TOML, and the UPMSP-TWCT workbooks (.xlsx, problems; read
#: with openpyxl, the test extra's).
FILES = sorted([*MODELS.rglob("*.toml"), *MODELS.rglob("*.xlsx")])
KIND = {f: file_kind(f) for f in FILES}


def _rel(path: Path) -> str:
    return str(path.relative_to(MODELS))


def _of_kind(*kinds: str) -> list[Path]:
    return [f for f in FILES if KIND[f] in kinds]


PROBLEMS = _of_kind("problem")
LOADED = {f: load_problem(f) for f in PROBLEMS}
SCHEDULES = [f for f in PROBLEMS if LOADED[f].n > 0]          # problems with jobs to schedule
COUNT_BASED = [f for f in PROBLEMS if LOADED[f].interaction.kind == "count"]
SCENARIOS = _of_kind("scenario")
NETWORKS = _of_kind("network")
SWEEPS = _of_kind("sweep")
EXPERIMENT_FILES = _of_kind("experiment")


def _run(argv: list[str], capsys) -> None:
    status = main(argv)
    out, err = capsys.readouterr()
    assert status == 0, f"tavc {' '.join(argv)} exited {status}:\n{err[-2000:]}"
    assert "Traceback" not in err and "internal error" not in err, err[-2000:]


def test_the_matrix_covers_every_shipped_file():
    # Every file is read by at least one command besides validate; kinds are not empty.
    covered = set(PROBLEMS) | set(SCENARIOS) | set(NETWORKS) | set(SWEEPS) | set(
        _of_kind("parameters")) | set(EXPERIMENT_FILES)
    assert covered == set(FILES)
    assert SCHEDULES and COUNT_BASED and SCENARIOS and NETWORKS and SWEEPS and EXPERIMENT_FILES


def test_the_matrix_has_the_shipped_workbook():
    # models/benchmarks/upmsp_4_8_example.xlsx (the README's `tavc convert` line) is a
    # problem with jobs, so validate, convert, classify, nash, solve, gantt and evaluate
    # run on it above.
    xlsx = [f for f in FILES if f.suffix == ".xlsx"]
    assert xlsx and all(f in SCHEDULES for f in xlsx)


@pytest.mark.parametrize("path", FILES, ids=_rel)
def test_validate(path, capsys):
    _run(["validate", str(path)], capsys)


@pytest.mark.parametrize("path", PROBLEMS, ids=_rel)
def test_convert(path, tmp_path, capsys):
    from tavc_sched.model.io import problem_to_mapping

    out = tmp_path / "model.toml"
    _run(["convert", str(path), "--out", str(out)], capsys)
    # The written model is the same problem (the round trip of a shipped file).
    assert problem_to_mapping(load_problem(out)) == problem_to_mapping(LOADED[path])


@pytest.mark.parametrize("command", ["classify", "nash"])
@pytest.mark.parametrize("path", PROBLEMS, ids=_rel)
def test_problem_commands(command, path, capsys):
    _run([command, str(path)], capsys)


@pytest.mark.parametrize("path", PROBLEMS, ids=_rel)
def test_response_graph(path, tmp_path, capsys):
    _run(["response-graph", str(path), "--out", str(tmp_path / "g.png")], capsys)
    assert (tmp_path / "g.png").stat().st_size > 0


@pytest.mark.parametrize("path", PROBLEMS, ids=_rel)
def test_design_rewards(path, capsys):
    problem = LOADED[path]
    target = ",".join([problem.classes[0].name] * problem.m)   # every machine on class 1
    _run(["design-rewards", str(path), "--target", target], capsys)


@pytest.mark.parametrize("path", COUNT_BASED, ids=_rel)
def test_slots(path, capsys):
    _run(["slots", str(path), "--robots", str(LOADED[path].m)], capsys)


@pytest.mark.parametrize("path", SCHEDULES, ids=_rel)
def test_solve_gantt_evaluate(path, tmp_path, capsys):
    schedule = tmp_path / "schedule.toml"
    _run(["solve", str(path), "--write-schedule", str(schedule)], capsys)
    _run(["gantt", str(path), "--out", str(tmp_path / "gantt.png")], capsys)
    _run(["evaluate", str(path), "--schedule", str(schedule)], capsys)


@pytest.mark.parametrize("path", SCENARIOS + NETWORKS, ids=_rel)
def test_mva(path, capsys):
    _run(["mva", str(path)], capsys)


@pytest.mark.parametrize("path", SCENARIOS, ids=_rel)
def test_simulate(path, capsys):
    _run(["simulate", str(path), "--trials", "2", "--hours", "0.1"], capsys)


#: Scenarios whose allocation states ``tavc equilibria`` simulates one by one: all but
#: those with too many (spatial_large: 100 robots on 12 circuits), decided from the file.
EQUILIBRIA_SCENARIOS = [f for f in SCENARIOS if count_states(load_scenario(f)) <= MAX_STATES]


@pytest.mark.parametrize("path", EQUILIBRIA_SCENARIOS, ids=_rel)
def test_equilibria(path, capsys):
    _run(["equilibria", str(path), "--trials", "2", "--hours", "0.2"], capsys)


@pytest.mark.parametrize("path", SCENARIOS, ids=_rel)
def test_render(path, tmp_path, capsys):
    _run(["render", str(path), "--out", str(tmp_path / "arena.png")], capsys)


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=_rel)
def test_calibrate(path, capsys):
    _run(["calibrate", str(path), "--hours", "0.5", "--trials", "1", "--max-robots", "2"],
         capsys)


@pytest.mark.parametrize("name", experiment_names())
def test_experiment(name, capsys):
    _run(["experiment", name, "--trials", "2", "--hours", "0.2"], capsys)


def test_experiment_replicate(capsys):
    # --replicate K: the replication probability per claim (size flags keep it short).
    _run(["experiment", "vacancy", "--trials", "3", "--hours", "2", "--replicate", "2"], capsys)


@pytest.mark.parametrize("path", EXPERIMENT_FILES, ids=_rel)
def test_experiment_file(path, capsys):
    _run(["experiment", str(path), "--trials", "2", "--hours", "0.2"], capsys)


@pytest.mark.slow
@pytest.mark.parametrize("path", SWEEPS, ids=_rel)
def test_sweep_and_results(path, tmp_path, capsys):
    store = tmp_path / "store"
    _run(["sweep", str(path), "--out", str(store), "--trials", "2", "--quiet"], capsys)
    _run(["results", str(store)], capsys)


@pytest.mark.slow
def test_reproduce(tmp_path, capsys):
    _run(["reproduce", "--out", str(tmp_path / "report"), "--quiet"], capsys)

"""Bad input gets exit status 2 and an error naming the file, key or option: directories
given as files, bytes that are not UTF-8, unwritable outputs, out-of-range options."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from tavc_sched.cli import main
from tavc_sched.model import model_path

TABLE5 = str(model_path("paper/table5.toml"))
CIRCUITS = str(model_path("teaching/circuits_cn.toml"))
SCENARIO = str(model_path("scenarios/base.toml"))
SPATIAL = str(model_path("scenarios/spatial_base.toml"))
NETWORK = str(model_path("networks/two_queues.toml"))
SWEEP = str(model_path("sweeps/discount_grid.toml"))


def _run(capsys, argv: list[str]) -> tuple[int, str]:
    status = main(argv)
    captured = capsys.readouterr()
    return status, captured.err


def _error_line(err: str) -> str:
    """The last stderr line (argparse prints usage first), which must be the error."""
    lines = err.strip().splitlines()
    assert lines, "no error message"
    assert "Traceback" not in err
    return lines[-1]


# ------------------------------------------------------------------ a directory as a file

DIRECTORY_CASES = {
    "validate": lambda d: ["validate", d],
    "validate --json": lambda d: ["validate", d, "--json"],
    "nash": lambda d: ["nash", d],
    "slots": lambda d: ["slots", d, "--robots", "2"],
    "design-rewards": lambda d: ["design-rewards", d, "--target", "1:1"],
    "mva": lambda d: ["mva", d],
    "simulate": lambda d: ["simulate", d, "--trials", "1", "--hours", "0.01", "--jobs", "1"],
    "sweep": lambda d: ["sweep", d, "--out", os.path.join(d, "..", "store")],
    "render": lambda d: ["render", d, "--out", os.path.join(d, "..", "x.png")],
    "calibrate": lambda d: ["calibrate", d],
    "evaluate --schedule": lambda d: ["evaluate", str(model_path("teaching/idling.toml")),
                                      "--schedule", d],
}


@pytest.mark.parametrize("case", sorted(DIRECTORY_CASES))
def test_a_directory_given_as_a_file_is_exit_2_naming_it(case, capsys, tmp_path):
    d = tmp_path / "models.toml"
    d.mkdir()
    status, err = _run(capsys, DIRECTORY_CASES[case](str(d)))
    assert status == 2
    line = _error_line(err)
    assert str(d) in line and ("directory" in line or "no such" in line), line


# ------------------------------------------------------------------ bytes that are not UTF-8


@pytest.mark.parametrize("kind,source,argv", [
    ("problem", TABLE5, ["validate"]),
    ("scenario", SCENARIO, ["validate"]),
    ("scenario", SCENARIO, ["mva"]),
    ("network", NETWORK, ["mva"]),
    ("network", NETWORK, ["validate"]),
    ("sweep", SWEEP, ["validate"]),
    ("sweep", SWEEP, ["sweep"]),
])
def test_non_utf8_bytes_are_exit_2_naming_the_file(kind, source, argv, capsys, tmp_path):
    path = tmp_path / f"{kind}.toml"
    # A Latin-1 "é" in a comment: a common way a file stops being UTF-8.
    path.write_bytes(b"# r\xe9sum\xe9\n" + open(source, "rb").read())
    status, err = _run(capsys, [*argv, str(path)])
    assert status == 2
    line = _error_line(err)
    assert str(path) in line and "UTF-8" in line and "0xe9" in line


def test_a_sweep_whose_base_scenario_is_not_utf8_names_the_base(capsys, tmp_path):
    base = tmp_path / "base.toml"
    shutil.copy(SCENARIO, tmp_path / "scenario.toml")
    base.write_bytes(b"# \xff\n" + open(model_path("scenarios/paper_base.toml"), "rb").read())
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('[sweep]\nbase = "base.toml"\nhours = 0.1\n[grid]\n"learner.epsilon" = [0.1]\n')
    status, err = _run(capsys, ["validate", str(sweep)])
    assert status == 2 and "base.toml" in _error_line(err) and "UTF-8" in _error_line(err)


# ------------------------------------------------------------------ outputs


@pytest.mark.parametrize("argv", [
    ["response-graph", TABLE5, "--out", "{d}/graph.txt"],
    ["render", SPATIAL, "--out", "{d}/arena.txt"],
])
def test_an_image_extension_matplotlib_does_not_write_is_refused(argv, capsys, tmp_path):
    argv = [a.format(d=tmp_path) for a in argv]
    status, err = _run(capsys, argv)
    assert status == 2
    line = _error_line(err)
    assert "--out" in line and ".txt" in line and ".png" in line
    assert not list(tmp_path.iterdir())  # refused before any work


def test_image_extensions_are_ones_matplotlib_writes():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from tavc_sched.cli._args import IMAGE_EXTENSIONS

    # Newer matplotlib also writes gif and avif (through pillow); the list is what 3.8 on
    # writes, so a name it accepts never fails at the end of a run.
    assert set(IMAGE_EXTENSIONS) <= set(FigureCanvasAgg.get_supported_filetypes())
    assert {"png", "pdf", "svg"} <= set(IMAGE_EXTENSIONS)


@pytest.mark.parametrize("argv", [
    ["sweep", SWEEP, "--out", "{f}"],
    ["simulate", SCENARIO, "--trials", "1", "--hours", "0.01", "--jobs", "1", "--out", "{f}"],
    ["results", "{d}", "--out", "{f}"],
])
def test_out_naming_an_existing_file_where_a_directory_is_expected(argv, capsys, tmp_path):
    f = tmp_path / "taken"
    f.write_text("not a directory")
    argv = [a.format(f=f, d=tmp_path) for a in argv]
    status, err = _run(capsys, argv)
    assert status == 2
    assert f"cannot write {f}: it is an existing file, expected a directory" in _error_line(err)


@pytest.mark.parametrize("argv", [
    ["calibrate", SPATIAL, "--out", "{d}/missing/model.toml"],
    ["response-graph", TABLE5, "--out", "{d}/missing/graph.png"],
    ["render", SPATIAL, "--out", "{d}/missing/arena.png"],
])
def test_out_in_a_missing_directory_says_cannot_write(argv, capsys, tmp_path):
    argv = [a.format(d=tmp_path) for a in argv]
    status, err = _run(capsys, argv)
    assert status == 2
    line = _error_line(err)
    assert f"cannot write {tmp_path}/missing/" in line and "does not exist" in line


def test_out_directory_below_a_file_says_cannot_write(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    status, err = _run(capsys, ["sweep", SWEEP, "--out", str(f / "store")])
    assert status == 2 and f"cannot write {f}/store: {f} is a file" in _error_line(err)


@pytest.fixture
def unwritable(tmp_path):
    """A directory nobody may write into, root included (CI runs as root): immutable
    (``chattr +i``) where the file system allows it, else read-only by its mode for a
    user that is not root; otherwise the test skips, saying why."""
    ro = tmp_path / "ro"
    ro.mkdir()
    chattr = shutil.which("chattr")
    if chattr and subprocess.run([chattr, "+i", str(ro)], capture_output=True).returncode == 0:
        try:
            yield ro
        finally:
            subprocess.run([chattr, "-i", str(ro)], check=True)
        return
    if os.name != "posix" or os.geteuid() == 0:
        pytest.skip("root may write anywhere and chattr +i is not available here")
    ro.chmod(0o500)
    try:
        yield ro
    finally:
        ro.chmod(0o700)


def test_out_in_an_unwritable_directory_says_cannot_write(capsys, unwritable):
    status, err = _run(capsys, ["response-graph", TABLE5, "--out", str(unwritable / "g.png")])
    line = _error_line(err)
    assert status == 2 and str(unwritable / "g.png") in line
    assert "permission denied" in line.lower() or "not permitted" in line.lower()
    status, err = _run(capsys, ["sweep", SWEEP, "--out", str(unwritable / "store")])
    assert status == 2 and "not writable" in _error_line(err)


def test_render_gif_needs_a_gif_name(capsys, tmp_path):
    status, err = _run(capsys, ["render", SPATIAL, "--out", str(tmp_path / "a.png"), "--gif"])
    assert status == 2 and "--out" in _error_line(err) and ".gif" in _error_line(err)


# ------------------------------------------------------------------ options


@pytest.mark.parametrize("argv", [
    ["simulate", SCENARIO, "--seed", "-1"],
    ["render", SPATIAL, "--out", "x.png", "--seed", "-1"],
    ["calibrate", SPATIAL, "--seed", "-1"],
])
def test_seeds_are_non_negative_integers(argv, capsys):
    status, err = _run(capsys, argv)
    assert status == 2
    assert "argument --seed: expected a non-negative integer seed, got '-1'" in _error_line(err)


@pytest.mark.parametrize("value", ["-1", "nan", "inf", "x"])
def test_nash_epsilon_must_be_finite_and_non_negative(value, capsys):
    status, err = _run(capsys, ["nash", TABLE5, "--epsilon", value])
    assert status == 2
    assert f"argument --epsilon: expected a finite number >= 0, got '{value}'" in _error_line(err)


@pytest.mark.parametrize("argv", [
    ["simulate", SCENARIO, "--jobs", "{v}"],
    ["experiment", "list", "--jobs", "{v}"],
    ["reproduce", "--jobs", "{v}"],
    ["sweep", SWEEP, "--local", "{v}"],
])
@pytest.mark.parametrize("value", ["0", "-2"])
def test_jobs_is_a_positive_integer_everywhere(argv, value, capsys):
    status, err = _run(capsys, [a.format(v=value) for a in argv])
    assert status == 2
    line = _error_line(err)
    assert "expected a positive integer number of worker processes" in line and f"'{value}'" in line


def test_jobs_help_states_the_rule(capsys):
    from tavc_sched.cli import build_parser

    for cmd in ("simulate", "experiment", "reproduce"):
        text = build_parser(cmd)._subparsers._group_actions[0].choices[cmd].format_help()
        assert "positive integer" in " ".join(text.split())


def test_render_seconds_are_reported_in_seconds(capsys):
    status, err = _run(capsys, ["render", SPATIAL, "--out", "x.png", "--seconds", "-5"])
    assert status == 2
    assert _error_line(err).endswith("argument --seconds: expected a positive number of seconds, got -5 s")


@pytest.mark.parametrize("argv", [
    ["simulate", SCENARIO, "--trials", "abc"],
    ["sweep", SWEEP, "--trials", "abc"],
    ["calibrate", SPATIAL, "--trials", "abc"],
    ["slots", CIRCUITS, "--robots", "abc"],
])
def test_a_bad_integer_names_no_internal_function(argv, capsys):
    status, err = _run(capsys, argv)
    assert status == 2
    line = _error_line(err)
    assert "expected a positive integer, got 'abc'" in line and "_positive" not in err


def test_slots_says_where_its_robot_limit_comes_from(capsys):
    status, err = _run(capsys, ["slots", CIRCUITS, "--robots", "100"])
    assert status == 2
    line = _error_line(err)
    # circuits_cn.toml has 6 [[machines]]: its frequencies cover n = 1..6
    assert CIRCUITS in line and "n = 1..6" in line and "6 machines" in line and "[[machines]]" in line


def test_slots_remove_an_unknown_class_names_the_option(capsys):
    status, err = _run(capsys, ["slots", CIRCUITS, "--robots", "6", "--remove", "medium"])
    assert status == 2 and "--remove" in _error_line(err) and "'medium'" in _error_line(err)


def test_a_scenario_without_robots_is_refused(capsys, tmp_path):
    path = tmp_path / "empty.toml"
    text = open(SCENARIO).read()
    path.write_text(f'extends = "{model_path("scenarios/paper_base.toml")}"\n'
                    + text.split("\n", 1)[1].replace("extends", "#") + "\n[robots]\ncount = 0\nspeed = 0.25\n")
    status, err = _run(capsys, ["validate", str(path)])
    assert status == 2
    assert _error_line(err).endswith(f"{path}: robots.count: expected at least one robot, got 0")


def test_slots_on_a_problem_that_is_not_count_based_names_the_file(capsys):
    status, err = _run(capsys, ["slots", TABLE5, "--robots", "2"])
    assert status == 2
    assert _error_line(err).endswith(f"{TABLE5}: interaction.kind: slot values need a "
                                     "count-based problem (interaction kind 'count'), got 'table'")


def test_nash_idle_with_cost_payoffs_names_the_options(capsys):
    status, err = _run(capsys, ["nash", str(model_path("teaching/idling.toml")), "--payoff",
                                "cost", "--idle"])
    assert status == 2 and "--idle" in _error_line(err) and "--payoff reward" in _error_line(err)


@pytest.mark.parametrize("argv,words", [
    # one class, 10^9 customers: the exact recursion would take hours; refused at once
    (["mva", NETWORK, "-n", "1000000000"], "1,000,000,001 population vectors"),
    (["mva", NETWORK, "-n", "10", "10"], "population needs 1 entries"),
    (["mva", SCENARIO, "-n", "100000"], "at most 10,000 robots per circuit"),
])
def test_mva_refuses_too_large_or_inconsistent_populations(argv, words, capsys, monkeypatch):
    from tavc_sched.simulation.theory import mva as mva_module

    def never(*args, **kwargs):
        raise AssertionError("the exact recursion started")

    # Refused up front: the recursion is never entered (the work done, not the clock).
    monkeypatch.setattr(mva_module, "_exact", never)
    status, err = _run(capsys, argv)
    assert status == 2 and words in _error_line(err)


def test_mva_population_from_the_file_is_checked_with_its_key(capsys, tmp_path):
    path = tmp_path / "net.toml"
    text = open(NETWORK).read()
    assert "population = 3" in text
    path.write_text(text.replace("population = 3", "population = [1, 2]"))  # one class
    status, err = _run(capsys, ["mva", str(path)])
    assert status == 2 and f"{path}: network.population:" in _error_line(err)

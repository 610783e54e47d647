"""Exit statuses of ``tavc`` (0 done, 2 usage/input, 3 internal error, 130 interrupted) and
the one-line messages that go with them; the command index behind ``tavc --help``."""

from __future__ import annotations

import argparse
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest
from subprocesses import checkout_env

import tavc_sched.cli as cli
from tavc_sched.cli import EXIT_CODES, build_parser, main
from tavc_sched.model import model_path

TABLE5 = str(model_path("paper/table5.toml"))


def _tavc(*argv: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tavc_sched.cli", *argv], capture_output=True,
                          text=True, env=checkout_env(**(env or {})), timeout=120)


def test_help_lists_every_exit_code():
    out = _tavc("--help")
    assert out.returncode == 0
    assert "exit codes:" in out.stdout
    for code in (0, 1, 2, 3, 130):
        assert f"\n  {code} " in out.stdout
    # the description is plain text, not reStructuredText
    assert "The tavc command line." in out.stdout and "``" not in out.stdout


def test_success_is_0_and_usage_error_is_2(capsys):
    assert main(["validate", TABLE5]) == 0
    assert main(["validate"]) == 2          # missing FILE
    assert main(["no-such-command"]) == 2
    assert main([]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'no-such-command'" in err


def test_input_error_is_2_with_one_line_naming_the_file(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[[machines]]\nname = 'm1'\nspeed = -1\n")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tavc validate: error: {bad}: machines[0].speed: expected a positive finite "
                   "number, got -1"]


def _boom(args: argparse.Namespace) -> int:
    raise RuntimeError("wrong turn\nsecond line")


def _interrupt(args: argparse.Namespace) -> int:
    raise KeyboardInterrupt


@pytest.fixture
def broken_validate(monkeypatch):
    """``tavc validate`` whose implementation raises what the test sets."""
    model = importlib.import_module("tavc_sched.cli.model")

    def use(func):
        monkeypatch.setattr(model, "_validate", func)
        original = model.register

        def register(sub):
            original(sub)
            sub.choices["validate"].set_defaults(func=func)

        monkeypatch.setattr(model, "register", register)

    return use


def test_unexpected_exception_is_3_without_traceback(broken_validate, capsys, monkeypatch):
    monkeypatch.delenv("TAVC_DEBUG", raising=False)
    broken_validate(_boom)
    assert main(["validate", TABLE5]) == 3
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert lines[0] == "tavc validate: internal error: RuntimeError: wrong turn"
    assert "TAVC_DEBUG=1" in lines[1] and "report" in lines[1]
    assert "Traceback" not in err and len(lines) == 2


def test_tavc_debug_shows_the_traceback(broken_validate, capsys, monkeypatch):
    monkeypatch.setenv("TAVC_DEBUG", "1")
    broken_validate(_boom)
    assert main(["validate", TABLE5]) == 3
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "_boom" in err


def test_keyboard_interrupt_is_130_with_one_line(broken_validate, capsys):
    broken_validate(_interrupt)
    assert main(["validate", TABLE5]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tavc validate: interrupted")
    # validate stores nothing: it must not promise a resume (the message used to).
    assert "nothing was written" in err[0] and "rerun" not in err[0]


def test_exit_code_table_is_what_help_prints():
    text = build_parser().format_help()
    for code, meaning in EXIT_CODES.items():
        assert f"{code:<4} {meaning}" in text


def test_command_index_matches_what_the_parts_register():
    # tavc --help is printed from cli._COMMANDS without importing the parts: it must say
    # what the parts themselves register, in the same order, with the same help.
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    registered = [(c.dest, c.help) for c in sub._choices_actions]
    indexed = [(name, help_text) for name, (_, help_text) in cli.command_index().items()]
    assert registered == indexed, "update tavc_sched/cli/__init__.py _COMMANDS"
    for name, (module, _) in cli.command_index().items():
        only = build_parser(name)
        (choices,) = [a.choices for a in only._actions if isinstance(a, argparse._SubParsersAction)]
        assert name in choices, f"{name} is not registered by {module}"


def test_the_toolkit_never_imports_the_paper_checks():
    # paper_checks adds tavc reproduce through an entry point; no module of the toolkit
    # may import it (issue 19), in any form (from/import, importlib by name).
    root = Path(__file__).resolve().parents[1] / "tavc_sched"
    offenders = []
    for path in root.rglob("*.py"):
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#", 1)[0]
            if re.search(r"^\s*(from|import)\s+paper_checks\b", code) or re.search(
                    r"import_module\(\s*[\"']paper_checks", code):
                offenders.append(f"{path.relative_to(root.parent)}:{number}")
    assert offenders == []
    assert cli.command_index()["reproduce"][0] == "paper_checks.cli"


def test_readme_lists_the_exit_codes_as_help_does():
    # The README's block is the contract users read first; it must not drift from
    # EXIT_CODES (it did once: 130's text changed and the README kept the old one).
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    block = readme.split("Exit codes (also in `tavc --help`):", 1)[1].split("```")[1]
    assert block.strip().splitlines() == [f"{c:<4} {t}" for c, t in EXIT_CODES.items()]


def test_an_interrupted_command_gives_sigint_back_to_a_caller_that_goes_on(monkeypatch, capsys):
    # main() called from a script or a test: after an interrupted command the caller's
    # Ctrl-C must work again (it stayed ignored, and a later test's Ctrl-C did nothing).
    import signal

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_run", interrupted)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        assert main(["validate", TABLE5]) == 130
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)
    assert capsys.readouterr().err == "tavc validate: interrupted; nothing was written\n"

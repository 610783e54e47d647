"""The command line starts at once: building it imports no heavy library.

What is checked is which modules get imported (a fact), not how long it takes (a
machine's mood); ``benchmarks/bench_cli_start.py`` measures the time.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from subprocesses import checkout_env

from tavc_sched.model import model_path

#: Libraries that cost a tenth of a second or more each to import.
HEAVY = ("pandas", "cvxpy", "matplotlib", "numba", "dask", "distributed", "scipy", "networkx",
         "pyarrow", "highspy")


def _imported_after(code: str) -> set[str]:
    """Top-level packages in sys.modules after running ``code`` in a fresh interpreter."""
    script = (f"import sys, json\n{code}\n"
              "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True, timeout=120, env=checkout_env()).stdout
    return set(json.loads(out.strip().splitlines()[-1]))


def test_importing_the_cli_imports_nothing_heavy():
    loaded = _imported_after("import tavc_sched.cli")
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
    assert "numpy" not in loaded


def test_help_imports_nothing_heavy():
    loaded = _imported_after(
        "import contextlib, io\nfrom tavc_sched.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    assert main(['--help']) == 0")
    assert not loaded & {*HEAVY, "numpy"}, sorted(loaded & {*HEAVY, "numpy"})


def test_validate_imports_only_numpy():
    table5 = str(model_path("paper/table5.toml"))
    loaded = _imported_after(
        f"import contextlib, io\nfrom tavc_sched.cli import main\n"
        f"with contextlib.redirect_stdout(io.StringIO()):\n    assert main(['validate', {table5!r}]) == 0")
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


# Every part whose parser this toolkit's CLI hardening owns, plus simulate/experiment and
# reproduce, whose top-level imports moved into their commands. (The scheduling part's
# --solver choices import tavc_sched.scheduling, which imports pandas: owned elsewhere.)
@pytest.mark.parametrize("command", ["validate", "nash", "slots", "mva", "render", "calibrate",
                                     "sweep", "results", "simulate", "experiment", "reproduce"])
def test_building_a_commands_parser_imports_nothing_heavy(command):
    loaded = _imported_after(f"from tavc_sched.cli import build_parser\nbuild_parser({command!r})")
    assert not loaded & {*HEAVY, "numpy"}, sorted(loaded & {*HEAVY, "numpy"})


def test_spelled_out_choices_match_the_libraries():
    # The mva parser spells its methods out so as not to import numpy's MVA module. (The
    # backend names come from the library's registry itself, which the parser-building
    # tests above keep light.)
    from tavc_sched.cli.mva import METHODS as CLI_METHODS
    from tavc_sched.simulation.theory.mva import METHODS

    assert CLI_METHODS == METHODS


def test_the_benchmark_script_runs():
    out = subprocess.run([sys.executable, "benchmarks/bench_cli_start.py", "--repeat", "1"],
                         capture_output=True, text=True, timeout=120,
                         cwd=Path(__file__).resolve().parents[1], env=checkout_env()).stdout
    for label in ("python -c pass", "tavc --help", "tavc validate models/paper/table5.toml"):
        assert label in out

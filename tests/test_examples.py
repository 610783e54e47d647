"""Every teaching example runs as a script (they are jupytext percent-format notebooks)."""

import subprocess
import sys
from pathlib import Path

import pytest
from subprocesses import checkout_env

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path):
    env = checkout_env(MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip()


def test_examples_open_as_notebooks():
    jupytext = pytest.importorskip("jupytext")
    for path in EXAMPLES:
        nb = jupytext.read(path)
        kinds = {cell.cell_type for cell in nb.cells}
        assert kinds == {"markdown", "code"}, path.name

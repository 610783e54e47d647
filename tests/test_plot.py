"""The toolkit draws on Agg from the command line but leaves a notebook's backend alone
(tavc_sched._plot): switching a Jupyter kernel to Agg hid every figure of the examples
on the documentation site, and would hide a user's figures for the whole session."""

import subprocess
import sys

import pytest
from subprocesses import checkout_env

SHOW = "from tavc_sched._plot import pyplot; print(pyplot().get_backend())"


def _backend_after_pyplot(requested: str) -> str:
    done = subprocess.run([sys.executable, "-c", SHOW], env=checkout_env(MPLBACKEND=requested),
                          capture_output=True, text=True, timeout=120, check=True)
    return done.stdout.strip()


def test_a_window_backend_is_switched_to_agg():
    assert _backend_after_pyplot("TkAgg").lower() == "agg"


def test_a_file_backend_is_kept():
    assert _backend_after_pyplot("svg").lower() == "svg"


def test_the_notebook_inline_backend_is_kept():
    pytest.importorskip("matplotlib_inline")
    inline = "module://matplotlib_inline.backend_inline"
    assert _backend_after_pyplot(inline) == inline

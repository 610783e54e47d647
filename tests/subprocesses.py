"""Helpers of the tests that start a subprocess (``conftest.py`` offers them as fixtures).

A test's subprocess must import this checkout, not whatever ``tavc_sched`` is
installed, and one that must take Ctrl-C needs SIGINT at its default: a parent that
ignores it (a script's background job) would pass the ignored signal on.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

#: The checkout under test (the repository root).
REPO = Path(__file__).resolve().parents[1]


def checkout_env(**extra: str) -> dict[str, str]:
    """The environment of a test's subprocess: this checkout's ``tavc_sched`` first on
    the path (not whatever is installed), no ``TAVC_DEBUG``, plus ``extra``."""
    env = {k: v for k, v in os.environ.items() if k != "TAVC_DEBUG"}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH", ""))
                                        if p)
    return {**env, **extra}


def default_sigint() -> None:
    """``preexec_fn`` of a subprocess that must take Ctrl-C: SIGINT back to its default
    (a parent that ignores it, such as a script's background job, passes that on)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})

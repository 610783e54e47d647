"""Repository-wide pytest hooks (the docstring examples of tavc_sched run as tests)."""

from __future__ import annotations

import importlib.util

import pytest


def _has_rl_extra() -> bool:
    try:
        import gymnasium  # noqa: F401
        import pettingzoo  # noqa: F401
    except ImportError:
        return False
    return True


# tavc_sched.envs needs the rl extra (pip install ".[rl]"): without it its modules cannot
# be imported, so their docstring examples are not collected; tests/envs skips, saying why.
collect_ignore_glob = [] if _has_rl_extra() else ["tavc_sched/envs/*"]


def pytest_collection_modifyitems(config, items):
    # The Gambit back end's examples need the optional extra; skip them, saying why,
    # when it is absent (CI installs `.[test,gambit]`, so there they run).
    if importlib.util.find_spec("pygambit") is not None:
        return
    skip = pytest.mark.skip(
        reason="pygambit is not installed: the Gambit examples need pip install '.[gambit]'")
    for item in items:
        if "gambit_backend.py::" in item.nodeid:
            item.add_marker(skip)

"""Experiments: files that say what to run and what to claim, and running them.

* :mod:`.spec` -- the experiment file format (runs, controls, window, census hours,
  predicted state, claims in a closed vocabulary) and its loader;
* :mod:`.running` -- :func:`~.running.run_experiment`: the runs, their frozen twins and
  controls, the analysis and the judged claims (the old ``simulation.experiments``
  module, whose names stay importable from here);
* :mod:`.curves` -- learning curves: an experiment at several training horizons.

Examples
--------
>>> from tavc_sched.simulation.experiments.running import EXPERIMENTS
>>> EXPERIMENTS["base"].main
'base'
"""

from __future__ import annotations

import importlib
from typing import Any


def __getattr__(name: str) -> Any:
    # The names of the running module, as ``simulation.experiments`` always offered them
    # (loaded on first use: reading an experiment file needs no pandas).
    running = importlib.import_module(f"{__name__}.running")
    try:
        return getattr(running, name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None

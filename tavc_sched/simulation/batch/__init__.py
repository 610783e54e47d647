"""Running many trials: worker pools, the resumable trial store, interruption.

* :mod:`.runner` -- :func:`~.runner.run_trials`: trials of a scenario in parallel
  processes, each finished trial stored atomically, resumable;
* :mod:`._interrupt` -- Ctrl-C: one line, exit 130, workers stopped.
"""

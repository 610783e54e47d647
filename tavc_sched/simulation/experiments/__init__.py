"""Experiments: files that say what to run and what to claim, and running them.

* :mod:`.spec` -- the experiment file format (runs, controls, window, census hours,
  predicted state, claims in a closed vocabulary) and its loader;
* :mod:`.running` -- :func:`~.running.run_experiment`: the runs, their frozen twins and
  controls, the analysis and the judged claims (the old ``simulation.experiments``
  module, whose names stay importable from here);
* :mod:`.curves` -- learning curves: an experiment at several training horizons.
* :mod:`.replication` -- the replication probability: how often each claim holds on
  K independent seed sets (:func:`~.replication.replicate`).

Examples
--------
>>> from tavc_sched.simulation.experiments.running import EXPERIMENTS
>>> EXPERIMENTS["base"].main
'base'
"""

from __future__ import annotations

from tavc_sched.simulation._aliases import names_of

# The names of the running module, as the old module of this name offered them (loaded on
# first use).
__getattr__ = names_of(__name__, "running")

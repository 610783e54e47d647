"""One trial: its rules, the core that applies them, and its log.

* :mod:`.rules` -- what every backend shares about a trial: its random streams, the
  typed end state a continuation starts from, which robot a breakdown takes, the event
  texts, and how the log is built (the old ``simulation.trial`` module, whose names
  stay importable from here);
* :mod:`.core` -- :class:`~.core.TrialCore`, which drives a backend's
  :class:`~.core.Stepper` (motion and service) and owns everything else;
* :mod:`.log` -- :class:`~.log.TrialLog`, the tables and end state of a trial.

Examples
--------
>>> from tavc_sched.simulation.trial.rules import trial_streams
>>> [s.spawn_key for s in trial_streams(5)]
[(0,), (1,)]
"""

from __future__ import annotations

from tavc_sched.simulation._aliases import names_of

# The names of the rules module, as the old module of this name offered them (loaded on
# first use).
__getattr__ = names_of(__name__, "rules")

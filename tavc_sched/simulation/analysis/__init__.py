"""What trial logs say: states, performance, policies, convergence and statistics.

* :mod:`.metrics` -- allocation states over time, shares, performance, Q-tables;
* :mod:`.stats` -- the tests the claims use (paired and two-sample, modal state);
* :mod:`.policies` -- greedy policies and their census;
* :mod:`.convergence` -- when a run's allocation settles.
"""

"""Oracles and random instances for the scheduling tests.

The brute forces (``tavc_sched.scheduling.brute_force``) share no code with the solvers:
the classical one tries every assignment and every order on every machine; the
interaction one builds every schedule of the branch-and-bound class explicitly and
evaluates it with the event sweep.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from tavc_sched.scheduling.brute_force import brute_force as brute_force_class
from tavc_sched.scheduling.brute_force import brute_force_classical

__all__ = ["brute_force_class", "brute_force_classical", "SEEDS"]

#: Seeds of the random instances of the property tests (hypothesis draws them).
SEEDS = st.integers(0, 2**32 - 1)


def random_unrelated(rng: np.random.Generator, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Integer p_ij in [1, 20] and weights in [1, 5]."""
    return rng.integers(1, 21, (n, m)).astype(float), rng.integers(1, 6, n).astype(float)


#: Seeds (found by search) of :func:`branching_instance` whose root LP is fractional: with
#: its heuristics off, branch and price can only reach the optimum by branching.
BRANCHING_SEEDS = (75, 179, 189, 235, 245, 317)


def branching_instance(seed: int):
    """A small R2 or P2 instance of ``seed`` (5-8 jobs, times 1-5, weights 1-3)."""
    from tavc_sched.scheduling.reductions import identical_problem, unrelated_problem

    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 9))
    if seed % 2:
        return identical_problem(
            rng.integers(1, 6, n).astype(float), rng.integers(1, 4, n).astype(float), m=2
        )
    return unrelated_problem(rng.integers(1, 6, (n, 2)).astype(float), rng.integers(1, 4, n))

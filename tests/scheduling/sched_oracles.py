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

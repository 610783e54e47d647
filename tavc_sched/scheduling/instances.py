"""Random instances for property tests, benchmarks and teaching experiments.

Examples
--------
>>> import numpy as np
>>> p = random_count_problem(np.random.default_rng(0), 5, 3)
>>> p.interaction.kind, p.m, p.n
('count', 3, 5)

:func:`random_twct_problem` draws the classical R||ΣwC benchmark instances.
"""

from __future__ import annotations

import numpy as np

from tavc_sched.model import AllocationTable, CountBased, Job, Machine, Problem, TaskClass
from tavc_sched.model.interaction import all_class_allocations
from tavc_sched.scheduling.reductions import unrelated_problem


def random_jobs(rng: np.random.Generator, n: int, K: int, *, max_weight: int = 5,
                max_work: int = 3) -> tuple[Job, ...]:
    """``n`` jobs with integer weights in ``1..max_weight``, classes in ``0..K-1`` and
    integer work in ``1..max_work``, drawn job by job (weight, class, work)."""
    return tuple(
        Job(
            f"J{i + 1}",
            weight=float(rng.integers(1, max_weight + 1)),
            cls=int(rng.integers(K)),
            work=float(rng.integers(1, max_work + 1)),
        )
        for i in range(n)
    )


def _frame(m: int, K: int) -> dict:
    return {
        "machines": tuple(Machine(f"m{j + 1}") for j in range(m)),
        "classes": tuple(TaskClass(f"k{k + 1}") for k in range(K)),
    }


def random_count_problem(rng: np.random.Generator, n: int, m: int, K: int = 2, *,
                         base: tuple[float, float] = (1.0, 3.0),
                         growth: tuple[float, float] = (0.7, 3.0), max_weight: int = 5,
                         max_work: int = 3, name: str = "random_count") -> Problem:
    """A homogeneous sc instance (paper Eq. 7): a lone machine's unit time drawn from
    ``base``, each further machine on the class multiplying it by a factor drawn from
    ``growth`` (below 1: synergy; above 1: interference)."""
    t1 = rng.uniform(*base, K)
    factors = rng.uniform(*growth, (K, m - 1))
    times = np.concatenate([t1[:, None], t1[:, None] * np.cumprod(factors, axis=1)], axis=1)
    jobs = random_jobs(rng, n, K, max_weight=max_weight, max_work=max_work)
    return Problem(**_frame(m, K), jobs=jobs, interaction=CountBased(times), name=name)


def random_table_problem(rng: np.random.Generator, n: int, m: int, K: int = 2, *,
                         max_work: int = 2, name: str = "random_table") -> Problem:
    """A 'table' instance: arbitrary integer times 1..9 per allocation and machine, idle
    allowed, classes coupled (not sc)."""
    entries = {
        alloc: tuple(0.0 if k is None else float(rng.integers(1, 10)) for k in alloc)
        for alloc in all_class_allocations(m, K, True)
    }
    jobs = random_jobs(rng, n, K, max_work=max_work)
    return Problem(**_frame(m, K), jobs=jobs, interaction=AllocationTable(entries),
                   allow_idle=True, name=name)


def random_twct_problem(rng: np.random.Generator, n: int = 40, m: int = 4, *,
                        max_time: int = 30, max_weight: int = 100,
                        name: str = "random_twct") -> Problem:
    """A classical ``R||ΣwC`` instance of the standard UPMSP-TWCT generator: ``p_ij``
    uniform on ``1..max_time``, ``w_j`` uniform on ``1..max_weight`` (integers; times drawn
    first, as an n x m table, then the weights).

    Examples
    --------
    >>> prob = random_twct_problem(np.random.default_rng(0))
    >>> prob.m, prob.n, prob.interaction.kind
    (4, 40, 'unrelated')
    >>> p = prob.processing_matrix()
    >>> bool(p.min() >= 1 and p.max() <= 30 and prob.weights.max() <= 100)
    True
    """
    p = rng.integers(1, max_time + 1, (n, m)).astype(float)
    w = rng.integers(1, max_weight + 1, n).astype(float)
    return unrelated_problem(p, w, name=name)

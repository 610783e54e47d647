"""One way to turn a user's ``rng`` argument into a generator, used everywhere."""

from __future__ import annotations

import numpy as np

RngLike = int | np.random.SeedSequence | np.random.Generator | None


def as_generator(rng: RngLike) -> np.random.Generator:
    """Return a :class:`numpy.random.Generator` for a seed, seed sequence or generator.

    Examples
    --------
    >>> g = as_generator(7)
    >>> float(g.random()) == float(as_generator(7).random())
    True
    """
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(rng)


def as_seed_sequence(rng: int | np.random.SeedSequence | None) -> np.random.SeedSequence:
    """Return a :class:`numpy.random.SeedSequence` (for ``spawn``-ing trial streams).

    Examples
    --------
    >>> [s.entropy for s in [as_seed_sequence(3)]]
    [3]
    """
    if isinstance(rng, np.random.SeedSequence):
        return rng
    return np.random.SeedSequence(rng)


def child_seeds(seed: int | np.random.SeedSequence | None, count: int) -> list[np.random.SeedSequence]:
    """The first ``count`` children ``SeedSequence(seed).spawn(count)`` would give.

    Built explicitly from the root's entropy and spawn key (``spawn`` advances the
    parent's counter), so the same root always yields the same children and child ``i``
    does not depend on ``count``.

    Examples
    --------
    >>> [s.spawn_key for s in child_seeds(np.random.SeedSequence(4, spawn_key=(1,)), 2)]
    [(1, 0), (1, 1)]
    """
    root = as_seed_sequence(seed)
    return [
        np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, i), pool_size=root.pool_size)
        for i in range(count)
    ]


def seed_record(seed: int | np.random.SeedSequence | None) -> dict | int | None:
    """JSON-able record of a seed: ``{"entropy": str, "spawn_key": list}`` for a seed
    sequence, else the int (or ``None``).

    Examples
    --------
    >>> seed_record(np.random.SeedSequence(5, spawn_key=(2,))), seed_record(5)
    ({'entropy': '5', 'spawn_key': [2]}, 5)
    """
    if isinstance(seed, np.random.SeedSequence):
        return {"entropy": str(seed.entropy), "spawn_key": list(seed.spawn_key)}
    return seed if seed is None else int(seed)

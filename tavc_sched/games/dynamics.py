"""Perturbed best-response dynamics and stochastically stable profiles.

The model of Kandori, Mailath and Rob (1993) and Young (1993), in the form that matches
the paper's ε-greedy learners: at each step one player, chosen uniformly, revises; with
probability ``1 - ε`` it plays a best reply to the others' current strategies (uniformly
among tied best replies), with probability ``ε`` a uniformly random strategy (possibly
its current one). This is a Markov chain on pure profiles; for ``ε > 0`` it is
irreducible, so it has one stationary distribution ``π_ε``, found here exactly by a
sparse linear solve of ``π (P - I) = 0, Σ π = 1``.

As ``ε -> 0``, ``π_ε`` converges; profiles with positive limit mass are *stochastically
stable*. Each ``π_ε(s)`` is a rational function of ``ε``, so ``π_ε(s) ~ c_s ε^{r_s}``
with an integer *resistance* ``r_s`` (the number of mistakes needed to reach ``s`` in
the cheapest way, relative to the stable set). We estimate ``r_s`` from the slope of
``log π`` against ``log ε`` at small ``ε`` and round it; the stable profiles are those
with ``r_s = 0``.

For games built from circuits the distribution can be read in the paper's ``h:l``
notation: robots counted per class.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.games.game import Game, Profile, as_game
from tavc_sched.model._check import check_scalar
from tavc_sched.model.interaction import class_counts

#: Stationary masses at or below this are treated as rounding noise of the linear solve.
MASS_FLOOR = 1e-10


def transition_matrix(game: Game, epsilon: float) -> sp.csr_matrix:
    """Row-stochastic transition matrix of perturbed best-response dynamics.

    Examples
    --------
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> P = transition_matrix(g, 0.1).toarray()
    >>> P[3].round(3).tolist()   # from [k2, k2]: leave only by a mistake (ε/2 per player)
    [0.0, 0.025, 0.025, 0.95]
    """
    game = as_game(game)
    check_scalar(epsilon, "epsilon", float, min_val=0, max_val=1)
    u = game.utilities
    tol = game.tolerance
    shape = game.shape
    n = game.n_players
    N = game.n_profiles
    strides = [int(np.prod(shape[i + 1:])) for i in range(n)]
    flat = np.arange(N).reshape(shape)
    own = np.indices(shape)
    rows, cols, vals = [], [], []
    for i, s_i in enumerate(shape):
        is_best = u[i] >= u[i].max(axis=i, keepdims=True) - tol  # per (b, s_-i), broadcast on axis i
        n_best = is_best.sum(axis=i, keepdims=True)
        for b in range(s_i):
            best_b = np.broadcast_to(np.take(is_best, [b], axis=i), shape)
            prob = ((1 - epsilon) * best_b / np.broadcast_to(n_best, shape) + epsilon / s_i) / n
            rows.append(flat.ravel())
            cols.append((flat + (b - own[i]) * strides[i]).ravel())
            vals.append(prob.ravel())
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(N, N)
    )


def stationary_distribution(game: Game, epsilon: float, *, max_profiles: int = 200_000) -> np.ndarray:
    """Stationary distribution (shape ``game.shape``) of the perturbed dynamics, ``ε > 0``.

    Examples
    --------
    Table 5 with ε = 0.1: most of the time is spent in the defection [k2, k2].

    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> pi = stationary_distribution(g, 0.1)
    >>> bool(pi[1, 1] > 0.9)
    True
    """
    game = as_game(game)
    check_scalar(epsilon, "epsilon", float, min_val=0, max_val=1, include_boundaries="right")
    check_scalar(max_profiles, "max_profiles", int, min_val=1)
    if game.n_profiles > max_profiles:
        raise TooLargeError(f"{game.n_profiles} profiles exceed max_profiles={max_profiles}")
    P = transition_matrix(game, epsilon)
    N = P.shape[0]
    A = (P.T - sp.identity(N, format="csr")).tolil()
    A[N - 1, :] = np.ones(N)  # replace one (redundant) balance equation by normalisation
    rhs = np.zeros(N)
    rhs[N - 1] = 1.0
    pi = spla.spsolve(A.tocsc(), rhs)
    pi = np.clip(pi, 0.0, None)
    return (pi / pi.sum()).reshape(game.shape)


@dataclass(frozen=True)
class StochasticStability:
    """Result of :func:`stochastically_stable`."""

    stable: list[Profile]
    limit: dict[Profile, float]
    resistance: np.ndarray
    epsilons: tuple[float, ...]
    distributions: tuple[np.ndarray, ...]


def stochastically_stable(
    game: Game, epsilons: Sequence[float] = (1e-2, 1e-3, 1e-4)
) -> StochasticStability:
    """Stochastically stable profiles: the support of ``lim_{ε->0} π_ε``.

    ``resistance[s]`` is the estimated exponent ``r_s`` in ``π_ε(s) ~ c ε^{r_s}`` from the
    two smallest ``ε`` (rounded to an integer; the theory says it is one), or ``-1`` where
    ``π_ε(s)`` at one of them is below :data:`MASS_FLOOR` (too small to measure; such a
    profile is not stable).

    Examples
    --------
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> ss = stochastically_stable(g)
    >>> ss.stable, ss.resistance.tolist()
    ([(1, 1)], [[2, 1], [1, 0]])
    """
    game = as_game(game)
    if isinstance(epsilons, str | bytes) or not isinstance(epsilons, Sequence | np.ndarray):
        raise TypeError(f"epsilons must be a sequence of numbers in (0, 1], got "
                        f"{type(epsilons).__name__} {epsilons!r}")
    for idx, e in enumerate(epsilons):
        check_scalar(e, f"epsilons[{idx}]", float, min_val=0, max_val=1, include_boundaries="right")
    eps = tuple(sorted(epsilons, reverse=True))
    if len(eps) < 2:
        raise ModelError("need at least two epsilons to estimate the limit", key="epsilons")
    dists = tuple(stationary_distribution(game, e) for e in eps)
    lo, hi = dists[-1], dists[-2]
    # The sparse solve is accurate to about 1e-16 absolute: a mass below this floor is
    # rounding noise, and the slope between two noise values is arbitrary (it made a
    # profile 20 mistakes away look stable). Such profiles are not stable (a stable
    # profile keeps a positive mass as eps -> 0) and get resistance -1 (not measured).
    measured = (lo > MASS_FLOOR) & (hi > MASS_FLOOR)
    slope = np.zeros_like(lo)
    slope[measured] = (np.log(lo[measured]) - np.log(hi[measured])) / (
        np.log(eps[-1]) - np.log(eps[-2])
    )
    resistance = np.rint(slope).astype(int)
    resistance -= resistance[measured].min()
    resistance[~measured] = -1
    stable_mask = resistance == 0
    stable = [tuple(int(x) for x in r) for r in np.argwhere(stable_mask)]
    mass = lo[stable_mask]
    limit = {p: float(v) for p, v in zip(stable, mass / mass.sum(), strict=True)}
    return StochasticStability(stable, limit, resistance, eps, dists)


def count_label(game: Game, profile: Profile) -> str:
    """The paper's state notation: robots per class, e.g. ``"3:3"`` (``h:l`` for circuits).

    Without a class map, strategies with the same index count as the same class.
    """
    counts = game.class_counts(profile)
    if counts is None:
        counts = tuple(int(c) for c in class_counts(tuple(profile), max(game.shape)))
    return ":".join(str(c) for c in counts)


def by_counts(game: Game, distribution: np.ndarray) -> dict[str, float]:
    """Aggregate a distribution over profiles into the ``h:l`` count states.

    Examples
    --------
    Table 5's dilemma with ε = 0.1: each player plays its dominant k2 with probability
    1 - ε/2 = 0.95, so 0:2 has 0.95² = 0.9025, 1:1 has 2 · 0.95 · 0.05 = 0.095 and 2:0 has
    0.05² = 0.0025 (four decimals: a three-decimal rounding would sit on a tie).

    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> {k: round(v, 4) for k, v in by_counts(g, stationary_distribution(g, 0.1)).items()}
    {'2:0': 0.0025, '1:1': 0.095, '0:2': 0.9025}
    """
    game = as_game(game)
    out: dict[str, float] = defaultdict(float)
    for prof in np.ndindex(*game.shape):
        out[count_label(game, prof)] += float(distribution[prof])
    return dict(sorted(out.items(), key=lambda kv: [-int(x) for x in kv[0].split(":")]))

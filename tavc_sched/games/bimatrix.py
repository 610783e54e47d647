"""All Nash equilibria of a two-player game, exactly, degenerate games included.

Plain support enumeration solves, for each pair of equal-size supports, the system
"the opponent's support strategies earn the same" and keeps the solutions that are
probability vectors with no better pure reply. It finds every equilibrium of a
*nondegenerate* game. Games built from robots are often degenerate: identical robots
make payoffs tie, an equilibrium's support pair can have different sizes, and whole
segments of equilibria appear. Float comparisons then miss equilibria (nashpy's
``support_enumeration`` does).

So this module enumerates the vertices of the two *best-response polytopes* (the
method support enumeration approximates, von Stengel 2002, "Computing equilibria for
two-person games", Handbook of Game Theory ch. 45), in exact rational arithmetic:

* make all payoffs positive (adding a constant changes no equilibrium);
* ``P = {x >= 0 : B^T x <= 1}`` and ``Q = {y >= 0 : A y <= 1}``;
* a point of ``P`` has label ``i`` if ``x_i = 0`` and label ``m + j`` if column ``j`` is a
  best reply (``(B^T x)_j = 1``); a point of ``Q`` has label ``m + j`` if ``y_j = 0`` and
  label ``i`` if row ``i`` is a best reply;
* a vertex pair ``(x, y) != (0, 0)`` carrying all ``m + n`` labels is an *extreme*
  equilibrium after normalising ``x`` and ``y`` to sum 1.

Every equilibrium is a convex combination inside a *maximal Nash subset*: sets ``X`` of
row vertices and ``Y`` of column vertices with every pair in ``X x Y`` an equilibrium
(Winkels 1979; Audet et al. 2001). Those are the maximal bicliques of the bipartite
graph of extreme equilibria, found here with networkx; a subset with more than one
vertex on a side is a continuum of equilibria, reported as its extreme points.

A game is *degenerate* when some point of ``P`` or ``Q`` has more labels than the
dimension, i.e. some mixed strategy with ``k`` strategies in its support has more than
``k`` pure best replies. We report it because it explains ties and continua.

Payoffs are converted to :class:`fractions.Fraction` exactly (a float is a rational
number), so ties between identical robots stay ties; ``max_denominator`` rounds
instead, for payoffs that are decimal approximations of rationals.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from fractions import Fraction
from itertools import combinations
from math import comb

import networkx as nx
import numpy as np

from tavc_sched._errors import ModelError, SolverError, TooLargeError
from tavc_sched.games.game import Game, as_game
from tavc_sched.model._check import check_bool, check_scalar

Vector = tuple[Fraction, ...]


@dataclass(frozen=True)
class MixedEquilibrium:
    """A mixed Nash equilibrium: one probability vector per player (exact when rational)."""

    strategies: tuple[tuple[Fraction, ...], ...]
    payoffs: tuple[Fraction, ...]
    regret: float
    #: Strategy names per player (from the game), so results read by name; not compared.
    strategy_names: tuple[tuple[str, ...], ...] | None = field(default=None, compare=False,
                                                                repr=False)

    @property
    def by_name(self) -> list[dict[str, float]]:
        """Per player, ``{strategy name: probability}`` (floats); indices stay in ``strategies``.

        Examples
        --------
        >>> g = Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False)
        >>> all_equilibria(g).extreme[0].by_name
        [{'k1': 0.5, 'k2': 0.5}, {'k1': 0.5, 'k2': 0.5}]
        """
        names = self.strategy_names or tuple(
            tuple(f"s{k + 1}" for k in range(len(s))) for s in self.strategies)
        return [{n: float(p) for n, p in zip(ns, s, strict=True)}
                for ns, s in zip(names, self.strategies, strict=True)]

    def as_floats(self) -> list[list[float]]:
        """Probabilities as floats."""
        return [[float(p) for p in s] for s in self.strategies]

    def support(self) -> tuple[tuple[int, ...], ...]:
        """Indices played with positive probability, per player."""
        return tuple(tuple(k for k, p in enumerate(s) if p > 0) for s in self.strategies)

    def is_pure(self) -> bool:
        """Whether every player plays one strategy."""
        return all(len(s) == 1 for s in self.support())


@dataclass(frozen=True)
class NashSet:
    """A maximal Nash subset: every mix of ``row`` vertices with ``column`` vertices is an equilibrium."""

    row: tuple[Vector, ...]
    column: tuple[Vector, ...]

    @property
    def is_continuum(self) -> bool:
        """More than one equilibrium (a segment, polygon, ...)."""
        return len(self.row) > 1 or len(self.column) > 1


@dataclass(frozen=True)
class BimatrixEquilibria:
    """Result of :func:`all_equilibria`."""

    extreme: list[MixedEquilibrium]
    nash_sets: list[NashSet]
    degenerate: bool

    @property
    def has_continuum(self) -> bool:
        """Some maximal Nash subset contains infinitely many equilibria."""
        return any(s.is_continuum for s in self.nash_sets)


def _to_fraction(x: float, max_denominator: int | None) -> Fraction:
    f = Fraction(float(x))
    return f.limit_denominator(max_denominator) if max_denominator else f


def _solve(rows: list[list[Fraction]], rhs: list[Fraction]) -> list[Fraction] | None:
    """Exact Gaussian elimination; None if singular."""
    n = len(rows)
    m = [list(r) + [b] for r, b in zip(rows, rhs, strict=True)]
    for col in range(n):
        piv = next((r for r in range(col, n) if m[r][col] != 0), None)
        if piv is None:
            return None
        m[col], m[piv] = m[piv], m[col]
        inv = 1 / m[col][col]
        pivot_row = [v * inv for v in m[col]]
        m[col] = pivot_row
        for r in range(n):
            if r != col and m[r][col] != 0:
                f = m[r][col]
                m[r] = [a - f * b for a, b in zip(m[r], pivot_row, strict=True)]
    return [m[r][n] for r in range(n)]


def _vertices(
    mat: list[list[Fraction]], dim: int, own_labels: range, other_labels: range
) -> dict[Vector, frozenset[int]]:
    """Vertices of {z >= 0 : mat z <= 1} (z has ``dim`` entries) with their label sets.

    Label ``own_labels[k]`` marks ``z_k = 0``; label ``other_labels[r]`` marks row ``r``
    of ``mat`` tight.
    """
    n_rows = len(mat)
    # constraint c < dim: z_c >= 0 ; constraint dim + r: mat[r] . z <= 1
    cons = [([Fraction(int(c == k)) for k in range(dim)], Fraction(0)) for c in range(dim)]
    cons += [(list(mat[r]), Fraction(1)) for r in range(n_rows)]
    found: dict[Vector, frozenset[int]] = {}
    for basis in combinations(range(dim + n_rows), dim):
        z = _solve([cons[c][0] for c in basis], [cons[c][1] for c in basis])
        if z is None or any(v < 0 for v in z):
            continue
        key = tuple(z)
        if key in found:
            continue
        lhs = [sum((a * v for a, v in zip(mat[r], z, strict=True)), Fraction(0)) for r in range(n_rows)]
        if any(v > 1 for v in lhs):
            continue
        labels = {own_labels[k] for k in range(dim) if z[k] == 0}
        labels |= {other_labels[r] for r in range(n_rows) if lhs[r] == 1}
        found[key] = frozenset(labels)
    return found


def all_equilibria(
    game: Game, *, exact: bool | None = None, max_denominator: int | None = None,
    max_bases: int = 200_000,
) -> BimatrixEquilibria:
    """All extreme Nash equilibria and maximal Nash subsets of a two-player game.

    Parameters
    ----------
    game
        A two-player game (rewards or costs).
    exact
        ``True``: probabilities and payoffs as :class:`fractions.Fraction`, as computed;
        ``False``: the same equilibria as floats. Default (``None``): fractions when every
        payoff is an integer (the paper's tables), floats otherwise (float payoffs are
        compared as floats). The enumeration is exact either way.
    max_denominator
        Round payoffs to fractions with at most this denominator (default: exact).
    max_bases
        Refuse (:class:`TooLargeError`) when the number of candidate bases
        ``C(m+n, m) + C(m+n, n)`` exceeds this.

    Examples
    --------
    Table 6 (processing times): the only equilibrium is (1/2, 1/2) for both robots.

    >>> g = Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False)
    >>> res = all_equilibria(g)
    >>> [e.strategies for e in res.extreme]
    [((Fraction(1, 2), Fraction(1, 2)), (Fraction(1, 2), Fraction(1, 2)))]

    Two identical robots that only care about not sharing a class they both like
    equally: a degenerate game with a segment of equilibria.

    >>> g = Game.from_bimatrix([[1, 1], [1, 0]], [[1, 1], [1, 0]])
    >>> res = all_equilibria(g)
    >>> res.degenerate, res.has_continuum
    (True, True)

    Floats instead of fractions, and names beside indices:

    >>> g = Game.from_bimatrix([[0.1, 0.3], [0.3, 0.1]], [[0.2, 0.1], [0.1, 0.2]], maximize=False)
    >>> e = all_equilibria(g).extreme[0]         # float payoffs: floats by default
    >>> e.strategies, e.by_name[0]
    (((0.5, 0.5), (0.5, 0.5)), {'k1': 0.5, 'k2': 0.5})
    """
    game = as_game(game)
    check_bool(exact, "exact", allow_none=True)
    check_scalar(max_denominator, "max_denominator", int, min_val=1, allow_none=True)
    check_scalar(max_bases, "max_bases", int, min_val=1)
    if game.n_players != 2:
        raise ModelError(f"all_equilibria needs a two-player game, got {game.n_players} players")
    m, n = game.shape
    if 2 * comb(m + n, m) > max_bases:
        raise TooLargeError(
            f"vertex enumeration of a {m}x{n} game needs about {2 * comb(m + n, m)} bases "
            f"(limit max_bases={max_bases})"
        )
    u = game.utilities
    if exact is None:
        exact = bool(np.all(np.asarray(u, dtype=float) == np.round(np.asarray(u, dtype=float))))
    a = [[_to_fraction(u[0, i, j], max_denominator) for j in range(n)] for i in range(m)]
    b = [[_to_fraction(u[1, i, j], max_denominator) for j in range(n)] for i in range(m)]
    # Shift each matrix so its smallest entry is 1: the polytopes are then bounded.
    sa = 1 - min(min(r) for r in a)
    sb = 1 - min(min(r) for r in b)
    a = [[v + sa for v in r] for r in a]
    b = [[v + sb for v in r] for r in b]
    bt = [[b[i][j] for i in range(m)] for j in range(n)]
    vp = _vertices(bt, m, range(m), range(m, m + n))           # x in P
    vq = _vertices(a, n, range(m, m + n), range(m))            # y in Q
    degenerate = any(len(lab) > m for lab in vp.values()) or any(len(lab) > n for lab in vq.values())
    everything = frozenset(range(m + n))
    pairs = []
    for x, lx in vp.items():
        if not any(x):
            continue
        for y, ly in vq.items():
            if any(y) and lx | ly == everything:
                pairs.append((x, y))
    extreme = []
    norm_pairs = []
    for x, y in pairs:
        sx, sy = sum(x), sum(y)
        xn = tuple(v / sx for v in x)
        yn = tuple(v / sy for v in y)
        norm_pairs.append((xn, yn))
        extreme.append(_make_equilibrium(game, xn, yn, a, b, sa, sb))
    extreme.sort(key=lambda e: tuple(-p for s in e.strategies for p in s))
    names = tuple(tuple(s) for s in game.strategy_names)
    extreme = [replace(e, strategy_names=names) for e in extreme]
    sets = _nash_sets(norm_pairs)
    if not exact:
        extreme = [replace(e, strategies=tuple(tuple(float(p) for p in s) for s in e.strategies),
                           payoffs=tuple(float(p) for p in e.payoffs)) for e in extreme]
        sets = [NashSet(tuple(tuple(float(v) for v in x) for x in s.row),
                        tuple(tuple(float(v) for v in y) for y in s.column)) for s in sets]
    return BimatrixEquilibria(extreme, sets, degenerate)


def _make_equilibrium(game, x, y, a, b, sa, sb) -> MixedEquilibrium:
    m, n = len(x), len(y)
    pa = sum(x[i] * a[i][j] * y[j] for i in range(m) for j in range(n)) - sa
    pb = sum(x[i] * b[i][j] * y[j] for i in range(m) for j in range(n)) - sb
    if not game.maximize:
        pa, pb = -pa, -pb
    regret = float(game.regret([np.array(x, float), np.array(y, float)]).max())
    if regret > 1e-9 * game.scale:
        # Exact arithmetic should never get here; refuse rather than report a non-equilibrium.
        raise SolverError(f"internal error: candidate equilibrium has regret {regret}")
    return MixedEquilibrium((x, y), (pa, pb), regret)


def _nash_sets(pairs: list[tuple[Vector, Vector]]) -> list[NashSet]:
    """Maximal bicliques of the bipartite graph of extreme equilibria."""
    if not pairs:
        return []
    G = nx.Graph()
    xs = sorted({p[0] for p in pairs})
    ys = sorted({p[1] for p in pairs})
    G.add_nodes_from(("x", v) for v in xs)
    G.add_nodes_from(("y", v) for v in ys)
    # Make each side a clique: then the maximal cliques that touch both sides are exactly
    # the maximal bicliques of the bipartite equilibrium graph.
    G.add_edges_from((("x", p), ("x", q)) for p, q in combinations(xs, 2))
    G.add_edges_from((("y", p), ("y", q)) for p, q in combinations(ys, 2))
    G.add_edges_from((("x", x), ("y", y)) for x, y in pairs)
    out = []
    for clique in nx.find_cliques(G):
        row = tuple(sorted(v for side, v in clique if side == "x"))
        col = tuple(sorted(v for side, v in clique if side == "y"))
        if row and col:
            out.append(NashSet(row, col))
    out.sort(key=lambda s: (s.row, s.column))
    return out

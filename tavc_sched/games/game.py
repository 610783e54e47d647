"""A finite normal-form game as one payoff tensor.

A game with ``n`` players, where player ``i`` has ``s_i`` strategies, is stored as a
numpy array ``payoffs`` of shape ``(n, s_1, ..., s_n)``: ``payoffs[i][profile]`` is what
player ``i`` gets when the players play ``profile`` (one strategy index per player).

Payoffs either count as *rewards* (``maximize=True``: more is better, e.g. the paper's
reward rate ``w / g``, Eq. 8) or *costs* (``maximize=False``: less is better, e.g. the
processing times of the paper's Tables 5 and 6). The algorithms never flip signs in
user-visible numbers; they work on :attr:`Game.utilities`, which is the payoff tensor
when maximising and its negation when minimising, and report payoffs as given.

Why one tensor: every equilibrium test is then a vectorised reduction along one axis
(player ``i``'s best payoff against ``s_-i`` is ``utilities[i].max(axis=i)``), which is
what makes a 12-player game with 531,441 profiles cheap.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from itertools import product

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.model.interaction import class_counts as _class_counts

Profile = tuple[int, ...]

#: Relative tolerance used when comparing float payoffs. Floats computed from the same
#: numbers by the same operations compare exactly; this only absorbs rounding in payoffs
#: computed along different paths (for example ``w * (1 / t)`` against ``w / t``).
REL_TOL = 1e-12


@dataclass(frozen=True)
class Game:
    """A finite normal-form game.

    Parameters
    ----------
    payoffs
        Array of shape ``(n_players, s_1, ..., s_n)``.
    maximize
        ``True`` if payoffs are rewards (higher is better), ``False`` for costs.
    player_names, strategy_names
        Labels; defaults ``m1, m2, ...`` and ``k1, k2, ...``.
    strategy_classes
        Optional class index (or ``None`` for idle) of each strategy of each player, set
        when the game was built from a problem; used to count robots per class.

    Examples
    --------
    The paper's Table 5 read as processing times (a cost game):

    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> g.shape, g.n_profiles
    ((2, 2), 4)
    >>> g.payoff((1, 1))
    (4.0, 4.0)
    """

    payoffs: np.ndarray
    maximize: bool = True
    player_names: tuple[str, ...] = ()
    strategy_names: tuple[tuple[str, ...], ...] = ()
    strategy_classes: tuple[tuple[int | None, ...], ...] | None = field(default=None)

    def __post_init__(self) -> None:
        # A private read-only copy: freezing the caller's own array would surprise them.
        p = np.array(self.payoffs, dtype=float)
        if p.ndim < 2 or p.shape[0] != p.ndim - 1:
            raise ModelError(
                f"payoff tensor must have shape (n_players, s_1, ..., s_n), got {p.shape}",
                key="payoffs",
            )
        if not np.all(np.isfinite(p)):
            raise ModelError("payoffs must be finite numbers", key="payoffs")
        p.setflags(write=False)
        object.__setattr__(self, "payoffs", p)
        n = p.shape[0]
        names = self.player_names or tuple(f"m{i + 1}" for i in range(n))
        strats = self.strategy_names or tuple(
            tuple(f"k{k + 1}" for k in range(s)) for s in p.shape[1:]
        )
        if len(names) != n or len(strats) != n:
            raise ModelError("one name per player and one strategy list per player expected")
        for i, s in enumerate(p.shape[1:]):
            if len(strats[i]) != s:
                raise ModelError(
                    f"player {names[i]} has {s} strategies but {len(strats[i])} names",
                    key="strategy_names",
                )
        object.__setattr__(self, "player_names", tuple(names))
        object.__setattr__(self, "strategy_names", tuple(tuple(x) for x in strats))

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_bimatrix(
        cls, a: Sequence[Sequence[float]], b: Sequence[Sequence[float]], *, maximize: bool = True
    ) -> Game:
        """Two-player game from the row player's matrix ``a`` and the column player's ``b``.

        Examples
        --------
        >>> Game.from_bimatrix([[1, 0], [0, 1]], [[1, 0], [0, 1]]).n_players
        2
        """
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        if a.shape != b.shape or a.ndim != 2:
            raise ModelError(f"bimatrix shapes differ or are not 2-D: {a.shape}, {b.shape}")
        return cls(np.stack([a, b]), maximize=maximize)

    # -- shape ----------------------------------------------------------------------
    @property
    def n_players(self) -> int:
        """Number of players."""
        return self.payoffs.shape[0]

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of strategies of each player."""
        return tuple(self.payoffs.shape[1:])

    @property
    def n_profiles(self) -> int:
        """Number of pure strategy profiles."""
        return int(np.prod(self.shape))

    @property
    def utilities(self) -> np.ndarray:
        """Payoffs oriented so that higher is better (negated for cost games)."""
        return self.payoffs if self.maximize else -self.payoffs

    @cached_property
    def scale(self) -> float:
        """Payoff scale ``max(1, max |payoff|)``, for tolerances relative to the payoffs."""
        return max(1.0, float(np.abs(self.payoffs).max()))

    @property
    def tolerance(self) -> float:
        """Absolute tolerance for payoff comparisons: :data:`REL_TOL` times the payoff scale."""
        return REL_TOL * self.scale

    def profiles(self) -> Iterator[Profile]:
        """All pure profiles in C (row-major) order, i.e. the order of ``np.ndindex``."""
        return iter(product(*(range(s) for s in self.shape)))

    def payoff(self, profile: Sequence[int]) -> tuple[float, ...]:
        """Payoffs of all players at a pure profile."""
        idx = tuple(int(x) for x in profile)
        return tuple(float(v) for v in self.payoffs[(slice(None), *idx)])

    def label(self, profile: Sequence[int]) -> list[str]:
        """Strategy names of a profile, e.g. ``['k2', 'k2']``."""
        return [self.strategy_names[i][s] for i, s in enumerate(profile)]

    # -- derived games -----------------------------------------------------------------
    def with_payoffs(self, payoffs: np.ndarray, *, maximize: bool | None = None) -> Game:
        """Same players and strategies with another payoff tensor."""
        return Game(
            payoffs,
            self.maximize if maximize is None else maximize,
            self.player_names,
            self.strategy_names,
            self.strategy_classes,
        )

    # -- mixed strategies --------------------------------------------------------------
    def expected_payoffs(self, strategies: Sequence[Sequence[float]]) -> np.ndarray:
        """Expected payoff of each player when each plays its mixed strategy.

        Examples
        --------
        >>> g = Game.from_bimatrix([[1, 0], [0, 1]], [[0, 1], [1, 0]])
        >>> g.expected_payoffs([[0.5, 0.5], [0.5, 0.5]]).tolist()
        [0.5, 0.5]
        """
        return np.array([self._deviation_payoffs(strategies, i) @ np.asarray(strategies[i], float)
                         for i in range(self.n_players)])

    def _deviation_payoffs(self, strategies: Sequence[Sequence[float]], i: int) -> np.ndarray:
        """Expected payoff of player i's each pure strategy against the others' mixtures."""
        t = self.payoffs[i]
        # Contract the other players' axes from the last to the first so axis numbers of
        # the remaining ones do not shift.
        for j in reversed(range(self.n_players)):
            if j != i:
                t = np.tensordot(t, np.asarray(strategies[j], float), axes=([j], [0]))
        return t

    def regret(self, strategies: Sequence[Sequence[float]]) -> np.ndarray:
        """Each player's regret: best pure deviation minus current expected payoff (>= 0).

        A profile is a Nash equilibrium exactly when every regret is zero; methods in
        this package verify every equilibrium they report with this function.

        Examples
        --------
        >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
        >>> g.regret([[0, 1], [0, 1]]).tolist()   # [k2, k2]: nobody gains by moving
        [0.0, 0.0]
        >>> g.regret([[1, 0], [1, 0]]).tolist()   # [k1, k1]: defecting saves 1 time unit
        [1.0, 1.0]
        """
        out = np.empty(self.n_players)
        for i in range(self.n_players):
            dev = self._deviation_payoffs(strategies, i)
            if not self.maximize:
                dev = -dev
            out[i] = float(dev.max() - dev @ np.asarray(strategies[i], float))
        return np.maximum(out, 0.0)

    def pure_to_mixed(self, profile: Sequence[int]) -> list[np.ndarray]:
        """Unit vectors of a pure profile."""
        return [np.eye(s)[p] for s, p in zip(self.shape, profile, strict=True)]

    @cached_property
    def n_classes(self) -> int | None:
        """Number of classes in the class map (highest class index + 1), ``None`` without one."""
        if self.strategy_classes is None:
            return None
        return 1 + max((k for cl in self.strategy_classes for k in cl if k is not None), default=-1)

    def class_counts(self, profile: Sequence[int]) -> tuple[int, ...] | None:
        """Robots per class of a profile (``None`` if the game has no class map)."""
        if self.strategy_classes is None:
            return None
        alloc = tuple(self.strategy_classes[i][s] for i, s in enumerate(profile))
        return tuple(int(c) for c in _class_counts(alloc, self.n_classes))


def as_game(game: object, name: str = "game") -> Game:
    """``game`` if it is a :class:`Game`; a ``TypeError`` saying how to get one otherwise.

    Examples
    --------
    >>> from tavc_sched.model import load_problem, model_path
    >>> as_game(load_problem(model_path("paper/table5.toml")))
    Traceback (most recent call last):
    ...
    TypeError: game must be a Game, got Problem; build a problem's game with tavc_sched.games.game_from_problem(problem)
    """
    if isinstance(game, Game):
        return game
    from tavc_sched.model.problem import Problem

    hint = ("build a problem's game with tavc_sched.games.game_from_problem(problem)"
            if isinstance(game, Problem) else
            "build one with Game(payoffs) or Game.from_bimatrix(a, b), or from a problem "
            "with tavc_sched.games.game_from_problem(problem)")
    raise TypeError(f"{name} must be a Game, got {type(game).__name__}; {hint}")


def check_profile(game: Game, profile: object, name: str = "profile") -> Profile:
    """A pure profile of ``game`` (one strategy index per player), or a clear error.

    Examples
    --------
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> check_profile(g, [1, 0])
    (1, 0)
    >>> check_profile(g, (0, 2))
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: profile[1]: expected a strategy index of player m2: 0..1 (k1, k2), got 2
    """
    if isinstance(profile, str | bytes) or not isinstance(profile, Sequence | np.ndarray):
        raise TypeError(f"{name} must be a sequence of strategy indices, one per player, got "
                        f"{type(profile).__name__} {profile!r}")
    out = tuple(profile)
    if len(out) != game.n_players:
        raise ModelError(f"expected one strategy index per player ({game.n_players}: "
                         f"{', '.join(game.player_names)}), got {len(out)}", key=name)
    for i, s in enumerate(out):
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or not 0 <= s < game.shape[i]:
            raise ModelError(
                f"expected a strategy index of player {game.player_names[i]}: 0..{game.shape[i] - 1} "
                f"({', '.join(game.strategy_names[i])}), got {s!r}", key=f"{name}[{i}]")
    return tuple(int(s) for s in out)

"""Reward design: which class values ``w`` make a target allocation an equilibrium.

The paper chose ``w1 = 2200, w2 = 2000`` so that (Eq. 10) being the fourth robot on a
circuit pays less than being the third on the other, ``r_{x,4} < r_{y,3}``, and (Eq. 11)
the third slot of the preferred circuit pays more than the third of the other,
``r_{x,3} < r_{p,3}``, where ``r_{k,n} = w_k / t[k, n]`` is the average reward (Eq. 8)
with ``n`` robots on circuit ``k``. :func:`eq10` and :func:`eq11` check these on given
traversal times.

More generally, a target profile is a pure equilibrium of the reward game when no
robot gains by a unilateral move. Each condition

    w_{k(s_i)} / g_i(s)  >=  w_{k(b)} / g_i(b, s_-i)   (+ margin)

is *linear in w* (an idle strategy pays 0), so the set of good values is a polyhedral
cone, and three small LPs (cvxpy) answer the design questions:

* ``objective="margin"``: the ``w`` with ``sum w = 1`` maximising the smallest gain of
  staying (positive: a strict equilibrium is possible; negative: impossible);
* ``objective="cheapest"``: the smallest ``sum w`` with every gain of staying ``>= 1``
  reward unit (the normalisation);
* :func:`ratio_range`: the interval of ``w_a / w_b`` over which the target is a (weak)
  equilibrium.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.games._lp import solve
from tavc_sched.games.game import Game, Profile, as_game, check_profile
from tavc_sched.model._check import check_index


def average_reward_table(t: np.ndarray, w: Sequence[float]) -> np.ndarray:
    """``r[k, n] = w_k / t[k, n-1]`` for mean traversal times ``t[k, n-1]`` with ``n`` robots."""
    t = np.asarray(t, dtype=float)
    w = np.asarray(w, dtype=float)
    if t.ndim != 2 or w.shape != (t.shape[0],) or np.any(t <= 0):
        raise ModelError("need positive times t[k, n-1] and one value per class", key="t")
    r = np.full((t.shape[0], t.shape[1] + 1), np.nan)
    r[:, 1:] = w[:, None] / t
    return r


@dataclass(frozen=True)
class ConditionCheck:
    """One inequality of Eq. 10 or 11 with its two sides."""

    name: str
    lhs: float
    rhs: float
    holds: bool


def eq10(t: np.ndarray, w: Sequence[float], n: int = 3) -> list[ConditionCheck]:
    """Eq. 10: for all circuits x, y, ``r_{x,n+1} < r_{y,n}`` (paper: n = 3 of 6 robots).

    Examples
    --------
    With identical circuits this is ``t[4] / t[3] > w1 / w2 = 1.1``:

    >>> t = [[60, 62, 66, 75, 90, 110]] * 2
    >>> all(c.holds for c in eq10(t, [2200, 2000]))
    True
    >>> all(c.holds for c in eq10([[60, 62, 66, 72, 90, 110]] * 2, [2200, 2000]))  # 72/66 = 1.09
    False
    """
    return eq10_checks(average_reward_table(t, w), n)


def eq11(t: np.ndarray, w: Sequence[float], preferred: int = 0, n: int = 3) -> list[ConditionCheck]:
    """Eq. 11: for all circuits ``x != p``, ``r_{x,n} < r_{p,n}`` (the vacancy is filled on p).

    Examples
    --------
    >>> [c.holds for c in eq11([[60, 62, 66, 75]] * 2, [2200, 2000])]
    [True]
    """
    return eq11_checks(average_reward_table(t, w), preferred, n)


def eq10_checks(r: np.ndarray, n: int = 3) -> list[ConditionCheck]:
    """:func:`eq10` on an average reward table ``r[k, n]`` (``n`` robots on circuit ``k``).

    Examples
    --------
    >>> [c.holds for c in eq10_checks(np.array([[np.nan, 4.0, 3.0], [np.nan, 3.5, 2.5]]), n=1)]
    [True, True, True, True]
    """
    K = r.shape[0]
    return [
        ConditionCheck(f"r[{x},{n + 1}] < r[{y},{n}]", float(r[x, n + 1]), float(r[y, n]), bool(r[x, n + 1] < r[y, n]))
        for x in range(K) for y in range(K)
    ]


def eq11_checks(r: np.ndarray, preferred: int = 0, n: int = 3) -> list[ConditionCheck]:
    """:func:`eq11` on an average reward table ``r[k, n]`` (``n`` robots on circuit ``k``).

    Examples
    --------
    >>> [c.holds for c in eq11_checks(np.array([[np.nan, 4.0, 3.0], [np.nan, 3.5, 2.5]]), 0, n=1)]
    [True]
    """
    return [
        ConditionCheck(f"r[{x},{n}] < r[{preferred},{n}]", float(r[x, n]), float(r[preferred, n]), bool(r[x, n] < r[preferred, n]))
        for x in range(r.shape[0]) if x != preferred
    ]


def _constraints(rate_game: Game, target: Profile) -> tuple[np.ndarray, list[str]]:
    """Rows G with (G @ w)[r] = gain of staying in constraint r (>= 0 for an equilibrium).

    ``rate_game`` has payoffs ``1 / g`` (values 1) and a class map.
    """
    if rate_game.strategy_classes is None:
        raise ModelError("reward design needs a game built from a problem (strategy classes)")
    K = 1 + max(k for cl in rate_game.strategy_classes for k in cl if k is not None)
    rows, names = [], []
    for i, s_i in enumerate(rate_game.shape):
        here = rate_game.payoffs[(i, *target)]
        k_here = rate_game.strategy_classes[i][target[i]]
        for b in range(s_i):
            if b == target[i]:
                continue
            dev = list(target)
            dev[i] = b
            there = rate_game.payoffs[(i, *dev)]
            k_there = rate_game.strategy_classes[i][b]
            row = np.zeros(K)
            if k_here is not None:
                row[k_here] += here
            if k_there is not None:
                row[k_there] -= there
            rows.append(row)
            names.append(f"{rate_game.player_names[i]}: stay on {rate_game.strategy_names[i][target[i]]} "
                         f"rather than {rate_game.strategy_names[i][b]}")
    return np.array(rows).reshape(-1, K), names


@dataclass(frozen=True)
class RewardDesign:
    """Result of :func:`design_rewards`."""

    values: np.ndarray | None
    margin: float | None
    feasible: bool
    strict: bool
    gains: np.ndarray | None
    constraint_names: list[str]
    status: str


def design_rewards(rate_game: Game, target: Profile, objective: str = "margin") -> RewardDesign:
    """Class values ``w`` that make ``target`` a pure equilibrium (see module doc).

    Parameters
    ----------
    rate_game
        The problem's game with all values 1 (payoff ``1 / g``): build it with
        ``game_from_problem(problem, "reward", values=np.ones(K))``.
    target
        Target profile (strategy index per robot).
    objective
        ``"margin"`` or ``"cheapest"``.

    Examples
    --------
    Identical circuits, 6 robots, target 3:3 — only values between t[3]/t[4] and
    t[4]/t[3] of each other keep both sides at three:

    >>> from tavc_sched.games.congestion import count_game
    >>> t = np.array([60, 62, 66, 75, 90, 110.0])
    >>> f = np.zeros((2, 7)); f[:, 1:] = 1 / t
    >>> g = count_game(f)
    >>> d = design_rewards(g, (0, 0, 0, 1, 1, 1))
    >>> d.strict, np.round(d.values, 4).tolist()
    (True, [0.5, 0.5])
    """
    rate_game = as_game(rate_game, "rate_game")
    import cvxpy as cp

    if objective not in ("margin", "cheapest"):
        raise ModelError(f"objective must be 'margin' or 'cheapest', got {objective!r}", key="objective")
    G, names = _constraints(rate_game, check_profile(rate_game, target, "target"))
    K = G.shape[1]
    w = cp.Variable(K, nonneg=True)
    if objective == "margin":
        delta = cp.Variable()
        cons = [cp.sum(w) == 1]
        if len(G):
            cons.append(G @ w >= delta)
        prob = cp.Problem(cp.Maximize(delta), cons)
        solve(prob)
        if prob.status == "unbounded" or not len(G):
            return RewardDesign(None, None, True, True, None, names, "no constraints")
        values = np.asarray(w.value, float)
        margin = float(delta.value)
        gains = G @ values
        tol = 1e-9 * max(1.0, float(np.abs(G).max()))
        return RewardDesign(values, margin, margin >= -tol, margin > tol, gains, names, prob.status)
    # objective == "cheapest" (checked above)
    prob = cp.Problem(cp.Minimize(cp.sum(w)), [G @ w >= 1] if len(G) else [])
    solve(prob)
    if prob.status == "infeasible":
        return RewardDesign(None, None, False, False, None, names, "infeasible")
    values = np.asarray(w.value, float)
    gains = G @ values
    return RewardDesign(values, float(gains.min()) if len(gains) else None, True, True, gains, names, prob.status)


def ratio_range(rate_game: Game, target: Profile, a: int = 0, b: int = 1) -> tuple[float, float] | None:
    """Interval of ``w_a / w_b`` for which ``target`` is a (weak) pure equilibrium.

    ``None`` if no ratio works; ``inf`` as upper end if it is unbounded. Other classes'
    values are free (chosen by the LP).

    Examples
    --------
    Identical circuits with the times above: the ratio must lie in
    [t[3]/t[4], t[4]/t[3]] = [66/75, 75/66]; the paper's 1.1 is inside.

    >>> from tavc_sched.games.congestion import count_game
    >>> t = np.array([60, 62, 66, 75, 90, 110.0])
    >>> f = np.zeros((2, 7)); f[:, 1:] = 1 / t
    >>> lo, hi = ratio_range(count_game(f), (0, 0, 0, 1, 1, 1))
    >>> round(lo, 6) == round(66 / 75, 6), round(hi, 6) == round(75 / 66, 6)
    (True, True)
    """
    rate_game = as_game(rate_game, "rate_game")
    import cvxpy as cp

    G, _ = _constraints(rate_game, check_profile(rate_game, target, "target"))
    K = G.shape[1]
    check_index(a, "a", K, "class")
    check_index(b, "b", K, "class")
    if a == b:
        raise ModelError(f"a ratio of a class's value to itself is always 1; expected a != b, "
                         f"got a = b = {a}", key="b")
    out = []
    for sense in (cp.Minimize, cp.Maximize):
        w = cp.Variable(K, nonneg=True)
        cons = [w[b] == 1]
        if len(G):
            cons.append(G @ w >= 0)
        prob = cp.Problem(sense(w[a]), cons)
        solve(prob)
        if prob.status == "infeasible":
            return None
        out.append(np.inf if prob.status == "unbounded" else float(w.value[a]))
    return out[0], out[1]

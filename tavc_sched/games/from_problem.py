"""The normal-form game of a problem: robots are players, task classes are strategies.

Player ``j`` is machine (robot) ``j``; its strategies are the problem's task classes,
plus ``idle`` when asked (or when the problem allows idling). Under a class-allocation
``A`` the robot on class ``k`` takes ``g = problem.class_time(k, j, A)`` per task, and
its payoff is

* ``payoff="reward"``: the reward rate ``w_k / g`` of the paper's Eq. 8 (maximised;
  an idle robot earns 0). Summed over robots this is the throughput, so the social
  optimum of the reward game is the slot-optimal allocation;
* ``payoff="cost"``: the processing time ``g`` itself (minimised), which is how the
  paper's Tables 5 and 6 are read. Idling has no processing time, so it is refused.

Count-based interactions (``count``: paper Eq. 7, and ``machine_count``) are built
vectorised from their time tables, which is what makes games with 10^5-10^6 profiles
cheap; other kinds call ``class_time`` once per profile and robot.
"""

from __future__ import annotations

import itertools

import numpy as np

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.games.congestion import count_game
from tavc_sched.games.game import Game
from tavc_sched.model._check import check_bool, check_scalar
from tavc_sched.model._limits import check_magnitude
from tavc_sched.model.io import as_problem

PAYOFFS = ("reward", "cost")


def game_from_problem(
    problem,
    payoff: str = "reward",
    *,
    idle: bool | None = None,
    values: np.ndarray | None = None,
    max_profiles: int = 2_000_000,
) -> Game:
    """Build the game of a :class:`~tavc_sched.model.Problem`.

    Parameters
    ----------
    problem
        The problem model, or the path of a model file.
    payoff
        ``"reward"`` (``w / g``, maximise) or ``"cost"`` (``g``, minimise).
    idle
        Offer idling as a strategy (default: ``problem.allow_idle``).
    values
        Class values to use instead of the problem's (reward design varies them).
    max_profiles
        Refuse larger games with :class:`TooLargeError`.

    Examples
    --------
    >>> from tavc_sched.model import load_problem, model_path
    >>> g = game_from_problem(load_problem(model_path("paper/table5.toml")), "cost")
    >>> g.payoff((0, 1)), g.strategy_names[0]
    ((5.0, 2.0), ('k1', 'k2'))
    """
    problem = as_problem(problem)
    if payoff not in PAYOFFS:
        raise ModelError(f"payoff must be one of {PAYOFFS}, got {payoff!r}", key="payoff")
    check_bool(idle, "idle", allow_none=True)
    check_scalar(max_profiles, "max_profiles", int, min_val=1)
    idle = bool(problem.allow_idle if idle is None else idle)
    if idle and payoff == "cost":
        why = "the problem allows idling (allow_idle = true)" if problem.allow_idle else "idle=True"
        raise ModelError(f"an idle robot has no processing time, and {why}: use "
                         "payoff='reward' (tavc nash --payoff reward)", key="payoff")
    m, K = problem.m, problem.K
    n_strat = K + int(idle)
    n_profiles = n_strat**m
    if n_profiles > max_profiles:
        raise TooLargeError(f"{n_strat}^{m} = {n_profiles} profiles exceed max_profiles={max_profiles}")
    w = problem.values if values is None else _values(values, K)
    strat_names = tuple(c.name for c in problem.classes) + (("idle",) if idle else ())
    strat_classes = tuple(range(K)) + ((None,) if idle else ())
    kind = problem.interaction.kind
    if kind in ("count", "machine_count"):
        t = np.asarray(problem.interaction.times, dtype=float)
        if kind == "count":
            t = np.broadcast_to(t[:, None, :], (K, m, t.shape[1]))  # same times for every robot
        # f[j, k, n]: robot j's payoff on class k with n robots there (n = 1..m)
        f = np.zeros((m, n_strat, m + 1))
        tt = np.transpose(t, (1, 0, 2))  # (m, K, m)
        f[:, :K, 1:] = tt if payoff == "cost" else w[None, :, None] / tt
        payoffs = count_game(f).payoffs
    else:
        payoffs = np.empty((m,) + (n_strat,) * m)
        for prof in itertools.product(range(n_strat), repeat=m):
            alloc = tuple(strat_classes[s] for s in prof)
            for j, k in enumerate(alloc):
                if k is None:
                    payoffs[(j, *prof)] = 0.0
                    continue
                g = problem.class_time(k, j, alloc)
                payoffs[(j, *prof)] = g if payoff == "cost" else w[k] / g
    return Game(
        payoffs,
        maximize=payoff == "reward",
        player_names=tuple(mc.name for mc in problem.machines),
        strategy_names=(strat_names,) * m,
        strategy_classes=(strat_classes,) * m,
    )


def _values(values: object, K: int) -> np.ndarray:
    """Class values given instead of the problem's: K finite numbers within the model limit."""
    try:
        w = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"values must be {K} numbers (one per class), got {values!r}") from None
    if w.shape != (K,):
        raise ModelError(f"expected {K} class values, got shape {w.shape}", key="values")
    for k, v in enumerate(w):
        if not np.isfinite(v):
            raise ModelError(f"expected a finite value, got {v}", key=f"values[{k}]")
        check_magnitude(float(v), f"values[{k}]", "value")
    return w


def frequencies_of(problem) -> np.ndarray:
    """``c[k, n]`` (``n = 0..m``) of a count-based problem (``interaction.kind == "count"``).

    ``problem`` may be a :class:`~tavc_sched.model.Problem` or the path of a model file.
    """
    problem = as_problem(problem)
    if problem.interaction.kind != "count":
        raise ModelError(
            f"slot values need a count-based problem (interaction kind 'count'), got {problem.interaction.kind!r}",
            key="interaction.kind",
        )
    return problem.interaction.frequencies()

"""Shared helpers of the game-theory checks (Tables 5 and 6, Eq. 14, the errata)."""

from __future__ import annotations

from collections.abc import Sequence

from tavc_sched.games.from_problem import game_from_problem
from tavc_sched.games.game import Game
from tavc_sched.model import load_problem, model_path


def cost_game(name: str) -> Game:
    """The processing-time game of ``models/paper/<name>.toml`` (payoffs are the times g).

    Examples
    --------
    >>> cost_game("table5").payoff((0, 1))
    (5.0, 2.0)
    """
    return game_from_problem(load_problem(model_path(f"paper/{name}.toml")), payoff="cost")


def profile_label(game: Game, profile: Sequence[int]) -> str:
    """A pure profile by its strategy names (:meth:`Game.label`), e.g. ``[k2, k2]``.

    Examples
    --------
    >>> profile_label(cost_game("table5"), (1, 1))
    '[k2, k2]'
    """
    return "[" + ", ".join(game.label(profile)) + "]"

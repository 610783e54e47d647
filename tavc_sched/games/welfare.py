"""Social optimum, price of anarchy and price of stability.

Welfare is the sum of the players' payoffs. In a **reward** game (the paper's reward
rate ``w / t`` summed over robots is the throughput) the social optimum *maximises*
welfare and

    PoA = OPT / (worst equilibrium welfare),   PoS = OPT / (best equilibrium welfare).

In a **cost** game (processing times, Tables 5 and 6) the optimum *minimises* total cost
and the ratios are turned over so that both are >= 1 and 1 means "no loss":

    PoA = (worst equilibrium cost) / OPT,      PoS = (best equilibrium cost) / OPT.

The ratios need welfare of one sign (positive rewards or positive costs); otherwise
they are reported as ``None``. They are taken over the pure equilibria (what the
paper's learners, which do not mix, can settle on); with none there is no PoA.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tavc_sched.games.game import Game, Profile, as_game
from tavc_sched.games.pure import pure_equilibria


def welfare(game: Game) -> np.ndarray:
    """Total payoff at every profile (shape ``game.shape``)."""
    game = as_game(game)
    return game.payoffs.sum(axis=0)


@dataclass(frozen=True)
class WelfareReport:
    """Optimum and equilibrium welfare of a game."""

    optimum: float
    optimal_profiles: list[Profile]
    best_equilibrium: float | None
    worst_equilibrium: float | None
    price_of_anarchy: float | None
    price_of_stability: float | None

    def to_dict(self) -> dict:
        """The report as JSON-able data (profiles as lists of strategy indices)."""
        return {"optimum": float(self.optimum),
                "optimal_profiles": [[int(a) for a in p] for p in self.optimal_profiles],
                "best_equilibrium": self.best_equilibrium,
                "worst_equilibrium": self.worst_equilibrium,
                "price_of_anarchy": self.price_of_anarchy,
                "price_of_stability": self.price_of_stability}


def _ratio(eq: float, opt: float, maximize: bool) -> float | None:
    num, den = (opt, eq) if maximize else (eq, opt)
    if den <= 0 or num < 0:
        return None
    return float(num / den)


def welfare_report(game: Game, equilibria: list[Profile] | None = None) -> WelfareReport:
    """Social optimum and prices of anarchy and stability over pure equilibria.

    Examples
    --------
    Table 5: optimum [k1, k1] costs 6 in total, the only equilibrium [k2, k2] costs 8.

    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> r = welfare_report(g)
    >>> r.optimum, r.optimal_profiles, r.worst_equilibrium, round(r.price_of_anarchy, 4)
    (6.0, [(0, 0)], 8.0, 1.3333)
    """
    game = as_game(game)
    w = welfare(game)
    tol = game.tolerance * game.n_players
    opt = float(w.max() if game.maximize else w.min())
    opt_profiles = [tuple(int(x) for x in r) for r in np.argwhere(np.abs(w - opt) <= tol)]
    eqs = pure_equilibria(game) if equilibria is None else equilibria
    if not eqs:
        return WelfareReport(opt, opt_profiles, None, None, None, None)
    vals = [float(w[e]) for e in eqs]
    best = max(vals) if game.maximize else min(vals)
    worst = min(vals) if game.maximize else max(vals)
    return WelfareReport(
        opt, opt_profiles, best, worst, _ratio(worst, opt, game.maximize), _ratio(best, opt, game.maximize)
    )

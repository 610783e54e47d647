"""Name the structure of a game: the questions the paper's §7.2 asks of Tables 5 and 6.

Labels (a game may carry several):

``no_pure_equilibrium``
    learners that do not mix never settle (Table 6);
``unique_pure_equilibrium`` / ``multiple_pure_equilibria``;
``dominant_strategy_equilibrium``
    some profile in which every player's strategy is a best reply to everything;
``prisoners_dilemma``
    there are pure equilibria and *every* one is Pareto-dominated by a profile that is
    not an equilibrium: each player does at least as well there and someone strictly
    better (Table 5: [k2, k2] is dominated by [k1, k1]);
``suboptimal_equilibria``
    some pure equilibrium has worse welfare than the social optimum;
``potential_game``, ``congestion_game``, ``player_specific_congestion_game``;
``closed_cycle``
    the better-response graph has a sink component with more than one profile.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tavc_sched.games.congestion import CongestionStructure, congestion_structure
from tavc_sched.games.game import Game, Profile, as_game, check_profile
from tavc_sched.games.potential import exact_potential
from tavc_sched.games.pure import pure_equilibria
from tavc_sched.games.response_graph import SinkComponents, sink_components
from tavc_sched.games.welfare import WelfareReport, welfare_report

#: Above this many profiles the closed-cycle test (better-response graph) is skipped.
MAX_GRAPH_PROFILES = 200_000

#: Marks a keyword argument that was not given (``None`` is a valid exact potential result).
_NOT_GIVEN = object()


@dataclass(frozen=True)
class Classification:
    """Labels plus the facts behind them."""

    labels: list[str]
    pure_equilibria: list[Profile]
    pareto_dominators: dict[Profile, list[Profile]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def pareto_dominators(game: Game, profile: Profile) -> list[Profile]:
    """Profiles every player weakly prefers to ``profile`` and someone strictly.

    Examples
    --------
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> pareto_dominators(g, (1, 1))
    [(0, 0)]
    """
    game = as_game(game)
    profile = check_profile(game, profile)
    u = game.utilities
    tol = game.tolerance
    here = u[(slice(None), *profile)].reshape((-1,) + (1,) * len(game.shape))
    weak = np.all(u >= here - tol, axis=0)
    strict = np.any(u > here + tol, axis=0)
    return [tuple(int(x) for x in r) for r in np.argwhere(weak & strict)]


def dominant_strategy_profile(game: Game) -> Profile | None:
    """A profile of (weakly) dominant strategies, if every player has one."""
    u = game.utilities
    tol = game.tolerance
    prof = []
    for i, s_i in enumerate(game.shape):
        best = u[i].max(axis=i, keepdims=True)
        dom = [a for a in range(s_i) if np.all(np.take(u[i], [a], axis=i) >= best - tol)]
        if not dom:
            return None
        prof.append(dom[0])
    return tuple(prof)


def classify(
    game: Game,
    *,
    max_graph_profiles: int = MAX_GRAPH_PROFILES,
    max_pareto_checks: int = 20_000_000,
    equilibria: list[Profile] | None = None,
    welfare: WelfareReport | None = None,
    potential: np.ndarray | None | object = _NOT_GIVEN,
    congestion: CongestionStructure | None = None,
    sinks: SinkComponents | None = None,
) -> Classification:
    """Classify a game.

    The closed-cycle test builds the better-response graph; above ``max_graph_profiles``
    it is skipped (and a note says so). The prisoner's-dilemma test compares every pure
    equilibrium with every profile; it is skipped when ``equilibria x profiles`` exceeds
    ``max_pareto_checks`` (identical robots can have tens of thousands of equilibria).

    Results the caller already has can be passed in so they are not computed again:
    ``equilibria`` (``pure_equilibria(game)``, exact), ``welfare``
    (``welfare_report(game, equilibria)``), ``potential`` (``exact_potential(game)``,
    ``None`` included), ``congestion`` (``congestion_structure(game)``) and ``sinks``
    (``sink_components(game, "better")``; used whatever the game's size).

    Examples
    --------
    >>> t5 = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> c = classify(t5)
    >>> [x for x in c.labels if x in ("prisoners_dilemma", "unique_pure_equilibrium")]
    ['unique_pure_equilibrium', 'prisoners_dilemma']
    >>> t6 = Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False)
    >>> "no_pure_equilibrium" in classify(t6).labels
    True
    """
    game = as_game(game)
    eqs = pure_equilibria(game) if equilibria is None else equilibria
    labels: list[str] = []
    notes: list[str] = []
    if not eqs:
        labels.append("no_pure_equilibrium")
    elif len(eqs) == 1:
        labels.append("unique_pure_equilibrium")
    else:
        labels.append("multiple_pure_equilibria")
    dom = dominant_strategy_profile(game)
    if dom is not None:
        labels.append("dominant_strategy_equilibrium")
    eq_set = set(eqs)
    dominators: dict[Profile, list[Profile]] = {}
    if len(eqs) * game.n_profiles <= max_pareto_checks:
        dominators = {e: [p for p in pareto_dominators(game, e) if p not in eq_set] for e in eqs}
        if eqs and all(dominators[e] for e in eqs):
            labels.append("prisoners_dilemma")
    else:
        notes.append(f"prisoner's-dilemma test skipped: {len(eqs)} equilibria x {game.n_profiles} profiles")
    rep = welfare_report(game, eqs) if welfare is None else welfare
    tol = game.tolerance * game.n_players
    if eqs and abs(rep.worst_equilibrium - rep.optimum) > tol:
        labels.append("suboptimal_equilibria")
    phi = exact_potential(game) if potential is _NOT_GIVEN else potential
    if phi is not None:
        labels.append("potential_game")
    cs = congestion_structure(game) if congestion is None else congestion
    if cs.kind == "congestion":
        labels.append("congestion_game")
    elif cs.kind == "player_specific":
        labels.append("player_specific_congestion_game")
    if cs.kind is not None:
        notes.append(cs.reason)
    if sinks is None and game.n_profiles <= max_graph_profiles:
        sinks = sink_components(game, "better")
    if sinks is not None:
        if sinks.cycles:
            labels.append("closed_cycle")
    else:
        notes.append(f"closed-cycle test skipped: {game.n_profiles} profiles > {max_graph_profiles}")
    return Classification(labels, eqs, dominators, notes)

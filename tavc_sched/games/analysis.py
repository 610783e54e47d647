"""Everything the toolkit can say about one game, as one JSON-able dict.

This is what ``tavc nash --json`` prints; its top-level keys are a public interface:
``pure_equilibria``, ``mixed_equilibria``, ``social_optimum``, ``price_of_anarchy``,
``price_of_stability``, ``cycles``, ``potential``, ``classification`` (plus
``game``, ``degenerate``, ``nash_sets``, ``correlated``, ``stochastically_stable``).
Expensive parts are skipped above stated sizes and say so under ``skipped``.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from tavc_sched._errors import SolverError, TooLargeError
from tavc_sched._text import plural
from tavc_sched.games.bimatrix import all_equilibria
from tavc_sched.games.classify import MAX_GRAPH_PROFILES, classify
from tavc_sched.games.congestion import congestion_structure
from tavc_sched.games.correlated import correlated_equilibrium
from tavc_sched.games.dynamics import by_counts, count_label, stochastically_stable
from tavc_sched.games.game import Game, as_game
from tavc_sched.games.potential import exact_potential
from tavc_sched.games.pure import pure_equilibria
from tavc_sched.games.response_graph import sink_components
from tavc_sched.games.welfare import welfare, welfare_report
from tavc_sched.model._check import check_bool, check_scalar

#: At most this many pure equilibria are listed (``n_pure_equilibria`` gives the count).
MAX_LISTED = 1000

#: Size limits of the optional parts (profiles).
#: ``graph`` is classify's limit, so the cycles reported here and its closed-cycle label agree.
LIMITS = {
    "correlated": 20_000, "dynamics": 20_000, "potential_values": 64, "graph": MAX_GRAPH_PROFILES,
}


def _frac(x: Fraction) -> str:
    """A probability for people: ``"1/2"`` when the denominator is small, else the float."""
    return str(x) if x.denominator <= 10**6 else repr(float(x))


def _profile(game: Game, p, total: np.ndarray) -> dict:
    return {
        "profile": game.label(p),
        "state": count_label(game, p),
        "payoffs": list(game.payoff(p)),
        "welfare": float(total[tuple(p)]),
    }


def analyse(game: Game, *, epsilon: float = 0.0, use_gambit: bool = False, name: str = "game") -> dict:
    """Analyse a game; see the module doc for the keys.

    Examples
    --------
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> r = analyse(g)
    >>> [e["profile"] for e in r["pure_equilibria"]], r["social_optimum"]["welfare"]
    ([['k2', 'k2']], 6.0)
    >>> r["price_of_anarchy"], "prisoners_dilemma" in r["classification"]["labels"]
    (1.3333333333333333, True)
    """
    game = as_game(game)
    check_scalar(epsilon, "epsilon", float, min_val=0)
    check_bool(use_gambit, "use_gambit")
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, got {type(name).__name__} {name!r}")
    skipped: list[str] = []
    eqs = pure_equilibria(game, epsilon)
    exact_eqs = eqs if epsilon == 0 else pure_equilibria(game)
    rep = welfare_report(game, exact_eqs)
    total = welfare(game)
    out: dict = {
        "game": {
            "name": name,
            "players": list(game.player_names),
            "strategies": [list(s) for s in game.strategy_names],
            "payoff": "reward (maximise)" if game.maximize else "cost (minimise)",
            "profiles": game.n_profiles,
        },
        "epsilon": epsilon,
        "pure_equilibria": [_profile(game, p, total) for p in eqs[:MAX_LISTED]],
        "n_pure_equilibria": len(eqs),
        "social_optimum": {
            "welfare": rep.optimum,
            "profiles": [_profile(game, p, total) for p in rep.optimal_profiles[:20]],
            "n_profiles": len(rep.optimal_profiles),
        },
        "price_of_anarchy": rep.price_of_anarchy,
        "price_of_stability": rep.price_of_stability,
    }
    mixed = _mixed_section(game, out, skipped, use_gambit=use_gambit)
    if len(eqs) > MAX_LISTED:
        skipped.append(f"pure_equilibria: only the first {MAX_LISTED} of {len(eqs)} listed")
    out["mixed_equilibria"] = mixed
    # response graph
    sc = None
    if game.n_profiles <= LIMITS["graph"]:
        sc = sink_components(game, "better")
        out["cycles"] = [[game.label(p) for p in c] for c in sc.cycles]
        out["finite_improvement_property"] = sc.acyclic
    else:
        out["cycles"] = None
        skipped.append("cycles: game too large")
    phi = exact_potential(game)
    cs = congestion_structure(game)
    pot = {"exact": phi is not None, "congestion": cs.kind, "reason": cs.reason,
           "pure_equilibrium_guaranteed": cs.pure_equilibrium_guaranteed or phi is not None}
    if phi is not None and game.n_profiles <= LIMITS["potential_values"]:
        pot["values"] = [{"profile": game.label(p), "phi": float(phi[p])} for p in np.ndindex(*game.shape)]
    out["potential"] = pot
    cl = classify(game, max_graph_profiles=LIMITS["graph"], equilibria=exact_eqs, welfare=rep,
                  potential=phi, congestion=cs, sinks=sc)
    out["classification"] = {
        "labels": cl.labels,
        "notes": cl.notes,
        "pareto_dominators": {
            ",".join(game.label(e)): [game.label(p) for p in d[:10]]
            for e, d in cl.pareto_dominators.items() if d
        },
    }
    if game.n_profiles <= LIMITS["correlated"]:
        try:
            best = correlated_equilibrium(game, "best")
            worst = correlated_equilibrium(game, "worst")
            out["correlated"] = {"best_welfare": best.welfare, "worst_welfare": worst.welfare}
        except SolverError as exc:
            skipped.append(f"correlated: {exc}")
    else:
        skipped.append("correlated: game too large")
    if game.n_profiles <= LIMITS["dynamics"]:
        ss = stochastically_stable(game)
        dist = ss.distributions[0]
        out["stochastically_stable"] = {
            "profiles": [game.label(p) for p in ss.stable],
            "limit": [{"profile": game.label(p), "share": v} for p, v in ss.limit.items()],
            "states_at_epsilon": {str(e): by_counts(game, d) for e, d in zip(ss.epsilons, ss.distributions, strict=True)},
            "note": "perturbed best response: one random robot revises, best reply w.p. 1-eps",
            "share_first_epsilon": float(dist.max()),
        }
    else:
        skipped.append("stochastically_stable: game too large")
    out["skipped"] = skipped
    return out


def _mixed_section(game: Game, out: dict, skipped: list[str], *,
                   use_gambit: bool) -> list[dict]:
    """The mixed equilibria, with what describes them put into ``out`` (``degenerate``,
    ``nash_sets``, ``mixed_method`` and, for two players, ``has_continuum``), or why
    they were skipped into ``skipped``."""
    mixed: list[dict] = []
    out["degenerate"] = None
    out["nash_sets"] = []
    try:
        if game.n_players == 2:
            # exact=True: Fractions whatever the payoffs are (reward rates w/g are floats),
            # so the report always carries exact probabilities; all_equilibria's default
            # returns floats for non-integer payoffs.
            res = all_equilibria(game, exact=True)
            out["mixed_method"] = "exact vertex enumeration of the best-response polytopes (all extreme equilibria)"
            out["degenerate"] = res.degenerate
            for e in res.extreme:
                mixed.append(_mixed(game, e))
            out["nash_sets"] = [
                {"row_vertices": [[_frac(v) for v in x] for x in s.row],
                 "column_vertices": [[_frac(v) for v in y] for y in s.column],
                 "continuum": s.is_continuum}
                for s in res.nash_sets
            ]
            out["has_continuum"] = res.has_continuum
        elif use_gambit:
            from tavc_sched.games.gambit_backend import gambit_equilibria

            out["mixed_method"] = "pygambit enumpoly (isolated equilibria), each verified by regret"
            mixed = [_mixed(game, e) for e in gambit_equilibria(game, "enumpoly")]
        else:
            out["mixed_method"] = None
            skipped.append("mixed_equilibria: more than two players (use --gambit)")
    except (TooLargeError, SolverError) as exc:
        out["mixed_method"] = None
        skipped.append(f"mixed_equilibria: {exc}")
    return mixed


def _mixed(game: Game, e) -> dict:
    named = [list(zip(game.strategy_names[i], s, strict=True)) for i, s in enumerate(e.strategies)]
    return {
        # Per player {strategy: probability}: floats to compute with, and beside them the
        # exact fractions (vertex enumeration is exact); "strategies" is the older key.
        "probabilities_by_name": [{k: float(p) for k, p in s} for s in named],
        "strategies_exact": [{k: str(p) for k, p in s} for s in named],
        "strategies": [{k: _frac(p) for k, p in s} for s in named],
        "probabilities": e.as_floats(),
        "payoffs": [float(x) for x in e.payoffs],
        "pure": e.is_pure(),
        "regret": e.regret,
    }


def _g(x) -> str:
    """A number for people (7 significant digits); JSON keeps full precision."""
    return "-" if x is None else f"{float(x):.7g}"


def _probability(text: str, value: float) -> str:
    """A probability for people: a fraction with a denominator up to 1000, else 4 digits.

    Examples
    --------
    >>> _probability("1/2", 0.5), _probability("2/3", 2 / 3), _probability("1234/4321", 0.28558)
    ('1/2', '2/3', '0.2856')
    """
    try:
        exact = Fraction(text)
    except (ValueError, ZeroDivisionError):
        return f"{value:.4g}"
    return str(exact) if exact.denominator <= 1000 else f"{float(exact):.4g}"


def mixed_text(players: list[str], equilibrium: dict) -> str:
    """One mixed equilibrium of :func:`analyse`'s ``mixed_equilibria`` for people.

    Each player's strategy is named with the player: a pure one as ``m1 plays k2``, a
    mixed one as ``m1 mixes k1 1/2, k2 1/2`` (the strategies it plays with a positive
    probability, fractions when exact); an equilibrium every player plays purely says
    so, then the players' expected payoffs.

    Examples
    --------
    >>> e = {"strategies": [{"k1": "1/2", "k2": "1/2"}, {"k1": "0", "k2": "1"}],
    ...      "probabilities_by_name": [{"k1": 0.5, "k2": 0.5}, {"k1": 0.0, "k2": 1.0}],
    ...      "payoffs": [0.375, 0.75], "pure": False}
    >>> mixed_text(["m1", "m2"], e)
    'm1 mixes k1 1/2, k2 1/2; m2 plays k2 (pure)  payoffs m1 0.375, m2 0.75'
    """
    parts = []
    for player, text, value in zip(players, equilibrium["strategies"],
                                   equilibrium["probabilities_by_name"], strict=True):
        support = [k for k, v in value.items() if v > 0]
        if len(support) == 1:
            parts.append(f"{player} plays {support[0]}"
                         + ("" if equilibrium.get("pure") else " (pure)"))
        else:
            parts.append(f"{player} mixes "
                         + ", ".join(f"{k} {_probability(text[k], value[k])}" for k in support))
    head = "; ".join(parts) + (" (a pure equilibrium)" if equilibrium.get("pure") else "")
    payoffs = ", ".join(f"{player} {_g(x)}"
                        for player, x in zip(players, equilibrium["payoffs"], strict=True))
    return f"{head}  payoffs {payoffs}"


def format_report(r: dict) -> str:
    """Human-readable summary of :func:`analyse` output."""
    g = r["game"]
    lines = [f"{g['name']}: {plural(len(g['players']), 'player')}, "
             f"{plural(g['profiles'], 'profile')}, payoff {g['payoff']}"]
    if r["pure_equilibria"]:
        lines.append("pure equilibria" + (f" (epsilon {r['epsilon']})" if r["epsilon"] else "") + ":")
        for e in r["pure_equilibria"][:20]:
            lines.append(f"  [{', '.join(e['profile'])}]  state {e['state']}  payoffs "
                         f"[{', '.join(_g(x) for x in e['payoffs'])}]  total {_g(e['welfare'])}")
        if len(r["pure_equilibria"]) > 20:
            lines.append(f"  ... {len(r['pure_equilibria'])} in all")
    else:
        lines.append("no pure equilibrium")
    if r["mixed_equilibria"]:
        lines.append("mixed equilibria (extreme points):" + ("  [degenerate game]" if r.get("degenerate") else ""))
        for e in r["mixed_equilibria"]:
            lines.append("  " + mixed_text(g["players"], e))
        if r.get("has_continuum"):
            lines.append("  continua of equilibria exist (see nash_sets)")
    so = r["social_optimum"]
    lines.append(f"social optimum: total {_g(so['welfare'])} at "
                 + ", ".join("[" + ", ".join(p["profile"]) + "]" for p in so["profiles"][:5]))
    lines.append(f"price of anarchy {_g(r['price_of_anarchy'])}, price of stability "
                 f"{_g(r['price_of_stability'])}")
    if r["cycles"]:
        for c in r["cycles"]:
            lines.append("closed cycle (learners never settle): " + " , ".join("[" + ", ".join(p) + "]" for p in c))
    pot = r["potential"]
    lines.append(f"exact potential: {pot['exact']}; {pot['reason']}")
    lines.append("classification: " + ", ".join(r["classification"]["labels"]))
    if "stochastically_stable" in r:
        lines.append("stochastically stable: " + ", ".join("[" + ", ".join(p) + "]" for p in r["stochastically_stable"]["profiles"]))
    for s in r["skipped"]:
        lines.append(f"skipped {s}")
    return "\n".join(lines)

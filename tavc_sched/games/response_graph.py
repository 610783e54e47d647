"""Better- and best-response graphs, their sinks and their closed cycles.

The *better-response graph* has one node per pure profile and an arc ``s -> s'`` when
``s'`` differs from ``s`` in one player's strategy and that player strictly gains. The
*best-response graph* keeps only the arcs to a strategy that is a best response.

What the graphs tell about learners that change one at a time:

* a **sink** (no outgoing arc) is a pure Nash equilibrium;
* a **sink strongly connected component** with more than one node is a set of profiles
  that improving players can enter but never leave: learners cycle there forever (the
  paper's Table 6: all four profiles form one such cycle);
* the game has the **finite improvement property** (every improvement path ends) exactly
  when the better-response graph is acyclic — true for every potential game.

Arcs are computed with numpy on flat profile indices (changing player ``i`` from
strategy ``a`` to ``b`` moves the flat index by ``(b - a) * stride_i``); networkx is only
used to hand the graph to the user, and scipy's sparse strongly-connected components
serve games with up to about 10^5-10^6 profiles.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.games.game import Game, Profile, as_game

KINDS = ("better", "best")


@dataclass(frozen=True)
class ResponseArcs:
    """Arcs of a response graph on flat profile indices (row-major, as ``np.ravel_multi_index``)."""

    source: np.ndarray
    target: np.ndarray
    player: np.ndarray
    gain: np.ndarray
    n_profiles: int


def response_arcs(game: Game, kind: str = "better") -> ResponseArcs:
    """All arcs of the better- (``kind="better"``) or best-response graph.

    Examples
    --------
    >>> from tavc_sched.games.game import Game
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> arcs = response_arcs(g)
    >>> sorted(zip(arcs.source.tolist(), arcs.target.tolist()))
    [(0, 1), (0, 2), (1, 3), (2, 3)]
    """
    game = as_game(game)
    if kind not in KINDS:
        raise ModelError(f"kind must be one of {KINDS}, got {kind!r}", key="kind")
    u = game.utilities
    tol = game.tolerance
    shape = game.shape
    strides = np.array([int(np.prod(shape[i + 1:])) for i in range(len(shape))])
    flat = np.arange(game.n_profiles).reshape(shape)
    own_all = np.indices(shape)  # own_all[i][s] = player i's strategy in profile s
    src, dst, who, gains = [], [], [], []
    for i, s_i in enumerate(shape):
        ui = u[i]
        best = ui.max(axis=i, keepdims=True)
        own = own_all[i]
        for b in range(s_i):
            # u_i(b, s_-i) broadcast over all profiles (it does not depend on s_i)
            alt = np.take(ui, [b], axis=i)
            gain = alt - ui
            ok = gain > tol
            if kind == "best":
                ok &= alt >= best - tol
            # no arc to one's own strategy: there alt == ui exactly, so gain = 0 <= tol
            idx = flat[ok]
            src.append(idx)
            dst.append(idx + (b - own[ok]) * strides[i])
            who.append(np.full(idx.size, i))
            gains.append(np.broadcast_to(gain, shape)[ok])
    cat = np.concatenate
    return ResponseArcs(cat(src), cat(dst), cat(who), cat(gains), game.n_profiles)


def response_graph(game: Game, kind: str = "better", *, max_profiles: int = 100_000) -> nx.DiGraph:
    """The better- or best-response graph as a :class:`networkx.DiGraph`.

    Nodes are profiles (tuples of strategy indices) with attributes ``label`` (strategy
    names) and ``payoff``; arcs carry ``player`` and ``gain``.

    Examples
    --------
    Table 6 of the paper (processing times): every profile has a way out.

    >>> from tavc_sched.games.game import Game
    >>> g = Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False)
    >>> G = response_graph(g)
    >>> [n for n in G if G.out_degree(n) == 0]
    []
    >>> len(max(nx.strongly_connected_components(G), key=len))
    4
    """
    game = as_game(game)
    if game.n_profiles > max_profiles:
        raise TooLargeError(
            f"a networkx response graph of {game.n_profiles} profiles exceeds max_profiles="
            f"{max_profiles}; use response_arcs()/sink_components() instead"
        )
    arcs = response_arcs(game, kind)
    profs = list(np.ndindex(*game.shape))
    pays = game.payoffs.reshape(game.n_players, -1).T.tolist()
    names = game.strategy_names
    G = nx.DiGraph(kind=kind)
    G.add_nodes_from(
        (p, {"label": [names[i][s] for i, s in enumerate(p)], "payoff": tuple(pays[f]), "index": f})
        for f, p in enumerate(profs)
    )
    G.add_edges_from(
        (profs[s], profs[t], {"player": p, "gain": g})
        for s, t, p, g in zip(arcs.source.tolist(), arcs.target.tolist(), arcs.player.tolist(),
                              arcs.gain.tolist(), strict=True)
    )
    return G


@dataclass(frozen=True)
class SinkComponents:
    """Sink strongly connected components of a response graph.

    ``equilibria`` are the singleton sinks (pure Nash equilibria); ``cycles`` the sink
    components with more than one profile (closed cycles learners never leave).
    ``acyclic`` says whether the whole graph has no cycle at all (finite improvement
    property, for the better-response graph).
    """

    equilibria: list[Profile]
    cycles: list[list[Profile]]
    acyclic: bool


def sink_components(game: Game, kind: str = "better") -> SinkComponents:
    """Pure equilibria and closed cycles of the response graph (sparse, vectorised).

    Examples
    --------
    >>> from tavc_sched.games.game import Game
    >>> g = Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False)
    >>> sc = sink_components(g)
    >>> sc.equilibria, sc.cycles, sc.acyclic
    ([], [[(0, 0), (0, 1), (1, 0), (1, 1)]], False)
    """
    game = as_game(game)
    arcs = response_arcs(game, kind)
    n = arcs.n_profiles
    adj = sp.csr_matrix(
        (np.ones(arcs.source.size, dtype=np.int8), (arcs.source, arcs.target)), shape=(n, n)
    )
    n_comp, labels = connected_components(adj, directed=True, connection="strong")
    # A component is a sink when no arc leaves it.
    leaves = labels[arcs.source] != labels[arcs.target]
    has_exit = np.zeros(n_comp, dtype=bool)
    has_exit[labels[arcs.source[leaves]]] = True
    size = np.bincount(labels, minlength=n_comp)
    shape = game.shape
    eq, cycles = [], []
    for comp in np.flatnonzero(~has_exit):
        members = [tuple(int(x) for x in np.unravel_index(f, shape)) for f in np.flatnonzero(labels == comp)]
        (eq if size[comp] == 1 else cycles).append(members if size[comp] > 1 else members[0])
    eq.sort()
    cycles.sort()
    # No self-loops exist (every arc changes one strategy), so acyclic = all components singletons.
    return SinkComponents(eq, cycles, acyclic=bool(n_comp == n))


def has_finite_improvement_property(game: Game) -> bool:
    """Whether every better-response path is finite (the better-response graph is acyclic).

    Examples
    --------
    >>> from tavc_sched.games.game import Game
    >>> has_finite_improvement_property(Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False))
    True
    >>> has_finite_improvement_property(Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False))
    False
    """
    game = as_game(game)
    return sink_components(game, "better").acyclic


def draw_response_graph(game: Game, kind: str = "better", ax=None, *, max_profiles: int = 64):
    """Draw a small response graph with matplotlib; sinks green, closed cycles red.

    Returns the matplotlib axes.
    """
    import matplotlib.pyplot as plt

    if game.n_profiles > max_profiles:
        raise TooLargeError(
            f"drawing {game.n_profiles} profiles is unreadable (limit {max_profiles})"
        )
    G = response_graph(game, kind, max_profiles=max_profiles)
    sc = sink_components(game, kind)
    in_cycle = {p for c in sc.cycles for p in c}
    colours = [
        "tab:green" if p in sc.equilibria else "tab:red" if p in in_cycle else "lightgray"
        for p in G
    ]
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 5))
    if game.n_players == 2:
        pos = {p: (p[1], -p[0]) for p in G}  # the payoff-matrix layout: rows down, columns across
    else:
        pos = nx.spring_layout(G, seed=0)
    labels = {p: "[" + ", ".join(game.label(p)) + "]" for p in G}
    nx.draw_networkx(
        G, pos, ax=ax, labels=labels, node_color=colours, node_size=1600, font_size=8,
        arrowsize=15, connectionstyle="arc3,rad=0.15",
    )
    ax.set_title(f"{kind}-response graph (green: equilibria, red: closed cycles)")
    ax.set_axis_off()
    return ax

import itertools

import networkx as nx
import numpy as np
import pytest
from games_helpers import TABLE5, TABLE6, random_game

from tavc_sched._errors import TooLargeError
from tavc_sched.games.congestion import count_game
from tavc_sched.games.potential import exact_potential
from tavc_sched.games.pure import pure_equilibria
from tavc_sched.games.response_graph import (
    has_finite_improvement_property,
    response_arcs,
    response_graph,
    sink_components,
)


def test_table6_cycle_through_all_four_profiles():
    G = response_graph(TABLE6)
    # hand: [k1,k1] -> m2 leaves (1 < 2) -> [k1,k2] -> m1 follows (2 < 4) -> [k2,k2]
    #       -> m2 leaves -> [k2,k1] -> m1 follows -> [k1,k1]
    assert set(G.edges) == {((0, 0), (0, 1)), ((0, 1), (1, 1)), ((1, 1), (1, 0)), ((1, 0), (0, 0))}
    sc = sink_components(TABLE6)
    assert sc.equilibria == [] and sc.cycles == [[(0, 0), (0, 1), (1, 0), (1, 1)]]
    assert not has_finite_improvement_property(TABLE6)


def test_table5_sink_is_the_equilibrium():
    sc = sink_components(TABLE5)
    assert sc.equilibria == [(1, 1)] and sc.cycles == [] and sc.acyclic
    G = response_graph(TABLE5, "best")
    assert [n for n in G if G.out_degree(n) == 0] == [(1, 1)]


def _oracle_sinks(G: nx.DiGraph):
    C = nx.condensation(G)
    sinks = [sorted(C.nodes[c]["members"]) for c in C if C.out_degree(c) == 0]
    return sorted(s[0] for s in sinks if len(s) == 1), sorted(s for s in sinks if len(s) > 1)


@pytest.mark.parametrize("kind", ["better", "best"])
def test_sparse_sinks_match_networkx_condensation(kind):
    rng = np.random.default_rng(11)
    for shape in [(2, 2), (3, 3), (2, 3, 2), (3, 3, 3)]:
        for _ in range(6):
            g = random_game(rng, shape, values=3)
            eq, cyc = _oracle_sinks(response_graph(g, kind))
            sc = sink_components(g, kind)
            assert sc.equilibria == eq == pure_equilibria(g)
            assert sc.cycles == cyc


def _loop_arcs(g, kind):
    """Oracle: every profile, player and other strategy, compared with plain Python loops."""
    out = set()
    for prof in itertools.product(*(range(s) for s in g.shape)):
        for i, s_i in enumerate(g.shape):
            def util(b, prof=prof, i=i):
                dev = list(prof)
                dev[i] = b
                v = float(g.payoffs[(i, *dev)])
                return v if g.maximize else -v
            top = max(util(b) for b in range(s_i))
            for b in range(s_i):
                gain = util(b) - util(prof[i])
                if b != prof[i] and gain > 0 and (kind == "better" or util(b) == top):
                    dev = list(prof)
                    dev[i] = b
                    src = int(np.ravel_multi_index(prof, g.shape))
                    dst = int(np.ravel_multi_index(dev, g.shape))
                    out.add((src, dst, i, gain))
    return out


@pytest.mark.parametrize("kind", ["better", "best"])
def test_response_arcs_match_a_loop_over_profiles(kind):
    # integer payoffs (values=3) make ties, so "best" keeps every tied best reply
    rng = np.random.default_rng(3)
    for shape, values, maximize in [((3, 3, 3), None, True), ((3, 3, 3), 3, True),
                                    ((2, 3, 2), 3, False), ((4, 2), None, False)]:
        g = random_game(rng, shape, values=values, maximize=maximize)
        arcs = response_arcs(g, kind)
        got = set(zip(arcs.source.tolist(), arcs.target.tolist(), arcs.player.tolist(),
                      arcs.gain.tolist(), strict=True))
        assert len(got) == arcs.source.size  # no arc listed twice
        assert got == _loop_arcs(g, kind)


def test_potential_games_have_the_finite_improvement_property():
    rng = np.random.default_rng(8)
    for _ in range(10):
        f = rng.normal(size=(3, 5))
        f[:, 0] = 0
        g = count_game(f)
        assert exact_potential(g) is not None
        assert has_finite_improvement_property(g)


def test_large_games_use_arcs_not_networkx():
    g = count_game(np.hstack([np.zeros((3, 1)), np.ones((3, 11))]))  # 3^11 = 177147 profiles
    with pytest.raises(TooLargeError):
        response_graph(g)


def test_sink_components_on_a_59049_profile_game():
    # Its speed is measured in benchmarks/bench_games.py; here, that it is right.
    rng = np.random.default_rng(0)
    f = np.zeros((10, 3, 11))
    f[:, :, 1:] = -np.sort(rng.random((10, 3, 10)), axis=2)  # player-specific, falling in load
    g = count_game(f)  # 3^10 = 59049 profiles
    sc = sink_components(g)
    assert sc.equilibria == pure_equilibria(g) and sc.equilibria  # Milchtaich: one exists

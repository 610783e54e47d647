"""Benchmarks of Part 3 (games): pure equilibria, response graphs, against pygambit.

Run: ``python benchmarks/bench_games.py [--json] [--no-gambit] [--smoke]`` (one core: BLAS
threads are pinned to 1 before numpy is imported; ``--smoke``: the same keys on small games,
8 x 3 for the 12 x 3 rows and so on, each timed once: does it still run?). Targets from the
issue:

* pure equilibria of a 12-player, 3-strategy game (531,441 profiles) in <= 0.5 s;
* the ratio against pygambit's ``enumpure_solve`` on the same kind of game with 10
  players and 3 strategies (59,049 profiles), measured in the same run;
* response graphs (arcs, sink components) of games up to 10^5 profiles.

The games are count-based and player-specific (each robot has its own payoff per class
and load, falling in load), like heterogeneous robots on circuits; they have pure
equilibria (Milchtaich 1996), so both methods have something to find.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from tavc_sched.games.congestion import count_game  # noqa: E402
from tavc_sched.games.pure import pure_equilibria  # noqa: E402
from tavc_sched.games.response_graph import response_arcs, response_graph, sink_components  # noqa: E402


def robot_game(n_players: int, n_classes: int, seed: int = 0):
    """Random player-specific count-based game with payoffs falling in load."""
    rng = np.random.default_rng(seed)
    f = np.zeros((n_players, n_classes, n_players + 1))
    f[:, :, 1:] = -np.sort(-rng.uniform(1, 10, size=(n_players, n_classes, n_players)), axis=2)
    return count_game(f)


def best_of(fn, repeat: int = 3) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--no-gambit", action="store_true")
    ap.add_argument("--smoke", action="store_true",
                    help="small games, each timed once (the keys name the sizes run)")
    args = ap.parse_args(argv)
    # (players, strategies): the target game, the game against pygambit, the response
    # graphs, the networkx graph; each key names the size it ran.
    big, mid, graphs, nx = ((8, 3), (6, 3), ((6, 3), (8, 2), (5, 4)), (6, 3)) if args.smoke \
        else ((12, 3), (10, 3), ((10, 3), (16, 2), (8, 4)), (10, 3))
    repeat = 1 if args.smoke else 3
    res: dict = {}

    b = "{}x{}".format(*big)
    t0 = time.perf_counter()
    g12 = robot_game(*big)
    res[f"build_{b}_s"] = time.perf_counter() - t0
    res[f"pure_{b}_s"], eq12 = best_of(lambda: pure_equilibria(g12), repeat)
    res[f"pure_{b}_profiles"] = g12.n_profiles
    res[f"pure_{b}_equilibria"] = len(eq12)
    res[f"pure_{b}_target_met"] = res[f"pure_{b}_s"] <= 0.5

    m = "{}x{}".format(*mid)
    g10 = robot_game(*mid, seed=1)
    res[f"pure_{m}_s"], eq10 = best_of(lambda: pure_equilibria(g10), repeat)
    if not args.no_gambit:
        try:
            from tavc_sched.games.gambit_backend import gambit_pure_equilibria, to_gambit

            t0 = time.perf_counter()
            gg = to_gambit(g10)
            res[f"gambit_build_{m}_s"] = time.perf_counter() - t0
            import pygambit

            res[f"gambit_enumpure_{m}_s"], geq = best_of(lambda: pygambit.nash.enumpure_solve(gg), repeat=1)
            ref = gambit_pure_equilibria(g10)
            res["gambit_agrees"] = ref == eq10
            res[f"ratio_gambit_over_ours_{m}"] = res[f"gambit_enumpure_{m}_s"] / res[f"pure_{m}_s"]
        except Exception as exc:  # noqa: BLE001 - report, do not crash the benchmark
            res["gambit_error"] = repr(exc)

    for n, k in graphs:
        g = robot_game(n, k, seed=2)
        res[f"arcs_{n}x{k}_s"], arcs = best_of(lambda g=g: response_arcs(g), repeat=1)
        res[f"arcs_{n}x{k}_count"] = int(arcs.source.size)
        res[f"sinks_{n}x{k}_s"], sc = best_of(lambda g=g: sink_components(g), repeat=1)
        res[f"sinks_{n}x{k}_profiles"] = g.n_profiles
        res[f"sinks_{n}x{k}_equilibria"] = len(sc.equilibria)
    x = "{}x{}".format(*nx)
    g = robot_game(*nx, seed=3)
    res[f"networkx_graph_{x}_s"], G = best_of(lambda: response_graph(g), repeat=1)
    res[f"networkx_graph_{x}_edges"] = G.number_of_edges()
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        for key, val in res.items():
            print(f"{key:32s} {val:.4f}" if isinstance(val, float) else f"{key:32s} {val}")
    return res


if __name__ == "__main__":
    main()

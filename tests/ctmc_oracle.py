"""An exact solution of a closed queueing network's continuous-time Markov chain.

The oracle of the MVA tests and of the queueing engine's throughput (independent of
both: it enumerates the states, builds the generator and solves pi Q = 0).
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg


def _compositions(n: int, parts: int):
    """All ways to put n indistinguishable customers into `parts` stations."""
    for cuts in itertools.combinations(range(n + parts - 1), parts - 1):
        bounds = (-1, *cuts, n + parts - 1)
        yield tuple(bounds[i + 1] - bounds[i] - 1 for i in range(parts))


def ctmc_oracle(kinds, service, routing, population, alphas=None):
    """Solve the network's CTMC exactly.

    kinds[i] in delay/fcfs/ld; service[i][c] mean time per visit; routing[c] an MxM
    stochastic matrix; alphas[i] a function n -> speed-up for ld stations. FCFS stations
    with several classes serve in processor sharing (the discipline product-form MVA is
    exact for when demands differ by class). Returns (visit-normalised class throughput
    at station 0, mean queue lengths (M, C), busy probabilities (M,)).
    """
    m, c_count = len(kinds), len(population)
    service = np.asarray(service, dtype=float)
    alphas = alphas or {}
    per_class = [list(_compositions(n, m)) for n in population]
    states = [np.array(s).T for s in itertools.product(*per_class)]   # (M, C)
    index = {s.tobytes(): k for k, s in enumerate(states)}
    gen = np.zeros((len(states), len(states)))
    for k, s in enumerate(states):
        for i in range(m):
            n_i = s[i].sum()
            for c in range(c_count):
                if s[i, c] == 0:
                    continue
                mu = 1.0 / service[i, c]
                if kinds[i] == "delay":
                    rate = s[i, c] * mu
                elif kinds[i] == "fcfs":
                    rate = s[i, c] / n_i * mu
                else:
                    rate = s[i, c] / n_i * alphas[i](n_i) * mu
                for j in range(m):
                    p = routing[c][i][j]
                    if p == 0:
                        continue
                    t = s.copy()
                    t[i, c] -= 1
                    t[j, c] += 1
                    gen[k, index[t.tobytes()]] += rate * p
    np.fill_diagonal(gen, -gen.sum(axis=1))
    # pi G = 0 with sum(pi) = 1: replace one balance equation by the normalisation.
    a = gen.T.copy()
    a[-1] = 1.0
    b = np.zeros(len(states))
    b[-1] = 1.0
    pi = scipy.linalg.solve(a, b)
    queue = sum(p * s for p, s in zip(pi, states, strict=True))
    busy = np.array([sum(p for p, s in zip(pi, states, strict=True) if s[i].sum() > 0)
                     for i in range(m)])
    # class-c completions at station 0 per second, then per visit to station 0.
    thr = np.zeros(c_count)
    for p, s in zip(pi, states, strict=True):
        n0 = s[0].sum()
        for c in range(c_count):
            if s[0, c]:
                mu = 1.0 / service[0, c]
                if kinds[0] == "delay":
                    thr[c] += p * s[0, c] * mu
                elif kinds[0] == "fcfs":
                    thr[c] += p * s[0, c] / n0 * mu
                else:
                    thr[c] += p * s[0, c] / n0 * alphas[0](n0) * mu
    return thr, queue, busy

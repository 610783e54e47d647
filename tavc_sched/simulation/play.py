"""Learners playing any problem's class game in continuous time (rate semantics).

The circuits of the queueing and spatial backends are one way to produce processing
times; a :class:`~tavc_sched.model.Problem` with a class-level interaction (a table such
as the paper's Tables 5 and 6, count-based, composition, ...) is another. Here every
machine repeatedly picks a class with its learner and processes one unit-work task of it.
While the class-allocation ``A`` holds, machine j's task progresses at rate
``1 / g_j(A)``; when it completes after time ``t``, the machine is rewarded ``w_k / t``
(paper Eq. 8), its learner updates (state = the class of its last task) and it picks
again. This is how §7.2's claims -- learners settle on [k2, k2] in Table 5 and never
settle in Table 6 -- are played out rather than only analysed.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import pandas as pd

from tavc_sched._rng import RngLike, as_generator
from tavc_sched.model import Problem
from tavc_sched.simulation.learners import make_learner
from tavc_sched.simulation.scenario import LearnerSpec


@dataclass(frozen=True)
class PlayResult:
    """Time spent in each class-allocation, and how often machines switched class.

    ``shares`` maps an allocation label such as ``"[k2, k2]"`` to its share of the window
    (in percent); ``switch_rate`` is the fraction of completions in the window after which
    the machine picked a different class. Settled ε-greedy learners switch at about
    ``ε (K - 1) / K`` (exploration alone); learners that never settle switch more.
    """

    shares: pd.Series
    switch_rate: float
    completions: int
    window: tuple[float, float]

    @property
    def modal(self) -> str:
        return str(self.shares.idxmax())


def _label(problem: Problem, alloc: tuple[int, ...]) -> str:
    return "[" + ", ".join(problem.class_name(k) for k in alloc) + "]"


def play(
    problem: Problem,
    learner: LearnerSpec | None = None,
    *,
    completions: int = 20_000,
    warmup: float = 0.5,
    rng: RngLike = None,
) -> PlayResult:
    """Let one learner per machine play the problem's class game in continuous time.

    Parameters
    ----------
    problem
        Any problem whose interaction defines class times (``problem.class_time``).
    learner
        Learner spec (default: the paper's Q-learning with ε = 0.1 and ``reward_scale``
        1, since the problem's times carry no physical unit).
    completions
        Number of task completions to simulate in all.
    warmup
        Fraction of the run (by completions) left out of the shares.

    Examples
    --------
    Hand-coded [k1, k2] on Table 5 (m1 takes 5 per task, m2 takes 2): 7000 completions
    at 1/5 + 1/2 = 0.7 per time unit take about 10000 units, all in [k1, k2].

    >>> from tavc_sched.model import load_problem, model_path
    >>> fixed = LearnerSpec(kind="fixed", counts=(1, 1))
    >>> r = play(load_problem(model_path("paper/table5.toml")), fixed, completions=7000, warmup=0, rng=1)
    >>> r.shares.to_dict(), round(r.window[1], -2)
    ({'[k1, k2]': 100.0}, 10000.0)
    """
    spec = learner if learner is not None else LearnerSpec(reward_scale=1.0)
    gen = as_generator(rng)
    m, K = problem.m, problem.K
    agents = make_learner(spec, K, list(range(m)), gen)
    values = problem.values
    state = [-1] * m
    alloc = [agents.choose(j, -1) for j in range(m)]
    # Plain floats, not arrays: a game has a handful of machines, and numpy's per-call
    # cost on arrays of two was most of a step. Each element gets the same IEEE
    # operations as the array code did, so the run is the same to the last bit.
    progress = [0.0] * m
    started = [0.0] * m
    machines = range(m)
    now = 0.0
    time_in: Counter[str] = Counter()
    switches = 0
    start_count = int(warmup * completions)
    window_start = None
    # A game has few allocations and a run visits them thousands of times: each one's
    # rates and label are computed once (the same floats, so the same run).
    seen: dict[tuple[int, ...], tuple[list[float], str]] = {}
    for done in range(completions):
        a = tuple(alloc)
        if a not in seen:
            seen[a] = ([1.0 / float(problem.class_time(a[j], j, a)) for j in machines],
                       _label(problem, a))
        rates, label = seen[a]
        dt = [(1.0 - progress[i]) / rates[i] for i in machines]
        step = min(dt)
        j = dt.index(step)  # the first machine to finish, as np.argmin picks
        if done >= start_count:
            window_start = now if window_start is None else window_start
            time_in[label] += step
        now += step
        progress = [progress[i] + rates[i] * step for i in machines]
        k = a[j]
        t = now - started[j]
        agents.observe(j, state[j], k, values[k] / t, k)
        state[j] = k
        alloc[j] = agents.choose(j, k)
        progress[j] = 0.0
        started[j] = now
        if done >= start_count and alloc[j] != k:
            switches += 1
    total = sum(time_in.values())
    shares = pd.Series({lab: 100.0 * v / total for lab, v in time_in.items()}).sort_values(ascending=False)
    counted = max(completions - start_count, 1)
    return PlayResult(shares, switches / counted, completions, (float(window_start or 0.0), now))

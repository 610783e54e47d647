"""Slot values (paper §4.2, Eqs. 4-5) and the allocations they predict.

``c[k, n]`` is the task completion frequency of class ``k`` with ``n`` identical robots
on it (``c[k, 0] = 0``). The *slot value* of the n-th robot on class k is what that robot
adds to the value completed per unit time,

    s[k, n] = w_k (c[k, n] - c[k, n-1])                                   (Eq. 4)

and the throughput of an allocation with ``n_k`` robots on class ``k`` is the sum of the
filled slots, ``T = sum_k sum_{n <= n_k} s[k, n] = sum_k w_k c[k, n_k]`` (Eq. 5).

Optimal allocation. Maximising ``T`` over count vectors with ``sum n_k = N`` is a
separable resource allocation problem. When every class's slot values decrease in
``n`` (diminishing returns), filling the ``N`` most valuable slots one by one is optimal
— the paper's "allocate robots to service-slots in order of decreasing slot value".
When they do not (synergy: a second robot that clears the path for the first), greedy
can be wrong, and we use an exact dynamic programme over classes, ``O(K N^2)``.

Equilibrium is not slot optimality. A learner rewarded ``w / t`` (Eq. 8) on a class with
``n`` robots earns on average ``w_k c[k, n] / n`` (its share), not the marginal ``s[k, n]``.
Learners therefore drift to a Nash equilibrium of the game with those *average*
payoffs, which can be worse than the slot optimum; :func:`slot_report` gives both and
the price of anarchy ``T_opt / T_worst-equilibrium``.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from math import comb

import numpy as np

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.games.game import as_game
from tavc_sched.model._check import check_bool, check_int_sequence, check_scalar
from tavc_sched.model.interaction import completion_frequencies

Counts = tuple[int, ...]


def _check_c(c: np.ndarray, w: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    try:
        c = np.asarray(c, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"c must be a (K, N+1) table of numbers, got {type(c).__name__} {c!r}") from None
    if c.ndim != 2 or c.shape[1] < 2:
        raise ModelError(f"c must have shape (K, N+1) with c[:, 0] = 0, got {c.shape}", key="c")
    if np.any(c[:, 0] != 0):
        raise ModelError("c[:, 0] must be 0 (no robots complete nothing)", key="c")
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        raise ModelError("completion frequencies must be finite and non-negative", key="c")
    if w is None:
        w = np.ones(c.shape[0])
    else:
        try:
            w = np.asarray(w, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"w must be one number per class, got {type(w).__name__} {w!r}") from None
    if w.shape != (c.shape[0],):
        raise ModelError(f"need one value per class ({c.shape[0]}), got {w.shape}", key="values")
    if not np.all(np.isfinite(w)):
        raise ModelError(f"class values must be finite, got {w.tolist()}", key="values")
    return c, w


def _check_robots(c: np.ndarray, n_robots: object, allow_idle: object) -> int:
    """``n_robots``: an integer 0..(what c covers per class x K); ``allow_idle``: a bool."""
    check_bool(allow_idle, "allow_idle")
    K, N1 = c.shape
    check_scalar(n_robots, "n_robots", int, min_val=0)
    if n_robots > (N1 - 1) * K:
        raise ModelError(f"{n_robots} robots but c only covers {N1 - 1} per class "
                         f"({K} classes: at most {(N1 - 1) * K})", key="n_robots")
    return int(n_robots)


def _check_counts(c: np.ndarray, counts: object, name: str = "counts") -> tuple[int, ...]:
    """Robots per class: K integers, each 0..N (the columns c covers)."""
    K, N1 = c.shape
    out = check_int_sequence(counts, name, K, what="class")
    for k, n in enumerate(out):
        if not 0 <= n < N1:
            raise ModelError(f"expected 0..{N1 - 1} robots (the counts c covers), got {n}",
                             key=f"{name}[{k}]")
    return out


def frequencies_from_times(t: Sequence[Sequence[float]]) -> np.ndarray:
    """``c[k, n] = n / t[k][n-1]`` from mean traversal times with n robots (n = 1..N).

    Examples
    --------
    >>> frequencies_from_times([[2.0, 4.0]]).tolist()
    [[0.0, 0.5, 0.5]]
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 2 or np.any(t <= 0):
        raise ModelError("traversal times must be a (K, N) table of positive numbers", key="t")
    return completion_frequencies(t)


def slot_values(c: np.ndarray, w: Sequence[float] | None = None) -> np.ndarray:
    """Slot values ``s[k, n] = w_k (c[k, n] - c[k, n-1])`` (Eq. 4); column 0 is 0.

    Examples
    --------
    >>> slot_values(np.array([[0, 1.0, 1.8, 2.1]]), [10]).round(6).tolist()
    [[0.0, 10.0, 8.0, 3.0]]
    """
    c, w = _check_c(c, w)
    s = np.zeros_like(c)
    s[:, 1:] = w[:, None] * np.diff(c, axis=1)
    return s


def throughput(c: np.ndarray, w: Sequence[float], counts: Sequence[int]) -> float:
    """Value completed per unit time, ``T = sum_k w_k c[k, n_k]`` (Eq. 5).

    Examples
    --------
    >>> throughput(np.array([[0, 1.0, 1.8], [0, 1.0, 1.5]]), [2, 1], (1, 1))
    3.0
    """
    c, w = _check_c(c, w)
    counts = _check_counts(c, counts)
    return float(sum(w[k] * c[k, n] for k, n in enumerate(counts)))


def average_rewards(c: np.ndarray, w: Sequence[float]) -> np.ndarray:
    """Average reward per robot ``w_k c[k, n] / n`` (= ``w_k / t[k, n]``); column 0 is NaN."""
    c, w = _check_c(c, w)
    a = np.full_like(c, np.nan)
    n = np.arange(1, c.shape[1])
    a[:, 1:] = w[:, None] * c[:, 1:] / n
    return a


def decreasing(s: np.ndarray, *, tol: float = 1e-12) -> bool:
    """Whether every class's slot values are non-increasing in n (greedy is then optimal)."""
    d = np.diff(np.asarray(s, float)[:, 1:], axis=1)
    return bool(np.all(d <= tol * max(1.0, float(np.abs(s).max()))))


@dataclass(frozen=True)
class Saturation:
    """Which tasks are saturated at an allocation (all unfilled slots negative)."""

    tasks: tuple[bool, ...]
    first_negative: tuple[int | None, ...]

    @property
    def system(self) -> bool:
        """The system is saturated when every task is."""
        return all(self.tasks)


def saturation(s: np.ndarray, counts: Sequence[int] | None = None) -> Saturation:
    """Saturation in the paper's sense (§4.2).

    A task is saturated at ``counts`` when all its available (unfilled) slots have
    negative value; the system is saturated when all tasks are. ``first_negative[k]``
    is the smallest ``n`` from which every slot of class ``k`` is negative (``None`` if
    the last slot is not negative). Without ``counts`` the allocation is empty.

    Examples
    --------
    >>> s = slot_values(np.array([[0, 1.0, 1.5, 1.4], [0, 1.0, 1.9, 2.7]]))
    >>> sat = saturation(s, (2, 1))
    >>> sat.tasks, sat.system, sat.first_negative
    ((True, False), False, (3, None))
    """
    s = np.asarray(s, float)
    K, N1 = s.shape
    counts = tuple(counts) if counts is not None else (0,) * K
    tasks = tuple(bool(counts[k] < N1 - 1 and np.all(s[k, counts[k] + 1:] < 0)) for k in range(K))
    first = []
    for k in range(K):
        neg = s[k, 1:] < 0
        if not neg[-1]:
            first.append(None)
            continue
        n = len(neg)
        while n > 0 and neg[n - 1]:
            n -= 1
        first.append(n + 1)
    return Saturation(tasks, tuple(first))


def compositions(total: int, parts: int, *, allow_less: bool = False) -> Iterator[Counts]:
    """All count vectors of ``parts`` non-negative integers summing to ``total`` (or at most)."""
    if parts == 1:
        for x in range(0 if allow_less else total, total + 1):
            yield (x,)
        return
    for first in range(total + 1):
        for rest in compositions(total - first, parts - 1, allow_less=allow_less):
            yield (first, *rest)


@dataclass(frozen=True)
class SlotAllocation:
    """An allocation as robots per class, with its throughput and how it was found."""

    counts: Counts
    throughput: float
    method: str


def greedy_allocation(c: np.ndarray, w: Sequence[float], n_robots: int, *, allow_idle: bool = False) -> SlotAllocation:
    """Fill slots in order of decreasing value (optimal when slot values decrease).

    Each step puts one robot on the class whose *next* slot is worth most; with
    ``allow_idle`` it stops when that slot would be negative. Ties go to the lower
    class index.

    Examples
    --------
    >>> c = np.array([[0, 1.0, 1.8, 2.1], [0, 1.0, 1.5, 1.6]])
    >>> greedy_allocation(c, [1, 1], 3).counts
    (2, 1)
    """
    c, w = _check_c(c, w)
    n_robots = _check_robots(c, n_robots, allow_idle)
    s = slot_values(c, w)
    K, N1 = c.shape
    counts = [0] * K
    for _ in range(n_robots):
        nxt = [s[k, counts[k] + 1] if counts[k] + 1 < N1 else -np.inf for k in range(K)]
        k = int(np.argmax(nxt))
        if allow_idle and nxt[k] < 0:
            break
        counts[k] += 1
    return SlotAllocation(tuple(counts), throughput(c, w, counts), "greedy")


def dp_allocation(c: np.ndarray, w: Sequence[float], n_robots: int, *, allow_idle: bool = False) -> SlotAllocation:
    """Exact optimum by dynamic programming over classes (any slot-value shape).

    ``best[k][r]`` = highest value of classes ``0..k-1`` with ``r`` robots on them;
    ``best[k+1][r] = max_n best[k][r-n] + w_k c[k, n]``.

    Examples
    --------
    Synergy: the second robot on class 0 is worth more than the first, so greedy (which
    takes class 1's first slot) is wrong and the programme is right.

    >>> c = np.array([[0, 1.0, 3.0], [0, 1.5, 2.0]])
    >>> greedy_allocation(c, [1, 1], 2).counts, dp_allocation(c, [1, 1], 2).counts
    ((1, 1), (2, 0))
    """
    c, w = _check_c(c, w)
    n_robots = _check_robots(c, n_robots, allow_idle)
    K, N1 = c.shape
    R = n_robots
    best = np.full((K + 1, R + 1), -np.inf)
    best[0, 0] = 0.0
    choice = np.zeros((K + 1, R + 1), dtype=int)
    for k in range(K):
        for r in range(R + 1):
            for n in range(min(r, N1 - 1) + 1):
                if best[k, r - n] == -np.inf:
                    continue
                v = best[k, r - n] + w[k] * c[k, n]
                if v > best[k + 1, r] + 1e-12 * max(1.0, abs(v)):
                    best[k + 1, r] = v
                    choice[k + 1, r] = n
    r = int(np.argmax(best[K])) if allow_idle else R
    counts = [0] * K
    for k in range(K, 0, -1):
        counts[k - 1] = int(choice[k, r])
        r -= counts[k - 1]
    return SlotAllocation(tuple(counts), throughput(c, w, counts), "dp")


def brute_force_allocations(c: np.ndarray, w: Sequence[float], n_robots: int, *, allow_idle: bool = False) -> list[SlotAllocation]:
    """Every count vector with its throughput, best first (for tests and small cases)."""
    c, w = _check_c(c, w)
    n_robots = _check_robots(c, n_robots, allow_idle)
    K, N1 = c.shape
    out = [
        SlotAllocation(n, throughput(c, w, n), "brute")
        for n in compositions(n_robots, K, allow_less=allow_idle)
        if max(n) < N1
    ]
    out.sort(key=lambda a: -a.throughput)
    return out


def optimal_allocation(
    c: np.ndarray, w: Sequence[float], n_robots: int, *, method: str = "auto", allow_idle: bool = False
) -> SlotAllocation:
    """Slot-optimal allocation of ``n_robots`` identical robots.

    ``method="auto"`` uses greedy slot filling when slot values decrease and the dynamic
    programme otherwise; ``"greedy"``, ``"dp"``, ``"brute"`` force one.

    Examples
    --------
    The paper's validation set-up (identical circuits, w = 2200, 2000) with a plausible
    interference profile: the optimum is three robots on each circuit.

    >>> t = [[60, 62, 66, 75, 90, 110]] * 2
    >>> optimal_allocation(frequencies_from_times(t), [2200, 2000], 6).counts
    (3, 3)
    """
    if method == "auto":
        method = "greedy" if decreasing(slot_values(c, w)) else "dp"
    if method == "greedy":
        return greedy_allocation(c, w, n_robots, allow_idle=allow_idle)
    if method == "dp":
        return dp_allocation(c, w, n_robots, allow_idle=allow_idle)
    if method == "brute":
        return brute_force_allocations(c, w, n_robots, allow_idle=allow_idle)[0]
    raise ModelError(f"unknown method {method!r}; expected auto, greedy, dp or brute", key="method")


def equilibrium_allocations(
    c: np.ndarray, w: Sequence[float], n_robots: int, *, allow_idle: bool = False, max_count_vectors: int = 2_000_000
) -> list[Counts]:
    """Pure equilibria (as counts) of identical robots rewarded the average ``w_k c[k,n]/n``.

    ``counts`` is an equilibrium when no robot gains by moving: for every occupied
    class ``k`` and any other ``k'``, ``a[k, n_k] >= a[k', n_k' + 1]``; with idling,
    occupied classes must pay ``>= 0`` and idle robots must not gain by joining.

    Examples
    --------
    >>> t = [[60, 62, 66, 75, 90, 110]] * 2
    >>> equilibrium_allocations(frequencies_from_times(t), [2200, 2000], 6)
    [(3, 3)]
    """
    c, w = _check_c(c, w)
    n_robots = _check_robots(c, n_robots, allow_idle)
    a = average_rewards(c, w)
    K, N1 = c.shape
    if comb(n_robots + K, K) > max_count_vectors:
        raise TooLargeError(f"about {comb(n_robots + K, K)} count vectors to check")
    tol = 1e-12 * max(1.0, float(np.nanmax(np.abs(a))))
    out = []
    for n in compositions(n_robots, K, allow_less=allow_idle):
        if max(n) >= N1:
            continue
        idle = n_robots - sum(n)
        join = [a[k, n[k] + 1] if n[k] + 1 < N1 else -np.inf for k in range(K)]
        ok = True
        for k in range(K):
            if n[k] == 0:
                continue
            here = a[k, n[k]]
            if any(join[j] > here + tol for j in range(K) if j != k) or (allow_idle and here < -tol):
                ok = False
                break
        if ok and idle and max(join) > tol:
            ok = False
        if ok:
            out.append(n)
    return out


@dataclass(frozen=True)
class SlotReport:
    """Slot-optimal allocation beside the average-reward equilibria (never conflated)."""

    slot_values: np.ndarray
    decreasing: bool
    optimum: SlotAllocation
    equilibria: list[SlotAllocation]
    price_of_anarchy: float | None
    price_of_stability: float | None
    saturation: Saturation

    def to_dict(self, names: Sequence[str] | None = None) -> dict:
        """The report as JSON-able data (``tavc slots --json``'s keys from
        ``slot_values`` on); ``names`` names the classes (default ``k1``, ``k2``, ...).
        A state is written ``n_1:n_2:...``; slot values are for ``n = 1..N``.

        Examples
        --------
        >>> r = slot_report(np.array([[0, 3.0, 4.0], [0, 1.9, 2.0]]), [1, 1], 2)
        >>> d = r.to_dict(["a", "b"])
        >>> d["slot_optimal"]["state"], [e["state"] for e in d["equilibria_average_reward"]]
        ('1:1', ['2:0'])
        """
        names = list(names) if names is not None else [f"k{k + 1}" for k in
                                                        range(self.slot_values.shape[0])]

        def state(counts: Sequence[int]) -> str:
            return ":".join(map(str, counts))

        return {
            "slot_values": self.slot_values[:, 1:].tolist(),
            "slot_values_decrease": self.decreasing,
            "method": self.optimum.method,
            "slot_optimal": {"counts": list(self.optimum.counts),
                             "state": state(self.optimum.counts),
                             "throughput": self.optimum.throughput},
            "equilibria_average_reward": [
                {"counts": list(e.counts), "state": state(e.counts), "throughput": e.throughput}
                for e in self.equilibria],
            "price_of_anarchy": self.price_of_anarchy,
            "price_of_stability": self.price_of_stability,
            "saturated_tasks": [n for n, s in zip(names, self.saturation.tasks, strict=True) if s],
            "system_saturated": self.saturation.system,
        }


def slot_report(c: np.ndarray, w: Sequence[float], n_robots: int, *, allow_idle: bool = False) -> SlotReport:
    """Slot values, slot optimum, average-reward equilibria and the gap between them.

    Examples
    --------
    Two robots. One per class gives T = 3 + 1.9 = 4.9, the optimum; but then the robot
    on class 1 earns 1.9 while joining class 0 would pay it 4/2 = 2 on average, so it
    moves, and both crowd class 0 (T = 4, each earns 2 > 1.9 alone on class 1).

    >>> c = np.array([[0, 3.0, 4.0], [0, 1.9, 2.0]])
    >>> r = slot_report(c, [1, 1], 2)
    >>> r.optimum.counts, [e.counts for e in r.equilibria]
    ((1, 1), [(2, 0)])
    >>> round(r.price_of_anarchy, 4)   # 4.9 / 4.0
    1.225
    """
    c, w = _check_c(c, w)
    n_robots = _check_robots(c, n_robots, allow_idle)
    s = slot_values(c, w)
    opt = optimal_allocation(c, w, n_robots, allow_idle=allow_idle)
    eq = [SlotAllocation(n, throughput(c, w, n), "equilibrium") for n in equilibrium_allocations(c, w, n_robots, allow_idle=allow_idle)]
    poa = pos = None
    if eq:
        worst = min(e.throughput for e in eq)
        best = max(e.throughput for e in eq)
        poa = opt.throughput / worst if worst > 0 else None
        pos = opt.throughput / best if best > 0 else None
    return SlotReport(s, decreasing(s), opt, eq, poa, pos, saturation(s, opt.counts))


def heterogeneous_optimum(game) -> tuple[tuple[int, ...], float]:
    """Throughput-optimal profile for heterogeneous robots, by (vectorised) enumeration.

    ``game`` is a reward game from :func:`~tavc_sched.games.from_problem.game_from_problem`
    (payoff ``w_k / g``): the sum of the robots' reward rates is the value completed per
    unit time, so the slot optimum is the profile of largest welfare. Exact over all
    ``prod s_i`` profiles (use it up to about 10^6).

    Examples
    --------
    >>> from tavc_sched.games.congestion import count_game
    >>> f = np.zeros((2, 2, 3)); f[0, :, 1:] = [[4, 1], [3, 1]]; f[1, :, 1:] = [[2, 1], [1, 1]]
    >>> heterogeneous_optimum(count_game(f))   # robot 0 alone on class 0, robot 1 on class 1
    ((0, 1), 5.0)
    """
    game = as_game(game)
    if not game.maximize:
        raise ModelError("throughput needs a reward game (payoff='reward')", key="payoff")
    total = game.payoffs.sum(axis=0)
    flat = int(np.argmax(total))
    prof = tuple(int(x) for x in np.unravel_index(flat, game.shape))
    return prof, float(total.flat[flat])

"""Equilibria of a scenario: the argument of the paper's §7.2, computed.

"To converge to a stable solution, the TAVC algorithm depends on finding allocations
where no single robot can benefit from unilaterally changing tasks." This module finds
those allocations for a scenario by measuring them.

* **States.** Robots with the same group, speed (and so the same parameters) are
  interchangeable: an allocation is, for every *robot class*, how many of its robots
  serve each circuit. :func:`allocation_states` enumerates them all (6 identical robots
  on two circuits: 7 states ``h:l``; 3 + 3 robots of two speeds: 16 states).
* **Payoffs.** Each state is simulated with every robot held on its circuit (the
  ``pinned`` learner: no learning, no exploration), for ``trials`` trials of ``hours``
  with the scenario's seeds (the same seeds for every state: common random numbers),
  and a warm-up discarded. A robot's payoff is its **mean reward per decision**
  ``E[w / t]`` -- the mean over its traversals of value over traversal time, the number
  its Q-learner estimates (rewards are ``w / t`` per traversal, Eq. 8) -- *not*
  ``w / E[t]`` (its long-run value rate). The two differ when times vary: ``E[1/t] >=
  1/E[t]`` (Jensen), by more for the robots whose times vary more. Means are over
  trials, with ``confidence`` (the paper's 90 %) t intervals.
* **Welfare** is the throughput, value per hour: ``sum n w 3600 / E[t]`` over classes and
  circuits (each robot completes one traversal per mean traversal time).
* **Deviations.** For every state, every class and every robot-move to another circuit:
  the mover's payoff after minus before (paired by trial), with its interval. A move is
  *profitable* when the mean gain is positive; an equilibrium has no profitable move.
* **MVA** (queueing backend): the same states by mean value analysis of each circuit's
  closed network. MVA gives mean traversal times ``E[t]``, hence ``w / E[t]``, never
  ``E[w / t]``; it is reported beside the simulation, labelled so. It is exact for
  exponential times and one speed per circuit; a circuit shared by robots of different
  speeds has class-dependent FCFS service, where MVA is an approximation.

The result's :attr:`ScenarioEquilibria.game` is a :class:`~tavc_sched.games.game.Game`
(players the robots, strategies the circuits, payoffs the measured ``E[w/t]``), so
:func:`~tavc_sched.games.pure.pure_equilibria`, the response graph and the potential
analysis apply to it.

Examples
--------
>>> from tavc_sched.simulation.scenario import Scenario
>>> sc = Scenario.from_mapping({
...     "circuits": [{"name": "a", "value": 100.0, "source": [1, 1], "sink": [6, 1]},
...                  {"name": "b", "value": 50.0, "source": [1, 6], "sink": [6, 6]}],
...     "robots": {"count": 2, "speed": 0.5},
...     "queueing": {"distribution": "deterministic"}})
>>> r = scenario_equilibria(sc, trials=2, hours=0.2, rng=1)
>>> r.labels, [r.labels[s] for s in r.equilibria]
(['2:0', '1:1', '0:2'], ['2:0'])
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from itertools import product
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched._rng import RngLike
from tavc_sched._text import plural
from tavc_sched.games.game import Game
from tavc_sched.simulation.backends import get_backend
from tavc_sched.simulation.batch.runner import trial_seeds
from tavc_sched.simulation.scenario import Scenario

__all__ = [
    "MAX_STATES",
    "MAX_PROFILES",
    "RobotClass",
    "Estimate",
    "Deviation",
    "ScenarioEquilibria",
    "StateMeasurements",
    "robot_classes",
    "allocation_states",
    "count_states",
    "state_label",
    "circuits_of",
    "pinned_scenario",
    "measure_states",
    "mva_states",
    "scenario_equilibria",
]

#: Most allocation states :func:`scenario_equilibria` simulates (each is ``trials`` trials).
MAX_STATES = 1_000
#: Most pure profiles (circuits ** robots) of the robot game it builds; beyond, no game.
MAX_PROFILES = 1 << 16
#: The paper's confidence level.
CONFIDENCE = 0.90

Counts = tuple[tuple[int, ...], ...]  # counts[c][k]: robots of class c on circuit k


@dataclass(frozen=True)
class RobotClass:
    """Interchangeable robots: the same group and speed. ``robots`` are scenario indices."""

    name: str
    group: str | None
    speed: float
    robots: tuple[int, ...]


@dataclass(frozen=True)
class Estimate:
    """A mean over trials with its confidence interval (``None`` with one trial)."""

    mean: float
    low: float | None
    high: float | None
    n: int

    def to_dict(self) -> dict[str, Any]:
        """``{"mean", "ci": [low, high] or None, "trials"}``."""
        ci = None if self.low is None else [self.low, self.high]
        return {"mean": self.mean, "ci": ci, "trials": self.n}


def _estimate(values: np.ndarray, confidence: float) -> Estimate:
    from tavc_sched.simulation.analysis.stats import t_interval

    mean, low, high, n = t_interval(values, confidence)
    if n < 2:
        return Estimate(mean, None, None, n)
    return Estimate(mean, low, high, n)


@dataclass(frozen=True)
class Deviation:
    """One robot of ``robot_class`` moving from circuit ``source`` to ``target``.

    ``gain`` is its payoff in ``to_state`` minus its payoff now (paired by trial);
    ``profitable`` when the mean gain is positive.
    """

    state: int
    to_state: int
    robot_class: int
    source: int
    target: int
    payoff_now: Estimate
    payoff_after: Estimate
    gain: Estimate
    profitable: bool


def robot_classes(scenario: Scenario) -> tuple[RobotClass, ...]:
    """The scenario's robots grouped into classes of interchangeable robots.

    Named by group (``v=<speed>`` for robots without one; both when a group has robots
    of several speeds), in order of first appearance.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [3, 1]}],
    ...     "robots": [{"name": "x", "speed": 0.3, "group": "g"}, {"name": "y", "speed": 0.2},
    ...                {"name": "z", "speed": 0.3, "group": "g"}]})
    >>> [(c.name, c.robots) for c in robot_classes(sc)]
    [('g', (0, 2)), ('v=0.2', (1,))]
    """
    keys: dict[tuple[str | None, float], list[int]] = {}
    for i, r in enumerate(scenario.robots):
        keys.setdefault((r.group, float(r.speed)), []).append(i)
    groups = [g for g, _ in keys]
    out = []
    for (group, speed), robots in keys.items():
        if group is None:
            name = f"v={speed:g}"
        elif groups.count(group) > 1:
            name = f"{group} v={speed:g}"
        else:
            name = group
        out.append(RobotClass(name, group, speed, tuple(robots)))
    return tuple(out)


def _compositions(total: int, parts: int) -> Iterator[tuple[int, ...]]:
    """Ways of putting ``total`` robots on ``parts`` circuits, most on the first first."""
    if parts == 1:
        yield (total,)
        return
    for first in range(total, -1, -1):
        for rest in _compositions(total - first, parts - 1):
            yield (first, *rest)


def count_states(scenario: Scenario) -> int:
    """How many allocation states :func:`allocation_states` would list.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [3, 1]},
    ...                  {"name": "b", "value": 1.0, "source": [1, 5], "sink": [3, 5]}],
    ...     "robots": {"count": 6, "speed": 0.25}})
    >>> count_states(sc)
    7
    """
    k = len(scenario.circuits)
    return math.prod(math.comb(len(c.robots) + k - 1, k - 1) for c in robot_classes(scenario))


def allocation_states(scenario: Scenario, *, max_states: int = MAX_STATES) -> list[Counts]:
    """Every allocation up to interchangeable robots: ``counts[c][k]`` per state.

    States run from "all on the first circuit" down, class by class (the first class
    varies slowest). More than ``max_states`` raises :class:`TooLargeError`.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [3, 1]},
    ...                  {"name": "b", "value": 1.0, "source": [1, 5], "sink": [3, 5]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> allocation_states(sc)
    [((2, 0),), ((1, 1),), ((0, 2),)]
    """
    n = count_states(scenario)
    if n > max_states:
        raise TooLargeError(
            f"{scenario.file or scenario.name}: {plural(len(scenario.robots), 'robot')} in "
            f"{plural(len(robot_classes(scenario)), 'class')} on "
            f"{plural(len(scenario.circuits), 'circuit')} have "
            f"{n:,} allocation states, each simulated separately; at most {max_states:,}")
    k = len(scenario.circuits)
    per_class = [list(_compositions(len(c.robots), k)) for c in robot_classes(scenario)]
    return [tuple(s) for s in product(*per_class)]


def state_label(counts: Counts) -> str:
    """``h:l`` (one class: robots per circuit), ``f:s`` (classes on two circuits:
    robots of each class on the first circuit), else ``a/b/..`` per class joined by ``:``.

    Examples
    --------
    >>> state_label(((3, 3),)), state_label(((3, 0), (1, 2))), state_label(((1, 1, 0), (0, 0, 2)))
    ('3:3', '3:1', '1/1/0:0/0/2')
    """
    if len(counts) == 1:
        return ":".join(map(str, counts[0]))
    if len(counts[0]) == 2:
        return ":".join(str(c[0]) for c in counts)
    return ":".join("/".join(map(str, c)) for c in counts)


def circuits_of(classes: Sequence[RobotClass], counts: Counts, n_robots: int) -> list[int]:
    """Each robot's circuit in a state: a class's first robots on the first circuit.

    Examples
    --------
    >>> cls = (RobotClass("a", None, 0.3, (0, 2)), RobotClass("b", None, 0.2, (1,)))
    >>> circuits_of(cls, ((1, 1), (0, 1)), 3)
    [0, 1, 1]
    """
    out = [0] * n_robots
    for cl, row in zip(classes, counts, strict=True):
        ks = [k for k, n in enumerate(row) for _ in range(n)]
        for robot, k in zip(cl.robots, ks, strict=True):
            out[robot] = k
    return out


def pinned_scenario(scenario: Scenario, circuits: Sequence[int]) -> Scenario:
    """A copy of ``scenario`` with robot ``i`` held on circuit ``circuits[i]``.

    Each robot starts at its circuit's sink; the learner is ``pinned`` (no learning, no
    exploration); events are dropped (a breakdown or an arrival would change the state).

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [3, 1]},
    ...                  {"name": "b", "value": 1.0, "source": [1, 5], "sink": [3, 5]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> p = pinned_scenario(sc, [1, 0])
    >>> p.learner.kind, [r.start for r in p.robots]
    ('pinned', ['b', 'a'])
    """
    if len(circuits) != len(scenario.robots):
        raise ModelError(f"expected one circuit per robot ({len(scenario.robots)}), got "
                         f"{len(circuits)}", key="circuits")
    data = scenario.to_mapping()
    for robot, k in zip(data["robots"], circuits, strict=True):
        robot["start"] = scenario.circuit_names[k]
    data["events"] = []
    data["learner"] = {"kind": "pinned", "params": {"circuits": [int(k) for k in circuits]}}
    return Scenario.from_mapping(data, file=scenario.file)


@dataclass(frozen=True)
class StateMeasurements:
    """Per-trial measurements of :func:`measure_states`: arrays of shape (S, C, K, T)
    (state, robot class, circuit, trial; NaN where the class has no robot on the circuit)
    and (S, T)."""

    reward: np.ndarray      # mean w/t of a class-c robot on circuit k
    duration: np.ndarray    # mean traversal time of a class-c robot on circuit k
    throughput: np.ndarray  # value per hour of the state


def _trial_means(log: Any, robot_class: np.ndarray, shape: tuple[int, int], warmup_s: float,
                 ) -> tuple[np.ndarray, np.ndarray]:
    tr = log.traversals
    tr = tr[tr["start_s"] >= warmup_s]
    cls = robot_class[tr["robot"].to_numpy()]
    k = tr["circuit"].to_numpy()
    reward, duration = np.full(shape, np.nan), np.full(shape, np.nan)
    code = cls * shape[1] + k
    n = np.bincount(code, minlength=shape[0] * shape[1]).reshape(shape)
    for name, out in (("reward", reward), ("duration_s", duration)):
        total = np.bincount(code, weights=tr[name].to_numpy(), minlength=n.size).reshape(shape)
        np.divide(total, n, out=out, where=n > 0)
    return reward, duration


def measure_states(scenario: Scenario, states: Sequence[Counts], *, backend: str = "queueing",
                   trials: int = 8, hours: float = 20.0, warmup_hours: float = 0.25,
                   rng: RngLike = None,
                   progress: Callable[[int, int], None] | None = None) -> StateMeasurements:
    """Simulate every state pinned, ``trials`` trials each, the same seeds for all.

    Returns per-trial means of ``w / t`` and of traversal times for each class and
    circuit (traversals starting after the warm-up), and each state's throughput.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 100.0, "source": [1, 1], "sink": [6, 1]}],
    ...     "robots": {"count": 1, "speed": 0.5},
    ...     "queueing": {"distribution": "deterministic",
    ...                  "service": {"a": {"source": 2.0, "sink": 2.0}}}})
    >>> m = measure_states(sc, [((1,),)], trials=1, hours=0.1, warmup_hours=0.0, rng=1)
    >>> m.duration[0, 0, 0].tolist()           # legs 2 x 4 m / 0.5 m/s, services 2 x 1 s
    [18.0]
    """
    classes = robot_classes(scenario)
    n_c, n_k = len(classes), len(scenario.circuits)
    robot_class = np.zeros(len(scenario.robots), dtype=int)
    for c, cl in enumerate(classes):
        robot_class[list(cl.robots)] = c
    values = np.array([c.value for c in scenario.circuits])
    seeds = trial_seeds(scenario.seed if rng is None else rng, trials)
    run = get_backend(backend).run_seeds
    reward = np.full((len(states), n_c, n_k, trials), np.nan)
    duration = np.full_like(reward, np.nan)
    for s, counts in enumerate(states):
        pinned = pinned_scenario(scenario, circuits_of(classes, counts, len(scenario.robots)))
        for t, log in enumerate(run(pinned, seeds, hours=hours)):
            reward[s, ..., t], duration[s, ..., t] = _trial_means(
                log, robot_class, (n_c, n_k), warmup_hours * 3600.0)
        missing = [(classes[c].name, scenario.circuit_names[k])
                   for c in range(n_c) for k in range(n_k)
                   if counts[c][k] and np.isnan(reward[s, c, k]).any()]
        if missing:
            raise ModelError(
                f"state {state_label(counts)}: no traversal of {missing[0][0]} robots on "
                f"{missing[0][1]!r} after the {warmup_hours:g} h warm-up of a {hours:g} h trial; "
                "run longer", file=scenario.file, key="hours")
        if progress is not None:
            progress(s + 1, len(states))
    n = np.array(states, dtype=float)[..., None]                      # (S, C, K, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(n > 0, n * 3600.0 / duration, 0.0)
    throughput = (rate * values[None, None, :, None]).sum(axis=(1, 2))
    return StateMeasurements(reward, duration, throughput)


def mva_states(scenario: Scenario, states: Sequence[Counts]) -> tuple[np.ndarray, np.ndarray]:
    """Mean traversal times by MVA: ``t[s, c, k]`` (NaN where no robot) and throughput.

    Each circuit is solved as the closed network of the robots on it (one class per
    speed, :func:`~tavc_sched.simulation.theory.queueing_model.mixed_circuit_mva`);
    circuits do not interact in the queueing model of pinned robots.

    Examples
    --------
    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 100.0, "source": [1, 1], "sink": [6, 1]}],
    ...     "robots": {"count": 1, "speed": 0.5},
    ...     "queueing": {"service": {"a": {"source": 2.0, "sink": 2.0}}}})
    >>> t, value_per_h = mva_states(sc, [((1,),)])
    >>> float(t[0, 0, 0]), float(value_per_h[0])       # 100 x 3600 / 18
    (18.0, 20000.0)
    """
    from tavc_sched.simulation.theory.queueing_model import mixed_circuit_mva

    classes = robot_classes(scenario)
    n_k = len(scenario.circuits)
    values = np.array([c.value for c in scenario.circuits])
    t = np.full((len(states), len(classes), n_k), np.nan)
    cache: dict[tuple[int, tuple[tuple[float, int], ...]], dict[float, float]] = {}
    for s, counts in enumerate(states):
        for k in range(n_k):
            by_speed: dict[float, int] = {}
            for c, cl in enumerate(classes):
                if counts[c][k]:
                    by_speed[cl.speed] = by_speed.get(cl.speed, 0) + counts[c][k]
            if not by_speed:
                continue
            key = (k, tuple(sorted(by_speed.items())))
            if key not in cache:
                res = mixed_circuit_mva(scenario, k, by_speed)
                cache[key] = dict(zip(sorted(by_speed), res.cycle_time.tolist(), strict=True))
            for c, cl in enumerate(classes):
                if counts[c][k]:
                    t[s, c, k] = cache[key][cl.speed]
    n = np.array(states, dtype=float)
    with np.errstate(invalid="ignore"):
        throughput = np.where(n > 0, n * 3600.0 * values / t, 0.0).sum(axis=(1, 2))
    return t, throughput


@dataclass(frozen=True)
class ScenarioEquilibria:
    """What :func:`scenario_equilibria` finds (see the module docstring).

    ``payoffs[s][c][k]`` is the ``E[w/t]`` estimate (value per second) of a class-``c``
    robot on circuit ``k`` in state ``s`` (``None`` where there is none); ``rate_payoffs``
    the same robots' simulated ``w / E[t]``; ``throughput[s]`` the state's value per
    hour. ``optimum`` is the state of highest mean throughput, ``equilibria`` the states
    without a profitable deviation. ``mva`` holds the analytic side (queueing backend):
    ``w / E[t]`` payoffs, throughput, optimum and equilibria under ``w / E[t]``.
    """

    scenario: str
    file: str | None
    backend: str
    trials: int
    hours: float
    warmup_hours: float
    confidence: float
    classes: tuple[RobotClass, ...]
    circuits: tuple[str, ...]
    values: tuple[float, ...]
    states: tuple[Counts, ...]
    payoffs: tuple[tuple[tuple[Estimate | None, ...], ...], ...]
    rate_payoffs: tuple[tuple[tuple[Estimate | None, ...], ...], ...]
    throughput: tuple[Estimate, ...]
    deviations: tuple[Deviation, ...]
    equilibria: tuple[int, ...]
    optimum: int
    price_of_anarchy: float | None
    price_of_stability: float | None
    game: Game | None = field(default=None, compare=False, repr=False)
    mva: dict[str, Any] | None = None

    @property
    def labels(self) -> list[str]:
        """State labels (:func:`state_label`), in state order."""
        return [state_label(s) for s in self.states]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able data; ``optimum``, ``equilibria``, ``deviations``,
        ``price_of_anarchy`` and ``price_of_stability`` are the public keys of
        ``tavc equilibria --json``."""
        return _to_dict(self)

    def table(self) -> str:
        """The human-readable report (lines within 100 columns)."""
        return _table(self)


def _deviations(states: Sequence[Counts], reward: np.ndarray, confidence: float,
                tol: float) -> list[Deviation]:
    index = {s: i for i, s in enumerate(states)}
    out = []
    for s, counts in enumerate(states):
        for c, row in enumerate(counts):
            for k, n in enumerate(row):
                if not n:
                    continue
                for k2 in range(len(row)):
                    if k2 == k:
                        continue
                    moved = list(row)
                    moved[k] -= 1
                    moved[k2] += 1
                    s2 = index[tuple(tuple(moved) if i == c else r for i, r in enumerate(counts))]
                    now, after = reward[s, c, k], reward[s2, c, k2]
                    gain = _estimate(after - now, confidence)
                    out.append(Deviation(s, s2, c, k, k2, _estimate(now, confidence),
                                         _estimate(after, confidence), gain, gain.mean > tol))
    return out


def _robot_game(scenario: Scenario, classes: Sequence[RobotClass], states: Sequence[Counts],
                mean_reward: np.ndarray) -> Game | None:
    n_r, n_k = len(scenario.robots), len(scenario.circuits)
    if n_k ** n_r > MAX_PROFILES:
        return None
    index = {s: i for i, s in enumerate(states)}
    robot_class = [0] * n_r
    for c, cl in enumerate(classes):
        for r in cl.robots:
            robot_class[r] = c
    payoffs = np.zeros((n_r,) + (n_k,) * n_r)
    for profile in product(range(n_k), repeat=n_r):
        counts = [[0] * n_k for _ in classes]
        for r, k in enumerate(profile):
            counts[robot_class[r]][k] += 1
        s = index[tuple(tuple(row) for row in counts)]
        for r, k in enumerate(profile):
            payoffs[(r, *profile)] = mean_reward[s, robot_class[r], k]
    names = scenario.circuit_names
    return Game(payoffs, True, tuple(r.name for r in scenario.robots),
                tuple(tuple(names) for _ in range(n_r)), tuple(tuple(range(n_k)) for _ in range(n_r)))


def _welfare(throughput: np.ndarray, equilibria: Sequence[int]) -> tuple[int, float | None,
                                                                          float | None]:
    opt = int(np.argmax(throughput))
    if not equilibria:
        return opt, None, None
    eq = throughput[list(equilibria)]
    top = float(throughput[opt])
    worst, best = float(eq.min()), float(eq.max())
    return opt, (top / worst if worst > 0 else None), (top / best if best > 0 else None)


def _equilibria_of(states: Sequence[Counts], reward: np.ndarray, tol: float) -> list[int]:
    """States where no robot gains by moving alone, on payoffs ``reward[s, c, k]`` (one
    value each: the intervals of the deviations are not needed)."""
    bad = {d.state for d in _deviations(states, reward[..., None], CONFIDENCE, tol)
           if d.profitable}
    return [s for s in range(len(states)) if s not in bad]


def _mva_side(scenario: Scenario, states: Sequence[Counts]) -> dict[str, Any]:
    t, throughput = mva_states(scenario, states)
    values = np.array([c.value for c in scenario.circuits])
    rate = values[None, None, :] / t
    tol = 1e-12 * max(1.0, float(np.nanmax(np.abs(rate))))
    eqs = _equilibria_of(states, rate, tol)
    opt, poa, pos = _welfare(throughput, eqs)
    classes = robot_classes(scenario)
    mixed = any(len({cl.speed for cl, row in zip(classes, s, strict=True) if row[k]}) > 1
                for s in states for k in range(len(scenario.circuits)))
    return {"payoff": "w/E[t] (MVA gives mean traversal times E[t], not E[w/t])",
            "exact": scenario.queueing_params.distribution == "exponential" and not mixed,
            "traversal_s": t, "payoffs": rate, "throughput": throughput, "optimum": opt,
            "equilibria": eqs, "price_of_anarchy": poa, "price_of_stability": pos}


def scenario_equilibria(scenario: Scenario, *, backend: str = "queueing", trials: int = 8,
                        hours: float = 20.0, warmup_hours: float | None = None,
                        rng: RngLike = None,
                        confidence: float = CONFIDENCE, with_mva: bool | None = None,
                        progress: Callable[[int, int], None] | None = None,
                        ) -> ScenarioEquilibria:
    """Pure equilibria, optimum and prices of anarchy of a scenario's allocation game.

    Parameters
    ----------
    scenario
        The scenario; its robots are grouped by :func:`robot_classes`, its events ignored.
    backend
        ``"queueing"`` or ``"spatial"``.
    trials, hours
        Trials per state and their length.
    warmup_hours
        Traversals starting earlier are discarded; default ``min(0.25, hours / 4)``.
    rng
        Root seed of the trials (trial ``i`` of every state gets the same stream);
        default the scenario's seed.
    confidence
        Level of the t intervals across trials (default the paper's 0.90).
    with_mva
        Also solve the states by MVA (default: with the queueing backend).
    progress
        ``progress(done, total)`` after each state.

    Examples
    --------
    Two identical robots, deterministic times, circuit ``a`` worth twice ``b``: both
    robots on ``a`` is the only equilibrium (tests/simulation/test_equilibria.py has
    the hand arithmetic of a case where it is not the optimum).

    >>> from tavc_sched.simulation.scenario import Scenario
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 100.0, "source": [1, 1], "sink": [6, 1]},
    ...                  {"name": "b", "value": 50.0, "source": [1, 6], "sink": [6, 6]}],
    ...     "robots": {"count": 2, "speed": 0.5},
    ...     "queueing": {"distribution": "deterministic"}})
    >>> r = scenario_equilibria(sc, trials=2, hours=0.2, rng=1)
    >>> [r.labels[s] for s in r.equilibria], r.labels[r.optimum], r.price_of_anarchy
    (['2:0'], '2:0', 1.0)
    """
    if not 0 < confidence < 1:
        raise ModelError(f"expected a level in (0, 1), got {confidence!r}", key="confidence")
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ModelError(f"expected a positive number of trials, got {trials!r}", key="trials")
    if not (isinstance(hours, int | float) and math.isfinite(hours) and hours > 0):
        raise ModelError(f"expected a positive number of hours, got {hours!r}", key="hours")
    warmup = min(0.25, hours / 4) if warmup_hours is None else float(warmup_hours)
    if not 0 <= warmup < hours:
        raise ModelError(f"the warm-up ({warmup:g} h) must be shorter than the trial "
                         f"({hours:g} h)", key="warmup_hours")
    get_backend(backend)
    states = allocation_states(scenario)
    classes = robot_classes(scenario)
    m = measure_states(scenario, states, backend=backend, trials=trials, hours=hours,
                       warmup_hours=warmup, rng=rng,
                       progress=progress)
    mean_reward = m.reward.mean(axis=-1)
    tol = 1e-12 * max(1.0, float(np.nanmax(np.abs(mean_reward))))
    devs = _deviations(states, m.reward, confidence, tol)
    bad = {d.state for d in devs if d.profitable}
    eqs = [s for s in range(len(states)) if s not in bad]
    opt, poa, pos = _welfare(m.throughput.mean(axis=-1), eqs)
    values = np.array([c.value for c in scenario.circuits])

    def grid(per_trial: np.ndarray) -> tuple:
        return tuple(tuple(tuple(_estimate(per_trial[s, c, k], confidence) if states[s][c][k]
                                 else None for k in range(len(values)))
                           for c in range(len(classes))) for s in range(len(states)))

    rate = values[None, None, :, None] / m.duration
    use_mva = backend == "queueing" if with_mva is None else with_mva
    return ScenarioEquilibria(
        scenario.name, scenario.file, backend, trials, float(hours), warmup, confidence,
        classes, scenario.circuit_names, tuple(float(v) for v in values), tuple(states),
        grid(m.reward), grid(rate),
        tuple(_estimate(m.throughput[s], confidence) for s in range(len(states))),
        tuple(devs), tuple(eqs), opt, poa, pos,
        _robot_game(scenario, classes, states, mean_reward),
        _mva_side(scenario, states) if use_mva else None)


# --------------------------------------------------------------------------- reports


def _counts_dict(r: ScenarioEquilibria, s: int) -> dict[str, dict[str, int]]:
    return {cl.name: dict(zip(r.circuits, r.states[s][c], strict=True))
            for c, cl in enumerate(r.classes)}


def _deviation_dict(r: ScenarioEquilibria, d: Deviation) -> dict[str, Any]:
    return {"state": r.labels[d.state], "to_state": r.labels[d.to_state],
            "class": r.classes[d.robot_class].name, "from": r.circuits[d.source],
            "to": r.circuits[d.target], "payoff_now": d.payoff_now.to_dict(),
            "payoff_after": d.payoff_after.to_dict(), "gain": d.gain.to_dict(),
            "profitable": d.profitable}


def _closest(r: ScenarioEquilibria, s: int) -> Deviation | None:
    devs = [d for d in r.deviations if d.state == s]
    return max(devs, key=lambda d: d.gain.mean) if devs else None


def _game_dict(game: Game | None) -> dict[str, Any] | None:
    if game is None:
        return None
    from tavc_sched.games.potential import exact_potential
    from tavc_sched.games.pure import pure_equilibria
    from tavc_sched.games.response_graph import has_finite_improvement_property

    return {"players": game.n_players, "profiles": game.n_profiles,
            "pure_equilibria": len(pure_equilibria(game)),
            "exact_potential": exact_potential(game) is not None,
            "finite_improvement_property": has_finite_improvement_property(game)}


def _mva_dict(r: ScenarioEquilibria) -> dict[str, Any] | None:
    if r.mva is None:
        return None
    m = r.mva
    return {"payoff": m["payoff"], "exact": m["exact"],
            "payoffs": [{"state": r.labels[s], "class": cl.name, "circuit": r.circuits[k],
                         "traversal_s": float(m["traversal_s"][s, c, k]),
                         "w_over_mean_t": float(m["payoffs"][s, c, k])}
                        for s in range(len(r.states)) for c, cl in enumerate(r.classes)
                        for k in range(len(r.circuits)) if r.states[s][c][k]],
            "throughput": {r.labels[s]: float(v) for s, v in enumerate(m["throughput"])},
            "optimum": r.labels[m["optimum"]],
            "equilibria": [r.labels[s] for s in m["equilibria"]],
            "price_of_anarchy": m["price_of_anarchy"],
            "price_of_stability": m["price_of_stability"]}


def _to_dict(r: ScenarioEquilibria) -> dict[str, Any]:
    eq = set(r.equilibria)
    payoffs = [{"state": r.labels[s], "class": cl.name, "circuit": r.circuits[k],
                "robots": r.states[s][c][k], **r.payoffs[s][c][k].to_dict(),
                "w_over_mean_t": r.rate_payoffs[s][c][k].to_dict()}
               for s in range(len(r.states)) for c, cl in enumerate(r.classes)
               for k in range(len(r.circuits)) if r.states[s][c][k]]

    def state(s: int) -> dict[str, Any]:
        out = {"state": r.labels[s], "counts": _counts_dict(r, s),
               "throughput": r.throughput[s].to_dict(), "equilibrium": s in eq}
        closest = _closest(r, s)
        out["best_deviation"] = None if closest is None else _deviation_dict(r, closest)
        return out

    return {
        "scenario": r.scenario, "file": r.file, "backend": r.backend, "trials": r.trials,
        "hours": r.hours, "warmup_hours": r.warmup_hours, "confidence": r.confidence,
        "payoff": "E[w/t]: mean reward per traversal, value per second",
        "welfare": "throughput: value per hour",
        "classes": [{"name": cl.name, "group": cl.group, "speed": cl.speed,
                     "robots": [int(i) for i in cl.robots]} for cl in r.classes],
        "circuits": [{"name": n, "value": v} for n, v in zip(r.circuits, r.values, strict=True)],
        "states": [state(s) for s in range(len(r.states))],
        "payoffs": payoffs,
        "optimum": state(r.optimum),
        "equilibria": [state(s) for s in r.equilibria],
        "deviations": [_deviation_dict(r, d) for d in r.deviations],
        "price_of_anarchy": r.price_of_anarchy,
        "price_of_stability": r.price_of_stability,
        "mva": _mva_dict(r),
        "game": _game_dict(r.game),
    }


def _pm(e: Estimate | None, digits: int = 2) -> str:
    if e is None:
        return "-"
    if e.low is None:
        return f"{e.mean:,.{digits}f}"
    return f"{e.mean:,.{digits}f}±{(e.high - e.low) / 2:,.{digits}f}"


def _ci(e: Estimate, sign: str = "") -> str:
    return "" if e.low is None else f" (CI {e.low:{sign}.2f}..{e.high:{sign}.2f})"


def _grid_lines(r: ScenarioEquilibria, cell: Callable[[int, int, int], str],
                value: Callable[[int], str], equilibrium: Callable[[int], bool]) -> list[str]:
    cols = [(c, k) for c in range(len(r.classes)) for k in range(len(r.circuits))]
    heads = [f"{r.classes[c].name}@{r.circuits[k]}" for c, k in cols]
    w = max(12, *(len(h) + 1 for h in heads))
    if 8 + w * len(cols) + 20 <= 100:
        lines = [f"{'state':<8}" + "".join(f"{h:<{w}}" for h in heads) + f"{'value/h':<18}NE"]
        for s in range(len(r.states)):
            row = "".join(f"{(cell(s, c, k) if r.states[s][c][k] else '-'):<{w}}" for c, k in cols)
            lines.append(f"{r.labels[s]:<8}{row}{value(s):<18}{'*' if equilibrium(s) else ''}")
        return lines
    lines = [f"{'state':<14}{'class@circuit':<30}{'payoff':<18}{'value/h':<18}NE"]
    for s in range(len(r.states)):
        for i, (c, k) in enumerate((c, k) for c, k in cols if r.states[s][c][k]):
            lines.append(f"{r.labels[s] if i == 0 else '':<14}{heads[cols.index((c, k))]:<30}"
                         f"{cell(s, c, k):<18}{value(s) if i == 0 else '':<18}"
                         f"{'*' if i == 0 and equilibrium(s) else ''}")
    return lines


def _move(r: ScenarioEquilibria, d: Deviation) -> str:
    return (f"{r.classes[d.robot_class].name} {r.circuits[d.source]} -> {r.circuits[d.target]} "
            f"(to {r.labels[d.to_state]}): {d.payoff_now.mean:.2f} -> {d.payoff_after.mean:.2f}, "
            f"gain {d.gain.mean:+.2f}{_ci(d.gain, '+')}")


def _table(r: ScenarioEquilibria) -> str:
    classes = ", ".join(f"{cl.name} {len(cl.robots)} x {cl.speed:g} m/s" for cl in r.classes)
    circuits = ", ".join(f"{n} w={v:g}" for n, v in zip(r.circuits, r.values, strict=True))
    level = f"{100 * r.confidence:g} %"
    if len(r.classes) == 1:
        fmt = ":".join(r.circuits)
    elif len(r.circuits) == 2:
        fmt = ":".join(cl.name for cl in r.classes) + f" robots on {r.circuits[0]}"
    else:
        fmt = "per class, robots per circuit"
    eq = set(r.equilibria)
    lines = [f"{r.scenario} ({r.backend} backend, {plural(r.trials, 'trial')} x {r.hours:g} h "
             "per state, "
             f"warm-up {r.warmup_hours:g} h)",
             f"robots: {classes}; circuits: {circuits}",
             f"payoff E[w/t], value/s per traversal; ± = half-width of the {level} CI over trials",
             f"state = {fmt}; NE * = no robot gains by moving alone", ""]
    lines += _grid_lines(r, lambda s, c, k: _pm(r.payoffs[s][c][k]),
                         lambda s: _pm(r.throughput[s], 0), lambda s: s in eq)
    opt = r.optimum
    best = r.throughput[opt]
    ci = "" if best.low is None else f" (CI {best.low:,.0f}..{best.high:,.0f})"
    lines += ["", f"optimum (highest throughput): {r.labels[opt]}, {best.mean:,.0f} value/h"
                  f"{ci}: {'an equilibrium' if opt in eq else 'NOT an equilibrium'}"]
    lines += [f"  {_move(r, d)}" for d in r.deviations if d.state == opt and d.profitable]
    lines.append("equilibria: " + (", ".join(r.labels[s] for s in r.equilibria) or "none"))
    for s in r.equilibria:
        d = _closest(r, s)
        lines.append(f"  {r.labels[s]} ({r.throughput[s].mean:,.0f} value/h), "
                     + ("no move possible" if d is None else "closest move:"))
        if d is not None:
            lines.append(f"    {_move(r, d)}")
    lines.append(_prices(r.price_of_anarchy, r.price_of_stability))
    lines += _mva_lines(r)
    g = _game_dict(r.game)
    if g is not None:
        lines += ["", f"robot game (players = robots, payoffs E[w/t]): "
                      f"{plural(g['players'], 'player')}, {plural(g['profiles'], 'profile')}, "
                      f"{plural(g['pure_equilibria'], 'pure equilibrium', 'pure equilibria')};",
                  f"  exact potential: {'yes' if g['exact_potential'] else 'no'}; finite "
                  f"improvement property: {'yes' if g['finite_improvement_property'] else 'no'}"]
    return "\n".join(_wrapped(lines))


def _wrapped(lines: Sequence[str], width: int = 100) -> list[str]:
    """Lines longer than ``width`` broken at spaces, continuations indented."""
    import textwrap

    out: list[str] = []
    for line in lines:
        if len(line) <= width:
            out.append(line)
        else:
            lead = " " * (len(line) - len(line.lstrip()) + 4)
            out += textwrap.wrap(line, width, subsequent_indent=lead, break_on_hyphens=False)
    return out


def _prices(poa: float | None, pos: float | None) -> str:
    if poa is None:
        return "price of anarchy and of stability: none (no pure equilibrium)"
    return (f"price of anarchy {poa:.4f} (optimum / worst NE), "
            f"price of stability {pos:.4f} (optimum / best NE)")


def _mva_lines(r: ScenarioEquilibria) -> list[str]:
    if r.mva is None:
        return []
    m = r.mva
    eq = set(m["equilibria"])
    exact = "exact" if m["exact"] else "approximate"
    lines = ["", f"MVA of the queueing model ({exact}): payoff w/E[t], value/s",
             "  (MVA gives mean traversal times E[t], not E[w/t]; it is exact for exponential",
             "  times and one speed per circuit)", ""]
    lines += _grid_lines(r, lambda s, c, k: f"{m['payoffs'][s, c, k]:.2f}",
                         lambda s: f"{m['throughput'][s]:,.0f}", lambda s: s in eq)
    lines += ["", f"MVA optimum {r.labels[m['optimum']]}; equilibria under w/E[t]: "
                  + (", ".join(r.labels[s] for s in m["equilibria"]) or "none"),
              "MVA " + _prices(m["price_of_anarchy"], m["price_of_stability"])]
    return lines

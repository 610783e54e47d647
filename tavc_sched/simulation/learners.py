"""Task-allocation learners: TAVC Q-learning, controls, WoLF-PHC and a plug-in registry.

Every backend drives a :class:`Learner` the same way. A robot decides at each sink:
it has just finished a traversal of circuit ``k`` that took ``t`` seconds; the backend
calls ``observe(robot, state, k, w_k / t, k)`` with the *unscaled* reward ``w_k / t``
(value per second) and then ``choose(robot, k)``. At its first decision the state is
``-1`` (the initial state). Learners multiply rewards by ``spec.reward_scale`` themselves,
so logs keep rewards in plain units. ``docs/learning.md`` explains the scaling.

Q-tables have ``n_actions + 1`` rows: row ``k`` is the state "last traversal was circuit
k", the last row is the initial state ``-1``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike, as_generator
from tavc_sched.simulation._validate import _number, _string

__all__ = [
    "EXPLORATIONS",
    "LearnerSpec",
    "Learner",
    "dedicated_circuit",
    "KERNEL_KINDS",
    "QLearner",
    "RandomLearner",
    "FixedLearner",
    "PinnedLearner",
    "WolfPHCLearner",
    "make_learner",
    "register_learner",
    "learner_kinds",
    "validate_params",
    "softmax_probabilities",
    "non_finite_q",
    "observe_in",
]


#: The two readings of the paper's ε-greedy sentence (``docs/learning.md``): ``uniform``
#: explores with probability ε, drawing the circuit uniformly from all circuits (Sutton and
#: Barto); ``per-task`` gives *each* non-greedy circuit probability ε.
EXPLORATIONS = ("uniform", "per-task")


@dataclass(frozen=True)
class LearnerSpec:
    """How robots choose circuits; see ``docs/learning.md``.

    ``counts`` (kind ``fixed`` only) gives the hand-coded number of robots per circuit,
    in circuit order. ``params`` holds options of plug-in learners (and of ``wolf-phc``).
    """

    kind: str = "q"
    selection: str = "epsilon"
    epsilon: float = 0.1
    exploration: str = "uniform"
    tau: float = 0.005
    alpha: float = 0.1
    gamma: float = 0.95
    q_init: tuple[float, float] = (-0.1, 0.1)
    reward_scale: float = 1e-3
    counts: tuple[int, ...] | None = None
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        key = "learner"
        _string(self.kind, file=None, key=f"{key}.kind")
        if self.selection not in ("epsilon", "softmax"):
            raise ModelError(
                f"expected 'epsilon' or 'softmax', got {self.selection!r}", key=f"{key}.selection"
            )
        if self.exploration not in EXPLORATIONS:
            raise ModelError(f"expected one of {', '.join(EXPLORATIONS)}, got {self.exploration!r}",
                             key=f"{key}.exploration")
        _number(self.epsilon, file=None, key=f"{key}.epsilon", minimum=0.0, maximum=1.0)
        _number(self.tau, file=None, key=f"{key}.tau", minimum=0.0, strict=True)
        _number(self.alpha, file=None, key=f"{key}.alpha", minimum=0.0, maximum=1.0)
        _number(self.gamma, file=None, key=f"{key}.gamma", minimum=0.0, maximum=1.0)
        _number(self.reward_scale, file=None, key=f"{key}.reward_scale", minimum=0.0, strict=True)
        lo, hi = self.q_init
        if _number(lo, file=None, key=f"{key}.q_init[0]") > _number(
            hi, file=None, key=f"{key}.q_init[1]"
        ):
            raise ModelError("expected [low, high] with low <= high", key=f"{key}.q_init")

    def to_mapping(self, circuit_names: Sequence[str] | None = None) -> dict[str, Any]:
        """The ``[learner]`` table (``counts`` keyed by circuit name when names are given)."""
        out: dict[str, Any] = {
            "kind": self.kind,
            "selection": self.selection,
            "epsilon": self.epsilon,
            **({} if self.exploration == "uniform" else {"exploration": self.exploration}),
            "tau": self.tau,
            "alpha": self.alpha,
            "gamma": self.gamma,
            "q_init": list(self.q_init),
            "reward_scale": self.reward_scale,
        }
        if self.counts is not None:
            if circuit_names is None:
                out["counts"] = list(self.counts)
            else:
                out["counts"] = dict(zip(circuit_names, self.counts, strict=True))
        if self.params:
            out["params"] = copy.deepcopy(dict(self.params))
        return out


@runtime_checkable
class Learner(Protocol):
    """What a backend needs from a learner (``docs/architecture.md``).

    ``add_robot`` may take the ``state`` mapping produced by ``robot_state`` to restore a
    robot (continuing a trial); ``robot_state`` returns a JSON-able mapping.
    """

    def choose(self, robot: int, state: int) -> int: ...

    def observe(self, robot: int, state: int, action: int, reward: float, next_state: int) -> None: ...

    def add_robot(self, robot: int, state: Mapping[str, Any] | None = None) -> None: ...

    def remove_robot(self, robot: int) -> None: ...

    def q_tables(self) -> dict[int, np.ndarray] | None: ...

    def robot_state(self, robot: int) -> dict[str, Any]: ...


def dedicated_circuit(learner: Any, robot: int, n_actions: int) -> int | None:
    """The circuit ``robot``'s greedy policy always chooses, or ``None``.

    A policy is dedicated to circuit ``k`` when its greedy choice is ``k`` in every
    circuit state (rows ``0 .. n_actions - 1``; the initial-state row is used once and
    does not count). Learners without a greedy policy (``random``, or plug-ins without a
    ``greedy(robot, state)`` method) have none.

    Examples
    --------
    >>> lrn = FixedLearner(LearnerSpec(kind="fixed", counts=(1, 1)), 2, [0, 1], rng=0)
    >>> dedicated_circuit(lrn, 1, 2), dedicated_circuit(RandomLearner(LearnerSpec(), 2, [0], 0), 0, 2)
    (1, None)
    """
    greedy = getattr(learner, "greedy", None)
    if greedy is None:
        return None
    choices = {greedy(robot, s) for s in range(n_actions)}
    if len(choices) != 1:
        return None
    (k,) = choices
    return k


class _Uniforms:
    """Uniform [0, 1) numbers drawn from ``rng`` in blocks (one call per 1024 draws)."""

    __slots__ = ("_rng", "_buf", "_i")

    def __init__(self, rng: np.random.Generator, block: int = 1024):
        self._rng = rng
        self._buf: list[float] = rng.random(block).tolist()
        self._i = 0

    def __call__(self) -> float:
        if self._i == len(self._buf):
            self._buf = self._rng.random(len(self._buf)).tolist()
            self._i = 0
        u = self._buf[self._i]
        self._i += 1
        return u

    def state(self) -> dict[str, Any]:
        """The generator, the current block and the position in it."""
        return {"rng": self._rng, "block": self._buf, "position": self._i}

    def set_state(self, state: Mapping[str, Any]) -> None:
        self._buf, self._i = list(state["block"]), int(state["position"])


#: The decision rules the compiled queueing kernel (``engine_kernel``) takes itself,
#: draw for draw: what a learner's ``kernel_kind()`` may name.
KERNEL_KINDS = ("epsilon", "per-task", "softmax", "random", "fixed")


def _keeps(learner: Any, cls: type, *methods: str) -> bool:
    """Whether ``learner``'s class keeps ``cls``'s own ``methods``: a subclass that
    overrides one of them decides otherwise, so the kernel must leave it to Python."""
    return all(getattr(type(learner), m) is getattr(cls, m) for m in methods)


def softmax_probabilities(q: Sequence[float], tau: float) -> np.ndarray:
    """Boltzmann probabilities ``exp(q_a / tau) / sum_b exp(q_b / tau)``.

    Examples
    --------
    >>> softmax_probabilities([0.0, 0.0], 0.5).tolist()
    [0.5, 0.5]
    >>> round(float(softmax_probabilities([0.01, 0.0], 0.005)[0]), 4)  # 1 / (1 + e^-2)
    0.8808
    """
    z = np.asarray(q, dtype=float) / tau
    z -= z.max()  # shift for overflow safety; the ratio is unchanged
    e = np.exp(z)
    return e / e.sum()


def _softmax_list(q: list[float], tau: float) -> list[float]:
    # softmax_probabilities without numpy: a handful of actions, called per decision.
    top = max(q)
    e = [math.exp((v - top) / tau) for v in q]
    total = sum(e)
    return [x / total for x in e]


def non_finite_q(robot: int, value: float, reward: float, scale: float, *,
                 file: str | None = None) -> ModelError:
    """The error that stops a trial whose learner produced a non-finite Q value.

    Every backend raises it (the Python loops through :class:`QLearner`, the compiled
    kernel through its own check), so a trial never reports a result computed from
    Q-tables holding NaN or inf.

    Examples
    --------
    >>> print(non_finite_q(2, float("inf"), 30.9, 1e308))
    learner.reward_scale: robot 2's Q value became inf (reward 30.9 per s x reward_scale 1e+308 = inf); expected reward_scale x value / traversal time to stay finite: lower reward_scale (the paper's scale is 1e-3)
    """
    return ModelError(
        f"robot {robot}'s Q value became {value} (reward {reward:.3g} per s x reward_scale "
        f"{scale:g} = {reward * scale:.3g}); expected reward_scale x value / traversal time "
        "to stay finite: lower reward_scale (the paper's scale is 1e-3)",
        file=file, key="learner.reward_scale")


def observe_in(learner: Any, file: str | None) -> Callable[[int, int, int, float, int], None]:
    """``learner.observe``, its non-finite-Q error naming the scenario ``file``.

    The learner does not know its scenario's file; the backends observe through this,
    so the error names the file and the key, as every input error does.

    Examples
    --------
    >>> lrn = QLearner(LearnerSpec(reward_scale=1e308, q_init=(0.0, 0.0)), 1, [0], rng=0)
    >>> observe_in(lrn, "s.toml")(0, -1, 0, 10.0, 0)
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: s.toml: learner.reward_scale: robot 0's Q value became inf (reward 10 per s x reward_scale 1e+308 = inf); expected reward_scale x value / traversal time to stay finite: lower reward_scale (the paper's scale is 1e-3)
    """
    observe = learner.observe

    def checked(robot: int, state: int, action: int, reward: float, next_state: int) -> None:
        try:
            observe(robot, state, action, reward, next_state)
        except ModelError as exc:
            if exc.file is not None or exc.key != "learner.reward_scale" or file is None:
                raise
            raise ModelError(exc.reason, file=file, key=exc.key) from None

    return checked


def _row(state: int, n_actions: int) -> int:
    return n_actions if state < 0 else state


def _pick(probs: Sequence[float], u: float) -> int:
    acc = 0.0
    for a, p in enumerate(probs):
        acc += p
        if u < acc:
            return a
    return len(probs) - 1  # u just below 1 with rounding in acc


class _TableLearner:
    """Shared bookkeeping of learners that keep one Q-table per robot."""

    kind = "q"

    def __init__(self, spec: LearnerSpec, n_actions: int, robots: Sequence[int], rng: RngLike):
        if n_actions < 1:
            raise ModelError("expected at least one circuit (action)", key="circuits")
        self.spec = spec
        self.n_actions = n_actions
        # Plain attributes for the hot path (one decision per traversal).
        self._scale, self._alpha, self._gamma = spec.reward_scale, spec.alpha, spec.gamma
        self._softmax = spec.selection == "softmax"
        # Exploring draws from all circuits (uniform) or from the non-greedy ones, each
        # with probability epsilon (per-task): the probability of exploring at all.
        self._per_task = spec.exploration == "per-task"
        self._eps = spec.epsilon * (n_actions - 1) if self._per_task else spec.epsilon
        if self._eps > 1.0 + 1e-12:
            raise ModelError(
                f"per-task exploration needs epsilon * (circuits - 1) <= 1, got "
                f"{spec.epsilon:g} * {n_actions - 1}", key="learner.epsilon")
        self._rng = as_generator(rng)
        self._u = _Uniforms(self._rng)
        self._q: dict[int, list[list[float]]] = {}
        for r in robots:
            self.add_robot(r)

    # Python lists, not arrays: the engine's hot loop touches single entries, where
    # numpy scalar indexing costs more than the arithmetic.
    def _fresh_table(self) -> list[list[float]]:
        lo, hi = self.spec.q_init
        return self._rng.uniform(lo, hi, size=(self.n_actions + 1, self.n_actions)).tolist()

    def _restore_table(self, robot: int, state: Mapping[str, Any]) -> list[list[float]]:
        q = state.get("q")
        arr = np.asarray(q, dtype=float) if q is not None else None
        if arr is None or arr.shape != (self.n_actions + 1, self.n_actions) or not np.isfinite(arr).all():
            raise ModelError(
                f"expected a finite {self.n_actions + 1} x {self.n_actions} Q-table",
                key=f"end_state.robots[{robot}].learner.q",
            )
        return arr.tolist()

    def add_robot(self, robot: int, state: Mapping[str, Any] | None = None) -> None:
        if robot in self._q:
            raise ModelError(f"robot {robot} is already present", key="robots")
        self._q[robot] = self._fresh_table() if state is None else self._restore_table(robot, state)

    def remove_robot(self, robot: int) -> None:
        # A broken-down robot takes its experience with it (paper §5.3).
        self._q.pop(robot, None)

    def q_tables(self) -> dict[int, np.ndarray]:
        return {r: np.array(q) for r, q in self._q.items()}

    def greedy(self, robot: int, state: int) -> int:
        """The greedy circuit of ``robot`` in ``state`` (argmax of Q; ties to the lowest)."""
        row = self._q[robot][_row(state, self.n_actions)]
        return row.index(max(row))

    def robot_state(self, robot: int) -> dict[str, Any]:
        return {"kind": self.kind, "q": [list(row) for row in self._q[robot]]}

    def _td_update(self, robot: int, state: int, action: int, reward: float, next_state: int) -> None:
        q = self._q[robot]
        n = self.n_actions
        row = q[n if state < 0 else state]
        target = reward * self._scale + self._gamma * max(q[n if next_state < 0 else next_state])
        value = row[action] + self._alpha * (target - row[action])
        row[action] = value
        if value - value != 0.0:  # inf or NaN: x - x is 0.0 for every finite x
            raise non_finite_q(robot, value, reward, self._scale)


class QLearner(_TableLearner):
    """TAVC Q-learning (paper §4.4-4.5): one-step Q-learning per robot, no decay.

    ``Q(s, a) += alpha (scale * r + gamma max_b Q(s', b) - Q(s, a))`` with ``s`` the
    circuit of the last traversal and ``a`` the chosen circuit. ε-greedy
    (``exploration = "uniform"``, the default) chooses uniformly among *all* circuits
    with probability ε (so the greedy circuit is taken with probability
    ``1 - ε + ε/|A|``), else the argmax (ties to the lowest index; the random initial
    table makes ties a measure-zero event). With ``exploration = "per-task"`` each
    non-greedy circuit has probability ε, the other reading of the paper's sentence
    (``docs/learning.md``). Softmax chooses ``a`` with
    probability ``softmax_probabilities(Q(s, .), tau)``.

    Examples
    --------
    >>> spec = LearnerSpec(alpha=0.5, gamma=0.0, q_init=(0.0, 0.0), reward_scale=1.0)
    >>> lrn = QLearner(spec, 2, [0], rng=1)
    >>> lrn.observe(0, -1, 1, 4.0, 1)
    >>> lrn.q_tables()[0][2].tolist()   # initial-state row: 0 + 0.5 * (4 - 0)
    [0.0, 2.0]
    """

    kind = "q"

    def choose(self, robot: int, state: int) -> int:
        n = self.n_actions
        row = self._q[robot][n if state < 0 else state]
        if self._softmax:
            return _pick(_softmax_list(row, self.spec.tau), self._u())
        # The same draws whatever Q holds (one, or two when exploring), so a frozen twin
        # (alpha = 0) consumes this stream exactly as the learning run does.
        if self._u() < self._eps:
            if not self._per_task:
                return min(int(self._u() * n), n - 1)
            other = min(int(self._u() * (n - 1)), n - 2)
            greedy = row.index(max(row))
            return other if other < greedy else other + 1
        return row.index(max(row))  # first maximum: ties to the lowest index

    def observe(self, robot: int, state: int, action: int, reward: float, next_state: int) -> None:
        self._td_update(robot, state, action, reward, next_state)

    # The compiled kernel's opt-in (see docs/architecture.md, "Learners in the kernel").
    def kernel_kind(self) -> str | None:
        """The kernel's name for this rule (:data:`KERNEL_KINDS`), or ``None`` when a
        subclass changes ``choose`` or ``observe`` (its decisions are then made here)."""
        if not _keeps(self, QLearner, "choose", "observe"):
            return None
        if self._softmax:
            return "softmax"
        return "per-task" if self._per_task else "epsilon"

    def to_arrays(self) -> dict[str, Any]:
        """What the kernel carries on: every robot's Q-table and the uniform stream."""
        return {"q": {r: np.array(q) for r, q in self._q.items()}, "uniforms": self._u.state()}

    def from_arrays(self, arrays: Mapping[str, Any]) -> None:
        """Take back what the kernel changed (:meth:`to_arrays`' keys, any subset)."""
        for r, q in arrays.get("q", {}).items():
            self._q[r] = np.asarray(q, dtype=float).tolist()
        if "uniforms" in arrays:
            self._u.set_state(arrays["uniforms"])


class RandomLearner:
    """Control: every decision picks a circuit uniformly at random (paper's ``R`` rows).

    Examples
    --------
    >>> lrn = RandomLearner(LearnerSpec(kind="random"), 2, [0, 1], rng=3)
    >>> lrn.choose(0, -1) in (0, 1), lrn.q_tables()
    (True, None)
    """

    kind = "random"

    def __init__(self, spec: LearnerSpec, n_actions: int, robots: Sequence[int], rng: RngLike):
        self.n_actions = n_actions
        self._u = _Uniforms(as_generator(rng))

    def choose(self, robot: int, state: int) -> int:
        return min(int(self._u() * self.n_actions), self.n_actions - 1)

    def observe(self, robot: int, state: int, action: int, reward: float, next_state: int) -> None:
        pass

    def add_robot(self, robot: int, state: Mapping[str, Any] | None = None) -> None:
        pass

    def remove_robot(self, robot: int) -> None:
        pass

    def q_tables(self) -> None:
        return None

    def robot_state(self, robot: int) -> dict[str, Any]:
        return {"kind": self.kind}

    def kernel_kind(self) -> str | None:
        """``"random"``, or ``None`` when a subclass changes ``choose``."""
        return "random" if _keeps(self, RandomLearner, "choose") else None

    def to_arrays(self) -> dict[str, Any]:
        return {"uniforms": self._u.state()}

    def from_arrays(self, arrays: Mapping[str, Any]) -> None:
        if "uniforms" in arrays:
            self._u.set_state(arrays["uniforms"])


class FixedLearner:
    """Control: a hand-coded allocation with ``spec.counts[k]`` robots on circuit ``k``.

    Each robot, in the order added, goes to the circuit with the largest shortfall
    against ``counts`` (ties: lowest index); with no shortfall left, to the circuit with
    the fewest robots. For ``counts = 3:3`` this alternates high, low, high, ..., which
    matches the round-robin start sinks of ``[robots] count = 6``. Robots keep their
    circuit for ever, also after another robot breaks down -- that is the point of the
    paper's hand-coded comparison.

    Examples
    --------
    >>> lrn = FixedLearner(LearnerSpec(kind="fixed", counts=(2, 1)), 2, [0, 1, 2], rng=0)
    >>> [lrn.choose(r, -1) for r in (0, 1, 2)]
    [0, 0, 1]
    >>> lrn.remove_robot(0); lrn.choose(1, 0)
    0
    """

    kind = "fixed"

    def __init__(self, spec: LearnerSpec, n_actions: int, robots: Sequence[int], rng: RngLike):
        if spec.counts is None or len(spec.counts) != n_actions:
            raise ModelError(f"expected {n_actions} counts, one per circuit", key="learner.counts")
        self.counts = tuple(spec.counts)
        self.n_actions = n_actions
        self.assigned: dict[int, int] = {}
        for r in robots:
            self.add_robot(r)

    def _next_circuit(self) -> int:
        have = [0] * self.n_actions
        for k in self.assigned.values():
            have[k] += 1
        short = [self.counts[k] - have[k] for k in range(self.n_actions)]
        best = max(range(self.n_actions), key=lambda k: (short[k], -k))
        if short[best] > 0:
            return best
        return min(range(self.n_actions), key=lambda k: (have[k], k))

    def choose(self, robot: int, state: int) -> int:
        return self.assigned[robot]

    def greedy(self, robot: int, state: int) -> int:
        """The robot's hand-coded circuit (it has no other policy)."""
        return self.assigned[robot]

    def observe(self, robot: int, state: int, action: int, reward: float, next_state: int) -> None:
        pass

    def add_robot(self, robot: int, state: Mapping[str, Any] | None = None) -> None:
        if state is not None and isinstance(state.get("circuit"), int) and 0 <= state["circuit"] < self.n_actions:
            self.assigned[robot] = state["circuit"]
        else:
            self.assigned[robot] = self._next_circuit()

    def remove_robot(self, robot: int) -> None:
        self.assigned.pop(robot, None)

    def q_tables(self) -> None:
        return None

    def robot_state(self, robot: int) -> dict[str, Any]:
        return {"kind": self.kind, "circuit": self.assigned[robot]}

    def kernel_kind(self) -> str | None:
        """``"fixed"``, or ``None`` when a subclass changes ``choose``."""
        return "fixed" if _keeps(self, FixedLearner, "choose") else None

    def to_arrays(self) -> dict[str, Any]:
        return {"circuits": dict(self.assigned)}

    def from_arrays(self, arrays: Mapping[str, Any]) -> None:
        pass  # the kernel never changes a hand-coded allocation


class PinnedLearner(FixedLearner):
    """Control: every robot held on its own circuit, ``params.circuits[robot]``.

    :class:`FixedLearner` pins *counts* (which robot goes where follows the order robots
    are added); this one pins each robot by id, which a heterogeneous allocation needs
    (``2`` fast and ``1`` slow robot on the first circuit names *which* robots).
    ``[learner.params] circuits = [k0, k1, ...]`` gives robot ``i``'s circuit index; a
    robot beyond the list (one added by an event) goes to the circuit with the fewest
    robots. The compiled queueing kernel takes it as ``fixed`` (it keeps
    :meth:`FixedLearner.choose`). Used by :mod:`tavc_sched.simulation.analysis.equilibria`.

    Examples
    --------
    >>> spec = LearnerSpec(kind="pinned", params={"circuits": [1, 0, 1]})
    >>> lrn = PinnedLearner(spec, 2, [0, 1, 2], rng=0)
    >>> [lrn.choose(r, -1) for r in (0, 1, 2)], lrn.kernel_kind()
    ([1, 0, 1], 'fixed')
    """

    kind = "pinned"

    def __init__(self, spec: LearnerSpec, n_actions: int, robots: Sequence[int], rng: RngLike):
        circuits = list(spec.params.get("circuits", []))
        for i, k in enumerate(circuits):
            if not 0 <= k < n_actions:
                raise ModelError(f"expected a circuit index 0..{n_actions - 1}, got {k!r}",
                                 key=f"learner.params.circuits[{i}]")
        self.circuits = tuple(int(k) for k in circuits)
        self.counts = (0,) * n_actions  # no shortfall: unlisted robots join the emptiest
        self.n_actions = n_actions
        self.assigned: dict[int, int] = {}
        for r in robots:
            self.add_robot(r)

    def add_robot(self, robot: int, state: Mapping[str, Any] | None = None) -> None:
        if state is None and 0 <= robot < len(self.circuits):
            self.assigned[robot] = self.circuits[robot]
        else:
            super().add_robot(robot, state)


class WolfPHCLearner(_TableLearner):
    """WoLF-PHC: "Win or Learn Fast" policy hill-climbing (Bowling & Veloso 2002).

    M. Bowling and M. Veloso, "Multiagent learning using a variable learning rate",
    Artificial Intelligence 136 (2002) 215-250, Table 1. Each robot keeps Q (updated
    exactly as in :class:`QLearner`), a mixed policy ``pi(s, .)`` and the average policy
    ``pi_bar(s, .)`` with visit count ``C(s)``. After each update in state ``s``:

    * ``C(s) += 1``; ``pi_bar(s, a) += (pi(s, a) - pi_bar(s, a)) / C(s)`` for all a;
    * ``delta = delta_win`` if ``sum_a pi(s,a) Q(s,a) > sum_a pi_bar(s,a) Q(s,a)``
      (winning) else ``delta_lose``;
    * move probability ``min(pi(s,a), delta / (|A|-1))`` from every non-greedy action to
      the greedy one (the paper's constrained step, which keeps ``pi`` a distribution).

    Actions are drawn from ``pi(s, .)``, with uniform exploration of probability
    ``spec.epsilon`` ("with suitable exploration" in the paper's Table 1). Options in
    ``[learner.params]``: ``delta_win`` (default 0.01) and ``delta_lose`` (default 0.04);
    the paper requires ``delta_lose > delta_win``. WoLF compares Q-values only, so
    ``reward_scale`` does not change its policy updates (only Q's magnitude).

    Examples
    --------
    >>> spec = LearnerSpec(kind="wolf-phc", epsilon=0.0, q_init=(0.0, 0.0))
    >>> lrn = WolfPHCLearner(spec, 2, [0], rng=0)
    >>> lrn.observe(0, -1, 0, 1000.0, 0)
    >>> [round(p, 3) for p in lrn.policy(0, -1)]   # losing (pi == pi_bar): step 0.04
    [0.54, 0.46]
    """

    kind = "wolf-phc"

    def __init__(self, spec: LearnerSpec, n_actions: int, robots: Sequence[int], rng: RngLike):
        self.delta_win = float(spec.params.get("delta_win", 0.01))
        self.delta_lose = float(spec.params.get("delta_lose", 0.04))
        self._pi: dict[int, list[list[float]]] = {}
        self._pi_bar: dict[int, list[list[float]]] = {}
        self._count: dict[int, list[int]] = {}
        super().__init__(spec, n_actions, robots, rng)

    def add_robot(self, robot: int, state: Mapping[str, Any] | None = None) -> None:
        super().add_robot(robot, state)
        rows, n = self.n_actions + 1, self.n_actions
        if state is not None and "pi" in state:
            pi = np.asarray(state["pi"], dtype=float)
            bar = np.asarray(state.get("pi_bar", state["pi"]), dtype=float)
            count = [int(c) for c in state.get("count", [0] * rows)]
            if pi.shape != (rows, n) or bar.shape != (rows, n) or len(count) != rows:
                raise ModelError("WoLF-PHC state of the wrong shape", key="end_state.learner")
            self._pi[robot], self._pi_bar[robot], self._count[robot] = pi.tolist(), bar.tolist(), count
        else:
            self._pi[robot] = [[1.0 / n] * n for _ in range(rows)]
            self._pi_bar[robot] = [[1.0 / n] * n for _ in range(rows)]
            self._count[robot] = [0] * rows

    def remove_robot(self, robot: int) -> None:
        super().remove_robot(robot)
        for table in (self._pi, self._pi_bar, self._count):
            table.pop(robot, None)

    def robot_state(self, robot: int) -> dict[str, Any]:
        out = super().robot_state(robot)
        out.update(pi=self._pi[robot], pi_bar=self._pi_bar[robot], count=self._count[robot])
        return out

    def policy(self, robot: int, state: int) -> list[float]:
        """The current mixed policy ``pi(state, .)`` of ``robot``."""
        return list(self._pi[robot][_row(state, self.n_actions)])

    def choose(self, robot: int, state: int) -> int:
        n = self.n_actions
        if self._u() < self.spec.epsilon:
            return min(int(self._u() * n), n - 1)
        return _pick(self._pi[robot][_row(state, n)], self._u())

    def observe(self, robot: int, state: int, action: int, reward: float, next_state: int) -> None:
        self._td_update(robot, state, action, reward, next_state)
        s, n = _row(state, self.n_actions), self.n_actions
        if n == 1:
            return
        q, pi, bar = self._q[robot][s], self._pi[robot][s], self._pi_bar[robot][s]
        self._count[robot][s] += 1
        c = self._count[robot][s]
        for a in range(n):
            bar[a] += (pi[a] - bar[a]) / c
        winning = sum(p * v for p, v in zip(pi, q, strict=True)) > sum(
            p * v for p, v in zip(bar, q, strict=True)
        )
        delta = self.delta_win if winning else self.delta_lose
        greedy = max(range(n), key=q.__getitem__)
        moved = 0.0
        for a in range(n):
            if a != greedy:
                step = min(pi[a], delta / (n - 1))
                pi[a] -= step
                moved += step
        pi[greedy] += moved


LearnerFactory = Callable[[LearnerSpec, int, Sequence[int], RngLike], Learner]
ParamsValidator = Callable[[Mapping[str, Any], str | None], None]

_REGISTRY: dict[str, tuple[LearnerFactory, ParamsValidator | None]] = {}


def register_learner(
    name: str, factory: LearnerFactory, *, validate: ParamsValidator | None = None
) -> None:
    """Make ``[learner] kind = name`` build learners with ``factory``.

    ``factory(spec, n_actions, robots, rng)`` returns an object following
    :class:`Learner`; ``validate(params, file)`` (optional) checks ``[learner.params]``
    when a scenario is loaded and raises ``ModelError``. Register before loading
    scenarios that use the kind. Re-registering a name replaces it.

    Examples
    --------
    >>> register_learner("always-first", lambda spec, n, robots, rng: FixedLearner(
    ...     LearnerSpec(kind="fixed", counts=(len(robots),) + (0,) * (n - 1)), n, robots, rng))
    >>> make_learner(LearnerSpec(kind="always-first"), 2, [0, 1], rng=0).choose(1, -1)
    0
    """
    if not isinstance(name, str) or not name:
        raise ModelError("expected a non-empty learner name", key="learner.kind")
    _REGISTRY[name] = (factory, validate)


def learner_kinds() -> tuple[str, ...]:
    """Names accepted by ``[learner] kind``.

    Examples
    --------
    >>> {"q", "random", "fixed", "wolf-phc"} <= set(learner_kinds())
    True
    """
    return tuple(_REGISTRY)


def validate_params(spec: LearnerSpec, *, file: str | None = None) -> None:
    """Check ``spec.params`` with the validator registered for ``spec.kind``."""
    if spec.kind not in _REGISTRY:
        raise ModelError(f"unknown learner {spec.kind!r}", file=file, key="learner.kind")
    validate = _REGISTRY[spec.kind][1]
    if validate is not None:
        validate(spec.params, file)


def make_learner(spec: LearnerSpec, n_actions: int, robots: Sequence[int], rng: RngLike) -> Learner:
    """Build the learner ``spec.kind`` for robots ``robots`` choosing among ``n_actions``.

    Examples
    --------
    >>> lrn = make_learner(LearnerSpec(), 2, [0, 1, 2], rng=5)
    >>> sorted(lrn.q_tables()), lrn.q_tables()[0].shape
    ([0, 1, 2], (3, 2))
    """
    if spec.kind not in _REGISTRY:
        raise ModelError(
            f"unknown learner {spec.kind!r}; expected one of {', '.join(_REGISTRY)}", key="learner.kind"
        )
    validate_params(spec)
    return _REGISTRY[spec.kind][0](spec, n_actions, list(robots), rng)


def _no_params(params: Mapping[str, Any], file: str | None) -> None:
    if params:
        raise ModelError("this learner takes no params", file=file, key=f"learner.params.{next(iter(params))}")


def _wolf_params(params: Mapping[str, Any], file: str | None) -> None:
    for name in params:
        if name not in ("delta_win", "delta_lose"):
            raise ModelError("unknown key; expected delta_win or delta_lose", file=file, key=f"learner.params.{name}")
    values = {}
    for name, default in (("delta_win", 0.01), ("delta_lose", 0.04)):
        v = params.get(name, default)
        if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v) or not 0 < v <= 1:
            raise ModelError(f"expected a number in (0, 1], got {v!r}", file=file, key=f"learner.params.{name}")
        values[name] = v
    if values["delta_lose"] <= values["delta_win"]:
        raise ModelError("WoLF needs delta_lose > delta_win", file=file, key="learner.params.delta_lose")


def _pinned_params(params: Mapping[str, Any], file: str | None) -> None:
    for name in params:
        if name != "circuits":
            raise ModelError("unknown key; expected circuits", file=file, key=f"learner.params.{name}")
    circuits = params.get("circuits")
    if not isinstance(circuits, list | tuple) or any(
            isinstance(k, bool) or not isinstance(k, int) or k < 0 for k in circuits):
        raise ModelError(f"expected a list of circuit indices (one per robot), got {circuits!r}",
                         file=file, key="learner.params.circuits")


register_learner("q", QLearner, validate=_no_params)
register_learner("random", RandomLearner, validate=_no_params)
register_learner("fixed", FixedLearner, validate=_no_params)
register_learner("pinned", PinnedLearner, validate=_pinned_params)
register_learner("wolf-phc", WolfPHCLearner, validate=_wolf_params)

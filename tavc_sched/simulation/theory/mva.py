"""Mean Value Analysis (MVA) of closed queueing networks.

A closed network has ``M`` stations and ``C`` classes of customers; class ``c`` has a
fixed population ``N_c`` and an optional think time ``Z_c`` (a delay outside the
stations). Station ``i`` is one of

* ``delay``: infinite servers, a customer of class ``c`` spends ``D_ic`` there;
* ``fcfs``: one exponential server (processor sharing when classes differ in demand,
  which is what the product-form MVA formula is exact for);
* ``ld``: load dependent, with ``n`` customers present it works at ``alpha(n)`` times
  the speed of one server (``alpha(n) = min(n, m)`` is an ``m``-server station,
  ``alpha(n) = n`` a delay station). Beyond the end of the given ``alpha`` array its
  last value holds.

``D_ic`` is the service demand (service time times visit ratio). Methods:

* ``exact``: the MVA recursion over population vectors (Reiser and Lavenberg 1980),
  with the marginal-probability recursion at load-dependent stations;
* ``load-dependent``: the marginal-probability recursion at every queueing station
  (FCFS stations as ``alpha = 1``); exact as well, a second method to check the first;
* ``schweitzer``: the Bard-Schweitzer fixed point for large populations (delay and
  FCFS stations only);
* ``auto``: exact when the population lattice is small enough, else Schweitzer.

See ``docs/mva.md`` for the recursions and the file format of :func:`load_network`.

Examples
--------
>>> net = ClosedNetwork([Station("cpu", "fcfs", demand=1.0), Station("disk", "fcfs", demand=2.0)])
>>> res = mva(net, 3)
>>> round(float(res.throughput[0]), 6)     # 7/15, see the hand derivation in the tests
0.466667
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError, SolverError, TooLargeError
from tavc_sched.model.kinds import read_toml

KINDS = ("delay", "fcfs", "ld")
METHODS = ("auto", "exact", "load-dependent", "schweitzer")

#: Default cap on the number of population vectors an exact multi-class MVA visits;
#: about a microsecond each (benchmarks/bench_mva.py), so about a second and ~100 MB.
MAX_STATES = 1_000_000


def _as_vector(value: Any, *, name: str, key: str | None = None,
               file: str | None = None) -> np.ndarray:
    """Return a finite, non-negative float array of ndim 0 or 1, or raise ModelError."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a number or a list of numbers, got {value!r}",
                         file=file, key=key) from None
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size == 0):
        raise ModelError(f"{name} must be a number or a non-empty list of numbers",
                         file=file, key=key)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ModelError(f"{name} must be finite and non-negative, got {value!r}",
                         file=file, key=key)
    return arr


@dataclass(frozen=True, eq=False)
class Station:
    """One station of a closed network.

    Give either ``demand`` (seconds per class per cycle) or ``service_time`` with
    ``visits`` (demand = service time x visits; visits default to 1). A scalar applies
    to every class.

    Parameters
    ----------
    name
        Unique name within the network.
    kind
        ``"delay"``, ``"fcfs"`` or ``"ld"``.
    demand, service_time, visits
        Per-class arrays (or scalars) of non-negative numbers.
    rate_multiplier
        ``alpha(1), alpha(2), ...`` for an ``ld`` station (positive; the last value
        holds beyond the array). Only for ``ld``.

    Examples
    --------
    >>> Station("disk", "fcfs", service_time=0.03, visits=[10, 20]).demand.tolist()
    [0.3, 0.6]
    >>> Station("two-servers", "ld", demand=1.0, rate_multiplier=[1, 2]).alpha(5)
    2.0
    """

    name: str
    kind: str = "fcfs"
    demand: Any = None
    service_time: Any = None
    visits: Any = None
    rate_multiplier: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ModelError(f"station name must be a non-empty string, got {self.name!r}")
        where = f"station {self.name!r}"
        if self.kind not in KINDS:
            raise ModelError(f"{where}: kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if (self.demand is None) == (self.service_time is None):
            raise ModelError(f"{where}: give exactly one of demand or service_time (+ visits)")
        if self.demand is not None:
            if self.visits is not None:
                raise ModelError(f"{where}: visits go with service_time, not with demand")
            demand = _as_vector(self.demand, name=f"{where}: demand")
            visits = np.ones_like(demand)
        else:
            service = _as_vector(self.service_time, name=f"{where}: service_time")
            visits = _as_vector(1.0 if self.visits is None else self.visits,
                                name=f"{where}: visits")
            try:
                demand = service * visits
            except ValueError:
                raise ModelError(f"{where}: service_time and visits have different lengths") \
                    from None
            visits = np.broadcast_to(visits, demand.shape).copy()
        object.__setattr__(self, "demand", demand)
        object.__setattr__(self, "visits", visits)
        if self.kind == "ld":
            if self.rate_multiplier is None:
                raise ModelError(f"{where}: an ld station needs rate_multiplier")
            alpha = _as_vector(self.rate_multiplier, name=f"{where}: rate_multiplier")
            alpha = np.atleast_1d(alpha)
            if np.any(alpha <= 0):
                raise ModelError(f"{where}: rate_multiplier must be positive")
            object.__setattr__(self, "rate_multiplier", alpha)
        elif self.rate_multiplier is not None:
            raise ModelError(f"{where}: rate_multiplier is only for kind 'ld'")

    def alpha(self, n: int) -> float:
        """Speed-up ``alpha(n)`` with ``n >= 1`` customers (1 for fcfs, n for delay)."""
        if self.kind == "fcfs":
            return 1.0
        if self.kind == "delay":
            return float(n)
        a = self.rate_multiplier
        return float(a[min(n, a.size) - 1])


@dataclass(frozen=True, eq=False)
class ClosedNetwork:
    """A closed queueing network: stations, class names and per-class think times.

    Examples
    --------
    >>> net = ClosedNetwork([Station("q", demand=[1.0, 2.0])], classes=["a", "b"], think_time=5)
    >>> net.demands.tolist(), net.think.tolist()
    ([[1.0, 2.0]], [5.0, 5.0])
    """

    stations: Sequence[Station]
    classes: Sequence[str] | None = None
    think_time: Any = None
    name: str = ""
    demands: np.ndarray = field(init=False, repr=False)
    visit_ratios: np.ndarray = field(init=False, repr=False)
    think: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        stations = tuple(self.stations)
        if not stations:
            raise ModelError("a network needs at least one station")
        names = [s.name for s in stations]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ModelError(f"station names must be unique, repeated: {', '.join(dup)}")
        sizes = {s.demand.size for s in stations if s.demand.ndim == 1}
        if self.classes is not None:
            classes = tuple(str(c) for c in self.classes)
        else:
            count = max(sizes, default=1)
            classes = ("jobs",) if count == 1 else tuple(f"class{c}" for c in range(count))
        if not classes or len(set(classes)) != len(classes):
            raise ModelError("classes must be a non-empty list of unique names")
        n_classes = len(classes)
        demands = np.empty((len(stations), n_classes))
        visits = np.empty_like(demands)
        for i, s in enumerate(stations):
            if s.demand.ndim == 1 and s.demand.size != n_classes:
                raise ModelError(f"station {s.name!r}: {s.demand.size} demands for "
                                 f"{n_classes} classes")
            demands[i] = s.demand
            visits[i] = s.visits
        think = _as_vector(0.0 if self.think_time is None else self.think_time,
                           name="think_time")
        if think.ndim == 1 and think.size != n_classes:
            raise ModelError(f"think_time has {think.size} entries for {n_classes} classes")
        think = np.broadcast_to(think, (n_classes,)).copy()
        idle = [classes[c] for c in range(n_classes) if demands[:, c].sum() + think[c] <= 0]
        if idle:
            raise ModelError(f"class(es) {', '.join(idle)} have zero total demand and think "
                             "time (infinite throughput)")
        object.__setattr__(self, "stations", stations)
        object.__setattr__(self, "classes", classes)
        object.__setattr__(self, "demands", demands)
        object.__setattr__(self, "visit_ratios", visits)
        object.__setattr__(self, "think", think)

    @property
    def n_classes(self) -> int:
        return len(self.classes)

    @property
    def n_stations(self) -> int:
        return len(self.stations)

    @property
    def has_ld(self) -> bool:
        return any(s.kind == "ld" for s in self.stations)


@dataclass(frozen=True, eq=False)
class MVAResult:
    """Performance measures of one population.

    Attributes
    ----------
    throughput : (C,) cycles per second of each class (throughput at a station is
        ``throughput * visits``).
    response_time : (M, C) residence time per cycle at each station (seconds; divide
        by the visit ratio for the time per visit).
    queue_length : (M, C) mean number of customers of each class at each station.
    utilisation : (M, C) busy fraction due to each class: ``X_c D_ic`` (the
        utilisation law) at fcfs stations, the mean number of busy servers ``X_c D_ic``
        at delay stations, and ``1 - p_i(0)`` shared in proportion to ``X_c D_ic`` at
        ld stations.
    cycle_time : (C,) think time plus residence times, ``N_c / X_c``.
    marginals : station name -> ``p_i(j)``, ``j = 0..N``, for stations solved with the
        marginal-probability recursion.
    """

    network: ClosedNetwork
    population: np.ndarray
    method: str
    throughput: np.ndarray
    response_time: np.ndarray
    queue_length: np.ndarray
    utilisation: np.ndarray
    cycle_time: np.ndarray
    iterations: int | None = None
    marginals: dict[str, np.ndarray] = field(default_factory=dict)

    def station_throughput(self) -> np.ndarray:
        """(M, C) completions per second at each station: class throughput x visits."""
        return self.network.visit_ratios * self.throughput

    def to_frame(self) -> pd.DataFrame:
        """Tidy table: one row per station and class.

        Examples
        --------
        >>> net = ClosedNetwork([Station("q", demand=2.0)], think_time=2.0)
        >>> mva(net, 1).to_frame()[["station", "throughput", "queue_length"]]
          station  throughput  queue_length
        0       q        0.25           0.5
        """
        rows = []
        xs = self.station_throughput()
        for i, s in enumerate(self.network.stations):
            for c, cls in enumerate(self.network.classes):
                rows.append({
                    "station": s.name, "kind": s.kind, "class": cls,
                    "population": int(self.population[c]), "method": self.method,
                    "throughput": xs[i, c], "response_time": self.response_time[i, c],
                    "queue_length": self.queue_length[i, c],
                    "utilisation": self.utilisation[i, c],
                    "cycle_time": self.cycle_time[c],
                })
        return pd.DataFrame(rows)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready measures keyed by station then class (plus per-class totals)."""
        xs = self.station_throughput()
        stations = {
            s.name: {
                cls: {"throughput": float(xs[i, c]),
                      "response_time": float(self.response_time[i, c]),
                      "queue_length": float(self.queue_length[i, c]),
                      "utilisation": float(self.utilisation[i, c])}
                for c, cls in enumerate(self.network.classes)
            }
            for i, s in enumerate(self.network.stations)
        }
        classes = {
            cls: {"population": int(self.population[c]),
                  "throughput": float(self.throughput[c]),
                  "cycle_time": float(self.cycle_time[c])}
            for c, cls in enumerate(self.network.classes)
        }
        return {"method": self.method, "stations": stations, "classes": classes}


# ---------------------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------------------
#: Largest population of a class: Schweitzer's fixed point is cheap at any size, but
#: beyond this counts lose their integer precision in float arithmetic long before.
MAX_POPULATION = 10**9


def _population(network: ClosedNetwork, population: int | Sequence[int]) -> np.ndarray:
    for n in np.atleast_1d(np.asarray(population, dtype=object)).ravel():
        if isinstance(n, int | np.integer | float) and not isinstance(n, bool) and n > MAX_POPULATION:
            raise ModelError(f"expected at most {MAX_POPULATION:,} customers per class, got "
                             f"{n:,}")
    pop = np.atleast_1d(np.asarray(population))
    if pop.ndim != 1 or pop.size != network.n_classes:
        raise ModelError(f"population needs {network.n_classes} entries (one per class), "
                         f"got {population!r}")
    if not np.issubdtype(pop.dtype, np.integer):
        if not np.all(np.equal(np.mod(pop, 1), 0)):
            raise ModelError(f"population must be whole numbers, got {population!r}")
        pop = pop.astype(np.int64)
    if np.any(pop < 0):
        raise ModelError(f"population must be non-negative, got {population!r}")
    return pop.astype(np.int64)


def lattice_size(population: Sequence[int]) -> int:
    """Number of population vectors ``0 <= k <= N`` the exact recursion visits.

    Examples
    --------
    >>> lattice_size([3, 2])
    12
    """
    return math.prod(int(n) + 1 for n in population)


def mva(network: ClosedNetwork, population: int | Sequence[int], method: str = "auto", *,
        tol: float = 1e-10, max_iter: int = 10_000,
        max_states: int = MAX_STATES) -> MVAResult:
    """Solve a closed network for one population vector.

    Parameters
    ----------
    network
        The network.
    population
        Customers per class (an int for a single-class network).
    method
        ``"auto"``, ``"exact"``, ``"load-dependent"`` or ``"schweitzer"``.
    tol, max_iter
        Schweitzer's stopping rule: largest change of a queue length below ``tol``
        (relative to the population), at most ``max_iter`` iterations, else SolverError.
    max_states
        Refuse (TooLargeError) an exact solution visiting more population vectors.

    Examples
    --------
    >>> net = ClosedNetwork([Station("think", "delay", demand=4.0), Station("q", demand=1.0)])
    >>> round(float(mva(net, 1).throughput[0]), 3)
    0.2
    >>> round(float(mva(net, 50, "schweitzer").throughput[0]), 3)   # bound 1/D = 1
    0.998
    """
    pop = _population(network, population)
    method = _choose_method(network, pop, method, max_states)
    if method == "schweitzer":
        return _schweitzer(network, pop, tol=tol, max_iter=max_iter)
    return _exact(network, pop, force_ld=method == "load-dependent", keep_levels=False)[-1]


def mva_sweep(network: ClosedNetwork, max_n: int, method: str = "auto", **kwargs: Any
              ) -> list[MVAResult]:
    """Solve a single-class network for ``n = 1..max_n`` (one exact recursion).

    Examples
    --------
    >>> net = ClosedNetwork([Station("q", demand=1.0), Station("d", "delay", demand=1.0)])
    >>> [round(float(r.throughput[0]), 3) for r in mva_sweep(net, 3)]
    [0.5, 0.8, 0.938]
    """
    if network.n_classes != 1:
        raise ModelError("mva_sweep needs a single-class network; call mva per population")
    if int(max_n) != max_n or max_n < 1:
        raise ModelError(f"max_n must be a positive whole number, got {max_n!r}")
    max_n = int(max_n)
    chosen = _choose_method(network, np.array([max_n]), method,
                            kwargs.get("max_states", MAX_STATES))
    if chosen == "schweitzer":
        return [_schweitzer(network, np.array([n]), tol=kwargs.get("tol", 1e-10),
                            max_iter=kwargs.get("max_iter", 10_000))
                for n in range(1, max_n + 1)]
    return _exact(network, np.array([max_n]), force_ld=chosen == "load-dependent",
                  keep_levels=True)[1:]


def _choose_method(network: ClosedNetwork, pop: np.ndarray, method: str,
                   max_states: int) -> str:
    if method not in METHODS:
        raise ModelError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    size = lattice_size(pop)
    if method == "auto":
        if network.n_classes == 1 or size <= max_states:
            return "exact"
        if network.has_ld:
            raise TooLargeError(
                f"exact MVA would visit {size:,} population vectors (limit {max_states:,}) "
                "and Schweitzer's approximation does not handle ld stations")
        return "schweitzer"
    if method == "schweitzer" and network.has_ld:
        ld = [s.name for s in network.stations if s.kind == "ld"]
        raise ModelError(f"schweitzer handles delay and fcfs stations only; ld: {', '.join(ld)}")
    if method in ("exact", "load-dependent") and size > max_states:
        raise TooLargeError(
            f"exact MVA would visit {size:,} population vectors (limit {max_states:,}); "
            "use method='schweitzer' or raise max_states")
    return method


# ---------------------------------------------------------------------------------------
# Exact recursion (one code path for single- and multi-class, with or without LD)
# ---------------------------------------------------------------------------------------
def _exact(network: ClosedNetwork, pop: np.ndarray, *, force_ld: bool,
           keep_levels: bool) -> list[MVAResult]:
    """Exact MVA over the population lattice, one total-population level at a time.

    At a fixed-rate queue ``R_ic(K) = D_ic (1 + Q_i(K - e_c))``; at a delay station
    ``R_ic = D_ic``; at a load-dependent station (Reiser-Lavenberg with marginals)
    ``R_ic(K) = D_ic sum_j j / alpha_i(j) p_i(j - 1 | K - e_c)`` and
    ``p_i(j | K) = sum_c X_c(K) D_ic / alpha_i(j) p_i(j - 1 | K - e_c)``.
    All vectors of one level are solved at once (numpy over the level); queue lengths
    are kept for the whole lattice, marginal probabilities for the previous level only.
    """
    demands, think = network.demands, network.think
    n_st, n_cl = demands.shape
    total = int(pop.sum())
    kinds = [s.kind for s in network.stations]
    use_ld = np.array([k == "ld" or (force_ld and k == "fcfs") for k in kinds])
    queue = np.array([k == "fcfs" for k in kinds]) & ~use_ld
    ld_idx = np.flatnonzero(use_ld)
    # 1 / alpha_i(j) and j / alpha_i(j) for j = 0..total (column 0 unused).
    alpha = np.ones((ld_idx.size, total + 1))
    for row, i in enumerate(ld_idx):
        st = network.stations[i]
        alpha[row, 1:] = [st.alpha(j) for j in range(1, total + 1)]
    inv_alpha = 1.0 / alpha
    j_over_alpha = np.arange(total + 1) * inv_alpha
    d_ld = demands[ld_idx]                                      # (L, C)

    # The lattice 0 <= k <= pop, flat index f = sum_c k_c stride_c.
    shape = tuple(int(n) + 1 for n in pop)
    strides = np.array([math.prod(shape[c + 1:]) for c in range(n_cl)], dtype=np.int64)
    vectors = np.indices(shape).reshape(n_cl, -1).T             # (S, C), row f = vector f
    levels = vectors.sum(axis=1)
    order = np.argsort(levels, kind="stable")
    starts = np.searchsorted(levels[order], np.arange(total + 2))
    position = np.empty(len(vectors), dtype=np.int64)           # index within its level
    for n in range(total + 1):
        position[order[starts[n]:starts[n + 1]]] = np.arange(starts[n + 1] - starts[n])
    q_all = np.zeros((len(vectors), n_st))
    p_prev = np.zeros((1, ld_idx.size, total + 1))
    p_prev[:, :, 0] = 1.0

    results: list[MVAResult] = []
    if keep_levels or total == 0:
        results.append(_finish(network, np.zeros(n_cl, dtype=np.int64), np.zeros(n_cl),
                               np.zeros((n_st, n_cl)), p_prev[0], ld_idx, force_ld))
    for n in range(1, total + 1):
        flat = order[starts[n]:starts[n + 1]]                   # (S_n,)
        k = vectors[flat]                                       # (S_n, C)
        r = np.broadcast_to(demands, (len(flat), n_st, n_cl)).copy()
        x = np.zeros((len(flat), n_cl))
        p_new = np.zeros((len(flat), ld_idx.size, total + 1))
        for c in range(n_cl):
            has = k[:, c] > 0
            if not has.any():
                continue
            prev = flat[has] - strides[c]
            r_c = r[has, :, c]
            r_c[:, queue] *= 1.0 + q_all[prev][:, queue]
            if ld_idx.size:
                pp = p_prev[position[prev], :, :n]              # (s, L, n)
                r_c[:, ld_idx] *= (pp * j_over_alpha[None, :, 1:n + 1]).sum(axis=2)
            r[has, :, c] = r_c
            x[has, c] = k[has, c] / (think[c] + r_c.sum(axis=1))
            if ld_idx.size:
                p_new[has, :, 1:n + 1] += (x[has, c][:, None] * d_ld[:, c])[:, :, None] * pp
        q_all[flat] = np.einsum("sic,sc->si", r, x)
        if ld_idx.size:
            p_new[:, :, 1:n + 1] *= inv_alpha[None, :, 1:n + 1]
            # p(0) by complement: the classical recursion; clip the rounding noise it
            # accumulates when a station is nearly saturated.
            p_new[:, :, 0] = np.clip(1.0 - p_new[:, :, 1:].sum(axis=2), 0.0, 1.0)
        p_prev = p_new
        if keep_levels:
            rows = range(len(flat))
        elif n == total:
            rows = [int(np.flatnonzero((k == pop).all(axis=1))[0])]
        else:
            rows = []
        for s in rows:
            results.append(_finish(network, k[s].astype(np.int64), x[s], r[s], p_new[s],
                                   ld_idx, force_ld))
    return results


def _finish(network: ClosedNetwork, k: np.ndarray, x: np.ndarray, r: np.ndarray,
            probs: np.ndarray, ld_idx: np.ndarray, force_ld: bool) -> MVAResult:
    demands = network.demands
    util = demands * x
    marginals = {}
    for row, i in enumerate(ld_idx):
        st = network.stations[i]
        marginals[st.name] = probs[row].copy()
        if st.kind == "ld":
            busy = 1.0 - probs[row, 0]
            share = util[i].sum()
            util[i] = busy * util[i] / share if share > 0 else 0.0
    q = r * x
    with np.errstate(divide="ignore", invalid="ignore"):
        cycle = np.where(x > 0, k / np.where(x > 0, x, 1.0), np.nan)
    return MVAResult(network=network, population=k.astype(np.int64),
                     method="load-dependent" if force_ld else "exact", throughput=x,
                     response_time=r, queue_length=q, utilisation=util, cycle_time=cycle,
                     marginals=marginals)


# ---------------------------------------------------------------------------------------
# Bard-Schweitzer approximate MVA
# ---------------------------------------------------------------------------------------
def _schweitzer(network: ClosedNetwork, pop: np.ndarray, *, tol: float,
                max_iter: int) -> MVAResult:
    """Bard-Schweitzer: estimate ``Q_i(N - e_c)`` by ``Q_i(N) - Q_ic(N) / N_c``, iterate."""
    demands, think = network.demands, network.think
    n_st, n_cl = demands.shape
    queue = np.array([s.kind == "fcfs" for s in network.stations])
    active = pop > 0
    q = np.zeros((n_st, n_cl))
    q[:, active] = pop[active] / n_st                        # customers spread evenly
    safe_pop = np.where(active, pop, 1)
    x = np.zeros(n_cl)
    r = np.zeros((n_st, n_cl))
    iteration = 0
    while iteration < max_iter:
        iteration += 1
        arrival = q.sum(axis=1, keepdims=True) - q / safe_pop   # seen by an arriving c
        r = demands.copy()
        r[queue] *= 1.0 + arrival[queue]
        x = np.where(active, pop / (think + r.sum(axis=0)), 0.0)
        q_new = r * x
        change = np.max(np.abs(q_new - q)) if q.size else 0.0
        q = q_new
        if change <= tol * max(1.0, float(pop.sum())):
            break
    else:
        raise SolverError(f"Schweitzer MVA did not converge in {max_iter} iterations "
                          f"(last change {change:.3g} > tol {tol:g}); raise max_iter or tol")
    with np.errstate(divide="ignore", invalid="ignore"):
        cycle = np.where(active, pop / np.where(x > 0, x, 1.0), np.nan)
    return MVAResult(network=network, population=pop, method="schweitzer", throughput=x,
                     response_time=r, queue_length=q, utilisation=demands * x,
                     cycle_time=cycle, iterations=iteration)


# ---------------------------------------------------------------------------------------
# Network files
# ---------------------------------------------------------------------------------------
_NETWORK_KEYS = ("name", "classes", "think_time", "population", "source")
_STATION_KEYS = ("name", "kind", "demand", "service_time", "visits", "rate_multiplier")


def network_from_mapping(data: dict[str, Any], *, file: str | None = None) -> ClosedNetwork:
    """Build a network from the parsed TOML of a network file (see :func:`load_network`).

    Examples
    --------
    >>> net = network_from_mapping({"stations": [{"name": "q", "demand": 1.0}]})
    >>> net.stations[0].kind
    'fcfs'
    """
    for top in data:
        if top not in ("network", "stations"):
            raise ModelError("unknown table (expected [network] and [[stations]])",
                             file=file, key=top)
    head = data.get("network", {})
    if not isinstance(head, dict):
        raise ModelError("expected a table", file=file, key="network")
    for key in head:
        if key not in _NETWORK_KEYS:
            raise ModelError(f"unknown key (expected one of {', '.join(_NETWORK_KEYS)})",
                             file=file, key=f"network.{key}")
    rows = data.get("stations")
    if not isinstance(rows, list) or not rows:
        raise ModelError("expected at least one [[stations]] table", file=file, key="stations")
    stations = []
    for i, row in enumerate(rows):
        where = f"stations[{i}]"
        if not isinstance(row, dict):
            raise ModelError("expected a table", file=file, key=where)
        for key in row:
            if key not in _STATION_KEYS:
                raise ModelError(f"unknown key (expected one of {', '.join(_STATION_KEYS)})",
                                 file=file, key=f"{where}.{key}")
        if "name" not in row:
            raise ModelError("missing station name", file=file, key=f"{where}.name")
        try:
            stations.append(Station(**row))
        except ModelError as exc:
            field_name = next((k for k in _STATION_KEYS if k in exc.reason and k in row),
                              None)
            raise ModelError(exc.reason, file=file,
                             key=f"{where}.{field_name}" if field_name else where) from None
        except TypeError as exc:
            raise ModelError(str(exc), file=file, key=where) from None
    try:
        return ClosedNetwork(stations, classes=head.get("classes"),
                             think_time=head.get("think_time"), name=head.get("name", ""))
    except ModelError as exc:
        key = "network.think_time" if "think_time" in exc.reason else "network"
        raise ModelError(exc.reason, file=file, key=key) from None


def load_network(path: str | Path) -> ClosedNetwork:
    """Read a network TOML file (format in ``docs/mva.md``).

    Examples
    --------
    >>> import tempfile, os
    >>> text = '[network]\\nname = "two"\\n[[stations]]\\nname = "q"\\ndemand = 2.0\\n'
    >>> with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
    ...     _ = f.write(text)
    >>> load_network(f.name).name
    'two'
    >>> os.unlink(f.name)
    """
    path = Path(path)
    data = read_toml(path)
    try:
        return network_from_mapping(data, file=str(path))
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ModelError):
            raise
        # A value of the wrong type that validation let through (e.g. `classes = 0`):
        # still an input error naming the file, not a traceback.
        raise ModelError(f"malformed network table: {exc}", file=str(path),
                         key="network") from None

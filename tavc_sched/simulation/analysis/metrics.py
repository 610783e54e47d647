"""Metrics of simulated trials, computed from :class:`TrialLog` tables only.

Every function here reads the tidy tables of a trial log (``robots``, ``visits``,
``traversals``, ``q_snapshots``; see ``docs/architecture.md``) and nothing else, so the
queueing and the spatial backends share them.

System state (DESIGN.md, paper section 6): a robot is counted on the circuit of the last
target (source or sink) it visited.

* ``by="circuit"``: the state lists the number of robots on each circuit in circuit order,
  ``"h:l"`` for the paper's two circuits (``"3:3"``).
* ``by="group"``: the state lists, for each robot group in order of first appearance in
  the ``robots`` table, the number of its robots on the *counted circuit* (by default the
  circuit of greatest value), ``"f:s"`` for the paper's fast and slow robots (16 states
  for 3 + 3).

A robot joins counted on its ``start_circuit`` (the sink it stands at); time during
which some present robot has no known last target has no state, is left out of the
distribution and is reported as ``undefined_s``. Robots count from ``added_s`` until
``removed_s``.

Shares are percentages of the defined time in the window; aggregated over trials they
are reported as mean and sample standard deviation (ddof = 1, the paper's ``s``).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError

__all__ = [
    "StateSpace",
    "state_space",
    "state_intervals",
    "state_time",
    "possible_states",
    "state_time_distribution",
    "summarize_state_time",
    "share_text",
    "trial_shares",
    "modal_state",
    "total_variation",
    "performance",
    "performance_over_time",
    "traversal_table",
    "traversal_time_summary",
    "measured_traversal_times",
    "measured_completion_frequencies",
    "q_table_snapshots",
    "final_q_tables",
    "q_per_robot",
    "q_summary",
    "delivery_log",
    "eq9_check",
    "binomial_baseline",
    "group_binomial_baseline",
    "trial_end_s",
]

StateBy = Literal["circuit", "group"]

_ABSENT = -2  # location code of a robot before it is added or after it is removed
_UNDEFINED = -1  # present but no target visited yet


# --------------------------------------------------------------------------------------
# Reading logs


def _table(log: Any, name: str) -> pd.DataFrame:
    frame = getattr(log, name, None)
    if frame is None:
        raise ModelError(f"trial log has no {name!r} table", key=name)
    return frame


def _n_circuits(log: Any) -> int:
    """Number of circuits of the trial's scenario (falls back on the circuits seen)."""
    for attr in ("n_circuits",):
        value = getattr(log, attr, None)
        if value is not None:
            return int(value)
    circuits = getattr(log, "circuits", None)
    if circuits is not None and not isinstance(circuits, int | float):
        return len(circuits)
    meta = getattr(log, "meta", None) or {}
    if "circuits" in meta:
        return len(meta["circuits"])
    seen = [_table(log, "visits")["circuit"], _table(log, "traversals")["circuit"]]
    top = max((int(s.max()) for s in seen if len(s)), default=1)
    return max(2, top + 1)


def _circuit_values(log: Any, n_circuits: int) -> np.ndarray:
    """Value of each circuit, from the log's metadata or from its traversals."""
    meta = getattr(log, "meta", None) or {}
    circuits = getattr(log, "circuits", None) or meta.get("circuits")
    if circuits and isinstance(circuits[0], dict) and "value" in circuits[0]:
        return np.array([float(c["value"]) for c in circuits])
    for key in ("values", "circuit_values"):
        if key in meta and len(meta[key]) == n_circuits:
            return np.array([float(v) for v in meta[key]])
    values = np.full(n_circuits, np.nan)
    trav = _table(log, "traversals")
    if len(trav):
        last = trav.groupby("circuit")["value"].last()
        for k, v in last.items():
            values[int(k)] = float(v)
    return values


def trial_end_s(log: Any) -> float:
    """Simulated end time of a trial, in seconds.

    Uses the log's own duration when it records one (``duration_s``, ``end_s`` or
    ``hours``), else the time of its last recorded visit or traversal.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> trial_end_s(SimpleNamespace(duration_s=36000.0))
    36000.0
    """
    for attr, scale in (("duration_s", 1.0), ("end_s", 1.0), ("hours", 3600.0)):
        value = getattr(log, attr, None)
        if value is not None:
            return float(value) * scale
    meta = getattr(log, "meta", None) or {}
    for key, scale in (("duration_s", 1.0), ("end_s", 1.0), ("hours", 3600.0)):
        if key in meta:
            return float(meta[key]) * scale
    times = [0.0]
    visits = getattr(log, "visits", None)
    if visits is not None and len(visits):
        times.append(float(visits["time_s"].max()))
    trav = getattr(log, "traversals", None)
    if trav is not None and len(trav):
        times.append(float(trav["end_s"].max()))
    return max(times)


def _window(log: Any, start_h: float, end_h: float | None) -> tuple[float, float]:
    end = trial_end_s(log) if end_h is None else float(end_h) * 3600.0
    start = float(start_h) * 3600.0
    if end < start:
        raise ModelError(f"window ends ({end / 3600:g} h) before it starts ({start_h:g} h)")
    return start, end


# --------------------------------------------------------------------------------------
# State space


@dataclass(frozen=True)
class StateSpace:
    """How robots are counted into a system state.

    Parameters
    ----------
    by
        ``"circuit"`` (counts per circuit, ``h:l``) or ``"group"`` (counts per group on
        ``circuit``, ``f:s``).
    n_circuits
        Number of circuits.
    groups
        Group names in label order (``by="group"`` only).
    circuit
        The counted circuit for ``by="group"`` (the high-value circuit).

    Examples
    --------
    >>> StateSpace("circuit", 2).labels({None: 2})
    ['0:2', '1:1', '2:0']
    >>> StateSpace("group", 2, ("fast", "slow"), 0).labels({"fast": 1, "slow": 1})
    ['0:0', '0:1', '1:0', '1:1']
    """

    by: StateBy
    n_circuits: int
    groups: tuple[str, ...] = ()
    circuit: int = 0

    def __post_init__(self) -> None:
        if self.by not in ("circuit", "group"):
            raise ModelError(f"state 'by' must be 'circuit' or 'group', got {self.by!r}")
        if self.n_circuits < 1:
            raise ModelError(f"need at least one circuit, got {self.n_circuits}")
        if self.by == "group" and not self.groups:
            raise ModelError("a group state space needs at least one group")
        if not 0 <= self.circuit < self.n_circuits:
            raise ModelError(f"counted circuit {self.circuit} is not a circuit index")

    def size(self, present: dict[str | None, int]) -> int:
        """The number of states for the given present robots, without listing them.

        Examples
        --------
        >>> StateSpace("circuit", 12).size({None: 100})   # C(111, 11): never listed
        473239787751081
        """
        if self.by == "circuit":
            n = sum(present.values())
            return math.comb(n + self.n_circuits - 1, self.n_circuits - 1)
        return math.prod(present.get(g, 0) + 1 for g in self.groups)

    def labels(self, present: dict[str | None, int]) -> list[str]:
        """All state labels for the given number of present robots per group, in order.

        Raises ``ModelError`` when there are more than :data:`MAX_LISTED_STATES` (a
        hundred robots on twelve circuits have 4.7e14 states).
        """
        size = self.size(present)
        if size > MAX_LISTED_STATES:
            raise ModelError(f"the state space has {size:.3g} states, too many to list (at "
                             f"most {MAX_LISTED_STATES}); only visited states can be reported")
        if self.by == "circuit":
            tuples = list(_compositions(sum(present.values()), self.n_circuits))
        else:
            ranges = [range(present.get(g, 0) + 1) for g in self.groups]
            tuples = list(itertools.product(*ranges))
        return [":".join(map(str, t)) for t in sorted(tuples)]


#: The most states :meth:`StateSpace.labels` lists. Beyond it, distributions list only
#: the states visited (an unvisited state's zero is then implied, not printed).
MAX_LISTED_STATES = 10_000


def _compositions(n: int, k: int) -> Iterator[tuple[int, ...]]:
    """Every ``k``-tuple of non-negative integers summing to ``n``, in lexicographic order.

    Examples
    --------
    >>> list(_compositions(2, 2))
    [(0, 2), (1, 1), (2, 0)]
    """
    if k == 1:
        yield (n,)
        return
    for first in range(n + 1):
        for rest in _compositions(n - first, k - 1):
            yield (first, *rest)


def state_space(log: Any, by: StateBy | None = None, circuit: int | None = None) -> StateSpace:
    """The state space of a trial: by group when the robots form several groups.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> robots = pd.DataFrame({"robot": [0, 1], "group": ["fast", "slow"]})
    >>> log = SimpleNamespace(robots=robots, n_circuits=2, meta={"circuits": [
    ...     {"value": 2000.0}, {"value": 2200.0}]})
    >>> state_space(log)
    StateSpace(by='group', n_circuits=2, groups=('fast', 'slow'), circuit=1)
    """
    robots = _table(log, "robots")
    groups: tuple[str, ...] = ()
    if "group" in robots.columns:
        groups = tuple(str(g) for g in pd.unique(robots["group"].dropna()) if str(g) != "")
    k = _n_circuits(log)
    if by is None:
        by = "group" if len(groups) > 1 else "circuit"
    if by == "group" and circuit is None:
        values = _circuit_values(log, k)
        circuit = int(np.nanargmax(values)) if np.isfinite(values).any() else 0
    return StateSpace(by, k, groups, 0 if circuit is None else circuit)


# --------------------------------------------------------------------------------------
# State intervals


def _robot_groups(robots: pd.DataFrame, space: StateSpace) -> dict[int, int]:
    if space.by == "circuit":
        return {int(r): 0 for r in robots["robot"]}
    index = {g: i for i, g in enumerate(space.groups)}
    out = {}
    for r, g in zip(robots["robot"], robots["group"], strict=True):
        if pd.isna(g) or str(g) not in index:
            raise ModelError(f"robot {r} has no group; group states need every robot's group")
        out[int(r)] = index[str(g)]
    return out


def _location_arrays(log: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(time_s, robot, code)`` of every location change, in time order: a robot's
    location code from that time on.

    Ties: a robot is added before it visits and removed after; stable for the rest
    (additions in ``robots`` order, visits in log order).
    """
    robots = _table(log, "robots")
    visits = _table(log, "visits")
    rid = robots["robot"].to_numpy(int)
    added = (robots["added_s"].to_numpy(float) if "added_s" in robots.columns
             else np.zeros(len(robots)))
    added = np.where(np.isnan(added), 0.0, added)
    removed = (robots["removed_s"].to_numpy(float) if "removed_s" in robots.columns
               else np.full(len(robots), np.nan))
    # A robot joins counted on the circuit of the sink it stands at (``start_circuit``).
    start = (
        robots["start_circuit"].fillna(_UNDEFINED).to_numpy(int)
        if "start_circuit" in robots.columns
        else np.full(len(robots), _UNDEFINED)
    )
    start = np.where(start >= 0, start, _UNDEFINED)
    gone = ~np.isnan(removed)
    n_gone = int(gone.sum())
    vt = visits["time_s"].to_numpy(float)
    times = np.concatenate([added, vt, removed[gone]])
    who = np.concatenate([rid, visits["robot"].to_numpy(int), rid[gone]])
    code = np.concatenate([start, visits["circuit"].to_numpy(int),
                           np.full(n_gone, _ABSENT, dtype=int)]).astype(int)
    sort = _change_order(added, vt, removed[gone])
    return times[sort], who[sort], code[sort]


def _change_order(added: np.ndarray, visits: np.ndarray, removed: np.ndarray) -> np.ndarray:
    """The permutation sorting additions, visits and removals by time, then kind
    (added, visit, removed), then position: ``np.lexsort`` of those keys.

    The visits of a log come in time order, and there are few additions and removals,
    so they are merged into the visits with binary searches instead of sorting every
    change again (a 100-h trial has 50 000 visits); a log whose visits are out of order
    takes the full sort.

    Examples
    --------
    >>> _change_order(np.array([0.0, 5.0]), np.array([0.0, 5.0, 7.0]), np.array([5.0])).tolist()
    [0, 2, 1, 3, 5, 4]
    """
    n_a, n_v, n_r = len(added), len(visits), len(removed)
    if n_v > 1 and not (np.diff(visits) >= 0).all():
        times = np.concatenate([added, visits, removed])
        kind = np.concatenate([np.zeros(n_a, np.int64), np.ones(n_v, np.int64),
                               np.full(n_r, 2, np.int64)])
        return np.lexsort((kind, times))
    a_sort = np.argsort(added, kind="stable")
    r_sort = np.argsort(removed, kind="stable")
    a_t, r_t = added[a_sort], removed[r_sort]
    # Final position of each change: its rank in its own kind plus how many changes of
    # the other kinds come before it (ties: additions, then visits, then removals).
    pos_v = (np.arange(n_v) + np.searchsorted(a_t, visits, side="right")
             + np.searchsorted(r_t, visits, side="left"))
    pos_a = (np.arange(n_a) + np.searchsorted(visits, a_t, side="left")
             + np.searchsorted(r_t, a_t, side="left"))
    pos_r = (np.arange(n_r) + np.searchsorted(visits, r_t, side="right")
             + np.searchsorted(a_t, r_t, side="right"))
    perm = np.empty(n_a + n_v + n_r, dtype=np.int64)
    perm[pos_a] = a_sort
    perm[pos_v] = n_a + np.arange(n_v)
    perm[pos_r] = n_a + n_v + r_sort
    return perm


def _previous_of_same(who: np.ndarray, code: np.ndarray, fill: int) -> np.ndarray:
    """Each row's previous ``code`` of the same ``who`` (``fill`` for a first row)."""
    perm = np.argsort(who, kind="stable")
    w, c = who[perm], code[perm]
    prev = np.empty_like(c)
    if len(c):
        prev[0] = fill
        prev[1:] = c[:-1]
        prev[np.r_[True, w[1:] != w[:-1]]] = fill
    out = np.empty_like(c)
    out[perm] = prev
    return out


def _count_matrix(log: Any, space: StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times of the location changes and the counts after each change.

    Returns ``times`` (n,), ``counts`` (n, G, K) of robots per group and circuit and
    ``undefined`` (n,) robots present without a target yet.
    """
    times, who, codes = _location_arrays(log)
    groups = _robot_groups(_table(log, "robots"), space)
    n_groups = max(1, len(space.groups)) if space.by == "group" else 1
    k = space.n_circuits
    width = n_groups * (k + 1)  # column k of each group holds the undefined robots
    old = _previous_of_same(who, codes, _ABSENT)
    g = np.zeros(len(who), dtype=int)
    if groups:
        ids = np.fromiter(groups.keys(), dtype=np.int64, count=len(groups))
        vals = np.fromiter(groups.values(), dtype=np.int64, count=len(groups))
        srt = np.argsort(ids, kind="stable")
        ids, vals = ids[srt], vals[srt]
        pos = np.clip(np.searchsorted(ids, who), 0, len(ids) - 1)
        g = np.where(ids[pos] == who, vals[pos], 0)  # robots not in the table: group 0
    if len(codes) and codes.max(initial=0) >= k:
        raise ModelError(f"a visit names circuit {codes.max()} but there are {k} circuits")
    delta = np.zeros((len(who), width), dtype=np.int64)
    idx = np.arange(len(who))

    def column(code: np.ndarray, mask: np.ndarray) -> np.ndarray:
        return g[mask] * (k + 1) + np.where(code[mask] == _UNDEFINED, k, code[mask])

    # Each row has at most one old and one new location, so within each statement the
    # (row, column) pairs are distinct and plain fancy indexing adds exactly (np.add.at,
    # which also handles repeats, is several times slower).
    has_old = old != _ABSENT
    delta[idx[has_old], column(old, has_old)] -= 1
    has_new = codes != _ABSENT
    delta[idx[has_new], column(codes, has_new)] += 1
    counts = np.cumsum(delta, axis=0).reshape(len(who), n_groups, k + 1)
    return times, counts[:, :, :k], counts[:, :, k].sum(axis=1)


def _row_labels(table: np.ndarray) -> np.ndarray:
    """``"a:b:..."`` of every row of an integer table (object array), one join per
    distinct row."""
    if len(table) == 0:
        return np.array([], dtype=object)
    table = np.asarray(table, dtype=np.int64).reshape(len(table), -1)
    shifted = table - table.min()
    base = int(shifted.max()) + 1
    if float(base) ** table.shape[1] < 2.0**62:
        # One integer per row (digits in base ``base``): a 1-d unique is far faster.
        key = shifted @ (base ** np.arange(table.shape[1], dtype=np.int64))
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        uniq = table[first]
    else:
        uniq, inverse = np.unique(table, axis=0, return_inverse=True)
    labels = np.array([":".join(map(str, row)) for row in uniq.tolist()], dtype=object)
    return labels[inverse.reshape(-1)]


def _labels_of(counts: np.ndarray, space: StateSpace) -> np.ndarray:
    if space.by == "circuit":
        table = counts.sum(axis=1)
    else:
        table = counts[:, :, space.circuit]
    return _row_labels(table)


def state_intervals(
    log: Any,
    *,
    start_h: float = 0.0,
    end_h: float | None = None,
    by: StateBy | None = None,
    circuit: int | None = None,
) -> pd.DataFrame:
    """Piecewise-constant system state of one trial, clipped to a window.

    Returns
    -------
    DataFrame
        ``start_s, end_s, duration_s, state`` (``None`` while undefined) and
        ``present`` (robots present per group, as a label like ``"3:3"`` for groups or
        ``"6"`` for circuits).

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> log = SimpleNamespace(
    ...     robots=pd.DataFrame({"robot": [0, 1], "added_s": [0.0, 0.0]}),
    ...     visits=pd.DataFrame({"time_s": [0.0, 0.0, 50.0], "robot": [0, 1, 1],
    ...                          "circuit": [0, 1, 0], "target": ["sink"] * 3}),
    ...     traversals=pd.DataFrame(columns=["circuit", "value", "end_s"]),
    ...     n_circuits=2, duration_s=100.0)
    >>> state_intervals(log)[["start_s", "end_s", "state"]].values.tolist()
    [[0.0, 50.0, '1:1'], [50.0, 100.0, '2:0']]
    """
    space = state_space(log, by, circuit)
    a, b = _window(log, start_h, end_h)
    times, counts, undefined = _count_matrix(log, space)
    if len(times) == 0:
        return pd.DataFrame(columns=["start_s", "end_s", "duration_s", "state", "present"])
    # Keep only the last change at each instant: zero-length states carry no time.
    last = np.r_[times[1:] != times[:-1], True]
    times, counts, undefined = times[last], counts[last], undefined[last]
    ends = np.r_[times[1:], max(b, times[-1])]
    lo, hi = np.maximum(times, a), np.minimum(ends, b)
    keep = hi > lo
    labels = _labels_of(counts, space)
    labels = np.where(undefined > 0, None, labels)
    present = counts.sum(axis=2) if space.by == "group" else counts.sum(axis=(1, 2))[:, None]
    present_labels = _row_labels(present)
    frame = pd.DataFrame(
        {
            "start_s": lo[keep],
            "end_s": hi[keep],
            "duration_s": (hi - lo)[keep],
            "state": labels[keep],
            "present": present_labels[keep],
        }
    )
    return frame.reset_index(drop=True)


def _digits(keys: np.ndarray, base: int, width: int) -> list[str]:
    """``"a:b:..."`` labels of integer keys written in ``base`` with ``width`` digits.

    Examples
    --------
    >>> _digits(np.array([4, 6]), 3, 2)
    ['1:1', '2:0']
    """
    out = []
    for key in keys.tolist():
        digits = []
        for _ in range(width):
            key, d = divmod(int(key), base)
            digits.append(d)
        out.append(":".join(map(str, reversed(digits))))
    return out


def _robot_index(table_ids: np.ndarray, who: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sorted robot ids and each change's position among them.

    The ids come from the robots table (a few rows: a binary search per change instead
    of ``np.unique`` over every change); a change by a robot the table lacks falls back
    to the ids the changes name.

    Examples
    --------
    >>> ids, index = _robot_index(np.array([7, 3]), np.array([3, 7, 7]))
    >>> ids.tolist(), index.tolist()
    ([3, 7], [0, 1, 1])
    >>> ids, index = _robot_index(np.array([3]), np.array([3, 9]))
    >>> ids.tolist(), index.tolist()
    ([3, 9], [0, 1])
    """
    ids = np.unique(table_ids)
    index = np.searchsorted(ids, who)
    found = index < len(ids)
    if found.all() and (ids[index] == who).all():
        return ids, index
    ids, index = np.unique(who, return_inverse=True)
    return ids, index


@dataclass(frozen=True)
class _WindowKeys:
    """One trial's defined intervals in a window, keyed, before any label is built.

    ``keys`` and ``duration``: one integer state key and length per defined interval,
    in time order; ``undefined_s``: the time with a robot present but without a target;
    ``present``: the distinct keys of the robots present; ``base`` and the widths say
    how a key is written as a label (:func:`_digits`).
    """

    keys: np.ndarray
    duration: np.ndarray
    undefined_s: float
    present: np.ndarray
    base: int
    width: int
    present_width: int


def _window_keys(log: Any, space: StateSpace, start_h: float, end_h: float | None
                 ) -> _WindowKeys | None:
    """The state key of every defined interval of the window (``None``: no changes),
    from one compiled pass (:func:`_state_kernel.state_keys`) that keys every change by
    an integer instead of building a label per interval."""
    from tavc_sched.simulation.analysis._state_kernel import state_keys

    a, b = _window(log, start_h, end_h)
    times, who, codes = _location_arrays(log)
    if len(times) == 0:
        return None
    k = space.n_circuits
    if codes.max(initial=0) >= k:
        raise ModelError(f"a visit names circuit {codes.max()} but there are {k} circuits")
    robots = _table(log, "robots")
    ids, index = _robot_index(robots["robot"].to_numpy(np.int64), who)
    groups = _robot_groups(robots, space)
    group = np.array([groups.get(int(r), 0) for r in ids], dtype=np.int64)[index]
    n_groups = max(1, len(space.groups)) if space.by == "group" else 1
    keys, undefined, present = state_keys(
        index.astype(np.int64), codes.astype(np.int64), group, len(ids), n_groups, k,
        space.by == "circuit", space.circuit, _ABSENT, _UNDEFINED)
    last = np.r_[times[1:] != times[:-1], True]
    times, keys, undefined, present = times[last], keys[last], undefined[last], present[last]
    ends = np.r_[times[1:], max(b, times[-1])]
    lo, hi = np.maximum(times, a), np.minimum(ends, b)
    keep = hi > lo
    duration = (hi - lo)[keep]
    keys, undefined, present = keys[keep], undefined[keep], present[keep]
    defined = undefined == 0
    return _WindowKeys(
        keys=keys[defined], duration=duration[defined],
        undefined_s=float(pd.Series(duration[~defined]).sum()),
        present=np.unique(present[defined]), base=len(ids) + 1,
        width=k if space.by == "circuit" else n_groups,
        present_width=1 if space.by == "circuit" else n_groups)


def _state_durations(log: Any, space: StateSpace, start_h: float, end_h: float | None
                     ) -> tuple[pd.Series, float, list[str]]:
    """Seconds per state label in the window, undefined seconds, and the present labels.

    The durations :func:`state_intervals` gives, summed per state with pandas' sum
    (:func:`_window_keys`); only the distinct keys get a label.
    """
    w = _window_keys(log, space, start_h, end_h)
    if w is None:
        return pd.Series(dtype=float), 0.0, []
    per_key = pd.Series(w.duration).groupby(w.keys).sum()
    by_label = pd.Series(per_key.to_numpy(), index=_digits(per_key.index.to_numpy(), w.base,
                                                           w.width), dtype=float)
    return by_label, w.undefined_s, _digits(w.present, w.base, w.present_width)


def _summed_by_trial(windows: Sequence[_WindowKeys | None]) -> dict[int, tuple[np.ndarray,
                                                                                 np.ndarray]]:
    """Each trial's seconds per state key: ``trial -> (sorted keys, sums)``.

    One pandas sum grouped by (trial, key) for every trial: a group holds the rows of
    one trial's key in the order that trial's own sum (:func:`_state_durations`) takes
    them, so every total is the same, bit for bit (``tests/simulation/
    test_analysis_speed.py`` checks the distribution against each trial's own
    state_time), and pandas' per-call cost is paid once instead of once per trial.
    """
    used = [(i, w) for i, w in enumerate(windows) if w is not None and len(w.keys)]
    if not used:
        return {}
    trial = np.concatenate([np.full(len(w.keys), i, dtype=np.int64) for i, w in used])
    total = pd.Series(np.concatenate([w.duration for _, w in used])).groupby(
        [trial, np.concatenate([w.keys for _, w in used])]).sum()
    of_trial = total.index.get_level_values(0).to_numpy()
    keys = total.index.get_level_values(1).to_numpy()
    values = total.to_numpy()
    bounds = np.searchsorted(of_trial, [i for i, _ in used] + [len(windows)])
    return {i: (keys[lo:hi], values[lo:hi])
            for (i, _), lo, hi in zip(used, bounds[:-1], bounds[1:], strict=True)}


def _present_dict(present: str, space: StateSpace) -> dict[str | None, int]:
    counts = [int(x) for x in present.split(":")]
    if space.by == "circuit":
        return {None: counts[0]}
    return dict(zip(space.groups, counts, strict=True))


@functools.lru_cache(maxsize=256)
def _listed_states(presents: tuple[str, ...], space: StateSpace) -> tuple[str, ...] | None:
    """:func:`possible_states` of sorted distinct ``presents`` when it lists every state
    (``None`` when there are too many to list); the trials of a run share it."""
    total = sum(space.size(_present_dict(p, space)) for p in presents)
    if total > MAX_LISTED_STATES:
        return None
    labels: dict[str, None] = {}
    for present in presents:
        labels.update(dict.fromkeys(space.labels(_present_dict(present, space))))
    return tuple(labels)


def possible_states(presents: Iterable[str], space: StateSpace,
                    observed: Iterable[str] | None = None) -> list[str]:
    """Every state label possible for the ``present`` labels of :func:`state_intervals`.

    In state order: by number of robots present (ascending), then ``space.labels``;
    each label once. When that would be more than :data:`MAX_LISTED_STATES` labels,
    only the ``observed`` states are listed, in the same order.

    Examples
    --------
    >>> possible_states(["2", "1", "2"], StateSpace("circuit", 2))
    ['0:1', '1:0', '0:2', '1:1', '2:0']
    >>> possible_states(["100"], StateSpace("circuit", 12), observed=["0:100" + ":0" * 10])
    ['0:100:0:0:0:0:0:0:0:0:0:0']
    """
    if isinstance(presents, pd.Series | np.ndarray | pd.Index):
        presents = pd.unique(np.asarray(presents, dtype=object))  # one str() per distinct label
    distinct = sorted({str(p) for p in presents}, key=lambda p: [int(x) for x in p.split(":")])
    listed = _listed_states(tuple(distinct), space)
    if listed is not None:
        return list(listed)
    if observed is None:
        total = sum(space.size(_present_dict(p, space)) for p in distinct)
        raise ModelError(f"the state space has {total:.3g} states, too many to list (at "
                         f"most {MAX_LISTED_STATES})")
    seen = {str(s) for s in observed}
    # Label order within a robot count is lexicographic in the counts.
    return sorted(seen, key=lambda s: (sum(int(x) for x in s.split(":")),
                                       [int(x) for x in s.split(":")]))


def _state_shares(times: Mapping[str, float], presents: Sequence[str], space: StateSpace
                  ) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Every state possible for ``presents``, its seconds (``times``, label -> s) and its
    share of the window in percent (NaN when the window holds no defined time)."""
    labels = possible_states(presents, space, observed=times.keys())
    time_s = np.array([float(times.get(label, 0.0)) for label in labels])
    total = time_s.sum()
    share = 100.0 * time_s / total if total > 0 else np.full(len(labels), np.nan)
    return labels, time_s, share


def state_time(
    log: Any,
    *,
    start_h: float = 0.0,
    end_h: float | None = None,
    by: StateBy | None = None,
    circuit: int | None = None,
) -> pd.DataFrame:
    """Time-weighted state distribution of one trial over a window.

    Every state possible for the robots present in the window is listed, with zero time
    when it never occurred.

    Returns
    -------
    DataFrame
        ``state, time_s, share_pct`` in state order, with ``attrs["undefined_s"]`` the
        window time without a state.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> log = SimpleNamespace(
    ...     robots=pd.DataFrame({"robot": [0, 1], "added_s": [0.0, 0.0]}),
    ...     visits=pd.DataFrame({"time_s": [0.0, 0.0, 75.0], "robot": [0, 1, 1],
    ...                          "circuit": [0, 1, 0], "target": ["sink"] * 3}),
    ...     traversals=pd.DataFrame(columns=["circuit", "value", "end_s"]),
    ...     n_circuits=2, duration_s=100.0)
    >>> state_time(log)["share_pct"].tolist()   # 0:2 never, 1:1 for 75 s, 2:0 for 25 s
    [0.0, 75.0, 25.0]
    """
    space = state_space(log, by, circuit)
    times, undefined_s, presents = _state_durations(log, space, start_h, end_h)
    labels, time_s, share = _state_shares(times, presents, space)
    out = pd.DataFrame({"state": labels, "time_s": time_s, "share_pct": share})
    out.attrs["undefined_s"] = undefined_s
    out.attrs["by"] = space.by
    return out


def state_time_distribution(
    logs: Sequence[Any],
    *,
    start_h: float = 0.0,
    end_h: float | None = None,
    by: StateBy | None = None,
    circuit: int | None = None,
) -> pd.DataFrame:
    """Per-trial state-time distributions in one tidy frame.

    Returns
    -------
    DataFrame
        ``trial, state, time_s, share_pct``; every trial lists the same states (the
        union over trials, zero where a state did not occur).

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> def log(t):
    ...     return SimpleNamespace(
    ...         robots=pd.DataFrame({"robot": [0], "added_s": [0.0]}),
    ...         visits=pd.DataFrame({"time_s": [0.0, t], "robot": [0, 0],
    ...                              "circuit": [0, 1], "target": ["sink"] * 2}),
    ...         traversals=pd.DataFrame(columns=["circuit", "value", "end_s"]),
    ...         n_circuits=2, duration_s=100.0)
    >>> d = state_time_distribution([log(20.0), log(60.0)])
    >>> d.pivot(index="trial", columns="state", values="share_pct").values.tolist()
    [[80.0, 20.0], [40.0, 60.0]]
    """
    if not len(logs):
        return pd.DataFrame(columns=["trial", "state", "time_s", "share_pct"])
    # What state_time gives trial by trial, without a frame per trial: the trials' keyed
    # intervals, summed in one pandas call, labelled, then one frame for all.
    spaces = [state_space(log, by, circuit) for log in logs]
    windows = [_window_keys(log, space, start_h, end_h) for log, space in zip(logs, spaces,
                                                                              strict=True)]
    sums = _summed_by_trial(windows)
    trials = []
    for i, (space, w) in enumerate(zip(spaces, windows, strict=True)):
        keys, seconds = sums.get(i, (np.zeros(0, np.int64), np.zeros(0)))
        times = {} if w is None else dict(zip(_digits(keys, w.base, w.width), seconds.tolist(),
                                              strict=True))
        presents = [] if w is None else _digits(w.present, w.base, w.present_width)
        trials.append((*_state_shares(times, presents, space),
                       w.undefined_s if w is not None else 0.0))
    order = list(dict.fromkeys(label for labels, *_ in trials for label in labels))

    def key(label: str) -> tuple:
        counts = [int(x) for x in label.split(":")]
        # Circuit states of different group sizes (before/after a breakdown) sort by
        # size first; group states (f:s) are in plain lexicographic order, as Table 4.
        return (sum(counts) if spaces[0].by == "circuit" else 0, counts)

    order.sort(key=key)
    column = {label: j for j, label in enumerate(order)}
    time_s = np.zeros((len(trials), len(order)))
    share = np.zeros((len(trials), len(order)))
    for i, (labels, t, sh, _) in enumerate(trials):
        where = [column[label] for label in labels]
        time_s[i, where] = t
        share[i, where] = np.where(np.isnan(sh), 0.0, sh)  # as fillna(0.0) on the union
    index = pd.MultiIndex.from_product([range(len(trials)), order], names=["trial", "state"])
    full = pd.DataFrame({"time_s": time_s.ravel(), "share_pct": share.ravel()}, index=index)
    # A frame of trials with the same attrs keeps them (pandas' concat did, before).
    attrs = {(u, space.by) for (*_, u), space in zip(trials, spaces, strict=True)}
    if len(attrs) == 1:
        ((undefined_s, by_what),) = attrs
        full.attrs.update(undefined_s=undefined_s, by=by_what)
    return full.reset_index()


def summarize_state_time(distribution: pd.DataFrame) -> pd.DataFrame:
    """Mean, sample s.d. and median (percent) of each state's share over trials, and in
    how many trials the state is modal or holds more than half the window.

    A mean share alone can mislead when trials lock in: 3.4 % may be one trial at 51 %
    and fourteen at 0 %. ``modal_trials`` counts the trials in which the state has the
    largest share (each of tied states counts), ``majority_trials`` those in which it
    has more than 50 % of the window; ``n_trials`` is the number of trials.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"trial": [0, 0, 1, 1], "state": ["0:1", "1:0"] * 2,
    ...                   "share_pct": [80.0, 20.0, 40.0, 60.0]})
    >>> s = summarize_state_time(d)   # s.d. of (80, 40) = sqrt(800); 0:1 modal in trial 0
    >>> s[["state", "mean", "median", "n_trials", "modal_trials", "majority_trials"]
    ...   ].values.tolist()
    [['0:1', 60.0, 60.0, 2, 1, 1], ['1:0', 40.0, 40.0, 2, 1, 1]]
    """
    order = list(pd.unique(distribution["state"]))
    grouped = distribution.groupby("state", sort=False)["share_pct"]
    wide = trial_shares(distribution)
    modal = wide.eq(wide.max(axis=1), axis=0) if len(wide) else wide.astype(bool)
    out = pd.DataFrame(
        {
            "mean": grouped.mean(),
            "sd": grouped.std(ddof=1),
            "n_trials": grouped.count(),
            "median": grouped.median(),
            "modal_trials": modal.sum().astype(int),
            "majority_trials": (wide > 50.0).sum().astype(int),
        }
    ).reindex(order)
    out.index.name = "state"
    return out.reset_index()


def trial_shares(distribution: pd.DataFrame) -> pd.DataFrame:
    """The shares as a trial x state table (percent), states in their order, 0 where a
    trial has no row for a state.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"trial": [0, 0, 1], "state": ["0:1", "1:0", "1:0"],
    ...                   "share_pct": [80.0, 20.0, 100.0]})
    >>> trial_shares(d).values.tolist()
    [[80.0, 20.0], [0.0, 100.0]]
    """
    if not len(distribution):
        return pd.DataFrame()
    order = list(pd.unique(distribution["state"]))
    return distribution.pivot_table(index="trial", columns="state", values="share_pct",
                                    aggfunc="sum", fill_value=0.0).reindex(columns=order,
                                                                           fill_value=0.0)


def share_text(row: Mapping[str, Any]) -> str:
    """One state's share as a line that cannot mislead: mean, median and trial counts.

    Examples
    --------
    >>> share_text({"state": "3:0", "mean": 3.4, "median": 0.0, "n_trials": 15,
    ...             "modal_trials": 1, "majority_trials": 1})
    '3:0: mean 3.4 %, median 0 %, modal in 1 of 15 trials, over half the window in 1'
    """
    return (f"{row['state']}: mean {float(row['mean']):.3g} %, median "
            f"{float(row['median']):.3g} %, modal in {int(row['modal_trials'])} of "
            f"{int(row['n_trials'])} trials, over half the window in "
            f"{int(row['majority_trials'])}")


def total_variation(p: Mapping[str, float], q: Mapping[str, float]) -> float:
    """Total-variation distance between two distributions given in percent (in points).

    A state missing from one side has share 0 there.

    Examples
    --------
    >>> total_variation({"a": 60, "b": 40}, {"a": 50, "b": 50})
    10.0
    """
    keys = set(p) | set(q)
    return 0.5 * float(sum(abs(p.get(k, 0.0) - q.get(k, 0.0)) for k in keys))


def modal_state(summary_or_distribution: pd.DataFrame) -> str:
    """The state with the largest mean share (first in state order on ties).

    Examples
    --------
    >>> import pandas as pd
    >>> modal_state(pd.DataFrame({"state": ["2:4", "3:3"], "mean": [30.0, 41.8]}))
    '3:3'
    """
    frame = summary_or_distribution
    if "mean" not in frame.columns:
        frame = summarize_state_time(frame)
    return str(frame.loc[frame["mean"].to_numpy(float).argmax(), "state"])


# --------------------------------------------------------------------------------------
# Performance


def performance(
    logs: Sequence[Any], *, start_h: float = 0.0, end_h: float | None = None
) -> pd.DataFrame:
    """Value-weighted delivery frequency of each trial over a window (value per hour).

    A delivery counts in the window when its traversal ends in ``[start, end)``.

    Returns
    -------
    DataFrame
        ``trial, deliveries, value, hours, value_per_hour``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> t = pd.DataFrame({"circuit": [0, 1, 0], "end_s": [100.0, 3700.0, 7300.0],
    ...                   "value": [2200.0, 2000.0, 2200.0]})
    >>> log = SimpleNamespace(traversals=t, duration_s=7200.0)
    >>> performance([log])["value_per_hour"].tolist()   # (2200 + 2000) / 2 h
    [2100.0]
    """
    rows = []
    for i, log in enumerate(logs):
        a, b = _window(log, start_h, end_h)
        trav = _table(log, "traversals")
        ends = trav["end_s"].to_numpy(float)
        inside = (ends >= a) & (ends < b)
        value = float(trav["value"].to_numpy(float)[inside].sum())
        hours = (b - a) / 3600.0
        rows.append(
            {
                "trial": i,
                "deliveries": int(inside.sum()),
                "value": value,
                "hours": hours,
                "value_per_hour": value / hours if hours > 0 else np.nan,
            }
        )
    return pd.DataFrame(rows, columns=["trial", "deliveries", "value", "hours", "value_per_hour"])


def performance_over_time(
    logs: Sequence[Any], *, bin_h: float = 0.5, end_h: float | None = None, offset_h: float = 0.0
) -> pd.DataFrame:
    """Value-weighted delivery frequency per hour in consecutive time bins (Figs. 5, 7, 8).

    Parameters
    ----------
    bin_h
        Bin width in hours; the last bin may be shorter and is scaled by its length.
    offset_h
        Added to the bin times, to draw a continuation trial after the trial it continues.

    Returns
    -------
    DataFrame
        ``trial, bin_start_h, bin_end_h, value_per_hour``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> t = pd.DataFrame({"circuit": [0, 1], "end_s": [100.0, 3700.0], "value": [2200.0, 2000.0]})
    >>> log = SimpleNamespace(traversals=t, duration_s=7200.0)
    >>> performance_over_time([log], bin_h=1.0)["value_per_hour"].tolist()
    [2200.0, 2000.0]
    """
    if bin_h <= 0:
        raise ModelError(f"bin width must be positive, got {bin_h}", key="bin_h")
    frames = []
    for i, log in enumerate(logs):
        end = trial_end_s(log) if end_h is None else end_h * 3600.0
        edges = np.arange(0.0, end, bin_h * 3600.0)
        edges = np.r_[edges, end]
        trav = _table(log, "traversals")
        value, _ = np.histogram(
            trav["end_s"].to_numpy(float), bins=edges, weights=trav["value"].to_numpy(float)
        )
        widths_h = np.diff(edges) / 3600.0
        frames.append(
            pd.DataFrame(
                {
                    "trial": i,
                    "bin_start_h": edges[:-1] / 3600.0 + offset_h,
                    "bin_end_h": edges[1:] / 3600.0 + offset_h,
                    "value_per_hour": value / widths_h,
                }
            )
        )
    if not frames:
        return pd.DataFrame(columns=["trial", "bin_start_h", "bin_end_h", "value_per_hour"])
    return pd.concat(frames, ignore_index=True)


# --------------------------------------------------------------------------------------
# Traversals


def traversal_table(
    logs: Sequence[Any], *, start_h: float = 0.0, end_h: float | None = None
) -> pd.DataFrame:
    """All traversals that start in the window, with the number of robots on the circuit.

    ``n_on_circuit`` counts the robots on the traversal's circuit when it began: the
    other robots whose last target was on that circuit, plus the traversing robot.

    Returns
    -------
    DataFrame
        The log's ``traversals`` columns plus ``trial`` and ``n_on_circuit``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> log = SimpleNamespace(
    ...     robots=pd.DataFrame({"robot": [0, 1], "added_s": [0.0, 0.0]}),
    ...     visits=pd.DataFrame({"time_s": [0.0, 0.0], "robot": [0, 1],
    ...                          "circuit": [0, 0], "target": ["sink", "sink"]}),
    ...     traversals=pd.DataFrame({"robot": [0], "circuit": [1], "start_s": [0.0],
    ...                              "end_s": [80.0], "duration_s": [80.0],
    ...                              "reward": [25.0], "value": [2000.0]}),
    ...     n_circuits=2, duration_s=100.0)
    >>> int(traversal_table([log])["n_on_circuit"].iloc[0])   # nobody else on circuit 1
    1
    """
    frames = []
    for i, log in enumerate(logs):
        a, b = _window(log, start_h, end_h)
        trav = _table(log, "traversals")
        trav = trav[(trav["start_s"] >= a) & (trav["start_s"] < b)].copy()
        space = StateSpace("circuit", _n_circuits(log))
        times, counts, _ = _count_matrix(log, space)
        per_circuit = counts.sum(axis=1)  # (n_changes, K)
        starts = trav["start_s"].to_numpy(float)
        robots = trav["robot"].to_numpy(int)
        circuits = trav["circuit"].to_numpy(int)
        # State after every change at the start instant (the departure visit included).
        pos = np.searchsorted(times, starts, side="right") - 1
        n = np.zeros(len(trav), dtype=int)
        ok = pos >= 0
        n[ok] = per_circuit[pos[ok], circuits[ok]]
        own = _own_circuit_at(log, robots, starts)
        n = n - (own == circuits) + 1
        trav.insert(0, "trial", i)
        trav["n_on_circuit"] = n
        frames.append(trav)
    if not frames:
        return pd.DataFrame()
    return pd.concat(frames, ignore_index=True)


def _own_circuit_at(log: Any, robots: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Circuit of each robot's last visit at or before the given time (-1 if none)."""
    visits = _table(log, "visits")
    vt = visits["time_s"].to_numpy(float)
    order = np.argsort(vt, kind="stable")  # by time, ties in log order
    vt = vt[order]
    vr = visits["robot"].to_numpy(int)[order]
    vc = visits["circuit"].to_numpy(int)[order]
    out = np.full(len(robots), _UNDEFINED, dtype=int)
    for robot in np.unique(vr).tolist():
        mask = robots == robot
        if not mask.any():
            continue
        mine = vr == robot
        pos = np.searchsorted(vt[mine], times[mask], side="right") - 1
        circ = vc[mine]
        out[mask] = np.where(pos >= 0, circ[np.maximum(pos, 0)], _UNDEFINED)
    return out


def traversal_time_summary(
    logs: Sequence[Any], *, start_h: float = 0.0, end_h: float | None = None
) -> pd.DataFrame:
    """Traversal-time distribution per circuit and number of robots on it.

    Returns
    -------
    DataFrame
        ``circuit, n_on_circuit, count, mean_s, sd_s, median_s, p10_s, p90_s``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> log = SimpleNamespace(
    ...     robots=pd.DataFrame({"robot": [0], "added_s": [0.0]}),
    ...     visits=pd.DataFrame({"time_s": [0.0, 60.0, 140.0], "robot": [0, 0, 0],
    ...                          "circuit": [0, 0, 0], "target": ["sink"] * 3}),
    ...     traversals=pd.DataFrame({"robot": [0, 0], "circuit": [0, 0],
    ...                              "start_s": [0.0, 60.0], "end_s": [60.0, 140.0],
    ...                              "duration_s": [60.0, 80.0], "reward": [1.0, 1.0],
    ...                              "value": [2200.0, 2200.0]}),
    ...     n_circuits=2, duration_s=200.0)
    >>> row = traversal_time_summary([log]).iloc[0]
    >>> int(row["n_on_circuit"]), int(row["count"]), float(row["mean_s"])
    (1, 2, 70.0)
    """
    table = traversal_table(logs, start_h=start_h, end_h=end_h)
    cols = ["circuit", "n_on_circuit", "count", "mean_s", "sd_s", "median_s", "p10_s", "p90_s"]
    if table.empty:
        return pd.DataFrame(columns=cols)
    g = table.groupby(["circuit", "n_on_circuit"])["duration_s"]
    out = pd.DataFrame(
        {
            "count": g.count(),
            "mean_s": g.mean(),
            "sd_s": g.std(ddof=1),
            "median_s": g.median(),
            "p10_s": g.quantile(0.1),
            "p90_s": g.quantile(0.9),
        }
    ).reset_index()
    return out[cols]


def _grid_size(logs: Sequence[Any], max_robots: int | None) -> tuple[int, int]:
    """``(K, N)`` of a ``(K, N + 1)`` table over ``logs``: circuits, and robots unless given."""
    k = max((_n_circuits(log) for log in logs), default=2)
    if max_robots is None:
        max_robots = max((len(_table(log, "robots")) for log in logs), default=0)
    return k, max_robots


def measured_traversal_times(
    logs: Sequence[Any],
    *,
    start_h: float = 0.0,
    end_h: float | None = None,
    max_robots: int | None = None,
) -> np.ndarray:
    """Measured mean traversal time ``t[k, n]`` in seconds, shape ``(K, N + 1)``.

    ``t[:, 0]`` and combinations never observed are NaN, the layout of
    ``queueing_model.traversal_times``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> log = SimpleNamespace(
    ...     robots=pd.DataFrame({"robot": [0], "added_s": [0.0]}),
    ...     visits=pd.DataFrame({"time_s": [0.0], "robot": [0], "circuit": [0],
    ...                          "target": ["sink"]}),
    ...     traversals=pd.DataFrame({"robot": [0, 0], "circuit": [0, 0],
    ...                              "start_s": [0.0, 60.0], "end_s": [60.0, 140.0],
    ...                              "duration_s": [60.0, 80.0], "reward": [1.0, 1.0],
    ...                              "value": [2200.0, 2200.0]}),
    ...     n_circuits=2, duration_s=200.0)
    >>> measured_traversal_times([log]).tolist()
    [[nan, 70.0], [nan, nan]]
    """
    summary = traversal_time_summary(logs, start_h=start_h, end_h=end_h)
    return _traversal_time_grid(summary, logs, max_robots)


def _traversal_time_grid(summary: pd.DataFrame, logs: Sequence[Any],
                         max_robots: int | None) -> np.ndarray:
    """``t[k, n]`` of :func:`measured_traversal_times` from a :func:`traversal_time_summary`."""
    k, max_robots = _grid_size(logs, max_robots)
    t = np.full((k, max_robots + 1), np.nan)
    for circ, n, mean in summary[["circuit", "n_on_circuit", "mean_s"]].itertuples(index=False):
        if 0 < n <= max_robots:
            t[int(circ), int(n)] = float(mean)
    return t


def _completion_from_times(t: np.ndarray) -> np.ndarray:
    n = np.arange(t.shape[1], dtype=float)
    c = 3600.0 * n / t
    c[:, 0] = 0.0
    return c


def _completion_frequencies_from_summary(
    summary: pd.DataFrame, logs: Sequence[Any], *, max_robots: int | None = None
) -> np.ndarray:
    """``measured_completion_frequencies(logs, ...)`` (``method="traversal"``) from the
    :func:`traversal_time_summary` of ``logs`` over the same window, already computed.

    ``logs`` only set the grid size (circuits, robots unless ``max_robots`` is given).

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> log = SimpleNamespace(robots=pd.DataFrame({"robot": [0]}), n_circuits=1)
    >>> s = pd.DataFrame({"circuit": [0], "n_on_circuit": [1], "mean_s": [70.0]})
    >>> _completion_frequencies_from_summary(s, [log]).tolist()
    [[0.0, 51.42857142857143]]
    """
    return _completion_from_times(_traversal_time_grid(summary, logs, max_robots))


def measured_completion_frequencies(
    logs: Sequence[Any],
    *,
    start_h: float = 0.0,
    end_h: float | None = None,
    max_robots: int | None = None,
    method: Literal["traversal", "time"] = "traversal",
) -> np.ndarray:
    """Measured task completion frequency ``c[k, n]`` per hour, shape ``(K, N + 1)``.

    ``method="traversal"`` uses the mean traversal time with n robots on the circuit,
    ``c = 3600 n / t[k, n]`` (the queueing model's definition, Little's law).
    ``method="time"`` counts the completions of circuit k during the time when n robots
    were on it and divides by that time in hours. ``c[:, 0] = 0``; unobserved entries NaN.
    The result feeds ``Problem.from_completion_frequencies``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> log = SimpleNamespace(
    ...     robots=pd.DataFrame({"robot": [0], "added_s": [0.0]}),
    ...     visits=pd.DataFrame({"time_s": [0.0], "robot": [0], "circuit": [0],
    ...                          "target": ["sink"]}),
    ...     traversals=pd.DataFrame({"robot": [0, 0], "circuit": [0, 0],
    ...                              "start_s": [0.0, 60.0], "end_s": [60.0, 140.0],
    ...                              "duration_s": [60.0, 80.0], "reward": [1.0, 1.0],
    ...                              "value": [2200.0, 2200.0]}),
    ...     n_circuits=2, duration_s=200.0)
    >>> measured_completion_frequencies([log])[0].tolist()   # 3600 * 1 / 70 s
    [0.0, 51.42857142857143]
    """
    if method == "traversal":
        return _completion_from_times(
            measured_traversal_times(logs, start_h=start_h, end_h=end_h, max_robots=max_robots))
    if method != "time":
        raise ModelError(f"method must be 'traversal' or 'time', got {method!r}", key="method")
    k, max_robots = _grid_size(logs, max_robots)
    seconds = np.zeros((k, max_robots + 1))
    done = np.zeros((k, max_robots + 1))
    for log in logs:
        a, b = _window(log, start_h, end_h)
        times, counts, _ = _count_matrix(log, StateSpace("circuit", k))
        per_circuit = np.minimum(counts.sum(axis=1), max_robots)
        ends = np.r_[times[1:], max(b, times[-1] if len(times) else b)]
        dur = np.clip(np.minimum(ends, b) - np.maximum(times, a), 0.0, None)
        for kk in range(k):
            np.add.at(seconds[kk], per_circuit[:, kk], dur)
        trav = _table(log, "traversals")
        te = trav["end_s"].to_numpy(float)
        inside = (te >= a) & (te < b)
        pos = np.searchsorted(times, te[inside], side="left") - 1  # state just before the end
        circ = trav["circuit"].to_numpy(int)[inside]
        ok = pos >= 0
        np.add.at(done, (circ[ok], per_circuit[pos[ok], circ[ok]]), 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(seconds > 0, 3600.0 * done / seconds, np.nan)
    c[:, 0] = 0.0
    return c


# --------------------------------------------------------------------------------------
# Q-tables, deliveries, Eq. 9


def q_table_snapshots(logs: Sequence[Any]) -> pd.DataFrame:
    """All Q-table snapshots of the trials: ``trial, time_s, robot, state, action, q``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> q = pd.DataFrame({"time_s": [0.0], "robot": [0], "state": [0], "action": [1], "q": [0.5]})
    >>> q_table_snapshots([SimpleNamespace(q_snapshots=q)])["trial"].tolist()
    [0]
    """
    frames = []
    for i, log in enumerate(logs):
        q = _table(log, "q_snapshots").copy()
        q.insert(0, "trial", i)
        frames.append(q)
    if not frames:
        return pd.DataFrame(columns=["trial", "time_s", "robot", "state", "action", "q"])
    return pd.concat(frames, ignore_index=True)


def final_q_tables(logs: Sequence[Any]) -> pd.DataFrame:
    """Each robot's last snapshot per (state, action): ``trial, robot, state, action, q``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> q = pd.DataFrame({"time_s": [0.0, 9.0], "robot": [0, 0], "state": [0, 0],
    ...                   "action": [1, 1], "q": [0.5, 0.7]})
    >>> final_q_tables([SimpleNamespace(q_snapshots=q)])["q"].tolist()
    [0.7]
    """
    snaps = q_table_snapshots(logs)
    if snaps.empty:
        return snaps.drop(columns=["time_s"])
    snaps = snaps.sort_values("time_s", kind="stable")
    last = snaps.groupby(["trial", "robot", "state", "action"], as_index=False).last()
    return last.drop(columns=["time_s"])


def q_per_robot(logs: Sequence[Any], *, high: int | None = None,
                states: Literal["all", "circuits"] = "all") -> tuple[pd.DataFrame, pd.Series]:
    """Each robot's final Q-values averaged over states, and its high-minus-rest gap.

    Returns ``wide`` (index ``group, trial, robot``, one column per action) and ``diff``
    (same index): Q of the highest-value circuit (or ``high``) minus the mean of the
    others. ``states = "circuits"`` leaves out the initial-state row. Both empty when
    there are no Q-tables.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> q = pd.DataFrame({"time_s": [1.0] * 4, "robot": [0] * 4, "state": [0, 0, 1, 1],
    ...                   "action": [0, 1, 0, 1], "q": [0.5, 0.1, 0.3, 0.1]})
    >>> log = SimpleNamespace(q_snapshots=q, robots=pd.DataFrame({"robot": [0]}),
    ...                       meta={"values": [2.0, 1.0], "circuits": ["h", "l"]})
    >>> round(float(q_per_robot([log])[1].iloc[0]), 6)        # (0.5 + 0.3)/2 - (0.1 + 0.1)/2
    0.3
    """
    final = final_q_tables(logs)
    if states == "circuits":
        final = final[final["state"] >= 0]
    if final.empty:
        return pd.DataFrame(), pd.Series(dtype=float)
    groups = []
    for i, log in enumerate(logs):
        robots = _table(log, "robots")
        g = robots["group"] if "group" in robots.columns else pd.Series("all", robots.index)
        groups.append(pd.DataFrame({"trial": i, "robot": robots["robot"], "group": g.fillna("all")}))
    final = final.merge(pd.concat(groups), on=["trial", "robot"], how="left")
    if high is None:
        values = _circuit_values(logs[0], _n_circuits(logs[0]))
        high = int(np.nanargmax(values)) if np.isfinite(values).any() else 0
    per_robot = final.groupby(["group", "trial", "robot", "action"])["q"].mean().reset_index()
    wide = per_robot.pivot_table(index=["group", "trial", "robot"], columns="action", values="q")
    rest = [c for c in wide.columns if c != high]
    return wide, wide[high] - wide[rest].mean(axis=1)


def q_summary(logs: Sequence[Any], *, high: int | None = None,
              states: Literal["all", "circuits"] = "all") -> pd.DataFrame:
    """Mean final Q-value per group and action, and the high-minus-other difference.

    For each trial's robots the final Q-table is averaged over states (``states =
    "circuits"``: over the circuit states only, leaving out the initial-state row that
    each robot uses once); the paper's section 6.2 claim is that fast robots have higher
    Q for the high-value task and a larger difference between high- and low-value tasks.

    Returns
    -------
    DataFrame
        ``group, action, q_mean, n_robots`` and rows with ``action = "high-minus-rest"``.
    """
    wide, diff = q_per_robot(logs, high=high, states=states)
    if wide.empty:
        return pd.DataFrame(columns=["group", "action", "q_mean", "n_robots"])
    rows = []
    for group, sub in wide.groupby(level="group"):
        for action in wide.columns:
            rows.append({"group": group, "action": str(action), "q_mean": sub[action].mean(),
                         "n_robots": int(sub[action].count())})
        d = diff.loc[sub.index]
        rows.append({"group": group, "action": "high-minus-rest", "q_mean": d.mean(),
                     "n_robots": int(d.count())})
    return pd.DataFrame(rows)


def delivery_log(logs: Sequence[Any]) -> pd.DataFrame:
    """Every delivery (completed traversal) of the trials with ``trial`` and ``time_h``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> t = pd.DataFrame({"robot": [0], "circuit": [1], "end_s": [7200.0], "value": [2000.0]})
    >>> delivery_log([SimpleNamespace(traversals=t)])["time_h"].tolist()
    [2.0]
    """
    frames = []
    for i, log in enumerate(logs):
        t = _table(log, "traversals").copy()
        t.insert(0, "trial", i)
        t["time_h"] = t["end_s"] / 3600.0
        frames.append(t)
    if not frames:
        return pd.DataFrame()
    return pd.concat(frames, ignore_index=True).sort_values(["trial", "end_s"], kind="stable")


def eq9_check(
    logs: Sequence[Any], *, start_h: float = 0.0, end_h: float | None = None
) -> pd.DataFrame:
    """Eq. 9 measured: throughput of each circuit against the sum of average rewards.

    ``throughput`` is the value delivered on circuit k per second in the window.
    ``sum_avg_reward`` is ``sum_i f_ik * mean(w_k / t)`` over robots i, the mean taken
    over robot i's traversals of k and ``f_ik`` the share of the window robot i spent
    traversing k. With constant traversal times the two agree exactly; with random times
    ``mean(w/t) >= w / mean(t)`` (Jensen), so the ratio measures how far Eq. 9's
    averaging is from exact.

    Returns
    -------
    DataFrame
        ``trial, circuit, throughput, sum_avg_reward, ratio``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> t = pd.DataFrame({"robot": [0, 0], "circuit": [0, 0], "start_s": [0.0, 50.0],
    ...                   "end_s": [50.0, 100.0], "duration_s": [50.0, 50.0],
    ...                   "reward": [44.0, 44.0], "value": [2200.0, 2200.0]})
    >>> row = eq9_check([SimpleNamespace(traversals=t, duration_s=100.0)]).iloc[0]
    >>> float(row["throughput"]), float(row["sum_avg_reward"])   # 4400 / 100 s; 44 * 1
    (44.0, 44.0)
    """
    rows = []
    for i, log in enumerate(logs):
        a, b = _window(log, start_h, end_h)
        span = b - a
        trav = _table(log, "traversals")
        trav = trav[(trav["start_s"] >= a) & (trav["end_s"] <= b)]
        for circ, sub in trav.groupby("circuit"):
            throughput = float(sub["value"].sum()) / span
            share = sub.groupby("robot")["duration_s"].sum() / span
            mean_reward = (sub["value"] / sub["duration_s"]).groupby(sub["robot"]).mean()
            total = float((share * mean_reward).sum())
            rows.append({"trial": i, "circuit": int(circ), "throughput": throughput,
                         "sum_avg_reward": total,
                         "ratio": total / throughput if throughput > 0 else math.nan})
    return pd.DataFrame(rows, columns=["trial", "circuit", "throughput", "sum_avg_reward", "ratio"])


# --------------------------------------------------------------------------------------
# Random baselines


def binomial_baseline(m: int, n_circuits: int = 2) -> pd.Series:
    """Eq. 12 in percent: the state distribution of m robots choosing uniformly.

    For two circuits ``100 * C(m, h) / 2^m`` (the paper prints it without the 100);
    for K circuits the multinomial ``100 * m! / prod(n_k!) / K^m``.

    Examples
    --------
    >>> binomial_baseline(6).round(1).tolist()   # Table 1, row T
    [1.6, 9.4, 23.4, 31.2, 23.4, 9.4, 1.6]
    >>> binomial_baseline(6).index[3]
    '3:3'
    """
    if m < 0 or n_circuits < 1:
        raise ModelError(f"need m >= 0 robots and at least one circuit, got {m}, {n_circuits}")
    space = StateSpace("circuit", n_circuits)
    labels = space.labels({None: m})
    values = []
    for label in labels:
        counts = [int(x) for x in label.split(":")]
        ways = math.factorial(m) // math.prod(math.factorial(c) for c in counts)
        values.append(100.0 * ways / n_circuits**m)
    return pd.Series(values, index=pd.Index(labels, name="state"), name="binomial_pct")


def group_binomial_baseline(sizes: Sequence[int]) -> pd.Series:
    """Eq. 13 in percent: per-group counts on the counted circuit under uniform choice.

    ``100 * prod_g C(m_g, f_g) / 2^{m_g}`` (two circuits), states in ``f:s`` order.

    Examples
    --------
    >>> b = group_binomial_baseline([3, 3])
    >>> len(b), round(float(b["1:1"]), 1), round(float(b["0:0"]), 1)   # Table 4, column T
    (16, 14.1, 1.6)
    """
    if not sizes or any(s < 0 for s in sizes):
        raise ModelError(f"group sizes must be non-negative, got {list(sizes)}")
    groups = tuple(f"g{i}" for i in range(len(sizes)))
    space = StateSpace("group", 2, groups, 0)
    labels = space.labels(dict(zip(groups, sizes, strict=True)))
    values = []
    for label in labels:
        counts = [int(x) for x in label.split(":")]
        p = math.prod(math.comb(m, f) / 2**m for m, f in zip(sizes, counts, strict=True))
        values.append(100.0 * p)
    return pd.Series(values, index=pd.Index(labels, name="state"), name="binomial_pct")

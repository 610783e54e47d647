"""What the learners learned: greedy policies, their census, and how often each Q-value moved.

Everything here reads the tidy tables of trial logs (``q_snapshots``, ``traversals``,
``robots``), so both backends share it.

A robot's **greedy policy** is the argmax of its Q-table in each *circuit* state (rows
``0 .. n-1``: "my last traversal was circuit k"); the initial-state row is used once per
robot and does not count. With two circuits a policy is one of four classes:

=====================  ==================================================================
``dedicated-<name>``   every circuit state chooses circuit ``<name>``
``stay``               each state chooses its own circuit (repeat the last traversal)
``alternating``        each state chooses another circuit (switch on every traversal)
``mixed``              any other policy (only with three or more circuits)
=====================  ==================================================================

The paper (§4.5) says the robots "consistently learned a set of policies dedicated to a
single circuit"; :func:`policy_census` counts what the learners actually hold at given
times and how many robots still hold the argmax of their *initial* (random) table.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError

__all__ = [
    "classify_policy",
    "greedy_policies",
    "policy_census",
    "census_to_dict",
    "update_counts",
    "explored_updates",
    "q_trajectories",
    "q_trajectory_figure",
    "census_figure",
]


def classify_policy(greedy: Sequence[int], names: Sequence[str]) -> str:
    """The class of a greedy policy (``greedy[s]`` = circuit chosen in circuit state ``s``).

    Examples
    --------
    >>> names = ("high", "low")
    >>> [classify_policy(g, names) for g in ((0, 0), (1, 1), (0, 1), (1, 0))]
    ['dedicated-high', 'dedicated-low', 'stay', 'alternating']
    >>> classify_policy((1, 2, 1), ("a", "b", "c"))
    'mixed'
    """
    greedy = [int(a) for a in greedy]
    if len(greedy) != len(names):
        raise ModelError(f"expected one greedy action per circuit state ({len(names)}), "
                         f"got {len(greedy)}", key="greedy")
    if len(set(greedy)) == 1:
        return f"dedicated-{names[greedy[0]]}"
    if all(a == s for s, a in enumerate(greedy)):
        return "stay"
    if all(a != s for s, a in enumerate(greedy)) and len(names) == 2:
        return "alternating"
    return "mixed"


def _names(log: Any) -> list[str]:
    meta = getattr(log, "meta", None) or {}
    if "circuits" not in meta:
        raise ModelError("trial log has no circuit names in its meta", key="meta.circuits")
    return [str(c) for c in meta["circuits"]]


def greedy_policies(logs: Sequence[Any], at_h: float) -> pd.DataFrame:
    """Each robot's greedy policy at ``at_h`` hours (its last Q snapshot at or before then).

    Returns ``trial, robot, time_s, policy, greedy`` with ``greedy`` a tuple (one circuit
    index per circuit state). Robots without a snapshot by then (or learners without
    Q-tables) are absent.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> q = pd.DataFrame({"time_s": [0.0] * 4, "robot": [0] * 4, "state": [0, 0, 1, 1],
    ...                   "action": [0, 1, 0, 1], "q": [0.5, 0.1, 0.2, 0.3]})
    >>> log = SimpleNamespace(q_snapshots=q, meta={"circuits": ["high", "low"]})
    >>> greedy_policies([log], 0.0)[["robot", "policy"]].values.tolist()
    [[0, 'stay']]
    """
    rows = []
    limit = float(at_h) * 3600.0 + 1e-6
    for i, log in enumerate(logs):
        names = _names(log)
        n = len(names)
        snaps = log.q_snapshots
        t = snaps["time_s"].to_numpy(float)
        state = snaps["state"].to_numpy(int)
        keep = (t <= limit) & (state >= 0) & (state < n)
        if not keep.any():
            continue
        t, state = t[keep], state[keep]
        robot = snaps["robot"].to_numpy(int)[keep]
        action = snaps["action"].to_numpy(int)[keep]
        value = snaps["q"].to_numpy(float)[keep]
        ids, which = np.unique(robot, return_inverse=True)
        last = np.full(len(ids), -np.inf)
        np.maximum.at(last, which, t)
        at_last = t == last[which]  # each robot's last snapshot (every row of it)
        q = np.full((len(ids), n, n), -np.inf)
        q[which[at_last], state[at_last], action[at_last]] = value[at_last]
        greedy_all = q.argmax(axis=2)  # ties to the lowest index
        for j, rid in enumerate(ids.tolist()):
            greedy = tuple(int(a) for a in greedy_all[j])
            rows.append({"trial": i, "robot": int(rid), "time_s": float(last[j]),
                         "policy": classify_policy(greedy, names), "greedy": greedy})
    return pd.DataFrame(rows, columns=["trial", "robot", "time_s", "policy", "greedy"])


def policy_census(logs: Sequence[Any], times_h: Sequence[float], *,
                  initial: Sequence[Any] | None = None) -> pd.DataFrame:
    """Robot counts per policy class at each time, over all trials.

    ``initial`` are the logs whose time-0 snapshots hold the robots' initial tables
    (default ``logs`` themselves; for a run continued from another, the logs of the
    first run of the chain, matched by trial index and robot id).

    Returns ``time_h, policy, robots`` rows, plus rows with ``policy = "total"`` and
    ``policy = "unchanged"`` (robots whose greedy policy equals that of their initial
    table).

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> q = pd.DataFrame({"time_s": [0.0] * 4 + [9.0] * 4, "robot": [0] * 8,
    ...                   "state": [0, 0, 1, 1] * 2, "action": [0, 1] * 4,
    ...                   "q": [0.5, 0.1, 0.2, 0.3, 0.5, 0.1, 0.4, 0.3]})
    >>> log = SimpleNamespace(q_snapshots=q, meta={"circuits": ["high", "low"]})
    >>> c = policy_census([log], [0.0, 1.0])
    >>> c[c.time_h == 1.0].set_index("policy")["robots"].to_dict()
    {'dedicated-high': 1, 'total': 1, 'unchanged': 0}
    """
    first = greedy_policies(initial if initial is not None else logs, 0.0)
    start = {(t, r): g for t, r, g in first[["trial", "robot", "greedy"]].itertuples(index=False)}
    rows = []
    for at in times_h:
        now = greedy_policies(logs, at)
        counts = now["policy"].value_counts()
        for policy in sorted(counts.index):
            rows.append({"time_h": float(at), "policy": policy, "robots": int(counts[policy])})
        unchanged = sum(1 for t, r, g in now[["trial", "robot", "greedy"]].itertuples(index=False)
                        if start.get((t, r)) == g)
        rows.append({"time_h": float(at), "policy": "total", "robots": int(len(now))})
        rows.append({"time_h": float(at), "policy": "unchanged", "robots": int(unchanged)})
    return pd.DataFrame(rows, columns=["time_h", "policy", "robots"])


def census_to_dict(census: pd.DataFrame) -> list[dict[str, Any]]:
    """The census as JSON: one entry per time with ``counts``, ``robots`` and
    ``unchanged_from_initial``.

    Examples
    --------
    >>> import pandas as pd
    >>> c = pd.DataFrame({"time_h": [1.0, 1.0, 1.0], "policy": ["stay", "total", "unchanged"],
    ...                   "robots": [2, 2, 1]})
    >>> census_to_dict(c)
    [{'time_h': 1.0, 'robots': 2, 'unchanged_from_initial': 1, 'counts': {'stay': 2}}]
    """
    out = []
    for at, sub in census.groupby("time_h", sort=True):
        by = dict(zip(sub["policy"], sub["robots"].astype(int), strict=True))
        out.append({"time_h": float(at), "robots": int(by.pop("total", 0)),
                    "unchanged_from_initial": int(by.pop("unchanged", 0)),
                    "counts": {k: int(v) for k, v in sorted(by.items())}})
    return out


def update_counts(logs: Sequence[Any]) -> pd.DataFrame:
    """How many TD updates each (state, action) pair of each robot received.

    Every completed traversal is one update of ``Q(s, a)`` with ``a`` its circuit and
    ``s`` the circuit of the robot's previous traversal in the log (``-1``, the initial
    state, for its first). Returns ``trial, robot, state, action, updates``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> t = pd.DataFrame({"robot": [0, 0, 0], "circuit": [1, 1, 0], "end_s": [1.0, 2.0, 3.0]})
    >>> update_counts([SimpleNamespace(traversals=t)]).values.tolist()
    [[0, 0, -1, 1, 1], [0, 0, 1, 0, 1], [0, 0, 1, 1, 1]]
    """
    frames = []
    for i, log in enumerate(logs):
        t = log.traversals.sort_values(["robot", "end_s"], kind="stable")
        if t.empty:
            continue
        prev = t.groupby("robot")["circuit"].shift(1).fillna(-1).astype(int)
        f = pd.DataFrame({"trial": i, "robot": t["robot"].astype(int).to_numpy(),
                          "state": prev.to_numpy(), "action": t["circuit"].astype(int).to_numpy()})
        frames.append(f.groupby(["trial", "robot", "state", "action"], as_index=False)
                      .size().rename(columns={"size": "updates"}))
    if not frames:
        return pd.DataFrame(columns=["trial", "robot", "state", "action", "updates"])
    return pd.concat(frames, ignore_index=True)


def explored_updates(counts: pd.DataFrame, n_circuits: int = 2) -> pd.DataFrame:
    """Per robot and circuit state: updates of its most- and least-updated action.

    The least-updated action of a state is the one exploration tries; its count is what
    must be compared with the learning time constant ``1 / (alpha (1 - gamma))``.
    Returns ``trial, robot, state, most, least``.

    Examples
    --------
    >>> import pandas as pd
    >>> c = pd.DataFrame({"trial": [0, 0], "robot": [0, 0], "state": [0, 0],
    ...                   "action": [0, 1], "updates": [40, 3]})
    >>> explored_updates(c).values.tolist()
    [[0, 0, 0, 40, 3]]
    """
    c = counts[counts["state"] >= 0]
    full = (c.pivot_table(index=["trial", "robot", "state"], columns="action", values="updates",
                          fill_value=0)
            .reindex(columns=range(n_circuits), fill_value=0))
    out = pd.DataFrame({"most": full.max(axis=1), "least": full.min(axis=1)}).reset_index()
    return out[["trial", "robot", "state", "most", "least"]].astype(int)


def q_trajectories(log: Any, robots: Sequence[int] | None = None) -> pd.DataFrame:
    """Q-values of ``robots`` (default all) over the trial: ``time_h, robot, state, action, q``.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> q = pd.DataFrame({"time_s": [0.0, 3600.0], "robot": [0, 0], "state": [0, 0],
    ...                   "action": [1, 1], "q": [0.0, 0.2]})
    >>> q_trajectories(SimpleNamespace(q_snapshots=q))["time_h"].tolist()
    [0.0, 1.0]
    """
    q = log.q_snapshots
    if robots is not None:
        q = q[q["robot"].isin(list(robots))]
    q = q[q["state"] >= 0]
    out = q.assign(time_h=q["time_s"] / 3600.0)
    return out[["time_h", "robot", "state", "action", "q"]].reset_index(drop=True)


def q_trajectory_figure(log: Any, robots: Sequence[int], *, title: str = "") -> Any:
    """One panel per robot: Q(s, a) over time for each circuit state s and action a.

    Examples
    --------
    >>> import pandas as pd
    >>> from types import SimpleNamespace
    >>> q = pd.DataFrame({"time_s": [0.0, 3600.0] * 4, "robot": [0] * 8,
    ...                   "state": [0, 0, 0, 0, 1, 1, 1, 1], "action": [0, 0, 1, 1] * 2,
    ...                   "q": [0.0, 0.5, 0.1, 0.2, 0.0, 0.3, 0.1, 0.4]})
    >>> log = SimpleNamespace(q_snapshots=q, meta={"circuits": ["high", "low"]})
    >>> len(q_trajectory_figure(log, [0]).axes)
    1
    """
    from tavc_sched._plot import pyplot

    plt = pyplot()
    names = _names(log)
    traj = q_trajectories(log, robots)
    fig, axes = plt.subplots(1, len(robots), figsize=(4.2 * len(robots), 3.4), squeeze=False)
    for ax, robot in zip(axes[0], robots, strict=True):
        sub = traj[traj["robot"] == robot]
        for (s, a), line in sub.groupby(["state", "action"]):
            ax.plot(line["time_h"], line["q"], ls="-" if s == a else "--",
                    label=f"Q({names[s]}, {names[a]})")
        ax.set_title(f"robot {robot}")
        ax.set_xlabel("time (h)")
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("Q-value (reward_scale · value/s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def census_figure(census: dict[str, pd.DataFrame], *, title: str = "") -> Any:
    """Stacked bars: policy classes per run and time (one bar per run and census time).

    Examples
    --------
    >>> import pandas as pd
    >>> c = pd.DataFrame({"time_h": [1.0, 1.0, 1.0], "policy": ["stay", "total", "unchanged"],
    ...                   "robots": [2, 2, 1]})
    >>> len(census_figure({"base": c}).axes)
    1
    """
    from tavc_sched._plot import pyplot

    plt = pyplot()
    bars, labels = [], []
    for run, frame in census.items():
        for at, sub in frame.groupby("time_h", sort=True):
            by = dict(zip(sub["policy"], sub["robots"], strict=True))
            total = by.pop("total", 0) or 1
            unchanged = by.pop("unchanged", 0)
            bars.append(({k: 100.0 * v / total for k, v in by.items()}, 100.0 * unchanged / total))
            labels.append(f"{run}\n{at:g} h")
    classes = sorted({k for b, _ in bars for k in b})
    fig, ax = plt.subplots(figsize=(max(5.0, 0.9 * len(bars) + 2), 4))
    x = np.arange(len(bars))
    bottom = np.zeros(len(bars))
    for cls in classes:
        h = np.array([b.get(cls, 0.0) for b, _ in bars])
        ax.bar(x, h, 0.7, bottom=bottom, label=cls)
        bottom += h
    ax.plot(x, [u for _, u in bars], "k_", markersize=18, label="unchanged from initial table")
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_ylabel("robots (%)")
    ax.set_ylim(0, 105)
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig

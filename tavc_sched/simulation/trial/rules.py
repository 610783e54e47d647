"""What the two backends (queueing: ``engine``, ``engine_kernel``; ``spatial``) share
about a trial: its random streams, the end state it may continue from (one typed
:class:`EndState`, one parser), which robot a breakdown takes, and how its log is built.

One place for each rule, so the backends cannot drift apart on them (issue 19's one
trial core); ``engine`` re-exports the public names it always had. The rules of a
continued trial, the same on both backends (``tests/simulation/trial/test_end_state_parity.py``):

* robots keep their ids and names; new robots are numbered from ``next_robot`` on;
* circuit values are the continuation's scenario's, not the end state's (the scenario
  of the continuation says what the circuits are worth now);
* a robot whose last visit was a source resumes that traversal; any other decides anew.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched._rng import RngLike, child_seeds, seed_record
from tavc_sched.simulation.trial.log import COLUMNS, TrialLog

__all__ = ["trial_streams", "check_starts", "breakdown_candidates", "EndState", "RobotStart",
           "parse_end_state"]

#: Event codes of the queueing backend's heap, and a robot's phase (what its ``where``
#: holds: a leg, a target's queue or its server), shared by the kernel and its oracle.
LEG, SERVICE, EXTERNAL, START, SNAPSHOT, FREE_LEG = 0, 1, 2, 3, 4, 5
ON_LEG, QUEUED, IN_SERVICE, GONE = 0, 1, 2, 3

_BLOCK = 4096
_TARGET_NAMES = np.array(["source", "sink"], dtype=object)


def trial_streams(seed: RngLike) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """The (timing, learner) seed sequences of a trial seeded with ``seed``.

    Derived from the seed's entropy and spawn key without calling ``spawn``, so the
    same seed object always gives the same streams.

    Examples
    --------
    >>> a, b = trial_streams(5)
    >>> a.spawn_key, b.spawn_key
    ((0,), (1,))
    """
    if isinstance(seed, np.random.Generator):
        raise ModelError("expected an int or SeedSequence seed for a trial (not a Generator)", key="seeds")
    timing, learner = child_seeds(seed, 2)
    return timing, learner


def check_starts(seeds: Sequence[Any], starts: Sequence[Any] | None) -> None:
    """Check that ``starts`` is ``None`` or has one entry per seed (the ``run_seeds``
    protocol that both backends follow).

    Examples
    --------
    >>> check_starts([1, 2], None)
    >>> check_starts([1, 2], [None])
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: starts: expected 2 starts (one per seed), got 1
    """
    if starts is not None and len(starts) != len(seeds):
        raise ModelError(f"expected {len(seeds)} starts (one per seed), got {len(starts)}", key="starts")


@dataclass(frozen=True)
class RobotStart:
    """One robot of an end state, as a continued trial recreates it.

    ``resume`` is ``(circuit, elapsed_s)`` for a robot between pick-up and delivery
    (its traversal goes on), else ``None`` (it decides at its last sink); ``learner``
    is its learner's ``robot_state`` (``None``: a fresh one); ``pose`` the spatial
    backend's ``(x, y, heading)``, if the end state has one.
    """

    robot: int
    name: str
    speed: float
    group: str | None
    state: int
    last_circuit: int
    resume: tuple[int, float] | None
    learner: Mapping[str, Any] | None
    pose: tuple[float, ...] | None


@dataclass(frozen=True)
class EndState:
    """A trial's end state, checked: its robots in order and the next free robot id."""

    robots: tuple[RobotStart, ...]
    next_robot: int


def parse_end_state(start: Any, circuits: Sequence[str]) -> EndState:
    """The :class:`EndState` of a trial's ``end_state`` mapping (either backend's),
    checked against the continuation's ``circuits``.

    Examples
    --------
    >>> es = parse_end_state({"circuits": ["a"], "next_robot": 4, "robots": [
    ...     {"robot": 2, "name": "r3", "speed": 0.25, "state": 0,
    ...      "last_visit": {"circuit": 0, "target": "source"},
    ...      "traversal": {"circuit": 0, "elapsed_s": 12.5}}]}, ["a"])
    >>> es.next_robot, es.robots[0].robot, es.robots[0].resume
    (4, 2, (0, 12.5))
    >>> parse_end_state({"robots": [{"robot": 0}]}, ["a"])
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: starts.robots[0]: malformed robot entry ('name')
    """
    if not isinstance(start, Mapping) or not isinstance(start.get("robots"), list):
        raise ModelError("expected an end_state mapping with a 'robots' list", key="starts")
    if list(start.get("circuits", circuits)) != list(circuits):
        raise ModelError(f"end_state circuits {start.get('circuits')} differ from the "
                         f"scenario's {list(circuits)}", key="starts")
    robots: list[RobotStart] = []
    for i, rob in enumerate(start["robots"]):
        key = f"starts.robots[{i}]"
        try:
            last = rob.get("last_visit") or {"circuit": 0, "target": "sink"}
            k_last = int(last["circuit"])
            if not 0 <= k_last < len(circuits):
                raise ValueError(k_last)
            trav = rob.get("traversal")
            resume = None
            if last.get("target") == "source" and trav and int(trav["circuit"]) == k_last:
                resume = (k_last, float(trav["elapsed_s"]))
                if not resume[1] >= 0.0 or resume[1] == float("inf"):
                    raise ValueError(f"elapsed_s {resume[1]!r}")
            pose = rob.get("pose")
            robots.append(RobotStart(
                robot=int(rob["robot"]), name=str(rob["name"]), speed=float(rob["speed"]),
                group=rob.get("group"), state=int(rob.get("state", -1)), last_circuit=k_last,
                resume=resume, learner=rob.get("learner"),
                pose=None if pose is None else tuple(float(v) for v in pose)))
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelError(f"malformed robot entry ({exc})", key=key) from None
        if robots[-1].robot < 0 or robots[-1].robot in {r.robot for r in robots[:-1]}:
            raise ModelError(f"robot id {robots[-1].robot} is negative or used twice", key=key)
    first_free = max((r.robot for r in robots), default=-1) + 1
    next_robot = start.get("next_robot", first_free)
    if isinstance(next_robot, bool) or not isinstance(next_robot, int) or next_robot < first_free:
        raise ModelError(f"expected next_robot >= {first_free} (above every robot id), got "
                         f"{next_robot!r}", key="starts.next_robot")
    return EndState(tuple(robots), int(next_robot))


# ---- external events: what both backends write for them, and how a new robot is named


def new_robot_name(requested: str | None, robot: int, taken: Sequence[str] | set[str]) -> str:
    """The name of added robot ``robot``: ``requested`` or ``r<robot + 1>``, primed until
    no robot has it.

    Examples
    --------
    >>> new_robot_name(None, 6, {"r7"}), new_robot_name("x", 6, set())
    ("r7'", 'x')
    """
    name = requested or f"r{robot + 1}"
    while name in taken:
        name += "'"
    return name


def value_detail(ev: Any) -> str:
    """The ``events`` detail of a ``set_value`` event."""
    return f"circuit={ev.circuit} value={ev.value:g}"


def named_removal_detail(ev: Any, *, present: bool) -> str:
    """The detail of a ``remove_robot`` event that names its robot."""
    return f"robot={ev.robot}" + ("" if present else " (no such robot present; skipped)")


def circuit_removal_detail(ev: Any, rule: str) -> str:
    """The detail of a ``remove_robot`` event on a circuit (``rule``: which robots it
    could take, :func:`breakdown_candidates`)."""
    return f"circuit={ev.circuit} ({rule})"


def pending_removal_detail(circuit: str, since_s: float) -> str:
    """The detail of the removal of the first robot to visit ``circuit`` after a
    breakdown there found nobody (at ``since_s``)."""
    return f"circuit={circuit} (first visit after the breakdown at {since_s:g} s)"


def added_detail(name: str, speed: float, circuit: str) -> str:
    """The detail of an ``add_robot`` event."""
    return f"name={name} speed={speed:g} circuit={circuit}"


def breakdown_candidates(
    robots: Sequence[int],
    circuit: int,
    dedicated: Callable[[int], int | None],
    last_circuit: Callable[[int], int],
) -> tuple[list[int], str]:
    """The robots a breakdown on ``circuit`` draws from, and the rule that chose them.

    Both backends use this rule (``Event``): robots whose greedy policy is dedicated to
    the circuit; failing that, robots whose last target was on it; failing that, none
    (the backend then removes the next robot to visit the circuit).

    Examples
    --------
    >>> breakdown_candidates([0, 1, 2], 0, {0: 0, 1: None, 2: 0}.get, {0: 0, 1: 0, 2: 1}.get)
    ([0, 2], 'dedicated')
    >>> breakdown_candidates([0, 1, 2], 0, lambda r: None, {0: 0, 1: 0, 2: 1}.get)
    ([0, 1], 'no robot dedicated; last target on the circuit')
    >>> breakdown_candidates([2], 0, lambda r: None, lambda r: 1)
    ([], 'no robot on the circuit; the next to visit it breaks down')
    """
    cands = [r for r in robots if dedicated(r) == circuit]
    if cands:
        return cands, "dedicated"
    cands = [r for r in robots if last_circuit(r) == circuit]
    if cands:
        return cands, "no robot dedicated; last target on the circuit"
    return [], "no robot on the circuit; the next to visit it breaks down"


def _table(table: str, rows: Any) -> pd.DataFrame:
    """``log.frame(table, rows)`` (the same frame), built with the dtypes from the start.

    ``frame`` builds the DataFrame and then casts every column (``astype``), which costs
    more than a whole compiled trial; converting the columns first needs no cast. Text
    columns become object Series explicitly (pandas would infer its string dtype), and
    missing text is ``None``, as ``frame`` makes it.

    Examples
    --------
    >>> from tavc_sched.simulation.trial.log import frame
    >>> rows = [(1.5, 0, 1, "sink"), (2.0, 1, 0, None)]
    >>> _table("visits", rows).equals(frame("visits", rows))
    True
    """
    cols = COLUMNS[table]
    if not isinstance(rows, Mapping):
        rows = list(rows)
        columns = list(zip(*rows, strict=True)) if rows else [()] * len(cols)
        rows = dict(zip(cols, columns, strict=True))
    data: dict[str, Any] = {}
    for c, dtype in cols.items():
        if dtype == "object":
            values = np.asarray(rows[c], dtype=object)
            missing = pd.isna(values)
            if missing.any():
                values = values.copy()
                values[missing] = None
            data[c] = pd.Series(values, dtype=object, copy=False)
        else:
            data[c] = np.asarray(rows[c], dtype=dtype)
    return pd.DataFrame(data, copy=False)


def _build_log(*, scenario, spec, seed, horizon, lrn, values, robots, alive, state, last,
               circ, tstart, visits, traversals, snapshots, events, next_id,
               backend: str = "queueing", robot_extra: Mapping[int, Mapping[str, Any]] | None = None,
               meta_extra: Mapping[str, Any] | None = None) -> TrialLog:
    """The trial log of either backend.

    ``visits`` is three columns (times, robots, targets); ``traversals`` and
    ``snapshots`` are row tuples or column mappings (see ``log.frame``). ``last`` holds
    each robot's last target (``2 k`` a source, ``2 k + 1`` a sink): a robot whose last
    visit is a source is between pick-up and delivery of ``circ[r]``. ``robot_extra``
    adds keys to a robot's end-state entry (the spatial pose), ``meta_extra`` to the
    meta (the spatial parameters).
    """
    names = scenario.circuit_names
    r_name, r_speed, r_group, r_added, r_removed, r_start = robots
    n = len(r_name)
    # Ids are kept across continuations, so a trial's ids may have gaps: an id no robot
    # of this trial holds has no name and no row.
    ids = [r for r in range(n) if r_name[r] is not None]
    robots_df = _table(
        "robots",
        {
            "robot": ids, "name": [r_name[r] for r in ids],
            "speed": [r_speed[r] for r in ids], "group": [r_group[r] for r in ids],
            "added_s": [r_added[r] for r in ids], "removed_s": [r_removed[r] for r in ids],
            "start_circuit": [r_start[r] for r in ids],
        },
    )
    vt, vr, vtg = visits
    if len(vt):
        tg = np.asarray(vtg)
        visits_df = _table(
            "visits",
            {"time_s": vt, "robot": vr, "circuit": tg >> 1,
             "target": _TARGET_NAMES[tg & 1]},  # object array: indexing shares two strs
        )
    else:
        visits_df = _table("visits", [])
    end_robots = []
    for r in range(n):
        if not alive[r]:
            continue
        tg = last[r]
        entry = {
            "robot": r, "name": r_name[r], "speed": r_speed[r], "group": r_group[r],
            "state": state[r],
            "last_visit": {"circuit": tg >> 1, "target": "sink" if tg & 1 else "source"},
            "learner": lrn.robot_state(r),
            "traversal": None,
        }
        if not tg & 1:
            # Its last visit was a source, so it is between pick-up and delivery of
            # circuit circ[r]; a continued trial resumes that traversal.
            entry["traversal"] = {"circuit": circ[r], "elapsed_s": horizon - tstart[r]}
        if robot_extra is not None:
            entry.update(robot_extra.get(r, {}))
        end_robots.append(entry)
    end_state = {
        "backend": backend,
        "time_s": horizon,
        "circuits": list(names),
        "values": list(values),
        "learner_kind": spec.kind,
        "next_robot": next_id,
        "robots": end_robots,
    }
    meta = {
        "backend": backend,
        "scenario": scenario.name,
        "seed": seed_record(seed),
        "hours": horizon / 3600.0,
        "convergence_hours": scenario.convergence_hours,
        "circuits": list(names),
        "values": [c.value for c in scenario.circuits],
        "learner": spec.to_mapping(names),
        **(meta_extra or {}),
    }
    return TrialLog(
        robots=robots_df,
        visits=visits_df,
        traversals=_table("traversals", traversals),
        q_snapshots=_table("q_snapshots", snapshots),
        events=_table("events", events),
        end_state=end_state,
        meta=meta,
    )

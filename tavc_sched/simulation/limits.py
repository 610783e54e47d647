"""Size and value limits of a simulation, refused up front with the estimated size.

Without them a typo runs as a result: ``[robots] count = 1000000000`` builds a billion
robot records before anything else happens (3 million already take 15 s and 770 MB),
``hours = 1e308`` never ends, and ``value = 1e308`` overflows every reward. The limits
are far above any experiment of the paper (6 robots, 10 h, values 2000 and 2200,
traversals of about a minute) and are listed in ``docs/scenario-format.md``.

Examples
--------
>>> check_trial_size(6, 10.0)
>>> check_trial_size(20_000, 1.0, file="s.toml", key="robots.count")
Traceback (most recent call last):
...
tavc_sched._errors.ModelError: s.toml: robots.count: expected at most 10000 robots, got 20000 (about 9.4e+05 traversals and 0.23 GB of trial log per simulated hour)
"""

from __future__ import annotations

import math
from typing import Any

from tavc_sched._errors import ModelError

__all__ = [
    "MAX_ROBOTS",
    "MAX_HOURS",
    "MAX_ROBOT_HOURS",
    "MAX_SNAPSHOTS",
    "SPEED_RANGE",
    "MAX_VALUE",
    "MAX_SECONDS",
    "MAX_ARENA_M",
    "TRAVERSALS_PER_ROBOT_HOUR",
    "BYTES_PER_TRAVERSAL",
    "check_trial_size",
    "trial_hours",
    "trial_horizon_s",
]

#: Robots of one trial, counting those added by events.
MAX_ROBOTS = 10_000
#: Length of one trial, hours (a simulated year is 8766 h).
MAX_HOURS = 10_000.0
#: Robots times hours of one trial: about 4.7 million traversals and 1.1 GB of log.
MAX_ROBOT_HOURS = 100_000.0
#: Q-table snapshots of one trial (``hours * 60 / snapshot_minutes``).
MAX_SNAPSHOTS = 100_000
#: Robot speeds, m/s (the paper's Pioneers: 0.2 to 0.3).
SPEED_RANGE = (1e-3, 100.0)
#: Circuit values (the paper's: 2000 and 2200).
MAX_VALUE = 1e9
#: Service and handling times, seconds (about 11.6 days).
MAX_SECONDS = 1e6
#: Arena sides, metres (the paper's arena: 12 x 8).
MAX_ARENA_M = 10_000.0

#: Size estimates: the paper's robots make about one traversal per 72 s (47 per hour in
#: the queueing model of models/scenarios/base.toml), each about 240 bytes of log.
TRAVERSALS_PER_ROBOT_HOUR = 47.0
BYTES_PER_TRAVERSAL = 240.0


def _size(robots: float, hours: float) -> str:
    traversals = robots * hours * TRAVERSALS_PER_ROBOT_HOUR
    return (f"about {traversals:.2g} traversals and "
            f"{traversals * BYTES_PER_TRAVERSAL / 1e9:.2g} GB of trial log")


def check_trial_size(robots: int, hours: float, *, file: str | None = None,
                     key: str | None = None) -> None:
    """Refuse a trial of more than :data:`MAX_ROBOTS` robots or :data:`MAX_ROBOT_HOURS`.

    The message gives the estimated size of the trial's log (at the paper's traversal
    rate, :data:`TRAVERSALS_PER_ROBOT_HOUR`).

    Examples
    --------
    >>> check_trial_size(100, 5000.0, key="hours")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: hours: a trial of 100 robots x 5000 h is 5e+05 robot-hours, expected at most 1e+05 (about 2.4e+07 traversals and 5.6 GB of trial log)
    """
    if robots > MAX_ROBOTS:
        raise ModelError(f"expected at most {MAX_ROBOTS} robots, got {robots} "
                         f"({_size(robots, 1.0)} per simulated hour)", file=file, key=key)
    if robots * hours > MAX_ROBOT_HOURS:
        raise ModelError(f"a trial of {robots} robots x {hours:g} h is {robots * hours:.3g} "
                         f"robot-hours, expected at most {MAX_ROBOT_HOURS:.3g} "
                         f"({_size(robots, hours)})", file=file, key=key)


def trial_hours(hours: Any, *, key: str = "hours", file: str | None = None) -> float:
    """A trial length in hours, checked: a real number in ``(0, MAX_HOURS]``.

    A string or other non-number is a ``TypeError`` (``hours="1"`` is not coerced).

    Examples
    --------
    >>> trial_hours(2)
    2.0
    >>> trial_hours(1e308)
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: hours: expected a trial length of at most 10000 h, got 1e+308 h
    >>> trial_hours("1")
    Traceback (most recent call last):
    ...
    TypeError: hours: expected a number of hours (int or float), got str '1'; pass hours=1.0
    """
    if isinstance(hours, bool) or not isinstance(hours, int | float):
        hint = f"; pass {key}={float(hours)!r}" if _is_numeric_text(hours) else ""
        raise TypeError(f"{key}: expected a number of hours (int or float), got "
                        f"{type(hours).__name__} {hours!r}{hint}")
    value = float(hours)
    if not math.isfinite(value) or value <= 0:
        raise ModelError(f"expected a positive, finite trial length in hours, got {hours!r}",
                         file=file, key=key)
    if value > MAX_HOURS:
        raise ModelError(f"expected a trial length of at most {MAX_HOURS:g} h, got {value:g} h",
                         file=file, key=key)
    return value


def trial_horizon_s(scenario: Any, hours: Any, start: Any = None) -> float:
    """The horizon in seconds of a trial of ``scenario`` (``hours``: the override, or
    ``None`` for the scenario's), its size checked (:func:`check_trial_size`).

    The robots are the scenario's, or those of the ``end_state`` ``start``, plus those
    its events add.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> sc = SimpleNamespace(hours=10.0, robots=[1] * 6, events=())
    >>> trial_horizon_s(sc, None), trial_horizon_s(sc, 0.5)
    (36000.0, 1800.0)
    """
    value = float(scenario.hours) if hours is None else trial_hours(hours)
    robots = start.get("robots") if isinstance(start, dict) else None
    n = len(robots) if isinstance(robots, list) else len(scenario.robots)
    n += sum(getattr(e, "kind", None) == "add_robot" for e in scenario.events)
    check_trial_size(n, value, key="hours")
    return value * 3600.0


def _is_numeric_text(value: Any) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return isinstance(value, str)

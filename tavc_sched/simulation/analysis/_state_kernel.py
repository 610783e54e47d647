"""Compiled state counting: one pass over a trial's location changes (numba).

:func:`state_keys` walks the changes in time order, keeps each robot's location and the
robots per group and circuit, and gives every change one integer key for the state after
it (the counts as digits in base ``R + 1``, ``R`` the number of robots), the number of
robots present without a target, and a key for the robots present. It is the loop that
:func:`tavc_sched.simulation.analysis.metrics._count_matrix` writes with numpy arrays of one row
per change; :func:`tavc_sched.simulation.analysis.metrics.state_time` uses it because it needs
no such arrays (``tests/simulation/analysis/test_state_kernel.py`` checks both agree).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["state_keys"]


@njit(cache=True)
def state_keys(robot_index: np.ndarray, code: np.ndarray, group: np.ndarray, n_robots: int,
               n_groups: int, n_circuits: int, by_circuit: bool, counted: int,
               absent: int, undefined: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per change: state key, robots present without a target, present key.

    ``robot_index`` is the robot of each change as an index ``0 .. n_robots - 1``,
    ``code`` its location from then on (a circuit, ``undefined`` or ``absent``) and
    ``group`` the robot's group index per change. States by circuit count robots per
    circuit over all groups; by group, robots of each group on circuit ``counted``.
    Digits are most significant first (circuit or group 0 first).

    Examples
    --------
    Two robots, one circuit each, then robot 1 moves to circuit 0 (base 3: 1·3 + 1 = 4,
    then 2·3 + 0 = 6):

    >>> import numpy as np
    >>> keys, undef, present = state_keys(np.array([0, 1, 1]), np.array([0, 1, 0]),
    ...     np.zeros(3, np.int64), 2, 1, 2, True, 0, -2, -1)
    >>> keys.tolist(), undef.tolist(), present.tolist()
    ([3, 4, 6], [0, 0, 0], [1, 2, 2])
    """
    n = len(code)
    base = n_robots + 1
    loc = np.full(n_robots, absent, dtype=np.int64)
    grp = np.zeros(n_robots, dtype=np.int64)
    counts = np.zeros((n_groups, n_circuits + 1), dtype=np.int64)
    keys = np.empty(n, dtype=np.int64)
    undef = np.empty(n, dtype=np.int64)
    present = np.empty(n, dtype=np.int64)
    for i in range(n):
        r = robot_index[i]
        old = loc[r]
        if old != absent:
            counts[grp[r], n_circuits if old == undefined else old] -= 1
        new = code[i]
        grp[r] = group[i]
        if new != absent:
            counts[grp[r], n_circuits if new == undefined else new] += 1
        loc[r] = new
        key = 0
        u = 0
        pk = 0
        if by_circuit:
            total = 0
            for k in range(n_circuits):
                c = 0
                for g in range(n_groups):
                    c += counts[g, k]
                key = key * base + c
                total += c
            for g in range(n_groups):
                u += counts[g, n_circuits]
            pk = total + u
        else:
            for g in range(n_groups):
                key = key * base + counts[g, counted]
                row = 0
                for k in range(n_circuits + 1):
                    row += counts[g, k]
                pk = pk * base + row
                u += counts[g, n_circuits]
        keys[i] = key
        undef[i] = u
        present[i] = pk
    return keys, undef, present

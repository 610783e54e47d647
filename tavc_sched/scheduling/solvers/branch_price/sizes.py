"""Size checks of branch and price, without importing numba or HiGHS (``choose_solver``
uses them)."""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_MAX_CELLS", "dp_cells", "time_scale"]

#: Without a time or node limit, refuse instances whose pricing DP has more cells than this
#: (Σ_j (n+1)(Σ_i p_ij + 1), times scaled to integers): beyond it one machine's table can
#: reach 80 MB and a pricing round a tenth of a second, of which there are hundreds.
DEFAULT_MAX_CELLS = 10**7


def time_scale(p: np.ndarray) -> int | None:
    """The least of 1, 10, 100, 1000 that makes every time an integer, or ``None``.

    Examples
    --------
    >>> time_scale(np.array([1.0, 2.5])), time_scale(np.array([1 / 3]))
    (10, None)
    """
    for scale in (1, 10, 100, 1000):
        q = p * scale
        if np.all(np.abs(q - np.rint(q)) <= 1e-9 * np.maximum(1.0, np.abs(q))):
            return scale
    return None


def dp_cells(pt: np.ndarray) -> int:
    """Cells of one pricing round: per machine, (n + 1) x (Σ_i p_ij + 1).

    Examples
    --------
    >>> dp_cells(np.array([[1, 2], [3, 4]]))   # 3 * 5 + 3 * 7
    36
    """
    n = pt.shape[0]
    return int(sum((n + 1) * (int(pt[:, j].sum()) + 1) for j in range(pt.shape[1])))

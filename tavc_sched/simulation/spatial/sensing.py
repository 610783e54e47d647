"""Geometry and sensing of the spatial backend: rays, discs, walls, a uniform grid.

All functions are numba-compiled (``cache=True``) and work on plain arrays:

* walls: ``(W, 4)`` segments ``x1, y1, x2, y2`` (m);
* poses: ``(R, 3)`` ``x, y, theta`` (m, m, rad); ``active`` marks robots in the arena;
* the grid: robots bucketed into square cells (counting sort, rebuilt every step) so
  that neighbour and ray queries look only at nearby robots, never at all pairs.

The laser sits at the robot's centre; a range is the distance from the centre to the
first wall or other robot's disc along the beam, capped at the laser's range.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

INF = 1.0e30


@njit(cache=True)
def ray_segment(ox, oy, dx, dy, x1, y1, x2, y2):
    """Distance along the unit ray ``(o, d)`` to segment ``(x1, y1)-(x2, y2)``, or INF.

    Examples
    --------
    >>> ray_segment(0.0, 0.0, 1.0, 0.0, 2.0, -1.0, 2.0, 1.0)
    2.0
    """
    ex = x2 - x1
    ey = y2 - y1
    den = dx * ey - dy * ex
    if abs(den) < 1e-15:
        return INF
    # Solve o + t d = p1 + s e (Cramer's rule).
    wx = x1 - ox
    wy = y1 - oy
    t = (wx * ey - wy * ex) / den
    s = (wx * dy - wy * dx) / den
    if t >= 0.0 and 0.0 <= s <= 1.0:
        return t
    return INF


@njit(cache=True)
def ray_disc(ox, oy, dx, dy, cx, cy, r):
    """Distance along the unit ray ``(o, d)`` to the disc ``(c, r)``, or INF.

    Examples
    --------
    >>> ray_disc(0.0, 0.0, 1.0, 0.0, 3.0, 0.0, 0.5)
    2.5
    """
    fx = cx - ox
    fy = cy - oy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - r * r
    disc = b * b - c
    if disc < 0.0:
        return INF
    t = b - math.sqrt(disc)
    if t < 0.0:
        # Origin inside the disc (cannot happen between bodies that never overlap).
        return 0.0 if c <= 0.0 else INF
    return t


@njit(cache=True)
def point_segment_distance(px, py, x1, y1, x2, y2):
    """Euclidean distance from point ``p`` to segment ``(x1, y1)-(x2, y2)``.

    Examples
    --------
    >>> point_segment_distance(0.0, 1.0, -1.0, 0.0, 1.0, 0.0)
    1.0
    """
    ex = x2 - x1
    ey = y2 - y1
    ll = ex * ex + ey * ey
    s = 0.0
    if ll > 0.0:
        s = ((px - x1) * ex + (py - y1) * ey) / ll
        s = min(1.0, max(0.0, s))
    qx = x1 + s * ex - px
    qy = y1 + s * ey - py
    return math.sqrt(qx * qx + qy * qy)


@njit(cache=True)
def build_grid(pose, active, x0, y0, cell, nx, ny, cell_start, items):
    """Bucket active robots by grid cell (counting sort); fills ``cell_start``, ``items``.

    Robots of cell ``c`` are ``items[cell_start[c]:cell_start[c + 1]]``; positions
    outside the grid are clamped to the border cells.
    """
    n_cells = nx * ny
    for c in range(n_cells + 1):
        cell_start[c] = 0
    n = pose.shape[0]
    for i in range(n):
        if active[i]:
            cell_start[_cell_of(pose[i, 0], pose[i, 1], x0, y0, cell, nx, ny) + 1] += 1
    for c in range(n_cells):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:n_cells].copy()
    for i in range(n):
        if active[i]:
            c = _cell_of(pose[i, 0], pose[i, 1], x0, y0, cell, nx, ny)
            items[fill[c]] = i
            fill[c] += 1


@njit(cache=True)
def _cell_of(x, y, x0, y0, cell, nx, ny):
    cx = min(nx - 1, max(0, int((x - x0) / cell)))
    cy = min(ny - 1, max(0, int((y - y0) / cell)))
    return cy * nx + cx


@njit(cache=True)
def gather(x, y, radius, exclude, x0, y0, cell, nx, ny, cell_start, items, out):
    """Write into ``out`` the robots in cells within ``radius`` of ``(x, y)``; return count.

    A superset of the robots whose centres lie within ``radius`` (cells are whole), so
    callers still test exact distances.
    """
    cx0 = min(nx - 1, max(0, int((x - radius - x0) / cell)))
    cx1 = min(nx - 1, max(0, int((x + radius - x0) / cell)))
    cy0 = min(ny - 1, max(0, int((y - radius - y0) / cell)))
    cy1 = min(ny - 1, max(0, int((y + radius - y0) / cell)))
    count = 0
    for cy in range(cy0, cy1 + 1):
        for cx in range(cx0, cx1 + 1):
            c = cy * nx + cx
            for k in range(cell_start[c], cell_start[c + 1]):
                j = items[k]
                if j != exclude:
                    out[count] = j
                    count += 1
    return count


@njit(cache=True)
def cast(ox, oy, dx, dy, max_range, walls, pose, radius, cands, n_cands):
    """Range along the unit ray ``(o, d)`` to the first wall or candidate robot disc."""
    best = max_range
    for w in range(walls.shape[0]):
        t = ray_segment(ox, oy, dx, dy, walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3])
        if t < best:
            best = t
    for k in range(n_cands):
        j = cands[k]
        t = ray_disc(ox, oy, dx, dy, pose[j, 0], pose[j, 1], radius)
        if t < best:
            best = t
    return best


@njit(cache=True)
def laser_scan(x, y, cth, sth, cos_b, sin_b, max_range, walls, pose, radius, cands, n_cands,
               ranges):
    """Fill ``ranges[b]``: beam ``b`` points along the robot-frame unit vector
    ``(cos_b[b], sin_b[b])`` (``behaviours.beam_directions``) rotated by the heading
    ``(cth, sth) = (cos theta, sin theta)``. This is the kernel's laser.

    Examples
    --------
    A robot at (1, 1) facing +x in a 4 m x 2 m box sees the far wall 3 m ahead and the
    side walls 1 m away at +-90 degrees:

    >>> import numpy as np
    >>> walls = np.array([[0, 0, 4, 0], [4, 0, 4, 2], [4, 2, 0, 2], [0, 2, 0, 0.]])
    >>> a = np.array([-np.pi / 2, 0.0, np.pi / 2])
    >>> r = np.empty(3)
    >>> laser_scan(1.0, 1.0, 1.0, 0.0, np.cos(a), np.sin(a), 5.0, walls, np.zeros((0, 3)),
    ...            0.2, np.zeros(0, np.int64), 0, r)
    >>> [float(round(v, 9)) for v in r]
    [1.0, 3.0, 1.0]
    """
    for b in range(ranges.shape[0]):
        ranges[b] = cast(x, y, cth * cos_b[b] - sth * sin_b[b], sth * cos_b[b] + cth * sin_b[b],
                         max_range, walls, pose, radius, cands, n_cands)


@njit(cache=True)
def line_of_sight(x, y, tx, ty, walls, pose, radius, cands, n_cands):
    """True if the segment from ``(x, y)`` to ``(tx, ty)`` crosses no wall or robot disc."""
    dx = tx - x
    dy = ty - y
    d = math.sqrt(dx * dx + dy * dy)
    if d < 1e-12:
        return True
    dx /= d
    dy /= d
    return cast(x, y, dx, dy, d, walls, pose, radius, cands, n_cands) >= d


@njit(cache=True)
def overlaps(x, y, me, radius, walls, pose, active, cands, n_cands):
    """True if a disc of ``radius`` at ``(x, y)`` overlaps a wall or another active robot."""
    for w in range(walls.shape[0]):
        if point_segment_distance(x, y, walls[w, 0], walls[w, 1], walls[w, 2],
                                  walls[w, 3]) < radius:
            return True
    two_r2 = 4.0 * radius * radius
    for k in range(n_cands):
        j = cands[k]
        if j == me or not active[j]:
            continue
        ex = pose[j, 0] - x
        ey = pose[j, 1] - y
        if ex * ex + ey * ey < two_r2:
            return True
    return False


def min_clearance(pose: np.ndarray, active: np.ndarray, walls: np.ndarray,
                  radius: float) -> float:
    """Smallest gap (m) between any two active bodies or a body and a wall (O(R^2)).

    The independent check used by tests: negative means an overlap.

    Examples
    --------
    >>> import numpy as np
    >>> pose = np.array([[1.0, 1.0, 0.0], [1.5, 1.0, 0.0]])
    >>> walls = np.array([[0.0, 0.0, 4.0, 0.0]])
    >>> round(min_clearance(pose, np.array([True, True]), walls, 0.2), 9)
    0.1
    """
    xy = pose[active, :2]
    best = math.inf
    if len(xy) > 1:
        d = np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(-1))
        d[np.diag_indices(len(xy))] = np.inf
        best = float(d.min()) - 2.0 * radius
    for x1, y1, x2, y2 in walls:
        for x, y in xy:
            best = min(best, point_segment_distance(x, y, x1, y1, x2, y2) - radius)
    return best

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
def near_walls(x, y, reach, walls, out):
    """Write into ``out`` the walls a ray of length ``reach`` from ``(x, y)`` may end at.

    Returns their count. :func:`scan` and :func:`cast_near` test only these walls, and
    get exactly the ranges that testing every wall gives (:func:`cast`): a wall is left
    out only if (a) every point of it is more than ``reach + 1e-6`` m away and (b) the
    line through it passes at least 1 mm from ``(x, y)``. Under (b) the rounding error
    of :func:`ray_segment`'s ``t`` and ``s`` is below 1e-9 m for arenas up to 1 km
    (it grows like 1e-16 * size / distance-to-the-line), far inside the 1e-6 m of (a):
    the computed ``t`` of such a wall is never below ``reach`` where it hits, and where
    it misses, the computed ``s`` stays outside ``[0, 1]``. The walls of the arena's
    boundary always satisfy (b) (no robot centre comes within its radius of them).

    Examples
    --------
    >>> import numpy as np
    >>> walls = np.array([[0, 0, 12, 0], [12, 0, 12, 8], [12, 8, 0, 8], [0, 8, 0, 0.]])
    >>> out = np.empty(4, np.int64)
    >>> n = near_walls(2.0, 1.5, 5.0, walls, out)
    >>> out[:n].tolist()
    [0, 3]
    """
    lim = reach + 1e-6
    lim2 = lim * lim
    count = 0
    for w in range(walls.shape[0]):
        x1 = walls[w, 0]
        y1 = walls[w, 1]
        ex = walls[w, 2] - x1
        ey = walls[w, 3] - y1
        wx = x1 - x
        wy = y1 - y
        ll = ex * ex + ey * ey
        s = 0.0
        if ll > 0.0:
            s = min(1.0, max(0.0, -(wx * ex + wy * ey) / ll))
        qx = wx + s * ex
        qy = wy + s * ey
        cross = wx * ey - wy * ex  # distance to the line times the wall's length
        if qx * qx + qy * qy <= lim2 or cross * cross < 1e-6 * ll:
            out[count] = w
            count += 1
    return count


@njit(cache=True, error_model="numpy")
def scan(ox, oy, dxs, dys, max_range, walls, wall_idx, n_walls, pose, radius, cands,
         n_cands, ranges):
    """Fill ``ranges[b]``: the range along the unit ray ``(o, (dxs[b], dys[b]))``.

    The same numbers as :func:`cast` for every beam (a range is a minimum over walls and
    discs, and a minimum does not depend on the order it is taken in), computed wall by
    wall and disc by disc over all beams: the terms that do not depend on the beam are
    computed once, and the inner loops are branch-free so that the compiler can run
    several beams at a time (SIMD). Only the walls ``wall_idx[:n_walls]`` are tested
    (:func:`near_walls`). ``error_model="numpy"`` lets a division by a near-zero ``den``
    produce a value that the mask then drops, where Python's model would check (and
    branch on) every division.
    """
    n_b = ranges.shape[0]
    for b in range(n_b):
        ranges[b] = max_range
    for q in range(n_walls):
        w = wall_idx[q]
        x1 = walls[w, 0]
        y1 = walls[w, 1]
        # ray_segment's expressions, those that do not depend on the beam hoisted.
        ex = walls[w, 2] - x1
        ey = walls[w, 3] - y1
        wx = x1 - ox
        wy = y1 - oy
        num_t = wx * ey - wy * ex
        for b in range(n_b):
            dx = dxs[b]
            dy = dys[b]
            den = dx * ey - dy * ex
            t = num_t / den
            s = (wx * dy - wy * dx) / den
            hit = ((abs(den) >= 1e-15) & (t >= 0.0) & (s >= 0.0) & (s <= 1.0)
                   & (t < ranges[b]))
            ranges[b] = t if hit else ranges[b]
    r2 = radius * radius
    for k in range(n_cands):
        j = cands[k]
        # ray_disc's expressions; c does not depend on the beam.
        fx = pose[j, 0] - ox
        fy = pose[j, 1] - oy
        c = fx * fx + fy * fy - r2
        inside = 0.0 if c <= 0.0 else INF
        for b in range(n_b):
            bb = fx * dxs[b] + fy * dys[b]
            disc = bb * bb - c
            t = bb - math.sqrt(max(disc, 0.0))
            t = t if t >= 0.0 else inside
            ranges[b] = t if (disc >= 0.0) & (t < ranges[b]) else ranges[b]


@njit(cache=True)
def cast_near(ox, oy, dx, dy, max_range, walls, wall_idx, n_walls, pose, radius, cands,
              n_cands):
    """:func:`cast` over the walls ``wall_idx[:n_walls]`` only (:func:`near_walls`)."""
    best = max_range
    for q in range(n_walls):
        w = wall_idx[q]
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
    ``(cth, sth) = (cos theta, sin theta)``. This is the kernel's laser: the kernel calls
    :func:`scan` itself, with scratch arrays and the walls within range
    (:func:`near_walls`); every range equals that of :func:`cast` along the beam.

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
    n_b = ranges.shape[0]
    dxs = np.empty(n_b)
    dys = np.empty(n_b)
    for b in range(n_b):
        dxs[b] = cth * cos_b[b] - sth * sin_b[b]
        dys[b] = sth * cos_b[b] + cth * sin_b[b]
    scan(x, y, dxs, dys, max_range, walls, np.arange(walls.shape[0]), walls.shape[0], pose,
         radius, cands, n_cands, ranges)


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
def line_of_sight_near(x, y, tx, ty, walls, wall_idx, n_walls, pose, radius, cands,
                       n_cands):
    """:func:`line_of_sight` testing only the walls ``wall_idx[:n_walls]``.

    Exact when those are the walls within the sight line's length of ``(x, y)``
    (:func:`near_walls`): no other wall can cross it.
    """
    dx = tx - x
    dy = ty - y
    d = math.sqrt(dx * dx + dy * dy)
    if d < 1e-12:
        return True
    dx /= d
    dy /= d
    return cast_near(x, y, dx, dy, d, walls, wall_idx, n_walls, pose, radius, cands,
                     n_cands) >= d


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

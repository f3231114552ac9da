"""Compiled brute-force kernels behind :mod:`arc_rdw.core.geometry`.

Why compiled: for the paper's layouts (tens of edges) a frame's six alignment
rays are a few hundred floating-point operations, while the numpy code that
broadcast them over every edge paid about twenty array calls of fixed cost
(~25 us at batch 1, a headset's case). These kernels are loops over the batch,
one row (user or segment) at a time, with the same floating-point operations
in the same order as that numpy code, so that every distance is bit for bit
what it was: each multiplication, subtraction and division is rounded as
before, ``1 / denom`` is a division and ``t_num * inv`` a product (never a
fused multiply-add: numba contracts none without fastmath), and numba's
``math.sin``, ``math.cos`` and ``math.hypot`` equal numpy's on this machine's
builds (``tests/unit/test_ray_kernels.py`` pins the kernels against the numpy
formulas they replaced). A minimum over edges does not depend on the order it
is taken in except for the sign of a zero, which every kernel normalises to
+0.0 as the numpy code did.

Importing this module imports numba and defines the kernels; each compiles
(or loads from numba's disk cache) on its first call. :mod:`geometry` imports
it on first use, so that importing the core alone does not import numba.
Layouts with a spatial index (:mod:`arc_rdw.core.edge_grid`) cast their rays
through the grid's own compiled walk, which tests each candidate edge by the
same rule as :func:`_line_hit`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from arc_rdw.core.compiled import compiled
from arc_rdw.core.edge_grid import VERTEX_SLACK, FloatArray, IntArray

BoolArray = NDArray[np.bool_]

__all__ = [
    "alignment_rays",
    "first_hits",
    "in_free_space",
    "nearest_edges",
    "segment_edge_distances",
    "segments_cross",
]


@compiled
def _line_hit(
    wx: float, wy: float, ex: float, ey: float, vx: float, vy: float
) -> tuple[float, float]:
    """The one ray-edge rule: the ray parameter ``t`` and the edge parameter
    ``s`` where the ray along ``(vx, vy)`` meets the line of the edge
    ``(ex, ey)`` that starts ``(wx, wy)`` from the ray's origin. A parallel
    edge gives ``1 / 0 = inf`` (numpy's error model), so ``s`` is infinite or
    NaN and the edge is no hit; the opposite ray has exactly ``-t`` and the
    same ``s`` (negation is exact), which the lateral rays share."""
    denom = vx * ey - vy * ex
    s = wx * vy - wy * vx
    inv = 1.0 / denom
    t = (wx * ey - wy * ex) * inv
    return t, s * inv


@compiled
def _on_edge(s: float) -> bool:
    """Whether the edge parameter lies on the edge, with the vertex slack
    (a ray through a shared vertex hits one of its two edges)."""
    slack = VERTEX_SLACK  # a global: numba takes it as a constant
    return s >= -slack and s <= 1.0 + slack


@compiled
def first_hits(
    ax: FloatArray,
    ay: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    origins: FloatArray,
    directions: FloatArray,
    out: FloatArray,
) -> None:
    """``out[r, k]``: distance from ``origins[r]`` ``(n, 2)`` along
    ``directions[r, k]`` ``(n, K, 2)`` to the first of the edges ``(E,)`` it
    hits; ``inf`` for none, +0.0 for a zero distance."""
    for r in range(origins.shape[0]):
        px, py = origins[r, 0], origins[r, 1]
        for k in range(directions.shape[1]):
            vx, vy = directions[r, k, 0], directions[r, k, 1]
            best = np.inf
            for e in range(ax.shape[0]):
                t, s = _line_hit(ax[e] - px, ay[e] - py, dx[e], dy[e], vx, vy)
                if t >= 0.0 and _on_edge(s) and t < best:
                    best = t
            out[r, k] = best + 0.0


@compiled
def _three_rays(
    edges: FloatArray,
    lo: int,
    hi: int,
    px: float,
    py: float,
    heading: float,
    cap: float,
    out: FloatArray,
) -> None:
    """``out[0:3]``: the forward, left and right rays from ``(px, py)`` at
    ``heading`` against the edges ``lo:hi`` of ``edges`` (rows ax, ay, dx,
    dy), capped; the right ray is the left one's line backwards."""
    c = math.cos(heading)
    s = math.sin(heading)
    fwd = np.inf
    left = np.inf
    right = np.inf
    for e in range(lo, hi):
        wx = edges[0, e] - px
        wy = edges[1, e] - py
        t, u = _line_hit(wx, wy, edges[2, e], edges[3, e], c, s)
        if t >= 0.0 and _on_edge(u) and t < fwd:
            fwd = t
        t, u = _line_hit(wx, wy, edges[2, e], edges[3, e], -s, c)
        if _on_edge(u):
            if t >= 0.0 and t < left:
                left = t
            back = -t
            if back >= 0.0 and back < right:
                right = back
    out[0] = (fwd if fwd < cap else cap) + 0.0
    out[1] = (left if left < cap else cap) + 0.0
    out[2] = (right if right < cap else cap) + 0.0


@compiled
def _alignment(out: FloatArray, r: int) -> float:
    """A(Q) of user ``r``: the sum of its six rays' absolute differences
    (``out`` ``(2, B, 3)``), in the order NumPy sums a row (left to right)."""
    total: float = abs(out[0, r, 0] - out[1, r, 0]) + abs(out[0, r, 1] - out[1, r, 1])
    last: float = abs(out[0, r, 2] - out[1, r, 2])
    return total + last


@compiled
def alignment_rays(
    edges: FloatArray,
    first: int,
    pos1: FloatArray,
    heading1: FloatArray,
    pos2: FloatArray,
    heading2: FloatArray,
    cap: float,
    keep: BoolArray,
    out: FloatArray,
    alignment: FloatArray,
) -> None:
    """``out[0, r]`` and ``out[1, r]`` ``(3,)``: the capped forward, left and
    right rays of user ``r`` in the first environment (edges ``:first`` of
    ``edges``, ``(4, E)``) from ``pos1[r]`` at ``heading1[r]``, and in the
    second (edges ``first:``) from ``pos2[r]`` at ``heading2[r]``; rows in
    ``keep`` (empty: none) are not cast and keep what ``out`` holds. Then
    every user's alignment (:func:`_alignment`)."""
    size = edges.shape[1]
    some_kept = keep.shape[0] > 0
    for r in range(heading1.shape[0]):
        if not (some_kept and keep[r]):
            _three_rays(edges, 0, first, pos1[r, 0], pos1[r, 1], heading1[r], cap, out[0, r])
            _three_rays(edges, first, size, pos2[r, 0], pos2[r, 1], heading2[r], cap, out[1, r])
        alignment[r] = _alignment(out, r)


@compiled
def grid_walk(
    grid: tuple[FloatArray, FloatArray, FloatArray, FloatArray, IntArray, IntArray],
    frame: tuple[float, float, float, int, int],
    px: float,
    py: float,
    vx: float,
    vy: float,
) -> float:
    """The first hit of the ray from ``(px, py)`` along ``(vx, vy)`` through a
    grid (:class:`arc_rdw.core.edge_grid.EdgeGrid`'s arrays; ``inf`` for a
    miss, a zero distance +0.0): the cells it crosses, nearest first, until the
    nearest hit so far lies before the next cell; from outside the grid (or
    with ``nx = ny = 0``) every edge. Each edge by the operations of
    :func:`first_hits`."""
    ax, ay, dx, dy, starts, cell_edges = grid
    x0, y0, cell, nx, ny = frame
    fi = np.floor((px - x0) / cell)
    fj = np.floor((py - y0) / cell)
    outside = not (0 <= fi < nx and 0 <= fj < ny)
    ci = 0 if outside else int(fi)
    cj = 0 if outside else int(fj)
    best = np.inf
    step_i = 1 if vx > 0 else -1
    step_j = 1 if vy > 0 else -1
    next_i = np.inf
    next_j = np.inf
    delta_i = np.inf
    delta_j = np.inf
    if vx != 0.0:
        next_i = (x0 + (ci + (vx > 0)) * cell - px) / vx
        delta_i = cell / abs(vx)
    if vy != 0.0:
        next_j = (y0 + (cj + (vy > 0)) * cell - py) / vy
        delta_j = cell / abs(vy)
    while True:
        if outside:
            lo, hi = 0, ax.shape[0]
        else:
            c = ci * ny + cj
            lo, hi = starts[c], starts[c + 1]
        for q in range(lo, hi):
            e = q if outside else cell_edges[q]
            wx = ax[e] - px
            wy = ay[e] - py
            denom = vx * dy[e] - vy * dx[e]
            u = wx * vy - wy * vx
            inv = 1.0 / denom
            t = (wx * dy[e] - wy * dx[e]) * inv
            u = u * inv
            if t >= 0.0 and u >= -VERTEX_SLACK and u <= 1.0 + VERTEX_SLACK and t < best:
                best = t
        # Every hit nearer than where the ray leaves this cell lies in a cell
        # already searched.
        if outside or best <= min(next_i, next_j):
            break
        if next_i < next_j:
            ci += step_i
            next_i += delta_i
        else:
            cj += step_j
            next_j += delta_j
        if not (0 <= ci < nx and 0 <= cj < ny):
            break
    return best + 0.0


@compiled
def grid_cast(
    grid: tuple[FloatArray, FloatArray, FloatArray, FloatArray, IntArray, IntArray],
    frame: tuple[float, float, float, int, int],
    ox: FloatArray,
    oy: FloatArray,
    ux: FloatArray,
    uy: FloatArray,
    out: FloatArray,
) -> None:
    """``out[r, k]``: :func:`grid_walk` of the ray from ``(ox[r], oy[r])`` along
    ``(ux[r, k], uy[r, k])``."""
    for r in range(ox.shape[0]):
        for k in range(ux.shape[1]):
            out[r, k] = grid_walk(grid, frame, ox[r], oy[r], ux[r, k], uy[r, k])


@compiled
def _grid_three_rays(
    grid: tuple[FloatArray, FloatArray, FloatArray, FloatArray, IntArray, IntArray],
    frame: tuple[float, float, float, int, int],
    px: float,
    py: float,
    heading: float,
    cap: float,
    out: FloatArray,
) -> None:
    """``out[0:3]``: the forward, left and right rays through one grid, capped."""
    c, s = math.cos(heading), math.sin(heading)
    for k, (vx, vy) in enumerate(((c, s), (-s, c), (s, -c))):
        d = grid_walk(grid, frame, px, py, vx, vy)
        out[k] = d if d < cap else cap


@compiled
def grid_alignment_rays(
    grid1: tuple[FloatArray, FloatArray, FloatArray, FloatArray, IntArray, IntArray],
    frame1: tuple[float, float, float, int, int],
    grid2: tuple[FloatArray, FloatArray, FloatArray, FloatArray, IntArray, IntArray],
    frame2: tuple[float, float, float, int, int],
    pos1: FloatArray,
    heading1: FloatArray,
    pos2: FloatArray,
    heading2: FloatArray,
    cap: float,
    keep: BoolArray,
    out: FloatArray,
    alignment: FloatArray,
) -> None:
    """:func:`alignment_rays` through each environment's grid (an environment
    without one as a grid of no cells: every edge)."""
    some_kept = keep.shape[0] > 0
    for r in range(heading1.shape[0]):
        if not (some_kept and keep[r]):
            _grid_three_rays(grid1, frame1, pos1[r, 0], pos1[r, 1], heading1[r], cap, out[0, r])
            _grid_three_rays(grid2, frame2, pos2[r, 0], pos2[r, 1], heading2[r], cap, out[1, r])
        alignment[r] = _alignment(out, r)


@compiled
def _point_segment(
    px: float, py: float, sx: float, sy: float, tx: float, ty: float
) -> tuple[float, float]:
    """The offset from ``(px, py)`` to its closest point on the segment
    ``(sx, sy) -> (tx, ty)``: the projection's parameter clamped to [0, 1]
    (NaN stays NaN, as in ``np.clip``), 0 for a segment of zero length."""
    vx = tx - sx
    vy = ty - sy
    ll = vx * vx + vy * vy
    t = ((px - sx) * vx + (py - sy) * vy) / ll if ll > 0 else 0.0
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    return px - (sx + t * vx), py - (sy + t * vy)


@compiled
def _nearer(d: float, x: float, y: float, threshold: float) -> float:
    """``np.minimum(d, hypot(x, y))`` (NaN if either is), skipping the
    hypot, which costs as much as the rest of a pair, where ``x * x + y * y``
    exceeds ``threshold``: see :func:`segment_edge_distances`."""
    if x * x + y * y > threshold:
        return d
    h = math.hypot(x, y)
    if d != d or h != h:
        return d + h
    return h if h < d else d


@compiled
def segment_edge_distances(
    ax: FloatArray,
    ay: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    a: FloatArray,
    b: FloatArray,
    out: FloatArray,
) -> None:
    """``out[i, e]``: distance between the segment ``a[i] -> b[i]`` ``(n, 2)``
    and the edge ``e`` (starts ``(ax, ay)``, vectors ``(dx, dy)``): 0 where
    the two cross properly (parameters by division, both in [0, 1]), else the
    least ``hypot`` of the four endpoint-to-segment offsets.

    Only offsets whose squared length is within a millionth of the least one
    go through ``hypot``: a squared length (two rounded products and a sum)
    is within a few ulps of the exact one, and ``hypot`` within one ulp of
    the exact length, so an offset more than a millionth longer by its
    square has a strictly larger ``hypot`` and cannot be the minimum. Below
    1e-290 squares may underflow, and a NaN compares false; then every
    offset is taken.
    """
    for i in range(a.shape[0]):
        sx, sy = a[i, 0], a[i, 1]
        tx, ty = b[i, 0], b[i, 1]
        rx = tx - sx
        ry = ty - sy
        for e in range(ax.shape[0]):
            x0, y0 = ax[e], ay[e]
            wx = x0 - sx
            wy = y0 - sy
            denom = rx * dy[e] - ry * dx[e]
            t = (wx * dy[e] - wy * dx[e]) / denom
            s = (wx * ry - wy * rx) / denom
            if t >= 0 and t <= 1 and s >= 0 and s <= 1:
                out[i, e] = 0.0
                continue
            x1 = x0 + dx[e]
            y1 = y0 + dy[e]
            ux0, uy0 = _point_segment(sx, sy, x0, y0, x1, y1)
            ux1, uy1 = _point_segment(tx, ty, x0, y0, x1, y1)
            ux2, uy2 = _point_segment(x0, y0, sx, sy, tx, ty)
            ux3, uy3 = _point_segment(x1, y1, sx, sy, tx, ty)
            least = min(
                ux0 * ux0 + uy0 * uy0,
                ux1 * ux1 + uy1 * uy1,
                ux2 * ux2 + uy2 * uy2,
                ux3 * ux3 + uy3 * uy3,
            )
            threshold = least * (1.0 + 1e-6) if least >= 1e-290 else np.inf
            d = _nearer(np.inf, ux0, uy0, threshold)
            d = _nearer(d, ux1, uy1, threshold)
            d = _nearer(d, ux2, uy2, threshold)
            out[i, e] = _nearer(d, ux3, uy3, threshold)


@compiled
def _closest_offset(
    wx: float, wy: float, dx: float, dy: float, length_sq: float
) -> tuple[float, float]:
    """The one point-to-edge rule: the offset from an edge's closest point to
    a point ``(wx, wy)`` from the edge's start, for the edge vector ``(dx,
    dy)`` of squared length ``length_sq`` (the projection clamped to [0, 1]
    as ``np.clip`` does: -0.0 and NaN stay)."""
    proj = (wx * dx + wy * dy) / length_sq
    if proj < 0.0:
        proj = 0.0
    elif proj > 1.0:
        proj = 1.0
    return wx - proj * dx, wy - proj * dy


@compiled
def nearest_edges(
    ax: FloatArray,
    ay: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    length_sq: FloatArray,
    left_normal: FloatArray,
    points: FloatArray,
    search: bool,
    index: IntArray,
    distance: FloatArray,
    point: FloatArray,
    normal: FloatArray,
    outward: FloatArray,
) -> None:
    """The nearest edge of each point ``(n, 2)``: with ``search``, its index
    (the least squared distance over every edge, ties and NaN to the first,
    as ``np.argmin``) into ``index``, else the one given there; then its
    distance, closest point, normal on the point's side and the unit vector
    from the closest point (the normal for a point on the edge)."""
    for r in range(points.shape[0]):
        px, py = points[r, 0], points[r, 1]
        if search:
            best = np.inf
            found = 0
            for e in range(ax.shape[0]):
                rx, ry = _closest_offset(px - ax[e], py - ay[e], dx[e], dy[e], length_sq[e])
                d2 = rx * rx + ry * ry
                if d2 != d2:
                    found = e
                    break
                if d2 < best:
                    best = d2
                    found = e
            index[r] = found
        e = index[r]
        wx = px - ax[e]
        wy = py - ay[e]
        rx, ry = _closest_offset(wx, wy, dx[e], dy[e], length_sq[e])
        dist = math.sqrt(rx * rx + ry * ry)
        cx = px - rx
        cy = py - ry
        nx, ny = left_normal[e, 0], left_normal[e, 1]
        if wx * nx + wy * ny < 0.0:
            nx, ny = -nx, -ny
        distance[r] = dist
        point[r, 0], point[r, 1] = cx, cy
        normal[r, 0], normal[r, 1] = nx, ny
        if dist > 0.0:
            outward[r, 0], outward[r, 1] = (px - cx) / dist, (py - cy) / dist
        else:
            outward[r, 0], outward[r, 1] = nx, ny


@compiled
def in_free_space(
    ax: FloatArray,
    ay: FloatArray,
    by: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    points: FloatArray,
    out: BoolArray,
) -> None:
    """``out[r]``: whether the ray to +x from ``points[r]`` crosses an odd
    number of the edges (each straddling the point's height, crossed at
    ``ax + (py - ay) * dx / dy``)."""
    for r in range(points.shape[0]):
        px, py = points[r, 0], points[r, 1]
        crossings = 0
        for e in range(ax.shape[0]):
            if (ay[e] > py) != (by[e] > py) and px < ax[e] + (py - ay[e]) * dx[e] / dy[e]:
                crossings += 1
        out[r] = crossings % 2 == 1


@compiled
def segments_cross(
    ax: FloatArray,
    ay: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    starts: FloatArray,
    ends: FloatArray,
    out: BoolArray,
) -> None:
    """``out[i]``: whether the segment ``starts[i] -> ends[i]`` meets an edge
    (its parameter in [0, 1], the edge's with the vertex slack; parameters by
    division, parallel edges never)."""
    slack = VERTEX_SLACK
    for i in range(starts.shape[0]):
        sx, sy = starts[i, 0], starts[i, 1]
        rx = ends[i, 0] - sx
        ry = ends[i, 1] - sy
        hit = False
        for e in range(ax.shape[0]):
            wx = ax[e] - sx
            wy = ay[e] - sy
            denom = rx * dy[e] - ry * dx[e]
            t = (wx * dy[e] - wy * dx[e]) / denom
            s = (wx * ry - wy * rx) / denom
            if t >= 0.0 and t <= 1.0 and s >= -slack and s <= 1.0 + slack:
                hit = True
                break
        out[i] = hit

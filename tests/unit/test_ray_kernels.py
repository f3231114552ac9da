"""The compiled brute-force kernels give, bit for bit, what the numpy code they
replaced gave.

That numpy code is kept here, and only here, as the reference: the alignment
rays broadcast over both environments' edges with NaN for a miss and ``fmin``
for the nearest hit, the ray cast over every edge with ``inf`` for a miss, and
the segment-to-edge distance from four ``np.hypot`` endpoint distances. They
are compared on the paper's environments and on small rooms whose rays run
along edges, on random inputs with the degenerate cases the engine meets:
users on edges and at vertices (hits at exactly zero, which must be +0.0),
rays along and across edges, a zero direction, segments of zero length,
segments that are edges, segments that cross edges, and points with -0.0
coordinates (the nearest edge's closest point keeps the sign numpy gave it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arc_rdw.core.geometry import (
    AlignmentRays,
    EdgeSet,
    FloatArray,
    edge_proximity,
    headings_to_vectors,
    in_free_space,
    nearest_edge,
    ray_distances,
    segment_edge_distances,
    segments_cross,
)
from arc_rdw.core.layouts import builtin_layout

_SLACK = 1e-12


def numpy_cast(edges: EdgeSet, origins: FloatArray, directions: FloatArray) -> FloatArray:
    """The numpy ray cast over every edge, as it was."""
    ox, oy = origins[:, 0, None, None], origins[:, 1, None, None]
    ux, uy = directions[:, :, 0, None], directions[:, :, 1, None]
    wx = edges.ax - ox
    wy = edges.ay - oy
    denom = ux * edges.dy
    denom -= uy * edges.dx
    s = wx * uy
    s -= wy * ux
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        np.reciprocal(denom, out=denom)
        t_num = wx * edges.dy
        t_num -= wy * edges.dx
        t = t_num * denom
        s *= denom
    hit = (t >= 0.0) & (s >= -_SLACK) & (s <= 1.0 + _SLACK)
    np.copyto(t, np.inf, where=~hit)
    out = np.asarray(t.min(axis=-1, initial=np.inf), dtype=np.float64)
    out += 0.0
    return out


def numpy_alignment(
    first: EdgeSet,
    second: EdgeSet,
    pos1: FloatArray,
    heading1: FloatArray,
    pos2: FloatArray,
    heading2: FloatArray,
    cap: float,
) -> tuple[FloatArray, FloatArray]:
    """The numpy six-ray cast, edge-major over both environments at once, as it was."""
    b = heading1.shape[0]
    n_first = first.size
    sizes = np.array([first.size, second.size])
    edges = np.stack(
        [np.concatenate([getattr(first, f), getattr(second, f)]) for f in ("ax", "ay", "dx", "dy")]
    )[:, :, None]
    q = np.empty((5, 2, b))
    q[0:2, 0] = pos1.T
    q[0:2, 1] = pos2.T
    q[3, 0] = heading1
    q[3, 1] = heading2
    np.sin(q[3], out=q[2])
    np.cos(q[3], out=q[3])
    np.negative(q[2], out=q[4])
    ax, ay, dx, dy = edges
    qe = q.repeat(sizes, axis=1)
    wx = ax - qe[0]
    wy = ay - qe[1]
    ux, uy = qe[3:5], qe[2:4]
    denom = ux * dy
    denom -= uy * dx
    s = wx * uy
    s -= wy * ux
    t_num = wx * dy
    t_num -= wy * dx
    t = np.empty((3, *t_num.shape))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        np.reciprocal(denom, out=denom)
        np.multiply(t_num, denom, out=t[:2])
        s *= denom
        np.negative(t[1], out=t[2])
        on_edge = s >= -_SLACK
        on_edge &= s <= 1.0 + _SLACK
        hit = t >= 0.0
        hit[:2] &= on_edge
        hit[2] &= on_edge[1]
    t = np.where(hit, t, np.nan)
    rays = np.empty((2, 3, b))
    with np.errstate(invalid="ignore"):
        np.fmin.reduce(t[:, :n_first], axis=1, out=rays[0])
        np.fmin.reduce(t[:, n_first:], axis=1, out=rays[1])
    np.fmin(rays, cap, out=rays)
    rays += 0.0
    out = rays.transpose(0, 2, 1).copy()
    return out[0], out[1]


def numpy_segment_edge_distances(edges: EdgeSet, a: FloatArray, b: FloatArray) -> FloatArray:
    """The numpy segment-to-edge distances, as they were."""
    ex0, ey0 = edges.ax, edges.ay
    ex1, ey1 = edges.ax + edges.dx, edges.ay + edges.dy

    def point_seg(
        px: FloatArray,
        py: FloatArray,
        sx: FloatArray,
        sy: FloatArray,
        tx: FloatArray,
        ty: FloatArray,
    ) -> FloatArray:
        vx, vy = tx - sx, ty - sy
        ll = vx * vx + vy * vy
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(ll > 0, ((px - sx) * vx + (py - sy) * vy) / ll, 0.0)
        t = np.clip(t, 0.0, 1.0)
        return np.asarray(np.hypot(px - (sx + t * vx), py - (sy + t * vy)))

    ax, ay = a[:, 0, None], a[:, 1, None]
    bx, by = b[:, 0, None], b[:, 1, None]
    d = np.minimum.reduce(
        [
            point_seg(ax, ay, ex0, ey0, ex1, ey1),
            point_seg(bx, by, ex0, ey0, ex1, ey1),
            point_seg(ex0, ey0, ax, ay, bx, by),
            point_seg(ex1, ey1, ax, ay, bx, by),
        ]
    )
    rx, ry = bx - ax, by - ay
    wx, wy = ex0 - ax, ey0 - ay
    denom = rx * edges.dy - ry * edges.dx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * edges.dy - wy * edges.dx) / denom
        s = (wx * ry - wy * rx) / denom
    cross = (t >= 0) & (t <= 1) & (s >= 0) & (s <= 1)
    return np.asarray(np.where(cross, 0.0, d))


def same_bits(a: FloatArray, b: FloatArray) -> bool:
    """Equal as bit patterns (so -0.0 differs from +0.0, and NaN equals NaN)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and bool(np.array_equal(a.view(np.int64), b.view(np.int64)))


def edge_sets() -> dict[str, EdgeSet]:
    """The paper's environments, an axis-aligned room with a pillar (rays along
    its walls are parallel to four edges at once) and a room with inexact
    decimal vertices; all small enough to go without the spatial index."""
    sets = {}
    for name in ("paper-a", "paper-b", "paper-c"):
        layout = builtin_layout(name)
        sets[f"{name}/physical"] = layout.physical.edges
        sets[f"{name}/virtual"] = layout.virtual.edges
    sets["square-pillar"] = EdgeSet.from_rings(
        [[(-2, -2), (2, -2), (2, 2), (-2, 2)], [(0, 0), (0, 1), (1, 1), (1, 0)]]
    )
    sets["decimal"] = EdgeSet.from_rings([[(0.1, 0.1), (0.7, 0.1), (0.7, 0.3), (0.3, 0.9)]])
    for edges in sets.values():
        assert edges.grid is None
    return sets


EDGE_SETS = edge_sets()


def points_on(edges: EdgeSet, n: int, rng: np.random.Generator) -> FloatArray:
    """Random points around the edges, points on edges (their ends and middles
    among them) and vertices."""
    xs = np.concatenate([edges.ax, edges.bx])
    ys = np.concatenate([edges.ay, edges.by])
    free = np.stack(
        [rng.uniform(xs.min() - 1, xs.max() + 1, n), rng.uniform(ys.min() - 1, ys.max() + 1, n)],
        axis=1,
    )
    pick = rng.integers(0, edges.size, n)
    along = rng.choice([0.0, 0.5, 1.0, rng.uniform()], n)
    on_edges = np.stack(
        [edges.ax[pick] + along * edges.dx[pick], edges.ay[pick] + along * edges.dy[pick]], axis=1
    )
    vertices = np.stack([edges.ax[pick], edges.ay[pick]], axis=1)
    return np.concatenate([free, on_edges, vertices])


def headings_for(edges: EdgeSet, n: int, rng: np.random.Generator) -> FloatArray:
    """Random headings, the axes, and headings along and across edges."""
    pick = rng.integers(0, edges.size, n)
    along = np.arctan2(edges.dy[pick], edges.dx[pick])
    axes = rng.choice([0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi], n)
    return np.concatenate([rng.uniform(-4, 4, n), axes, along, along + math.pi / 2])[: 3 * n]


@pytest.mark.parametrize("name", list(EDGE_SETS))
@pytest.mark.parametrize("seed", [1, 2])
def test_alignment_rays_equal_the_numpy_six_ray_cast(name: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    first = EDGE_SETS[name]
    second = EDGE_SETS[list(EDGE_SETS)[seed]]
    pos1 = points_on(first, 100, rng)
    pos2 = points_on(second, 100, rng)
    h1 = headings_for(first, 100, rng)
    h2 = headings_for(second, 100, rng)
    rays = AlignmentRays(first, second)
    for cap in (4.0, 0.0, np.inf):
        got = rays.cast(pos1, h1, pos2, h2, cap)
        want = numpy_alignment(first, second, pos1, h1, pos2, h2, cap)
        assert same_bits(got[0], want[0])
        assert same_bits(got[1], want[1])
    # Hits at exactly zero (users on edges), and misses (users outside).
    assert (want[0] == 0.0).any()
    assert np.isinf(want[0]).any()
    # One user at a time (a headset) and non-contiguous inputs give the same rows.
    one = rays.cast(pos1[7:8], h1[7:8], pos2[7:8], h2[7:8], 4.0)
    assert same_bits(
        one[0], numpy_alignment(first, second, pos1[7:8], h1[7:8], pos2[7:8], h2[7:8], 4.0)[0]
    )
    wide = np.concatenate([pos1, h1[:, None]], axis=1)
    got = rays.cast(wide[:, :2], wide[:, 2], pos2, h2, 4.0)
    assert same_bits(got[0], numpy_alignment(first, second, pos1, h1, pos2, h2, 4.0)[0])


@pytest.mark.parametrize("name", list(EDGE_SETS))
def test_alignment_rays_through_a_grid_equal_the_numpy_six_ray_cast(name: str) -> None:
    """A large environment's rays go through its grid, each ray's direction
    from the compiled heading-to-direction loop; the same bits."""
    rng = np.random.default_rng(4)
    first = EDGE_SETS[name]
    second = EDGE_SETS[next(iter(EDGE_SETS))]
    pos1, pos2 = points_on(first, 100, rng), points_on(second, 100, rng)
    h1, h2 = headings_for(first, 100, rng), headings_for(second, 100, rng)
    rays = AlignmentRays(first.with_index(), second)
    for cap in (4.0, np.inf):
        got = rays.cast(pos1, h1, pos2, h2, cap)
        want = numpy_alignment(first, second, pos1, h1, pos2, h2, cap)
        assert same_bits(got[0], want[0])
        assert same_bits(got[1], want[1])


@pytest.mark.parametrize("indexed", [False, True])
def test_observing_keeps_the_rows_asked_and_sums_the_alignment_as_numpy(indexed: bool) -> None:
    """Users in a reset keep their last rays (the engine's observation); the
    alignment is numpy's row sum of the six absolute differences."""
    rng = np.random.default_rng(5)
    physical = EDGE_SETS["paper-c/physical"]
    first = physical.with_index() if indexed else physical
    second = EDGE_SETS["paper-c/virtual"]
    pos1, pos2 = points_on(first, 50, rng), points_on(second, 50, rng)
    h1, h2 = headings_for(first, 50, rng), headings_for(second, 50, rng)
    rays = AlignmentRays(first, second)
    n = len(h1)
    previous = (rng.uniform(0, 5, (n, 3)), rng.uniform(0, 5, (n, 3)))
    keep = rng.random(n) < 0.5
    phys, virt, alignment = rays.observe(pos1, h1, pos2, h2, 1e4, previous, keep)
    fresh = rays.cast(pos1, h1, pos2, h2, 1e4)
    assert same_bits(phys[keep], previous[0][keep])
    assert same_bits(virt[keep], previous[1][keep])
    assert same_bits(phys[~keep], fresh[0][~keep])
    assert same_bits(virt[~keep], fresh[1][~keep])
    assert same_bits(alignment, np.abs(phys - virt).sum(axis=1))
    with pytest.raises(ValueError, match="previous rays"):
        rays.observe(pos1, h1, pos2, h2, 1e4, (previous[0][1:], previous[1][1:]), keep)


def test_alignment_rays_with_an_empty_environment_are_the_cap() -> None:
    empty = EdgeSet.from_rings([])
    square = EDGE_SETS["square-pillar"]
    pos = np.zeros((3, 2)) - 1.0
    heading = np.array([0.0, 1.0, 2.0])
    phys, virt = AlignmentRays(square, empty).cast(pos, heading, pos, heading, 5.0)
    want = numpy_alignment(square, square, pos, heading, pos, heading, 5.0)[0]
    assert same_bits(phys, want)
    assert same_bits(virt, np.full((3, 3), 5.0))


@pytest.mark.parametrize("name", list(EDGE_SETS))
def test_ray_distances_equal_the_numpy_cast(name: str) -> None:
    rng = np.random.default_rng(3)
    edges = EDGE_SETS[name]
    origins = points_on(edges, 100, rng)
    headings = np.stack([headings_for(edges, 100, rng) for _ in range(4)], axis=1)
    directions = headings_to_vectors(headings)  # (n, 4, 2)
    directions[::7, 0] = 0.0  # a zero direction is parallel to everything
    got = ray_distances(edges, origins, directions)
    assert same_bits(got, numpy_cast(edges, origins, directions))
    # The resetter's candidate directions, broadcast (a view with stride 0).
    fan = np.broadcast_to(
        headings_to_vectors(np.arange(16.0) * (math.pi / 8)), (len(origins), 16, 2)
    )
    assert same_bits(ray_distances(edges, origins, fan), numpy_cast(edges, origins, fan))
    assert (got == 0.0).any()


def test_ray_distances_with_no_edges_are_inf() -> None:
    got = ray_distances(EdgeSet.from_rings([]), np.zeros((2, 2)), np.ones((2, 3, 2)))
    assert same_bits(got, np.full((2, 3), np.inf))


@pytest.mark.parametrize("name", list(EDGE_SETS))
def test_segment_edge_distances_equal_the_numpy_formula(name: str) -> None:
    rng = np.random.default_rng(4)
    edges = EDGE_SETS[name]
    a = points_on(edges, 60, rng)
    b = a + rng.uniform(-3, 3, a.shape)
    b[::5] = a[::5]  # segments of zero length
    k = rng.integers(0, edges.size, 20)
    # The edges themselves, backwards, and from a vertex along an edge.
    a = np.concatenate(
        [a, np.stack([edges.ax[k], edges.ay[k]], 1), np.stack([edges.bx[k], edges.by[k]], 1)]
    )
    b = np.concatenate(
        [b, np.stack([edges.bx[k], edges.by[k]], 1), np.stack([edges.ax[k], edges.ay[k]], 1)]
    )
    # Beside edges: parallel at a small offset (four near-equal distances) and
    # a hair away (squares that underflow).
    ends = np.stack([edges.bx[k], edges.by[k]], 1)
    starts = np.stack([edges.ax[k], edges.ay[k]], 1)
    normal = edges.left_normal[k]
    for offset in (1e-3, 1e-160, 1e-300):
        a = np.concatenate([a, starts + offset * normal])
        b = np.concatenate([b, ends + offset * normal])
    got = segment_edge_distances(edges, a, b)
    want = numpy_segment_edge_distances(edges, a, b)
    assert same_bits(got, want)
    assert (want == 0.0).any()
    # The path generator's case: every segment from one point (a broadcast view).
    starts = np.broadcast_to(a[0], b.shape)
    assert same_bits(
        segment_edge_distances(edges, starts, b), numpy_segment_edge_distances(edges, starts, b)
    )


def numpy_nearest_edge(edges: EdgeSet, points: FloatArray) -> tuple[FloatArray, ...]:
    """The numpy nearest edge over every edge, as it was: index, distance,
    closest point, normal and outward vector."""
    px, py = points[:, 0, None], points[:, 1, None]
    wx, wy = px - edges.ax, py - edges.ay
    proj = np.clip((wx * edges.dx + wy * edges.dy) / edges.length_sq, 0.0, 1.0)
    rx, ry = wx - proj * edges.dx, wy - proj * edges.dy
    idx = np.argmin(rx * rx + ry * ry, axis=1)
    wx = points[:, 0] - edges.ax[idx]
    wy = points[:, 1] - edges.ay[idx]
    dx, dy = edges.dx[idx], edges.dy[idx]
    proj = np.clip((wx * dx + wy * dy) / edges.length_sq[idx], 0.0, 1.0)
    rx = wx - proj * dx
    ry = wy - proj * dy
    dist = np.sqrt(rx * rx + ry * ry)
    closest = points - np.stack([rx, ry], axis=1)
    normal = edges.left_normal[idx]
    side = wx * normal[:, 0] + wy * normal[:, 1]
    normal = np.where((side < 0.0)[:, None], -normal, normal)
    offset = points - closest
    with np.errstate(divide="ignore", invalid="ignore"):
        outward = np.where((dist > 0.0)[:, None], offset / dist[:, None], normal)
    return idx, dist, closest, normal, outward


@pytest.mark.parametrize("name", list(EDGE_SETS))
def test_nearest_edge_equals_the_numpy_formula(name: str) -> None:
    rng = np.random.default_rng(5)
    edges = EDGE_SETS[name]
    points = points_on(edges, 100, rng)
    points[::9] *= -1.0  # some coordinates -0.0
    points[::11, 0] = -0.0
    got = nearest_edge(edges, points)
    want = numpy_nearest_edge(edges, points)
    assert np.array_equal(got.index, want[0])
    for field, value in zip(("distance", "point", "normal", "outward"), want[1:], strict=True):
        assert same_bits(getattr(got, field), value), field
    assert (want[1] == 0.0).any()
    # The nearest distance alone, at a headset's batch of one and for all.
    assert same_bits(edge_proximity(edges, points).nearest, want[1])
    assert same_bits(edge_proximity(edges, points[3:4]).nearest, want[1][3:4])
    assert same_bits(edge_proximity(edges, points).distance.min(axis=1), want[1])


def numpy_in_free_space(edges: EdgeSet, points: FloatArray) -> FloatArray:
    """The numpy crossing parity, as it was."""
    px, py = points[:, 0, None], points[:, 1, None]
    straddles = (edges.ay > py) != (edges.by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = edges.ax + (py - edges.ay) * edges.dx / edges.dy
    crossings = np.count_nonzero(straddles & (px < x_cross), axis=1)
    return np.asarray(crossings % 2 == 1)


def numpy_segments_cross(edges: EdgeSet, starts: FloatArray, ends: FloatArray) -> FloatArray:
    """The numpy segment crossing test, as it was."""
    rx = (ends[:, 0] - starts[:, 0])[:, None]
    ry = (ends[:, 1] - starts[:, 1])[:, None]
    wx = edges.ax - starts[:, 0, None]
    wy = edges.ay - starts[:, 1, None]
    denom = rx * edges.dy - ry * edges.dx
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = (wx * edges.dy - wy * edges.dx) / denom
        s = (wx * ry - wy * rx) / denom
    hit = (t >= 0.0) & (t <= 1.0) & (s >= -_SLACK) & (s <= 1.0 + _SLACK)
    return np.asarray(hit.any(axis=1))


@pytest.mark.parametrize("name", list(EDGE_SETS))
def test_free_space_and_crossings_equal_the_numpy_formulas(name: str) -> None:
    rng = np.random.default_rng(6)
    edges = EDGE_SETS[name]
    points = points_on(edges, 150, rng)  # on edges and at every vertex's height too
    got = in_free_space(edges, points)
    assert np.array_equal(got, numpy_in_free_space(edges, points))
    assert got.any()
    assert not got.all()
    ends = points + rng.uniform(-2, 2, points.shape)
    ends[::6] = points[::6]  # segments of zero length
    k = rng.integers(0, edges.size, 30)
    # Along edges (parallel), and ending exactly on a vertex.
    vertices = np.stack([edges.ax[k], edges.ay[k]], 1)
    starts = np.concatenate([points, vertices, ends[:30]])
    ends = np.concatenate([ends, np.stack([edges.bx[k], edges.by[k]], 1), vertices])
    got = segments_cross(edges, starts, ends)
    assert np.array_equal(got, numpy_segments_cross(edges, starts, ends))
    assert got.any()
    assert not got.all()

"""Vectorized floor-plane geometry over precomputed edge arrays.

Everything here is batch-first and pure: points are ``(B, 2)``, directions
``(B, K, 2)``, per-user results ``(B,)`` or ``(B, K)``. One call serves one
headset (``B == 1``) or hundreds of simulated users. Shapely is used to
*prepare* environments (see :mod:`arc_rdw.core.layouts`), never here, because the
per-frame path must not allocate Python objects per edge.

Conventions: metres, radians, headings counter-clockwise from +x. A ray that
hits nothing returns ``inf``.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

from arc_rdw.core.edge_grid import MIN_EDGES, EdgeGrid, WalkEdges, WalkFrame, every_edge

__all__ = [
    "AlignmentRays",
    "EdgeProximity",
    "EdgeSet",
    "NearestEdge",
    "edge_proximity",
    "headings_to_vectors",
    "in_free_space",
    "last_segment_through",
    "nearest_edge",
    "ray_distances",
    "segment_edge_distances",
    "segments_cross",
    "wrap_angle",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

_TWO_PI = 2.0 * np.pi
_PI_ARRAY = np.array(np.pi)
_TWO_PI_ARRAY = np.array(_TWO_PI)


@dataclass(frozen=True, slots=True, eq=False)
class EdgeSet:
    """The straight edges of one environment, as flat arrays.

    Built once per environment. ``ax, ay`` are edge starts, ``bx, by`` edge
    ends and ``dx, dy`` edge vectors (end minus start), each of shape ``(E,)``;
    the other fields are derived once so that queries do not recompute them
    every frame. The ends are stored rather than recomputed as ``a + d``
    because in floating point ``a + (b - a)`` need not equal ``b``, and the
    parity test of :func:`in_free_space` needs neighbouring edges to agree
    exactly on their shared vertex.

    A set of at least :data:`~arc_rdw.core.edge_grid.MIN_EDGES` edges also
    builds an :class:`~arc_rdw.core.edge_grid.EdgeGrid` (``indexed`` overrides
    that), through which the ray casts and nearest-edge queries here test
    only nearby edges, with the same results.
    """

    ax: FloatArray
    ay: FloatArray
    bx: FloatArray
    by: FloatArray
    dx: FloatArray
    dy: FloatArray
    length_sq: FloatArray
    #: Unit normals to the left of each edge direction, ``(E, 2)``.
    left_normal: FloatArray
    #: Edge starts and edge vectors as ``(2, E, 1)`` (x row, y row), for
    #: queries that treat both coordinates in one operation.
    start_xy: FloatArray = field(init=False, repr=False)
    along_xy: FloatArray = field(init=False, repr=False)
    #: Whether to build the spatial index: ``None`` when the set is large
    #: enough, ``True`` always, ``False`` never.
    indexed: bool | None = None
    #: The spatial index, or ``None`` for a small set (every query tests every edge).
    grid: EdgeGrid | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_xy", np.stack([self.ax, self.ay])[:, :, None])
        object.__setattr__(self, "along_xy", np.stack([self.dx, self.dy])[:, :, None])
        grid = None
        if self.size and (self.indexed or (self.indexed is None and self.size >= MIN_EDGES)):
            grid = EdgeGrid.build(
                self.ax, self.ay, self.bx, self.by, self.dx, self.dy, self.length_sq
            )
        object.__setattr__(self, "grid", grid)

    def brute_force(self) -> EdgeSet:
        """The same edges without the spatial index (the reference its results must equal)."""
        return replace(self, indexed=False)

    def with_index(self) -> EdgeSet:
        """The same edges with the spatial index, however few they are."""
        return replace(self, indexed=True)

    @classmethod
    def from_rings(cls, rings: Sequence[FloatArray | Sequence[Sequence[float]]]) -> EdgeSet:
        """Build from closed rings of vertices (the closing edge is implied).

        >>> EdgeSet.from_rings([[(0, 0), (1, 0), (1, 1)]]).size
        3
        """
        starts: list[FloatArray] = []
        ends: list[FloatArray] = []
        for ring in rings:
            pts = np.asarray(ring, dtype=np.float64).reshape(-1, 2)
            if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
                pts = pts[:-1]
            starts.append(pts)
            ends.append(np.roll(pts, -1, axis=0))
        a = np.concatenate(starts) if starts else np.zeros((0, 2))
        b = np.concatenate(ends) if ends else np.zeros((0, 2))
        keep = np.any(a != b, axis=1)
        return cls._build(a[keep], b[keep])

    @classmethod
    def _build(cls, a: FloatArray, b: FloatArray) -> EdgeSet:
        d = b - a
        length_sq = np.einsum("ij,ij->i", d, d)
        length = np.sqrt(length_sq)
        left = np.stack([-d[:, 1] / length, d[:, 0] / length], axis=1)
        return cls(
            ax=np.ascontiguousarray(a[:, 0]),
            ay=np.ascontiguousarray(a[:, 1]),
            bx=np.ascontiguousarray(b[:, 0]),
            by=np.ascontiguousarray(b[:, 1]),
            dx=np.ascontiguousarray(d[:, 0]),
            dy=np.ascontiguousarray(d[:, 1]),
            length_sq=length_sq,
            left_normal=left,
        )

    @classmethod
    def from_segments(cls, starts: FloatArray, ends: FloatArray) -> EdgeSet:
        """Build from ``(E, 2)`` segment starts and ends, kept in that order
        (callers index edges by position, so none is dropped; none may be empty)."""
        return cls._build(np.asarray(starts, dtype=np.float64), np.asarray(ends, dtype=np.float64))

    @property
    def size(self) -> int:
        """Number of edges."""
        return int(self.ax.shape[0])

    def segments(self) -> FloatArray:
        """Edges as ``(E, 2, 2)`` start/end pairs (for plots and tests, not hot paths)."""
        a = np.stack([self.ax, self.ay], axis=1)
        d = np.stack([self.dx, self.dy], axis=1)
        return np.stack([a, a + d], axis=1)


@dataclass(frozen=True, slots=True)
class NearestEdge:
    """Result of :func:`nearest_edge` for a batch of points.

    ``normal`` is the unit normal of the nearest edge's *line*, on the side of
    the query point (the reset rule of the paper needs the face normal, not the
    direction to a vertex).
    """

    distance: FloatArray  # (B,)
    index: IntArray  # (B,)
    point: FloatArray  # (B, 2) closest point on the edge
    normal: FloatArray  # (B, 2)
    #: Unit vector from the closest point to the query point: the gradient of
    #: the distance field. Equal to ``normal`` when the closest point is inside
    #: an edge; at a convex vertex it bisects the two edges' normals, which is
    #: what "walking toward the obstacle" must be measured against there.
    #: Falls back to ``normal`` for a point exactly on an edge.
    outward: FloatArray  # (B, 2)


def wrap_angle(angle: FloatArray | float) -> FloatArray:
    """Wrap angles to ``[-pi, pi)``.

    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    """
    if type(angle) is np.ndarray and angle.ndim and angle.dtype == np.float64:
        # The per-frame case: the same three operations, in place on one
        # temporary, with the constants as float64 arrays (a Python float
        # operand costs a conversion per call).
        out: FloatArray = angle + _PI_ARRAY
        np.remainder(out, _TWO_PI_ARRAY, out=out)
        out -= _PI_ARRAY
        return out
    return np.asarray((np.asarray(angle) + np.pi) % _TWO_PI - np.pi, dtype=np.float64)


def headings_to_vectors(headings: FloatArray) -> FloatArray:
    """Unit vectors ``(..., 2)`` for headings ``(...)`` in radians."""
    h = np.asarray(headings, dtype=np.float64)
    return np.stack([np.cos(h), np.sin(h)], axis=-1)


def ray_distances(edges: EdgeSet, origins: FloatArray, directions: FloatArray) -> FloatArray:
    """Distance along each ray to the first edge it hits.

    Parameters
    ----------
    edges : EdgeSet
    origins : (B, 2) array
        Ray origins, one per user.
    directions : (B, K, 2) array
        Unit ray directions, ``K`` per user.

    Returns
    -------
    (B, K) array
        Distances; ``inf`` where a ray hits nothing, and a zero distance is
        +0.0. Edges parallel to a ray are ignored: in a closed ring the ray
        still meets the neighbouring edge at the shared vertex. Through the
        grid where the set has one (a compiled walk through its cells), else
        testing every edge (a compiled loop): the same rule either way.

    Examples
    --------
    >>> square = EdgeSet.from_rings([[(-1, -1), (1, -1), (1, 1), (-1, 1)]])
    >>> ray_distances(square, np.zeros((1, 2)), np.array([[[1.0, 0.0], [0.0, -1.0]]]))
    array([[1., 1.]])
    """
    grid = edges.grid
    if grid is not None:
        return grid.cast(origins[:, 0], origins[:, 1], directions[:, :, 0], directions[:, :, 1])
    out = np.empty(directions.shape[:2])
    _kernels().first_hits(edges.ax, edges.ay, edges.dx, edges.dy, origins, directions, out)
    return out


@functools.cache
def _kernels() -> ModuleType:
    """:mod:`arc_rdw.core.ray_kernels`, imported on first use: importing it
    imports numba (about half a second), which importing the core does not."""
    from arc_rdw.core import ray_kernels

    return ray_kernels


def _walk_arrays(edges: EdgeSet) -> tuple[WalkEdges, WalkFrame]:
    """``edges`` as a compiled grid walk takes them (all of them, without a grid)."""
    if edges.grid is not None:
        return edges.grid.walk_arrays()
    return every_edge(edges.ax, edges.ay, edges.dx, edges.dy)


#: "No row keeps its previous rays", for the compiled cast.
_NONE_KEPT = np.zeros(0, dtype=bool)


class AlignmentRays:
    """The six alignment rays of a frame as one computation.

    Forward, left (+90 deg) and right (-90 deg) of a heading, cast in two
    environments at once (the physical one from the physical pose, the
    virtual one from the virtual pose): the distances of
    :func:`ray_distances` with those three directions in each, by the same
    arithmetic (a zero distance is +0.0), capped. For layouts without a
    spatial index one compiled call casts all six for every user (the right
    ray lies on the left ray's line, so one line intersection serves both:
    its parameter is the left one's negation, exactly); at a headset's batch
    of one, a call's fixed cost is most of a frame, so there is only one.

    >>> square = EdgeSet.from_rings([[(-1, -1), (1, -1), (1, 1), (-1, 1)]])
    >>> phys, virt = AlignmentRays(square, square).cast(
    ...     np.array([[0.25, 0.5]]), np.array([0.0]), np.zeros((1, 2)), np.array([np.pi / 2])
    ... )
    >>> phys.tolist(), virt.tolist()
    ([[0.75, 0.5, 1.5]], [[1.0, 1.0, 1.0]])
    """

    __slots__ = ("_edges", "_first", "_kernel", "_second", "_walks")

    def __init__(self, first: EdgeSet, second: EdgeSet) -> None:
        self._first, self._second = first, second
        # ax, ay, dx, dy of both edge sets, a row each: (4, E).
        fields = ("ax", "ay", "dx", "dy")
        self._edges = np.stack(
            [np.concatenate([getattr(first, f), getattr(second, f)]) for f in fields]
        )
        self._kernel = _kernels().alignment_rays
        #: Where an environment has a grid, both as grid walks take them.
        self._walks = (
            None
            if first.grid is None and second.grid is None
            else (_walk_arrays(first), _walk_arrays(second))
        )

    def cast(
        self,
        pos1: FloatArray,
        heading1: FloatArray,
        pos2: FloatArray,
        heading2: FloatArray,
        cap: float = np.inf,
    ) -> tuple[FloatArray, FloatArray]:
        """``(B, 3)`` distances forward, left and right in the first and the
        second environment, each capped at ``cap``; ``inf`` where a ray hits nothing."""
        phys, virt, _ = self.observe(pos1, heading1, pos2, heading2, cap)
        return phys, virt

    def observe(
        self,
        pos1: FloatArray,
        heading1: FloatArray,
        pos2: FloatArray,
        heading2: FloatArray,
        cap: float,
        previous: tuple[FloatArray, FloatArray] | None = None,
        keep: BoolArray | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`cast`, except that the rows ``keep`` are not cast and keep
        their ``previous`` rays; and the alignment of every row, the sum of
        its six rays' absolute differences: ``(B, 3)``, ``(B, 3)``, ``(B,)``."""
        b = heading1.shape[0]
        kept = keep is not None and previous is not None and bool(np.count_nonzero(keep))
        if kept and not (
            previous is not None
            and previous[0].shape == previous[1].shape == (b, 3)
            and keep is not None
            and keep.shape == (b,)
        ):
            # The compiled cast writes rows in place, unchecked.
            raise ValueError(f"previous rays and keep must be for the {b} users cast")
        if kept:
            assert keep is not None
            assert previous is not None
            out = np.stack(previous)  # environment, user, ray
        else:
            out = np.empty((2, b, 3))
            keep = _NONE_KEPT
        alignment = np.empty(b)
        if self._walks is not None:
            # Large environments: each through its index, by the same rule.
            (grid1, frame1), (grid2, frame2) = self._walks
            _kernels().grid_alignment_rays(
                grid1, frame1, grid2, frame2, pos1, heading1, pos2, heading2, cap, keep, out,
                alignment,
            )  # fmt: skip
            return out[0], out[1], alignment
        self._kernel(
            self._edges, self._first.size, pos1, heading1, pos2, heading2, cap, keep, out, alignment
        )
        return out[0], out[1], alignment


def nearest_edge(edges: EdgeSet, points: FloatArray) -> NearestEdge:
    """Nearest edge to each point, its distance, closest point and normal.

    Parameters
    ----------
    edges : EdgeSet
    points : (B, 2) array

    Returns
    -------
    NearestEdge
        Ties (a vertex shared by two edges) resolve to the lower edge index.

    Examples
    --------
    >>> square = EdgeSet.from_rings([[(-1, -1), (1, -1), (1, 1), (-1, 1)]])
    >>> ne = nearest_edge(square, np.array([[0.5, 0.0]]))
    >>> float(ne.distance[0]), ne.normal[0].tolist()
    (0.5, [-1.0, 0.0])
    """
    n = points.shape[0]
    grid = edges.grid
    if grid is None:
        if edges.size == 0:
            raise ValueError("no edges to be nearest to")
        index = np.empty(n, dtype=np.intp)
    else:
        index, _ = grid.nearest(points[:, 0], points[:, 1])
    # Every edge's squared distance where there is no grid, then the chosen
    # edge's terms by the same operations (a compiled loop over the points).
    distance, point, normal, outward = (
        np.empty(n),
        np.empty((n, 2)),
        np.empty((n, 2)),
        np.empty((n, 2)),
    )
    _kernels().nearest_edges(
        edges.ax,
        edges.ay,
        edges.dx,
        edges.dy,
        edges.length_sq,
        edges.left_normal,
        points,
        grid is None,
        index,
        distance,
        point,
        normal,
        outward,
    )
    return NearestEdge(distance=distance, index=index, point=point, normal=normal, outward=outward)


class EdgeProximity:
    """Distance to, and side of, *every* edge for a batch of points.

    The reset rule needs more than the single nearest edge: at a convex
    corner two edges tie, and in a room corner two walls are both within the
    trigger distance. ``side[b, e]`` is +1 where point ``b`` lies on the left
    of edge ``e`` (its ``left_normal`` points at the point), else -1; the
    sides and normals are built only on demand (:attr:`side`,
    :meth:`normals`), since most frames need just the distances. So are the
    distances to every edge: most frames need only :attr:`nearest`, which an
    indexed edge set answers from nearby edges alone.
    """

    __slots__ = ("_distance", "_nearest", "_offset", "edges", "points")

    def __init__(self, edges: EdgeSet, points: FloatArray) -> None:
        self.edges = edges
        #: ``(B, 2)`` the query points (a copy: callers move theirs).
        self.points = np.array(points, dtype=np.float64)
        self._distance: FloatArray | None = None
        self._offset: FloatArray | None = None
        self._nearest: FloatArray | None = None

    def _compute(self) -> tuple[FloatArray, FloatArray]:
        if self._distance is None or self._offset is None:
            self._distance, self._offset = _proximity(self.edges, self.points)
        return self._distance, self._offset

    @property
    def distance(self) -> FloatArray:
        """``(B, E)`` distance from each point to each edge."""
        return self._compute()[0]

    def distances(self, rows: IntArray) -> FloatArray:
        """``(n, E)``: :attr:`distance` of the points ``rows`` only (the same
        values; only those rows are computed unless all already are)."""
        if self._distance is not None:
            return self._distance[rows]
        return _proximity(self.edges, self.points[rows])[0]

    @property
    def offset_x(self) -> FloatArray:
        """Point minus edge start, x, edge-major ``(E, B)``, from which ``side`` derives."""
        x: FloatArray = self._compute()[1][0]
        return x

    @property
    def offset_y(self) -> FloatArray:
        """Point minus edge start, y, edge-major ``(E, B)``."""
        y: FloatArray = self._compute()[1][1]
        return y

    @property
    def side(self) -> FloatArray:
        """``(B, E)``: +1 where the point is on the left of the edge (or on its line), else -1."""
        return self._sides(slice(None))

    def _sides(self, rows: BoolArray | IntArray | slice) -> FloatArray:
        n = self.edges.left_normal
        if self._offset is not None or isinstance(rows, slice):
            off_x, off_y = self.offset_x[:, rows], self.offset_y[:, rows]
        else:  # those rows' offsets alone, by the same subtraction
            off_x, off_y = self.points[rows].T[:, None, :] - self.edges.start_xy
        left = off_x * n[:, 0, None]
        left += off_y * n[:, 1, None]
        return np.where(left < 0.0, -1.0, 1.0).T

    @property
    def nearest(self) -> FloatArray:
        """``(B,)`` distance to the nearest edge."""
        if self._nearest is None:
            grid = self.edges.grid
            if self._distance is not None:
                self._nearest = np.asarray(self._distance.min(axis=1))
            elif grid is None:
                # The chosen edge's distance is the root of the least square,
                # which is the least root (sqrt is monotonic).
                self._nearest = nearest_edge(self.edges, self.points).distance
            else:
                # sqrt is monotonic, so the root of the least square is the least root.
                p = self.points
                _, d2 = grid.nearest(p[:, 0], p[:, 1])
                self._nearest = np.sqrt(d2)
        return self._nearest

    def facing(
        self, headings: FloatArray, rows: BoolArray | IntArray | slice = slice(None)
    ) -> FloatArray:
        """``(n, E)`` cosine between each heading and each edge's normal toward the
        point, for the points ``rows`` (``headings`` are theirs)."""
        n = self.edges.left_normal
        dots = n[:, 0, None] * np.cos(headings)  # (E, n), like edge_proximity
        dots += n[:, 1, None] * np.sin(headings)
        dots *= self._sides(rows).T
        return dots.T

    def normals(self, rows: BoolArray | IntArray | slice = slice(None)) -> FloatArray:
        """``(n, E, 2)`` edge line normals on each point's side, for ``rows``."""
        side = self._sides(rows)
        return np.asarray(self.edges.left_normal[None, :, :] * side[:, :, None])


def edge_proximity(edges: EdgeSet, points: FloatArray) -> EdgeProximity:
    """Distances ``(B, E)`` to every edge and which side of each edge each point is on.

    >>> square = EdgeSet.from_rings([[(-1, -1), (1, -1), (1, 1), (-1, 1)]])
    >>> ep = edge_proximity(square, np.array([[0.5, 0.0]]))
    >>> ep.distance.round(3).tolist(), ep.normals()[0, 1].tolist()
    ([[1.0, 0.5, 1.0, 1.5]], [-1.0, 0.0])
    """
    return EdgeProximity(edges, points)


def _proximity(edges: EdgeSet, points: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Distances ``(B, E)`` and point-minus-edge-start offsets ``(2, E, B)``."""
    # Computed edge-major, (E, B), and returned as (B, E) views: the per-frame
    # reductions over the edges (the nearest distance, ties) then run across
    # contiguous rows instead of along many short ones. x and y are stacked,
    # (2, E, B), and the dot products add the two halves.
    w = points.T[:, None, :] - edges.start_xy  # point minus edge start
    r = w * edges.along_xy
    proj = r[0] + r[1]
    proj /= edges.length_sq[:, None]
    np.maximum(proj, 0.0, out=proj)
    np.minimum(proj, 1.0, out=proj)
    np.multiply(proj, edges.along_xy, out=r)
    np.subtract(w, r, out=r)  # point minus closest point
    r *= r
    distance = np.add(r[0], r[1], out=proj)
    np.sqrt(distance, out=distance)
    return distance.T, w


def in_free_space(edges: EdgeSet, points: FloatArray) -> BoolArray:
    """Whether each point lies inside the environment's free space.

    Uses crossing parity over *all* rings at once: a prepared environment's
    rings are the free-space polygon's exterior and holes, so an odd number of
    crossings of a ray to +x means "inside the free space". Points exactly on
    an edge may go either way; callers that care keep a clearance.

    >>> square = EdgeSet.from_rings([[(-1, -1), (1, -1), (1, 1), (-1, 1)]])
    >>> in_free_space(square, np.array([[0.0, 0.0], [2.0, 0.0]])).tolist()
    [True, False]
    """
    out = np.empty(points.shape[0], dtype=np.bool_)
    _kernels().in_free_space(edges.ax, edges.ay, edges.by, edges.dx, edges.dy, points, out)
    return out


def segments_cross(edges: EdgeSet, starts: FloatArray, ends: FloatArray) -> BoolArray:
    """Whether the segment from ``starts[i]`` to ``ends[i]`` touches any edge.

    Parameters
    ----------
    starts, ends : (B, 2) arrays

    Returns
    -------
    (B,) bool array
        Collinear overlaps are not reported (a user sliding exactly along a
        wall is at distance zero from it, which the reset rule catches first).

    >>> square = EdgeSet.from_rings([[(-1, -1), (1, -1), (1, 1), (-1, 1)]])
    >>> segments_cross(square, np.zeros((2, 2)), np.array([[0.5, 0.0], [1.5, 0.0]])).tolist()
    [False, True]
    """
    out = np.empty(starts.shape[0], dtype=np.bool_)
    _kernels().segments_cross(edges.ax, edges.ay, edges.dx, edges.dy, starts, ends, out)
    return out


def segment_edge_distances(edges: EdgeSet, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance ``(n, E)`` between each segment ``a[i]-b[i]`` (``(n, 2)`` ends) and each edge:
    the least endpoint-to-segment distance of the four, or 0 where the two
    cross (a compiled loop over the pairs).

    >>> square = EdgeSet.from_rings([[(-1, -1), (1, -1), (1, 1), (-1, 1)]])
    >>> segment_edge_distances(square, np.array([[0.0, 0.0]]), np.array([[0.5, 0.0]])).tolist()
    [[1.0, 0.5, 1.0, 1.0]]
    """
    out = np.empty((a.shape[0], edges.size))
    _kernels().segment_edge_distances(edges.ax, edges.ay, edges.dx, edges.dy, a, b, out)
    return out


def last_segment_through(
    points: FloatArray, starts: FloatArray, ends: FloatArray, tolerance: float
) -> IntArray:
    """Index ``(n,)`` of the last segment ``starts[j] -> ends[j]`` (``(S, 2)``)
    passing within ``tolerance`` of each point ``(n, 2)``, or -1 where none does.

    Point-to-segment distances in blocks of points (``(block, S)`` at a time),
    so that matching thousands of edges against thousands of sides stays a few
    numpy operations rather than a Python loop over pairs.

    >>> points, ends = np.array([[0.5, 0.0], [0.5, 0.5]]), np.array([[1.0, 0.0], [1.0, 0.0]])
    >>> last_segment_through(points, np.zeros((2, 2)), ends, 1e-9).tolist()
    [1, -1]
    """
    sx, sy = starts[:, 0], starts[:, 1]
    vx, vy = ends[:, 0] - sx, ends[:, 1] - sy
    ll = vx * vx + vy * vy
    out = np.full(points.shape[0], -1, dtype=np.intp)
    s = starts.shape[0]
    block = max(1, 2_000_000 // max(s, 1))
    for i in range(0, points.shape[0], block):
        px = points[i : i + block, 0, None]
        py = points[i : i + block, 1, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.clip(np.where(ll > 0, ((px - sx) * vx + (py - sy) * vy) / ll, 0.0), 0.0, 1.0)
        near = np.hypot(px - (sx + t * vx), py - (sy + t * vy)) < tolerance
        last = s - 1 - np.argmax(near[:, ::-1], axis=1)
        out[i : i + block] = np.where(near.any(axis=1), last, -1)
    return out

"""A uniform grid over an environment's edges, for exact local queries.

Ray casts and nearest-edge queries test every edge of an environment; for a
layout of thousands of edges (a game level's outline, a scanned office) that
is most of a frame. The grid lets :mod:`arc_rdw.core.geometry` test only the
edges near a query and still give the brute-force answer, bit for bit: each
candidate's distance is computed by the same floating-point operations as the
brute-force numpy path, and a minimum does not depend on the order it is
taken in (ties between nearest edges go to the lower index, as there).

Each cell lists the edges whose bounding box meets it (widened by a millionth
of a cell, so that rounding in a point's cell is harmless). A ray walks the
cells it crosses, nearest first, and stops at the first cell whose far side
lies beyond its nearest hit so far: every nearer hit lies in a cell already
searched. A nearest-edge query searches the cells around the point's ring by
ring until the nearest edge so far lies within the rings searched. Queries
from outside the grid test every edge.

Both walks are loops over one query at a time, which numpy cannot vectorise,
so they are compiled with numba (compiled or loaded from its cache on first
use: layouts below :data:`MIN_EDGES` never build the grid, and go through the
brute-force kernels of :mod:`arc_rdw.core.ray_kernels` instead).

Why a uniform grid rather than a BVH: layouts are floor plans of roughly even
edge density, where cells of a few edges each make both walks short and the
structure is two flat arrays; a BVH was not built to compare. The grid has
about :data:`EDGES_PER_CELL` edges per cell and at most :data:`MAX_SIDE`
cells a side; ``bench/edges_curve.py`` measures it against every edge.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arc_rdw.core.compiled import compiled

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

__all__ = [
    "EDGES_PER_CELL",
    "MAX_SIDE",
    "MIN_EDGES",
    "VERTEX_SLACK",
    "EdgeGrid",
    "WalkEdges",
    "WalkFrame",
    "every_edge",
]

#: A grid's edges as a compiled walk takes them: ``ax, ay, dx, dy`` and the
#: compressed rows ``starts, cell_edges``.
WalkEdges = tuple[FloatArray, FloatArray, FloatArray, FloatArray, IntArray, IntArray]
#: A grid's frame: ``x0, y0, cell, nx, ny``.
WalkFrame = tuple[float, float, float, int, int]

#: Edge sets smaller than this are searched whole: the index is built, and
#: its walks compiled, only for larger ones.
MIN_EDGES = 128
#: Target mean number of edges per cell.
EDGES_PER_CELL = 2.0
#: The most cells along one side of the grid.
MAX_SIDE = 512
#: Relative slack on the edge parameter, so that a ray or segment through a
#: vertex hits one of the two edges that share it instead of slipping between
#: them (the grid's walk and ``arc_rdw.core.ray_kernels`` use this one).
VERTEX_SLACK = 1e-12
#: The distance a ring of cells answers for, in cells: a little under one, so
#: that rounding in the cell of a point near a cell's side is harmless.
_RADIUS_SHARE = 0.99


@dataclass(frozen=True, slots=True, eq=False)
class EdgeGrid:
    """Cells of side ``cell`` from ``(x0, y0)``, ``nx`` by ``ny`` (cell ``(i, j)``
    is ``i * ny + j``), and the edges each meets."""

    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    ax: FloatArray
    ay: FloatArray
    dx: FloatArray
    dy: FloatArray
    length_sq: FloatArray
    #: The edges each cell meets, as compressed rows: cell ``c``'s are
    #: ``cell_edges[starts[c]:starts[c + 1]]``, in ascending order.
    starts: IntArray
    cell_edges: IntArray

    @classmethod
    def build(
        cls,
        ax: FloatArray,
        ay: FloatArray,
        bx: FloatArray,
        by: FloatArray,
        dx: FloatArray,
        dy: FloatArray,
        length_sq: FloatArray,
    ) -> EdgeGrid:
        """The grid of the edges ``a -> b`` (``d = b - a``), each ``(E,)``, ``E > 0``."""
        n = int(ax.shape[0])
        lo_x, hi_x = np.minimum(ax, bx), np.maximum(ax, bx)
        lo_y, hi_y = np.minimum(ay, by), np.maximum(ay, by)
        x0, x1 = float(lo_x.min()), float(hi_x.max())
        y0, y1 = float(lo_y.min()), float(hi_y.max())
        width, height = max(x1 - x0, 1e-9), max(y1 - y0, 1e-9)
        cell = max(math.sqrt(width * height * EDGES_PER_CELL / n), max(width, height) / MAX_SIDE)
        # One spare cell on every side, so that points just outside the edges'
        # bounding box still get a cell of their own.
        x0 -= cell
        y0 -= cell
        nx = int(width // cell) + 3
        ny = int(height // cell) + 3
        margin = cell * 1e-6

        def cells(lo: FloatArray, origin: float, size: int) -> IntArray:
            return np.clip(np.floor((lo - origin) / cell), 0, size - 1).astype(np.intp)

        i0, i1 = cells(lo_x - margin, x0, nx), cells(hi_x + margin, x0, nx)
        j0, j1 = cells(lo_y - margin, y0, ny), cells(hi_y + margin, y0, ny)
        # Every (edge, cell) pair of each edge's block of cells, sorted by cell
        # and then edge.
        wj = j1 - j0 + 1
        per_edge = (i1 - i0 + 1) * wj
        edge = np.repeat(np.arange(n, dtype=np.intp), per_edge)
        local = np.arange(edge.shape[0], dtype=np.intp) - np.repeat(
            np.cumsum(per_edge) - per_edge, per_edge
        )
        flat = (i0[edge] + local // wj[edge]) * ny + j0[edge] + local % wj[edge]
        order = np.lexsort((edge, flat))
        counts = np.bincount(flat, minlength=nx * ny)
        return cls(
            x0=x0,
            y0=y0,
            cell=cell,
            nx=nx,
            ny=ny,
            ax=ax,
            ay=ay,
            dx=dx,
            dy=dy,
            length_sq=length_sq,
            starts=np.concatenate([[0], np.cumsum(counts)]).astype(np.intp),
            cell_edges=np.ascontiguousarray(edge[order]),
        )

    def nearest(self, px: FloatArray, py: FloatArray) -> tuple[IntArray, FloatArray]:
        """Index and squared distance ``(n,)`` of the nearest edge to each point
        ``(px, py)`` ``(n,)``, ties to the lower index."""
        index = np.empty(px.shape[0], dtype=np.intp)
        best = np.empty(px.shape[0])
        _nearest_search()(
            *self._arrays(),
            self.length_sq,
            self.starts,
            self.cell_edges,
            self.x0,
            self.y0,
            self.cell,
            self.nx,
            self.ny,
            np.ascontiguousarray(px, dtype=np.float64),
            np.ascontiguousarray(py, dtype=np.float64),
            index,
            best,
        )
        return index, best

    def cast(self, ox: FloatArray, oy: FloatArray, ux: FloatArray, uy: FloatArray) -> FloatArray:
        """First hits ``(n, K)`` of rays from ``(ox, oy)`` ``(n,)`` along ``(ux, uy)``
        ``(n, K)``; ``inf`` where a ray hits nothing, and a zero distance is +0.0
        (the walk is :func:`arc_rdw.core.ray_kernels.grid_walk`)."""
        from arc_rdw.core.ray_kernels import grid_cast

        out = np.empty(ux.shape)
        grid, frame = self.walk_arrays()
        grid_cast(
            grid,
            frame,
            np.ascontiguousarray(ox, dtype=np.float64),
            np.ascontiguousarray(oy, dtype=np.float64),
            np.ascontiguousarray(ux, dtype=np.float64),
            np.ascontiguousarray(uy, dtype=np.float64),
            out,
        )
        return out

    def walk_arrays(self) -> tuple[WalkEdges, WalkFrame]:
        """The edges and cells as a compiled walk takes them."""
        return (self.ax, self.ay, self.dx, self.dy, self.starts, self.cell_edges), (
            self.x0,
            self.y0,
            self.cell,
            self.nx,
            self.ny,
        )

    def _arrays(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        return self.ax, self.ay, self.dx, self.dy


@functools.cache
def _nearest_search() -> Callable[..., None]:
    """The compiled nearest-edge search, built on first use (see :func:`_traversal`)."""

    @compiled
    def search(
        ax: FloatArray,
        ay: FloatArray,
        dx: FloatArray,
        dy: FloatArray,
        length_sq: FloatArray,
        starts: IntArray,
        edges: IntArray,
        x0: float,
        y0: float,
        cell: float,
        nx: int,
        ny: int,
        px: FloatArray,
        py: FloatArray,
        index: IntArray,
        best_d2: FloatArray,
    ) -> None:
        share = _RADIUS_SHARE
        every = np.arange(ax.shape[0])
        for r in range(px.shape[0]):
            x, y = px[r], py[r]
            best = np.inf
            best_e = ax.shape[0]
            fi = np.floor((x - x0) / cell)
            fj = np.floor((y - y0) / cell)
            outside = not (0 <= fi < nx and 0 <= fj < ny)
            ci = 0 if outside else int(fi)
            cj = 0 if outside else int(fj)
            ring = 0
            while True:
                # The cells at Chebyshev distance ``ring`` from the point's
                # cell (or, from outside the grid, every edge at once).
                n_i = 1 if outside else 2 * ring + 1
                for a in range(n_i):
                    i = ci - ring + a
                    side = a == 0 or a == n_i - 1  # a whole row, else its two ends
                    for b in range(1 if outside else 2 * ring + 1 if side else 2):
                        if outside:
                            src, lo, hi = every, 0, ax.shape[0]
                        else:
                            j = cj - ring + b if side else (cj - ring if b == 0 else cj + ring)
                            if not (0 <= i < nx and 0 <= j < ny):
                                continue
                            c = i * ny + j
                            src, lo, hi = edges, starts[c], starts[c + 1]
                        for q in range(lo, hi):
                            e = src[q]
                            # The operations of ray_kernels._closest_offset, in its order.
                            wx = x - ax[e]
                            wy = y - ay[e]
                            proj = (wx * dx[e] + wy * dy[e]) / length_sq[e]
                            proj = min(max(proj, 0.0), 1.0)
                            rx = wx - proj * dx[e]
                            ry = wy - proj * dy[e]
                            d2 = rx * rx + ry * ry
                            if d2 < best or (d2 == best and e < best_e):
                                best, best_e = d2, e
                # Every edge within ``ring`` cells of the point has been tested.
                reach = share * ring * cell
                if outside or best <= reach * reach or ring > nx + ny:
                    break
                ring += 1
            index[r], best_d2[r] = best_e, best

    return search


def every_edge(
    ax: FloatArray, ay: FloatArray, dx: FloatArray, dy: FloatArray
) -> tuple[WalkEdges, WalkFrame]:
    """Edges without a grid as a walk takes them: a grid of no cells, from
    which every ray is outside and tests every edge."""
    none = np.zeros(1, dtype=np.intp)
    return (ax, ay, dx, dy, none, none), (0.0, 0.0, 1.0, 0, 0)

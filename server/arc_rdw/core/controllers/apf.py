"""APF: artificial potential field steering (Thomas et al. 2019).

The repulsive potential is ``sum 1 / distance`` over the physical boundary's
wall segments and over the obstacles, each obstacle counting once with its
distance to the nearest point of its outline (docs/specification.md, "APF",
as the author's simulator computes it; summing every obstacle edge instead
would weigh a square obstacle four times). The user is steered along the
negative gradient, ``sum (p - c) / d**3`` over the walls' and obstacles'
nearest points ``c``. Walking: always the strongest curvature (7.5 m radius)
toward the gradient, translation 0.86 when heading against it. Turning:
``toward_rotation`` when the head turns toward the gradient's side,
``away_rotation`` otherwise.

An obstacle flush with the wall is part of the wall's outline once the free
space is computed, so its exposed sides count as wall segments.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Polygon

from arc_rdw.core.controllers.arc import RADIUS_WHY, ROTATION_WHY, TRANSLATION_WHY
from arc_rdw.core.controllers.base import Controller, ControllerParams, Observation, Redirection
from arc_rdw.core.controllers.kernels import apf_force, apf_gains
from arc_rdw.core.controllers.params import ranged
from arc_rdw.core.geometry import BoolArray, EdgeSet, FloatArray, IntArray
from arc_rdw.core.layouts import Environment

__all__ = ["ApfController", "ApfParams", "RepulsionSources", "repulsive_force"]


@dataclass(frozen=True, slots=True)
class ApfParams(ControllerParams):
    """APF's constants, with Thomas et al.'s defaults."""

    #: Curvature radius, metres (always applied at this strength while walking).
    curvature_radius: float = ranged(7.5, 2.5, 100.0, RADIUS_WHY)
    #: Translation gain when heading against the gradient.
    against_translation: float = ranged(0.86, 0.5, 1.0, TRANSLATION_WHY)
    #: Rotation gain (physical/virtual) when turning toward the gradient's side.
    toward_rotation: float = ranged(1.24, 1.0, 2.0, ROTATION_WHY)
    #: Rotation gain when turning away from it.
    away_rotation: float = ranged(0.67, 0.5, 1.0, ROTATION_WHY)
    #: Distances are floored at this many metres so a user on a wall gets a
    #: finite, very large push instead of a division by zero.
    min_distance: float = ranged(
        0.01, 1e-6, 0.5, "metres; any floor below the body radius leaves the field unchanged"
    )


@dataclass(frozen=True, slots=True, eq=False)
class RepulsionSources:
    """The potential's sources: every wall edge on its own, obstacle edges by obstacle.

    Edges are stored source by source; ``starts`` are the first edge of each
    source. ``table`` is the edges as :func:`~arc_rdw.core.controllers.kernels.apf_force`
    reads them, ``(5, E)``: starts x and y, vectors x and y, squared lengths.
    """

    edges: EdgeSet
    starts: IntArray
    table: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        e = self.edges
        object.__setattr__(self, "table", np.stack([e.ax, e.ay, e.dx, e.dy, e.length_sq]))

    @classmethod
    def of(cls, env: Environment) -> RepulsionSources:
        polys = list(getattr(env.free, "geoms", [env.free]))
        rings: list[FloatArray] = []
        sizes: list[int] = []
        for poly in polys:
            assert isinstance(poly, Polygon)
            wall = np.asarray(poly.exterior.coords)[:-1]
            for i in range(len(wall)):
                rings.append(np.stack([wall[i], wall[(i + 1) % len(wall)]]))
                sizes.append(1)
            for hole in poly.interiors:
                ring = np.asarray(hole.coords)[:-1]
                rings.append(ring)
                sizes.append(len(ring))
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
        return cls(edges=_edges_in_order(rings), starts=starts)

    @property
    def count(self) -> int:
        """Number of sources."""
        return int(self.starts.shape[0])


def _edges_in_order(parts: list[FloatArray]) -> EdgeSet:
    """An EdgeSet whose edges follow ``parts``: a two-point part is one open
    segment, a longer one a closed ring."""
    starts, ends = [], []
    for pts in parts:
        if len(pts) == 2:
            starts.append(pts[:1])
            ends.append(pts[1:])
        else:
            starts.append(pts)
            ends.append(np.roll(pts, -1, axis=0))
    a, b = np.concatenate(starts), np.concatenate(ends)
    return EdgeSet.from_segments(a, b)


def repulsive_force(sources: RepulsionSources, points: FloatArray, floor: float) -> FloatArray:
    """Negative gradient of ``sum 1/d`` over the sources at ``points`` ``(B, 2)`` -> ``(B, 2)``.

    Each source acts through its nearest edge; edges tied at a shared vertex
    have the same nearest point, so they share the weight (the kernel,
    :func:`~arc_rdw.core.controllers.kernels.apf_force`, states the rule).
    """
    n = points.shape[0]
    force = np.empty((2, n))
    apf_force()(
        sources.table,
        sources.starts,
        floor,
        np.ascontiguousarray(points, dtype=np.float64),
        np.full((n, 2), np.nan),
        force[0],
        force[1],
    )
    return force.T


class ApfController(Controller):
    """APF for a batch of users."""

    name = "apf"
    default_resetter = "reset-to-center"
    row_state = ("_force_at", "_force_x", "_force_y")
    params: ApfParams

    def reset_rows(self, rows: BoolArray) -> None:
        if hasattr(self, "_sources"):
            return  # the sources depend on the layout only; the force cache stays valid
        self._sources = RepulsionSources.of(self.layout.physical)
        # The force is a function of the position alone, and most users do
        # not move on a given frame (turning, resetting): it is recomputed
        # for the rows whose position changed since it was last computed.
        self._force_at = np.full((self.batch, 2), np.nan)
        self._force_x = np.zeros(self.batch)
        self._force_y = np.zeros(self.batch)
        p = self.params
        # The constants in the order apf_gains reads them.
        self._k = np.array(
            [p.curvature_radius, p.against_translation, p.toward_rotation, p.away_rotation]
        )

    def plan(self, obs: Observation) -> Redirection:
        # Two compiled loops over the users (kernels.apf_force, apf_gains)
        # around numpy's arctan2, whose last bit the compiled one does not match.
        fx, fy = self._force_x, self._force_y
        apf_force()(
            self._sources.table,
            self._sources.starts,
            self.params.min_distance,
            obs.phys_pos,
            self._force_at,
            fx,
            fy,
        )
        out = np.empty((4, fx.shape[0]))
        apf_gains()(np.arctan2(fy, fx), obs.phys_heading, fx, fy, obs.first, self._k, out)
        return Redirection(
            translation=out[0],
            curvature=out[1],
            rotation_ccw=out[2],
            rotation_cw=out[3],
        )

"""Resetters: which physical heading a reset turns the user to.

The engine decides *when* a reset starts (the user within ``trigger_distance``
of a physical edge and heading toward it) and runs the turn; a resetter only
chooses the target heading for the rows that start one. Every reset turns
the long way round (``2*pi - |a|`` physically while the view turns 360 deg),
so the choice of direction is the engine's, not theirs.

Three resetters, any of which runs with any controller: ARC's (``arc``),
the modified reset-to-centre of Thomas et al. (``reset-to-center``, S2C's and
APF's default) and the 2:1 turn (``turn``: face back the way you came, the
common baseline). Each has a parameter set whose ``author`` reading is what
the author's simulator does.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import shapely
from shapely.geometry import Point

from arc_rdw.core.compiled import compiled
from arc_rdw.core.controllers import CONTROLLERS, check_reading
from arc_rdw.core.controllers.centre import free_centre
from arc_rdw.core.controllers.params import ParamSet, ParamValue, flag, ranged
from arc_rdw.core.geometry import (
    BoolArray,
    FloatArray,
    IntArray,
    headings_to_vectors,
    last_segment_through,
    ray_distances,
)
from arc_rdw.core.layouts import Layout
from arc_rdw.protocol.errors import ControllerError

#: A candidate must point away from the obstacle by more than rounding: the
#: candidates include the directions exactly parallel to axis-aligned walls,
#: whose dot product with the normal is ~1e-16 and must not count as "away".
_AWAY_EPSILON = 1e-6

__all__ = [
    "PAIR_SEPARATOR",
    "RESETTERS",
    "ArcResetParams",
    "ArcResetter",
    "CentreResetParams",
    "ResetParams",
    "ResetQuery",
    "ResetToCenter",
    "Resetter",
    "TurnResetter",
    "create_resetter",
    "last_in_order",
    "side_order",
    "split_pair",
]


@dataclass(frozen=True, slots=True)
class ResetParams(ParamSet):
    """Base of the resetters' parameter sets."""

    field_prefix: ClassVar[str] = "resetter.params"


@dataclass(frozen=True, slots=True)
class ArcResetParams(ResetParams):
    """ARC's reset."""

    #: Candidate directions, at fixed world angles ``i * 360 / candidates`` deg.
    candidates: int = ranged(
        20, 4, 360, "the paper's 20 (every 18 deg); 360 is every degree", integer=True
    )
    #: Prefer the directions with ``dP >= dV`` (the paper's rule).
    prefer_longer: bool = flag(True, "false: pure argmin of |dP - dV| (author)")
    #: Face away from every edge within the trigger distance (room corners)
    #: where possible, else from the nearest edge(s); false: away from the
    #: single nearest edge only.
    away_from_close: bool = flag(True, "false: away from the single nearest edge (author)")

    readings: ClassVar[Mapping[str, Mapping[str, ParamValue]]] = {
        "author": {"prefer_longer": False, "away_from_close": False}
    }


@dataclass(frozen=True, slots=True)
class CentreResetParams(ResetParams):
    """Modified reset-to-centre."""

    #: The author's rule: the nearest object decides; a wall side always faces
    #: the centre; an obstacle faces it unless a corridor of ``corridor_width``
    #: toward it crosses the obstacle, else turns nearly parallel to its nearest side.
    author_rule: bool = flag(False, "true: the author's blocked-corridor rule (author)")
    #: Width (metres) of the corridor toward the centre the author's rule tests.
    corridor_width: float = ranged(1.0, 0.0, 4.0, "metres; the author's 2 x 0.5 (a body's width)")
    #: How far along the obstacle side the author's rule looks, metres.
    side_step: float = ranged(1.0, 0.1, 5.0, "metres; the author's 1")
    #: How far off the side that point is pushed, metres (0.1 is 5.7 deg off parallel).
    nudge: float = ranged(0.1, 0.0, 1.0, "metres; the author's 0.1")
    #: Aim at a point in free space when the centroid is not.
    aim_at_free_space: bool = flag(True, "false: always the boundary's centroid (author)")

    readings: ClassVar[Mapping[str, Mapping[str, ParamValue]]] = {
        "author": {"author_rule": True, "aim_at_free_space": False}
    }


@dataclass(frozen=True, slots=True)
class TurnParams(ResetParams):
    """The 2:1 turn has no parameters."""


@dataclass(frozen=True, slots=True)
class ResetQuery:
    """The state of the ``n`` users that start a reset this frame.

    ``normals`` are every physical edge's line normal on the user's side and
    ``distance`` the distance to it; ``tied`` marks the nearest edge(s) (two at
    a convex corner), ``close`` every edge within the trigger distance (both
    walls in a room corner).

    The normal of the obstacle just hit is the nearest edge's normal, or at a
    corner the bisector of the tied edges' normals (their sum, normalised).
    A direction faces away from the obstacle if its dot product with every
    normal of the edges within the trigger distance exceeds
    :data:`_AWAY_EPSILON`, where some candidate manages that (so a reset in
    a room corner does not face the other wall and re-trigger at once), else
    with every tied edge's.
    """

    phys_pos: FloatArray  # (n, 2)
    phys_heading: FloatArray  # (n,)
    virt_pos: FloatArray  # (n, 2)
    virt_heading: FloatArray  # (n,)
    normals: FloatArray  # (n, E, 2)
    distance: FloatArray  # (n, E)
    tied: BoolArray  # (n, E)
    close: BoolArray  # (n, E)


def side_order(layout: Layout) -> IntArray:
    """``(E,)`` rank of each physical edge in the layout document's own order:
    the boundary's sides first, then each obstacle's, each in vertex order.

    The author's simulator breaks a tie between equally near sides (at a
    vertex) in favour of the side later in its polygon's vertex order; this is
    that order for the edges of the prepared free space (an edge lying on no
    document side, which cannot happen for a valid layout, ranks last).
    """
    mids = layout.physical.edges.segments().mean(axis=1)
    doc = layout.document.physical
    rings = [list(doc.boundary), *(list(o) for o in doc.obstacles)]
    rank = np.full(len(mids), -1, dtype=np.intp)
    base = 0
    for ring in rings:
        pts = np.asarray(ring, dtype=np.float64)
        side = last_segment_through(mids, pts, np.roll(pts, -1, axis=0), 1e-9)
        rank = np.where(side >= 0, base + side, rank)
        base += len(ring)
    rank[rank < 0] = base
    return rank


def last_in_order(tied: BoolArray, rank: IntArray) -> IntArray:
    """``(n,)`` index of the tied edge (``tied`` ``(n, E)``) latest in ``rank``."""
    return np.asarray(np.argmax(np.where(tied, rank[None, :], -1), axis=1))


class Resetter(ABC):
    """Chooses reset target headings; stateless, so one serves any batch."""

    name: ClassVar[str]
    params_type: ClassVar[type[ResetParams]]
    params: ResetParams

    def __init__(self, layout: Layout, params: ResetParams | None = None) -> None:
        self.layout = layout
        self.params = self.params_type() if params is None else params

    @abstractmethod
    def target_heading(self, q: ResetQuery) -> FloatArray:
        """Physical heading ``(n,)`` each user turns to."""

    def key(self) -> tuple[object, ...]:
        """Equal for resetters that choose the same headings (engines sharing
        one may be stepped as one batch)."""
        return (type(self), self.layout.digest, self.params)


class ArcResetter(Resetter):
    """ARC's reset: face the direction whose physical free distance best
    matches the virtual distance ahead.

    Candidates are ``candidates`` fixed world directions ``i * 2*pi/candidates``.
    Only those facing away from the obstacle (``dot(u, normal) > 0``, see
    :class:`ResetQuery`) are kept. Among them, those with
    ``dP >= dV(virtual heading)`` are preferred and the one with ``dP``
    closest to ``dV`` wins; if none qualifies, the
    closest over all kept directions (the paper's rule; the author's code
    skipped the preference by mistake).
    """

    name = "arc"
    params_type = ArcResetParams
    params: ArcResetParams

    def __init__(self, layout: Layout, params: ResetParams | None = None) -> None:
        super().__init__(layout, params)
        candidates = self.params.candidates
        self.angles: FloatArray = np.arange(candidates, dtype=np.float64) * (
            2.0 * math.pi / candidates
        )
        self.directions = headings_to_vectors(self.angles)  # (K, 2)
        self.rank = side_order(layout)

    def target_heading(self, q: ResetQuery) -> FloatArray:
        n = q.phys_heading.shape[0]
        dirs = np.broadcast_to(self.directions, (n, *self.directions.shape))
        d_p = ray_distances(self.layout.physical.edges, q.phys_pos, dirs)  # (n, K)
        d_v = ray_distances(
            self.layout.virtual.edges, q.virt_pos, headings_to_vectors(q.virt_heading)[:, None, :]
        )  # (n, 1)
        out = np.empty(n)
        _arc_choice_kernel()(
            self.angles,
            self.directions,
            self.rank,
            q.normals,
            q.tied,
            q.close,
            d_p,
            d_v,
            self.params.away_from_close,
            self.params.prefer_longer,
            out,
        )
        return out


class ResetToCenter(Resetter):
    """Modified reset-to-centre (Thomas et al. 2019): face the physical centre,
    unless that points into the obstacle just hit; then turn parallel to the
    obstacle, along the side nearer the centre.

    The centre is :func:`~arc_rdw.core.controllers.centre.free_centre` (or the
    boundary's centroid with ``aim_at_free_space`` off). With ``author_rule``
    the author's rule decides instead (see :class:`CentreResetParams`), with
    the author's deadlock removed: the point faced is pushed off the side
    along the side's own normal, so it never lies inside the obstacle.
    """

    name = "reset-to-center"
    params_type = CentreResetParams
    params: CentreResetParams

    def __init__(self, layout: Layout, params: ResetParams | None = None) -> None:
        super().__init__(layout, params)
        env = layout.physical
        self.centre = np.asarray(
            free_centre(env) if self.params.aim_at_free_space else env.centre, dtype=np.float64
        )
        self.rank = side_order(layout)
        # Which obstacle each physical edge lies on (-1: a wall side).
        segs = env.edges.segments()
        mids = segs.mean(axis=1)
        self._owner = np.full(len(mids), -1, dtype=np.intp)
        for k, obstacle in enumerate(env.obstacles):
            ring = obstacle.exterior
            for e, mid in enumerate(mids):
                if self._owner[e] < 0 and ring.distance(Point(mid)) < 1e-9:
                    self._owner[e] = k
        # What the author's rule looks up per reset, computed once: each
        # obstacle's edges, and each edge's unit direction (row by row, the
        # operations the rule used per reset).
        self._sides = tuple(np.flatnonzero(self._owner == k) for k in range(len(env.obstacles)))
        self._unit = np.array([(b - a) / np.hypot(*(b - a)) for a, b in segs]).reshape(-1, 2)

    def target_heading(self, q: ResetQuery) -> FloatArray:
        if self.params.author_rule:
            return self._author_heading(q)
        goal = np.empty(q.phys_pos.shape)
        _centre_goal_kernel()(self.centre, q.phys_pos, q.normals, q.tied, goal)
        return np.asarray(np.arctan2(goal[:, 1], goal[:, 0]))

    def _author_heading(self, q: ResetQuery) -> FloatArray:
        """The author's rule, row by row (resets are rare next to frames)."""
        p = self.params
        env = self.layout.physical
        nearest = last_in_order(q.tied, self.rank)
        # The corridor's two sides: +1 and -1 times its offset.
        signs = np.array([1.0, -1.0])[:, None, None]
        out = np.empty(q.phys_heading.shape[0])
        for i, edge in enumerate(nearest):
            pos = q.phys_pos[i]
            to_c = self.centre - pos
            goal = to_c
            owner = int(self._owner[edge])
            length = float(np.hypot(to_c[0], to_c[1]))
            if owner >= 0 and length > 0.0:
                obstacle = env.obstacles[owner]
                side = np.array([-to_c[1], to_c[0]]) / length * (p.corridor_width / 2)
                corridor = shapely.linestrings(np.array([pos, self.centre])[None] + signs * side)
                if shapely.intersects(corridor, obstacle.exterior).any():
                    mine = self._sides[owner]
                    # Nearest side of the obstacle, the first in its own order on a tie.
                    d = q.distance[i, mine]
                    tie = mine[d <= d.min() + 1e-9]
                    e = int(tie[np.argmin(self.rank[tie])])
                    t = self._unit[e]
                    options = [pos + s * p.side_step * t for s in (1.0, -1.0)]
                    point = min(options, key=lambda o: float(np.hypot(*(self.centre - o))))
                    point = point + p.nudge * q.normals[i, e]
                    goal = point - pos
            out[i] = math.atan2(goal[1], goal[0])
        return out


class TurnResetter(Resetter):
    """The 2:1 turn: face back the way you came (180 deg physically while the
    view turns a full circle)."""

    name = "turn"
    params_type = TurnParams

    def target_heading(self, q: ResetQuery) -> FloatArray:
        return np.asarray(q.phys_heading + math.pi)


#: Resetter name -> class.
RESETTERS: Mapping[str, type[Resetter]] = {
    "arc": ArcResetter,
    "reset-to-center": ResetToCenter,
    "turn": TurnResetter,
}


#: Separates a controller from its resetter in a pair's label (``"apf+arc"``).
PAIR_SEPARATOR = "+"


def split_pair(label: str) -> tuple[str, str | None]:
    """``"apf+arc"`` -> ``("apf", "arc")``; ``"apf"`` -> ``("apf", None)``
    (its own resetter). Raises :class:`ControllerError` for unknown names."""
    name, _, resetter = label.partition(PAIR_SEPARATOR)
    if name not in CONTROLLERS:
        raise ControllerError(
            f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}",
            field="controller.name",
        )
    if not resetter:
        return name, None
    if resetter not in RESETTERS:
        raise ControllerError(
            f"unknown resetter {resetter!r}; choose one of {', '.join(RESETTERS)}",
            field="resetter",
        )
    return name, resetter


def create_resetter(
    name: str,
    layout: Layout,
    *,
    reading: str = "paper",
    params: Mapping[str, object] | None = None,
) -> Resetter:
    """A resetter by name, its parameters from ``reading`` and ``params``."""
    if name not in RESETTERS:
        raise ControllerError(
            f"unknown resetter {name!r}; choose one of {', '.join(RESETTERS)}", field="resetter"
        )
    cls = RESETTERS[name]
    built = cls.params_type.of_reading(check_reading(reading), params, owner=f"resetter {name!r}")
    return cls(layout, built)


@functools.cache
def _arc_choice_kernel() -> Callable[..., None]:
    """ARC's choice among its candidates, compiled on first use: per row, the
    candidates facing away (:class:`ResetQuery`; with ``away_from_close``
    off, away from the single nearest edge, the latest in ``rank`` at a tie,
    as :func:`last_in_order`), then with ``prefer_longer`` the first of the
    least ``|dP - dV|`` among those with ``dP >= dV`` if any, else among all
    kept (numpy's ``argmin``: the first least, or the first NaN). Writes each
    row's heading to ``out``. Only the row's tied and close edges are
    tested, so the cost is one pass over the edges plus the candidates
    against those few; the dot products are numpy's, in its order."""

    @compiled
    def choose(
        angles: FloatArray,
        directions: FloatArray,
        rank: IntArray,
        normals: FloatArray,
        tied: BoolArray,
        close: BoolArray,
        d_p: FloatArray,
        d_v: FloatArray,
        away_from_close: bool,
        prefer_longer: bool,
        out: FloatArray,
    ) -> None:
        eps = _AWAY_EPSILON  # a global: numba takes it as a constant
        n_dirs = angles.shape[0]
        n_edges = tied.shape[1]
        near = np.empty(n_edges, dtype=np.intp)
        from_close = np.empty(n_dirs, dtype=np.bool_)
        away = np.empty(n_dirs, dtype=np.bool_)
        for i in range(tied.shape[0]):
            if away_from_close:
                n_close = 0
                for e in range(n_edges):
                    if close[i, e]:
                        near[n_close] = e
                        n_close += 1
                usable = False
                for k in range(n_dirs):
                    ok = True
                    for m in range(n_close):
                        e = near[m]
                        dx, dy = directions[k, 0], directions[k, 1]
                        if not dx * normals[i, e, 0] + dy * normals[i, e, 1] > eps:
                            ok = False
                            break
                    from_close[k] = ok
                    usable = usable or ok
                n_tied = 0
                for e in range(n_edges):
                    if tied[i, e]:
                        near[n_tied] = e
                        n_tied += 1
                for k in range(n_dirs):
                    if usable:
                        away[k] = from_close[k]
                        continue
                    ok = True
                    for m in range(n_tied):
                        e = near[m]
                        dx, dy = directions[k, 0], directions[k, 1]
                        if not dx * normals[i, e, 0] + dy * normals[i, e, 1] > eps:
                            ok = False
                            break
                    away[k] = ok
            else:
                last = 0
                best_rank = rank[0] if tied[i, 0] else -1
                for e in range(1, n_edges):
                    r = rank[e] if tied[i, e] else -1
                    if r > best_rank:
                        last, best_rank = e, r
                for k in range(n_dirs):
                    dx, dy = directions[k, 0], directions[k, 1]
                    away[k] = dx * normals[i, last, 0] + dy * normals[i, last, 1] > eps
            dv = d_v[i, 0]
            preferred = False
            if prefer_longer:
                for k in range(n_dirs):
                    if away[k] and d_p[i, k] >= dv:
                        preferred = True
                        break
            pick = 0
            least = np.inf
            for k in range(n_dirs):
                kept = (away[k] and d_p[i, k] >= dv) if preferred else away[k]
                cost = abs(d_p[i, k] - dv) if kept else np.inf
                if k == 0:
                    least = cost
                elif least == least and (cost < least or cost != cost):
                    pick, least = k, cost
            out[i] = angles[pick]

    return choose


@functools.cache
def _centre_goal_kernel() -> Callable[..., None]:
    """The direction reset-to-centre faces, compiled on first use: per row,
    the vector to the centre, unless it points into the obstacle just hit
    (its normal, :class:`ResetQuery`, at or below zero along it); then the
    obstacle's tangent on the centre's side. Written to ``goal``; its
    ``arctan2`` stays numpy's. The normal's sum runs over every edge from
    +0.0 with untied edges weighted 0.0, as numpy's ``einsum`` sums."""

    @compiled
    def goal_of(
        centre: FloatArray,
        pos: FloatArray,
        normals: FloatArray,
        tied: BoolArray,
        goal: FloatArray,
    ) -> None:
        for i in range(pos.shape[0]):
            cx = centre[0] - pos[i, 0]
            cy = centre[1] - pos[i, 1]
            sx = 0.0
            sy = 0.0
            for e in range(tied.shape[1]):
                w = 1.0 if tied[i, e] else 0.0
                sx += w * normals[i, e, 0]
                sy += w * normals[i, e, 1]
            length = math.hypot(sx, sy)
            nx = sx / length
            ny = sy / length
            tx = ny * -1.0  # the normal turned +90 deg
            ty = nx
            if tx * cx + ty * cy < 0.0:
                tx, ty = -tx, -ty
            if cx * nx + cy * ny <= 0.0:
                goal[i, 0], goal[i, 1] = tx, ty
            else:
                goal[i, 0], goal[i, 1] = cx, cy

    return goal_of

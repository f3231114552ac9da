"""The simulator's per-frame arithmetic, compiled: one call per stage.

A walker frame is a few dozen elementwise operations on ``(B,)`` arrays
(the bearing to the goal, turn or walk, the physical step, the arrivals, the
per-path totals). As numpy calls each costs a fixed ~1 us whatever the batch,
which is most of a small batch's frame; here each stage (and the runner's
heatmap count) is one loop over the rows, compiled by numba (on first use, cached on disk like
:mod:`arc_rdw.core.edge_grid`'s kernels).

Every value is computed by the same floating-point operations, in the same
order, as the numpy code it replaced, so results are bit-identical: numba's
``math.hypot``, ``math.cos``, ``math.sin``, ``%`` and arithmetic round as
numpy's elementwise ones do, and minima propagate NaN like ``np.minimum``.
The one exception is ``arctan2``, whose numpy (SIMD) result can differ from
libm's in the last bit, so callers compute the bearing's angle with
``np.arctan2`` and pass it in.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from arc_rdw.core.compiled import compiled
from arc_rdw.core.geometry import BoolArray, FloatArray, IntArray

__all__ = [
    "EPS",
    "TOTALS",
    "advance_kernel",
    "heatmap_kernel",
    "hold_kernel",
    "intent_kernel",
    "pose_kernel",
]

#: Bearings and distances below this are "there" (rounding, not intent).
EPS = 1e-12
#: Rows of the per-slot totals array, in order (see :func:`advance_kernel`).
TOTALS = (
    "resets",
    "walking_frames",
    "physical_distance",
    "virtual_distance",
    "alignment_sum",
    "alignment_frames",
    "curvature_sum",
)
_TWO_PI = 2.0 * math.pi


@functools.cache
def intent_kernel() -> Callable[..., None]:
    """``intent(to, angle, hv, walking, turn_step, walk_step, remaining, abs_bearing,
    v_turn, v_dist)``: the virtual intent of each row.

    ``to`` ``(B, 2)`` is goal minus virtual position and ``angle`` its
    ``np.arctan2``; ``hv`` the virtual heading. Writes the distance left
    (``remaining``), the wrapped bearing's magnitude, and the virtual turn and
    walk of this frame; a row whose bearing is within :data:`EPS` starts
    walking (``walking`` is updated in place). A row turns by the shorter
    angle, at most ``turn_step``, or walks at most ``walk_step``, never both.
    """

    @compiled
    def intent(
        to: FloatArray,
        angle: FloatArray,
        hv: FloatArray,
        walking: BoolArray,
        turn_step: float,
        walk_step: float,
        remaining: FloatArray,
        abs_bearing: FloatArray,
        v_turn: FloatArray,
        v_dist: FloatArray,
    ) -> None:
        eps = EPS
        pi = math.pi
        two_pi = _TWO_PI
        for i in range(angle.shape[0]):
            rem = math.hypot(to[i, 0], to[i, 1])
            remaining[i] = rem
            bearing = (angle[i] - hv[i] + pi) % two_pi - pi  # geometry.wrap_angle
            ab = abs(bearing)
            abs_bearing[i] = ab
            walks = walking[i] or ab <= eps
            walking[i] = walks
            if walks:
                v_turn[i] = 0.0
            else:
                turn = ab if ab < turn_step or ab != ab else turn_step
                sign = 1.0 if bearing > 0.0 else (-1.0 if bearing < 0.0 else bearing)
                v_turn[i] = turn * sign
            dist = rem if rem < walk_step or rem != rem else walk_step
            v_dist[i] = dist * (1.0 if walks else 0.0)

    return intent


@functools.cache
def pose_kernel() -> Callable[..., int]:
    """``pose(p, hp, p_dist, d_theta, clearance, active, resetting, walking, new_p,
    new_h, close) -> rows close``: the physical pose after each row's step.

    ``new_p = p + p_dist * (cos hp, sin hp)`` and ``new_h = hp + d_theta``;
    ``close`` marks the active walking rows outside a reset whose step is at
    least their clearance (less :data:`EPS`), the only ones whose step can
    cross a physical edge, and their number is returned.
    """

    @compiled
    def pose(
        p: FloatArray,
        hp: FloatArray,
        p_dist: FloatArray,
        d_theta: FloatArray,
        clearance: FloatArray,
        active: BoolArray,
        resetting: BoolArray,
        walking: BoolArray,
        new_p: FloatArray,
        new_h: FloatArray,
        close: BoolArray,
    ) -> int:
        eps = EPS
        n_close = 0
        for i in range(hp.shape[0]):
            d = p_dist[i]
            new_p[i, 0] = math.cos(hp[i]) * d + p[i, 0]
            new_p[i, 1] = math.sin(hp[i]) * d + p[i, 1]
            new_h[i] = hp[i] + d_theta[i]
            c = clearance[i] <= d + eps and active[i] and not resetting[i] and walking[i]
            close[i] = c
            n_close += c
        return n_close

    return pose


@functools.cache
def hold_kernel() -> Callable[..., None]:
    """``hold(p, hp, reset_turn, resetting, new_p, new_h)``: rows in a reset stay
    where they are and turn by ``reset_turn`` instead of stepping."""

    @compiled
    def hold(
        p: FloatArray,
        hp: FloatArray,
        reset_turn: FloatArray,
        resetting: BoolArray,
        new_p: FloatArray,
        new_h: FloatArray,
    ) -> None:
        for i in range(hp.shape[0]):
            if resetting[i]:
                new_p[i, 0] = p[i, 0]
                new_p[i, 1] = p[i, 1]
                new_h[i] = reset_turn[i] + hp[i]

    return hold


@functools.cache
def advance_kernel() -> Callable[..., int]:
    """``advance(active, resetting, walking, v_dist, remaining, abs_bearing, turn_step,
    k, goal, waypoints, n_wp, reset, started, alignment, p_dist, virtual_distance,
    curvature, per_second, totals, start, clock, max_frames, finished) -> rows
    finished``: each row's state after the engine's step.

    A row that moved (active, not in a reset) and walked onto its goal
    (within :data:`EPS`) heads for the next waypoint (``k``, ``goal``) and
    turns; one that has turned fully walks next frame. ``totals``
    ``(len(TOTALS), B)`` accumulate the frame as :data:`TOTALS` name them
    (``reset == started`` counts a reset; the curvature rate is
    ``|curvature * virtual_distance| * per_second``). ``finished`` marks the
    active rows that reached their last waypoint or ``max_frames`` frames
    since ``start``, at frame number ``clock``; their number is returned.
    """

    @compiled
    def advance(
        active: BoolArray,
        resetting: BoolArray,
        walking: BoolArray,
        v_dist: FloatArray,
        remaining: FloatArray,
        abs_bearing: FloatArray,
        turn_step: float,
        k: IntArray,
        goal: FloatArray,
        waypoints: FloatArray,
        n_wp: IntArray,
        reset: NDArray[np.int8],
        started: int,
        alignment: FloatArray,
        p_dist: FloatArray,
        virtual_distance: FloatArray,
        curvature: FloatArray,
        per_second: float,
        totals: FloatArray,
        start: NDArray[np.int64],
        clock: int,
        max_frames: int,
        finished: BoolArray,
    ) -> int:
        eps = EPS
        last = waypoints.shape[1] - 1
        n_finished = 0
        for i in range(active.shape[0]):
            moved = active[i] and not resetting[i]
            walked = moved and walking[i]
            arrived = walked and v_dist[i] >= remaining[i] - eps
            if arrived:
                k[i] += 1
                w = min(k[i], last)
                goal[i, 0] = waypoints[i, w, 0]
                goal[i, 1] = waypoints[i, w, 1]
            if moved and abs_bearing[i] <= turn_step:
                walking[i] = True
            if arrived:
                walking[i] = False
            if reset[i] == started:
                totals[0, i] += 1.0
            if walked:
                vd = virtual_distance[i]
                totals[1, i] += 1.0
                totals[2, i] += p_dist[i]
                totals[3, i] += vd
                totals[6, i] += abs(curvature[i] * vd) * per_second
            if moved:
                totals[4, i] += alignment[i]
                totals[5, i] += 1.0
            done = active[i] and (k[i] >= n_wp[i] or clock - start[i] >= max_frames)
            finished[i] = done
            n_finished += done
        return n_finished

    return advance


@functools.cache
def heatmap_kernel() -> Callable[..., None]:
    """``heatmap(pos, active, x0, y0, cell, nx, ny, counts)``: add one frame of
    each active row to ``counts`` ``(ny * nx,)``, the cell ``iy * nx + ix`` of
    its position ``(B, 2)``, cells of side ``cell`` from ``(x0, y0)``; a
    position outside the grid counts in the nearest border cell.
    """

    @compiled
    def heatmap(
        pos: FloatArray,
        active: BoolArray,
        x0: float,
        y0: float,
        cell: float,
        nx: int,
        ny: int,
        counts: NDArray[np.int64],
    ) -> None:
        for i in range(pos.shape[0]):
            if active[i]:
                ix = min(max(int((pos[i, 0] - x0) / cell), 0), nx - 1)  # truncates, as astype
                iy = min(max(int((pos[i, 1] - y0) / cell), 0), ny - 1)
                counts[iy * nx + ix] += 1

    return heatmap

"""ARC's and APF's per-frame arithmetic, compiled: one loop over the users each.

At batch 1 (a headset) a controller's plan written as numpy array operations
is some twenty small numpy calls, each costing more in fixed overhead than
its arithmetic; a compiled loop over the rows pays one call. The simulator's
batches of hundreds of users go through the same loop.

Each kernel does exactly the floating-point operations the numpy code did,
in its order, so the gains are bit-identical to it: no fused multiply-adds
(numba contracts none without fastmath), clamps that let NaN through as
``np.maximum``/``np.minimum`` do, ``np.sign``'s +0.0 for a zero, and APF's
sum over the edges in numpy's pairwise order (see :func:`apf_force`). What is
not reproduced is left to numpy: ``np.arctan2`` (numpy's own SIMD atan2,
which differs in the last bit from the C library's that numba calls), so APF
takes the force's direction from numpy between its two kernels.

The kernels are built on first use (importing numba and compiling, or
loading numba's disk cache, takes a while, which a program that never plans
does not pay), each one function with no free variables so that the disk
cache finds it again in the next process.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from arc_rdw.core.compiled import compiled
from arc_rdw.core.geometry import BoolArray, FloatArray, IntArray

__all__ = ["apf_force", "apf_gains", "arc_commit", "arc_plan"]


@functools.cache
def arc_plan() -> Callable[
    [FloatArray, FloatArray, FloatArray, BoolArray, FloatArray, FloatArray, FloatArray, FloatArray],
    None,
]:
    """ARC's gains, ``(phys_rays, virt_rays, alignment, first, prev_alignment,
    prev_rotation, k, out)``: the rule of :class:`~arc_rdw.core.controllers.arc.ArcController`.

    ``k`` holds the constants (alignment tolerance, translation bounds,
    curvature radius, rotation gains when worse, better and equal, the
    smoothing weight ``w`` and ``1 - w``); ``out`` ``(3, B)`` receives the
    translation, curvature and rotation gains.
    """

    @compiled
    def plan(
        phys_rays: FloatArray,
        virt_rays: FloatArray,
        alignment: FloatArray,
        first: BoolArray,
        prev_alignment: FloatArray,
        prev_rotation: FloatArray,
        k: FloatArray,
        out: FloatArray,
    ) -> None:
        tolerance, min_t, max_t, radius = k[0], k[1], k[2], k[3]
        worse, better, equal, w, keep = k[4], k[5], k[6], k[7], k[8]
        for i in range(alignment.shape[0]):
            a = alignment[i]
            if first[i] or a < tolerance:
                out[0, i] = 1.0
                out[1, i] = 0.0
                out[2, i] = 1.0
                continue
            # Translation: dP / max(dV, 1e-9), clamped (NaN passes, as in numpy).
            dv = virt_rays[i, 0]
            if dv < 1e-9:
                dv = 1e-9
            ratio = phys_rays[i, 0] / dv
            if ratio < min_t:
                ratio = min_t
            if ratio > max_t:
                ratio = max_t
            out[0, i] = ratio
            # Curvature toward the side of larger signed misalignment.
            left = phys_rays[i, 1] - virt_rays[i, 1]
            right = phys_rays[i, 2] - virt_rays[i, 2]
            diff = left - right
            side = 1.0 if diff > 0.0 else -1.0 if diff < 0.0 else 0.0 if diff == 0.0 else diff
            chosen = abs(left if side > 0.0 else right)
            if chosen > 1.0:
                chosen = 1.0
            out[1, i] = (chosen * side) / radius
            # Rotation: the target by the change of alignment, smoothed.
            prev = prev_alignment[i]
            target = worse if a > prev else better if a < prev else equal
            out[2, i] = prev_rotation[i] * w + target * keep

    return plan


@functools.cache
def arc_commit() -> Callable[
    [FloatArray, BoolArray, FloatArray, FloatArray, FloatArray, bool], None
]:
    """ARC's memory of a frame, ``(alignment, turned, rotation, prev_alignment,
    prev_rotation, memory)``, in place: every row's alignment, and with
    ``memory`` the rotation gain of each row that ``turned``."""

    @compiled
    def commit(
        alignment: FloatArray,
        turned: BoolArray,
        rotation: FloatArray,
        prev_alignment: FloatArray,
        prev_rotation: FloatArray,
        memory: bool,
    ) -> None:
        for i in range(alignment.shape[0]):
            prev_alignment[i] = alignment[i]
            if memory and turned[i]:
                prev_rotation[i] = rotation[i]

    return commit


@functools.cache
def apf_force() -> Callable[
    [FloatArray, IntArray, float, FloatArray, FloatArray, FloatArray, FloatArray], None
]:
    """APF's repulsive force, ``(edges, starts, floor, pos, at, fx, fy)``, for
    the rows whose position moved since it was last computed.

    ``edges`` ``(5, E)`` holds the edges' starts x and y, vectors x and y and
    squared lengths, stored source by source; source ``s`` is edges
    ``starts[s]`` to the next source's start. A row ``i`` whose ``pos[i]``
    differs from ``at[i]`` (NaN differs from everything) gets ``at[i] =
    pos[i]`` and the negative gradient of ``sum 1/d`` into ``fx[i], fy[i]``:
    each edge's nearest point ``c``, ``d = max(|p - c|, floor)``, each source
    acting through its nearest edges (``d`` equal to the source's minimum),
    which share the weight ``1 / (k d**3)`` when ``k`` of them tie.

    The sum over the edges is numpy's ``sum`` over a contiguous row, in its
    order: ``0.0 +`` a pairwise sum, which adds fewer than 8 terms one by
    one, up to 128 in 8 interleaved accumulators combined as
    ``((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))`` followed by the
    remainder one by one, and more by halves split at ``n // 2`` rounded
    down to a multiple of 8 (an explicit stack here: numba's recursion does
    not survive the disk cache of a function built on first use).
    """

    @compiled
    def force(
        edges: FloatArray,
        starts: IntArray,
        floor: float,
        pos: FloatArray,
        at: FloatArray,
        fx: FloatArray,
        fy: FloatArray,
    ) -> None:
        n_edges = edges.shape[1]
        n_sources = starts.shape[0]
        # Per edge: r (from its nearest point to the user) x and y, then the
        # term of the sum; its distance.
        rx = np.empty(n_edges)
        ry = np.empty(n_edges)
        dist = np.empty(n_edges)
        # The pairwise sum's stack: each pending half's first edge, length,
        # whether its left part is summed, and that part's x and y sums.
        depth = 2 + int(math.log2(n_edges + 1))
        frame = np.empty((depth, 3), dtype=np.intp)
        left_x = np.empty(depth)
        left_y = np.empty(depth)
        for i in range(pos.shape[0]):
            px, py = pos[i, 0], pos[i, 1]
            if px == at[i, 0] and py == at[i, 1]:
                continue
            at[i, 0] = px
            at[i, 1] = py
            for e in range(n_edges):
                wx = px - edges[0, e]
                wy = py - edges[1, e]
                t = (wx * edges[2, e] + wy * edges[3, e]) / edges[4, e]
                if t <= 0.0:
                    t = 0.0
                if t >= 1.0:
                    t = 1.0
                wx = wx - t * edges[2, e]
                wy = wy - t * edges[3, e]
                d = math.sqrt(wx * wx + wy * wy)
                if d <= floor:
                    d = floor
                rx[e] = wx
                ry[e] = wy
                dist[e] = d
            for s in range(n_sources):
                lo = starts[s]
                hi = starts[s + 1] if s + 1 < n_sources else n_edges
                nearest = dist[lo]
                for e in range(lo + 1, hi):
                    if dist[e] < nearest or math.isnan(dist[e]):
                        nearest = dist[e]
                ties = 0
                for e in range(lo, hi):
                    if dist[e] <= nearest:
                        ties += 1
                for e in range(lo, hi):
                    d = dist[e]
                    cube = d * d
                    cube = cube * d
                    cube = cube * ties
                    weight = (1.0 if d <= nearest else 0.0) / cube
                    rx[e] = rx[e] * weight
                    ry[e] = ry[e] * weight
            # Pairwise sum of rx and ry, depth first.
            top = 0
            frame[0, 0] = 0
            frame[0, 1] = n_edges
            frame[0, 2] = 0
            while True:
                lo = frame[top, 0]
                n = frame[top, 1]
                if n > 128:
                    half = n // 2
                    half -= half % 8
                    top += 1
                    frame[top, 0] = lo
                    frame[top, 1] = half
                    frame[top, 2] = 0
                    continue
                if n < 8:
                    sx = 0.0
                    sy = 0.0
                    for e in range(lo, lo + n):
                        sx += rx[e]
                        sy += ry[e]
                else:
                    x0, x1, x2, x3 = rx[lo], rx[lo + 1], rx[lo + 2], rx[lo + 3]
                    x4, x5, x6, x7 = rx[lo + 4], rx[lo + 5], rx[lo + 6], rx[lo + 7]
                    y0, y1, y2, y3 = ry[lo], ry[lo + 1], ry[lo + 2], ry[lo + 3]
                    y4, y5, y6, y7 = ry[lo + 4], ry[lo + 5], ry[lo + 6], ry[lo + 7]
                    e = lo + 8
                    whole = lo + n - n % 8
                    while e < whole:
                        x0 += rx[e]
                        x1 += rx[e + 1]
                        x2 += rx[e + 2]
                        x3 += rx[e + 3]
                        x4 += rx[e + 4]
                        x5 += rx[e + 5]
                        x6 += rx[e + 6]
                        x7 += rx[e + 7]
                        y0 += ry[e]
                        y1 += ry[e + 1]
                        y2 += ry[e + 2]
                        y3 += ry[e + 3]
                        y4 += ry[e + 4]
                        y5 += ry[e + 5]
                        y6 += ry[e + 6]
                        y7 += ry[e + 7]
                        e += 8
                    sx = ((x0 + x1) + (x2 + x3)) + ((x4 + x5) + (x6 + x7))
                    sy = ((y0 + y1) + (y2 + y3)) + ((y4 + y5) + (y6 + y7))
                    while e < lo + n:
                        sx += rx[e]
                        sy += ry[e]
                        e += 1
                # Hand the sum up: to a parent waiting for its right half,
                # or as the left half of one whose right half comes next.
                while top > 0:
                    top -= 1
                    if frame[top, 2]:
                        sx = left_x[top] + sx
                        sy = left_y[top] + sy
                        continue
                    left_x[top] = sx
                    left_y[top] = sy
                    frame[top, 2] = 1
                    half = frame[top, 1] // 2
                    half -= half % 8
                    frame[top + 1, 0] = frame[top, 0] + half
                    frame[top + 1, 1] = frame[top, 1] - half
                    frame[top + 1, 2] = 0
                    top += 1
                    break
                else:
                    break
            fx[i] = 0.0 + sx
            fy[i] = 0.0 + sy

    return force


@functools.cache
def apf_gains() -> Callable[
    [FloatArray, FloatArray, FloatArray, FloatArray, BoolArray, FloatArray, FloatArray], None
]:
    """APF's gains, ``(angle, heading, fx, fy, first, k, out)``: the rule of
    :class:`~arc_rdw.core.controllers.apf.ApfController` from the force
    ``fx, fy`` and its direction ``angle`` (numpy's ``arctan2(fy, fx)``).

    ``k`` holds the curvature radius, the translation gain against the
    gradient and the rotation gains toward and away from it; ``out``
    ``(4, B)`` receives translation, curvature and the counter-clockwise and
    clockwise rotation gains.
    """

    @compiled
    def gains(
        angle: FloatArray,
        heading: FloatArray,
        fx: FloatArray,
        fy: FloatArray,
        first: BoolArray,
        k: FloatArray,
        out: FloatArray,
    ) -> None:
        radius, against, toward, away = k[0], k[1], k[2], k[3]
        for i in range(angle.shape[0]):
            # The bearing of the gradient, wrapped to [-pi, pi) as wrap_angle does.
            bearing = ((angle[i] - heading[i]) + math.pi) % (2.0 * math.pi) - math.pi
            steer = 0.0
            if math.hypot(fx[i], fy[i]) > 0.0 and not first[i]:
                steer = (
                    1.0
                    if bearing > 0.0
                    else -1.0
                    if bearing < 0.0
                    else 0.0
                    if bearing == 0.0
                    else bearing
                )
            out[0, i] = against if abs(bearing) > math.pi / 2 and not first[i] else 1.0
            out[1, i] = steer / radius
            out[2, i] = toward if steer > 0.0 else away if steer < 0.0 else 1.0
            out[3, i] = away if steer > 0.0 else toward if steer < 0.0 else 1.0

    return gains

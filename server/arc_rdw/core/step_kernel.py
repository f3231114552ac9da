"""The session engine's per-frame rules, for every user, compiled.

:meth:`arc_rdw.core.engine.SessionEngine.step` is two calls here:
:func:`advance` moves every user (the gains applied to the tracked motion,
a reset turning, a reset ending, the rig) and :func:`trigger` decides which
users start a reset (the trigger distance, the heading into the nearest edge,
the corner rule or the author's tie order, the author's one-frame delay).
Choosing a reset's target heading is the resetter's, in Python, for the rare
rows that start one. See :mod:`arc_rdw.core.compiled` for why these are
compiled loops and how they keep NumPy's results.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from arc_rdw.core.compiled import compiled
from arc_rdw.core.geometry import BoolArray, FloatArray, IntArray
from arc_rdw.core.motion import virtual_motion_one

__all__ = ["DONE", "NONE", "PROGRESS", "STARTED", "advance", "rigs", "trigger", "wrap"]

TWO_PI = 2.0 * math.pi
#: Per-row reset events.
EventArray = NDArray[np.int8]
#: Reset events (the values of :class:`arc_rdw.core.engine.ResetEvent`).
NONE, STARTED, PROGRESS, DONE = 0, 1, 2, 3
#: Virtual turns smaller than this (rad) are rounding, not a user turning; they
#: must not count as a turn for ARC's rotation-gain smoothing.
TURN_EPSILON = 1e-9
#: Cosine between the heading and an edge's inward normal above which the
#: user counts as walking into that edge.
TOWARD_EPSILON = 1e-9
#: Edges this close to the nearest distance (metres) tie with it (a vertex).
TIE_DISTANCE = 1e-9


@compiled
def wrap(angle: float) -> float:
    """``angle`` wrapped to ``[-pi, pi)``, by the operations of
    :func:`arc_rdw.core.geometry.wrap_angle`."""
    return (angle + math.pi) % TWO_PI - math.pi


@compiled
def _rig_row(
    vx: float, vy: float, hv: float, px: float, py: float, hp: float, out: FloatArray
) -> None:
    """``out`` ``(3,)``: the rig ``(x, y, heading)`` of one user, the tracking
    space's pose in the virtual world, so that virtual = rig composed with physical."""
    angle = hv - hp
    c, s = math.cos(angle), math.sin(angle)
    out[0] = vx - (c * px - s * py)
    out[1] = vy - (s * px + c * py)
    out[2] = wrap(angle)


@compiled
def rigs(p: FloatArray, hp: FloatArray, v: FloatArray, hv: FloatArray, out: FloatArray) -> None:
    """``out`` ``(B, 3)``: every user's rig (:func:`_rig_row`)."""
    for i in range(hp.shape[0]):
        _rig_row(v[i, 0], v[i, 1], hv[i], p[i, 0], p[i, 1], hp[i], out[i])


@compiled
def advance(
    p: FloatArray,
    hp: FloatArray,
    v: FloatArray,
    hv: FloatArray,
    new_p: FloatArray,
    new_hp: FloatArray,
    dts: FloatArray,
    active: BoolArray,
    translation: FloatArray,
    curvature: FloatArray,
    ccw: FloatArray,
    cw: FloatArray,
    limits: FloatArray,
    exclusive: bool,
    first: BoolArray,
    resetting: BoolArray,
    forced: BoolArray,
    end_reset: BoolArray,
    reset_dir: FloatArray,
    reset_total: FloatArray,
    reset_turned: FloatArray,
    reset_heading: FloatArray,
    reset_target: FloatArray,
    tolerance: float,
    seed_after_reset: bool,
    out_v: FloatArray,
    out_hv: FloatArray,
    out_gains: FloatArray,
    out_vdist: FloatArray,
    out_event: EventArray,
    out_reset: FloatArray,
    out_turned: BoolArray,
    out_rig: FloatArray,
) -> None:
    """Move every user from the state ``p, hp, v, hv`` to the tracked pose
    ``new_p, new_hp``.

    ``new_p`` and ``new_hp`` become the new physical state in place (rows not
    ``active`` keep their pose; headings are wrapped); ``out_v, out_hv`` get the
    new virtual pose. ``active`` and ``end_reset`` have one element (``False``:
    every row active, no reset ended) or one per row; so has ``dts``.
    ``limits`` holds the redirection's ``min_walk_speed, max_curvature_rate,
    min_turn_rate, max_rotation_rate``. The reset state (``first``,
    ``resetting``, ``forced``, ``reset_turned``) is updated in place; a
    finished reset gives back the virtual heading it began with.

    Outputs per row: the gains applied (``out_gains`` ``(3, B)``: translation,
    curvature, rotation; no redirection in a reset), the virtual distance, the
    reset event, ``out_reset`` ``(3, B)`` (the reset's target, direction and
    progress; NaN, 0, NaN outside a reset), whether the user turned (for the
    controller's commit) and the rig ``(B, 3)``.
    """
    n = hp.shape[0]
    dt_stride = 0 if dts.shape[0] == 1 else 1
    some_active = active.shape[0] > 0
    some_end = end_reset.shape[0] > 0
    for i in range(n):
        if some_active and not active[i]:
            new_p[i, 0] = p[i, 0]
            new_p[i, 1] = p[i, 1]
            new_hp[i] = hp[i]
        dx = new_p[i, 0] - p[i, 0]
        dy = new_p[i, 1] - p[i, 1]
        phys_dist = math.hypot(dx, dy)
        dtheta = wrap(new_hp[i] - hp[i])
        vdist, vturn = virtual_motion_one(
            translation[i],
            curvature[i],
            ccw[i],
            cw[i],
            phys_dist,
            dtheta,
            dts[i * dt_stride],
            limits[0],
            limits[1],
            limits[2],
            limits[3],
            exclusive,
        )
        # Physical displacement seen through the rig, scaled to virtual metres.
        angle = hv[i] - hp[i]
        c, s = math.cos(angle), math.sin(angle)
        scale = vdist / phys_dist if phys_dist > 0.0 else 0.0
        vdx = (c * dx - s * dy) * scale
        vdy = (s * dx + c * dy) * scale
        gain_t, gain_c = translation[i], curvature[i]
        gain_r = ccw[i] if dtheta >= 0.0 else cw[i]
        was_resetting = resetting[i]
        if was_resetting:
            # The view turns a full circle while the user turns the long way
            # round, and the user does not move virtually.
            ratio = TWO_PI / reset_total[i]
            reset_turned[i] += dtheta * reset_dir[i]
            vturn = dtheta * ratio
            vdx = 0.0
            vdy = 0.0
            vdist = 0.0
            gain_t, gain_c, gain_r = 1.0, 0.0, 1.0 / ratio
        out_turned[i] = abs(vturn) > TURN_EPSILON and not was_resetting
        new_hp[i] = wrap(new_hp[i])
        out_v[i, 0] = v[i, 0] + vdx
        out_v[i, 1] = v[i, 1] + vdy
        heading = wrap(hv[i] + vturn)
        if some_active:
            first[i] = first[i] and not active[i]
        else:
            first[i] = False
        event = PROGRESS if was_resetting else NONE
        if forced[i]:
            event = STARTED
            forced[i] = False
        if was_resetting and (
            reset_turned[i] >= reset_total[i] - tolerance or (some_end and end_reset[i])
        ):
            heading = reset_heading[i]
            resetting[i] = False
            if seed_after_reset:
                first[i] = True
            event = DONE
        out_hv[i] = heading
        out_gains[0, i] = gain_t
        out_gains[1, i] = gain_c
        out_gains[2, i] = gain_r
        out_vdist[i] = vdist
        out_event[i] = event
        if event == NONE:
            out_reset[0, i] = np.nan
            out_reset[1, i] = 0.0
            out_reset[2, i] = np.nan
        else:
            out_reset[0, i] = reset_target[i]
            out_reset[1, i] = reset_dir[i]
            progress = reset_turned[i] / reset_total[i]
            progress = min(max(progress, 0.0), 1.0)
            out_reset[2, i] = 1.0 if event == DONE else progress
        _rig_row(out_v[i, 0], out_v[i, 1], heading, new_p[i, 0], new_p[i, 1], new_hp[i], out_rig[i])


@compiled
def _edge_distance(
    px: float, py: float, ax: float, ay: float, dx: float, dy: float, ls: float
) -> float:
    """Distance from a point to one edge, by the operations of
    :func:`arc_rdw.core.geometry.edge_proximity`."""
    wx = px - ax
    wy = py - ay
    proj = (wx * dx + wy * dy) / ls
    proj = min(max(proj, 0.0), 1.0)
    rx = wx - proj * dx
    ry = wy - proj * dy
    return math.sqrt(rx * rx + ry * ry)


@compiled
def trigger(
    p: FloatArray,
    hp: FloatArray,
    clearance: FloatArray,
    measure: bool,
    ax: FloatArray,
    ay: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    length_sq: FloatArray,
    nx: FloatArray,
    ny: FloatArray,
    side_rank: IntArray,
    event: EventArray,
    resetting: BoolArray,
    pending: BoolArray,
    active: BoolArray,
    trigger_distance: float,
    on_reset_end: bool,
    delayed: bool,
    corner_rule: bool,
    start: BoolArray,
) -> int:
    """Which users start a reset after :func:`advance` (``start``, in place);
    returns how many.

    ``clearance`` is each user's distance to the nearest physical edge; with
    ``measure`` it is computed here, testing every edge (a small layout),
    else the caller gave it (a layout's spatial index). A user within the
    trigger distance and heading into the nearest edge triggers: at a convex
    corner (edges tied) into every tied edge with the ``corner_rule``, else
    into the single nearest edge, the latest in ``side_rank`` at a tie. With
    ``delayed`` a trigger marks the row ``pending`` and the reset starts on
    the next frame. ``event`` is :func:`advance`'s (a row with an event was
    resetting); ``resetting`` is the state after it.
    """
    n = hp.shape[0]
    edges = ax.shape[0]
    some_active = active.shape[0] > 0
    started = 0
    for i in range(n):
        px, py = p[i, 0], p[i, 1]
        if measure:
            near = np.inf
            for e in range(edges):
                d = _edge_distance(px, py, ax[e], ay[e], dx[e], dy[e], length_sq[e])
                near = min(near, d)
            clearance[i] = near
        near = clearance[i]
        live = not some_active or active[i]
        fire = near < trigger_distance and live
        if fire:
            fire = not resetting[i] if on_reset_end else event[i] == NONE
        due = False
        if delayed and pending[i] and not resetting[i] and live:
            # Triggered one frame ago: the reset starts now.
            due = True
            pending[i] = False
            fire = False
        if fire:
            c, s = math.cos(hp[i]), math.sin(hp[i])
            toward = True
            last = -1
            for e in range(edges):
                d = _edge_distance(px, py, ax[e], ay[e], dx[e], dy[e], length_sq[e])
                if d > near + TIE_DISTANCE:
                    continue
                if corner_rule:
                    left = (px - ax[e]) * nx[e] + (py - ay[e]) * ny[e]
                    side = -1.0 if left < 0.0 else 1.0
                    if (nx[e] * c + ny[e] * s) * side >= -TOWARD_EPSILON:
                        toward = False
                elif last < 0 or side_rank[e] > side_rank[last]:
                    last = e
            if not corner_rule:
                left = (px - ax[last]) * nx[last] + (py - ay[last]) * ny[last]
                side = -1.0 if left < 0.0 else 1.0
                toward = (nx[last] * c + ny[last] * s) * side < -TOWARD_EPSILON
            if toward:
                if delayed:
                    pending[i] = True
                else:
                    start[i] = True
                    started += 1
        if due:
            start[i] = True
            started += 1
    return started

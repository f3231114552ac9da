"""The simulated user: one more driver of the session engine.

A batch of walkers shares one :class:`~arc_rdw.core.engine.SessionEngine`. Each
slot walks one path at a time (turn in place toward the next waypoint by the
shorter angle at 90 deg/s, then walk straight to it at 1 m/s; the last
sub-step lands on it) and, when its path is done, takes the next queued path
(Gymnasium-style autoreset by mask), so the batch stays full and the engine's
per-frame cost is shared by many users; the walker's own arithmetic is four
compiled per-row calls a frame (:mod:`arc_rdw.sim.kernels`), cheap at any
batch size. The walker never computes a gain: it asks the engine for the
physical motion that realises its virtual intent under the planned gains
(exactly the paper's simulation), and during a reset it turns at 90 deg/s in
the engine's reset direction until the engine is done.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from arc_rdw.core.controllers import ControllerParams, create_controller
from arc_rdw.core.engine import EngineParams, Frame, ResetEvent, SessionEngine
from arc_rdw.core.geometry import FloatArray, IntArray, segments_cross
from arc_rdw.core.layouts import Layout
from arc_rdw.core.resets import Resetter
from arc_rdw.sim.kernels import (
    TOTALS,
    advance_kernel,
    hold_kernel,
    intent_kernel,
    pose_kernel,
)
from arc_rdw.sim.paths import PathSpec, WalkerParams

__all__ = ["FrameSink", "PathResult", "simulate_paths"]

_STARTED = int(ResetEvent.STARTED)

#: Called once per frame with (path index per slot, -1 for an idle slot;
#: active mask; the engine's frame; physical positions ``(B, 2)``; physical
#: headings ``(B,)``), for traces, heatmaps and the networked replay.
FrameSink = Callable[[IntArray, np.ndarray, Frame, FloatArray, FloatArray], None]


@dataclass(slots=True)
class PathResult:
    """Per-path totals from which :mod:`arc_rdw.sim.metrics` derives metrics."""

    index: int
    resets: int = 0
    frames: int = 0
    reset_frames: int = 0
    walking_frames: int = 0
    physical_distance: float = 0.0
    virtual_distance: float = 0.0
    alignment_sum: float = 0.0
    alignment_frames: int = 0
    curvature_sum: float = 0.0  # sum over walking frames of |curvature rate| (rad/s)
    completed: bool = False
    waypoints: int = 0


class _Totals:
    """Per-slot running totals, flushed into a :class:`PathResult` when a path ends.

    Kept as one ``(len(TOTALS), B)`` array, which the compiled per-frame step
    (:func:`~arc_rdw.sim.kernels.advance_kernel`) adds to. ``frames`` is
    not summed: a slot is active on every frame from its path's start to its
    end, so it is the number of frames since the start; and ``reset_frames``
    is the rest of ``frames`` once ``alignment_frames`` (the frames outside a
    reset) are counted.
    """

    def __init__(self, batch: int) -> None:
        self.sums = np.zeros((len(TOTALS), batch))
        #: Frame number (of the whole run) at which each slot's path started.
        self.start = np.zeros(batch, dtype=np.int64)

    def clear(self, slots: np.ndarray, frame: int) -> None:
        self.sums[:, slots] = 0.0
        self.start[slots] = frame

    def flush(self, slot: int, result: PathResult, frame: int) -> None:
        d = dict(zip(TOTALS, self.sums[:, slot].tolist(), strict=True))
        result.frames = frame - int(self.start[slot])
        result.resets = int(d["resets"])
        result.alignment_frames = int(d["alignment_frames"])
        result.reset_frames = result.frames - result.alignment_frames
        result.walking_frames = int(d["walking_frames"])
        result.physical_distance = d["physical_distance"]
        result.virtual_distance = d["virtual_distance"]
        result.alignment_sum = d["alignment_sum"]
        result.curvature_sum = d["curvature_sum"]


def simulate_paths(
    layout: Layout,
    controller: str,
    paths: Sequence[PathSpec],
    *,
    controller_params: Mapping[str, object] | ControllerParams | None = None,
    reading: str = "paper",
    resetter: str | Resetter | None = None,
    walker: WalkerParams | None = None,
    engine_params: EngineParams | None = None,
    batch: int = 128,
    max_frames: int = 2_000_000,
    sink: FrameSink | None = None,
) -> list[PathResult]:
    """Walk every path with ``controller``; results in the order of ``paths``.

    ``max_frames`` bounds one path (it is then truncated, ``completed=False``),
    so a controller that traps a user in endless resets cannot hang a run.
    Results do not depend on ``batch``: every operation is per user.
    ``reading`` selects the controller's, resetter's and trigger's rules and
    constants; ``resetter`` (a name or an instance) replaces the controller's own.
    """
    wp = walker or WalkerParams()
    dt = wp.dt
    if not paths:
        return []
    queue: Iterator[PathSpec] = iter(paths)
    batch = max(1, min(batch, len(paths)))
    ctrl = create_controller(
        controller, layout, batch=batch, params=controller_params, reading=reading
    )
    start_v = np.array([layout.virtual_start.x, layout.virtual_start.y])
    start_h = layout.virtual_start.heading
    engine = SessionEngine(
        layout,
        ctrl,
        phys_pos=np.zeros((batch, 2)),
        phys_heading=np.full(batch, start_h),
        params=engine_params,
        resetter=resetter,
        reading=reading,
    )
    results: dict[int, PathResult] = {}
    max_wp = max(len(p.waypoints) for p in paths)
    waypoints = np.zeros((batch, max_wp, 2))
    n_wp = np.zeros(batch, dtype=np.intp)
    slot_path = np.full(batch, -1, dtype=np.intp)
    k = np.zeros(batch, dtype=np.intp)
    #: The waypoint each slot is heading for, ``waypoints[slot, k]``.
    goal = np.zeros((batch, 2))
    walking = np.zeros(batch, dtype=bool)
    active = np.zeros(batch, dtype=bool)
    totals = _Totals(batch)
    #: Frames simulated so far (the frame number of the next frame).
    clock = 0

    def load(slots: np.ndarray) -> None:
        """Give each slot in ``slots`` the next queued path, or retire it."""
        starting = np.zeros(batch, dtype=bool)
        retired = np.zeros(batch, dtype=bool)
        phys = engine.phys_pos
        for s in np.flatnonzero(slots):
            spec = next(queue, None)
            if spec is None:
                active[s] = False
                slot_path[s] = -1
                retired[s] = True
                continue
            results[spec.index] = PathResult(index=spec.index, waypoints=len(spec.waypoints))
            waypoints[s, : len(spec.waypoints)] = spec.waypoints
            n_wp[s] = len(spec.waypoints)
            slot_path[s] = spec.index
            starting[s] = True
            phys[s] = spec.phys_start
        if np.count_nonzero(starting):
            k[starting] = 0
            goal[starting] = waypoints[starting, 0]
            walking[starting] = False
            active[starting] = True
            totals.clear(starting, clock)
            engine.start_rows(
                starting,
                phys_pos=phys,
                phys_heading=start_h,
                virt_pos=start_v,
                virt_heading=start_h,
            )
        if np.count_nonzero(retired):
            # Park retired slots in a reset, which never progresses since they
            # no longer move: the engine does not observe users in a reset,
            # so the rays (most of a frame's cost) are cast for the slots
            # still walking only. Rows are independent; no result changes.
            engine.begin_reset(retired)

    load(np.ones(batch, dtype=bool))
    turn_step = wp.turn_speed * dt
    walk_step = wp.walk_speed * dt
    # ``walked / dt`` of a walking row, as a float (the curvature rate per frame).
    per_second = 1.0 / dt
    edges = layout.physical.edges
    intent, pose, hold, advance = intent_kernel(), pose_kernel(), hold_kernel(), advance_kernel()
    remaining = np.empty(batch)
    abs_bearing = np.empty(batch)
    v_turn = np.empty(batch)
    v_dist = np.empty(batch)
    close = np.empty(batch, dtype=bool)
    finished = np.empty(batch, dtype=bool)

    while np.count_nonzero(active):
        v, hv = engine.virt_pos, engine.virt_heading
        p, hp = engine.phys_pos, engine.phys_heading
        to = goal - v
        # Turn toward the goal by the shorter angle, or walk once facing it.
        angle = np.arctan2(to[:, 1], to[:, 0])  # numpy's: libm's can differ in the last bit
        intent(to, angle, hv, walking, turn_step, walk_step, remaining, abs_bearing, v_turn, v_dist)

        p_dist, d_theta = engine.physical_motion_for(v_dist, v_turn, dt)
        new_p = np.empty((batch, 2))
        new_h = np.empty(batch)
        resetting = engine.resetting
        # A step that would cross a physical edge forces a reset instead. Only
        # a step longer than the clearance can cross, so test just those rows.
        clearance = engine.clearance
        if pose(p, hp, p_dist, d_theta, clearance, active, resetting, walking, new_p, new_h, close):
            crossing = np.zeros(batch, dtype=bool)
            crossing[close] = segments_cross(edges, p[close], new_p[close])
            if np.count_nonzero(crossing):
                engine.begin_reset(crossing)
                resetting = engine.resetting
        ending = None
        if np.count_nonzero(resetting):
            reset_turn, ending = engine.reset_turn_for(turn_step)
            hold(p, hp, reset_turn, resetting, new_p, new_h)

        frame = engine.step(new_p, new_h, dt=dt, active=active, end_reset=ending)
        clock += 1
        if sink is not None:
            sink(slot_path, active, frame, new_p, new_h)

        n_finished = advance(
            active,
            resetting,
            walking,
            v_dist,
            remaining,
            abs_bearing,
            turn_step,
            k,
            goal,
            waypoints,
            n_wp,
            frame.reset,
            _STARTED,
            frame.alignment,
            p_dist,
            frame.virtual_distance,
            frame.curvature,
            per_second,
            totals.sums,
            totals.start,
            clock,
            max_frames,
            finished,
        )
        if n_finished:
            for s in np.flatnonzero(finished):
                r = results[int(slot_path[s])]
                totals.flush(int(s), r, clock)
                r.completed = bool(k[s] >= n_wp[s])
            load(finished)

    return [results[p.index] for p in paths]

"""The session engine: tracked physical poses in, rig poses and gains out.

Transport-free and batch-first. The WebSocket endpoint drives one engine per
headset with ``batch=1``; the simulator drives hundreds of simulated users in
one engine. Both go through :meth:`SessionEngine.step`, so an offline
simulation and a networked replay of the same path give the same trajectory.

Per frame, for every user::

    plan()  observe the state before the motion (six alignment rays), ask the
            controller for gains (cached until the next step)
    step()  integrate the virtual pose from the physical motion with those
            gains (arc_rdw.core.motion), or advance a reset in progress; then start a
            reset where the new physical pose is within ``trigger_distance`` of
            an edge and heading toward it (``trigger_delay`` frames later in
            the author's reading)

A reset turns the user the long way round to the resetter's target heading
while the view turns a full 360 deg; the virtual user does not move and its
heading ends exactly where it began.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from arc_rdw.core import step_kernel
from arc_rdw.core.controllers import (
    Controller,
    Observation,
    Redirection,
    check_reading,
    create_controller,
)
from arc_rdw.core.controllers.params import ParamSet, ParamValue, flag, ranged
from arc_rdw.core.geometry import (
    AlignmentRays,
    BoolArray,
    EdgeProximity,
    FloatArray,
    IntArray,
    edge_proximity,
    wrap_angle,
)
from arc_rdw.core.layouts import Layout
from arc_rdw.core.motion import gains, limits, physical_motion, time_steps
from arc_rdw.core.resets import ResetQuery, Resetter, create_resetter, side_order
from arc_rdw.core.step_kernel import STARTED, TIE_DISTANCE, advance, rigs, trigger
from arc_rdw.protocol.errors import EngineError

__all__ = ["EngineParams", "Frame", "Plan", "ResetEvent", "SessionEngine"]

TWO_PI = 2.0 * math.pi
#: A reset turn with at most one view step (and this slack, rad) left is on its last step.
_LAST_STEP_SLACK = 1e-9
#: SessionEngine attributes holding per-user arrays (first axis = user):
#: what :meth:`SessionEngine.take_rows` copies and :meth:`SessionEngine.put_rows` writes back.
_ROW_STATE = (
    "_p",
    "_hp",
    "_v",
    "_hv",
    "_first",
    "_resetting",
    "_reset_target",
    "_reset_dir",
    "_reset_total",
    "_reset_turned",
    "_reset_heading",
    "_forced",
    "_pending",
    "_clearance",
)


class ResetEvent(IntEnum):
    """What a frame did about resets, per user."""

    #: Not resetting.
    NONE = step_kernel.NONE
    #: A reset started on this frame (target heading and direction are set).
    STARTED = step_kernel.STARTED
    #: A reset is in progress.
    PROGRESS = step_kernel.PROGRESS
    #: The reset finished on this frame; the user may walk again.
    DONE = step_kernel.DONE


#: The empty mask that tells the compiled step "every row" (``active``) or
#: "no row" (``end_reset``).
_NO_ROWS = np.zeros(0, dtype=bool)


@dataclass(frozen=True, slots=True)
class EngineParams(ParamSet):
    """Constants and rules of the reset lifecycle, with the paper's defaults.

    The ``author`` reading is the author's simulator's trigger: the single
    nearest edge (no corner rule), one frame late, also tested on the frame a
    reset ends, and no seeding frame after a reset.
    """

    field_prefix: ClassVar[str] = "engine.params"

    #: Body radius 0.5 m plus a 0.2 m buffer: closer than this to a physical
    #: edge while heading toward it starts a reset.
    trigger_distance: float = ranged(
        0.7, 0.1, 3.0, "metres; the paper's body radius 0.5 plus a 0.2 buffer"
    )
    #: A reset is done when the remaining physical turn is at most this (rad).
    #: The simulated user lands exactly; a live session may allow a few degrees.
    reset_tolerance: float = ranged(1e-9, 0.0, 0.5, "radians; up to about 30 degrees")
    #: Ray distances are capped here (metres) so that a user outside the
    #: polygons (tracking beyond the mapped room) gets finite gains, never NaN.
    ray_cap: float = ranged(1e4, 10.0, 1e5, "metres; farther than any layout coordinate")
    #: At a convex corner (two edges equally near) the heading must go into
    #: both edges' lines to trigger; false: into the later edge's only.
    corner_rule: bool = flag(True, "false: the single nearest edge decides (author)")
    #: Frames between the trigger and the start of the reset.
    trigger_delay: int = ranged(
        0, 0, 1, "frames; the author's simulator starts one late", integer=True
    )
    #: Whether the trigger is tested on the frame a reset ends.
    trigger_on_reset_end: bool = flag(False, "true: tested as the reset ends (author)")
    #: Whether the frame after a reset seeds the controller (no redirection,
    #: as on a session's first frame).
    seed_after_reset: bool = flag(True, "false: only a path's first frame seeds (author)")
    #: How a simulated user turns in a reset (:meth:`SessionEngine.reset_turn_for`):
    #: its turning speed physically, landing on the target heading; or (the
    #: author's simulator) its turning speed in the view, the last view step
    #: at the controller's rotation gain, ending a few degrees off the target.
    reset_last_step_gain: bool = flag(
        False, "true: view steps, the last at the controller's gain (author; simulator only)"
    )

    readings: ClassVar[Mapping[str, Mapping[str, ParamValue]]] = {
        "author": {
            "corner_rule": False,
            "trigger_delay": 1,
            "trigger_on_reset_end": True,
            "seed_after_reset": False,
            "reset_last_step_gain": True,
        }
    }


@dataclass(frozen=True, slots=True)
class Plan:
    """The observation and the gains the next motion will get."""

    obs: Observation
    redirection: Redirection


@dataclass(frozen=True, slots=True)
class Frame:
    """Result of one :meth:`SessionEngine.step` for every user (arrays ``(B,)``).

    ``rig`` is ``(B, 3)``: the tracking space's pose in the virtual world as
    ``(x, y, heading)``, so that virtual = rig composed with physical. It is
    absolute, never a delta, so a client that missed a frame is still right.
    """

    rig: FloatArray
    virt_pos: FloatArray
    virt_heading: FloatArray
    #: Gains applied to this frame's motion (physical/virtual; curvature rad/m).
    translation: FloatArray
    curvature: FloatArray
    rotation: FloatArray
    #: A(Q) of the state before the motion, metres.
    alignment: FloatArray
    #: Virtual distance walked this frame, metres (0 during a reset).
    virtual_distance: FloatArray
    reset: NDArray[np.int8]  # ResetEvent values
    #: Physical heading the reset turns to (rad); NaN when not resetting.
    reset_target: FloatArray
    #: +1 counter-clockwise, -1 clockwise, 0 when not resetting.
    reset_direction: FloatArray
    #: Fraction of the reset turn done, in [0, 1]; NaN when not resetting.
    reset_progress: FloatArray


def _as_batch(
    value: FloatArray | float, batch: int, shape: tuple[int, ...], what: str
) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape == shape[1:] and arr.ndim < len(shape):
        arr = np.broadcast_to(arr, shape)
    if arr.shape != shape:
        raise EngineError(f"{what} must have shape {shape}, got {arr.shape}")
    if np.count_nonzero(np.isfinite(arr)) != arr.size:
        raise EngineError(f"{what} must be finite")
    return arr.copy()


def _mask(rows: BoolArray, batch: int, what: str) -> BoolArray:
    """``rows`` as one flag per user (the compiled step reads it unchecked)."""
    mask = np.asarray(rows, dtype=bool)
    if mask.shape != (batch,):
        raise EngineError(f"{what} must have shape ({batch},), got {mask.shape}")
    return mask


#: Physical edges as the compiled trigger reads them (see :func:`_trigger_edges`).
_TriggerEdges = tuple[
    FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray
]


def _trigger_edges(layout: Layout) -> _TriggerEdges:
    """The physical edges as the compiled trigger reads them: starts, vectors,
    squared lengths and left normals, one contiguous ``(E,)`` array each."""
    e = layout.physical.edges
    fields = (e.ax, e.ay, e.dx, e.dy, e.length_sq, e.left_normal[:, 0], e.left_normal[:, 1])
    ax, ay, dx, dy, length_sq, nx, ny = (np.ascontiguousarray(f, dtype=np.float64) for f in fields)
    return ax, ay, dx, dy, length_sq, nx, ny


class SessionEngine:
    """Redirected walking for ``batch`` users of one layout and one controller.

    Parameters
    ----------
    layout : Layout
    controller : Controller or str
        An instance created for this ``batch``, or a registry name.
    phys_pos, phys_heading : arrays ``(B, 2)``, ``(B,)``
        Starting physical poses (tracking-space frame, radians).
    virt_pos, virt_heading : arrays, optional
        Starting virtual poses; default the layout's virtual start.
    resetter : Resetter or str, optional
        Default: the controller's own (ARC's reset for ``arc`` and ``none``,
        reset-to-centre for ``s2c`` and ``apf``).
    params : EngineParams, optional
        Default: ``reading``'s.
    reading : str, optional
        The reading (``"paper"`` or ``"author"``) of whatever is given by name
        or left out; default the controller instance's, else ``"paper"``.
    """

    def __init__(
        self,
        layout: Layout,
        controller: Controller | str,
        *,
        phys_pos: FloatArray,
        phys_heading: FloatArray | float,
        virt_pos: FloatArray | None = None,
        virt_heading: FloatArray | float | None = None,
        resetter: Resetter | str | None = None,
        params: EngineParams | None = None,
        reading: str | None = None,
    ) -> None:
        pos = np.asarray(phys_pos, dtype=np.float64)
        batch = 1 if pos.ndim == 1 else int(pos.shape[0])
        self.batch = batch
        self.layout = layout
        if reading is None:
            reading = "paper" if isinstance(controller, str) else controller.reading
        check_reading(reading)
        if params is None:
            params = EngineParams.of_reading(reading)
        self.params = params
        if isinstance(controller, str):
            controller = create_controller(controller, layout, batch=batch, reading=reading)
        if controller.batch != batch:
            raise EngineError(f"controller was made for {controller.batch} users, not {batch}")
        self.controller = controller
        if resetter is None:
            resetter = controller.default_resetter
        self.resetter = (
            create_resetter(resetter, layout, reading=reading)
            if isinstance(resetter, str)
            else resetter
        )
        self._key: tuple[object, ...] | None = None
        start = layout.virtual_start
        self._p = np.zeros((batch, 2))
        self._hp = np.zeros(batch)
        self._v = np.zeros((batch, 2))
        self._hv = np.zeros(batch)
        self._first = np.ones(batch, dtype=bool)
        self._resetting = np.zeros(batch, dtype=bool)
        self._reset_target = np.full(batch, np.nan)
        self._reset_dir = np.zeros(batch)
        self._reset_total = np.ones(batch)
        self._reset_turned = np.zeros(batch)
        self._reset_heading = np.zeros(batch)
        #: Rows whose reset was started by begin_reset(); reported as STARTED
        #: by the next step.
        self._forced = np.zeros(batch, dtype=bool)
        #: Rows whose trigger fired and whose reset starts after
        #: ``params.trigger_delay`` more frames (the author's reading).
        self._pending = np.zeros(batch, dtype=bool)
        self._last_rays: tuple[FloatArray, FloatArray] | None = None
        self._rays = AlignmentRays(layout.physical.edges, layout.virtual.edges)
        self._clearance = np.full(batch, np.inf)
        #: The author's tie order of the physical edges (without the corner rule).
        self._side_rank: IntArray = (
            np.zeros(0, dtype=np.intp) if self.params.corner_rule else side_order(layout)
        )
        self._edges = _trigger_edges(layout)
        self._plan: Plan | None = None
        self.start_rows(
            np.ones(batch, dtype=bool),
            phys_pos=pos,
            phys_heading=phys_heading,
            virt_pos=np.array([start.x, start.y]) if virt_pos is None else virt_pos,
            virt_heading=start.heading if virt_heading is None else virt_heading,
        )

    # ------------------------------------------------------------------ state
    @property
    def phys_pos(self) -> FloatArray:
        return self._p.copy()

    @property
    def phys_heading(self) -> FloatArray:
        return self._hp.copy()

    @property
    def virt_pos(self) -> FloatArray:
        return self._v.copy()

    @property
    def virt_heading(self) -> FloatArray:
        return self._hv.copy()

    @property
    def clearance(self) -> FloatArray:
        """Distance of each physical position to the nearest physical edge,
        as of the last step (``inf`` before the first)."""
        return self._clearance.copy()

    @property
    def resetting(self) -> BoolArray:
        return self._resetting.copy()

    @property
    def reset_remaining(self) -> FloatArray:
        """Physical turn still to do in the reset direction (rad); 0 when not resetting."""
        return np.where(self._resetting, self._reset_total - self._reset_turned, 0.0)

    @property
    def reset_direction(self) -> FloatArray:
        """+1 counter-clockwise, -1 clockwise, 0 when not resetting."""
        return np.where(self._resetting, self._reset_dir, 0.0)

    def reset_turn_for(self, view_step: float) -> tuple[FloatArray, BoolArray | None]:
        """How a simulated user turns this frame in a reset: the physical heading
        change of each row (0 where not resetting), and the rows whose reset that
        turn ends, ``None`` if none (pass it to :meth:`step` as ``end_reset``).

        ``view_step`` is the user's turn per frame (turning speed x dt). By default
        the user turns that much physically and lands on the target heading, so
        the turn itself ends the reset. With ``reset_last_step_gain`` (the
        author's simulator) the *view* turns ``view_step`` per frame (physically
        ``view_step * total / 2 pi``) and the last view step is taken at the
        controller's rotation gain, as the author's code does; the heading then
        ends ``(gain - total / 2 pi) * view_step`` off the target, and the reset
        ends there all the same. A live headset turns as it likes; only the
        simulator and the replay's simulated user call this.
        """
        if not np.count_nonzero(self._resetting):
            return np.zeros(self.batch), None
        remaining = self.reset_remaining
        direction = self.reset_direction
        if not self.params.reset_last_step_gain:
            turn = np.minimum(remaining, view_step)
            turn *= direction
            return turn, None
        step = self._reset_total * (view_step / TWO_PI)
        turn = np.minimum(remaining, step)
        last = self._resetting & (remaining <= step + _LAST_STEP_SLACK)
        if not np.count_nonzero(last):
            turn *= direction
            return turn, None
        red = self.plan().redirection
        gain = np.where(direction >= 0.0, red.rotation_ccw, red.rotation_cw)
        np.copyto(turn, gain * view_step, where=last)
        turn *= direction
        return turn, last

    def rig(self) -> FloatArray:
        """``(B, 3)`` rig poses ``(x, y, heading)``: virtual = rig o physical."""
        rig = np.empty((self.batch, 3))
        rigs(self._p, self._hp, self._v, self._hv, rig)
        return rig

    def start_rows(
        self,
        rows: BoolArray,
        *,
        phys_pos: FloatArray,
        phys_heading: FloatArray | float,
        virt_pos: FloatArray,
        virt_heading: FloatArray | float,
    ) -> None:
        """(Re)start ``rows`` at the given poses with fresh controller state.

        Pose arguments are either full-batch arrays or one pose for all rows.
        """
        b = self.batch
        self._p[rows] = _as_batch(phys_pos, b, (b, 2), "phys_pos")[rows]
        self._hp[rows] = _as_batch(phys_heading, b, (b,), "phys_heading")[rows]
        self._v[rows] = _as_batch(virt_pos, b, (b, 2), "virt_pos")[rows]
        self._hv[rows] = _as_batch(virt_heading, b, (b,), "virt_heading")[rows]
        self._first[rows] = True
        self._resetting[rows] = False
        self._forced[rows] = False
        self._pending[rows] = False
        self._clearance[rows] = np.inf
        self._reset_target[rows] = np.nan
        self.controller.reset_rows(rows)
        self._plan = None

    # ------------------------------------------------------------- per frame
    def observe(self) -> Observation:
        """Alignment rays and A(Q) for the current state.

        Rows in a reset keep their last observation: no controller reads it
        there (the engine runs the reset), and the rays are most of a frame's
        cost, which matters when a simulated batch spends most frames resetting.
        """
        phys, virt, alignment = self._rays.observe(
            self._p,
            self._hp,
            self._v,
            self._hv,
            self.params.ray_cap,
            self._last_rays,
            self._resetting,
        )
        self._last_rays = (phys, virt)
        return Observation(
            phys_pos=self._p,
            phys_heading=self._hp,
            virt_pos=self._v,
            virt_heading=self._hv,
            phys_rays=phys,
            virt_rays=virt,
            alignment=alignment,
            first=self._first.copy(),
        )

    def plan(self) -> Plan:
        """Gains for the next motion, from the state before it (cached).

        A simulated walker reads these to produce the physical motion that
        realises its virtual intent (:meth:`physical_motion_for`).
        """
        if self._plan is None:
            obs = self.observe()
            self._plan = Plan(obs=obs, redirection=self.controller.plan(obs))
        return self._plan

    def physical_motion_for(
        self, virtual_dist: FloatArray, virtual_turn: FloatArray, dt: float
    ) -> tuple[FloatArray, FloatArray]:
        """Physical distance and heading change realising a virtual walk or turn
        under the planned gains (see :func:`arc_rdw.core.motion.physical_motion`)."""
        return physical_motion(self.plan().redirection, virtual_dist, virtual_turn, dt)

    def begin_reset(self, rows: BoolArray) -> None:
        """Start a reset now for ``rows`` (not already resetting) without moving.

        The simulator calls this when a step would cross a physical edge, so a
        simulated user never walks through a wall.
        """
        rows = rows & ~self._resetting
        if np.count_nonzero(rows):
            self._start_reset(rows, edge_proximity(self.layout.physical.edges, self._p))
            self._forced = self._forced | rows
            self._pending = self._pending & ~rows
            self._plan = None

    def step(
        self,
        phys_pos: FloatArray,
        phys_heading: FloatArray | float,
        *,
        dt: float | FloatArray,
        active: BoolArray | None = None,
        end_reset: BoolArray | None = None,
    ) -> Frame:
        """Advance every user (or the ``active`` ones) to a new tracked physical pose.

        ``dt`` (seconds) is one time step for all users or one per user.
        ``end_reset`` marks rows whose reset ends with this step whatever turn
        remains (a simulated user's last step, :meth:`reset_turn_for`).
        """
        b = self.batch
        new_p = _as_batch(phys_pos, b, (b, 2), "phys_pos")
        new_hp = _as_batch(phys_heading, b, (b,), "phys_heading")
        if isinstance(dt, np.ndarray):
            if dt.shape != (b,) or not bool(np.all(dt > 0.0) and np.isfinite(dt).all()):
                raise EngineError(f"dt must be positive seconds of shape ({b},), got {dt!r}")
        elif not (dt > 0.0 and math.isfinite(dt)):
            raise EngineError(f"dt must be a positive number of seconds, got {dt!r}")
        plan = self.plan()
        red = plan.redirection
        params = self.params
        every = _NO_ROWS if active is None else _mask(active, b, "active")
        ended = _NO_ROWS if end_reset is None else _mask(end_reset, b, "end_reset")
        v = np.empty((b, 2))
        hv = np.empty(b)
        applied = np.empty((3, b))
        vdist = np.empty(b)
        event = np.empty(b, dtype=np.int8)
        reset = np.empty((3, b))
        turned = np.empty(b, dtype=bool)
        rig = np.empty((b, 3))
        advance(
            self._p,
            self._hp,
            self._v,
            self._hv,
            new_p,
            new_hp,
            time_steps(dt),
            every,
            *gains(red),
            limits(red),
            red.exclusive,
            self._first,
            self._resetting,
            self._forced,
            ended,
            self._reset_dir,
            self._reset_total,
            self._reset_turned,
            self._reset_heading,
            self._reset_target,
            params.reset_tolerance,
            params.seed_after_reset,
            v,
            hv,
            applied,
            vdist,
            event,
            reset,
            turned,
            rig,
        )
        self.controller.commit(plan.obs, red, turned)
        self._p, self._hp, self._v, self._hv = new_p, new_hp, v, hv

        edges = self._edges
        grid = self.layout.physical.edges.grid
        if grid is None:
            clearance = np.empty(b)
        else:  # nearby edges only; sqrt is monotonic, so the root of the least square
            clearance = np.sqrt(grid.nearest(new_p[:, 0], new_p[:, 1])[1])
        start = np.zeros(b, dtype=bool)
        started = trigger(
            new_p,
            new_hp,
            clearance,
            grid is None,
            *edges,
            self._side_rank,
            event,
            self._resetting,
            self._pending,
            every,
            params.trigger_distance,
            params.trigger_on_reset_end,
            params.trigger_delay > 0,
            params.corner_rule,
            start,
        )
        self._clearance = clearance
        if started:
            self._start_reset(start, edge_proximity(self.layout.physical.edges, new_p))
            rows = start.nonzero()[0]
            event[rows] = STARTED
            reset[0, rows] = self._reset_target[rows]
            reset[1, rows] = self._reset_dir[rows]
            reset[2, rows] = np.clip(self._reset_turned[rows] / self._reset_total[rows], 0.0, 1.0)
        self._plan = None
        return Frame(
            rig=rig,
            virt_pos=v.copy(),
            virt_heading=hv.copy(),
            translation=applied[0],
            curvature=applied[1],
            rotation=applied[2],
            alignment=plan.obs.alignment,
            virtual_distance=vdist,
            reset=event,
            reset_target=reset[0],
            reset_direction=reset[1],
            reset_progress=reset[2],
        )

    # ------------------------------------------------------ rows of a bank
    def key(self) -> tuple[object, ...]:
        """Equal for engines whose users may share one engine's rows: the same
        layout, controller (class and parameters), resetter and engine
        parameters. Fixed for the engine's life, so computed once."""
        if self._key is None:
            self._key = (
                self.layout.digest,
                self.controller.key(),
                self.resetter.key(),
                self.params,
            )
        return self._key

    @classmethod
    def concatenated(cls, engines: Sequence[SessionEngine]) -> SessionEngine:
        """One engine holding the users of ``engines`` (equal :meth:`key`), in order.

        Each row starts in exactly the state it had in its own engine. Used
        to grow a bank of rows (:class:`arc_rdw.core.bank.EngineBank`).
        """
        key = engines[0].key()
        if any(e.key() is not key and e.key() != key for e in engines[1:]):
            raise EngineError(
                "engines concatenated must share layout, controller, parameters and resetter"
            )
        if any(e._plan is not None for e in engines):
            # Planning twice is not idempotent for every controller, and no
            # caller needs it: refuse rather than drop a cached plan.
            raise EngineError("an engine with a cached plan cannot be concatenated")
        rays = [e._last_rays for e in engines]
        merged = engines[0]._sharing(
            sum(e.batch for e in engines),
            engines[0].controller.merged([e.controller for e in engines]),
        )
        for name in _ROW_STATE:
            setattr(merged, name, np.concatenate([getattr(e, name) for e in engines]))
        if all(r is not None for r in rays):
            merged._last_rays = (
                np.concatenate([r[0] for r in rays if r is not None]),
                np.concatenate([r[1] for r in rays if r is not None]),
            )
        return merged

    def take_rows(self, rows: IntArray) -> SessionEngine:
        """An engine of copies of ``rows``' state (indices), to step or read them alone.

        Stepping it and handing it back with :meth:`put_rows` leaves those
        rows exactly as stepping them in an engine of their own would (users
        never interact); the rest are untouched.
        """
        if self._plan is not None:
            raise EngineError("rows cannot be taken from an engine with a cached plan")
        sub = self._sharing(len(rows), self.controller.take_rows(rows))
        for name in _ROW_STATE:
            setattr(sub, name, getattr(self, name)[rows])
        rays = self._last_rays
        if rays is not None:
            sub._last_rays = (rays[0][rows], rays[1][rows])
        return sub

    def put_rows(self, rows: IntArray, sub: SessionEngine) -> None:
        """Write ``sub``'s state (from :meth:`take_rows`) back into ``rows``."""
        if sub._plan is not None:
            raise EngineError("rows with a cached plan cannot be put back")
        for name in _ROW_STATE:
            getattr(self, name)[rows] = getattr(sub, name)
        self.controller.put_rows(rows, sub.controller)
        if sub._last_rays is not None:
            if self._last_rays is None:
                # Rows never observed are not resetting, so the next step
                # casts their rays again: any value stands in for them.
                self._last_rays = (
                    np.zeros((self.batch, sub._last_rays[0].shape[1])),
                    np.zeros((self.batch, sub._last_rays[1].shape[1])),
                )
            self._last_rays[0][rows] = sub._last_rays[0]
            self._last_rays[1][rows] = sub._last_rays[1]

    def step_rows(
        self,
        rows: IntArray,
        phys_pos: FloatArray,
        phys_heading: FloatArray,
        *,
        dt: FloatArray,
    ) -> Frame:
        """:meth:`step` for ``rows`` (indices) only, the others left as they are.

        Rows of the arguments and of the frame follow ``rows``. The server
        keeps every headset on a layout and controller in one engine's rows
        and steps those with a pose waiting at once, because a step costs
        mostly per call, not per user; copying the rows out and back costs
        a few numpy calls however many users there are.
        """
        sub = self.take_rows(rows)
        frame = sub.step(phys_pos, phys_heading, dt=dt)
        self.put_rows(rows, sub)
        return frame

    def _sharing(self, batch: int, controller: Controller) -> SessionEngine:
        """A new engine of ``batch`` rows sharing everything but the row state,
        which the caller sets."""
        engine = self.__class__.__new__(self.__class__)
        engine.batch = batch
        engine.layout, engine.params, engine.resetter = self.layout, self.params, self.resetter
        engine.controller = controller
        engine._key = self._key
        engine._rays = self._rays  # per layout, not per user
        engine._side_rank = self._side_rank
        engine._edges = self._edges
        engine._last_rays = None
        engine._plan = None
        return engine

    # ------------------------------------------------------------- internals
    def _start_reset(self, rows: BoolArray, prox: EdgeProximity) -> None:
        idx = rows.nonzero()[0]
        distance = prox.distances(idx)
        heading, virt_heading = self._hp[idx], self._hv[idx]
        query = ResetQuery(
            phys_pos=self._p[idx],
            phys_heading=heading,
            virt_pos=self._v[idx],
            virt_heading=virt_heading,
            normals=prox.normals(idx),
            distance=distance,
            tied=distance <= distance.min(axis=1)[:, None] + TIE_DISTANCE,
            close=distance < self.params.trigger_distance,
        )
        target = self.resetter.target_heading(query)
        short = wrap_angle(target - heading)
        # The long way round: opposite to the short way (a full turn when aligned).
        self._reset_dir[idx] = np.where(short > 0.0, -1.0, 1.0)
        self._reset_total[idx] = TWO_PI - np.abs(short)
        self._reset_turned[idx] = 0.0
        self._reset_target[idx] = wrap_angle(target)
        self._reset_heading[idx] = virt_heading
        self._resetting = self._resetting | rows

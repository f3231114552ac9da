"""Steer-to-centre (Hodgson et al.), as in the Redirected Walking Toolkit.

Steers toward the physical centre (the boundary's centroid, or the nearest
point of free space with room around it when an obstacle covers the centroid:
:func:`~arc_rdw.core.controllers.centre.free_centre`). When the centre
is 160 deg or more behind the user, a temporary target 4 m away at 90 deg on
the centre's side is used until the bearing to the centre falls below 160 deg,
so the user is not asked to turn the long way round a full circle.

Deviation from the toolkit, in ``docs/specification.md`` ("S2C"): the toolkit
smooths the injected rotation *angle* of each frame; here the signed, damped
steering signal ``s in [-1, 1]`` is smoothed (same weights) and the gains are
derived from it. That keeps the gains a function of the state before the
motion, which the engine and the simulated walker both need, and gives the
same steady-state behaviour.

The ``author`` reading is the author's own baseline code: the target 5 m to
the side recomputed every frame, rotation gains 1.35 toward the target's side
and 0.81 away, undamped; curvature 7.5 deg per metre times the mean of a
linear heading and distance damping; no smoothing, thresholds or caps; and the
centroid as the target even inside an obstacle.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from arc_rdw.core.compiled import compiled
from arc_rdw.core.controllers.arc import RADIUS_WHY
from arc_rdw.core.controllers.base import Controller, ControllerParams, Observation, Redirection
from arc_rdw.core.controllers.centre import free_centre
from arc_rdw.core.controllers.params import ParamValue, flag, ranged
from arc_rdw.core.geometry import BoolArray, FloatArray

__all__ = ["S2CController", "S2CParams"]


#: S2C's author reading: rotation gains of 1.35 toward the target and 0.81 away.
_AUTHOR_WITH = 1.0 - 1.0 / 1.35
_AUTHOR_AGAINST = 1.0 / 0.81 - 1.0
#: 7.5 deg of curvature per second at the simulated 1 m/s, as a radius (metres).
_AUTHOR_RADIUS = 180.0 / (7.5 * math.pi)
_RATE_WHY = "deg/s; the toolkit's value, bounded by what a person turns in place"


@dataclass(frozen=True, slots=True)
class S2CParams(ControllerParams):
    """S2C's constants, with the toolkit's defaults."""

    #: Radius of the curvature gain, metres.
    curvature_radius: float = ranged(7.5, 2.5, 100.0, RADIUS_WHY)
    #: Walking speed below which no curvature is injected, m/s.
    min_walk_speed: float = ranged(0.2, 0.0, 1.0, "m/s; the toolkit's 0.2, at most a slow walk")
    #: Cap on injected curvature rotation, deg/s.
    max_curvature_rate_deg: float = ranged(15.0, 0.0, 90.0, _RATE_WHY)
    #: Fraction of the head turn injected when turning with the steering direction.
    rotation_with: float = ranged(0.49, 0.0, 0.5, "the toolkit's 0.49 (a gain of 1.96) at most")
    #: Fraction of the head turn injected when turning against it.
    rotation_against: float = ranged(
        0.2, 0.0, 0.5, "the toolkit's 0.2 (a gain of 0.83), 0.5 at most"
    )
    #: Head-turn rate below which no rotation is injected, deg/s.
    min_turn_rate_deg: float = ranged(1.5, 0.0, 90.0, _RATE_WHY)
    #: Cap on injected rotation, deg/s.
    max_rotation_rate_deg: float = ranged(30.0, 0.0, 180.0, _RATE_WHY)
    #: Bearing at which the temporary target takes over, deg.
    temporary_target_bearing_deg: float = ranged(
        160.0, 90.0, 180.0, "degrees behind the user; the toolkit's 160"
    )
    #: Distance of the temporary target, metres.
    temporary_target_distance: float = ranged(4.0, 0.5, 20.0, "metres; the toolkit's 4")
    #: Whether the temporary target is kept until the bearing to the centre
    #: falls below the threshold (the toolkit); false recomputes it every frame.
    temporary_target_memory: bool = flag(True, "false: recomputed every frame (author)")
    #: Bearing below which steering is damped, deg.
    bearing_damping_deg: float = ranged(45.0, 1.0, 180.0, "degrees; the toolkit's 45")
    #: Distance to the target below which steering is damped, metres.
    distance_damping: float = ranged(1.25, 0.01, 10.0, "metres; the toolkit's 1.25")
    #: Combine the dampings as the mean of linear ramps (the author's code)
    #: instead of the product of a sine ramp and a linear one (the toolkit).
    mean_damping: bool = flag(False, "true: mean of |bearing|/45 and distance/1.25 (author)")
    #: Whether the rotation gains are damped with the steering signal.
    damp_rotation: bool = flag(True, "false: full rotation gains every turn (author)")
    #: Whether the toolkit's speed thresholds, rate caps and "larger injection
    #: only" apply.
    toolkit_limits: bool = flag(True, "false: no thresholds, caps or exclusivity (author)")
    #: Weight of the *new* proposal in the smoothing (0.125: 0.875 previous).
    smoothing: float = ranged(0.125, 0.01, 1.0, "a weight; 1 is no smoothing (author)")
    #: Aim at a point in free space when the centroid is not (see
    #: :func:`~arc_rdw.core.controllers.centre.free_centre`).
    aim_at_free_space: bool = flag(True, "false: always the boundary's centroid (author)")

    #: The author's baseline code.
    readings: ClassVar[Mapping[str, Mapping[str, ParamValue]]] = {
        "author": {
            "temporary_target_distance": 5.0,
            "temporary_target_memory": False,
            "mean_damping": True,
            "damp_rotation": False,
            "toolkit_limits": False,
            "smoothing": 1.0,
            "rotation_with": _AUTHOR_WITH,
            "rotation_against": _AUTHOR_AGAINST,
            "curvature_radius": _AUTHOR_RADIUS,
            "aim_at_free_space": False,
        }
    }


class S2CController(Controller):
    """Steer-to-centre for a batch of users.

    A frame's plan is two compiled per-row loops around numpy's ``arctan2``
    (:func:`_target_kernel`, then :func:`_gains_kernel`): the arithmetic is
    a few dozen small operations per row, which as numpy calls cost more
    than the work at one headset, and ``arctan2`` stays numpy's because
    numba's (libm's) differs from numpy's in the last bit.
    """

    name = "s2c"
    default_resetter = "reset-to-center"
    row_state = ("_steer", "_temp_active", "_temp_target")
    params: S2CParams

    def reset_rows(self, rows: BoolArray) -> None:
        if not hasattr(self, "_steer"):
            self._steer = np.zeros(self.batch)
            self._temp_active = np.zeros(self.batch, dtype=bool)
            self._temp_target = np.zeros((self.batch, 2))
            env = self.layout.physical
            centre = free_centre(env) if self.params.aim_at_free_space else env.centre
            self._centre = np.asarray(centre, dtype=np.float64)
        self._steer[rows] = 0.0
        self._temp_active[rows] = False

    def plan(self, obs: Observation) -> Redirection:
        p = self.params
        # The vector to the centre, then (rows whose centre is behind) to the
        # temporary target, written over it; arctan2 is taken again only if
        # some row aims at a temporary target (the others' inputs are unchanged).
        to_t = self._centre - obs.phys_pos
        to_centre = np.arctan2(to_t[:, 1], to_t[:, 0])
        behind = _target_kernel()(
            obs.phys_pos,
            obs.phys_heading,
            to_centre,
            to_t,
            self._temp_active,
            self._temp_target,
            math.radians(p.temporary_target_bearing_deg),
            p.temporary_target_distance,
            p.temporary_target_memory,
        )
        to_target = np.arctan2(to_t[:, 1], to_t[:, 0]) if behind else to_centre
        gains = np.empty((4, obs.batch))
        _gains_kernel()(
            to_target,
            obs.phys_heading,
            to_t,
            obs.first,
            self._steer,
            p.mean_damping,
            math.radians(p.bearing_damping_deg),
            p.distance_damping,
            p.smoothing,
            p.damp_rotation,
            p.rotation_with,
            p.rotation_against,
            p.curvature_radius,
            gains,
        )
        translation, curvature, ccw, cw = gains
        if not p.toolkit_limits:
            return Redirection(
                translation=translation, curvature=curvature, rotation_ccw=ccw, rotation_cw=cw
            )
        return Redirection(
            translation=translation,
            curvature=curvature,
            rotation_ccw=ccw,
            rotation_cw=cw,
            min_walk_speed=p.min_walk_speed,
            max_curvature_rate=math.radians(p.max_curvature_rate_deg),
            min_turn_rate=math.radians(p.min_turn_rate_deg),
            max_rotation_rate=math.radians(p.max_rotation_rate_deg),
            exclusive=True,
        )


@functools.cache
def _target_kernel() -> Callable[..., int]:
    """The compiled choice of target, built on first use: per row, the
    bearing to the centre from its ``arctan2``; with the centre
    ``temporary_target_bearing_deg`` or more behind, a temporary target
    ``temporary_target_distance`` away at 90 deg on the centre's side (kept
    while the centre stays behind, with ``temporary_target_memory``), and
    ``to_t`` (the vector to the centre on entry) replaced by the vector to
    it. Updates the temporary-target state in place; returns how many rows
    aim at a temporary target. Each operation is numpy's, in numpy's order
    (see :func:`~arc_rdw.core.geometry.wrap_angle`)."""

    @compiled
    def target(
        pos: FloatArray,
        heading: FloatArray,
        to_centre: FloatArray,
        to_t: FloatArray,
        active: BoolArray,
        temp: FloatArray,
        behind_from: float,
        distance: float,
        memory: bool,
    ) -> int:
        pi = math.pi
        two_pi = 2.0 * math.pi
        behind_rows = 0
        for i in range(heading.shape[0]):
            bearing = (to_centre[i] - heading[i] + pi) % two_pi - pi
            behind = abs(bearing) >= behind_from
            if behind and not (memory and active[i]):
                side = 1.0 if bearing >= 0.0 else -1.0
                angle = heading[i] + side * (pi / 2)
                temp[i, 0] = math.cos(angle) * distance + pos[i, 0]
                temp[i, 1] = math.sin(angle) * distance + pos[i, 1]
            active[i] = behind
            if behind:
                to_t[i, 0] = temp[i, 0] - pos[i, 0]
                to_t[i, 1] = temp[i, 1] - pos[i, 1]
                behind_rows += 1
        return behind_rows

    return target


@functools.cache
def _gains_kernel() -> Callable[..., None]:
    """The compiled steering and gains, built on first use: per row, the
    signed steering signal toward the target (its bearing from its
    ``arctan2``, damped by bearing and distance, smoothed into ``steer`` in
    place, zero on a row's first frame) and from it the gains, written to
    ``gains`` rows translation, curvature, counter-clockwise and clockwise
    rotation. Each operation is numpy's, in numpy's order."""

    @compiled
    def gains(
        to_target: FloatArray,
        heading: FloatArray,
        to_t: FloatArray,
        first: BoolArray,
        steer: FloatArray,
        mean_damping: bool,
        damp_limit: float,
        damp_distance: float,
        smoothing: float,
        damp_rotation: bool,
        rotation_with: float,
        rotation_against: float,
        radius: float,
        out: FloatArray,
    ) -> None:
        pi = math.pi
        two_pi = 2.0 * math.pi
        keep = 1.0 - smoothing
        for i in range(heading.shape[0]):
            bearing = (to_target[i] - heading[i] + pi) % two_pi - pi
            dist = math.hypot(to_t[i, 0], to_t[i, 1])
            mag = abs(bearing)
            if mean_damping:  # np.minimum's ramps: NaN stays NaN
                ramp = mag / damp_limit
                if ramp > 1.0:
                    ramp = 1.0
                near = dist / damp_distance
                if near > 1.0:
                    near = 1.0
                damp = 0.5 * (ramp + near)
            else:
                damp = 1.0 if mag >= damp_limit else math.sin(mag * (0.5 * pi) / damp_limit)
                if dist < damp_distance:
                    damp = damp * (dist / damp_distance)
            if bearing > 0.0:
                sign = 1.0
            elif bearing < 0.0:
                sign = -1.0
            else:
                sign = bearing  # 0.0 or NaN, as np.sign (a wrapped angle is never -0.0)
            s = 0.0 if first[i] else steer[i] * keep + sign * damp * smoothing
            steer[i] = s
            strength = abs(s) if damp_rotation else 1.0 if s != 0.0 else 0.0
            toward = 1.0 / (1.0 - strength * rotation_with)
            away = 1.0 / (strength * rotation_against + 1.0)
            out[0, i] = 1.0
            out[1, i] = s / radius
            out[2, i] = toward if s >= 0.0 else away
            out[3, i] = away if s >= 0.0 else toward

    return gains

"""Applying gains to motion, in one place, both ways.

:func:`virtual_motion` maps a tracked physical motion to the virtual motion
it produces under a :class:`~arc_rdw.core.controllers.Redirection` (a live session).
:func:`physical_motion` is its inverse for a simulated walker that either
walks or turns in a frame: the physical motion that realises a virtual intent
exactly, as the paper's simulator does (``physical = gain * virtual``).
Keeping both here is what makes an offline simulation and a networked replay
of the same path produce the same trajectory.

Decomposition of a frame's head rotation ``dtheta``: the part explained by
curvature (``curvature * virtual_distance``) is removed first; the rest is the
user's own turn, to which the rotation gain applies::

    virtual_distance = physical_distance / translation
    virtual_turn     = (dtheta - curvature * virtual_distance) / rotation

The rules are written once, for one user (:func:`virtual_motion_one`,
:func:`physical_motion_one`), and compiled (:mod:`arc_rdw.core.compiled`):
the engine's compiled step calls them for each row, and the batch functions
here loop them over a batch.
"""

from __future__ import annotations

import math

import numpy as np

from arc_rdw.core.compiled import compiled
from arc_rdw.core.controllers.base import Redirection
from arc_rdw.core.geometry import FloatArray

__all__ = [
    "gains",
    "limits",
    "physical_motion",
    "physical_motion_one",
    "time_steps",
    "virtual_motion",
    "virtual_motion_one",
]


@compiled
def _curvature_injection(
    curvature: float,
    virtual_dist: float,
    phys_dist: float,
    dt: float,
    min_walk_speed: float,
    max_curvature_rate: float,
) -> float:
    """Heading change injected by curvature over ``virtual_dist`` metres: none
    below the walking-speed threshold, at most the rate cap."""
    inj = curvature * virtual_dist
    if min_walk_speed > 0.0 and phys_dist < min_walk_speed * dt:
        inj = 0.0
    if math.isfinite(max_curvature_rate):
        cap = max_curvature_rate * dt
        inj = max(inj, -cap)
        inj = min(inj, cap)
    return inj


@compiled
def _rotation_injection(
    ccw: float, cw: float, turn: float, dt: float, min_turn_rate: float, max_rotation_rate: float
) -> float:
    """Heading change injected into a head turn of ``turn`` rad by the gain of
    its direction: none below the turn-rate threshold, at most the rate cap."""
    gain = ccw if turn >= 0.0 else cw
    inj = (1.0 - 1.0 / gain) * turn
    if min_turn_rate > 0.0 and abs(turn) < min_turn_rate * dt:
        inj = 0.0
    if math.isfinite(max_rotation_rate):
        cap = max_rotation_rate * dt
        inj = max(inj, -cap)
        inj = min(inj, cap)
    return inj


@compiled
def virtual_motion_one(
    translation: float,
    curvature: float,
    ccw: float,
    cw: float,
    phys_dist: float,
    dtheta: float,
    dt: float,
    min_walk_speed: float,
    max_curvature_rate: float,
    min_turn_rate: float,
    max_rotation_rate: float,
    exclusive: bool,
) -> tuple[float, float]:
    """Virtual distance and turn of one user's physical motion under its gains
    (the gain arguments are one row of a :class:`Redirection`)."""
    vdist = phys_dist / translation
    c_inj = _curvature_injection(
        curvature, vdist, phys_dist, dt, min_walk_speed, max_curvature_rate
    )
    if exclusive:  # only the larger of the two injections (the toolkit's rule)
        r_inj = _rotation_injection(ccw, cw, dtheta, dt, min_turn_rate, max_rotation_rate)
        if abs(c_inj) >= abs(r_inj):
            r_inj = c_inj
        return vdist, dtheta - r_inj
    own_turn = dtheta - c_inj
    return vdist, own_turn - _rotation_injection(
        ccw, cw, own_turn, dt, min_turn_rate, max_rotation_rate
    )


@compiled
def physical_motion_one(
    translation: float,
    curvature: float,
    ccw: float,
    cw: float,
    virtual_dist: float,
    virtual_turn: float,
    dt: float,
    min_walk_speed: float,
    max_curvature_rate: float,
    min_turn_rate: float,
    max_rotation_rate: float,
) -> tuple[float, float]:
    """Physical distance and heading change realising one user's virtual walk
    (``virtual_turn == 0``) or turn in place (``virtual_dist == 0``)."""
    phys_dist = translation * virtual_dist
    if virtual_dist > 0.0:
        walk_turn = _curvature_injection(
            curvature, phys_dist / translation, phys_dist, dt, min_walk_speed, max_curvature_rate
        )
        return phys_dist, walk_turn
    # Turning in place: solve  dtheta - r_inj(dtheta) = virtual_turn.
    phi = virtual_turn
    turn = (ccw if phi >= 0.0 else cw) * phi  # uncapped solution
    if math.isfinite(max_rotation_rate):
        cap = max_rotation_rate * dt
        injected = turn - phi
        if abs(injected) > cap:
            turn = (cap if injected > 0.0 else -cap) + phi
    if min_turn_rate > 0.0 and abs(phi) < min_turn_rate * dt:
        # Below the threshold nothing is injected, so the head turn is the virtual turn.
        turn = phi
    return phys_dist, turn


def gains(red: Redirection) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The per-user gains as the compiled loops take them: translation,
    curvature, counter-clockwise and clockwise rotation."""
    return red.translation, red.curvature, red.rotation_ccw, red.rotation_cw


def limits(red: Redirection) -> FloatArray:
    """The redirection's speed thresholds and rate caps as the compiled loops
    read them: ``min_walk_speed, max_curvature_rate, min_turn_rate,
    max_rotation_rate``."""
    return np.array(
        [red.min_walk_speed, red.max_curvature_rate, red.min_turn_rate, red.max_rotation_rate]
    )


def _floats(values: FloatArray) -> FloatArray:
    return np.ascontiguousarray(values, dtype=np.float64)


def time_steps(dt: float | FloatArray) -> FloatArray:
    """``dt`` (one step for all users, or one per user) as the array the
    compiled loops read: ``(1,)`` for one step, else ``(B,)``."""
    if isinstance(dt, np.ndarray):
        return np.ascontiguousarray(dt, dtype=np.float64)
    return np.array([dt], dtype=np.float64)


@compiled
def _virtual_batch(
    translation: FloatArray,
    curvature: FloatArray,
    ccw: FloatArray,
    cw: FloatArray,
    phys_dist: FloatArray,
    dtheta: FloatArray,
    dts: FloatArray,
    limits: FloatArray,
    exclusive: bool,
    vdist: FloatArray,
    vturn: FloatArray,
) -> None:
    stride = 0 if dts.shape[0] == 1 else 1
    for i in range(phys_dist.shape[0]):
        vdist[i], vturn[i] = virtual_motion_one(
            translation[i],
            curvature[i],
            ccw[i],
            cw[i],
            phys_dist[i],
            dtheta[i],
            dts[i * stride],
            limits[0],
            limits[1],
            limits[2],
            limits[3],
            exclusive,
        )


@compiled
def _physical_batch(
    translation: FloatArray,
    curvature: FloatArray,
    ccw: FloatArray,
    cw: FloatArray,
    virtual_dist: FloatArray,
    virtual_turn: FloatArray,
    dts: FloatArray,
    limits: FloatArray,
    phys_dist: FloatArray,
    turn: FloatArray,
) -> None:
    stride = 0 if dts.shape[0] == 1 else 1
    for i in range(virtual_dist.shape[0]):
        phys_dist[i], turn[i] = physical_motion_one(
            translation[i],
            curvature[i],
            ccw[i],
            cw[i],
            virtual_dist[i],
            virtual_turn[i],
            dts[i * stride],
            limits[0],
            limits[1],
            limits[2],
            limits[3],
        )


def virtual_motion(
    red: Redirection, phys_dist: FloatArray, dtheta: FloatArray, dt: float | FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Virtual distance and virtual turn for a physical motion.

    Parameters
    ----------
    red : Redirection
        Gains planned from the state before the motion, ``(B,)`` each.
    phys_dist : (B,) array
        Length of the physical displacement, metres.
    dtheta : (B,) array
        Physical heading change, radians, wrapped to ``[-pi, pi)``.
    dt : float or (B,) array
        Frame duration, seconds (only the rate thresholds and caps use it).

    Returns
    -------
    (virtual_distance, virtual_turn) : two (B,) arrays
    """
    n = phys_dist.shape[0]
    vdist, vturn = np.empty(n), np.empty(n)
    motion = (_floats(phys_dist), _floats(dtheta), time_steps(dt), limits(red))
    _virtual_batch(*gains(red), *motion, bool(red.exclusive), vdist, vturn)
    return vdist, vturn


def physical_motion(
    red: Redirection, virtual_dist: FloatArray, virtual_turn: FloatArray, dt: float | FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Physical distance and heading change that realise a virtual intent.

    Each row must either walk (``virtual_turn == 0``) or turn in place
    (``virtual_dist == 0``), as the paper's simulated user does; then
    ``virtual_motion(red, *physical_motion(red, vd, vt, dt), dt)`` returns
    ``(vd, vt)`` up to rounding.
    """
    n = virtual_dist.shape[0]
    phys_dist, turn = np.empty(n), np.empty(n)
    intent = (_floats(virtual_dist), _floats(virtual_turn), time_steps(dt), limits(red))
    _physical_batch(*gains(red), *intent, phys_dist, turn)
    return phys_dist, turn

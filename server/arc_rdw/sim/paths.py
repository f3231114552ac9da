"""Azmandian-style random virtual paths and random legal physical starts.

Every draw comes from a generator seeded by ``(seed, path index, purpose)``,
so path ``i`` of seed ``s`` is the same whatever controller walks it, however
many paths are run, and however the work is split over processes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arc_rdw.core.geometry import (
    FloatArray,
    IntArray,
    in_free_space,
    nearest_edge,
    segment_edge_distances,
)
from arc_rdw.core.layouts import Environment, Layout
from arc_rdw.protocol.errors import SimulationError

__all__ = ["PathSpec", "WalkerParams", "generate_path", "physical_start", "rng_for"]

_PATH_STREAM = 0
_START_STREAM = 1
#: Candidates drawn per rejection-sampling round (vectorised; deterministic).
_BLOCK = 64
#: Rounds before giving up on a waypoint or a start: the layout leaves no room.
_MAX_ROUNDS = 2_000


@dataclass(frozen=True, slots=True)
class WalkerParams:
    """The simulated user of the paper (Azmandian et al.'s path model)."""

    #: Frame duration, seconds.
    dt: float = 0.05
    #: Walking speed, m/s.
    walk_speed: float = 1.0
    #: Turning speed, rad/s (90 deg/s).
    turn_speed: float = math.pi / 2
    #: Leg length range, metres.
    min_leg: float = 2.0
    max_leg: float = 6.0
    #: A waypoint (and the physical start) keeps more than this from every edge.
    clearance: float = 0.7
    #: Half-width of the corridor around a leg that must be free of edges.
    leg_half_width: float = 0.5


@dataclass(frozen=True, slots=True)
class PathSpec:
    """One simulated path: its virtual waypoints and physical start."""

    index: int
    waypoints: FloatArray  # (N, 2)
    phys_start: FloatArray  # (2,)


def rng_for(seed: int, index: int, stream: int) -> np.random.Generator:
    """The generator for one path's waypoints (stream 0) or start (stream 1)."""
    return np.random.default_rng(np.random.SeedSequence([seed, index, stream]))


def generate_path(
    env: Environment,
    start: FloatArray,
    n_waypoints: int,
    rng: np.random.Generator,
    params: WalkerParams,
) -> FloatArray:
    """``n_waypoints`` collision-free virtual waypoints ``(N, 2)`` from ``start``.

    Each waypoint lies ``U[min_leg, max_leg]`` away in a direction ``U[-pi, pi)``
    from the previous one, in free space more than ``clearance`` from every
    edge, and the leg widened by ``leg_half_width`` on each side touches no
    edge. Candidates are drawn in blocks and the first valid one is taken.
    """
    points = np.empty((n_waypoints, 2))
    prev = np.asarray(start, dtype=np.float64)
    for k in range(n_waypoints):
        for _ in range(_MAX_ROUNDS):
            dist = rng.uniform(params.min_leg, params.max_leg, _BLOCK)
            ang = rng.uniform(-math.pi, math.pi, _BLOCK)
            cand = prev + np.stack([dist * np.cos(ang), dist * np.sin(ang)], axis=1)
            ok = in_free_space(env.edges, cand)
            ok &= nearest_edge(env.edges, cand).distance > params.clearance
            chosen = _first_clear_leg(env, prev, cand, np.flatnonzero(ok), params.leg_half_width)
            if chosen >= 0:
                prev = cand[chosen]
                break
        else:
            raise SimulationError(
                f"no valid waypoint {k} after {_MAX_ROUNDS * _BLOCK} candidates: the virtual "
                "environment leaves no room for the path model"
            )
        points[k] = prev
    return points


def _first_clear_leg(
    env: Environment, prev: FloatArray, cand: FloatArray, rows: IntArray, half_width: float
) -> int:
    """The first of the candidates ``rows`` whose leg from ``prev`` keeps more than
    ``half_width`` from every edge, or -1.

    The leg test is most of a path's making, and the first candidate usually
    passes it, so that one is tested alone and the rest only if it fails. A
    leg's distances do not depend on the others tested with it, so the choice
    is the one testing every candidate at once would make.
    """
    for part in (rows[:1], rows[1:]):
        if part.size:
            starts = np.broadcast_to(prev, (part.size, 2))
            clear = segment_edge_distances(env.edges, starts, cand[part]).min(axis=1) > half_width
            if clear.any():
                return int(part[np.argmax(clear)])
    return -1


def physical_start(env: Environment, rng: np.random.Generator, params: WalkerParams) -> FloatArray:
    """A uniform random point of physical free space more than ``clearance`` from every edge."""
    minx, miny, maxx, maxy = env.bounds
    for _ in range(_MAX_ROUNDS):
        cand = np.stack([rng.uniform(minx, maxx, _BLOCK), rng.uniform(miny, maxy, _BLOCK)], axis=1)
        ok = in_free_space(env.edges, cand)
        ok &= nearest_edge(env.edges, cand).distance > params.clearance
        if ok.any():
            return np.asarray(cand[int(np.argmax(ok))])
    raise SimulationError("no physical start more than the clearance away from every edge")


def make_paths(
    layout: Layout,
    *,
    seed: int,
    indices: range | list[int],
    n_waypoints: int,
    params: WalkerParams,
) -> list[PathSpec]:
    """The paths with the given indices (each independent of the others)."""
    start = np.array([layout.virtual_start.x, layout.virtual_start.y])
    out = []
    for i in indices:
        wps = generate_path(
            layout.virtual, start, n_waypoints, rng_for(seed, i, _PATH_STREAM), params
        )
        phys = physical_start(layout.physical, rng_for(seed, i, _START_STREAM), params)
        out.append(PathSpec(index=i, waypoints=wps, phys_start=phys))
    return out

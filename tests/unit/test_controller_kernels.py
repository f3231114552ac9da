"""ARC's and APF's compiled kernels against their rules, bit for bit.

Each reference below is the controller's rule written plainly in numpy, with
the floating-point operations in the order the rule states them, so the
kernels (``arc_rdw.core.controllers.kernels``) must match it exactly, not
approximately: a kernel that reorders a sum, fuses a multiply-add or clamps
NaN differently fails here. Observations are seeded random, with the edge
cases the rules single out (idle rows, equal sides, unchanged alignment, a
virtual wall touching, zero force, tied nearest edges).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from arc_rdw.core.controllers import ApfController, ArcController, ArcParams, create_controller
from arc_rdw.core.controllers.apf import RepulsionSources, repulsive_force
from arc_rdw.core.controllers.base import Observation
from arc_rdw.core.geometry import EdgeSet, FloatArray, IntArray, wrap_angle
from arc_rdw.core.layouts import Layout, load_layout


@pytest.fixture(scope="module")
def paper_c() -> Layout:
    return load_layout("paper-c")


def bits(a: FloatArray) -> bytes:
    """The exact bits of ``a`` (so -0.0 differs from 0.0 and NaN equals NaN)."""
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()


def observation(rng: np.random.Generator, batch: int, pos: FloatArray | None = None) -> Observation:
    """Random rays with ties and zeros among them, some rows aligned or first."""
    levels = np.array([0.0, 0.5, 1.0, 2.0, 8.0])
    phys = np.where(rng.random((batch, 3)) < 0.3, rng.choice(levels, (batch, 3)), 0.0)
    phys += rng.uniform(0.0, 8.0, (batch, 3)) * (phys == 0.0)
    virt = np.where(rng.random((batch, 3)) < 0.3, phys, rng.uniform(0.0, 8.0, (batch, 3)))
    virt[rng.random(batch) < 0.1, 0] = 0.0  # a virtual wall touching ahead
    alignment = np.abs(phys - virt).sum(axis=1)
    alignment[rng.random(batch) < 0.1] = 0.05  # under the tolerance
    return Observation(
        phys_pos=rng.uniform(-4.0, 4.0, (batch, 2)) if pos is None else pos,
        phys_heading=rng.uniform(-4.0, 4.0, batch),
        virt_pos=np.zeros((batch, 2)),
        virt_heading=np.zeros(batch),
        phys_rays=phys,
        virt_rays=virt,
        alignment=alignment,
        first=rng.random(batch) < 0.1,
    )


def arc_reference(
    p: ArcParams, obs: Observation, prev_alignment: FloatArray, prev_rotation: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """ARC's translation, curvature and rotation gains (docs/specification.md, "ARC per frame")."""
    d_p, d_v, a = obs.phys_rays, obs.virt_rays, obs.alignment
    translation = np.minimum(
        np.maximum(d_p[:, 0] / np.maximum(d_v[:, 0], 1e-9), p.min_translation), p.max_translation
    )
    left, right = d_p[:, 1] - d_v[:, 1], d_p[:, 2] - d_v[:, 2]
    side = np.sign(left - right)
    curvature = (np.minimum(np.abs(np.where(side > 0, left, right)), 1.0) * side) / (
        p.curvature_radius
    )
    equal = p.max_rotation if p.equal_counts_as_better else 1.0
    target = np.where(
        a > prev_alignment, p.min_rotation, np.where(a < prev_alignment, p.max_rotation, equal)
    )
    w = p.rotation_smoothing
    rotation = prev_rotation * w + target * (1.0 - w)
    idle = obs.first | (a < p.alignment_tolerance)
    return (
        np.where(idle, 1.0, translation),
        np.where(idle, 0.0, curvature),
        np.where(idle, 1.0, rotation),
    )


@pytest.mark.parametrize("reading", ["paper", "author"])
@pytest.mark.parametrize("batch", [1, 5, 256])
def test_arc_plan_and_commit_follow_the_rule_bit_for_bit(
    paper_c: Layout, reading: str, batch: int
) -> None:
    rng = np.random.default_rng(batch)
    ctrl = create_controller("arc", paper_c, batch=batch, reading=reading)
    assert isinstance(ctrl, ArcController)
    p = ctrl.params
    prev_alignment, prev_rotation = np.zeros(batch), np.ones(batch)
    for _ in range(40):
        obs = observation(rng, batch)
        if rng.random() < 0.3:  # alignment unchanged since the last frame
            obs = dataclasses.replace(obs, alignment=prev_alignment.copy())
        red = ctrl.plan(obs)
        translation, curvature, rotation = arc_reference(p, obs, prev_alignment, prev_rotation)
        assert bits(red.translation) == bits(translation)
        assert bits(red.curvature) == bits(curvature)
        assert bits(red.rotation_ccw) == bits(rotation)
        assert bits(red.rotation_cw) == bits(rotation)
        turned = rng.random(batch) < 0.5
        ctrl.commit(obs, red, turned)
        prev_alignment = obs.alignment.copy()
        if p.rotation_memory:
            prev_rotation = np.where(turned, rotation, prev_rotation)
    assert bits(ctrl._prev_rotation) == bits(prev_rotation)


def force_reference(sources: RepulsionSources, point: FloatArray, floor: float) -> FloatArray:
    """APF's force at one point: each edge's nearest point, each source through
    its nearest edges (ties share ``1 / (k d**3)``), summed with numpy's sum."""
    e = sources.edges
    wx, wy = point[0] - e.ax, point[1] - e.ay
    t = np.minimum(np.maximum((wx * e.dx + wy * e.dy) / e.length_sq, 0.0), 1.0)
    rx, ry = wx - t * e.dx, wy - t * e.dy
    d = np.maximum(np.sqrt(rx * rx + ry * ry), floor)
    weight = np.empty_like(d)
    bounds = [*sources.starts.tolist(), e.size]
    for lo, hi in itertools.pairwise(bounds):
        ds = d[lo:hi]
        nearest = ds <= ds.min()
        weight[lo:hi] = np.where(nearest, 1.0, 0.0) / (ds * ds * ds * np.count_nonzero(nearest))
    return np.array([np.sum(rx * weight), np.sum(ry * weight)])


def segment_soup(rng: np.random.Generator, n_edges: int, grouped: bool) -> RepulsionSources:
    """Random segments: each its own source, or in runs of one to five."""
    a = rng.uniform(-5.0, 5.0, (n_edges, 2))
    b = a + rng.normal(0.0, 1.0, (n_edges, 2))
    sizes = rng.integers(1, 6, n_edges) if grouped else np.ones(n_edges, dtype=np.intp)
    ends = np.cumsum(sizes)
    ends = np.append(ends[ends < n_edges], n_edges)
    starts: IntArray = np.concatenate([[0], ends[:-1]]).astype(np.intp)
    return RepulsionSources(edges=EdgeSet.from_segments(a, b), starts=starts)


@pytest.mark.parametrize("n_edges", [1, 3, 7, 8, 9, 16, 31, 128, 129, 200, 257, 1000, 3001])
@pytest.mark.parametrize("grouped", [False, True])
def test_apf_force_is_the_rule_summed_in_numpy_s_order(n_edges: int, grouped: bool) -> None:
    """Past 8 and 128 edges numpy sums pairwise; every edge its own source
    makes every term count."""
    rng = np.random.default_rng(n_edges)
    sources = segment_soup(rng, n_edges, grouped)
    points = np.concatenate([rng.uniform(-6.0, 6.0, (6, 2)), sources.table[:2, :2].T])
    force = repulsive_force(sources, points, 0.01)
    for point, got in zip(points, force, strict=True):
        assert bits(got) == bits(force_reference(sources, point, 0.01))


@pytest.mark.parametrize("name", ["paper-a", "paper-b", "paper-c"])
def test_apf_force_on_the_paper_layouts_is_the_rule(name: str) -> None:
    sources = RepulsionSources.of(load_layout(name).physical)
    grid = np.arange(-6.0, 6.01, 0.5)
    points = np.stack(np.meshgrid(grid, grid), axis=-1).reshape(-1, 2)
    force = repulsive_force(sources, points, 0.01)
    for point, got in zip(points, force, strict=True):
        assert bits(got) == bits(force_reference(sources, point, 0.01))


def test_edges_tied_at_a_corner_share_the_source_s_weight() -> None:
    """Diagonally off a square's corner two edges have the same nearest point:
    the obstacle still pushes once, ``r / d**3``."""
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    sources = RepulsionSources(
        edges=EdgeSet.from_rings([square]), starts=np.array([0], dtype=np.intp)
    )
    force = repulsive_force(sources, np.array([[2.0, 2.0]]), 0.01)[0]
    assert bits(force) == bits(force_reference(sources, np.array([2.0, 2.0]), 0.01))
    assert force == pytest.approx([1.0 / math.sqrt(2.0) ** 3] * 2, rel=1e-12)


def apf_gains_reference(
    ctrl: ApfController, force: FloatArray, obs: Observation
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """APF's translation, curvature and rotation gains from the force (module docstring)."""
    p = ctrl.params
    fx, fy = force[:, 0], force[:, 1]
    bearing = wrap_angle(np.arctan2(fy, fx) - obs.phys_heading)
    steer = np.where((np.hypot(fx, fy) > 0.0) & ~obs.first, np.sign(bearing), 0.0)
    against = (np.abs(bearing) > np.pi / 2) & ~obs.first
    toward, away = p.toward_rotation, p.away_rotation
    return (
        np.where(against, p.against_translation, 1.0),
        steer / p.curvature_radius,
        np.where(steer > 0, toward, np.where(steer < 0, away, 1.0)),
        np.where(steer > 0, away, np.where(steer < 0, toward, 1.0)),
    )


@pytest.mark.parametrize("name", ["paper-a", "paper-c"])
@pytest.mark.parametrize("batch", [1, 5, 256])
def test_apf_plan_follows_the_rule_and_recomputes_only_moved_rows(name: str, batch: int) -> None:
    layout = load_layout(name)
    rng = np.random.default_rng(batch)
    ctrl = create_controller("apf", layout, batch=batch)
    assert isinstance(ctrl, ApfController)
    sources = RepulsionSources.of(layout.physical)
    pos = rng.uniform(-4.0, 4.0, (batch, 2))
    pos[0] = (0.0, 0.0)  # paper-a's centre, where the walls' pushes cancel: no force
    for _ in range(30):
        moved = rng.random(batch) < 0.5
        moved[0] = False
        pos = np.where(moved[:, None], pos + rng.normal(0.0, 0.1, (batch, 2)), pos)
        obs = observation(rng, batch, pos.copy())
        red = ctrl.plan(obs)
        force = np.array([force_reference(sources, q, ctrl.params.min_distance) for q in pos])
        expected = apf_gains_reference(ctrl, force, obs)
        assert bits(red.translation) == bits(expected[0])
        assert bits(red.curvature) == bits(expected[1])
        assert bits(red.rotation_ccw) == bits(expected[2])
        assert bits(red.rotation_cw) == bits(expected[3])


def test_a_force_component_of_zero_is_positive_zero_as_numpy_sums_it() -> None:
    """Every term -0.0 (a user at x = -0.0 beside walls along x = 0): numpy's
    sum starts from +0.0, and arctan2 tells the two zeros apart."""
    a = np.stack([np.zeros(9), np.arange(9.0)], axis=1)
    sources = RepulsionSources(
        edges=EdgeSet.from_segments(a, a + np.array([0.0, 1.0])), starts=np.arange(9, dtype=np.intp)
    )
    point = np.array([-0.0, 4.5])
    force = repulsive_force(sources, point[None, :], 0.01)[0]
    assert bits(force) == bits(force_reference(sources, point, 0.01))
    assert not np.signbit(force[0])

"""S2C and APF gains on constructed situations."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
import pytest
from shapely.geometry import LineString, Point

from arc_rdw.core.controllers import ApfController, S2CController, create_controller
from arc_rdw.core.controllers.apf import repulsive_force
from arc_rdw.core.controllers.base import Controller, Observation, Redirection
from arc_rdw.core.controllers.s2c import S2CParams
from arc_rdw.core.geometry import FloatArray
from arc_rdw.core.layouts import Layout, load_layout

NORTH = math.pi / 2


@pytest.fixture(scope="module")
def paper_a() -> Layout:
    return load_layout("paper-a")


def obs(
    pos: Sequence[tuple[float, float]], heading: Sequence[float], first: bool = False
) -> Observation:
    n = len(pos)
    return Observation(
        phys_pos=np.asarray(pos, dtype=float),
        phys_heading=np.asarray(heading, dtype=float),
        virt_pos=np.zeros((n, 2)),
        virt_heading=np.zeros(n),
        phys_rays=np.ones((n, 3)),
        virt_rays=np.ones((n, 3)),
        alignment=np.ones(n),
        first=np.full(n, first),
    )


def settle(ctrl: Controller, o: Observation, frames: int = 80) -> Redirection:
    """Plan repeatedly on the same state so S2C's smoothing converges."""
    red = ctrl.plan(o)
    for _ in range(frames):
        red = ctrl.plan(o)
    return red


def test_s2c_steers_toward_the_centre(paper_a: Layout) -> None:
    ctrl = create_controller("s2c", paper_a, batch=2)
    # At (3, 0) facing north the centre is on the left; at (-3, 0) on the right.
    red = settle(ctrl, obs([(3.0, 0.0), (-3.0, 0.0)], [NORTH, NORTH]))
    assert red.curvature[0] == pytest.approx(1 / 7.5, rel=1e-3)
    assert red.curvature[1] == pytest.approx(-1 / 7.5, rel=1e-3)
    # Turning toward the centre is amplified physically, away from it damped.
    assert red.rotation_ccw[0] == pytest.approx(1 / (1 - 0.49), rel=1e-3)
    assert red.rotation_cw[0] == pytest.approx(1 / (1 + 0.2), rel=1e-3)


def test_s2c_smooths_with_the_toolkit_weights(paper_a: Layout) -> None:
    ctrl = create_controller("s2c", paper_a, batch=1)
    o = obs([(3.0, 0.0)], [NORTH])
    first = ctrl.plan(o).curvature[0] * 7.5
    second = ctrl.plan(o).curvature[0] * 7.5
    assert first == pytest.approx(0.125)
    assert second == pytest.approx(0.875 * 0.125 + 0.125)


def test_s2c_damps_near_the_target_bearing_and_distance(paper_a: Layout) -> None:
    ctrl = create_controller("s2c", paper_a, batch=2)
    # Bearing 22.5 deg (< 45): damped by sin(90 * 22.5 / 45) = sin(45 deg).
    far = (-10 * math.cos(NORTH - math.radians(22.5)) * 0.4, -4.0)
    h = math.atan2(0 - far[1], 0 - far[0]) - math.radians(22.5)
    # Facing the centre from 1 m away: bearing 0 -> no steering at all.
    red = settle(ctrl, obs([far, (0.0, -1.0)], [h, NORTH]))
    assert abs(red.curvature[0]) * 7.5 == pytest.approx(math.sin(math.radians(45)), rel=1e-3)
    assert red.curvature[1] == pytest.approx(0.0, abs=1e-9)


def test_s2c_distance_damping(paper_a: Layout) -> None:
    ctrl = create_controller("s2c", paper_a, batch=1)
    # 0.5 m from the centre with the centre 90 deg to the left: damped by 0.5 / 1.25.
    red = settle(ctrl, obs([(0.0, -0.5)], [0.0]))
    assert red.curvature[0] * 7.5 == pytest.approx(0.5 / 1.25, rel=1e-3)


def test_s2c_uses_a_temporary_target_when_the_centre_is_behind(paper_a: Layout) -> None:
    ctrl = create_controller("s2c", paper_a, batch=1)
    assert isinstance(ctrl, S2CController)
    # At (0, 3) facing north: the centre is 180 deg behind.
    ctrl.plan(obs([(0.0, 3.0)], [NORTH]))
    assert ctrl._temp_active[0]
    target = ctrl._temp_target[0]
    assert np.hypot(*(target - np.array([0.0, 3.0]))) == pytest.approx(4.0)
    assert abs(target[1] - 3.0) < 1e-9, "the temporary target lies 90 deg to the side"
    # Once the centre is in front again the temporary target is dropped.
    ctrl.plan(obs([(0.0, 3.0)], [-NORTH]))
    assert not ctrl._temp_active[0]


def test_apf_gradient_points_away_from_the_nearest_wall(paper_a: Layout) -> None:
    ctrl = create_controller("apf", paper_a, batch=1)
    assert isinstance(ctrl, ApfController)
    force = repulsive_force(ctrl._sources, np.array([[4.0, 0.0]]), 0.01)
    assert force[0, 0] < 0
    assert abs(force[0, 1]) < 1e-9
    # Facing north near the east wall: the gradient (west) is to the left.
    red = ctrl.plan(obs([(4.0, 0.0)], [NORTH]))
    assert red.curvature[0] == pytest.approx(1 / 7.5)
    assert red.translation[0] == 1.0
    assert red.rotation_ccw[0] == pytest.approx(1.24)
    assert red.rotation_cw[0] == pytest.approx(0.67)
    # Facing east, into the wall: against the gradient -> translation 0.86.
    red = ctrl.plan(obs([(4.0, 0.0)], [0.1]))
    assert red.translation[0] == pytest.approx(0.86)


def test_apf_gradient_matches_finite_differences(paper_a: Layout) -> None:
    ctrl = create_controller("apf", paper_a, batch=1)
    assert isinstance(ctrl, ApfController)

    def potential(p: FloatArray) -> float:
        walls = paper_a.physical.edges
        wx, wy = p[0] - walls.ax, p[1] - walls.ay
        t = np.clip((wx * walls.dx + wy * walls.dy) / walls.length_sq, 0, 1)
        return float((1 / np.hypot(wx - t * walls.dx, wy - t * walls.dy)).sum())

    p = np.array([1.3, -2.2])
    h = 1e-6
    grad = np.array(
        [
            (potential(p + np.array([h, 0])) - potential(p - np.array([h, 0]))) / (2 * h),
            (potential(p + np.array([0, h])) - potential(p - np.array([0, h]))) / (2 * h),
        ]
    )
    force = repulsive_force(ctrl._sources, p[None, :], 0.01)[0]
    assert force == pytest.approx(-grad, rel=1e-5)


def test_apf_counts_each_obstacle_once() -> None:
    """Walls act per segment, an obstacle through its nearest point only."""
    layout = load_layout("paper-b")
    ctrl = create_controller("apf", layout, batch=1)
    assert isinstance(ctrl, ApfController)
    p = np.array([0.0, 0.0])  # the centre of B's corridor crossing

    def oracle(q: FloatArray) -> float:
        walls = list(layout.physical.boundary.exterior.coords)
        total = 0.0
        for a, b in itertools.pairwise(walls):
            total += 1 / LineString([a, b]).distance(Point(q))
        for obstacle in layout.physical.obstacles:
            total += 1 / obstacle.exterior.distance(Point(q))
        return total

    h = 1e-6
    grad = np.array(
        [
            (oracle(p + np.array([h, 0])) - oracle(p - np.array([h, 0]))) / (2 * h),
            (oracle(p + np.array([0, h])) - oracle(p - np.array([0, h]))) / (2 * h),
        ]
    )
    q = np.array([0.3, -0.2])
    grad_q = np.array(
        [
            (oracle(q + np.array([h, 0])) - oracle(q - np.array([h, 0]))) / (2 * h),
            (oracle(q + np.array([0, h])) - oracle(q - np.array([0, h]))) / (2 * h),
        ]
    )
    forces = repulsive_force(ctrl._sources, np.stack([p, q]), 0.01)
    assert forces[0] == pytest.approx(-grad, abs=1e-6)
    assert forces[1] == pytest.approx(-grad_q, rel=1e-5)


def test_author_s2c_side_target_is_five_metres_aside_and_recomputed_every_frame(
    paper_a: Layout,
) -> None:
    author = create_controller("s2c", paper_a, batch=1, reading="author")
    paper = create_controller("s2c", paper_a, batch=1)
    assert isinstance(author, S2CController)
    assert isinstance(paper, S2CController)
    # At (0.1, 3) facing north the centre is 178 deg behind, on the left.
    start = obs([(0.1, 3.0)], [NORTH])
    red = author.plan(start)
    paper.plan(start)
    assert np.allclose(author._temp_target[0], [0.1 - 5.0, 3.0])
    assert np.allclose(paper._temp_target[0], [0.1 - 4.0, 3.0])
    # Full strength at once (no smoothing): 7.5 deg per metre toward the left,
    # and turning gains 1.35 toward the target, 0.81 away, undamped.
    assert math.degrees(red.curvature[0]) == pytest.approx(7.5)
    assert (red.rotation_ccw[0], red.rotation_cw[0]) == pytest.approx((1.35, 0.81))
    # Turned 10 deg left, the centre still behind: the author's target turns
    # with the user (5 m at 90 deg again); the toolkit's stays where it was.
    turned = obs([(0.1, 3.0)], [NORTH + math.radians(10)])
    author.plan(turned)
    paper.plan(turned)
    side = NORTH + math.radians(100)
    assert np.allclose(author._temp_target[0], [0.1 + 5 * math.cos(side), 3 + 5 * math.sin(side)])
    assert np.allclose(paper._temp_target[0], [0.1 - 4.0, 3.0])


def test_author_s2c_damps_with_the_mean_of_two_linear_ramps(paper_a: Layout) -> None:
    ctrl = create_controller("s2c", paper_a, batch=1, reading="author")
    # 0.5 m from the centre with it 90 deg to the left: heading ramp 1 (90 > 45),
    # distance ramp 0.5 / 1.25 = 0.4; the mean, 0.7, where the toolkit's product gives 0.4.
    red = ctrl.plan(obs([(0.0, -0.5)], [0.0]))
    assert math.degrees(red.curvature[0]) == pytest.approx(0.7 * 7.5)
    # The rotation gains are not damped with it.
    assert (red.rotation_ccw[0], red.rotation_cw[0]) == pytest.approx((1.35, 0.81))


# ------------------------------------------------- S2C's rule, in numpy
def _wrap(angle: FloatArray) -> FloatArray:
    return np.asarray((angle + np.pi) % (2.0 * np.pi) - np.pi)


class NumpyS2C:
    """S2C's plan as written in numpy before it was compiled (the rule in
    ``docs/specification.md``, "S2C"), one whole-array operation at a time:
    the oracle the compiled plan must equal bit for bit."""

    def __init__(self, params: S2CParams, centre: FloatArray, batch: int) -> None:
        self.p = params
        self.centre = centre
        self.steer = np.zeros(batch)
        self.active = np.zeros(batch, dtype=bool)
        self.target = np.zeros((batch, 2))

    def _to_target(self, o: Observation) -> tuple[FloatArray, FloatArray]:
        p = self.p
        to_c = self.centre - o.phys_pos
        bearing_c = _wrap(np.arctan2(to_c[:, 1], to_c[:, 0]) - o.phys_heading)
        behind = np.abs(bearing_c) >= math.radians(p.temporary_target_bearing_deg)
        start = behind & ~self.active if p.temporary_target_memory else behind
        side = np.where(bearing_c[start] >= 0.0, 1.0, -1.0)
        ang = o.phys_heading[start] + side * (math.pi / 2)
        offset = np.stack([np.cos(ang), np.sin(ang)], axis=1) * p.temporary_target_distance
        self.target[start] = offset + o.phys_pos[start]
        self.active = behind
        to_t = np.where(behind[:, None], self.target - o.phys_pos, to_c)
        return to_t, _wrap(np.arctan2(to_t[:, 1], to_t[:, 0]) - o.phys_heading)

    def _damping(self, bearing: FloatArray, dist: FloatArray) -> FloatArray:
        p = self.p
        mag = np.abs(bearing)
        limit = math.radians(p.bearing_damping_deg)
        if p.mean_damping:
            heading = np.minimum(mag / limit, 1.0)
            return np.asarray(0.5 * (heading + np.minimum(dist / p.distance_damping, 1.0)))
        damp = np.where(mag >= limit, 1.0, np.sin(mag * (0.5 * math.pi) / limit))
        return np.asarray(
            damp * np.where(dist < p.distance_damping, dist / p.distance_damping, 1.0)
        )

    def plan(self, o: Observation) -> tuple[FloatArray, ...]:
        p = self.p
        to_t, bearing = self._to_target(o)
        dist = np.hypot(to_t[:, 0], to_t[:, 1])
        proposed = np.sign(bearing) * self._damping(bearing, dist) * p.smoothing
        steer = self.steer * (1.0 - p.smoothing) + proposed
        steer[o.first] = 0.0
        self.steer = steer
        strength = np.abs(steer) if p.damp_rotation else (steer != 0.0).astype(np.float64)
        with_gain = 1.0 / (1.0 - strength * p.rotation_with)
        against_gain = 1.0 / (strength * p.rotation_against + 1.0)
        ccw = np.where(steer >= 0.0, with_gain, against_gain)
        cw = np.where(steer >= 0.0, against_gain, with_gain)
        return np.ones(o.batch), steer / p.curvature_radius, ccw, cw


def _bits(a: FloatArray) -> FloatArray:
    return np.asarray(np.ascontiguousarray(a, dtype=np.float64).view(np.int64))


@pytest.mark.parametrize("batch", [1, 5, 256])
@pytest.mark.parametrize(
    "params",
    [
        S2CParams(),
        S2CParams.of_reading("author", None, owner="s2c"),
        S2CParams(temporary_target_memory=False, mean_damping=True, damp_rotation=False),
        S2CParams.of_reading("author", {"temporary_target_memory": True, "mean_damping": False}),
    ],
    ids=["paper", "author", "paper-mixed", "author-mixed"],
)
def test_s2c_plan_is_the_numpy_rule_bit_for_bit(
    paper_a: Layout, params: S2CParams, batch: int
) -> None:
    """Random walks past and through the centre (behind it, facing it, on it,
    first frames), every gain and every state array equal to the bit."""
    ctrl = S2CController(paper_a, batch, params)
    oracle = NumpyS2C(params, ctrl._centre.copy(), batch)
    rng = np.random.default_rng(batch)
    pos = rng.uniform(-4.0, 4.0, (batch, 2))
    heading = rng.uniform(-math.pi, math.pi, batch)
    for frame in range(120):
        pos = pos + rng.normal(0.0, 0.3, (batch, 2))
        heading = heading + rng.normal(0.0, 0.6, batch)
        row = frame % batch
        if frame % 9 == 4:
            pos[row] = ctrl._centre  # on the centre: a zero vector to it
        if frame % 11 == 6:  # facing the centre exactly: a zero bearing
            to_c = ctrl._centre - pos[row]
            heading[row] = float(np.arctan2(to_c[1], to_c[0]))
        o = Observation(
            phys_pos=pos.copy(),
            phys_heading=heading.copy(),
            virt_pos=pos.copy(),
            virt_heading=heading.copy(),
            phys_rays=np.ones((batch, 3)),
            virt_rays=np.ones((batch, 3)),
            alignment=np.ones(batch),
            first=rng.random(batch) < 0.05,
        )
        red = ctrl.plan(o)
        got = (red.translation, red.curvature, red.rotation_ccw, red.rotation_cw)
        for name, g, want in zip(
            ("translation", "curvature", "ccw", "cw"), got, oracle.plan(o), strict=True
        ):
            assert np.array_equal(_bits(g), _bits(want)), f"{name}, frame {frame}"
        assert np.array_equal(_bits(ctrl._steer), _bits(oracle.steer)), f"steer, frame {frame}"
        assert np.array_equal(ctrl._temp_active, oracle.active), f"active, frame {frame}"
        assert np.array_equal(_bits(ctrl._temp_target), _bits(oracle.target)), f"target {frame}"

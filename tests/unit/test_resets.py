"""Reset trigger, direction choice and turn mechanics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point

from arc_rdw.core.engine import Frame, ResetEvent, SessionEngine
from arc_rdw.core.geometry import (
    BoolArray,
    FloatArray,
    edge_proximity,
    headings_to_vectors,
    ray_distances,
    wrap_angle,
)
from arc_rdw.core.layouts import Environment, Layout, load_layout
from arc_rdw.core.resets import (
    ArcResetter,
    ResetQuery,
    ResetToCenter,
    TurnResetter,
    create_resetter,
    last_in_order,
    side_order,
)

NORTH, SOUTH, EAST, WEST = math.pi / 2, -math.pi / 2, 0.0, math.pi
TURN = math.radians(4.5)  # 90 deg/s at dt 0.05


@pytest.fixture(scope="module")
def paper_a() -> Layout:
    return load_layout("paper-a")


def query(
    layout: Layout,
    phys: tuple[float, float],
    phys_h: float,
    virt: tuple[float, float],
    virt_h: float,
) -> ResetQuery:
    p = np.array([phys], dtype=float)
    prox = edge_proximity(layout.physical.edges, p)
    d = prox.distance
    return ResetQuery(
        phys_pos=p,
        phys_heading=np.array([phys_h]),
        virt_pos=np.array([virt], dtype=float),
        virt_heading=np.array([virt_h]),
        normals=prox.normals(),
        distance=d,
        tied=d <= d.min(axis=1)[:, None] + 1e-9,
        close=d < 0.7,
    )


def shapely_distance(
    env: Environment, origin: tuple[float, float], angle: float, far: float = 100.0
) -> float:
    """Oracle: first hit of a ray with the environment's rings."""
    ray = LineString(
        [origin, (origin[0] + far * math.cos(angle), origin[1] + far * math.sin(angle))]
    )
    hit = ray.intersection(env.free.boundary)
    return float(Point(origin).distance(hit))


def test_arc_reset_prefers_the_closest_longer_direction(paper_a: Layout) -> None:
    # South wall 0.65 m away; the virtual user has 3 m ahead.
    phys, virt = (0.0, -4.35), (0.0, 2.0)
    q = query(paper_a, phys, SOUTH, virt, NORTH)
    chosen = float(ArcResetter(paper_a).target_heading(q)[0])
    d_v = 3.0
    best = None
    for i in range(20):
        a = i * math.radians(18)
        if math.sin(a) <= 1e-6:  # must face away from the south wall
            continue
        d_p = shapely_distance(paper_a.physical, phys, a)
        if d_p >= d_v and (best is None or d_p - d_v < best[1]):
            best = (a, d_p - d_v)
    assert best is not None
    assert chosen == pytest.approx(best[0])
    assert math.sin(chosen) > 0


def test_arc_reset_falls_back_when_no_direction_is_long_enough(paper_a: Layout) -> None:
    # The virtual user faces 9.9 m of space; no physical direction is that long,
    # so the away-facing direction whose distance is closest to it wins.
    phys = (0.0, -4.35)
    q = query(paper_a, phys, SOUTH, (0.0, -4.9), NORTH)
    chosen = float(ArcResetter(paper_a).target_heading(q)[0])
    away = [i * math.radians(18) for i in range(20) if math.sin(i * math.radians(18)) > 1e-6]
    d_p = {a: shapely_distance(paper_a.physical, phys, a) for a in away}
    assert max(d_p.values()) < 9.9
    best = min(away, key=lambda a: abs(d_p[a] - 9.9))
    assert d_p[chosen] == pytest.approx(d_p[best])
    assert chosen in (pytest.approx(math.radians(72)), pytest.approx(math.radians(108)))


def test_arc_reset_in_a_corner_faces_away_from_both_walls(paper_a: Layout) -> None:
    q = query(paper_a, (4.4, 4.4), math.radians(45), (0.0, 0.0), NORTH)
    chosen = float(ArcResetter(paper_a).target_heading(q)[0])
    assert math.cos(chosen) < 0
    assert math.sin(chosen) < 0


def test_reset_to_center_faces_the_centre(paper_a: Layout) -> None:
    q = query(paper_a, (4.4, 2.0), EAST, (0.0, 0.0), NORTH)
    target = float(ResetToCenter(paper_a).target_heading(q)[0])
    assert target == pytest.approx(math.atan2(-2.0, -4.4))


def test_reset_to_center_turns_parallel_when_the_centre_is_behind_the_obstacle() -> None:
    layout = load_layout("paper-c")  # central obstacle spans x in [-2, 2], y in [-1, 1]
    q = query(layout, (0.5, 1.6), SOUTH, (0.0, 0.0), NORTH)  # just north of it
    centroid = create_resetter("reset-to-center", layout, params={"aim_at_free_space": False})
    target = float(centroid.target_heading(q)[0])
    # The centre (0, 0) lies inside the obstacle just hit: turn along its face,
    # toward the side nearer the centre (west, since the user is east of x=0).
    assert target == pytest.approx(WEST)
    # Aiming at free space, the target is (2, -3), south-east of the obstacle:
    # along the face toward it, east.
    assert float(ResetToCenter(layout).target_heading(q)[0]) == pytest.approx(EAST)


def run_until_reset(engine: SessionEngine, heading: float, max_steps: int = 400) -> Frame:
    for _ in range(max_steps):
        p = engine.phys_pos + 0.05 * np.array([[math.cos(heading), math.sin(heading)]])
        frame = engine.step(p, np.array([heading]), dt=0.05)
        if frame.reset[0] == ResetEvent.STARTED:
            return frame
    raise AssertionError("no reset")


def test_reset_turns_the_long_way_and_restores_the_virtual_heading(paper_a: Layout) -> None:
    e = SessionEngine(paper_a, "none", phys_pos=np.array([[0.0, 3.0]]), phys_heading=NORTH)
    v_heading = float(e.virt_heading[0])
    frame = run_until_reset(e, NORTH)
    assert e.phys_pos[0][1] > 5.0 - 0.7 - 1e-9  # started on the frame it came within 0.7 m
    target, direction = float(frame.reset_target[0]), float(frame.reset_direction[0])
    short = wrap_angle(target - NORTH)
    assert direction == (-1.0 if short > 0 else 1.0), "turn the long way round"
    remaining = float(e.reset_remaining[0])
    assert remaining == pytest.approx(2 * math.pi - abs(short))
    v_pos = e.virt_pos.copy()
    virtual_turned = 0.0
    events = []
    while e.resetting[0]:
        step = direction * min(TURN, float(e.reset_remaining[0]))
        before = float(e.virt_heading[0])
        fr = e.step(e.phys_pos, e.phys_heading + step, dt=0.05)
        virtual_turned += float(wrap_angle(fr.virt_heading[0] - before))
        events.append(int(fr.reset[0]))
        assert np.allclose(fr.virt_pos, v_pos), "the virtual user does not move in a reset"
    assert events[-1] == ResetEvent.DONE
    assert set(events[:-1]) == {ResetEvent.PROGRESS}
    assert float(e.phys_heading[0]) == pytest.approx(target, abs=1e-9)
    assert float(e.virt_heading[0]) == pytest.approx(v_heading, abs=1e-12)
    assert abs(virtual_turned) == pytest.approx(2 * math.pi, abs=1e-6)


@pytest.mark.parametrize("heading", [SOUTH, EAST, WEST])
def test_no_reset_walking_away_or_parallel(paper_a: Layout, heading: float) -> None:
    # 0.6 m from the north wall: inside the trigger distance, but not heading into it.
    e = SessionEngine(paper_a, "none", phys_pos=np.array([[0.0, 4.4]]), phys_heading=heading)
    for _ in range(20):
        p = e.phys_pos + 0.05 * np.array([[math.cos(heading), math.sin(heading)]])
        assert e.step(p, np.array([heading]), dt=0.05).reset[0] == ResetEvent.NONE


def test_heading_into_the_wall_inside_the_trigger_distance_resets_at_once(paper_a: Layout) -> None:
    e = SessionEngine(paper_a, "none", phys_pos=np.array([[0.0, 4.4]]), phys_heading=EAST)
    frame = e.step(e.phys_pos, np.array([NORTH - 0.3]), dt=0.05)  # turn toward the wall
    assert frame.reset[0] == ResetEvent.STARTED


def test_each_reset_counts_once_and_state_does_not_leak(paper_a: Layout) -> None:
    e = SessionEngine(paper_a, "arc", phys_pos=np.array([[0.0, 3.0]]), phys_heading=NORTH)
    run_until_reset(e, NORTH)
    assert e.resetting[0]
    e.start_rows(
        np.array([True]),
        phys_pos=np.array([[0.0, 0.0]]),
        phys_heading=NORTH,
        virt_pos=np.array([[0.0, 0.0]]),
        virt_heading=NORTH,
    )
    assert not e.resetting[0]
    red = e.plan().redirection
    assert red.translation[0] == 1.0, "fresh path seeds again"
    assert red.curvature[0] == 0.0, "fresh path seeds again"


# ------------------------------------------------------------------ readings
def _corner_case(layout: Layout) -> tuple[FloatArray, float]:
    """A position 0.6 m from the convex corner (-1, -1) of paper-b's south-west
    obstacle, and a heading that goes into the later tied edge's line but away
    from the earlier one's: sliding past the corner."""
    p = np.array([[-1.0 + 0.6 / math.sqrt(2), -1.0 + 0.6 / math.sqrt(2)]])
    prox = edge_proximity(layout.physical.edges, p)
    d = prox.distance[0]
    tied = np.flatnonzero(d <= d.min() + 1e-9)
    assert tied.size == 2
    rank = side_order(layout)
    normals = prox.normals()[0]
    first, second = sorted(tied, key=lambda e: rank[e])
    later, earlier = normals[second], normals[first]
    # Into the later edge's line (against its normal), away from the earlier's.
    direction = -later + 1.01 * earlier
    heading = math.atan2(direction[1], direction[0])
    return p, heading


@pytest.mark.parametrize("reading", ["paper", "author"])
def test_corner_rule_and_trigger_delay_by_reading(reading: str) -> None:
    layout = load_layout("paper-b")
    p, heading = _corner_case(layout)
    e = SessionEngine(layout, "none", reading=reading, phys_pos=p - 0.01, phys_heading=heading)
    events = [int(e.step(p, np.array([heading]), dt=0.05).reset[0])]
    events.append(int(e.step(p, np.array([heading]), dt=0.05).reset[0]))
    if reading == "paper":
        # Passing a corner tangentially is no collision.
        assert events == [ResetEvent.NONE, ResetEvent.NONE]
    else:
        # The single later edge decides, and the reset starts one frame late:
        # the cascade at obstacle corners the author's simulator shows.
        assert events == [ResetEvent.NONE, ResetEvent.STARTED]


def test_turn_resetter_faces_back_the_way_the_user_came(paper_a: Layout) -> None:
    q = query(paper_a, (0.0, 4.4), NORTH, (0.0, 0.0), NORTH)
    assert float(wrap_angle(TurnResetter(paper_a).target_heading(q)[0])) == pytest.approx(SOUTH)
    e = SessionEngine(
        paper_a, "arc", resetter="turn", phys_pos=np.array([[0.0, 3.0]]), phys_heading=NORTH
    )
    frame = run_until_reset(e, NORTH)
    # 180 deg physically for the view's full circle: the 2:1 turn.
    assert float(e.reset_remaining[0]) == pytest.approx(math.pi)
    assert float(frame.reset_target[0]) == pytest.approx(SOUTH)


def test_author_arc_reset_is_a_pure_argmin_away_from_the_nearest_edge(paper_a: Layout) -> None:
    # As in the preference test: with the paper's rule a direction with
    # dP >= dV wins; the author's takes the closest |dP - dV| whatever its sign.
    # The virtual user has 6.5 m ahead.
    phys, virt = (0.0, -4.35), (0.0, -1.5)
    q = query(paper_a, phys, SOUTH, virt, NORTH)
    chosen = float(create_resetter("arc", paper_a, reading="author").target_heading(q)[0])
    away = [i * math.radians(18) for i in range(20) if math.sin(i * math.radians(18)) > 1e-6]
    d_p = {a: shapely_distance(paper_a.physical, phys, a) for a in away}
    best = min(away, key=lambda a: abs(d_p[a] - 6.5))
    assert d_p[chosen] == pytest.approx(d_p[best])
    assert d_p[chosen] < 6.5  # shorter than the virtual 6.5 m: the paper's rule skips it
    paper = float(ArcResetter(paper_a).target_heading(q)[0])
    assert shapely_distance(paper_a.physical, phys, paper) >= 6.5


def test_author_reset_to_centre_nudges_away_from_the_side_no_deadlock() -> None:
    # Beside the east face (x = -1) of paper-b's north-west obstacle, the
    # centre nearly parallel to that face: the corridor toward it crosses the
    # obstacle, so the author's rule turns along the face toward the centre,
    # 0.1 m off it. The author's code pushed that point into the obstacle and
    # repeated the reset for ever; pushed along the face's own normal, the
    # user faces free space.
    layout = load_layout("paper-b")
    q = query(layout, (-0.6, 3.0), EAST, (0.0, 0.0), NORTH)
    target = float(
        create_resetter("reset-to-center", layout, reading="author").target_heading(q)[0]
    )
    assert target == pytest.approx(math.atan2(-1.0, 0.1))
    assert math.cos(target) > 0  # away from the face's line (its normal is +x)
    # Walking 2 m that way stays in free space, clear of the obstacle.
    ray = shapely_distance(layout.physical, (-0.6, 3.0), target)
    assert ray > 2.0
    # A wall side always faces the centre in the author's rule.
    wall = query(layout, (5.4, 2.0), EAST, (0.0, 0.0), NORTH)
    got = create_resetter("reset-to-center", layout, reading="author").target_heading(wall)
    assert float(got[0]) == pytest.approx(math.atan2(-2.0, -5.4))


def _turn_out_reset(engine: SessionEngine) -> tuple[int, Frame]:
    """Turn as the simulated user does until the reset ends: (frames, last frame)."""
    for frames in range(1, 400):
        turn, ending = engine.reset_turn_for(TURN)
        heading = engine.phys_heading + turn
        frame = engine.step(engine.phys_pos, heading, dt=0.05, end_reset=ending)
        if frame.reset[0] == ResetEvent.DONE:
            return frames, frame
    raise AssertionError("the reset never ended")


@pytest.mark.parametrize("reading", ["paper", "author"])
def test_the_simulated_users_reset_turn_by_reading(paper_a: Layout, reading: str) -> None:
    e = SessionEngine(
        paper_a, "none", reading=reading, phys_pos=np.array([[0.0, 3.0]]), phys_heading=NORTH
    )
    v_heading = float(e.virt_heading[0])
    start = run_until_reset(e, NORTH)
    target, direction = float(start.reset_target[0]), float(start.reset_direction[0])
    total = float(e.reset_remaining[0])
    assert total > TURN
    frames, end = _turn_out_reset(e)
    # Either way the view turns a full circle and ends where it began.
    assert float(end.virt_heading[0]) == pytest.approx(v_heading)
    off = float(wrap_angle(e.phys_heading[0] - target)) * direction
    if reading == "paper":
        # The turning speed physically, landing on the target heading.
        assert frames == math.ceil(total / TURN - 1e-9)
        assert off == pytest.approx(0.0, abs=1e-9)
    else:
        # The author's: 4.5 deg of view a frame (80 frames for the circle), the
        # last one at the controller's rotation gain (1 here) instead of the
        # reset's total / 360: the heading overshoots by the difference.
        assert frames == 80
        assert off == pytest.approx((1.0 - total / (2 * math.pi)) * TURN)
        assert off > math.radians(0.1)


# ------------------------------------------- the resetters' rules, in numpy
def numpy_normal(q: ResetQuery) -> FloatArray:
    """The obstacle's normal as written in numpy before it was compiled (NaN
    where the tied normals cancel, which the wide test tolerances provoke)."""
    total = np.einsum("ne,nej->nj", q.tied.astype(np.float64), q.normals)
    with np.errstate(invalid="ignore"):
        return np.asarray(total / np.hypot(total[:, 0], total[:, 1])[:, None])


def numpy_centre_heading(r: ResetToCenter, q: ResetQuery) -> FloatArray:
    """Reset-to-centre's paper rule, one whole-array operation at a time."""
    to_c = r.centre - q.phys_pos
    normal = numpy_normal(q)
    tangent = normal[:, ::-1] * np.array([-1.0, 1.0])
    along = np.einsum("nj,nj->n", tangent, to_c)
    tangent = np.where((along < 0.0)[:, None], -tangent, tangent)
    into = np.einsum("nj,nj->n", to_c, normal) <= 0.0
    goal = np.where(into[:, None], tangent, to_c)
    return np.asarray(np.arctan2(goal[:, 1], goal[:, 0]))


def numpy_arc_heading(r: ArcResetter, q: ResetQuery) -> FloatArray:
    """ARC's reset rule, one whole-array operation at a time."""
    n = q.phys_heading.shape[0]
    dirs = np.broadcast_to(r.directions, (n, *r.directions.shape))
    d_p = ray_distances(r.layout.physical.edges, q.phys_pos, dirs)
    d_v = ray_distances(
        r.layout.virtual.edges, q.virt_pos, headings_to_vectors(q.virt_heading)[:, None, :]
    )
    dots = np.einsum("kj,nej->nke", r.directions, q.normals) > 1e-6
    if r.params.away_from_close:
        from_close = np.all(dots | ~q.close[:, None, :], axis=2)
        from_tied = np.all(dots | ~q.tied[:, None, :], axis=2)
        away = np.where(from_close.any(axis=1)[:, None], from_close, from_tied)
    else:
        last = last_in_order(q.tied, r.rank)
        only = np.arange(q.tied.shape[1])[None, :] == last[:, None]
        away = np.all(dots | ~only[:, None, :], axis=2)
    diff = np.abs(d_p - d_v)
    cost = np.where(away, diff, np.inf)
    if r.params.prefer_longer:
        preferred = away & (d_p >= d_v)
        some: BoolArray = np.asarray(preferred.any(axis=1))
        cost = np.where(some[:, None], np.where(preferred, diff, np.inf), cost)
    return np.asarray(r.angles[np.argmin(cost, axis=1)])


def random_queries(layout: Layout, n: int, count: int, seed: int) -> list[ResetQuery]:
    """Queries near and on edges and vertices, inside and outside, with few
    and many tied and close edges (wider tolerances than the engine's)."""
    rng = np.random.default_rng(seed)
    segs = layout.physical.edges.segments()
    out = []
    for i in range(count):
        e = rng.integers(0, len(segs), n)
        t = rng.choice([0.0, 1.0, rng.random()], n)
        p = segs[e, 0] + t[:, None] * (segs[e, 1] - segs[e, 0])
        p += rng.choice([0.0, 0.01, 0.5], (n, 1)) * rng.normal(size=(n, 2))
        prox = edge_proximity(layout.physical.edges, p)
        d = prox.distance
        out.append(
            ResetQuery(
                phys_pos=p,
                phys_heading=rng.uniform(-math.pi, math.pi, n),
                virt_pos=rng.uniform(-4.0, 4.0, (n, 2)),
                virt_heading=rng.uniform(-math.pi, math.pi, n),
                normals=prox.normals(),
                distance=d,
                tied=d <= d.min(axis=1)[:, None] + (1e-9, 0.4, 3.0)[i % 3],
                close=d < (0.7, 2.0, 0.05)[i % 3 - 1],
            )
        )
    return out


def grid_queries(layout: Layout, centre: FloatArray, count: int, seed: int) -> list[ResetQuery]:
    """Made-up queries on a coarse grid, to reach the rules' exact boundaries:
    normals from a few axis and 3-4-5 directions, some cancelling, the
    centre exactly along or across them, random tied and close sets, and
    users far outside both environments (rays hit nothing: infinite and NaN
    costs)."""
    rng = np.random.default_rng(seed)
    unit = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [0.6, 0.8], [-0.8, 0.6]])
    edges = layout.physical.edges.size
    out = []
    for i in range(count):
        n = 1 + i % 4
        far = i % 5 == 4
        to_c = rng.integers(-2, 3, (n, 2)).astype(np.float64) * (100.0 if far else 1.0)
        tied = rng.random((n, edges)) < 0.2
        tied[np.arange(n), rng.integers(0, edges, n)] = True
        out.append(
            ResetQuery(
                phys_pos=centre - to_c,
                phys_heading=rng.uniform(-math.pi, math.pi, n),
                virt_pos=rng.uniform(-4.0, 4.0, (n, 2)) * (100.0 if far else 1.0),
                virt_heading=rng.choice([0.0, math.pi / 2, 1.0], n),
                normals=unit[rng.integers(0, len(unit), (n, edges))],
                distance=rng.random((n, edges)),
                tied=tied,
                close=tied | (rng.random((n, edges)) < 0.2),
            )
        )
    return out


def _same_bits(a: FloatArray, b: FloatArray) -> bool:
    return bool(np.array_equal(np.asarray(a).view(np.int64), np.asarray(b).view(np.int64)))


@pytest.mark.parametrize("name", ["paper-a", "paper-b", "paper-c"])
def test_reset_to_centre_is_the_numpy_rule_bit_for_bit(name: str) -> None:
    layout = load_layout(name)
    for resetter in (
        ResetToCenter(layout),
        create_resetter("reset-to-center", layout, params={"aim_at_free_space": False}),
    ):
        assert isinstance(resetter, ResetToCenter)
        queries = [q for n in (1, 5) for q in random_queries(layout, n, 60, seed=n)]
        for q in queries + grid_queries(layout, resetter.centre, 200, seed=3):
            want = numpy_centre_heading(resetter, q)
            assert _same_bits(resetter.target_heading(q), want), q.phys_pos


@pytest.mark.parametrize("name", ["paper-a", "paper-b", "paper-c"])
@pytest.mark.parametrize("prefer_longer", [True, False])
@pytest.mark.parametrize("away_from_close", [True, False])
def test_arc_reset_is_the_numpy_rule_bit_for_bit(
    name: str, prefer_longer: bool, away_from_close: bool
) -> None:
    layout = load_layout(name)
    params = {"prefer_longer": prefer_longer, "away_from_close": away_from_close}
    resetter = create_resetter("arc", layout, params=params)
    assert isinstance(resetter, ArcResetter)
    queries = [q for n in (1, 5) for q in random_queries(layout, n, 40, seed=10 + n)]
    for q in queries + grid_queries(layout, np.zeros(2), 100, seed=4):
        with np.errstate(invalid="ignore"):  # inf - inf where both rays hit nothing
            want = numpy_arc_heading(resetter, q)
        assert _same_bits(resetter.target_heading(q), want), q.phys_pos

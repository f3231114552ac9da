"""The session engine: rig composition, gain application both ways, batching."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arc_rdw.core.controllers import Redirection
from arc_rdw.core.engine import Frame, ResetEvent, SessionEngine
from arc_rdw.core.geometry import FloatArray, IntArray
from arc_rdw.core.layouts import load_layout
from arc_rdw.core.motion import physical_motion, virtual_motion
from arc_rdw.protocol.errors import EngineError
from arc_rdw.sim.paths import PathSpec, WalkerParams, make_paths
from arc_rdw.sim.walker import PathResult, simulate_paths


def compose(
    rig: FloatArray, phys_pos: FloatArray, phys_heading: float
) -> tuple[float, float, float]:
    c, s = math.cos(rig[2]), math.sin(rig[2])
    x = rig[0] + c * phys_pos[0] - s * phys_pos[1]
    y = rig[1] + s * phys_pos[0] + c * phys_pos[1]
    return x, y, rig[2] + phys_heading


def test_virtual_pose_is_rig_composed_with_physical() -> None:
    layout = load_layout("paper-c")
    e = SessionEngine(layout, "arc", phys_pos=np.array([[3.0, -3.0]]), phys_heading=1.0)
    rng = np.random.default_rng(5)
    for _ in range(200):
        p = e.phys_pos + rng.normal(0, 0.03, (1, 2))
        h = e.phys_heading + rng.normal(0, 0.05, 1)
        frame = e.step(p, h, dt=1 / 90)
        x, y, th = compose(frame.rig[0], p[0], h[0])
        assert (x, y) == pytest.approx(tuple(frame.virt_pos[0]), abs=1e-9)
        assert math.remainder(th - frame.virt_heading[0], 2 * math.pi) == pytest.approx(0, abs=1e-9)


reds = st.builds(
    lambda t, c, r1, r2: Redirection(
        translation=np.array([t]),
        curvature=np.array([c]),
        rotation_ccw=np.array([r1]),
        rotation_cw=np.array([r2]),
    ),
    st.floats(0.86, 1.26),
    st.floats(-0.14, 0.14),
    st.floats(0.67, 1.24),
    st.floats(0.67, 1.24),
)


@settings(max_examples=200, deadline=None)
@given(red=reds, dist=st.floats(0.0, 0.1), turn=st.floats(-0.2, 0.2), walk=st.booleans())
def test_physical_motion_inverts_virtual_motion(
    red: Redirection, dist: float, turn: float, walk: bool
) -> None:
    vd = np.array([dist if walk else 0.0])
    vt = np.array([0.0 if walk else turn])
    pd, dtheta = physical_motion(red, vd, vt, 0.05)
    back_d, back_t = virtual_motion(red, pd, dtheta, 0.05)
    assert back_d[0] == pytest.approx(vd[0], abs=1e-12)
    assert back_t[0] == pytest.approx(vt[0], abs=1e-12)


def test_s2c_caps_and_thresholds_invert_too() -> None:
    layout = load_layout("paper-a")
    e = SessionEngine(layout, "s2c", phys_pos=np.array([[3.0, 0.0]]), phys_heading=math.pi / 2)
    for _ in range(60):  # let the smoothed steering build up
        e.step(e.phys_pos, e.phys_heading, dt=0.05)
    red = e.plan().redirection
    for vd, vt in (
        (0.05, 0.0),
        (0.005, 0.0),
        (0.0, math.radians(4.5)),
        (0.0, -math.radians(4.5)),
        (0.0, math.radians(0.01)),
    ):
        pd, dth = physical_motion(red, np.array([vd]), np.array([vt]), 0.05)
        back = virtual_motion(red, pd, dth, 0.05)
        assert (back[0][0], back[1][0]) == pytest.approx((vd, vt), abs=1e-12)


@pytest.mark.parametrize(("controller", "reading"), [("arc", "paper"), ("s2c", "author")])
def test_batch_size_does_not_change_results(controller: str, reading: str) -> None:
    # The author reading keeps more row state (a trigger pending for a frame).
    layout = load_layout("paper-b")
    paths = make_paths(layout, seed=11, indices=range(5), n_waypoints=6, params=WalkerParams())

    def run(chosen: Sequence[PathSpec], batch: int) -> list[PathResult]:
        return simulate_paths(layout, controller, chosen, batch=batch, reading=reading)

    together = run(paths, 5)
    alone = [run([p], 1)[0] for p in paths]
    refilled = run(paths, 2)  # slots take new paths as others end
    assert together == alone == refilled
    assert sum(r.resets for r in together) > 0


def test_replaying_the_walkers_poses_reproduces_its_frames() -> None:
    """One engine, many doors: poses recorded from a simulation, fed one by one
    to a fresh engine (as the server does), give the same frames."""
    layout = load_layout("paper-c")
    paths = make_paths(layout, seed=2, indices=[0], n_waypoints=8, params=WalkerParams())
    recorded: list[tuple[np.ndarray, float, np.ndarray, int]] = []

    def sink(
        slot: IntArray, active: np.ndarray, frame: Frame, pos: FloatArray, heading: FloatArray
    ) -> None:
        recorded.append(
            (pos[0].copy(), float(heading[0]), frame.rig[0].copy(), int(frame.reset[0]))
        )

    [result] = simulate_paths(layout, "arc", paths, batch=1, sink=sink)
    assert result.resets > 0
    start = paths[0].phys_start
    e = SessionEngine(
        layout, "arc", phys_pos=start[None, :], phys_heading=layout.virtual_start.heading
    )
    resets = 0
    for pos, heading, rig, event in recorded:
        frame = e.step(pos[None, :], np.array([heading]), dt=0.05)
        assert frame.rig[0] == pytest.approx(rig, abs=1e-9)
        assert int(frame.reset[0]) == event
        resets += event == ResetEvent.STARTED
    assert resets == result.resets


def test_a_user_left_out_of_a_step_stays_where_it_was() -> None:
    """``active`` masks rows out of a step, one user's batch too: the row keeps
    its pose (physical and virtual) and its next frame is still its first."""
    layout = load_layout("paper-a")
    for batch in (1, 3):
        e = SessionEngine(
            layout, "arc", phys_pos=np.zeros((batch, 2)), phys_heading=np.zeros(batch)
        )
        before_v, before_hv = e.virt_pos, e.virt_heading
        moved = np.full((batch, 2), 0.05)
        idle = np.zeros(batch, dtype=bool)
        idle[0] = True  # row 0 is left out
        frame = e.step(moved, np.full(batch, 0.1), dt=0.05, active=~idle)
        assert e.phys_pos[0].tolist() == [0.0, 0.0]
        assert e.phys_heading[0] == 0.0
        assert frame.virt_pos[0].tolist() == before_v[0].tolist()
        assert frame.virt_heading[0] == before_hv[0]
        assert frame.virtual_distance[0] == 0.0
        assert e.plan().obs.first[0]
        if batch > 1:
            assert e.phys_pos[1].tolist() == [0.05, 0.05]
            assert frame.virtual_distance[1] > 0.0
            assert not e.plan().obs.first[1]


def test_bad_inputs_are_refused() -> None:
    layout = load_layout("paper-a")
    e = SessionEngine(layout, "arc", phys_pos=np.array([[0.0, 0.0]]), phys_heading=0.0)
    with pytest.raises(EngineError, match="finite"):
        e.step(np.array([[np.nan, 0.0]]), 0.0, dt=0.05)
    with pytest.raises(EngineError, match="shape"):
        e.step(np.zeros((2, 2)), 0.0, dt=0.05)
    with pytest.raises(EngineError, match="dt"):
        e.step(np.zeros((1, 2)), 0.0, dt=0.0)
    with pytest.raises(EngineError, match="active"):
        e.step(np.zeros((1, 2)), 0.0, dt=0.05, active=np.ones(3, dtype=bool))
    with pytest.raises(EngineError, match="end_reset"):
        e.step(np.zeros((1, 2)), 0.0, dt=0.05, end_reset=np.ones(0, dtype=bool))


def test_a_hello_s_reading_reaches_the_engine_and_the_welcome() -> None:
    from arc_rdw.live.session import LiveSession
    from arc_rdw.protocol.errors import SessionError
    from arc_rdw.protocol.messages import ControllerRequest, HelloMessage

    layout = load_layout("paper-b")
    hello = HelloMessage(
        protocol=1,
        layout="paper-b",
        controller=ControllerRequest(
            name="arc", reading="author", params={"rotation_memory": True}
        ),
    )
    session = LiveSession.from_hello(hello, layout)
    assert session.controller.reading == "author"
    # The reading's values, with the headset's override over them.
    assert session.controller.params["rotation_smoothing"] == 0.875
    assert session.controller.params["rotation_memory"] is True
    bad = HelloMessage(
        protocol=1, layout="paper-b", controller=ControllerRequest(name="arc", reading="folk")
    )
    with pytest.raises(SessionError) as error:
        LiveSession.from_hello(bad, layout)
    assert (error.value.error.code, error.value.error.field) == (
        "bad_parameter",
        "controller.reading",
    )
    huge = HelloMessage(
        protocol=1,
        layout="paper-b",
        controller=ControllerRequest(name="s2c", params={"curvature_radius": 1e-300}),
    )
    with pytest.raises(SessionError) as error:
        LiveSession.from_hello(huge, layout)
    assert (error.value.error.code, error.value.error.field) == (
        "bad_parameter",
        "controller.params.curvature_radius",
    )

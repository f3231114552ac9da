"""Stepping several engines as one batch gives each exactly its own trajectory.

The server steps every headset on a layout and controller in one batch; a
headset must not be able to tell: frames, resets, rig and controller state
are those of stepping its engine alone.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from server.controllers import CONTROLLERS
from server.engine import EngineParams, Frame, SessionEngine
from server.errors import EngineError
from server.layouts import load_layout

STARTS = np.array([[3.0, -3.0], [-2.5, 2.0], [0.0, 4.0], [4.2, 4.2], [-4.0, -4.3]])


def _engines(controller: str, n: int) -> list[SessionEngine]:
    layout = load_layout("paper-c")
    params = EngineParams(reset_tolerance=0.05)
    return [
        SessionEngine(
            layout,
            controller,
            phys_pos=STARTS[i : i + 1],
            phys_heading=np.array([0.7 * i]),
            params=params,
        )
        for i in range(n)
    ]


def _motion(rng: np.random.Generator, engine: SessionEngine) -> tuple[np.ndarray, np.ndarray]:
    """A step that walks toward the walls (so resets happen) or turns, as users do."""
    if engine.resetting[0]:
        return engine.phys_pos, engine.phys_heading + 0.15 * engine.reset_direction
    heading = engine.phys_heading + rng.normal(0.0, 0.08, 1)
    step = 0.03 + 0.02 * rng.random()
    return engine.phys_pos + step * np.stack([np.cos(heading), np.sin(heading)], axis=1), heading


def _row(frame: Frame, i: int) -> dict[str, np.ndarray]:
    return {f.name: np.asarray(getattr(frame, f.name))[i] for f in fields(frame)}


@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
def test_each_engine_walks_exactly_its_own_path(controller: str) -> None:
    alone, together = _engines(controller, 5), _engines(controller, 5)
    rng_motion = np.random.default_rng(11)
    resets = 0
    for frame_no in range(600):
        motions = [_motion(rng_motion, e) for e in alone]
        dts = 1 / 90 + 0.004 * rng_motion.random(5)
        # Rotate which engines have a pose this frame, as headsets do.
        idx = [i for i in range(5) if (frame_no + i) % 4 != 0]
        expected = {i: alone[i].step(*motions[i], dt=float(dts[i])) for i in idx}
        frame = SessionEngine.step_together(
            [together[i] for i in idx],
            np.concatenate([motions[i][0] for i in idx]),
            np.concatenate([motions[i][1] for i in idx]),
            dt=dts[idx],
        )
        for row, i in enumerate(idx):
            want, got = _row(expected[i], 0), _row(frame, row)
            for name, value in want.items():
                np.testing.assert_array_equal(got[name], value, err_msg=f"{name} of engine {i}")
            resets += int(want["reset"] == 1)
    for a, b in zip(alone, together, strict=True):
        np.testing.assert_array_equal(a.rig(), b.rig())
        np.testing.assert_array_equal(a.virt_pos, b.virt_pos)
    assert resets >= 5, "the motions must exercise resets"


def test_a_cached_plan_is_kept_and_fresh_engines_mix_with_resetting_ones() -> None:
    alone, together = _engines("s2c", 3), _engines("s2c", 3)
    # S2C's plan is not idempotent, so a plan read between steps must be reused.
    alone[1].plan()
    together[1].plan()
    for a, b in zip(alone, together, strict=True):
        a.begin_reset(np.array([True]))
        b.begin_reset(np.array([True]))
    poses = [(e.phys_pos, e.phys_heading + 0.1) for e in alone]
    want = [e.step(*pose, dt=0.02) for e, pose in zip(alone, poses, strict=True)]
    got = SessionEngine.step_together(
        together,
        np.concatenate([p[0] for p in poses]),
        np.concatenate([p[1] for p in poses]),
        dt=np.full(3, 0.02),
    )
    for i in range(3):
        for name, value in _row(want[i], 0).items():
            np.testing.assert_array_equal(_row(got, i)[name], value, err_msg=name)


def test_engines_with_different_controllers_are_refused() -> None:
    arc, s2c = _engines("arc", 1)[0], _engines("s2c", 1)[0]
    with pytest.raises(EngineError, match="must share"):
        SessionEngine.step_together([arc, s2c], np.zeros((2, 2)), np.zeros(2), dt=np.full(2, 0.01))


def test_a_per_user_dt_must_be_positive() -> None:
    engine = _engines("arc", 1)[0]
    with pytest.raises(EngineError, match="dt"):
        engine.step(engine.phys_pos, engine.phys_heading, dt=np.array([0.0]))

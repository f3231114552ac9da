"""The simulator's compiled per-frame kernels (:mod:`arc_rdw.sim.kernels`)
give exactly what the numpy code they replaced gave.

The walker's per-path totals are pinned bit for bit to the values the numpy
walker produced (commit fbb835c) on a short seeded run: any drift in the
bearing, the turn/walk decision, the physical step, the forced-reset
pre-check, the arrivals or the totals moves some metric of ``metrics.csv``.
ARC walks with few resets, S2C with many (the hold-still-and-turn path).
The heatmap is checked against its numpy definition over the traced
positions.
"""

from __future__ import annotations

import numpy as np

from arc_rdw.core.geometry import wrap_angle
from arc_rdw.core.layouts import builtin_layout
from arc_rdw.sim.kernels import EPS, intent_kernel
from arc_rdw.sim.paths import WalkerParams, make_paths
from arc_rdw.sim.runner import HEATMAP_CELL, run_experiment
from arc_rdw.sim.walker import simulate_paths

#: (controller, path, resets, frames, reset_frames, walking_frames,
#: physical_distance, virtual_distance, alignment_sum, curvature_sum) as
#: float.hex, from the numpy walker; every path completes.
PINNED = [
    ("arc", 0, 6, 881, 339, 431, "0x1.3b4120c707787p+4", "0x1.56dfc12b5f61ep+4",
     "0x1.1bb0b3cc71a8bp+12", "0x1.9227169400d99p+5"),
    ("arc", 1, 2, 801, 92, 512, "0x1.77c37e9ed6b08p+4", "0x1.9673e72d0619ep+4",
     "0x1.c5655afafd925p+12", "0x1.c40994ecddbd5p+5"),
    ("arc", 2, 4, 976, 193, 611, "0x1.cb81d54e2b6fep+4", "0x1.e535574e8e079p+4",
     "0x1.03462d6e14a77p+13", "0x1.20a7ee8bc96f4p+6"),
    ("s2c", 0, 15, 1629, 1087, 431, "0x1.56dfc12b5f622p+4", "0x1.56dfc12b5f61dp+4",
     "0x1.0e8c5b5a3c337p+12", "0x1.55119a03c6825p+5"),
    ("s2c", 1, 5, 945, 236, 512, "0x1.9673e72d0619ep+4", "0x1.9673e72d0619cp+4",
     "0x1.fb15b14828dd7p+12", "0x1.ec7efcbee6659p+4"),
    ("s2c", 2, 15, 1728, 945, 611, "0x1.e535574e8e073p+4", "0x1.e535574e8e071p+4",
     "0x1.1b8981d7c938ep+13", "0x1.4e83322b2c382p+5"),
]  # fmt: skip


def test_walker_totals_are_those_of_the_numpy_walker() -> None:
    layout = builtin_layout("paper-c")
    wp = WalkerParams()
    paths = make_paths(layout, seed=3, indices=range(3), n_waypoints=8, params=wp)
    got = []
    for controller in ("arc", "s2c"):
        # A batch of 2 for 3 paths: a slot takes a queued path mid-run.
        for r in simulate_paths(layout, controller, paths, walker=wp, batch=2):
            assert r.completed
            got.append(
                (
                    controller,
                    r.index,
                    r.resets,
                    r.frames,
                    r.reset_frames,
                    r.walking_frames,
                    r.physical_distance.hex(),
                    r.virtual_distance.hex(),
                    r.alignment_sum.hex(),
                    r.curvature_sum.hex(),
                )
            )
    assert got == PINNED


def test_heatmap_counts_every_traced_frame_in_its_cell() -> None:
    result = run_experiment(
        builtin_layout("paper-a"), ["arc"], paths=2, waypoints=4, seed=2, trace=True
    )
    heat = result.heatmaps["arc"]
    cols = result.traces["arc"].columns
    nx, ny = len(heat.x_edges) - 1, len(heat.y_edges) - 1
    ix = np.clip(((cols["phys_x"] - heat.x_edges[0]) / HEATMAP_CELL).astype(np.intp), 0, nx - 1)
    iy = np.clip(((cols["phys_y"] - heat.y_edges[0]) / HEATMAP_CELL).astype(np.intp), 0, ny - 1)
    expected = np.zeros((ny, nx), dtype=np.int64)
    np.add.at(expected, (iy, ix), 1)
    assert np.array_equal(heat.counts, expected)


def test_intent_matches_numpy_at_the_edge_cases() -> None:
    """The turn/walk decision where it is delicate: on the goal, bearings of
    +-pi and around the epsilon, distances around one step; the numpy
    formulas the kernel replaced are the reference."""
    rng = np.random.default_rng(7)
    n = 4000
    to = rng.normal(size=(n, 2)) * rng.choice([1e-14, 1e-3, 0.05, 1.0, 5.0], size=(n, 1))
    to[:50] = 0.0
    hv = rng.uniform(-4.0, 4.0, n)
    angle = np.arctan2(to[:, 1], to[:, 0])
    hv[50:300] = angle[50:300] - rng.choice([0.0, 1e-12, -1e-12, 2e-12, np.pi, -np.pi], 250)
    walking = rng.random(n) < 0.3
    turn_step, walk_step = np.pi / 2 * 0.05, 0.05

    remaining = np.hypot(to[:, 0], to[:, 1])
    bearing = wrap_angle(angle - hv)
    abs_bearing = np.abs(bearing)
    expected_walking = walking | (abs_bearing <= EPS)
    v_turn = np.minimum(abs_bearing, turn_step) * np.sign(bearing)
    v_turn[expected_walking] = 0.0
    v_dist = np.minimum(remaining, walk_step) * expected_walking

    got = [np.empty(n) for _ in range(4)]
    intent_kernel()(to, angle, hv, walking, turn_step, walk_step, *got)
    assert np.array_equal(walking, expected_walking)
    for value, reference in zip(got, (remaining, abs_bearing, v_turn, v_dist), strict=True):
        assert np.array_equal(value.view(np.int64), reference.view(np.int64))

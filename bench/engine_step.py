"""Per-frame cost of the session engine (plan + step: six rays, edge proximity,
gains, integration, reset check) for ARC.

Prints the median and p99 of one frame at a batch of one (a headset) on
paper-c, on a generated layout of about 2,000 edges per environment and on an
office floor of about as many (rooms, doorways, desks and columns), and the
cost per user-frame at a batch of 256 (the simulator). Run:
``python bench/engine_step.py [--frames 3000] [--rounds 3] [--variant LABEL=DIR]``:
with ``--variant`` another checkout's engine (e.g. ``git worktree add
/tmp/before <commit>``) is measured in turns, each round a fresh process per
checkout, and the ratio of the medians printed. ``bench/edges_curve.py``
shows how the cost grows with the number of edges, with and without the
spatial index.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from variants import ROOT, add_variant_argument, pin_to_one_cpu, source_path, variant_targets

from arc_rdw.core.engine import SessionEngine
from arc_rdw.core.layouts import Layout, load_layout, prepare
from arc_rdw.protocol.layout import LayoutDocument
from arc_rdw.sim.paths import WalkerParams, physical_start


def generated_layout(edges_per_env: int = 2_000) -> Layout:
    """16-gon obstacles (32-gons past 2,000 edges) in a round room (a 400-gon
    from 2,000 edges up), about ``edges_per_env`` edges each side; the room
    grows with the obstacles so that their density stays that of the
    2,000-edge one."""
    boundary_n = min(400, edges_per_env // 5)
    obstacle_sides = 16 if edges_per_env <= 2_000 else 32  # at most 500 obstacles
    n_obstacles = (edges_per_env - boundary_n) // obstacle_sides
    scale = math.sqrt(max(n_obstacles, 1) / 100)
    radius = 30.0 * max(scale, 0.3)
    ang = np.linspace(0, 2 * math.pi, boundary_n, endpoint=False)
    boundary = [(radius * math.cos(a), radius * math.sin(a)) for a in ang]
    obstacles = []
    rng = np.random.default_rng(7)
    centres: list[tuple[float, float]] = []
    while len(centres) < n_obstacles:
        c = rng.uniform(-0.75 * radius, 0.75 * radius, 2)
        if np.hypot(*c) > 0.8 * radius or np.hypot(*c) < 3:
            continue
        if any(math.dist(c, o) < 2.5 for o in centres):
            continue
        centres.append((float(c[0]), float(c[1])))
    for cx, cy in centres:
        a = np.linspace(0, 2 * math.pi, obstacle_sides, endpoint=False)
        obstacles.append([(cx + 0.8 * math.cos(t), cy + 0.8 * math.sin(t)) for t in a])
    env = {"boundary": boundary, "obstacles": obstacles}
    doc = LayoutDocument.model_validate(
        {
            "name": f"generated-{edges_per_env}",
            "physical": env,
            "virtual": env,
            "virtual_start": {"x": 0.0, "y": 0.0, "heading_deg": 90.0},
        }
    )
    return prepare(doc)


def office_layout(rows: int = 4, cols: int = 8) -> Layout:
    """An open-plan office floor, ``rows`` x ``cols`` bays of 6 x 5 m: each bay
    walled on three sides with a 1.2 m doorway in its wall, four desks with a
    chair each, and a round column at every bay corner; a 3 m corridor runs
    between the two halves. 4 x 8 bays give about 2,000 edges per environment."""
    bay_w, bay_h, corridor, wall, door = 6.0, 5.0, 3.0, 0.12, 1.2
    width = cols * bay_w
    height = rows * bay_h + corridor
    boundary = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]

    def box(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
        return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]

    obstacles: list[list[tuple[float, float]]] = []
    half = rows // 2
    for r in range(rows):
        y0 = r * bay_h + (corridor if r >= half else 0.0)
        for c in range(cols):
            x0 = c * bay_w
            # The side wall between this bay and the next (not at the floor's edge).
            if c < cols - 1:
                obstacles.append(box(x0 + bay_w - wall, y0 + 0.3, x0 + bay_w, y0 + bay_h - 0.3))
            # The wall facing the corridor, with its doorway.
            wy = y0 + bay_h - wall if r == half - 1 else y0 if r == half else None
            if wy is not None:
                mid = x0 + bay_w / 2
                obstacles.append(box(x0 + 0.3, wy, mid - door / 2, wy + wall))
                obstacles.append(box(mid + door / 2, wy, x0 + bay_w - 0.6, wy + wall))
            for i in range(4):  # desks in two pairs, a chair (an octagon) at each
                dx = x0 + 0.8 + (i % 2) * 2.4
                dy = y0 + 1.0 + (i // 2) * 2.2
                obstacles.append(box(dx, dy, dx + 1.6, dy + 0.8))
                cx, cy = dx + 0.8, dy + 1.25
                obstacles.append(
                    [
                        (cx + 0.25 * math.cos(a), cy + 0.25 * math.sin(a))
                        for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)
                    ]
                )
            if c > 0 and 0 < r < rows:  # a column at the bay's corner
                obstacles.append(
                    [
                        (x0 - 0.6 + 0.25 * math.cos(a), y0 + 0.5 + 0.25 * math.sin(a))
                        for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)
                    ]
                )
    env = {"boundary": boundary, "obstacles": obstacles}
    doc = LayoutDocument.model_validate(
        {
            "name": f"office-{rows}x{cols}",
            "physical": env,
            "virtual": env,
            "virtual_start": {
                "x": bay_w / 2,
                "y": rows // 2 * bay_h + corridor / 2,
                "heading_deg": 0.0,
            },
        }
    )
    return prepare(doc)


def time_frames(layout: Layout, batch: int, frames: int) -> np.ndarray:
    """Seconds per frame (plan + step) for users walking straight and, when the
    engine starts a reset, turning through it at 90 deg/s, as a person would.
    Starts are legal random points of free space."""
    rng = np.random.default_rng(0)
    params = WalkerParams()
    pos = np.stack([physical_start(layout.physical, rng, params) for _ in range(batch)])
    heading = rng.uniform(-math.pi, math.pi, batch)
    engine = SessionEngine(layout, "arc", phys_pos=pos, phys_heading=heading)
    step = np.full(batch, 0.05)
    still = np.zeros(batch)
    turn = math.radians(4.5)
    out = np.empty(frames)
    for i in range(frames):
        t0 = time.perf_counter()
        p = engine.phys_pos
        h = engine.phys_heading
        resetting = engine.resetting
        dist, dtheta = engine.physical_motion_for(np.where(resetting, 0.0, step), still, 0.05)
        if hasattr(engine, "reset_turn_for"):
            reset_turn, _ = engine.reset_turn_for(turn)
        else:  # an engine from before the readings' reset turns: the paper's turn
            reset_turn = np.minimum(engine.reset_remaining, turn) * engine.reset_direction
        new_p = p + dist[:, None] * np.stack([np.cos(h), np.sin(h)], axis=1)
        engine.step(new_p, h + np.where(resetting, reset_turn, dtheta), dt=0.05)
        out[i] = time.perf_counter() - t0
    return out


LAYOUTS = ("paper-c", "generated-2000", "office-4x8")
BATCHES = (1, 256)


def measure(frames: int) -> dict[str, list[float]]:
    """Median and p99 (us) of a frame, and the layout's edges (both
    environments), per layout and batch, keyed ``layout/batch``."""
    layouts = {
        "paper-c": load_layout("paper-c"),
        "generated-2000": generated_layout(),
        "office-4x8": office_layout(),
    }
    out: dict[str, list[float]] = {}
    for name in LAYOUTS:
        for batch in BATCHES:
            n = frames if batch == 1 else max(200, frames // 10)
            t = time_frames(layouts[name], batch, n)[50:] * 1e6
            edges = layouts[name].physical.edges.size + layouts[name].virtual.edges.size
            out[f"{name}/{batch}"] = [float(np.median(t)), float(np.percentile(t, 99)), edges]
    return out


def run_in(root: Path, frames: int) -> dict[str, list[float]]:
    """:func:`measure` in a fresh process importing ``arc_rdw`` from ``root``."""
    env = {**os.environ, "PYTHONPATH": source_path(root) + os.pathsep + str(ROOT / "bench")}
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run(
            [sys.executable, __file__, "--frames", str(frames), "--json"],
            env=env,
            cwd=tmp,  # not this checkout, whose folders would shadow the variant's
            check=True,
            capture_output=True,
            text=True,
        )
    result: dict[str, list[float]] = json.loads(done.stdout)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=3_000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    add_variant_argument(parser)
    args = parser.parse_args()
    if args.json:  # one measurement, for run_in
        print(json.dumps(measure(args.frames)))
        return
    targets = variant_targets(parser, args.variant)
    print(f"{args.rounds} rounds, the checkouts in turns, {pin_to_one_cpu()}")
    runs: dict[str, list[dict[str, list[float]]]] = {label: [] for label, _ in targets}
    for _ in range(args.rounds):
        for label, root in targets:
            runs[label].append(run_in(root, args.frames))
    head = f"{'layout':<16}{'edges':>7}{'batch':>7}"
    for label, _ in targets:
        head += f"{label + ' us':>14}{'p99':>9}{'us/user':>9}"
    if len(targets) > 1:
        head += "".join(f"{'x ' + label:>12}" for label, _ in targets[1:])
    print(head)
    for name in LAYOUTS:
        for batch in BATCHES:
            key = f"{name}/{batch}"
            edges = int(runs["this"][0][key][2])
            line = f"{name:<16}{edges:>7}{batch:>7}"
            medians = {}
            for label, _ in targets:
                med = float(np.median([r[key][0] for r in runs[label]]))
                p99 = float(np.median([r[key][1] for r in runs[label]]))
                medians[label] = med
                line += f"{med:>14.1f}{p99:>9.1f}{med / batch:>9.2f}"
            for label, _ in targets[1:]:
                line += f"{medians[label] / medians['this']:>12.2f}"
            print(line)


if __name__ == "__main__":
    main()

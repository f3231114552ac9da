"""CPU per pose of the server's session work, without the network.

What the WebSocket endpoint does for every pose besides reading and writing
the socket: parse the pose's JSON (``parse_client_message``), admit it
(``LiveSession.accept``), step it in a batch with every other session that
has a pose waiting (``advance_sessions``, as ``arc_rdw.live.stepper`` batches them)
building the rows the recorder buffers (``FrameRows``, not written), and
write the frame's JSON (``WireFrame.to_json``).

``--headsets`` sessions on paper-c run ARC, each fed a simulated walk at
90 Hz; the stepper's ``step_interval_ms`` is simulated by stepping, every
interval, the sessions whose next pose has arrived by then (so a batch holds
about ``headsets * 90 * interval`` sessions, one pose each). Prints the
median over ``--runs`` of CPU microseconds per pose for each part and in
total, per interval. The load benchmark (``server_load.py``) measures the same
work with the transport around it; this one shows where the server's own time
goes, reproducibly, on a busy machine.

``--variant LABEL=DIR`` measures another checkout's code (rooted at DIR) on
the same poses in the same run: every measurement is a fresh process, and
the checkouts take turns run by run, so a change in the shared machine's
load hits them alike. The ratio column is this checkout's total over the
variant's.

Run: ``python bench/live_step.py [--headsets 50,100] [--interval-ms 2,5] [--seconds 4]
[--runs 3] [--variant before=/path/to/checkout]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from variants import add_variant_argument, pin_to_one_cpu, source_path, variant_targets

RATE_HZ = 90.0
WALKS = 8
PARTS = ("parse+accept", "step", "to_json")


def pose_texts(seconds: float) -> list[list[str]]:
    """Encoded poses of :data:`WALKS` simulated ARC walks on paper-c at 90 Hz."""
    from arc_rdw.core.layouts import builtin_layout
    from arc_rdw.protocol.messages import encode_message
    from arc_rdw.replay.simulated_user import path_poses
    from arc_rdw.sim.paths import WalkerParams, make_paths

    layout = builtin_layout("paper-c")
    walker = WalkerParams(dt=1 / RATE_HZ)
    frames = int(seconds * RATE_HZ)
    specs = make_paths(layout, seed=3, indices=range(WALKS), n_waypoints=60, params=walker)
    return [
        [
            encode_message(p)
            for p in path_poses(layout, "arc", spec, walker=walker, max_frames=frames)[:frames]
        ]
        for spec in specs
    ]


def run(walks: list[list[str]], headsets: int, interval_s: float) -> dict[str, float]:
    """CPU seconds per part for every pose of ``headsets`` sessions, and the pose count.

    Imports only names every checkout since the session split has where
    they are here (``advance_sessions`` through ``arc_rdw.live.session``), so a
    variant runs this same function on its own code.
    """
    from arc_rdw.core.bank import EngineBank
    from arc_rdw.core.layouts import builtin_layout
    from arc_rdw.live.session import (  # type: ignore[attr-defined]  # re-exported, see above
        Arrival,
        LiveSession,
        advance_sessions,
    )
    from arc_rdw.protocol.messages import PoseMessage, parse_client_message
    from arc_rdw.protocol.records import FrameRows

    layout = builtin_layout("paper-c")
    records: list[FrameRows] = []
    bank = EngineBank()  # the server's: every session's engine row
    sessions = [LiveSession(layout, sink=records.append, bank=bank) for _ in range(headsets)]
    texts = [walks[i % WALKS] for i in range(headsets)]
    n = min(len(t) for t in texts)
    # Headset i sends pose k at (k + i / headsets) / 90 s, as the load benchmark staggers them.
    send_at = (np.arange(n)[None, :] + np.arange(headsets)[:, None] / headsets) / RATE_HZ
    parts = dict.fromkeys(PARTS, 0.0)
    clock: Callable[[], float] = time.process_time
    next_pose = [0] * headsets
    t = 0.0
    poses = 0
    while min(next_pose) < n:
        t += interval_s
        t0 = clock()
        work = []
        for i, session in enumerate(sessions):
            arrivals = []
            k = next_pose[i]
            while k < n and send_at[i, k] <= t:
                message = parse_client_message(texts[i][k])
                assert isinstance(message, PoseMessage)
                session.accept(message)
                arrivals.append(Arrival(message, 0.0))
                k += 1
            next_pose[i] = k
            if arrivals:
                work.append((session, arrivals))
                poses += len(arrivals)
        t1 = clock()
        if not work:
            continue
        frames = advance_sessions(work)
        t2 = clock()
        for frame in frames:
            frame.to_json()
        t3 = clock()
        parts["parse+accept"] += t1 - t0
        parts["step"] += t2 - t1
        parts["to_json"] += t3 - t2
        records.clear()
    parts["poses"] = poses
    return parts


def measure(root: Path, walks_file: Path, headsets: int, interval_ms: float) -> dict[str, float]:
    """µs per pose of each part, measured by a fresh process on the code at ``root``."""
    path = source_path(root)
    env = dict(os.environ, PYTHONPATH=path)
    out = subprocess.run(
        [sys.executable, __file__, "--worker", str(walks_file), str(headsets), str(interval_ms)],
        env=env,
        cwd=tempfile.gettempdir(),  # not this checkout, whose folders would shadow the variant's
        check=True,
        stdout=subprocess.PIPE,
        text=True,
    ).stdout
    result: dict[str, float] = json.loads(out)
    return {key: result[key] / result["poses"] * 1e6 for key in PARTS}


def _check_origin(roots: list[str]) -> None:
    """Refuse a measurement that ran code from outside the checkout measured.

    A module the checkout lacks would be found in the installed (editable)
    package instead, silently mixing two versions.
    """
    for name, module in list(sys.modules.items()):
        origin = getattr(module, "__file__", None)
        outside = origin is not None and not any(
            Path(origin).is_relative_to(root) for root in roots
        )
        if name.startswith("arc_rdw.") and outside:
            sys.exit(f"{name} came from {origin}, not from {' or '.join(roots)}")


def main() -> None:
    if sys.argv[1:2] == ["--worker"]:
        walks_path, headsets, interval_ms = sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
        walks = json.loads(Path(walks_path).read_text())
        # A first pass, not counted: what a server process pays once (loading
        # the compiled per-frame code, first-use caches) is not a cost per pose.
        run(walks, headsets, interval_ms / 1e3)
        result = run(walks, headsets, interval_ms / 1e3)
        _check_origin(os.environ["PYTHONPATH"].split(os.pathsep))
        print(json.dumps(result))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--headsets", default="50,100", help="comma-separated counts")
    parser.add_argument("--interval-ms", default="2,5", help="comma-separated step intervals")
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated seconds per run")
    parser.add_argument("--runs", type=int, default=3)
    add_variant_argument(parser)
    args = parser.parse_args()
    targets = variant_targets(parser, args.variant)
    print(pin_to_one_cpu())
    configs = [
        (int(h), float(ms)) for h in args.headsets.split(",") for ms in args.interval_ms.split(",")
    ]
    results: dict[tuple[str, int, float], list[dict[str, float]]] = {}
    with tempfile.TemporaryDirectory(prefix="arc-rdw-live-step-") as tmp:
        walks_file = Path(tmp) / "walks.json"
        walks_file.write_text(json.dumps(pose_texts(args.seconds)))
        for _ in range(args.runs):
            for headsets, ms in configs:
                for label, root in targets:
                    us = measure(root, walks_file, headsets, ms)
                    results.setdefault((label, headsets, ms), []).append(us)
    print(f"paper-c, ARC, {args.seconds:g} s at {RATE_HZ:g} Hz per headset, median of {args.runs}")
    print(
        f"{'target':>8} {'headsets':>8} {'interval':>8} {'batch':>6} {'parse+accept':>13} "
        f"{'step':>8} {'to_json':>8} {'total us/pose':>14} {'ratio':>6}"
    )
    for headsets, ms in configs:
        totals: dict[str, float] = {}
        for label, _ in targets:
            runs = results[(label, headsets, ms)]
            us = {key: float(np.median([r[key] for r in runs])) for key in PARTS}
            totals[label] = float(np.median([sum(r.values()) for r in runs]))
            ratio = totals["this"] / totals[label] if label != "this" else 1.0
            batch = headsets * RATE_HZ * ms / 1e3
            print(
                f"{label:>8} {headsets:>8} {ms:>6g}ms {batch:>6.1f} {us['parse+accept']:>13.1f} "
                f"{us['step']:>8.1f} {us['to_json']:>8.1f} {totals[label]:>14.1f} {ratio:>6.2f}"
            )


if __name__ == "__main__":
    main()

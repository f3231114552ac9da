"""Frames per CPU second of ``arc-rdw simulate``, the command users run, end to end.

Each measurement is a fresh ``arc-rdw simulate`` process (start-up, path
generation, the batch's tail as paths finish, per-frame metrics, the outputs
and plots, all included) with one worker, so its CPU time is the whole cost.
The figure is the frames it reports (``summary.json``) over the child's user
plus system CPU seconds (``RUSAGE_CHILDREN``), which a busy shared machine
skews less than wall time would.

``--variant LABEL=DIR`` runs another checkout's code (rooted at DIR, e.g.
made by ``git worktree add /tmp/before <commit>``) the same way in the same
run; the checkouts take turns run by run, so a change in the machine's load
hits them alike, and the ratio column is this checkout's median over the
variant's. ``bench/simulate_fps.py`` is the microbenchmark beside this one (the
walker loop only).

Run: ``python bench/simulate_e2e.py [--layout paper-c] [--controllers arc,apf,s2c]
[--paths 20] [--waypoints 100] [--runs 3] [--variant before=/tmp/before]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from variants import add_variant_argument, pin_to_one_cpu, source_path, variant_targets


def cpu_model() -> str:
    """The CPU model as ``lscpu`` names it (``/proc/cpuinfo`` on Linux)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def children_cpu() -> float:
    """User plus system CPU seconds of the finished children so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def measure(root: Path, args: argparse.Namespace, controller: str) -> tuple[int, float]:
    """(frames, CPU seconds) of one ``arc-rdw simulate`` run on the code at ``root``."""
    path = source_path(root)
    env = dict(os.environ, PYTHONPATH=path, MPLBACKEND="Agg")
    with tempfile.TemporaryDirectory(prefix="arc-rdw-e2e-") as tmp:
        out = Path(tmp) / "out"
        argv = [
            sys.executable,
            "-c",
            "import sys; from arc_rdw.cli import main; sys.exit(main())",
            "simulate",
            "--layout",
            args.layout,
            "--controllers",
            controller,
            "--paths",
            str(args.paths),
            "--waypoints",
            str(args.waypoints),
            "--seed",
            str(args.seed),
            "--workers",
            "1",
            "--out",
            str(out),
        ]
        before = children_cpu()
        subprocess.run(
            argv,
            env=env,
            cwd=tmp,  # not this checkout, whose folders would shadow the variant's
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        cpu = children_cpu() - before
        summary = json.loads((out / "summary.json").read_text())
    return int(summary["frames"]), cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layout", default="paper-c")
    parser.add_argument("--controllers", default="arc,apf,s2c")
    parser.add_argument("--paths", type=int, default=20)
    parser.add_argument("--waypoints", type=int, default=100)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--runs", type=int, default=3)
    add_variant_argument(parser)
    args = parser.parse_args()
    targets = variant_targets(parser, args.variant)
    pinned = pin_to_one_cpu()
    controllers = args.controllers.split(",")
    fps: dict[tuple[str, str], list[float]] = {}
    frames: dict[tuple[str, str], int] = {}
    for _ in range(args.runs):
        for controller in controllers:
            for label, root in targets:
                n, cpu = measure(root, args, controller)
                frames[(label, controller)] = n
                fps.setdefault((label, controller), []).append(n / cpu)
    print(
        f"arc-rdw simulate --layout {args.layout} --paths {args.paths} "
        f"--waypoints {args.waypoints} --seed {args.seed} --workers 1, "
        f"median of {args.runs}; CPU: {cpu_model()}, {pinned}"
    )
    print(f"{'controller':<11}{'target':>8}{'frames':>10}{'frames/CPU s':>14}{'ratio':>7}")
    for controller in controllers:
        ref = float(np.median(fps[("this", controller)]))
        for label, _ in targets:
            med = float(np.median(fps[(label, controller)]))
            ratio = ref / med
            print(
                f"{controller:<11}{label:>8}{frames[(label, controller)]:>10,}"
                f"{med:>14,.0f}{ratio:>7.2f}"
            )


if __name__ == "__main__":
    main()

"""Speed work must not move a single result.

The per-frame rules run as compiled loops (``arc_rdw.core.step_kernel``,
``motion``, the controllers' and the walker's kernels), which replaced NumPy
code operation for operation. These files are the metrics that NumPy code
wrote (``arc-rdw simulate``, three paths of ten waypoints, seed 3, each
reading, Environments B and C, every controller): a kernel that changes the
order of one floating-point operation changes a trajectory, and with it
these bytes. Regenerate them only for a change of a rule, and say so.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from arc_rdw.cli import main

FROZEN = Path(__file__).parent / "frozen"


@pytest.mark.parametrize(
    ("reading", "layout"),
    [(r, e) for r in ("paper", "author") for e in ("paper-b", "paper-c")],
)
def test_metrics_are_those_the_numpy_engine_wrote(
    reading: str, layout: str, tmp_path: Path
) -> None:
    args = ["--layout", layout, "--reading", reading, "--paths", "3", "--waypoints", "10"]
    args += ["--seed", "3", "--workers", "1", "--out", str(tmp_path)]
    assert main(["simulate", *args]) == 0
    got = (tmp_path / "metrics.csv").read_text()
    expected = (FROZEN / f"{reading}-{layout}.csv").read_text()
    assert got.splitlines() == expected.splitlines()

"""Freed memory kept for reuse: batch steps of many headsets do not fault their pages in anew.

Each case runs in its own interpreter, since the allocator's settings last
for the life of a process.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

# Page faults per computation of the distances from 1,000 users to every edge
# of paper-c (numpy temporaries of about 370 KB each, above glibc's default
# 128 KiB threshold for returning freed memory), after a warm-up, starting from
# glibc's default thresholds; the mode says what the process did then.
_SCRIPT = textwrap.dedent(
    """
    import asyncio, resource, sys
    import numpy as np
    from arc_rdw.core.geometry import edge_proximity
    from arc_rdw.core.layouts import builtin_layout

    def faults_per_computation() -> float:
        edges = builtin_layout("paper-c").physical.edges
        pos = np.random.default_rng(0).uniform(-2, 2, (1000, 2))
        for _ in range(50):
            edge_proximity(edges, pos).distance
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(200):
            edge_proximity(edges, pos).distance
        return (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 200

    from arc_rdw.web.allocator import keep_freed_memory

    # glibc's default thresholds, fixed: left to adjust themselves, they
    # depend on what the process allocated before (imports included).
    assert keep_freed_memory(128 * 1024, 128 * 1024)
    mode = sys.argv[1]
    if mode == "keep":
        assert keep_freed_memory()
    if mode == "server":
        from conftest import make_settings
        from server_process import free_port
        from arc_rdw.web.runner import ArcRdwServer, uvicorn_config

        server = ArcRdwServer(uvicorn_config(make_settings(sys.argv[2], port=free_port())))

        async def main() -> float:
            serving = asyncio.create_task(server.serve())
            while not (server.started or serving.done()):
                await asyncio.sleep(0.01)
            assert server.started, "the server did not start"
            faults = faults_per_computation()
            server.should_exit = True
            await asyncio.wait_for(serving, 15)
            return faults

        print(asyncio.run(main()))
    else:
        print(faults_per_computation())
    """
)


def _faults(mode: str, tmp_path: Path) -> float:
    tests = Path(__file__).parents[1]
    done = subprocess.run(
        [sys.executable, "-c", _SCRIPT, mode, str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tests.parent,
        env={"PYTHONPATH": str(tests), "PATH": "/usr/bin:/bin"},
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return float(done.stdout.split()[-1])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc")
def test_a_server_keeps_freed_memory_so_large_batches_do_not_fault(tmp_path: Path) -> None:
    """By default glibc gives a step's freed temporaries back to the kernel and
    faults them in again on the next step; the server keeps them."""
    assert _faults("none", tmp_path) > 20  # what the server avoids
    assert _faults("keep", tmp_path) < 1
    assert _faults("server", tmp_path) < 1

"""What ``arc-rdw`` imports before it knows the command: no heavy library.

Every command builds the whole parser first, and each worker process of
``simulate`` (spawned) imports the ``arc-rdw`` script's module again, so an
import at the top of a command module is paid by every command and every
worker. Each check runs in a fresh interpreter on this checkout's code.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: Libraries that only some commands need, each imported by the command's handler.
HEAVY = frozenset(
    {
        "numpy",
        "shapely",
        "numba",
        "scipy",
        "matplotlib",
        "pyarrow",
        "tqdm",
        "sqlalchemy",
        "pydantic_settings",
        "fastapi",
        "uvicorn",
    }
)


def imported_by(argv: list[str]) -> set[str]:
    """Top-level names of the modules loaded by ``arc-rdw ARGV`` (its output discarded)."""
    code = (
        "import contextlib, io, json, sys\n"
        "from arc_rdw.cli import main\n"
        "sink = io.StringIO()\n"
        "with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):\n"
        f"    main({argv!r})\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    path = os.pathsep.join(str(ROOT / part) for part in ("protocol", "server"))
    proc = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, "PYTHONPATH": path},
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return {name.partition(".")[0] for name in json.loads(proc.stdout)}


def test_help_imports_no_heavy_library() -> None:
    heavy = imported_by(["--help"]) & HEAVY
    assert not heavy


def test_serve_help_imports_neither_the_settings_nor_the_engine() -> None:
    heavy = imported_by(["serve", "--help"]) & HEAVY
    assert not heavy


def test_layout_list_does_not_import_the_engine() -> None:
    heavy = imported_by(["layout", "list"]) & HEAVY
    assert not heavy

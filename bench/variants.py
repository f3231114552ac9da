"""Another checkout's code measured beside this one's (``--variant LABEL=DIR``).

A variant runs in its own process with its two source roots first on
``PYTHONPATH`` (and a working directory outside this checkout, whose folders
would otherwise shadow it), so a benchmark compares a change with the code
before it in one run, on one machine.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

#: This checkout's root.
ROOT = Path(__file__).resolve().parent.parent


def source_path(root: Path) -> str:
    """The ``PYTHONPATH`` that imports ``arc_rdw`` from the checkout at ``root``."""
    return os.pathsep.join([str(root / "protocol"), str(root / "server")])


def add_variant_argument(parser: argparse.ArgumentParser) -> None:
    """``--variant LABEL=DIR``, repeatable."""
    parser.add_argument(
        "--variant",
        action="append",
        default=[],
        metavar="LABEL=DIR",
        help="also measure the checkout rooted at DIR, labelled LABEL, taking turns",
    )


def variant_targets(parser: argparse.ArgumentParser, specs: list[str]) -> list[tuple[str, Path]]:
    """``("this", ROOT)`` and each ``LABEL=DIR`` as ``(label, root)``; a spec
    that is not ``LABEL=DIR`` of a checkout is refused with the parser's error."""
    targets = [("this", ROOT)]
    for spec in specs:
        label, sep, root = spec.partition("=")
        path = Path(root).resolve()
        if not (sep and label and (path / "server" / "arc_rdw").is_dir()):
            parser.error(f"--variant {spec!r}: expected LABEL=DIR, DIR a checkout of arc-rdw")
        targets.append((label, path))
    return targets


def pin_to_one_cpu() -> str:
    """Pin this process, and so every process it starts, to one CPU (the
    highest-numbered it may use), so that the checkouts compared share one
    core: on a shared VM one core may run at half another's speed for
    minutes. Returns a note for the output, e.g. ``"pinned to CPU 1"``."""
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity here)"
    cpu = sorted(os.sched_getaffinity(0))[-1]
    os.sched_setaffinity(0, {cpu})
    return f"pinned to CPU {cpu}"

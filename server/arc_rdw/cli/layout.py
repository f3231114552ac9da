"""``arc-rdw layout``: inspect, check and export layout documents.

``list`` and ``export`` give a user a built-in layout to start a custom one
from; ``check`` is the quick gate before uploading a file (exit status 0/1,
problems on stderr, so it works in scripts); ``info`` describes a valid
layout, including the paper's complexity measures. The engine (numpy,
shapely) is imported when a sub-command runs, not when the parser is built,
so that every other ``arc-rdw`` command starts without it.
"""

from __future__ import annotations

import argparse
import json
import math
import re
from typing import TYPE_CHECKING

from arc_rdw.protocol.errors import ArcRdwError

if TYPE_CHECKING:
    from arc_rdw.core.layouts import Environment

__all__ = ["BUILTIN_LAYOUTS", "DEFAULT_SPACING", "register"]

#: The built-in layouts and the paper's complexity grid spacing, for
#: ``choices=`` and ``default=`` (``arc_rdw.core.layouts.BUILTIN_LAYOUTS``,
#: ``arc_rdw.core.complexity.DEFAULT_SPACING``), spelled here so that building
#: the parser does not import the engine; a test keeps them equal.
BUILTIN_LAYOUTS = ("paper-a", "paper-b", "paper-c")
DEFAULT_SPACING = 0.5

#: A ``[x, y]`` vertex as ``json.dumps(..., indent=2)`` spreads it over four lines.
_SPREAD_VERTEX = re.compile(r"\[\s*(-?[0-9.eE+-]+),\s*(-?[0-9.eE+-]+)\s*\]")


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``layout`` and its sub-commands to the top-level parser."""
    parser = subparsers.add_parser(
        "layout",
        help="inspect, check and export layouts",
        description="Inspect, check and export layout documents (built-in names or JSON files).",
    )
    commands = parser.add_subparsers(title="layout commands", metavar="COMMAND", required=True)

    listing = commands.add_parser("list", help="print the built-in layout names")
    listing.set_defaults(handler=_list)

    info = commands.add_parser(
        "info", help="describe a layout: sizes, areas, edges, C(E), complexity ratio"
    )
    info.add_argument("layout", metavar="NAME|FILE", help="built-in name or layout JSON file")
    info.add_argument(
        "--spacing",
        type=_positive_metres,
        default=DEFAULT_SPACING,
        help=f"complexity grid spacing in metres (default {DEFAULT_SPACING}, the paper's)",
    )
    info.set_defaults(handler=_info)

    check = commands.add_parser("check", help="validate a layout file (exit 1 if invalid)")
    check.add_argument("layout", metavar="FILE", help="layout JSON file (or built-in name)")
    check.set_defaults(handler=_check)

    export = commands.add_parser(
        "export", help="print a built-in layout as JSON, to start a custom one from"
    )
    export.add_argument("name", metavar="NAME", choices=BUILTIN_LAYOUTS, help="built-in name")
    export.set_defaults(handler=_export)


def _positive_metres(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a positive number of metres, got {text!r}")
    return value


def _list(args: argparse.Namespace) -> int:
    for name in BUILTIN_LAYOUTS:
        print(name)
    return 0


def _check(args: argparse.Namespace) -> int:
    from arc_rdw.core.layouts import load_layout

    layout = load_layout(args.layout)
    print(f"OK {layout.name} (digest {layout.digest})")
    return 0


def _export(args: argparse.Namespace) -> int:
    from arc_rdw.core.layouts import builtin_layout

    document = builtin_layout(args.name).document.model_dump(mode="json")
    print(_SPREAD_VERTEX.sub(r"[\1, \2]", json.dumps(document, indent=2)))
    return 0


def _info(args: argparse.Namespace) -> int:
    from arc_rdw.core.complexity import complexity_report
    from arc_rdw.core.layouts import load_layout

    layout = load_layout(args.layout)
    try:
        report = complexity_report(layout, spacing=args.spacing)
    except ValueError as exc:  # a grid too large for this layout's size
        raise ArcRdwError(str(exc)) from exc
    envs = (layout.physical, layout.virtual)
    rows = [
        ("boundary", [_size(e) for e in envs]),
        ("free area", [f"{e.free.area:.2f} m²" for e in envs]),
        ("edges", [str(e.edges.size) for e in envs]),
        ("obstacles", [str(len(e.obstacles)) for e in envs]),
        (f"C(E) ({report.spacing:g} m grid)", [_metres(report.physical), _metres(report.virtual)]),
        ("C(E) samples", [str(report.physical_samples), str(report.virtual_samples)]),
    ]
    print(f"{layout.name} (digest {layout.digest})")
    if layout.document.description:
        print(layout.document.description)
    print()
    label = max(len(name) for name, _ in rows) + 2
    column = max(len(cell) for _, cells in rows for cell in cells) + 2
    print(f"{'':<{label}}{'physical':<{column}}virtual")
    for name, (physical, virtual) in rows:
        print(f"{name:<{label}}{physical:<{column}}{virtual}")
    print()
    ratio = "n/a" if math.isnan(report.ratio) else f"{report.ratio:.3f}"
    print(f"complexity ratio  {ratio}  (C(physical) / C(virtual))")
    print("validation        valid")
    return 0


def _size(env: Environment) -> str:
    minx, miny, maxx, maxy = env.bounds
    return f"{maxx - minx:g} x {maxy - miny:g} m"


def _metres(value: float) -> str:
    return "n/a" if math.isnan(value) else f"{value:.3f} m"

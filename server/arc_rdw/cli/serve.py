"""``arc-rdw serve``: run the WebSocket and REST server.

Options override the ``ARC_RDW_*`` environment variables, which override
the defaults (:class:`arc_rdw.web.settings.Settings`). The settings (pydantic,
SQLAlchemy) and the uvicorn setup itself (:mod:`arc_rdw.web.runner`) are
imported only when the command runs, so other ``arc-rdw`` commands do not
load them.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from arc_rdw.protocol.errors import ArcRdwError

if TYPE_CHECKING:
    from arc_rdw.web.settings import Settings

__all__ = ["LOG_LEVELS", "register", "settings_from_args"]

#: The log levels, for ``choices=`` (``arc_rdw.web.settings.LogLevel``), spelled
#: here so that building the parser does not import the settings and
#: SQLAlchemy with them; a test keeps the two equal.
LOG_LEVELS = ("critical", "error", "warning", "info", "debug", "trace")

_OPTIONS = ("host", "port", "database_url", "data_dir", "log_level")


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``serve`` to the top-level parser."""
    parser = subparsers.add_parser(
        "serve",
        help="run the WebSocket and REST server",
        description=(
            "Run the arc-rdw server. Every option is also an ARC_RDW_* environment "
            "variable (docs/server.md lists them all); options given here win."
        ),
    )
    parser.add_argument("--host", help="interface to listen on (default 127.0.0.1)")
    parser.add_argument("--port", type=int, help="TCP port (default 8765)")
    parser.add_argument(
        "--database-url",
        help="SQLAlchemy async URL (default sqlite+aiosqlite:///DATA_DIR/arc-rdw.db)",
    )
    parser.add_argument("--data-dir", type=Path, help="data directory (default ./data)")
    parser.add_argument("--log-level", choices=LOG_LEVELS, help="default info")
    parser.set_defaults(handler=_run)


def settings_from_args(args: argparse.Namespace) -> Settings:
    """Settings from the environment, overridden by the options given."""
    from pydantic import ValidationError

    from arc_rdw.web.settings import Settings

    overrides = {
        name: getattr(args, name) for name in _OPTIONS if getattr(args, name, None) is not None
    }
    try:
        return Settings(**overrides)
    except ValidationError as exc:
        problems = "; ".join(
            f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}"
            for e in exc.errors(include_url=False)
        )
        raise ArcRdwError(f"invalid settings: {problems}") from None


def _run(args: argparse.Namespace) -> int:
    from arc_rdw.web.runner import serve

    return 0 if serve(settings_from_args(args)) else 1

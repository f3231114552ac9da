"""``arc-rdw serve`` and ``arc-rdw schema``: options, settings errors, schema output, startup."""

from __future__ import annotations

import argparse
import asyncio
import gc
import json
from pathlib import Path
from typing import get_args

import pytest

from arc_rdw.cli import main
from arc_rdw.cli.serve import LOG_LEVELS, settings_from_args
from arc_rdw.web.runner import DEFAULT_WS, ArcRdwServer, uvicorn_config
from arc_rdw.web.settings import LogLevel
from conftest import make_settings
from server_process import free_port
from waiting import eventually


def test_options_override_the_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("ARC_RDW_PORT", "9000")
    monkeypatch.setenv("ARC_RDW_HOST", "0.0.0.0")
    args = argparse.Namespace(
        host=None, port=9100, database_url=None, data_dir=tmp_path, log_level="debug"
    )
    settings = settings_from_args(args)
    assert (settings.host, settings.port, settings.log_level) == ("0.0.0.0", 9100, "debug")
    assert settings.database_url.endswith(f"{tmp_path.as_posix()}/arc-rdw.db")


def test_the_command_lines_log_levels_are_the_settings() -> None:
    assert get_args(LogLevel) == LOG_LEVELS


def test_bad_settings_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["serve", "--database-url", "mysql://x/y"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("arc-rdw: error: invalid settings: database_url")
    assert "Traceback" not in err


def test_uvicorn_config(tmp_path: Path) -> None:
    args = argparse.Namespace(
        host=None, port=None, database_url=None, data_dir=tmp_path, log_level=None
    )
    config = uvicorn_config(settings_from_args(args))
    assert config.ws == DEFAULT_WS == "websockets-sansio"
    assert config.ws_per_message_deflate is False
    assert config.ws_max_size == 4096
    assert (config.ws_ping_interval, config.ws_ping_timeout) == (2.0, 3.0)
    assert config.timeout_graceful_shutdown == 5
    assert config.access_log is False
    assert (config.host, config.port) == ("127.0.0.1", 8765)


def test_schema_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "schema"
    assert main(["schema", "--out", str(out)]) == 0
    written = capsys.readouterr().out.split()
    assert len(written) >= 9
    committed = Path(__file__).parents[2] / "protocol" / "schema"
    for name in ("pose.json", "frame.json", "asyncapi.json"):
        assert json.loads((out / name).read_text()) == json.loads((committed / name).read_text())


def test_the_server_freezes_what_it_built_before_serving(tmp_path: Path) -> None:
    """What exists once the server listens (app, services, modules) is out of
    the collector's full collections, which otherwise stalled a loaded server
    for some 90 ms each."""
    server = ArcRdwServer(uvicorn_config(make_settings(tmp_path, port=free_port())))

    async def main() -> int:
        serving = asyncio.create_task(server.serve())
        await eventually(lambda: server.started or serving.done(), what="the server started")
        assert server.started, "the server did not start"
        frozen = gc.get_freeze_count()
        server.should_exit = True
        await asyncio.wait_for(serving, 15)
        return frozen

    gc.unfreeze()
    try:
        assert gc.get_freeze_count() == 0
        assert asyncio.run(main()) > 10_000
    finally:
        gc.unfreeze()  # the test process's own objects go back to the collector

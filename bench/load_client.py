"""A lean WebSocket client for load generation: pre-masked frames on a bare asyncio protocol.

``server_load.py`` runs up to hundreds of simulated headsets on the same
2-core machine as the server it measures, so every microsecond the load
generator spends per pose is taken from the server. A full client library
(``websockets``) costs about 60 µs of CPU per pose sent and frame read,
which made the generator use more than half a core at 100 headsets. This one
does only what a headset's traffic needs:

- the opening handshake (RFC 6455 section 4), checking the 101 and the accept key;
- text frames out, masked as a client must, each frame (mask included)
  built before the run starts (:func:`masked_text_frame`);
- text frames in, unmasked, handed over as the server sent them;
- answering pings with pongs (uvicorn pings every few seconds and closes a
  connection that does not answer), and noticing a close.

Fragmented messages, extensions and binary messages are refused (the
server sends none of them). Nothing here is used by the product: the replay
client and the tests use ``websockets``.
"""

from __future__ import annotations

import asyncio
import base64
import hashlib
import os
import struct
from collections.abc import Callable

import numpy as np

__all__ = ["LeanClient", "connect", "masked_text_frame"]

_GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
_TEXT, _CLOSE, _PING, _PONG = 0x1, 0x8, 0x9, 0xA


def masked_text_frame(text: str, mask: bytes) -> bytes:
    """A client-to-server text frame (FIN set) carrying ``text``, masked with ``mask``."""
    return _masked_frame(_TEXT, text.encode(), mask)


def _masked_frame(opcode: int, payload: bytes, mask: bytes) -> bytes:
    n = len(payload)
    if n < 126:
        header = struct.pack("!BB", 0x80 | opcode, 0x80 | n)
    elif n < 1 << 16:
        header = struct.pack("!BBH", 0x80 | opcode, 0x80 | 126, n)
    else:
        header = struct.pack("!BBQ", 0x80 | opcode, 0x80 | 127, n)
    data = np.frombuffer(payload, dtype=np.uint8)
    key = np.resize(np.frombuffer(mask, dtype=np.uint8), n)
    return header + mask + (data ^ key).tobytes()


class LeanClient(asyncio.Protocol):
    """One connection; ``on_text`` gets each text message the server sends."""

    def __init__(self, on_text: Callable[[str], None]) -> None:
        self.on_text = on_text
        self.transport: asyncio.Transport | None = None
        self._buffer = b""
        self._handshaken = False
        self._key = base64.b64encode(os.urandom(16))
        self.opened: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        #: Set when the server closed (close frame or end of stream).
        self.closed: asyncio.Future[None] = asyncio.get_running_loop().create_future()

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport  # type: ignore[assignment]  # uvloop's is no asyncio.Transport

    def request(self, host: str, port: int, path: str, headers: dict[str, str]) -> None:
        lines = [
            f"GET {path} HTTP/1.1",
            f"Host: {host}:{port}",
            "Upgrade: websocket",
            "Connection: Upgrade",
            f"Sec-WebSocket-Key: {self._key.decode()}",
            "Sec-WebSocket-Version: 13",
            *(f"{name}: {value}" for name, value in headers.items()),
        ]
        assert self.transport is not None
        self.transport.write(("\r\n".join(lines) + "\r\n\r\n").encode())

    def send_frame(self, frame: bytes) -> None:
        """Write a frame built by :func:`masked_text_frame` (a no-op once closed)."""
        if self.transport is not None and not self.transport.is_closing():
            self.transport.write(frame)

    def data_received(self, data: bytes) -> None:
        buffer = self._buffer + data if self._buffer else data
        if not self._handshaken:
            end = buffer.find(b"\r\n\r\n")
            if end < 0:
                self._buffer = buffer
                return
            self._check_response(buffer[:end])
            buffer = buffer[end + 4 :]
        self._buffer = self._frames(buffer)

    def _check_response(self, head: bytes) -> None:
        status, *header_lines = head.decode("latin-1").split("\r\n")
        headers = {
            k.strip().lower(): v.strip() for k, _, v in (h.partition(":") for h in header_lines)
        }
        expected = base64.b64encode(hashlib.sha1(self._key + _GUID).digest()).decode()
        if not status.startswith("HTTP/1.1 101"):
            self._fail(RuntimeError(f"handshake refused: {status}"))
        elif headers.get("sec-websocket-accept") != expected:
            self._fail(RuntimeError("handshake: wrong Sec-WebSocket-Accept"))
        else:
            self._handshaken = True
            self.opened.set_result(None)

    def _frames(self, buffer: bytes) -> bytes:
        """Handle every whole frame in ``buffer``; the incomplete rest."""
        at, size = 0, len(buffer)
        while size - at >= 2:
            first, second = buffer[at], buffer[at + 1]
            n, head = second & 0x7F, 2
            if n == 126:
                if size - at < 4:
                    break
                n, head = int.from_bytes(buffer[at + 2 : at + 4], "big"), 4
            elif n == 127:
                if size - at < 10:
                    break
                n, head = int.from_bytes(buffer[at + 2 : at + 10], "big"), 10
            if size - at < head + n:
                break
            payload = buffer[at + head : at + head + n]
            at += head + n
            opcode = first & 0x0F
            if not first & 0x80 or second & 0x80 or first & 0x70:
                self._fail(RuntimeError(f"unsupported frame header {first:#x} {second:#x}"))
                return b""
            if opcode == _TEXT:
                self.on_text(payload.decode())
            elif opcode == _PING:
                self.send_frame(_masked_frame(_PONG, payload, os.urandom(4)))
            elif opcode == _CLOSE:
                self.send_frame(_masked_frame(_CLOSE, payload[:2], os.urandom(4)))
                self._finish()
                return b""
            elif opcode != _PONG:
                self._fail(RuntimeError(f"unexpected opcode {opcode}"))
                return b""
        return buffer[at:]

    def close(self, code: int = 1000) -> None:
        """Send a close frame and stop reading."""
        self.send_frame(_masked_frame(_CLOSE, code.to_bytes(2, "big"), os.urandom(4)))
        if self.transport is not None:
            self.transport.close()

    def connection_lost(self, exc: Exception | None) -> None:
        if not self.opened.done():
            self.opened.set_exception(exc or ConnectionError("closed during the handshake"))
        self._finish()

    def _finish(self) -> None:
        if not self.closed.done():
            self.closed.set_result(None)

    def _fail(self, exc: Exception) -> None:
        if not self.opened.done():
            self.opened.set_exception(exc)
        elif not self.closed.done():
            self.closed.set_exception(exc)
        if self.transport is not None:
            self.transport.abort()


async def connect(url: str, on_text: Callable[[str], None], headers: dict[str, str]) -> LeanClient:
    """Open a ``ws://host:port/path`` connection; the client once the handshake is done."""
    if not url.startswith("ws://"):
        raise ValueError(f"only ws:// URLs are supported, got {url!r}")
    hostport, _, path = url[len("ws://") :].partition("/")
    host, _, port = hostport.rpartition(":")
    loop = asyncio.get_running_loop()
    _, client = await loop.create_connection(lambda: LeanClient(on_text), host, int(port))
    client.request(host, int(port), "/" + path, headers)
    await client.opened
    return client

"""The console's web server: Starlette on uvicorn (with `websockets`), on
the loopback address only.

`GET /` is the page (one self-contained file: its script and styles inline,
nothing fetched from anywhere); `/ws` is the protocol's WebSocket
(docs/console.md). A message that does not parse gets its `error` at once,
from here; every other goes to the mission's thread through the hub.
`ConsoleServer` runs uvicorn in a thread of its own, so the mission keeps
the main thread (and Ctrl-C).
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import threading
import time
from importlib import resources
from typing import Any

import uvicorn
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

from executive.console.hub import Hub
from executive.console.protocol import SCHEMA, ProtocolError, error, parse

STARTUP_TIMEOUT = 10.0  # s for uvicorn to listen
# uvicorn says nothing of its own (a port in use is the console's clear error)
QUIET: dict[str, Any] = {
    "version": 1,
    "disable_existing_loggers": False,
    "handlers": {"null": {"class": "logging.NullHandler"}},
    "loggers": {name: {"handlers": ["null"], "propagate": False}
                for name in ("uvicorn", "uvicorn.error", "uvicorn.access", "uvicorn.asgi")},
}  # fmt: skip


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def page() -> str:
    return resources.files("executive.console").joinpath("page.html").read_text(encoding="utf-8")


def make_app(hub: Hub) -> Starlette:
    text = page()

    async def index(request: Request) -> HTMLResponse:
        return HTMLResponse(text)

    async def schema(request: Request) -> JSONResponse:
        return JSONResponse(SCHEMA)

    async def socket(websocket: WebSocket) -> None:
        await websocket.accept()
        client, outbox = hub.open()

        async def pump() -> None:
            while True:
                await websocket.send_text(await outbox.get())

        sender = asyncio.create_task(pump())
        try:
            while True:
                message = await websocket.receive()
                if message["type"] == "websocket.disconnect":
                    break
                raw = message.get("text")
                if raw is None:
                    raw = message.get("bytes") or b""
                try:
                    hub.received(client, parse(raw))
                except ProtocolError as exc:
                    outbox.put_nowait(_text(error(str(exc))))
        except WebSocketDisconnect:
            pass
        finally:
            hub.close(client)
            sender.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await sender

    return Starlette(routes=[Route("/", index), Route("/schema.json", schema),
                             WebSocketRoute("/ws", socket)])  # fmt: skip


def _text(message: dict[str, Any]) -> str:
    import json

    return json.dumps(message, separators=(",", ":"))


class ConsoleServer:
    """uvicorn serving the console on (host, port) in a thread; port 0
    picks a free one (`port` says which, once started)."""

    def __init__(self, hub: Hub, host: str = "127.0.0.1", port: int = 0) -> None:
        if not is_loopback(host):
            raise ValueError(f"{host}: the console serves on a loopback address only")
        config = uvicorn.Config(make_app(hub), host=host, port=port, ws="websockets-sansio",
                                lifespan="off", log_config=QUIET, log_level="warning")  # fmt: skip
        self.host = host
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, name="console-server", daemon=True)
        self.port = port

    def start(self) -> None:
        self.thread.start()
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not self.server.started:
            if not self.thread.is_alive():
                raise OSError(f"the console could not listen on {self.host}:{self.port}")
            if time.monotonic() > deadline:
                raise OSError("the console's server did not start")
            time.sleep(0.02)
        sockets = [s for server in self.server.servers for s in server.sockets]
        self.port = int(sockets[0].getsockname()[1])

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=5.0)

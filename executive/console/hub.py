"""The bridge between the server's event loop and the mission's thread.

The server (on uvicorn's loop) only checks each client's message
(`protocol.parse`) and queues it, with the client's comings and goings, for
the mission's thread, which alone changes anything (`Hub.drain`). What the
mission's thread sends goes to each client's outbox on the loop
(`send`, `broadcast`); a client that falls behind loses `state` messages,
never the others.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import queue
import threading
from typing import Any

BEHIND = 32  # messages waiting in a client's outbox past which its `state`s are dropped

Arrival = tuple[str, int, dict[str, Any] | None]  # ("connect" | "disconnect" | "message", id, msg)


class Hub:
    def __init__(self) -> None:
        self.inbox: queue.Queue[Arrival] = queue.Queue()
        self.loop: asyncio.AbstractEventLoop | None = None
        self._outboxes: dict[int, asyncio.Queue[str]] = {}
        self._ids = itertools.count(1)
        self._lock = threading.Lock()

    # -- the server's side (on the loop) -----------------------------------
    def open(self) -> tuple[int, asyncio.Queue[str]]:
        self.loop = asyncio.get_running_loop()
        client = next(self._ids)
        outbox: asyncio.Queue[str] = asyncio.Queue()
        with self._lock:
            self._outboxes[client] = outbox
        self.inbox.put(("connect", client, None))
        return client, outbox

    def close(self, client: int) -> None:
        with self._lock:
            self._outboxes.pop(client, None)
        self.inbox.put(("disconnect", client, None))

    def received(self, client: int, message: dict[str, Any]) -> None:
        self.inbox.put(("message", client, message))

    # -- the mission's side ------------------------------------------------
    def drain(self) -> list[Arrival]:
        arrivals = []
        while True:
            try:
                arrivals.append(self.inbox.get_nowait())
            except queue.Empty:
                return arrivals

    def send(self, client: int, message: dict[str, Any]) -> None:
        self._post([client], message)

    def broadcast(self, message: dict[str, Any]) -> list[int]:
        """To every client connected now; which they are."""
        with self._lock:
            clients = list(self._outboxes)
        self._post(clients, message)
        return clients

    def _post(self, clients: list[int], message: dict[str, Any]) -> None:
        loop = self.loop
        if loop is None or loop.is_closed() or not clients:
            return
        text = json.dumps(message, separators=(",", ":"))
        droppable = message.get("op") == "state"
        with contextlib.suppress(RuntimeError):  # the loop has closed meanwhile
            loop.call_soon_threadsafe(self._deliver, clients, text, droppable)

    def _deliver(self, clients: list[int], text: str, droppable: bool) -> None:
        with self._lock:
            outboxes = [self._outboxes.get(c) for c in clients]
        for outbox in outboxes:
            if outbox is None or (droppable and outbox.qsize() > BEHIND):
                continue
            outbox.put_nowait(text)

    @property
    def clients(self) -> int:
        with self._lock:
            return len(self._outboxes)

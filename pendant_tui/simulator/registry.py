"""Command handler registry shared by the simulator's modules.

Each module (core state machine, motion, jobs, files, crafts...) registers handlers by catalog
name; the server dispatches an inbound frame to the handler for its command word, and falls back
to the parameter store for words nobody registered.

A handler is ``def handler(sim, req) -> None`` or ``async def``; it answers with
``sim.reply(req, "NAME", payload)`` and announces state changes with ``sim.push("NAME", payload)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Awaitable, Callable

from protocol.catalog import CATALOG


@dataclass
class Request:
    command: int
    name: str
    payload: Any  # decoded JSON (dict/list/None) or raw bytes when the data is not JSON
    raw: bytes
    connection: Any = None  # the server's connection object that sent it
    #: ``sim.motion.stops`` when the frame arrived: a move handler (run later, as a task) that
    #: finds it changed must not start, since a stop came after the move on the wire
    stops: int = 0

    @property
    def robot(self) -> int:
        if isinstance(self.payload, dict):
            try:
                return int(float(self.payload.get("robot", 1) or 1))
            except (TypeError, ValueError):
                return 1
        return 1

    def get(self, key: str, default: Any = None) -> Any:
        return self.payload.get(key, default) if isinstance(self.payload, dict) else default


Handler = Callable[[Any, Request], "None | Awaitable[None]"]

HANDLERS: dict[int, Handler] = {}


def handles(*names: str) -> Callable[[Handler], Handler]:
    """Register a handler for the given catalog names (or hex strings)."""

    def deco(fn: Handler) -> Handler:
        for name in names:
            code = CATALOG.code(name)
            if code in HANDLERS and HANDLERS[code] is not fn:
                raise ValueError(f"two simulator handlers for {name}")
            HANDLERS[code] = fn
        return fn

    return deco

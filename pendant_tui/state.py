"""State types the store publishes: what widgets and pages may import (types only, no store).

``store.state`` is a :class:`StoreState`: a read-only view over the link's state (the core's
:class:`LinkState`) and every domain's state (``pendant_tui/domains``), so ``store.state.servo``,
``store.state.stale`` and ``store.state.<a page domain's field>`` read alike. Writes go through the
owner (the core, or the domain's ``set``) so listeners hear of them.
"""

from __future__ import annotations

import dataclasses
import enum
import operator
from dataclasses import dataclass
from typing import Any, Iterable

#: The speed steps ``speed_step`` walks through: inching 0.001 / 0.01 / 0.1 (103..101), then %.
SPEED_STEPS: tuple[int, ...] = (103, 102, 101, 1, 2, 5, 10, 20, 30, 50, 75, 100)
INCH_STEP_TEXT = {101: "0.1", 102: "0.01", 103: "0.001"}


class Conn(str, enum.Enum):
    CONNECTING = "connecting"
    SYNCING = "syncing"  # connected, reading the controller state
    CONNECTED = "connected"
    LOST = "lost"  # link lost (or connect failed); waiting to retry, see retry_at
    CLOSED = "closed"


@dataclass
class LinkState:
    """The core's own state: the link to the controller."""

    conn: Conn = Conn.CONNECTING
    conn_detail: str = ""  # what happened (connect error, why the link was lost)
    target: str = ""  # "simulator" or "host:port"
    retry_at: float | None = None  # time.monotonic() of the next automatic reconnect
    stale: bool = True  # values are not live (not connected, or not re-read yet)
    synced_at: float | None = None  # time.monotonic() of the last complete re-sync
    # Connected, but nothing but TCP so far: set (the give-up time, monotonic) once the controller has
    # not answered for a moment; None otherwise. Values are never live before a first answer.
    answer_deadline: float | None = None
    # The probe's verdict on a controller that does not speak RTL-22.07 (protocol.generation.Verdict):
    # nothing else was sent to it, and it is retried only on an explicit retry. None otherwise.
    wrong_generation: Any = None
    last_frame_at: float | None = None

    @property
    def connected(self) -> bool:
        return self.conn in (Conn.SYNCING, Conn.CONNECTED)

    @property
    def live(self) -> bool:
        return self.conn is Conn.CONNECTED and not self.stale

    @property
    def no_answer(self) -> bool:
        """Connected (TCP) but the controller has answered nothing yet."""
        return self.conn is Conn.SYNCING and self.answer_deadline is not None


def state_names(state_cls: type) -> tuple[str, ...]:
    """The names a state class publishes: its dataclass fields and its properties."""
    names = [f.name for f in dataclasses.fields(state_cls)] if dataclasses.is_dataclass(state_cls) else []
    for klass in reversed(state_cls.__mro__):
        names += [n for n, v in vars(klass).items() if isinstance(v, property) and not n.startswith("_")]
    return tuple(dict.fromkeys(names))


class StoreState:
    """Read-only view: ``state.<name>`` is the field (or property) of whichever state object owns
    ``name`` (the link's or one domain's; names are unique across the store, checked when a domain
    is added). The owner's state object is looked up at each read, so a domain may replace its state."""

    __slots__ = ("_owners",)

    def __init__(self) -> None:
        # Each view gets its own subclass: the names become properties on it, which read several
        # times faster than a __getattr__ fallback (pages read dozens of fields per paint).
        object.__setattr__(self, "__class__", type("StoreState", (StoreState,), {"__slots__": ()}))
        object.__setattr__(self, "_owners", {})  # name -> (object, attribute holding its state object)

    def _publish(self, holder: Any, attr: str, names: Iterable[str]) -> None:
        """The core's: ``names`` are read from ``getattr(holder, attr)`` from now on."""
        cls = type(self)
        for n in names:
            self._owners[n] = (holder, attr)
            get = operator.attrgetter(f"{attr}.{n}")
            setattr(cls, n, property(lambda _self, get=get, holder=holder: get(holder)))

    def __getattr__(self, name: str) -> Any:  # only for names no owner published
        raise AttributeError(f"store state has no field {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"store.state is read-only: set {name!r} through its owner (the core or its domain)")

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(self._owners))

    def names(self) -> tuple[str, ...]:
        """Every field and property the view shows."""
        return tuple(self._owners)

    def __repr__(self) -> str:
        shown = ", ".join(f"{n}={getattr(self, n)!r}" for n in self._owners if n not in ("alarms",))
        return f"StoreState({shown})"

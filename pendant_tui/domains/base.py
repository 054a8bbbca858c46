"""What a store domain is: one area of controller state (motion, messages, points, IO...) with its
own state, inbound handlers, connect-time queries and polls.

The core (``pendant_tui.store.Store``) owns the client and the link; it gives each domain the
few things it may use (``ask``, ``queue``, the current robot, change notification) and calls the
domain at the right moments (a frame of one of its words arrived, the link came up, a poll is
due, the link dropped, STOP). A domain never sees the client. Pages read ``store.<NAME>.state``
(or ``store.state``, the view over all of them) and call the domain's intents.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Coroutine

from protocol.catalog import CATALOG

from ..state import state_names

if TYPE_CHECKING:  # the core imports the domains, never the other way round at run time
    from ..store import Store

Handler = Callable[[dict, int, Any], None]
C = CATALOG.code  # command words by name, never literals


@dataclass(frozen=True)
class Poll:
    """How often the core runs a domain's poll of one kind (seconds; None: not at all).

    ``fast`` while a shown page wants the kind (``store.want(kind, page)``), ``background``
    otherwise."""

    fast: float | None
    background: float | None = None


def num(v: Any, kind: type = int, default: Any = None) -> Any:
    """Tolerant number: real controllers send "16", 1.0, true..."""
    try:
        if isinstance(v, str):
            v = float(v.strip())
        return kind(v)
    except (TypeError, ValueError, OverflowError):
        return default


def floats(v: Any) -> list[float] | None:
    if not isinstance(v, (list, tuple)):
        return None
    out: list[float] = []
    for x in v:
        f = num(x, float)
        if f is None:
            return None
        out.append(f)
    return out


def first(p: dict, *names: str, default: Any = None) -> Any:
    """The first of ``names`` present in ``p`` (controllers spell fields more than one way)."""
    for n in names:
        if n in p:
            return p[n]
    return default


class Domain:
    """Base class: subclass, set ``NAME``, ``STATE`` (a dataclass) and ``POLLS``, and implement
    what applies of ``handlers``, ``sync``, ``poll``, ``link_lost`` and ``stop``."""

    NAME: ClassVar[str] = ""
    STATE: ClassVar[type] = object
    POLLS: ClassVar[dict[str, Poll]] = {}

    def __init__(self, core: "Store") -> None:
        self.core = core
        self.state = self.STATE()

    # ---------------------------------------------------------------- what the core calls
    def handlers(self) -> dict[int, Handler]:
        """Command code -> ``fn(payload_dict, code, raw_payload)`` for every word this domain reads."""
        return {}

    async def sync(self) -> None:
        """Connect-time queries, after the link is settled (the core runs domains in order)."""

    async def poll(self, kind: str) -> None:
        """One poll of ``kind`` (one of ``POLLS``); the core chains them: never two in flight."""

    def period(self, kind: str, wanted: bool) -> float | None:
        """Seconds until the next poll of ``kind``; override for rates that depend on config or state."""
        spec = self.POLLS.get(kind)
        if spec is None:
            return None
        return spec.fast if wanted else spec.background

    def live_tasks(self) -> list[Coroutine[Any, Any, None]]:
        """Coroutines the core runs as tasks while the link is up (after the sync), cancelled when
        it drops (the motion domain's silence watch, for instance)."""
        return []

    def link_lost(self) -> None:
        """The link dropped: anything that must show as stale beyond ``state.stale`` is marked here."""

    def stop(self) -> list[tuple[str, Any]]:
        """STOP (``stop_all``, and the direct stops of quit and hang-up): the (word, payload) pairs
        that stop motion this domain may have started. No side effects: see ``stopped``."""
        return []

    def stopped(self) -> None:
        """STOP (``stop_all``) went out: forget motion this domain started."""

    # ---------------------------------------------------------------- what a domain may use
    def set(self, name: str, value: Any) -> None:
        """Set a field of this domain's state; listeners hear ``name`` when it really changed."""
        if getattr(self.state, name) != value:
            setattr(self.state, name, value)
            self.core._dirty.add(name)

    def touch(self, name: str) -> None:
        """``name`` changed in place (a dict or list edited): tell the listeners."""
        self.core._dirty.add(name)

    def flush(self) -> None:
        """Tell the listeners now (handlers need not: the core flushes after each frame)."""
        self.core._flush()

    async def ask(self, name: str, payload: Any = None, timeout: float = 2.0) -> Any:
        """A request: the decoded reply, or None (timeout, link down: the core records why)."""
        return await self.core._ask(name, payload, timeout=timeout)

    def queue(self, name: str, payload: Any = None) -> bool:
        """Send through the core's one ordered sender; False while the link is down."""
        return self.core._queue(name, payload)

    @property
    def robot(self) -> int:
        return self.core.state.robot

    def for_other_robot(self, payload: dict) -> bool:
        """True when ``payload`` names a robot other than the current one (0 = all robots)."""
        rb = num(payload.get("robot")) if isinstance(payload, dict) else None
        return rb is not None and rb not in (0, self.robot)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The names ``store.state`` shows for this domain: its state's fields and properties."""
        return state_names(cls.STATE)

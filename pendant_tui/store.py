"""The one robot state store: controller state in, operator intents out.

Layering: the store owns the ``ControllerClient``; screens read ``store.state`` and call intent
methods; they never touch the client. The store is a core and its domains (``pendant_tui/domains``):

- the core (this module) is the one owner of the client: the link, the generation probe, connect /
  re-sync / reconnect, poll scheduling, the one ordered outbound queue, STOP, listeners and
  ``want``/``unwant``. Its own state is the link's (``pendant_tui.state.LinkState``: ``conn``,
  ``stale``, ``retry_at``...).
- each domain has its own state, inbound handlers, connect-time queries, polls and intents: the
  motion domain (``store.motion``: servo, mode, speed, positions, jog...) and the messages domain
  (``store.messages``: controller messages, alarms, fault reset) always; page domains from
  ``DEFAULT_DOMAINS`` (points, IO, jobs...).

``store.state`` is a read-only view over the link's state and every domain's
(``pendant_tui.state.StoreState``), so ``store.state.servo`` and ``store.state.stale`` read alike.
The store's own intent methods (``jog``, ``set_servo_ready``, ``reset_faults``...) delegate to the
domain that owns them; new code calls ``store.motion.*`` / ``store.messages.*``. Every inbound
frame (reply or push: the protocol does not tell them apart) goes through one dispatch table of
the domains' handlers; listeners registered with ``subscribe`` are told which fields changed.

Connection: the store runs its own connect / re-sync / reconnect loop (the client is created
with ``reconnect=False`` so the store can show a countdown and offer "retry now"). The client first
settles the protocol generation (``protocol.generation``); a controller that does not speak
RTL-22.07 is sent nothing else, shown in words (``state.wrong_generation``) and only retried on
``retry_now()``. After every (re)connect the store first stops all motion, then re-reads the
whole controller state (each domain's connect-time queries, docs/protocol.md); until that is done, and whenever the link is down,
``state.stale`` is true and screens must mark values as stale.

Polls: each poll starts only after the previous one's answers arrived (or timed out), so they
never pile up, on a fixed cadence from the previous start (10 Hz is 10 Hz when the controller
answers within the period). Pages declare what they show with ``want(kind, owner)``.
"""

from __future__ import annotations

import asyncio
import time
from typing import Any, Callable

from protocol.filetransfer import DEFAULT_FILE_PORT
from protocol.catalog import CATALOG

from .config import Config
from .domains.messages import ControllerMessage, MessageListener, MessagesDomain
from .domains.motion import MotionDomain
from .state import INCH_STEP_TEXT, SPEED_STEPS, Conn, LinkState, StoreState, state_names

__all__ = ["Store", "StoreState", "Conn", "ControllerMessage", "SPEED_STEPS", "INCH_STEP_TEXT", "POLL_KINDS", "CORE_DOMAINS"]

C = CATALOG.code  # command words by name, never literals
_HB_ECHO = C("HEARTBEAT_SEND")  # controller -> pendant heartbeat echo

POLL_KINDS = ("positions", "motor", "counters")  # what pages show (``want``); the motion domain polls them
#: The domains every store has, first, in sync order (page domains follow: ``DEFAULT_DOMAINS``).
CORE_DOMAINS: tuple[type, ...] = (MotionDomain, MessagesDomain)

Listener = Callable[[set[str]], None]


class Store:
    """See module docstring. Create, ``await start()``, ``await close()``."""

    motion: MotionDomain
    messages: MessagesDomain

    def __init__(
        self,
        host: str,
        port: int = 6000,
        config: Config | None = None,
        *,
        label: str | None = None,
        file_port: int = DEFAULT_FILE_PORT,
        client_factory: Callable[..., Any] | None = None,
        domains: tuple[type, ...] | None = None,
    ) -> None:
        """``domains``: the page domains (default ``DEFAULT_DOMAINS``); the core domains
        (``CORE_DOMAINS``: motion, messages) are always there, first."""
        self.config = config or Config()
        self.host = host
        self.port = port
        self.file_port = file_port  # the controller's file port (jobs, logs): the domains' transfers
        self.link = LinkState(target=label or f"{host}:{port}")
        self.state = StoreState()
        self.state._publish(self, "link", state_names(LinkState))
        self.client: Any = None
        self._client_factory = client_factory
        self._listeners: list[Listener] = []
        self._dirty: set[str] = set()
        self._interest: dict[str, set[int]] = {}
        # One event per poller: a shared one cleared by one poller lost a want() meant for another.
        self._interest_changed: dict[str, asyncio.Event] = {}
        self._retry = asyncio.Event()
        self._lost: asyncio.Event | None = None
        self._answered = asyncio.Event()  # this connection got a frame other than a heartbeat echo
        self._closing = False
        self._main: asyncio.Task | None = None
        self._tasks: list[asyncio.Task] = []
        self._outq: asyncio.Queue | None = None
        self._handlers: dict[int, Callable[[dict, int, Any], None]] = {}
        self.domains: list[Any] = []
        self._poll_owner: dict[str, Any] = {}  # poll kind -> the domain that polls it
        from .domains import DEFAULT_DOMAINS

        for cls in (*CORE_DOMAINS, *(DEFAULT_DOMAINS if domains is None else domains)):
            self._add_domain(cls(self))

    def _add_domain(self, domain: Any) -> None:
        """Wire a domain in: ``store.<NAME>``, its handlers (after those of earlier domains for the
        same word), its poll kinds (``want`` works for them), its state fields and properties
        (unique across the store; ``store.state.<field>`` reads them)."""
        name = domain.NAME
        if not name or hasattr(self, name):
            raise ValueError(f"domain name {name!r} is empty or taken")
        names = state_names(type(domain.state))
        clash = set(self.state.names()).intersection(names)
        if clash:
            raise ValueError(f"domain {name!r} state fields already used: {sorted(clash)}")
        for kind in domain.POLLS:
            if kind in self._interest_changed:
                raise ValueError(f"poll kind {kind!r} of domain {name!r} is taken")
        setattr(self, name, domain)
        self.domains.append(domain)
        self.state._publish(domain, "state", names)
        for code, fn in domain.handlers().items():
            before = self._handlers.get(code)
            self._handlers[code] = fn if before is None else _chain(before, fn)
        for kind in domain.POLLS:
            self._poll_owner[kind] = domain
            self._interest[kind] = set()
            self._interest_changed[kind] = asyncio.Event()

    # ------------------------------------------------------------------ observation API
    def subscribe(self, callback: Listener) -> Callable[[], None]:
        """``callback(changed_field_names)`` after state changes. Returns an unsubscribe."""
        self._listeners.append(callback)
        return lambda: self._listeners.remove(callback) if callback in self._listeners else None

    def on_message(self, callback: MessageListener) -> Callable[[], None]:
        """``callback(ControllerMessage)`` for every controller message (``store.messages``)."""
        return self.messages.on_message(callback)

    def want(self, kind: str, owner: object) -> None:
        """A page shows ``kind`` ("positions", "motor", "counters", a page domain's kind): poll it
        at the fast rate."""
        self._interest[kind].add(id(owner))
        self._interest_changed[kind].set()

    def unwant(self, kind: str | None, owner: object) -> None:
        for k in [kind] if kind else list(self._interest):
            self._interest[k].discard(id(owner))
            self._interest_changed[k].set()

    def _set(self, name: str, value: Any) -> None:
        """Set a field of the link's state (domains set theirs with ``Domain.set``)."""
        if getattr(self.link, name) != value:
            setattr(self.link, name, value)
            self._dirty.add(name)

    def _flush(self) -> None:
        if not self._dirty:
            return
        changed, self._dirty = self._dirty, set()
        for cb in list(self._listeners):
            try:
                cb(changed)
            except Exception:  # a broken listener must not break the link
                pass

    # ------------------------------------------------------------------ lifecycle
    async def start(self) -> None:
        self._outq = asyncio.Queue()
        self._main = asyncio.create_task(self._run(), name="store-connection")
        self._tasks.append(asyncio.create_task(self._sender(), name="store-sender"))

    async def close(self) -> None:
        """Stop motion (best effort, bounded), then close the link."""
        self._closing = True
        await self.stop_all_now(timeout=0.5)
        for t in [self._main, *self._tasks]:
            if t:
                t.cancel()
        for t in [self._main, *self._tasks]:
            if t:
                try:
                    await t
                except (asyncio.CancelledError, Exception):
                    pass
        await self._close_client()
        self._set("conn", Conn.CLOSED)
        self._set("stale", True)
        self._flush()

    def retry_now(self) -> None:
        """Manual reconnect: skip the rest of the countdown."""
        self._retry.set()

    async def _close_client(self) -> None:
        c, self.client = self.client, None
        if c is not None:
            try:
                await asyncio.wait_for(c.close(), 1.0)
            except Exception:
                pass

    def _make_client(self):
        cc = self.config.connection
        if self._client_factory is not None:
            return self._client_factory()
        from protocol.client import ControllerClient

        lt = cc.link_timeout if cc.link_timeout and cc.link_timeout > 0 else 6.0
        return ControllerClient(
            heartbeat_interval=cc.heartbeat_interval, link_timeout=cc.link_timeout, reconnect=False, probe_timeout=lt
        )

    async def _run(self) -> None:
        failures = 0
        while not self._closing:
            self._set("conn", Conn.CONNECTING)
            self._set("retry_at", None)
            self._set("stale", True)
            self._flush()
            self._drain_outq()  # nothing queued while down may be sent later (jogs!)
            client = self._make_client()
            watch = self._watch_probe(client)
            try:
                await client.connect(self.host, self.port, timeout=self.config.connection.timeout)
            except Exception as exc:  # ConnectError and anything odd: say it, retry
                verdict = getattr(exc, "verdict", None)
                failures += 1
                try:
                    await client.close()
                except Exception:
                    pass
                if verdict is not None and not verdict.ok:
                    await self._wrong_generation(verdict)
                    failures = 0
                    continue
                detail = self._no_answer_detail() if type(exc).__name__ == "NoAnswer" else _describe(exc)
                self._set("answer_deadline", None)
                await self._wait_retry(failures, detail)
                continue
            finally:
                watch()
            failures = 0
            self.client = client
            self._lost = asyncio.Event()
            unsub = client.subscribe(None, self._on_frame)
            try:
                client.on_state_change(self._on_client_state)
            except Exception:
                pass
            self._answered = asyncio.Event()
            connected_at = time.monotonic()
            self._set("conn", Conn.SYNCING)
            self._set("conn_detail", "")
            self._set("answer_deadline", None)
            self._flush()
            await self._send_now("JOG_OPERATION_STOP", {})  # never inherit motion across a reconnect
            verdict = getattr(client, "verdict", None)
            if verdict is not None and verdict.ok and verdict.answered:
                self._answered.set()  # its version answer came during the probe, before we subscribed
            if self._answered.is_set() or await self._first_answer(connected_at):
                await self.sync()
            else:
                failures += 1  # a port that never answers is retried with a growing delay
            pollers = []
            if not self._lost.is_set():
                self._set("conn", Conn.CONNECTED)
                self._set("stale", False)
                self._set("synced_at", time.monotonic())
                self._flush()
                pollers = [asyncio.create_task(self._poller(k), name=f"poll-{k}") for k in self._poll_owner]
                pollers.append(asyncio.create_task(self._sync_pages(), name="sync-pages"))
                for d in self.domains:  # what a domain watches while the link is up (motion: silence, limits)
                    pollers += [asyncio.create_task(c, name=f"{d.NAME}-task") for c in d.live_tasks()]
                await self._lost.wait()
            for p in pollers:
                p.cancel()
            try:
                unsub()
            except Exception:
                pass
            await self._close_client()
            if self._closing:
                return
            self._set("stale", True)
            for d in self.domains:
                d.link_lost()
            self._set("answer_deadline", None)
            self._drain_outq()
            await self._wait_retry(max(1, failures), self.link.conn_detail or "link lost")

    def _watch_probe(self, client) -> Callable[[], None]:
        """While the client settles the generation (TCP is up), show "syncing", and after a short
        grace without any answer "connected, no answer" as for a port that never speaks.
        Returns the function that ends the watch."""
        tasks: list[asyncio.Task] = []

        async def grace(started: float) -> None:
            lt = self.config.connection.link_timeout
            lt = lt if lt and lt > 0 else 6.0
            await asyncio.sleep(min(1.0, lt / 3))
            if getattr(client, "frames_received", 1) == 0 and str(getattr(client, "state", "")) == "probing":
                self._set("answer_deadline", started + lt)
                self._flush()

        def on_state(state, _detail="") -> None:
            if str(state) == "probing" and not tasks:
                self._set("conn", Conn.SYNCING)
                self._set("conn_detail", "")
                self._flush()
                tasks.append(asyncio.ensure_future(grace(time.monotonic())))

        try:
            unsub = client.on_state_change(on_state)
        except Exception:  # a stand-in client without state events
            unsub = None

        def stop() -> None:
            for t in tasks:
                t.cancel()
            if unsub is not None:
                unsub()

        return stop

    async def _wrong_generation(self, verdict: Any) -> None:
        """A controller that does not speak RTL-22.07: say what it is; no automatic reconnect
        (every attempt would send it the probe again), only ``retry_now()``."""
        self._set("wrong_generation", verdict)
        self._set("conn", Conn.LOST)
        self._set("conn_detail", verdict.describe())
        self._set("answer_deadline", None)
        self._set("retry_at", None)
        self._set("stale", True)
        self._flush()
        self._retry.clear()
        await self._retry.wait()
        self._set("wrong_generation", None)

    async def _wait_retry(self, failures: int, detail: str) -> None:
        cc = self.config.connection
        delay = min(cc.reconnect_max, cc.reconnect_min * (2 ** max(0, failures - 1)))
        self._set("conn", Conn.LOST)
        self._set("conn_detail", detail)
        self._set("retry_at", time.monotonic() + delay)
        self._flush()
        self._retry.clear()
        try:
            await asyncio.wait_for(self._retry.wait(), delay)
        except asyncio.TimeoutError:
            pass

    async def _first_answer(self, connected_at: float) -> bool:
        """Wait until the controller answers anything (a TCP accept alone proves nothing: a port
        that does not speak the protocol, such as the file port, must never look live). The sync's
        first queries go out at once; after a short grace the state says "connected, no answer";
        past the link timeout the link is dropped with that reason. True when answered."""
        lost = self._lost
        assert lost is not None
        first = asyncio.ensure_future(self._ask("VERSIONNUM_INQUIRE", {"version": ""}))
        lt = self.config.connection.link_timeout
        lt = lt if lt and lt > 0 else 6.0
        try:
            if await self._until_answer(lost, min(1.0, lt / 3)):
                return True
            if lost.is_set():
                return False
            self._set("answer_deadline", connected_at + lt)
            self._flush()
            if await self._until_answer(lost, connected_at + lt - time.monotonic()):
                self._set("answer_deadline", None)
                return True
            if not lost.is_set():
                self._set("conn_detail", self._no_answer_detail())
                lost.set()
                self._mark_lost()
            return False
        finally:
            if not first.done():
                first.cancel()

    async def _until_answer(self, lost: asyncio.Event, timeout: float) -> bool:
        waits = [asyncio.ensure_future(self._answered.wait()), asyncio.ensure_future(lost.wait())]
        try:
            await asyncio.wait(waits, timeout=max(0.0, timeout), return_when=asyncio.FIRST_COMPLETED)
        finally:
            for w in waits:
                w.cancel()
        return self._answered.is_set() and not lost.is_set()

    def _no_answer_detail(self) -> str:
        from .i18n import t

        lt = self.config.connection.link_timeout
        return t("conn.detail.no_answer", secs=f"{lt if lt and lt > 0 else 6.0:g}")

    def _on_client_state(self, state, detail: str = "") -> None:
        name = getattr(state, "name", str(state)).upper()
        if name in ("LOST", "CLOSED", "RECONNECTING") and self._lost is not None and not self._lost.is_set():
            if not self._answered.is_set() and not self._closing:
                detail = self._no_answer_detail()  # the real reason, not "no frame for N s"
            self._set("conn_detail", detail or name.lower())
            self._lost.set()
            self._mark_lost()

    def _mark_lost(self) -> None:
        self._set("conn", Conn.LOST)
        self._set("stale", True)
        self._flush()

    # ------------------------------------------------------------------ sync and polls
    async def _ask(self, name: str, payload: Any = None, timeout: float = 2.0) -> Any:
        c = self.client
        if c is None:
            return None
        try:
            return await c.request(name, payload, timeout=timeout)
        except Exception as exc:
            if type(exc).__name__ == "NoReply":
                # The client knows no reply word for it: send anyway, the answer arrives as a push.
                await self._send_now(name, payload)
                return None
            self._request_failed(name, exc)
            return None

    def _request_failed(self, name: str, exc: Exception) -> None:
        # A dead link shows up here first; the client's state callback confirms it.
        if isinstance(exc, (ConnectionError, EOFError)) and self._lost is not None and not self._lost.is_set():
            self._set("conn_detail", _describe(exc))
            self._lost.set()
            self._mark_lost()

    async def sync(self) -> None:
        """Re-read the controller state the link's liveness stands on (the core domains: motion,
        messages). The page domains read theirs once the link is live (``_sync_pages``): a word
        one controller does not answer must not keep the pendant from going live."""
        for d in self.domains:
            if isinstance(d, CORE_DOMAINS):
                await d.sync()
                self._flush()

    async def _sync_pages(self) -> None:
        for d in self.domains:
            if not isinstance(d, CORE_DOMAINS):
                try:
                    await d.sync()
                except Exception:  # a domain's odd answer must not end the link's tasks
                    pass
                self._flush()

    def _period(self, kind: str) -> float | None:
        owner = self._poll_owner.get(kind)
        if owner is None:
            return None
        return owner.period(kind, bool(self._interest.get(kind)))

    async def _poller(self, kind: str) -> None:
        changed = self._interest_changed[kind]
        due: float | None = None  # when the current poll was due: the cadence's anchor
        while True:
            # Cleared before the poll, not after it: a want() during a poll cuts the wait short
            # (clearing after the poll lost it, and a shown page polled at the background rate).
            changed.clear()
            period = self._period(kind)
            if period is None:
                due = None
                await changed.wait()
                continue
            start = time.monotonic()
            # On a cadence from the previous *scheduled* start, so a late wake-up (a busy loop)
            # is not added to every period (10 Hz came out as 9.9). Behind by more than a period
            # (answers slower than the period): re-anchor, never a burst of polls to catch up.
            if due is None or start - due > period:
                due = start
            await self._poll_owner[kind].poll(kind)
            self._flush()
            # The next poll starts only after this one's answers (never two in flight), at the
            # next cadence point; at once if the answers took longer than the period.
            due += period
            wait = due - time.monotonic()
            if wait <= 0:
                await asyncio.sleep(0)  # let the loop breathe between back-to-back polls
                continue
            try:
                await asyncio.wait_for(changed.wait(), wait)
            except asyncio.TimeoutError:
                pass
            else:
                due = None  # interest changed: the new period starts now

    # ------------------------------------------------------------------ inbound frames
    def _on_frame(self, frame, payload=None) -> None:
        self.link.last_frame_at = time.monotonic()
        if frame.command != _HB_ECHO:  # a port that only echoes heartbeats (the file port) is no controller
            self._answered.set()
        if payload is None:
            try:
                payload = frame.json()
            except Exception:
                payload = None
        handler = self._handlers.get(frame.command)
        if handler is None:
            return
        p = payload if isinstance(payload, dict) else {}
        try:
            handler(p, frame.command, payload)
        except Exception:  # a malformed payload must never take the pendant down
            pass
        self._flush()

    # ------------------------------------------------------------------ sending
    def _drain_outq(self) -> None:
        q = self._outq
        while q is not None and not q.empty():
            name, payload = q.get_nowait()
            if name is None and not payload.done():  # a barrier: what it waited for is dropped
                payload.set_result(False)

    async def _sender(self) -> None:
        # One sender keeps the order of commands (a jog start must never overtake its stop).
        assert self._outq is not None
        while True:
            name, payload = await self._outq.get()
            if name is None:  # a barrier (sent()): everything queued before it is written
                if not payload.done():
                    payload.set_result(True)
                continue
            await self._send_now(name, payload)

    async def sent(self) -> bool:
        """Wait until what was queued so far has been written (False: the link went and it was
        dropped). For a request written directly that must not overtake queued commands."""
        if self._outq is None or self.client is None or not self.link.connected:
            return False
        barrier = asyncio.get_running_loop().create_future()
        self._outq.put_nowait((None, barrier))
        try:
            return await asyncio.wait_for(barrier, self.config.connection.timeout)
        except asyncio.TimeoutError:  # the sender is stuck or gone (closing): the caller's read tells
            return False

    async def _send_now(self, name: str, payload: Any) -> bool:
        c = self.client
        if c is None or not self.link.connected:
            return False
        try:
            await c.send(name, payload)
            return True
        except Exception as exc:
            self._request_failed(name, exc)
            return False

    def _queue(self, name: str, payload: Any = None) -> bool:
        if self._outq is None or self.client is None or not self.link.connected:
            return False
        self._outq.put_nowait((name, payload))
        return True

    # ------------------------------------------------------------------ STOP
    def stop_all(self) -> bool:
        """STOP: every jog, and whatever each domain started (a go-home, a running program, a
        go-to point...)."""
        ok = self._queue("JOG_OPERATION_STOP", {})
        for d in self.domains:
            for name, payload in d.stop():
                self._queue(name, payload)
        for d in self.domains:
            d.stopped()
        return ok

    async def stop_all_now(self, timeout: float = 0.5) -> None:
        """Send stops directly (quit, hang-up), bounded in time."""
        c = self.client
        if c is None:
            return
        try:
            await asyncio.wait_for(self._send_now("JOG_OPERATION_STOP", {}), timeout)
            stop_all = getattr(c, "stop_all_motion", None)
            if stop_all is not None:
                await asyncio.wait_for(stop_all(), timeout)
            for d in self.domains:  # motion first: a go-home or a running program
                for name, payload in d.stop():
                    await asyncio.wait_for(self._send_now(name, payload), timeout)
        except Exception:
            pass

    # ------------------------------------------------------------------ the core domains' intents
    # Kept on the store so pages written before the split need no change; new code calls
    # ``store.motion.*`` / ``store.messages.*``.
    @property
    def jog_commands_sent(self) -> int:
        return self.motion.jog_commands_sent

    def jog(self, axis: int, direction: int) -> bool:
        return self.motion.jog(axis, direction)

    def jog_stop(self, axis: int | None = None) -> bool:
        return self.motion.jog_stop(axis)

    def expected(self, name: str, within: float = 1.5) -> Any:
        return self.motion.expected(name, within)

    def set_servo_ready(self) -> bool:
        return self.motion.set_servo_ready()

    def set_servo_off(self) -> bool:
        return self.motion.set_servo_off()

    def set_deadman(self, on: bool) -> bool:
        return self.motion.set_deadman(on)

    def set_mode(self, mode: int) -> bool:
        return self.motion.set_mode(mode)

    def set_speed(self, speed: int) -> bool:
        return self.motion.set_speed(speed)

    def speed_step(self, delta: int) -> bool:
        return self.motion.speed_step(delta)

    def set_coord(self, coord: int) -> bool:
        return self.motion.set_coord(coord)

    def cycle_coord(self) -> bool:
        return self.motion.cycle_coord()

    def set_tool(self, number: int) -> bool:
        return self.motion.set_tool(number)

    def set_user(self, number: int) -> bool:
        return self.motion.set_user(number)

    def select_robot(self, robot: int) -> bool:
        return self.motion.select_robot(robot)

    def go_home(self) -> bool:
        return self.motion.go_home()

    def stop_job(self) -> bool:
        return self.motion.stop_job()

    def jog_block_reason(self) -> str | None:
        return self.motion.jog_block_reason()

    def silent_for(self) -> float | None:
        return self.motion.silent_for()

    def reset_faults(self) -> bool:
        return self.messages.reset_faults()


def _chain(first: Callable, second: Callable) -> Callable:
    """Two handlers of one word (two domains'): both run, a failing one alone fails."""

    def both(p, code, raw):
        for fn in (first, second):
            try:
                fn(p, code, raw)
            except Exception:  # a malformed payload must never take the pendant down
                pass

    return both


def _describe(exc: BaseException) -> str:
    text = str(exc).strip()
    return text or type(exc).__name__

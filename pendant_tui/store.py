"""The one robot state store: controller state in, operator intents out.

Layering: the store owns the ``ControllerClient``; screens read ``store.state`` /
``store.messages`` and call intent methods (``set_servo_ready()``, ``jog(axis, dir)``...); they
never touch the client. Every inbound frame (reply or push: the protocol does not tell them
apart) updates ``state`` through one dispatch table; listeners registered with ``subscribe``
are told which fields changed.

Connection: the store runs its own connect / re-sync / reconnect loop (the client is created
with ``reconnect=False`` so the store can show a countdown and offer "retry now"). The client first
settles the protocol generation (``protocol.generation``); a controller that does not speak
RTL-22.07 is sent nothing else, shown in words (``state.wrong_generation``) and only retried on
``retry_now()``. After every (re)connect the store first stops all motion, then re-reads the
whole controller state (the connect-time queries in docs/protocol.md); until that is done, and whenever the link is down,
``state.stale`` is true and screens must mark values as stale.

Polls: each poll starts only after the previous one's answers arrived (or timed out), so they
never pile up, on a fixed cadence from the previous start (10 Hz is 10 Hz when the controller
answers within the period). Pages declare what they show with ``want(kind, owner)``.
"""

from __future__ import annotations

import asyncio
import enum
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from protocol.catalog import CATALOG

from .axes import state_layout
from .config import Config

C = CATALOG.code  # command words by name, never literals
_HB_ECHO = C("HEARTBEAT_SEND")  # controller -> pendant heartbeat echo

SPEED_STEPS: tuple[int, ...] = (103, 102, 101, 1, 2, 5, 10, 20, 30, 50, 75, 100)
INCH_STEP_TEXT = {101: "0.1", 102: "0.01", 103: "0.001"}
POLL_KINDS = ("positions", "motor", "counters")


class Conn(str, enum.Enum):
    CONNECTING = "connecting"
    SYNCING = "syncing"  # connected, reading the controller state
    CONNECTED = "connected"
    LOST = "lost"  # link lost (or connect failed); waiting to retry, see retry_at
    CLOSED = "closed"


@dataclass
class ControllerMessage:
    time: float  # epoch seconds (local clock, when received)
    severity: str  # "error" | "warning" | "info"
    text: str
    code: int | None = None  # controller error code, when it gave one
    robot: int | None = None
    command: int = 0  # the command word it came in on
    source: str = ""  # catalog name of that word
    payload: Any = None


@dataclass
class StoreState:
    """Everything screens show. ``None`` = not known (yet)."""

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
    version: str | None = None
    robot_count: int | None = None
    robot: int = 1  # current robot
    multi_robot_mode: int | None = None
    robot_type: Any = None
    controller_limits: dict | None = None  # 0x2E0C as received
    external_axes: dict[int, int] = field(default_factory=dict)  # robot -> external axes (0x2E16 syncSum)
    mode: int | None = None  # 0 teach, 1 remote, 2 run
    servo: int | None = None  # 0 stop, 1 ready, 2 error, 3 running
    deadman: int | None = None  # 0 off, 1 on
    speed: int | None = None  # 1..100 %, 101..103 inching
    coord: int | None = None  # 0 joint, 1 Cartesian, 2 tool, 3 user
    tool: int | None = None
    user: int | None = None
    run_status: int | None = None  # 0 stop, 1 pause, 2 run
    job: str | None = None
    line: int | None = None
    positions: dict[int, list[float]] = field(default_factory=dict)  # coord -> values
    positions_at: float | None = None  # time.monotonic() of the last position answer
    # Connected, but position answers overdue (more than 3 poll periods): the monotonic time of the
    # last answer; None while answers come. ``stale`` is true meanwhile (the link may stay up until
    # the heartbeat timeout, but nothing shown is live).
    silent_since: float | None = None
    # Position answers come but have not changed for more than 3 poll periods while the controller's
    # motor speeds (0x2A05, answered since) say something moves: the monotonic time of the last
    # change; None otherwise. ``stale`` is true meanwhile.
    frozen_since: float | None = None
    # A direct move the pendant started ("home"), while the controller runs it: what is moving when
    # run_status says "running" and no program was started. None otherwise.
    direct_move: str | None = None
    soft_limits: dict[int, tuple[float, float]] = field(default_factory=dict)  # axis -> (neg, pos)
    motor_speed: list[float] | None = None  # 0x2A05 vel
    motor_speed_max: list[float] | None = None
    torque: list[float] | None = None  # 0x2A07 torq
    torque_max: list[float] | None = None
    motor_load: list[float] | None = None  # 0x2A0B motorOverload: load % per robot axis
    cycle_count: int | None = None
    cycle_total: int | None = None
    run_time: float | None = None
    alarms: list[ControllerMessage] = field(default_factory=list)  # errors since the last fault reset
    teach_box_plugged: bool | None = None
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

    @property
    def inching(self) -> bool:
        return self.speed is not None and self.speed > 100


def _num(v: Any, kind=int, default=None):
    """Tolerant number: real controllers send "16", 1.0, true..."""
    try:
        if isinstance(v, str):
            v = float(v.strip())
        return kind(v)
    except (TypeError, ValueError, OverflowError):
        return default


def _floats(v: Any) -> list[float] | None:
    if not isinstance(v, (list, tuple)):
        return None
    out = []
    for x in v:
        f = _num(x, float)
        if f is None:
            return None
        out.append(f)
    return out


def _first(p: dict, *names, default=None):
    for n in names:
        if n in p:
            return p[n]
    return default


Listener = Callable[[set[str]], None]
MessageListener = Callable[[ControllerMessage], None]


class Store:
    """See module docstring. Create, ``await start()``, ``await close()``."""

    def __init__(
        self,
        host: str,
        port: int = 6000,
        config: Config | None = None,
        *,
        label: str | None = None,
        client_factory: Callable[..., Any] | None = None,
        domains: tuple[type, ...] | None = None,
    ) -> None:
        self.config = config or Config()
        self.host = host
        self.port = port
        self.state = StoreState(target=label or f"{host}:{port}")
        self.messages: list[ControllerMessage] = []
        self.client: Any = None
        self.jog_commands_sent = 0
        self._client_factory = client_factory
        self._listeners: list[Listener] = []
        self._msg_listeners: list[MessageListener] = []
        self._dirty: set[str] = set()
        self._interest: dict[str, set[int]] = {k: set() for k in POLL_KINDS}
        # One event per poller: a shared one cleared by one poller lost a want() meant for another.
        self._interest_changed = {k: asyncio.Event() for k in (*POLL_KINDS, "state")}
        self._retry = asyncio.Event()
        self._lost: asyncio.Event | None = None
        self._answered = asyncio.Event()  # this connection got a frame other than a heartbeat echo
        self._load_misses = 0  # unanswered motor-load queries in a row on this connection
        self._closing = False
        self._main: asyncio.Task | None = None
        self._tasks: list[asyncio.Task] = []
        self._outq: asyncio.Queue | None = None
        self._homing = False
        self._direct_move_at = 0.0
        self._silenced = False  # ``stale`` was set because the position answers stopped (or froze)
        self._pos_changed_at = 0.0  # when the joint position last changed
        self._motor_at = 0.0  # when the last motor speed answer came
        self._pos_period = 0.0  # the positions poll period in force when the last poll ended
        self._asked: dict[str, tuple[Any, float]] = {}  # field -> (value asked for, when)
        self._handlers = self._build_handlers()
        self.domains: list[Any] = []
        self._poll_owner: dict[str, Any] = {}  # poll kind -> the domain that polls it
        from .domains import DEFAULT_DOMAINS

        for cls in DEFAULT_DOMAINS if domains is None else domains:
            self._add_domain(cls(self))

    def _add_domain(self, domain: Any) -> None:
        """Wire a domain in: ``store.<NAME>``, its handlers (after any the core has for a word),
        its poll kinds (``want`` works for them), its state fields (unique across the store)."""
        name = domain.NAME
        if not name or hasattr(self, name):
            raise ValueError(f"domain name {name!r} is empty or taken")
        taken = set(vars(self.state)) | {f for d in self.domains for f in d.field_names()}
        clash = taken.intersection(domain.field_names())
        if clash:
            raise ValueError(f"domain {name!r} state fields already used: {sorted(clash)}")
        setattr(self, name, domain)
        self.domains.append(domain)
        for code, fn in domain.handlers().items():
            before = self._handlers.get(code)
            self._handlers[code] = fn if before is None else _chain(before, fn)
        for kind in domain.POLLS:
            if kind in self._interest_changed:
                raise ValueError(f"poll kind {kind!r} of domain {name!r} is taken")
            self._poll_owner[kind] = domain
            self._interest[kind] = set()
            self._interest_changed[kind] = asyncio.Event()

    # ------------------------------------------------------------------ observation API
    def subscribe(self, callback: Listener) -> Callable[[], None]:
        """``callback(changed_field_names)`` after state changes. Returns an unsubscribe."""
        self._listeners.append(callback)
        return lambda: self._listeners.remove(callback) if callback in self._listeners else None

    def on_message(self, callback: MessageListener) -> Callable[[], None]:
        """``callback(ControllerMessage)`` for every controller message (also in ``messages``)."""
        self._msg_listeners.append(callback)
        return lambda: self._msg_listeners.remove(callback) if callback in self._msg_listeners else None

    def want(self, kind: str, owner: object) -> None:
        """A page shows ``kind`` ("positions", "motor", "counters"): poll it at the fast rate."""
        self._interest[kind].add(id(owner))
        self._interest_changed[kind].set()

    def unwant(self, kind: str | None, owner: object) -> None:
        for k in [kind] if kind else list(self._interest):
            self._interest[k].discard(id(owner))
            self._interest_changed[k].set()

    def _set(self, name: str, value: Any) -> None:
        if getattr(self.state, name) != value:
            setattr(self.state, name, value)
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
            self._load_misses = 0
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
                kinds = ("positions", "motor", "counters", "state", *self._poll_owner)
                pollers = [asyncio.create_task(self._poller(k), name=f"poll-{k}") for k in kinds]
                pollers.append(asyncio.create_task(self._silence_watch(), name="silence-watch"))
                pollers.append(asyncio.create_task(self._read_limits(), name="limits"))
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
            self._set("silent_since", None)
            self._set("frozen_since", None)
            self._set("direct_move", None)
            self._silenced = False
            self._drain_outq()
            await self._wait_retry(max(1, failures), self.state.conn_detail or "link lost")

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
        """Re-read the whole controller state (connect-time queries of real pendants)."""
        r = {"robot": self.state.robot}
        first = [
            ("VERSIONNUM_INQUIRE", {"version": ""}),
            ("ROBOT_SUM_INQUIRE", None),
            ("ROBOT_INQUIRE", None),
            ("ROBOT_TYPE_INQUIRE", None),
            ("CONTROLLER_LIMIT_INQUIRE", None),
            ("ROBOTTYPE_AXISMAP_INQUIRE", None),  # the external-axis count of each robot
            ("OPERATION_MODE_INQUIRE", None),
        ]
        await asyncio.gather(*(self._ask(n, p) for n, p in first))
        r = {"robot": self.state.robot}
        per_robot = [
            ("SERVO_STATUS_INQUIRE", r),
            ("DEADMAN_STATUS_INQUIRE", None),
            ("SPEED_INQUIRE", r),
            ("COORD_MODE_INQUIRE", r),
            ("TOOLNUMBER_INQUIRE", r),
            ("USERCOORDINATE_INQUIRE", r),
            ("PROGRAMRUN_STATUS_INQUIRE", r),
            ("INSTRUCTION_SHOW_INQUIRE", {}),
            ("CYCLE_COUNT_INQUIRE", r),
            ("RUNNING_TIME_INQUIRE", r),
        ]
        await asyncio.gather(*(self._ask(n, p) for n, p in per_robot))
        await self._poll_positions()
        self._flush()
        for d in self.domains:  # each domain's connect-time queries, in order
            await d.sync()
            self._flush()

    def _period(self, kind: str) -> float | None:
        p = self.config.poll
        wanted = bool(self._interest.get(kind))
        if kind in self._poll_owner:
            return self._poll_owner[kind].period(kind, wanted)
        if kind == "positions":
            return 1.0 / max(p.positions_hz, 0.5) if wanted else p.background_positions_s
        if kind == "motor":
            return 1.0 / max(p.telemetry_hz, 0.2) if wanted else None
        if kind == "counters":
            return 1.0 if wanted else None
        if kind == "state":
            return p.state_s
        return None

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
            if kind == "positions":
                await self._poll_positions()
                self._pos_period = period
            elif kind == "motor":
                await self._ask("CURRENTVEL_INQUIRE", {"robot": self.state.robot}, timeout=1.0)
                await self._ask("CURRENTTORQ_INQUIR", {"robot": self.state.robot}, timeout=1.0)
                if self._load_misses < 2:  # a controller that never answers it must not slow the motor poll
                    ans = await self._ask("MOTOR_LOAD_", {"robot": self.state.robot}, timeout=1.0)
                    self._load_misses = 0 if ans is not None else self._load_misses + 1
            elif kind == "counters":
                await self._ask("CYCLE_COUNT_INQUIRE", {"robot": self.state.robot}, timeout=1.0)
                await self._ask("RUNNING_TIME_INQUIRE", {"robot": self.state.robot}, timeout=1.0)
                await self._ask("INSTRUCTION_SHOW_INQUIRE", {}, timeout=1.0)
            elif kind in self._poll_owner:
                await self._poll_owner[kind].poll(kind)
            elif kind == "state":
                r = {"robot": self.state.robot}
                for n, p in (("SERVO_STATUS_INQUIRE", r), ("OPERATION_MODE_INQUIRE", None), ("DEADMAN_STATUS_INQUIRE", None), ("PROGRAMRUN_STATUS_INQUIRE", r)):
                    await self._ask(n, p, timeout=1.0)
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

    async def _silence_watch(self) -> None:
        """Position answers overdue for more than 3 poll periods: mark everything stale at once
        (``silent_since``), not only when the heartbeat timeout drops the link. An answer clears it
        (``position`` handler)."""
        while True:
            period = self._period("positions") or 1.0
            # A page that just asked for the fast rate: the slower period is in force until a
            # poll under the new one has ended.
            limit = 3 * max(period, self._pos_period)
            last = self.state.positions_at
            now = time.monotonic()
            if last is not None and self.state.silent_since is None and now - last > limit:
                self._set("silent_since", last)
                self._mark_silenced()
            changed = self._pos_changed_at
            if (
                self.state.frozen_since is None
                and self.state.silent_since is None
                and last is not None
                and last - changed > limit  # answers kept coming, unchanged, for 3 periods...
                and self._motor_at > changed + period  # ...a motor answer well after the last change
                and last > self._motor_at  # (and a position answer after that one, still unchanged)
                and _moving(self.state.motor_speed)  # says the motors turn
            ):
                self._set("frozen_since", changed)
                self._mark_silenced()
            await asyncio.sleep(min(period / 4, 0.05))

    def _mark_silenced(self) -> None:
        if not self.state.stale:
            self._silenced = True
            self._set("stale", True)
        self._flush()

    def _unsilence(self) -> None:
        """Answers (or changing positions, or motors at rest) are back: live again."""
        if self.state.silent_since is None and self.state.frozen_since is None and self._silenced:
            self._silenced = False
            if self.state.conn is Conn.CONNECTED:
                self._set("stale", False)

    def silent_for(self) -> float | None:
        """Seconds since the last position answer while the answers are overdue, else None."""
        since = self.state.silent_since
        return None if since is None else time.monotonic() - since

    async def _poll_positions(self) -> None:
        robot = self.state.robot
        coords = [0, 1]
        if self.state.coord == 3:  # the tool frame (2) is answered with the base pose: nothing new
            coords.append(3)
        for coord in coords:  # one at a time: the replies all use the same word
            await self._ask("CURRENTPOS_INQUIRE", {"robot": robot, "coord": coord}, timeout=1.0)

    async def _read_limits(self) -> None:
        # Only the robot's own joints (0x3B02 knows no external axis: a SCARA's "J5" was E1).
        joints = [a.joint for a in state_layout(self.state, 0) if a.joint is not None]
        for axis in joints:
            ans = await self._ask("JOINTPARAMETER_INQUIRE", {"AxisNum": axis, "robot": self.state.robot}, timeout=0.7)
            if ans is None:
                break  # controller does not answer this: limits stay unknown
        self._flush()

    # ------------------------------------------------------------------ inbound frames
    def _on_frame(self, frame, payload=None) -> None:
        self.state.last_frame_at = time.monotonic()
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

    def _for_other_robot(self, p: dict) -> bool:
        rb = _num(p.get("robot"))
        return rb is not None and rb not in (0, self.state.robot)

    def _build_handlers(self) -> dict[int, Callable[[dict, int, Any], None]]:
        h: dict[int, Callable[[dict, int, Any], None]] = {}

        def field_handler(fieldname: str, *keys: str, robot_scoped: bool = True, kind=int):
            def fn(p, _code, _raw):
                if robot_scoped and self._for_other_robot(p):
                    return
                v = _num(_first(p, *keys), kind)
                if v is not None:
                    self._set(fieldname, v)

            return fn

        h[C("SERVO_STATUS_RESPOND")] = field_handler("servo", "status")
        h[C("OPERATION_MODE_RESPOND")] = field_handler("mode", "mode", robot_scoped=False)
        h[C("COORD_MODE_RESPOND")] = field_handler("coord", "coord")
        h[C("DEADMAN_STATUS_RESPOND")] = field_handler("deadman", "deadman", robot_scoped=False)
        h[C("SPEED_RESPOND")] = field_handler("speed", "speed")
        h[C("TOOLNUMBER_RESPOND")] = field_handler("tool", "curToolNum", "toolNum")
        h[C("USERCOORDINATE_RESPOND")] = field_handler("user", "curUserNum", "userNum")
        run_status = field_handler("run_status", "status", "runStatus", "state")

        def run_status_and_home(p, code, raw):
            before = self.state.run_status
            run_status(p, code, raw)
            now_rs = self.state.run_status
            if now_rs == 0:
                self._homing = False  # a go-home (or job) has ended: STOP needs no job stop any more
            if self.state.direct_move is not None:
                # The move ran and ended; or it never started (refused) and this run is something else.
                ended = before == 2 and now_rs != 2
                other = now_rs == 2 and before != 2 and time.monotonic() - self._direct_move_at > 3.0
                if ended or other:
                    self._set("direct_move", None)

        h[C("PROGRAMRUN_STATUS_RESPOND")] = run_status_and_home
        h[C("ROBOT_SUM_RESPOND")] = field_handler("robot_count", "sum", robot_scoped=False)

        def version(p, _c, raw):
            v = p.get("version") if p else (raw if isinstance(raw, str) else None)
            if v is not None:
                self._set("version", str(v))

        h[C("VERSIONNUM_RESPOND")] = version

        def robot(p, _c, _r):
            rb = _num(p.get("robot"))
            if rb:
                self._set("robot", rb)
            md = _num(p.get("mode"))
            if md is not None:
                self._set("multi_robot_mode", md)

        h[C("ROBOT_RESPOND")] = robot

        def robot_type(p, _c, _r):
            self._set("robot_type", _first(p, "type", "robotType"))

        h[C("ROBOT_TYPE_RESPOND")] = robot_type

        def limits(p, _c, _r):
            self._set("controller_limits", p)
            n = _num(p.get("robotsum"))
            if n and self.state.robot_count is None:
                self._set("robot_count", n)

        h[C("CONTROLLER_LIMIT_RESPOND")] = limits

        def axis_map(p, _c, _r):
            robots = p.get("robot")
            if not isinstance(robots, list):
                return
            counts = {}
            for i, r in enumerate(robots, start=1):
                n = _num(r.get("syncSum")) if isinstance(r, dict) else None
                if n is not None and n >= 0:
                    counts[i] = n
            self._set("external_axes", counts)

        h[C("ROBOTTYPE_AXISMAP_RESPOND")] = axis_map

        def line(p, _c, _r):
            if self._for_other_robot(p):
                return
            job = _first(p, "jobname", "jobName")
            if job is not None:
                self._set("job", str(job))
            n = _num(_first(p, "num", "line"))
            if n is not None:
                self._set("line", n)

        h[C("INSTRUCTION_COMPLETION")] = line
        h[C("INSTRUCTION_SHOW_RESPOND")] = line

        def position(p, _c, _r):
            if self._for_other_robot(p):
                return
            pos = _floats(p.get("pos"))
            if pos is None:
                return
            coord = _num(p.get("coord"), default=-1)
            if coord == -1:
                coord = self.state.coord if self.state.coord is not None else 0
            old = self.state.positions.get(coord)
            now = time.monotonic()
            self.state.positions_at = now
            if coord == 0 and old != pos:
                self._pos_changed_at = now
                self._set("frozen_since", None)
            self._set("silent_since", None)  # answering again
            self._unsilence()
            if old != pos:
                self.state.positions = {**self.state.positions, coord: pos}
                self._dirty.add("positions")

        h[C("CURRENTPOS_RESPOND")] = position

        def joint_params(p, _c, _r):
            j = p.get("Joint", p)
            if isinstance(j, list):
                j = j[0] if j else {}
            if not isinstance(j, dict):
                return
            axis = _num(j.get("AxisNum"))
            lo, hi = _num(j.get("NegSWLimit"), float), _num(j.get("PosSWLimit"), float)
            if axis and lo is not None and hi is not None and hi > lo:
                self.state.soft_limits = {**self.state.soft_limits, axis: (lo, hi)}
                self._dirty.add("soft_limits")

        h[C("JOINTPARAMETER_RESPOND")] = joint_params

        def vel(p, _c, _r):
            self._motor_at = time.monotonic()
            self._set("motor_speed", _floats(p.get("vel")))
            if self.state.frozen_since is not None and not _moving(self.state.motor_speed):
                self._set("frozen_since", None)  # at rest: unchanged positions are right
                self._unsilence()
            self._set("motor_speed_max", _floats(p.get("maxVel")))

        h[C("CURRENTVEL_RESPOND")] = vel

        def torq(p, _c, _r):
            self._set("torque", _floats(p.get("torq")))
            self._set("torque_max", _floats(p.get("maxTorq")))

        h[C("CURRENTTORQ_RESPON")] = torq

        def load(p, _c, _r):
            if not self._for_other_robot(p):
                self._set("motor_load", _floats(_first(p, "motorOverload", "load")))

        h[C("MOTOR_LOAD__2A0B")] = load

        def cycle(p, _c, _r):
            if self._for_other_robot(p):
                return
            self._set("cycle_count", _num(p.get("count")))
            self._set("cycle_total", _num(p.get("index")))

        h[C("CYCLE_COUNT_RESPOND")] = cycle

        def runtime(p, _c, _r):
            if not self._for_other_robot(p):
                self._set("run_time", _num(p.get("time"), float))

        h[C("RUNNING_TIME_RESPOND")] = runtime

        # Controller messages, by severity.
        def prompt(p, code, raw):
            kind = _num(p.get("kind"), default=0)
            sev = {0: "info", 1: "warning", 2: "error", 3: "error"}.get(kind, "info")
            self._message(sev, _text(p, raw), code, p, err_code=None)

        h[C("MESSAGE_PROMPT")] = prompt
        for name, sev in (
            ("ERROR_CODE", "error"),
            ("WARING_CODE", "warning"),
            ("INFO_CODE", "info"),
            ("SEVERO_ERROR", "error"),
            ("ROBOT_ERROR", "error"),
            ("CONTROLLER_ERROR", "error"),
            ("MEMORY_ERROR", "error"),
            ("WARING_TYPE", "warning"),
            ("INFO_TYPE", "info"),
            ("ENCODER_UNDERVOL_RESPOND", "warning"),
        ):
            code = CATALOG.find(name)
            if code is not None:
                h[code.code] = (lambda s: lambda p, c, raw: self._message(s, _text(p, raw), c, p, err_code=_num(p.get("code"))))(sev)

        def teachbox(plugged: bool):
            def fn(p, c, raw):
                self._set("teach_box_plugged", plugged)
                from .i18n import t

                self._message("info" if plugged else "warning", _text(p, raw) or t("msg.teachbox_in" if plugged else "msg.teachbox_out"), c, p, err_code=None)

            return fn

        h[C("TEACHBOX_STATE_RECV")] = teachbox(False)
        h[C("TEACHBOX_RECONNECT")] = teachbox(True)

        def fault_reset_reply(p, _c, _r):
            self._set("alarms", [])

        h[C("FAULT_RESET_RESPOND")] = fault_reset_reply
        return h

    def _message(self, severity: str, text: str, command: int, payload: Any, err_code: int | None) -> None:
        msg = ControllerMessage(
            time=time.time(),
            severity=severity,
            text=text,
            code=err_code,
            robot=_num(payload.get("robot")) if isinstance(payload, dict) else None,
            command=command,
            source=CATALOG.name(command),
            payload=payload,
        )
        self.messages.append(msg)
        if len(self.messages) > 5000:
            del self.messages[:1000]
        if severity == "error":
            self._set("alarms", [*self.state.alarms, msg][-50:])
        self._dirty.add("messages")
        for cb in list(self._msg_listeners):
            try:
                cb(msg)
            except Exception:
                pass

    # ------------------------------------------------------------------ sending
    def _drain_outq(self) -> None:
        q = self._outq
        while q is not None and not q.empty():
            q.get_nowait()

    async def _sender(self) -> None:
        # One sender keeps the order of commands (a jog start must never overtake its stop).
        assert self._outq is not None
        while True:
            name, payload = await self._outq.get()
            await self._send_now(name, payload)

    async def _send_now(self, name: str, payload: Any) -> bool:
        c = self.client
        if c is None or not self.state.connected:
            return False
        try:
            await c.send(name, payload)
            return True
        except Exception as exc:
            self._request_failed(name, exc)
            return False

    def _queue(self, name: str, payload: Any = None) -> bool:
        if self._outq is None or self.client is None or not self.state.connected:
            return False
        self._outq.put_nowait((name, payload))
        return True

    # ------------------------------------------------------------------ intents
    def jog(self, axis: int, direction: int) -> bool:
        """Start (or keep alive) a jog of one axis. The caller (the jog engine) re-sends it.
        An axis the robot does not have in the current frame is never sent (False)."""
        if all(a.wire != axis for a in state_layout(self.state)):
            return False
        self.jog_commands_sent += 1
        return self._queue("JOG_OPERATION_MOVE", {"axis": int(axis), "direction": 1 if direction > 0 else -1})

    def jog_stop(self, axis: int | None = None) -> bool:
        return self._queue("JOG_OPERATION_STOP", {"axis": int(axis)} if axis else {})

    def stop_all(self) -> bool:
        """STOP: every jog, a go-home, and a running program."""
        ok = self._queue("JOG_OPERATION_STOP", {})
        if self.state.direct_move is not None:
            self._set("direct_move", None)
            self._flush()
        if self._homing or self.state.run_status in (1, 2):
            self._queue("STOP_JOB_RUN", {"robot": self.state.robot})
            self._homing = False
        for d in self.domains:  # motion a domain started (a go-to point...)
            for name, payload in d.stop():
                self._queue(name, payload)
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
            if self._homing or self.state.run_status in (1, 2):
                await asyncio.wait_for(self._send_now("STOP_JOB_RUN", {"robot": self.state.robot}), timeout)
            for d in self.domains:
                for name, payload in d.stop():
                    await asyncio.wait_for(self._send_now(name, payload), timeout)
        except Exception:
            pass

    def _ask_for(self, name: str, value: Any, ok: bool) -> bool:
        if ok:
            self._asked[name] = (value, time.monotonic(), getattr(self.state, name))
        return ok

    def expected(self, name: str, within: float = 1.5) -> Any:
        """A state field as it will be: the value just asked for (``set_mode``, ``set_servo_ready``,
        ``set_deadman``) until the controller answers (or ``within`` s pass), else the known value.
        Keys typed in quick succession (m, v, b) are checked against what the previous ones asked for."""
        asked = self._asked.get(name)
        now_value = getattr(self.state, name)
        if asked is not None and time.monotonic() - asked[1] < within and now_value == asked[2]:
            return asked[0]
        return now_value

    def set_servo_ready(self) -> bool:
        return self._ask_for("servo", 1, self._queue("SERVO_STATUS_SET", {"robot": self.state.robot, "status": 1}))

    def set_servo_off(self) -> bool:
        return self._ask_for("servo", 0, self._queue("SERVO_STATUS_SET", {"robot": self.state.robot, "status": 0}))

    def set_deadman(self, on: bool) -> bool:
        return self._ask_for("deadman", 1 if on else 0, self._queue("DEADMAN_STATUS_SET", {"deadman": 1 if on else 0}))

    def set_mode(self, mode: int) -> bool:
        return self._ask_for("mode", int(mode), self._queue("OPERATION_MODE_SET", {"mode": int(mode)}))

    def set_speed(self, speed: int) -> bool:
        return self._queue("SPEED_SET", {"robot": self.state.robot, "speed": int(speed)})

    def speed_step(self, delta: int) -> bool:
        """Move through SPEED_STEPS (inching 0.001 -> 0.1, then 1..100 %)."""
        cur = self.state.speed
        if cur is None:
            return False
        order = list(SPEED_STEPS)
        if cur in order:
            i = order.index(cur)
        else:  # a % value between the steps
            i = max((k for k, s in enumerate(order) if s <= 100 and s <= cur), default=3)
            if delta < 0 and order[i] < cur:
                i += 1
        i = min(max(i + delta, 0), len(order) - 1)
        return self.set_speed(order[i])

    def set_coord(self, coord: int) -> bool:
        return self._queue("COORD_MODE_SET", {"robot": self.state.robot, "coord": int(coord)})

    def cycle_coord(self) -> bool:
        return self.set_coord(((self.state.coord or 0) + 1) % 4)

    def set_tool(self, number: int) -> bool:
        return self._queue("TOOLNUMBER_SWITCH", {"robot": self.state.robot, "curToolNum": int(number)})

    def set_user(self, number: int) -> bool:
        return self._queue("USERCOORDINATE_SWITCH", {"robot": self.state.robot, "userNum": int(number)})

    def select_robot(self, robot: int) -> bool:
        return self._queue("ROBOT_SWITCH", {"mode": self.state.multi_robot_mode or 0, "robot": int(robot)})

    def reset_faults(self) -> bool:
        ok = self._queue("FAULT_RESET", {"robot": self.state.robot})
        if ok:
            self._set("alarms", [])
            self._flush()
        return ok

    def go_home(self) -> bool:
        """Motion: only call after the operator confirmed; STOP (stop_all) ends it."""
        ok = self._queue("GO_HOME", {"robot": self.state.robot, "type": 0})
        self._homing = ok
        if ok:  # what the status bar and the Jog page show while the controller says "running"
            self._direct_move_at = time.monotonic()
            self._set("direct_move", "home")
            self._flush()
        return ok

    def stop_job(self) -> bool:
        return self._queue("STOP_JOB_RUN", {"robot": self.state.robot})

    def jog_block_reason(self) -> str | None:
        """Why jogging is impossible now (an i18n id ``why.*``), or None when it is possible."""
        s = self.state
        if s.wrong_generation is not None:
            return "why.wrong_generation"
        if not s.connected or s.conn is Conn.LOST:
            return "why.disconnected"
        if s.no_answer:
            return "why.no_answer"
        if s.silent_since is not None:
            return "why.silent"
        if s.frozen_since is not None:
            return "why.frozen"
        if s.stale or s.conn is Conn.SYNCING:
            return "why.syncing"
        if s.mode != 0:
            return "why.not_teach"
        if s.run_status == 2:
            return "why.moving_home" if s.direct_move == "home" else "why.program_running"
        if s.servo == 2:
            return "why.servo_error"
        if s.servo == 0 or s.servo is None:
            return "why.servo_stop"
        if s.deadman != 1:
            return "why.deadman_off"
        if s.servo != 3:
            return "why.servo_not_running"
        return None


def _moving(motor_speed: list[float] | None) -> bool:
    """Motor speeds (rpm) that say something moves (not the noise of a motor at rest)."""
    return bool(motor_speed) and any(abs(v) > 0.5 for v in motor_speed)


def _chain(first: Callable, second: Callable) -> Callable:
    """Two handlers of one word (the core's and a domain's): both run, a failing one alone fails."""

    def both(p, code, raw):
        for fn in (first, second):
            try:
                fn(p, code, raw)
            except Exception:  # a malformed payload must never take the pendant down
                pass

    return both


def _text(p: dict, raw: Any) -> str:
    if p:
        v = _first(p, "data", "text", "msg", "message", "info")
        if isinstance(v, str) and v:
            return v
        if v is not None:
            return str(v)
        return ", ".join(f"{k}={v}" for k, v in p.items())
    if isinstance(raw, (bytes, bytearray)):
        return raw.decode("utf-8", "replace")
    return "" if raw is None else str(raw)


def _describe(exc: BaseException) -> str:
    text = str(exc).strip()
    return text or type(exc).__name__

"""Asyncio client for the controller's command port (6000).

One connection, one reader task feeding a :class:`FrameDecoder`, one ticker task for the heartbeat
and the link watchdog. There are no request ids in this protocol: a request waits for the next
frame with its reply word (the catalog's ``reply``, else the inquiry+1 rule), and concurrent
requests for the same word are answered in order. Every inbound frame, reply or not, also reaches
subscribers, because replies and pushes are the same state updates.

Before anything else on a new connection the client settles which protocol generation the
controller speaks (``protocol.generation``): RTL-24.03 controllers give many of our words other
meanings. Only an RTL-22.07 answer lets anything else out; otherwise ``connect()`` raises
:class:`WrongGeneration` and nothing more is sent (``protocol="22.07"`` skips the check).

Usage::

    c = ControllerClient()
    await c.connect("192.168.1.13")
    servo = await c.request("SERVO_STATUS_INQUIRE", {"robot": 1})
    unsubscribe = c.subscribe("SERVO_STATUS_RESPOND", lambda frame, payload: print(payload))
    await c.close()
"""

from __future__ import annotations

import asyncio
import collections
import enum
import inspect
import logging
import os
import time
from typing import IO, Any, AsyncIterator, Awaitable, Callable, Iterable

from .catalog import CATALOG, Command, UnknownCommand
from .frames import DEFAULT_MAX_SEND_LEN, Frame, FrameDecoder, ProtocolError, encode_frame
from .generation import GEN_NONE, SKIPPED, GenerationMismatch, Probe, Verdict
from .trace import TraceWriter

log = logging.getLogger(__name__)

DEFAULT_PORT = 6000

# Command words by name (the catalog is the only place for hex literals).
_HEARTBEAT = "HEARTBEAT_RECV"  # pendant -> controller, {"time": epoch ms}
_HEARTBEAT_ECHO = "HEARTBEAT_SEND"  # controller -> pendant, same value
_JOG_MOVE = "JOG_OPERATION_MOVE"
_JOG_STOP = "JOG_OPERATION_STOP"
# Error/message pushes: a controller that refuses a pendant says why in one of these, then closes.
_MESSAGE_WORDS = ("ERROR_CODE", "MESSAGE_PROMPT")
# Commands that never get a reply even though their word looks like an inquiry (xx02).
_NO_REPLY = ("JOG_OPERATION_STOP",)
# Known reply words the catalog may not carry yet (request name -> reply name, more...).
_KNOWN_REPLIES = {
    "FAULT_RESET": ("FAULT_RESET_RESPOND", "FAULT_RESET_RESULT", "FAULT_RESET_RESPONSE"),
}
_MULTI_REPLIES = {
    "JOBFILE_LIST_INQUIRE": ("JOBFILE_SUM_RESPOND", "JOBFILE_LIST_RESPOND", "JOBFILE_LIST_FINISH"),
}


class ConnectionState(str, enum.Enum):
    CONNECTING = "connecting"
    #: TCP is open; the protocol generation is being settled (only the probe words go out).
    PROBING = "probing"
    CONNECTED = "connected"
    LOST = "lost"
    RECONNECTING = "reconnecting"
    CLOSED = "closed"

    def __str__(self) -> str:
        return self.value


class ClientError(ProtocolError):
    """Base of the client's own errors (all carry a message fit for an operator)."""


class ConnectError(ClientError, OSError):
    """The controller could not be reached (refused, unreachable, timed out)."""


class WrongGeneration(ConnectError, GenerationMismatch):
    """The controller does not speak RTL-22.07 (``.verdict`` says what it is); only the probe was sent."""


class NoAnswer(ConnectError, TimeoutError):
    """TCP connected, but the controller answered neither version query before the deadline."""


class NotConnected(ClientError, ConnectionError):
    """A request or send while there is no link (never connected, lost, reconnecting or closed)."""


class LinkLost(NotConnected):
    """The link went down while a request was waiting for its reply."""


class RequestTimeout(ClientError, TimeoutError):
    """No reply within the request's timeout (the controller drops bad frames without an answer)."""

    def __init__(self, message: str, command: int | None = None, reply: int | None = None, timeout: float | None = None, partial: str = ""):
        super().__init__(message)
        self.command, self.reply, self.timeout, self.partial = command, reply, timeout, partial


class NoReply(ClientError, ValueError):
    """``request()`` for a command that gets no reply: use ``send()``."""


FrameCallback = Callable[[Frame, Any], Any]
StateCallback = Callable[[ConnectionState, str], Any]


class _Pending:
    __slots__ = ("words", "future", "summary", "parts", "command")

    def __init__(self, command: int, words: tuple[int, ...], future: asyncio.Future):
        self.command = command
        self.words = words
        self.future = future
        self.summary: Any = None
        self.parts: list[Any] = []


def _payload_of(frame: Frame) -> Any:
    """Decoded JSON, or the raw bytes when the data is not JSON (file chunks, plain strings)."""
    try:
        return frame.json()
    except ProtocolError:
        return frame.data


def _as_int(value: Any) -> int | None:
    """An integer sent as int, whole float or digit string (controllers' types drift)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, str) and value.strip().lstrip("-").isdigit():
        return int(value)
    return None


def _describe_os_error(exc: BaseException) -> str:
    if isinstance(exc, ConnectionResetError):
        return "connection reset by controller"
    if isinstance(exc, ConnectionRefusedError):
        return "connection refused"
    if isinstance(exc, BrokenPipeError):
        return "connection closed by controller (broken pipe)"
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror[0].lower() + exc.strerror[1:]
    return str(exc) or type(exc).__name__


class ControllerClient:
    """See the module docstring. All methods must be called from the event loop that connected."""

    def __init__(
        self,
        heartbeat_interval: float | None = 2.0,
        link_timeout: float | None = 6.0,
        reconnect: bool = True,
        backoff: tuple[float, float] = (0.5, 5.0),
        trace: TraceWriter | str | os.PathLike | IO[str] | None = None,
        max_send_len: int = DEFAULT_MAX_SEND_LEN,
        validate: bool = True,
        require_echo: bool = True,
        protocol: str = "auto",
        probe_timeout: float | None = None,
    ):
        if protocol not in ("auto", "22.07"):
            raise ValueError(f"protocol must be 'auto' or '22.07', not {protocol!r}")
        #: "auto": settle the generation before anything else is sent; "22.07": trust the caller.
        self.protocol = protocol
        #: Seconds the probe waits for any answer (None: ``link_timeout``, else the connect timeout).
        self.probe_timeout = probe_timeout
        #: What the probe of the current (or last) connection found; None before the first connect.
        self.verdict: Verdict | None = None
        #: Seconds without outgoing traffic before a heartbeat is sent (None: never).
        self.heartbeat_interval = heartbeat_interval
        #: Seconds without any inbound frame (or without a heartbeat echo) before the link is lost (None: never).
        self.link_timeout = link_timeout
        self.reconnect = reconnect
        self.backoff = backoff
        self.max_send_len = max_send_len
        #: Validate dict payloads with ``protocol.models.dump_outbound`` before sending.
        self.validate = validate
        #: Declare the link lost when a heartbeat stays unechoed for ``link_timeout`` (the spec's rule).
        self.require_echo = require_echo
        if trace is None or isinstance(trace, TraceWriter):
            self.trace = trace
            self._own_trace = False
        else:
            self.trace = TraceWriter(trace)  # a path (we close the file) or an open file (left open)
            self._own_trace = True
        #: Run after every (re)connect, before ``connect()`` returns: the connect-time queries.
        self.on_connect: Callable[["ControllerClient"], Awaitable[Any]] | None = None
        self.state = ConnectionState.CLOSED
        self.detail = "not connected"
        self.host: str | None = None
        self.port: int = DEFAULT_PORT
        self.connect_timeout = 3.0
        self.decoder = FrameDecoder()
        #: Heartbeat figures: sent, echoed, mismatched echoes, last round trip (s).
        self.heartbeats_sent = 0
        self.heartbeats_echoed = 0
        self.heartbeat_mismatches = 0
        self.heartbeat_rtt: float | None = None
        self.frames_received = 0
        self.frames_sent = 0
        #: Axes sent a jog start since their last jog stop: what ``stop_all_motion`` must stop.
        self.jogging: set[int] = set()
        self._reader: asyncio.StreamReader | None = None
        self._writer: asyncio.StreamWriter | None = None
        self._tasks: list[asyncio.Task] = []
        self._reconnect_task: asyncio.Task | None = None
        self._generation = 0
        self._closing = False
        self._last_rx = 0.0
        self._last_tx = 0.0
        self._last_hb = 0.0
        self._probe: Probe | None = None
        self._probe_wake: asyncio.Event | None = None
        self._probe_lost = ""
        self._hb_outstanding: collections.OrderedDict[int, float] = collections.OrderedDict()
        self._waiters: dict[int, collections.deque[_Pending]] = {}
        self._collecting: dict[int, _Pending] = {}
        self._subscribers: dict[int | None, list[FrameCallback]] = {}
        self._state_callbacks: list[StateCallback] = []
        self._queues: list[tuple[frozenset[int] | None, asyncio.Queue]] = []
        self._background: set[asyncio.Task] = set()
        self._hb_code = CATALOG.code(_HEARTBEAT)
        self._hb_echo_code = CATALOG.code(_HEARTBEAT_ECHO)
        self._jog_move = CATALOG.code(_JOG_MOVE)
        self._jog_stop = CATALOG.code(_JOG_STOP)
        self._message_codes = frozenset(c.code for c in map(CATALOG.by_name, _MESSAGE_WORDS) if c is not None)
        self._last_message: tuple[float, str] | None = None
        # Backoff carried over when a link dies right after connecting (a controller that accepts
        # and hangs up, e.g. busy with another pendant), so reconnects do not hammer it.
        self._connected_at = 0.0
        self._carry_delay: float | None = None

    # ------------------------------------------------------------------ state

    @property
    def connected(self) -> bool:
        return self.state is ConnectionState.CONNECTED

    @property
    def address(self) -> str:
        return f"{self.host}:{self.port}"

    def on_state_change(self, callback: StateCallback) -> Callable[[], None]:
        """``callback(state, detail)`` on every state change. Returns an unsubscribe function."""
        self._state_callbacks.append(callback)
        return lambda: self._state_callbacks.remove(callback) if callback in self._state_callbacks else None

    def _set_state(self, state: ConnectionState, detail: str) -> None:
        self.state = state
        self.detail = detail
        log.info("controller link %s: %s", state.value, detail)
        for cb in list(self._state_callbacks):
            self._call(cb, state, detail)

    def _call(self, cb: Callable, *args: Any) -> None:
        """Run a user callback; a coroutine result becomes a task. Its errors are logged, never raised."""
        try:
            result = cb(*args)
            if inspect.isawaitable(result):
                task = asyncio.ensure_future(result)
                self._background.add(task)
                task.add_done_callback(self._background_done)
        except Exception:
            log.exception("callback %r failed", cb)

    def _background_done(self, task: asyncio.Task) -> None:
        self._background.discard(task)
        if not task.cancelled() and task.exception() is not None:
            log.error("callback task failed", exc_info=task.exception())

    # ------------------------------------------------------------ connecting

    async def connect(self, host: str, port: int = DEFAULT_PORT, timeout: float = 3.0) -> None:
        """Open the link (then run ``on_connect``). Raises :class:`ConnectError` with a clear text."""
        if self.state in (ConnectionState.CONNECTED, ConnectionState.CONNECTING, ConnectionState.RECONNECTING):
            raise ClientError(f"already {self.state.value} to {self.address}; close() first")
        self.host, self.port, self.connect_timeout = host, port, timeout
        self._closing = False
        self._carry_delay = None
        self._set_state(ConnectionState.CONNECTING, f"connecting to {self.address}")
        try:
            await self._open()
            await self._settle()
        except ConnectError as exc:  # refused, or no RTL-22.07 answer (WrongGeneration, NoAnswer)
            self._abort_open(exc)
            self._set_state(ConnectionState.CLOSED, str(exc))
            raise
        except BaseException:  # cancelled (a caller's timeout) or a bad argument: not left "connecting"
            self._abort_open(NotConnected(f"connect to {self.address} abandoned"))
            self._set_state(ConnectionState.CLOSED, f"connect to {self.address} abandoned")
            raise
        self._set_state(ConnectionState.CONNECTED, f"connected to {self.address}")
        await self._after_connect()

    async def _open(self) -> None:
        try:
            reader, writer = await asyncio.wait_for(
                asyncio.open_connection(self.host, self.port), self.connect_timeout
            )
        except asyncio.TimeoutError:
            raise ConnectError(
                f"cannot connect to {self.address}: no answer within {self.connect_timeout:g} s"
            ) from None
        except OSError as exc:
            raise ConnectError(f"cannot connect to {self.address}: {_describe_os_error(exc)}") from None
        self._reader, self._writer = reader, writer
        self._generation += 1
        self.decoder = FrameDecoder()
        now = time.monotonic()
        self._last_rx = self._last_tx = self._last_hb = now
        self._hb_outstanding.clear()
        self._last_message = None
        self._connected_at = now
        gen = self._generation
        self._tasks = [
            asyncio.create_task(self._read_loop(reader, gen), name="controller-reader"),
            asyncio.create_task(self._tick_loop(gen), name="controller-ticker"),
        ]

    def _abort_open(self, error: Exception) -> None:
        """Drop a link that connect() will not hand over (no await: this may run while cancelled)."""
        writer, tasks = self._detach(error)
        for t in tasks:
            if t is not asyncio.current_task():
                t.cancel()
        if writer is not None:
            writer.close()

    async def _settle(self) -> None:
        """Run the generation probe on a fresh link (state PROBING); return only for RTL-22.07.

        Nothing but the probe words is written meanwhile: no heartbeat, no jog stop, no on_connect.
        Raises WrongGeneration, NoAnswer, or ConnectError when the controller hangs up first.
        """
        if self.protocol == "22.07":
            self.verdict = SKIPPED
            return
        total = self.probe_timeout or self.link_timeout or self.connect_timeout
        probe = Probe(step=min(1.0, total / 3))
        wake = asyncio.Event()
        gen = self._generation
        self._probe, self._probe_wake, self._probe_lost = probe, wake, ""
        self._set_state(ConnectionState.PROBING, f"connected to {self.address}; asking which protocol it speaks")
        start = time.monotonic()
        deadline = start + total
        try:
            self._probe_send(probe.start(start))
            while probe.verdict is None:
                if gen != self._generation:
                    raise ConnectError(f"{self.address}: {self._probe_lost or 'link lost'}, before it answered the version query")
                now = time.monotonic()
                if now >= deadline:
                    break
                self._probe_send(probe.tick(now))
                if probe.verdict is not None:
                    break
                until = min(t for t in (deadline, probe.wake) if t is not None)
                wake.clear()
                # A timer on the event, not wait_for(): on Python 3.11 wait_for() swallows a cancel
                # (Ctrl-C, a caller's timeout) that lands just as the event is set.
                timer = asyncio.get_running_loop().call_later(max(0.001, until - now), wake.set)
                try:
                    await wake.wait()
                finally:
                    timer.cancel()
        finally:
            self._probe = self._probe_wake = None
        self.verdict = verdict = probe.finish()
        log.info("controller %s: %s", self.address, verdict.describe())
        if verdict.ok:
            return
        if verdict.generation == GEN_NONE:
            raise NoAnswer(f"connected to {self.address}, but no answer from the controller in {total:g} s (is this its command port?)")
        raise WrongGeneration(verdict)

    def _probe_send(self, words: list[tuple[int, Any]]) -> None:
        writer = self._writer
        for code, payload in words:
            if writer is None or writer.is_closing():
                return
            data = encode_frame(code, payload)
            writer.write(data)
            self._last_tx = time.monotonic()
            self.frames_sent += 1
            if self.trace is not None:
                self._trace("tx", (code, data[6:-4]))

    async def _after_connect(self) -> None:
        if self.jogging:
            # A jog may have been running when the link dropped: stop it before anything else.
            await self.stop_all_motion()
        hook = self.on_connect
        if hook is not None:
            try:
                await hook(self)
            except asyncio.CancelledError:
                raise
            except NotConnected as exc:
                # Lost again during the queries: the state events already say so.
                log.warning("on_connect hook stopped: %s", exc)
            except Exception:
                log.exception("on_connect hook failed")

    async def close(self) -> None:
        """Stop any jog we started, close the link, end all frame iterators. Idempotent."""
        self._closing = True
        if self._reconnect_task is not None and self._reconnect_task is not asyncio.current_task():
            self._reconnect_task.cancel()
            try:
                await self._reconnect_task
            except (asyncio.CancelledError, Exception):
                pass
        self._reconnect_task = None
        if self.connected and self.jogging:
            try:
                await self.stop_all_motion()
            except Exception:
                log.exception("stop before close failed")
        was_open = self._writer is not None
        await self._teardown(NotConnected("client closed"))
        if self.state is not ConnectionState.CLOSED or was_open:
            self._set_state(ConnectionState.CLOSED, "closed by client")
        for _, q in list(self._queues):
            if q.full():
                q.get_nowait()
            q.put_nowait(None)  # ends the iterator
        if self._own_trace and self.trace is not None:
            self.trace.close()

    def _detach(self, error: Exception) -> tuple[asyncio.StreamWriter | None, list[asyncio.Task]]:
        """Forget the link at once (so nothing is written to it any more) and fail the waiting requests."""
        self._generation += 1
        writer, self._writer, self._reader = self._writer, None, None
        tasks, self._tasks = self._tasks, []
        for queue in self._waiters.values():
            for p in queue:
                if not p.future.done():
                    p.future.set_exception(error)
        self._waiters.clear()
        for p in set(self._collecting.values()):
            if not p.future.done():
                p.future.set_exception(error)
        self._collecting.clear()
        return writer, tasks

    async def _finish(self, writer: asyncio.StreamWriter | None, tasks: list[asyncio.Task]) -> None:
        """Close a detached transport and wait for its tasks to end."""
        current = asyncio.current_task()
        tasks = [t for t in tasks if t is not current]
        for t in tasks:
            t.cancel()
        if writer is not None:
            writer.close()
            try:
                await asyncio.wait_for(writer.wait_closed(), 1.0)
            except (asyncio.TimeoutError, asyncio.CancelledError, Exception):
                pass
        for t in tasks:
            try:
                await t
            except (asyncio.CancelledError, Exception):
                pass

    async def _teardown(self, error: Exception) -> None:
        await self._finish(*self._detach(error))

    def _lost(self, gen: int, detail: str) -> None:
        """The link of generation ``gen`` is gone (called from its reader, ticker or a failed write)."""
        if gen != self._generation or self._closing:
            return
        if self._probe_wake is not None:  # still in connect(): the probe reports it, no reconnect from here
            self._probe_lost = detail
            self._abort_open(LinkLost(f"link to {self.address} lost: {detail}"))
            self._probe_wake.set()
            return
        parts = self._detach(LinkLost(f"link to {self.address} lost: {detail}"))
        self._set_state(ConnectionState.LOST, detail)
        task = asyncio.create_task(self._finish(*parts))
        self._background.add(task)
        task.add_done_callback(self._background.discard)
        if self.reconnect and not self._closing:
            self._reconnect_task = asyncio.create_task(self._reconnect_loop(detail), name="controller-reconnect")

    async def _reconnect_loop(self, reason: str) -> None:
        delay, cap = self.backoff
        lived = time.monotonic() - self._connected_at
        if self._carry_delay is not None and lived < max(5.0, cap):
            delay = min(max(self._carry_delay * 2, delay), cap)
        self._carry_delay = delay
        attempt = 0
        last = reason
        while not self._closing:
            attempt += 1
            self._set_state(
                ConnectionState.RECONNECTING,
                f"reconnecting to {self.address} in {delay:.1f} s (attempt {attempt}; {last})",
            )
            await asyncio.sleep(delay)
            if self._closing:
                return
            try:
                await self._open()
                await self._settle()
            except WrongGeneration as exc:
                # Not a controller we may talk to: stop here (only the probe went out), say what it is.
                self._abort_open(exc)
                self._set_state(ConnectionState.CLOSED, str(exc))
                if self._reconnect_task is asyncio.current_task():
                    self._reconnect_task = None
                return
            except ConnectError as exc:
                self._abort_open(exc)
                last = str(exc)
                delay = min(max(delay * 2, 0.05), cap)
                self._carry_delay = delay
                continue
            self._set_state(ConnectionState.CONNECTED, f"reconnected to {self.address} (attempt {attempt})")
            try:
                await self._after_connect()  # close() meanwhile cancels this task, hook included
            finally:
                if self._reconnect_task is asyncio.current_task():
                    self._reconnect_task = None
            return

    # ---------------------------------------------------------------- reading

    async def _read_loop(self, reader: asyncio.StreamReader, gen: int) -> None:
        feed = self.decoder.feed
        try:
            while True:
                data = await reader.read(65536)
                if not data:
                    self._lost(gen, "connection closed by controller" + self._recent_message())
                    return
                for frame in feed(data):
                    if gen != self._generation:
                        return
                    try:
                        self._dispatch(frame)
                    except Exception:  # a bad frame or callback never kills the link
                        log.exception("dispatch of %r failed", frame)
        except asyncio.CancelledError:
            raise
        except OSError as exc:
            self._lost(gen, _describe_os_error(exc) + self._recent_message())
        except Exception as exc:  # pragma: no cover - defensive
            log.exception("reader failed")
            self._lost(gen, f"reader failed: {exc}")

    def _dispatch(self, frame: Frame) -> None:
        self._last_rx = time.monotonic()
        self.frames_received += 1
        code = frame.command
        if self.trace is not None:
            self._trace("rx", frame)
        payload = _payload_of(frame)
        probe = self._probe
        if probe is not None:
            self._probe_send(probe.feed(code, payload, self._last_rx))
            if self._probe_wake is not None:
                self._probe_wake.set()
        if code == self._hb_echo_code:
            # an echo of a heartbeat the caller sent itself with request() is its reply, not a mismatch
            self._heartbeat_echo(payload, expected=any(not p.future.done() for p in self._waiters.get(code, ())))
        elif code in self._message_codes and isinstance(payload, dict):
            text = payload.get("data") or payload.get("text")
            if isinstance(text, str) and text:
                self._last_message = (time.monotonic(), text)
        collector = self._collecting.get(code)
        if collector is not None:
            self._collect(collector, code, payload)
        else:
            queue = self._waiters.get(code)
            while queue:
                p = queue.popleft()
                if p.future.done():  # timed out or cancelled meanwhile
                    continue
                if len(p.words) == 1:
                    p.future.set_result(payload)
                else:
                    p.summary = payload
                    for w in p.words[1:]:
                        self._collecting[w] = p
                break
        for key in (code, None):
            subs = self._subscribers.get(key)
            if subs:
                for cb in list(subs):
                    self._call(cb, frame, payload)
        for words, q in self._queues:
            if words is None or code in words:
                if q.full():  # a consumer that stopped reading: drop its oldest frame
                    q.get_nowait()
                q.put_nowait(frame)

    def _collect(self, p: _Pending, code: int, payload: Any) -> None:
        if code != p.words[-1]:
            p.parts.append(payload)
            return
        for w in p.words[1:]:
            if self._collecting.get(w) is p:
                del self._collecting[w]
        if not p.future.done():
            p.future.set_result({"summary": p.summary, "parts": p.parts, "end": payload})

    def _recent_message(self) -> str:
        """The controller's last message if it came just before the close (why it hung up)."""
        last = self._last_message
        if last is None or time.monotonic() - last[0] > 2.0:
            return ""
        return f" (controller said: {last[1]})"

    def _heartbeat_echo(self, payload: Any, expected: bool = False) -> None:
        value = _as_int(payload.get("time")) if isinstance(payload, dict) else None
        sent = self._hb_outstanding.pop(value, None) if value is not None else None
        if sent is None and expected:
            return
        if sent is None:
            self.heartbeat_mismatches += 1
            log.warning("heartbeat echo %r matches no heartbeat sent", payload)
            return
        # Echoes come in order: anything sent before this one is not coming back.
        while self._hb_outstanding and next(iter(self._hb_outstanding.values())) <= sent:
            self._hb_outstanding.popitem(last=False)
        self.heartbeats_echoed += 1
        self.heartbeat_rtt = time.monotonic() - sent

    # --------------------------------------------------------------- ticking

    async def _tick_loop(self, gen: int) -> None:
        """Heartbeat after ``heartbeat_interval`` of outgoing *or* incoming silence; watchdog on inbound silence.

        Incoming silence counts too: a steady jog stream keeps the outgoing side busy but gets no
        answers, and without a heartbeat the watchdog would cut that live link at ``link_timeout``.
        """
        try:
            while gen == self._generation:
                if self._probe is not None:  # connect() is settling the generation: send nothing
                    await asyncio.sleep(0.05)
                    continue
                now = time.monotonic()
                hb = self.heartbeat_interval
                lt = self.link_timeout
                if lt is not None:
                    if now - self._last_rx >= lt:
                        self._lost(gen, f"no frame from the controller for {lt:g} s")
                        return
                    if self._hb_outstanding and self.require_echo:
                        oldest = next(iter(self._hb_outstanding.values()))
                        if now - oldest >= lt:
                            self._lost(gen, f"no heartbeat echo for {lt:g} s")
                            return
                if hb is not None and (now - self._last_tx >= hb or min(now - self._last_rx, now - self._last_hb) >= hb):
                    self._last_hb = now
                    ms = int(time.time() * 1000)
                    while ms in self._hb_outstanding:  # unique values, so echoes match one send
                        ms += 1
                    self._hb_outstanding[ms] = now
                    self.heartbeats_sent += 1
                    try:
                        self._write(self._hb_code, encode_frame(self._hb_code, {"time": ms}))
                    except NotConnected:
                        self._hb_outstanding.pop(ms, None)
                    now = time.monotonic()
                wake = []
                if hb is not None:
                    wake.append(self._last_tx + hb)
                    wake.append(max(self._last_rx, self._last_hb) + hb)
                if lt is not None:
                    wake.append(self._last_rx + lt)
                    if self._hb_outstanding and self.require_echo:
                        wake.append(next(iter(self._hb_outstanding.values())) + lt)
                if not wake:
                    wake.append(now + 1.0)
                await asyncio.sleep(max(0.005, min(wake) - now))
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # pragma: no cover - defensive
            log.exception("ticker failed")
            self._lost(gen, f"heartbeat task failed: {exc}")

    # --------------------------------------------------------------- writing

    def _write(self, code: int, frame_bytes: bytes) -> None:
        writer = self._writer
        if writer is None or not self.connected or writer.is_closing():
            raise NotConnected(self._not_connected_text())
        writer.write(frame_bytes)
        self._last_tx = time.monotonic()
        self.frames_sent += 1
        if self.trace is not None:
            self._trace("tx", (code, frame_bytes[6:-4]))

    async def _drain(self) -> None:
        writer = self._writer
        if writer is None:
            return
        try:
            await writer.drain()
        except OSError as exc:
            self._lost(self._generation, _describe_os_error(exc))
            raise NotConnected(f"link to {self.address} lost: {_describe_os_error(exc)}") from None

    def _trace(self, direction: str, frame: Frame | tuple[int, bytes]) -> None:
        try:
            self.trace.write(direction, frame)
        except Exception:  # a full disk must not take the link down
            log.exception("trace write failed")

    def _not_connected_text(self) -> str:
        where = f" to {self.address}" if self.host else ""
        if self.state is ConnectionState.CLOSED:
            return f"not connected{where}" if self.host is None or self.detail == "not connected" else f"not connected{where} ({self.detail})"
        return f"not connected{where}: link {self.state.value} ({self.detail})"

    def _encode(self, code: int, payload: Any, validate: bool) -> bytes:
        """Validate (when a model exists) and encode; raises before anything is sent."""
        if validate and self.validate and (isinstance(payload, dict) or hasattr(payload, "wire_dict")):
            dump = _dump_outbound()
            if dump is not None:
                payload = dump(code, payload)
        return encode_frame(code, payload, max_len=self.max_send_len)

    def _track_jog(self, code: int, payload: Any) -> None:
        if code == self._jog_move:
            axis = payload.get("axis") if isinstance(payload, dict) else getattr(payload, "axis", None)
            try:
                self.jogging.add(int(axis))
            except (TypeError, ValueError):
                pass
        elif code == self._jog_stop:
            axis = payload.get("axis") if isinstance(payload, dict) else getattr(payload, "axis", None)
            if axis is None:
                self.jogging.clear()  # {} stops all axes
            else:
                try:
                    self.jogging.discard(int(axis))
                except (TypeError, ValueError):
                    pass

    # ----------------------------------------------------------- public API

    @staticmethod
    def command_code(cmd: int | str | Command) -> int:
        """A command word from an int, a catalog name or hex text. Raises UnknownCommand."""
        if isinstance(cmd, Command):
            return cmd.code
        if isinstance(cmd, bool) or not isinstance(cmd, (int, str)):
            raise UnknownCommand(f"command must be a code or a name, not {cmd!r}")
        if isinstance(cmd, int):
            if not 0 <= cmd <= 0xFFFF:
                raise UnknownCommand(f"command word {cmd} is not a 16-bit value")
            return cmd
        found = CATALOG.find(cmd)
        if found is not None:
            return found.code
        text = cmd.strip()
        if text.lower().startswith("0x"):
            try:
                value = int(text, 16)
            except ValueError:
                value = -1
            if 0 <= value <= 0xFFFF:
                return value  # a word the catalog does not know: the wire allows it
        raise UnknownCommand(f"unknown command {cmd!r}")

    @staticmethod
    def reply_words(cmd: int | str | Command) -> tuple[int, ...]:
        """The words that answer ``cmd``, first reply first (several for a multi-frame reply); () if none."""
        code = ControllerClient.command_code(cmd)
        entry = CATALOG.get(code)
        if entry is not None:
            if entry.reply is not None:
                return (entry.reply, *entry.reply_more)
            if entry.name in _NO_REPLY:
                return ()
            multi = _MULTI_REPLIES.get(entry.name)
            if multi:
                words = tuple(CATALOG.code(n) for n in multi if CATALOG.by_name(n) is not None)
                if len(words) == len(multi):
                    return words
            for name in _KNOWN_REPLIES.get(entry.name, ()):
                found = CATALOG.by_name(name)
                if found is not None:
                    return (found.code,)
            # The catalog knows this word and gives it no reply (GO_HOME 0x3002, ROBOTMOVELINEAR
            # 0x4502, every RESPOND): the xx02 -> xx03 guess below would wait for an unrelated word.
            return ()
        if code & 0xFF == 0x02:  # a word the catalog lacks: INQUIRE xx02 -> RESPOND xx03
            return (code + 1,)
        return ()

    async def request(self, cmd: int | str, payload: Any = None, timeout: float = 2.0, *, validate: bool = True) -> Any:
        """Send ``cmd`` and return the decoded payload of its reply (a multi-frame reply as
        ``{"summary", "parts", "end"}``). Raises RequestTimeout, NotConnected, NoReply, PayloadError."""
        code = self.command_code(cmd)
        words = self.reply_words(code)
        if not words:
            raise NoReply(f"{CATALOG.name(code)} (0x{code:04X}) gets no reply from the controller: use send()")
        if not self.connected:
            raise NotConnected(self._not_connected_text())
        data = self._encode(code, payload, validate)
        loop = asyncio.get_running_loop()
        p = _Pending(code, words, loop.create_future())
        # Registered before writing: the reply may arrive before write() returns to us.
        self._waiters.setdefault(words[0], collections.deque()).append(p)
        # A timer on the future itself: cheaper than wait_for(), which wraps it in more futures.
        timer = loop.call_later(timeout, self._expire, p, timeout)
        try:
            self._write(code, data)
            await self._drain()
            return await p.future
        finally:
            timer.cancel()
            if not p.future.done():
                p.future.cancel()
            queue = self._waiters.get(words[0])
            if queue is not None and p in queue:
                queue.remove(p)
            for w in words[1:]:
                if self._collecting.get(w) is p:
                    del self._collecting[w]

    @staticmethod
    def _expire(p: _Pending, timeout: float) -> None:
        if p.future.done():
            return
        words, code = p.words, p.command
        got = ""
        if len(words) > 1 and p.summary is not None:
            got = f" (got {CATALOG.name(words[0])} and {len(p.parts)} parts, no {CATALOG.name(words[-1])})"
        p.future.set_exception(
            RequestTimeout(
                f"no {CATALOG.name(words[0])} reply to {CATALOG.name(code)} within {timeout:.3g} s{got}",
                command=code,
                reply=words[0],
                timeout=timeout,
                partial=got,
            )
        )

    async def send(self, cmd: int | str, payload: Any = None, *, validate: bool = True) -> None:
        """Send a command that gets no reply (jog, moves, SETs). Raises NotConnected, PayloadError."""
        code = self.command_code(cmd)
        if not self.connected:
            raise NotConnected(self._not_connected_text())
        data = self._encode(code, payload, validate)
        self._write(code, data)
        self._track_jog(code, payload)
        await self._drain()

    async def stop_all_motion(self) -> list[int]:
        """Send a jog stop for every axis that may be jogging, then ``{}`` (all axes).

        Returns the axes stopped. Never raises for a missing link: without a link there is nothing
        to send, and the controller stops a jog by itself when the jog stream stops.
        """
        axes = sorted(self.jogging)
        if not self.connected:
            log.warning("stop_all_motion: not connected (%s); axes %s rely on the controller's jog watchdog", self.detail, axes)
            return axes
        try:
            for axis in axes:
                # No model validation: a stop must never be refused on our side.
                self._write(self._jog_stop, encode_frame(self._jog_stop, {"axis": axis}))
                self.jogging.discard(axis)
            self._write(self._jog_stop, encode_frame(self._jog_stop, {}))
            self.jogging.clear()
            await self._drain()
        except NotConnected:
            log.warning("stop_all_motion: link went down while stopping %s", axes)
        return axes

    def subscribe(self, cmd: int | str | Iterable[int | str] | None, callback: FrameCallback) -> Callable[[], None]:
        """``callback(frame, payload)`` for every inbound frame of ``cmd`` (None: every frame).

        ``payload`` is the decoded JSON, or the raw bytes for data that is not JSON. Coroutine
        callbacks run as tasks. Returns an unsubscribe function.
        """
        keys = self._keys(cmd)
        for key in keys:
            self._subscribers.setdefault(key, []).append(callback)

        def unsubscribe() -> None:
            for key in keys:
                subs = self._subscribers.get(key)
                if subs and callback in subs:
                    subs.remove(callback)

        return unsubscribe

    def _keys(self, cmd: Any) -> list[int | None]:
        if cmd is None:
            return [None]
        if isinstance(cmd, (int, str, Command)):
            return [self.command_code(cmd)]
        return [self.command_code(c) for c in cmd]

    def frames(self, cmd: int | str | Iterable[int | str] | None = None, maxsize: int = 10000) -> AsyncIterator[Frame]:
        """Async iterator over inbound frames of ``cmd`` (None: all), from this call on, until close().

        Registration happens at the call, so no frame is missed between the call and the first
        ``__anext__``. A consumer that falls ``maxsize`` frames behind loses the oldest ones.
        """
        keys = self._keys(cmd)
        words = None if keys == [None] else frozenset(k for k in keys if k is not None)
        q: asyncio.Queue = asyncio.Queue(maxsize)
        entry = (words, q)
        self._queues.append(entry)
        return self._iterate(entry)

    async def _iterate(self, entry: tuple[frozenset[int] | None, asyncio.Queue]) -> AsyncIterator[Frame]:
        q = entry[1]
        try:
            if self._closing and self.state is ConnectionState.CLOSED:
                return
            while True:
                frame = await q.get()
                if frame is None:
                    return
                yield frame
        finally:
            if entry in self._queues:
                self._queues.remove(entry)


_DUMP: Any = ...


def _dump_outbound():
    """``protocol.models.dump_outbound`` when the models package provides it, else None."""
    global _DUMP
    if _DUMP is ...:
        try:
            from .models import dump_outbound
        except ImportError:
            dump_outbound = None
        _DUMP = dump_outbound
    return _DUMP

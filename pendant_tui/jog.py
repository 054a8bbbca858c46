"""Hold-to-run engine: turns key presses (the only signal a terminal gives) into held motion.

Every held motion of the pendant goes through this one engine and its one set of stop triggers:
jogging an axis, going to a point, trial-running a job, inching a weld wire. A page says what a
key holds by implementing ``hold_motion(event) -> HoldMotion | None`` on its screen; the app
feeds the motion to the engine (``key_event(..., motion=...)``). ``HoldMotion.send()`` starts or
keeps the motion alive and is re-sent every ``resend_interval`` while the key auto-repeats;
``HoldMotion.stop()`` runs on release and on every stop trigger below.

Terminals report no key release. Holding a key produces one press, an initial delay, then
auto-repeats, so "released" can only be inferred from repeats stopping. The engine (see
docs/architecture.md, "Jogging without key-release events"):

- continuous mode: the first press arms; a repeat of the same key within ``initial_window``
  starts motion (``motion.send()``); every repeat extends the deadline by
  ``repeat_timeout``; a missed deadline means released -> ``motion.stop()``. While moving the
  start command is re-sent every ``resend_interval`` from ``tick`` (the controller's watchdog
  stops the axis when that stream ends).
- inching mode: a press after quiet makes one step (one start, then stop when the key goes
  quiet); repeats of the held key make no further steps.
- anything unusual (another key, focus loss, resize, screen change, stale or bursty key
  events, disconnect, hang-up, quitting, a controller that stopped answering) stops at once and
  *latches*: jog keys are ignored until no key event arrived for ``quiet`` seconds.
- a key that stops a jog only stops: ``other_key`` returns True for it (and for every key while
  the latch is on), and the app then drops the key; its action needs a fresh press once the latch
  has cleared. One rule here for every page with held motion.

``RepeatFilter`` tells a fresh press from the auto-repeat of a key already held, for modals that
must not take a held key as an answer.

Pure logic: no Textual, no asyncio. Time is passed in (monotonic seconds) so tests use a fake
clock; the app calls ``tick(now)`` from its event loop while ``wants_tick`` is true.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Callable, Hashable


class JogState(str, Enum):
    IDLE = "idle"
    ARMED = "armed"  # first press seen, waiting for the first auto-repeat
    MOVING = "moving"  # continuous jog in progress
    INCHING = "inching"  # one inching step sent, waiting for the key to go quiet
    LATCHED = "latched"  # stopped by an unusual event, waiting for keys to go quiet


#: The longest start window (first press -> first auto-repeat) the engine accepts, seconds: a
#: terminal's initial repeat delay up to 1 s, calibrated (x 1.3 + 80 ms), still fits.
MAX_INITIAL_WINDOW = 1.5


@dataclass
class JogTiming:
    """Seconds. Defaults suit common terminals (initial delay 250-600 ms, repeat 25-50 ms)."""

    initial_window: float = 0.75  # longest wait for the first repeat after the press
    repeat_timeout: float = 0.18  # no repeat for this long while moving = released
    resend_interval: float = 0.1  # re-send the start command at least this often (<= 0.2)
    quiet: float = 0.4  # a latch clears after this long without any key event
    stale: float = 0.25  # a key event older than this when handled is stale (loop stalled)
    burst_gap: float = 0.004  # repeats closer than this are a burst (buffered input)...
    burst_count: int = 3  # ...and this many in a row stop the jog

    def validated(self) -> "JogTiming":
        """Clamp to safe ranges so a bad config cannot make the engine unsafe."""
        return JogTiming(
            initial_window=min(max(self.initial_window, 0.1), MAX_INITIAL_WINDOW),
            repeat_timeout=min(max(self.repeat_timeout, 0.04), 0.6),
            resend_interval=min(max(self.resend_interval, 0.02), 0.2),
            quiet=min(max(self.quiet, 0.1), 2.0),
            stale=min(max(self.stale, 0.05), 1.0),
            burst_gap=min(max(self.burst_gap, 0.0), 0.02),
            burst_count=min(max(int(self.burst_count), 2), 20),
        )


def timing_from_calibration(initial_delay: float, repeat_interval: float, base: JogTiming | None = None) -> JogTiming:
    """Derive timeouts from a measured key-repeat initial delay and interval (seconds)."""
    base = base or JogTiming()
    t = JogTiming(
        initial_window=initial_delay * 1.3 + 0.08,
        repeat_timeout=max(repeat_interval * 3.0, repeat_interval + 0.05),
        resend_interval=base.resend_interval,
        quiet=max(repeat_interval * 6.0, 0.3),
        stale=base.stale,
        burst_gap=min(base.burst_gap, repeat_interval / 4.0),
        burst_count=base.burst_count,
    )
    return t.validated()


@dataclass(frozen=True)
class JogKey:
    axis: int  # 1..7 robot axes, 8.. external
    direction: int  # +1 / -1


@dataclass(frozen=True, eq=False)
class HoldMotion:
    """What a held key moves. ``send()`` starts it or keeps it alive (called again every
    ``resend_interval`` while held); ``stop()`` ends it (release, or any stop trigger). Both are
    called synchronously from the engine and must not block (queue a request, never await).

    ``name`` is shown and logged ("J1 +", "go to GP0003"). ``key`` tells one hold from another
    (the same key on the same thing is one hold; default: the name). ``blocked``: the reason it
    may not move now (i18n id or text): the key is still a hold key (it stops a motion of another
    key and starts nothing), and the page shows the reason. ``inching``: one step per press.
    ``check``: asked on every store change while it moves; a reason (not None) stops it at once
    (the engine's own triggers, a lost or silent link, frozen positions, stop it anyway)."""

    name: str
    send: Callable[[], object]
    stop: Callable[[], object]
    key: Hashable = None
    blocked: str | None = None
    inching: bool = False
    check: Callable[[], str | None] | None = None

    @property
    def identity(self) -> Hashable:
        return self.name if self.key is None else self.key


class JogEngine:
    """State machine; ``send``/``stop`` are called synchronously and must not block.

    ``start``/``stop`` given to the constructor are the default motion for a bare ``JogKey``
    (``key_event(key)`` without ``motion``): ``start(axis, direction)``, ``stop(axis)``."""

    def __init__(
        self,
        start: Callable[[int, int], None],
        stop: Callable[[int | None], None],
        timing: JogTiming | None = None,
        *,
        on_change: Callable[["JogEngine"], None] | None = None,
    ) -> None:
        self._start = start
        self._stop = stop
        self.timing = (timing or JogTiming()).validated()
        self.on_change = on_change
        #: (what, name, reason): "start" when a hold starts moving, "stop" (reason: "released",
        #: "new press" or the trigger) when it stops; for the owner's log.
        self.on_hold: Callable[[str, str, str], None] | None = None
        self.state = JogState.IDLE
        self.key: Hashable | None = None  # hold armed / moving / inching (a JogKey for a jog)
        self.motion: HoldMotion | None = None  # what that hold moves
        self.inching = False  # set by the owner from the controller speed (101..103)
        self.deadline = 0.0  # ARMED: end of the initial window; MOVING/INCHING: release deadline
        self.latch_until = 0.0
        self.latch_reason = ""
        self.latch_args: dict = {}  # values for the reason's text ({"secs": "0.4"})
        self.last_stop_reason = ""  # why the last jog in motion was stopped by a trigger
        self.last_stop_args: dict = {}  # its text's values
        self.last_key_time = -1e9
        self.last_send = 0.0
        self._prev_event_time = -1e9
        self._burst = 0
        self.starts_sent = 0
        self.stops_sent = 0
        self._now = 0.0

    # -- queries -------------------------------------------------------------------------
    @property
    def moving(self) -> bool:
        return self.state in (JogState.MOVING, JogState.INCHING)

    @property
    def wants_tick(self) -> bool:
        return self.state is not JogState.IDLE

    def set_timing(self, timing: JogTiming) -> None:
        self.timing = timing.validated()

    # -- inputs --------------------------------------------------------------------------
    @property
    def motion_name(self) -> str:
        return self.motion.name if self.motion is not None and self.key is not None else ""

    def key_event(
        self,
        key: Hashable,
        now: float,
        event_time: float | None = None,
        *,
        permitted: bool = True,
        motion: HoldMotion | None = None,
    ) -> None:
        """A hold key press or auto-repeat. ``event_time``: when the terminal input was read.

        ``motion`` says what the key moves (default: a jog of ``key``, a ``JogKey``, through the
        constructor's ``start``/``stop``); ``key`` tells holds apart."""
        self._now = now
        t = self.timing
        if motion is None:
            motion = self._jog_motion(key)
        et = now if event_time is None else event_time
        if now - et > t.stale:
            self._record_key(et)
            self.trigger("stale key event", now)
            return
        gap = et - self._prev_event_time
        same = self.key == key
        self._record_key(et)
        if self.state is JogState.LATCHED:
            self.latch_until = max(self.latch_until, now + t.quiet)
            return
        if self.state is JogState.MOVING:
            if not same:
                self.trigger("another key", now)
                return
            if now > self.deadline:
                # The release deadline passed before this event was handled: it is a new press.
                self._send_stop("new press")
                self._set(JogState.IDLE)
            else:
                if gap < t.burst_gap:
                    self._burst += 1
                    if self._burst >= t.burst_count - 1:
                        self.trigger("burst of key events", now)
                        return
                else:
                    self._burst = 0
                self.deadline = now + t.repeat_timeout
                if not permitted:
                    self.trigger("jogging not permitted", now)
                return
        if self.state is JogState.INCHING:
            if same and now <= self.deadline:
                self.deadline = now + t.repeat_timeout  # still the same hold: no second step
                return
            if not same:
                self.trigger("another key", now)
                return
            self._send_stop("new press")
            self._set(JogState.IDLE)
        if not permitted:
            self.key = None
            self._set(JogState.IDLE)
            return
        if self.inching:
            self.key, self.motion = key, motion
            self._burst = 0
            self._send_start(first=True)
            self.deadline = now + max(t.repeat_timeout, t.initial_window)
            self._set(JogState.INCHING)
            return
        if self.state is JogState.ARMED and same and now <= self.deadline:
            self._burst = 0
            self.motion = motion  # what the key holds now (the page may have changed since the press)
            self._send_start(first=True)
            self.deadline = now + t.repeat_timeout
            self._set(JogState.MOVING)
            return
        # IDLE, or ARMED with another key / after the window: (re-)arm, nothing moves yet.
        self.key, self.motion = key, motion
        self._burst = 0
        self.deadline = now + t.initial_window
        self._set(JogState.ARMED)

    def other_key(self, now: float, event_time: float | None = None) -> bool:
        """Any non-jog key: stops a jog in progress (and latches); harmless when idle.

        Returns True when the key must do nothing else: it stopped (or disarmed) a jog, or the
        latch is on. Its own action then needs a fresh press after the latch has cleared."""
        self._now = now
        self._record_key(now if event_time is None else event_time)
        if self.state in (JogState.MOVING, JogState.INCHING, JogState.ARMED):
            self.trigger("another key", now)
            return True
        if self.state is JogState.LATCHED:
            self.latch_until = max(self.latch_until, now + self.timing.quiet)
            return True
        return False

    def trigger(self, reason: str, now: float, **args) -> None:
        """Stop now and latch (focus loss, resize, screen change, disconnect, hang-up...).

        ``args`` fill the reason's text (i18n ``reason.<reason>``), e.g. ``secs`` for "no answer"."""
        self._now = now
        was_moving = self.moving
        if was_moving:
            self.last_stop_reason = reason
            self.last_stop_args = dict(args)
            self._send_stop(reason)
        # Idle: nothing to stop and no hold in progress (the trigger may be the page key itself).
        if was_moving or self.state in (JogState.ARMED, JogState.LATCHED):
            self.key = None
            self.latch_reason = reason
            self.latch_args = dict(args)
            self.latch_until = max(now, self.last_key_time) + self.timing.quiet
            self._set(JogState.LATCHED)

    def stop(self, now: float) -> None:
        """Operator STOP: stop what moves; latch only while keys are still arriving."""
        self.trigger("stop key", now)

    def tick(self, now: float) -> None:
        self._now = now
        t = self.timing
        if self.state is JogState.MOVING:
            if now > self.deadline:
                self._send_stop("released")
                self.key = None
                self._set(JogState.IDLE)
            elif now - self.last_send >= t.resend_interval:
                self._send_start()
        elif self.state is JogState.INCHING:
            if now > self.deadline:
                self._send_stop("released")
                self.key = None
                self._set(JogState.IDLE)
        elif self.state is JogState.ARMED:
            if now > self.deadline:
                self.key = None
                self._set(JogState.IDLE)
        elif self.state is JogState.LATCHED:
            if now >= self.latch_until:
                self.latch_reason = ""
                self.latch_args = {}
                self._set(JogState.IDLE)

    def next_wakeup(self, now: float) -> float | None:
        """Seconds until ``tick`` has something to do (None: idle)."""
        t = self.timing
        if self.state is JogState.MOVING:
            return max(0.0, min(self.deadline, self.last_send + t.resend_interval) - now)
        if self.state in (JogState.INCHING, JogState.ARMED):
            return max(0.0, self.deadline - now)
        if self.state is JogState.LATCHED:
            return max(0.0, self.latch_until - now)
        return None

    # -- internals -----------------------------------------------------------------------
    def _record_key(self, et: float) -> None:
        self._prev_event_time = et
        self.last_key_time = max(self.last_key_time, et)

    def _jog_motion(self, key: JogKey) -> HoldMotion:
        return HoldMotion(
            f"J{key.axis} {'+' if key.direction > 0 else '-'}",
            lambda: self._start(key.axis, key.direction),
            lambda: self._stop(key.axis),
            key=key,
        )

    def _send_start(self, first: bool = False) -> None:
        assert self.key is not None and self.motion is not None
        self.last_send = self._now
        self.starts_sent += 1
        self.motion.send()
        if first and self.on_hold is not None:
            self.on_hold("start", self.motion.name, "")

    def _send_stop(self, reason: str) -> None:
        self.stops_sent += 1
        if self.motion is not None and self.key is not None:
            self.motion.stop()
            if self.on_hold is not None:
                self.on_hold("stop", self.motion.name, reason)
        else:
            self._stop(None)

    def _set(self, state: JogState) -> None:
        changed = state is not self.state
        self.state = state
        if changed and self.on_change is not None:
            self.on_change(self)


#: The one engine under the name its callers use for any held motion.
HoldEngine = JogEngine
HoldState = JogState


class RepeatFilter:
    """Fresh press or auto-repeat? Fed every key event (key name, event time) in order.

    Only the last pressed key auto-repeats, so a key other than the previous one is always a fresh
    press; the same key again is its auto-repeat when it comes within ``initial_window`` of the
    press (the first repeat) or within ``repeat_timeout`` of the previous repeat.
    """

    def __init__(self, timing: JogTiming | None = None) -> None:
        self.timing = (timing or JogTiming()).validated()
        self._key: str | None = None
        self._last = -1e9
        self._repeats = 0  # auto-repeats seen since the fresh press of ``_key``

    #: The first auto-repeat may come this late (a terminal's initial delay up to 1 s, before any
    #: calibration set ``initial_window``): a second press of the same key sooner is taken for a
    #: repeat, which only costs a deliberate double tap on a question, never a held key's answer.
    FIRST_REPEAT_MIN = 1.1

    def feed(self, key: str, event_time: float) -> bool:
        """True when this event is a fresh press."""
        t = self.timing
        limit = max(t.initial_window, self.FIRST_REPEAT_MIN) if self._repeats == 0 else t.repeat_timeout
        repeat = key == self._key and 0.0 <= event_time - self._last <= limit
        self._key, self._last = key, event_time
        self._repeats = self._repeats + 1 if repeat else 0
        return not repeat


#: Default jog key map (binding id -> key), remappable through ``[keys]`` in the config.
DEFAULT_JOG_KEYS: dict[str, str] = {}
for _axis, (_plus, _minus) in enumerate(zip("qwertyu", "asdfghj"), start=1):
    DEFAULT_JOG_KEYS[f"jog.axis{_axis}.plus"] = _plus
    DEFAULT_JOG_KEYS[f"jog.axis{_axis}.minus"] = _minus


def jog_keymap(overrides: dict[str, str] | None = None) -> dict[str, JogKey]:
    """key name -> JogKey(pair, direction), from the defaults and the config's ``[keys]`` overrides.

    ``pair`` 1..7 is a key pair, not an axis: the Jog page moves the axis of the pair's table row
    (``pendant_tui.axes.key_rows``: the robot's axes, then external axes, or E1.. after the bank
    key), so a pair with no row sends nothing."""
    ids = dict(DEFAULT_JOG_KEYS)
    for k, v in (overrides or {}).items():
        if k in ids:
            ids[k] = v
    out: dict[str, JogKey] = {}
    for binding_id, keys in ids.items():
        axis = int(binding_id[len("jog.axis") :].split(".")[0])
        direction = 1 if binding_id.endswith(".plus") else -1
        for key in keys.split(","):
            key = key.strip()
            if key:
                out[key] = JogKey(axis, direction)
    return out

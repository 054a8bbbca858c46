"""Store domains (pendant_tui/domains): a domain plugged into the core gets its words, its
connect-time queries, its polls at the rate a page asks for, a say in STOP, and the link's end,
without any line in the core. Against the real simulator over loopback."""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, field

import pytest

from pendant_helpers import received
from pendant_tui.config import Config
from pendant_tui.domains import Domain, Poll
from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig
from pendant_tui.store import Store


@dataclass
class SpeedProbeState:
    probe_speed: int | None = None  # the domain's own copy of the speed, from SPEED_RESPOND
    probe_polls: list[float] = field(default_factory=list)
    probe_synced: bool = False
    probe_lost: int = 0


class SpeedProbe(Domain):
    """A small domain: reads SPEED_RESPOND beside the core, asks the speed at sync and on its poll."""

    NAME = "probe"
    STATE = SpeedProbeState
    POLLS = {"probe": Poll(fast=0.1, background=None)}

    def __init__(self, core):
        super().__init__(core)
        self.live_runs = 0
        self.live_cancelled = 0
        self.stop_log: list[str] = []

    def handlers(self):
        from protocol.catalog import CATALOG

        return {CATALOG.code("SPEED_RESPOND"): self._speed}

    def _speed(self, p, _code, _raw):
        self.set("probe_speed", int(p["speed"]))

    async def sync(self):
        await self.ask("SPEED_INQUIRE", {"robot": self.robot})
        self.set("probe_synced", True)

    async def poll(self, kind):
        self.state.probe_polls.append(time.monotonic())
        await self.ask("SPEED_INQUIRE", {"robot": self.robot}, timeout=1.0)

    def link_lost(self):
        self.set("probe_lost", self.state.probe_lost + 1)

    def stop(self):
        self.stop_log.append("stop")
        return [("STOP_JOB_RUN", {"robot": self.robot})]

    def stopped(self):
        self.stop_log.append("stopped")

    def live_tasks(self):
        return [self._live()]

    async def _live(self):
        self.live_runs += 1
        try:
            await asyncio.sleep(3600)
        except asyncio.CancelledError:
            self.live_cancelled += 1
            raise


async def _until(cond, timeout=5.0, what="condition"):
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, what
        await asyncio.sleep(0.02)


async def test_a_domain_gets_its_words_sync_polls_stop_and_link_loss(tmp_path):
    trace = tmp_path / "trace.jsonl"
    sim = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, trace=str(trace)))
    host, port = await asyncio.to_thread(sim.start)
    store = Store(host, port, Config(), label="simulator", domains=(SpeedProbe,))
    changes: list[set[str]] = []
    store.subscribe(changes.append)
    try:
        await store.start()
        await _until(lambda: store.state.live, what="live")
        probe = store.probe
        assert probe.state.probe_synced and probe.state.probe_speed == 10
        assert store.state.speed == 10, "the motion domain still handles the word the probe also reads"
        assert store.state.probe_speed == 10, "store.state shows a page domain's fields too"
        await _until(lambda: probe.live_runs == 1, what="the domain's live task runs once the link is up")
        assert any("probe_speed" in c for c in changes), "listeners hear the domain's fields"
        # No page wants the kind: no background rate, no poll.
        await asyncio.sleep(0.4)
        assert probe.state.probe_polls == []
        owner = object()
        store.want("probe", owner)
        await asyncio.sleep(1.0)
        n = len(probe.state.probe_polls)
        assert 7 <= n <= 12, f"polled at the fast rate while wanted: {n} in 1 s"
        store.unwant("probe", owner)
        await asyncio.sleep(0.3)
        n = len(probe.state.probe_polls)
        await asyncio.sleep(0.4)
        assert len(probe.state.probe_polls) == n, "unwanted: polls stop"
        # A pushed change reaches the domain.
        store.set_speed(30)
        await _until(lambda: probe.state.probe_speed == 30, what="pushed speed in the domain")
        # STOP asks every domain what to stop.
        t0 = time.time()
        store.stop_all()
        assert probe.stop_log == ["stop", "stopped"], "stopped() after the stop words went out"
        await _until(lambda: received(trace, "STOP_JOB_RUN", since=t0), what="the domain's stop word sent")
        # The link drops: the domain hears it.
        await asyncio.to_thread(sim.stop)
        await _until(lambda: probe.state.probe_lost >= 1, what="link_lost")
        await _until(lambda: probe.live_cancelled == 1, what="the live task is cancelled with the link")
    finally:
        await store.close()
        await asyncio.to_thread(sim.stop)


def test_domain_names_fields_and_poll_kinds_must_not_clash():
    @dataclass
    class Clash:
        servo: int = 0  # the core's field

    class Bad(Domain):
        NAME = "bad"
        STATE = Clash

    with pytest.raises(ValueError, match="servo"):
        Store("127.0.0.1", 1, Config(), domains=(Bad,))

    class Taken(Domain):
        NAME = "state"  # store.state exists

    with pytest.raises(ValueError, match="taken"):
        Store("127.0.0.1", 1, Config(), domains=(Taken,))

    class SamePoll(Domain):
        NAME = "samepoll"
        POLLS = {"positions": Poll(0.1)}

    with pytest.raises(ValueError, match="positions"):
        Store("127.0.0.1", 1, Config(), domains=(SamePoll,))


def test_store_state_is_a_read_only_view_over_the_link_and_every_domain():
    from pendant_tui.domains.messages import MessagesDomain
    from pendant_tui.domains.motion import MotionDomain

    store = Store("127.0.0.1", 1, Config(), domains=(SpeedProbe,))
    assert [d.NAME for d in store.domains] == ["motion", "messages", "probe"], "the core domains always, first"
    assert isinstance(store.motion, MotionDomain) and isinstance(store.messages, MessagesDomain)
    s = store.state
    # the link's fields and properties, the motion domain's, the messages domain's, a page domain's
    assert (s.target, s.stale, s.live, s.connected) == ("127.0.0.1:1", True, False, False)
    assert (s.servo, s.robot, s.inching, s.positions) == (None, 1, False, {})
    assert (s.alarms, s.teach_box_plugged, s.probe_speed) == ([], None, None)
    assert {"conn", "servo", "alarms", "probe_speed", "inching", "live"} <= set(s.names())
    with pytest.raises(AttributeError, match="read-only"):
        s.servo = 3
    with pytest.raises(AttributeError, match="no field"):
        s.no_such_field
    store.motion.set("speed", 105)  # through the owner: the view and its properties follow
    assert s.speed == 105 and s.inching
    store.probe.state = SpeedProbeState(probe_speed=7)  # a domain may replace its state object
    assert s.probe_speed == 7
    # the store's own intents delegate to the domain (pages written before the split)
    assert store.jog(1, 1) is False and store.reset_faults() is False  # not connected: nothing sent
    assert store.expected("servo") is None and store.jog_block_reason() == "why.disconnected"


def test_store_messages_reads_as_the_message_list():
    from protocol.catalog import CATALOG

    store = Store("127.0.0.1", 1, Config(), domains=())
    heard, changes = [], []
    store.on_message(heard.append)
    store.subscribe(changes.append)
    assert len(store.messages) == 0 and list(store.messages) == []
    store.messages.add("warning", "oil low", CATALOG.code("WARING_CODE"), {"code": 2102, "robot": 1}, 2102)
    store.messages.add("error", "collision", CATALOG.code("ERROR_CODE"), {"code": 3001}, 3001)
    store._flush()
    assert len(store.messages) == 2 and store.messages[-1].text == "collision"
    assert [m.severity for m in store.messages] == ["warning", "error"]
    assert store.messages[0].robot == 1 and store.messages[0].source == "WARING_CODE"
    assert store.state.alarms == [store.messages[-1]], "an error is an alarm, a warning is not"
    assert heard == store.messages.log and {"messages", "alarms"} <= changes[-1]


async def test_sent_waits_until_the_queued_commands_are_written(tmp_path):
    """``store.sent()``: the barrier a request written directly waits on, so it cannot overtake the
    commands queued before it (the editor's edit words before its read-back)."""
    trace = tmp_path / "trace.jsonl"
    sim = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, trace=str(trace)))
    host, port = await asyncio.to_thread(sim.start)
    store = Store(host, port, Config(), label="simulator")
    try:
        assert await store.sent() is False  # no link yet: nothing can be written
        await store.start()
        await _until(lambda: store.state.live, what="live")
        written: list[float] = []
        send_now = store._send_now

        async def recording(name, payload):
            ok = await send_now(name, payload)
            written.append(time.monotonic())
            return ok

        store._send_now = recording
        for speed in (11, 12, 13, 14, 15):
            store.set_speed(speed)
        assert await store.sent() is True
        done = time.monotonic()
        assert len(written) == 5 and max(written) <= done, "every queued command written before sent() returned"
        await _until(lambda: store.state.speed == 15, what="the last one reached the simulator")
    finally:
        await store.close()
        await asyncio.to_thread(sim.stop)

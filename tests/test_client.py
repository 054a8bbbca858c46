"""ControllerClient against a small real asyncio TCP server written here (not the simulator)."""

from __future__ import annotations

import asyncio
import json
import socket
import time

import pytest

from protocol import (
    CATALOG,
    ConnectError,
    ConnectionState,
    ControllerClient,
    Frame,
    FrameDecoder,
    LinkLost,
    NoReply,
    NotConnected,
    ProtocolError,
    RequestTimeout,
    encode_frame,
)

C = CATALOG.code
HB, HB_ECHO = C("HEARTBEAT_RECV"), C("HEARTBEAT_SEND")
SERVO_Q, SERVO_R, SERVO_SET = C("SERVO_STATUS_INQUIRE"), C("SERVO_STATUS_RESPOND"), C("SERVO_STATUS_SET")
JOG_MOVE, JOG_STOP = C("JOG_OPERATION_MOVE"), C("JOG_OPERATION_STOP")
LIST_Q, LIST_SUM, LIST_PART, LIST_END = (
    C("JOBFILE_LIST_INQUIRE"),
    C("JOBFILE_SUM_RESPOND"),
    C("JOBFILE_LIST_RESPOND"),
    C("JOBFILE_LIST_FINISH"),
)
RAW = C("VERSIONNUM_RESPOND")  # any word may carry data that is not JSON
VERSION_Q, VERSION_R = C("VERSIONNUM_INQUIRE"), C("VERSIONNUM_RESPOND")


class FakeController:
    """A minimal RTL-22.07 controller: answers the version query (the client's generation probe),
    echoes heartbeats, answers through ``handlers``, records what it got."""

    def __init__(self, echo: str = "same"):
        self.echo = echo  # "same", "string", "float", "wrong" or "none"
        self.handlers: dict[int, object] = {}
        self.received: asyncio.Queue[Frame] = asyncio.Queue()
        self.log: list[Frame] = []
        self.writers: list[asyncio.StreamWriter] = []
        self.connections = 0
        self.server: asyncio.AbstractServer | None = None
        self.port = 0

    async def start(self) -> "FakeController":
        self.server = await asyncio.start_server(self._serve, "127.0.0.1", 0)
        self.port = self.server.sockets[0].getsockname()[1]
        return self

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.connections += 1
        self.writers.append(writer)
        decoder = FrameDecoder()
        try:
            while data := await reader.read(65536):
                for frame in decoder.feed(data):
                    self.log.append(frame)
                    self.received.put_nowait(frame)
                    if frame.command == HB and self.echo != "none":
                        t = frame.json()["time"] + (1 if self.echo == "wrong" else 0)
                        if self.echo == "string":  # types drift on real controllers
                            t = str(t)
                        elif self.echo == "float":
                            t = float(t)
                        writer.write(encode_frame(HB_ECHO, {"time": t}))
                    handler = self.handlers.get(frame.command)
                    if handler is None and frame.command == VERSION_Q:
                        writer.write(encode_frame(VERSION_R, {"version": "fake 1.0", "rtlVersion": "22.07.05"}))
                    if handler is not None:
                        for code, payload in handler(frame):
                            writer.write(encode_frame(code, payload, max_len=65535))
        except (ConnectionError, asyncio.CancelledError):
            pass
        finally:
            if writer in self.writers:
                self.writers.remove(writer)
            writer.close()

    def push(self, code: int, payload) -> None:
        for w in self.writers:
            w.write(encode_frame(code, payload, max_len=65535))

    def push_raw(self, data: bytes) -> None:
        for w in self.writers:
            w.write(data)

    def drop_all(self) -> None:
        for w in list(self.writers):
            w.close()

    async def next(self, code: int | None = None, timeout: float = 2.0) -> Frame:
        """The next received frame (of ``code``; heartbeats and the probe skipped unless asked for)."""
        deadline = time.monotonic() + timeout
        while True:
            frame = await asyncio.wait_for(self.received.get(), max(0.01, deadline - time.monotonic()))
            if code is None and frame.command not in (HB, VERSION_Q) or frame.command == code:
                return frame

    def after_probe(self) -> list[Frame]:
        """What the client sent after its generation probe (the version query), heartbeats included."""
        return [f for f in self.log if f.command != VERSION_Q]

    def received_codes(self) -> list[int]:
        """Words received after the probe, heartbeats left out."""
        return [f.command for f in self.after_probe() if f.command != HB]

    async def stop(self) -> None:
        self.drop_all()
        self.server.close()
        await self.server.wait_closed()


@pytest.fixture
async def ctl():
    server = await FakeController().start()
    yield server
    await server.stop()


@pytest.fixture
async def client():
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False)
    yield c
    await c.close()


async def wait_for(predicate, timeout: float = 2.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached in time")
        await asyncio.sleep(0.005)


def servo_handler():
    count = {"n": 0}

    def answer(frame: Frame):
        n = count["n"]
        count["n"] += 1
        yield SERVO_R, {"robot": frame.json()["robot"], "status": n}

    return answer


# ---------------------------------------------------------------- heartbeat


@pytest.mark.parametrize("echo", ["same", "string", "float"])
async def test_heartbeat_sent_when_idle_and_echo_checked(ctl, echo):
    ctl.echo = echo
    c = ControllerClient(heartbeat_interval=0.1, link_timeout=2.0, reconnect=False)
    await c.connect("127.0.0.1", ctl.port)
    try:
        hb = await ctl.next(HB, timeout=1.0)
        now_ms = time.time() * 1000
        assert abs(hb.json()["time"] - now_ms) < 5000
        assert set(hb.json()) == {"time"}
        await wait_for(lambda: c.heartbeats_echoed >= 2)
        assert c.heartbeat_mismatches == 0
        assert c.heartbeat_rtt is not None and c.heartbeat_rtt < 1.0
        assert c.state is ConnectionState.CONNECTED
    finally:
        await c.close()


async def test_no_heartbeat_while_traffic_flows(ctl):
    ctl.handlers[SERVO_Q] = servo_handler()
    c = ControllerClient(heartbeat_interval=0.15, link_timeout=None, reconnect=False)
    await c.connect("127.0.0.1", ctl.port)
    try:
        await c.request(SERVO_Q, {"robot": 1})  # the first one loads the payload models (a stall of ~0.2 s)
        start = len(ctl.log)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.4:
            await c.request(SERVO_Q, {"robot": 1})
            await asyncio.sleep(0.03)
        assert HB not in [f.command for f in ctl.log[start:]]
        await ctl.next(HB, timeout=1.0)  # once idle, it comes
    finally:
        await c.close()


async def test_wrong_heartbeat_echo_counts_and_link_is_lost(ctl):
    ctl.echo = "wrong"
    events = []
    c = ControllerClient(heartbeat_interval=0.05, link_timeout=0.4, reconnect=False)
    c.on_state_change(lambda state, detail: events.append((state, detail)))
    await c.connect("127.0.0.1", ctl.port)
    try:
        await wait_for(lambda: c.state is ConnectionState.LOST, 2.0)
        assert c.heartbeat_mismatches >= 1
        assert c.heartbeats_echoed == 0
        assert events[-1] == (ConnectionState.LOST, "no heartbeat echo for 0.4 s")
    finally:
        await c.close()


async def test_own_heartbeat_request_is_not_a_mismatch(ctl, client, caplog):
    # Regression: `pendant send HOST HEARTBEAT_RECV '{"time": 5}'` printed "heartbeat echo ...
    # matches no heartbeat sent": the echo answers the caller's request, the client sent none itself
    await client.connect("127.0.0.1", ctl.port)
    assert await client.request("HEARTBEAT_RECV", {"time": 5}) == {"time": 5}
    assert client.heartbeat_mismatches == 0
    assert "matches no heartbeat" not in caplog.text
    ctl.push(HB_ECHO, {"time": 6})  # unasked: still counted
    await wait_for(lambda: client.heartbeat_mismatches == 1)


async def test_link_lost_after_silence(ctl):
    ctl.echo = "none"
    events = []
    c = ControllerClient(heartbeat_interval=None, link_timeout=0.3, reconnect=False)
    c.on_state_change(lambda state, detail: events.append((state, detail)))
    await c.connect("127.0.0.1", ctl.port)
    t0 = time.monotonic()
    try:
        await wait_for(lambda: c.state is ConnectionState.LOST, 2.0)
        assert 0.25 <= time.monotonic() - t0 < 1.5
        assert events[-1] == (ConnectionState.LOST, "no frame from the controller for 0.3 s")
        with pytest.raises(NotConnected, match="lost"):
            await c.send(SERVO_Q, {"robot": 1})
    finally:
        await c.close()


async def test_inbound_frames_keep_the_link_alive(ctl):
    ctl.echo = "none"
    c = ControllerClient(heartbeat_interval=None, link_timeout=0.3, reconnect=False)
    await c.connect("127.0.0.1", ctl.port)
    try:
        for _ in range(8):  # 0.6 s of pushes every 75 ms
            ctl.push(SERVO_R, {"robot": 1, "status": 1})
            await asyncio.sleep(0.075)
        assert c.state is ConnectionState.CONNECTED
    finally:
        await c.close()


# ---------------------------------------------------------------- requests


async def test_request_returns_reply_payload(ctl, client):
    ctl.handlers[SERVO_Q] = servo_handler()
    await client.connect("127.0.0.1", ctl.port)
    assert await client.request("SERVO_STATUS_INQUIRE", {"robot": 1}) == {"robot": 1, "status": 0}
    assert (await ctl.next()).json() == {"robot": 1}


async def test_request_timeout(ctl, client):
    await client.connect("127.0.0.1", ctl.port)
    t0 = time.monotonic()
    with pytest.raises(RequestTimeout, match="no SERVO_STATUS_RESPOND reply to SERVO_STATUS_INQUIRE within 0.2 s"):
        await client.request(SERVO_Q, {"robot": 1}, timeout=0.2)
    assert time.monotonic() - t0 < 1.0
    # A late reply is a push now, not an answer to a later request of another word.
    assert not client._waiters.get(SERVO_R)


async def test_concurrent_same_word_requests_answered_in_order(ctl, client):
    ctl.handlers[SERVO_Q] = servo_handler()
    await client.connect("127.0.0.1", ctl.port)
    results = await asyncio.gather(*(client.request(SERVO_Q, {"robot": 1}) for _ in range(6)))
    assert [r["status"] for r in results] == [0, 1, 2, 3, 4, 5]


async def test_multi_frame_list_reply(ctl, client):
    def answer(frame):
        yield LIST_SUM, {"absolutepath": ["/job/R1/"], "jobfilenum": [12]}
        yield LIST_PART, {"robot": 1, "listnum": 10, "jobfilelist": [{"name": f"J{i}.JBR", "MD5": "x"} for i in range(10)]}
        yield LIST_PART, {"robot": 1, "listnum": 2, "jobfilelist": [{"name": "K.JBR", "MD5": "y"}, {"name": "L.JBR", "MD5": "z"}]}
        yield LIST_END, None

    ctl.handlers[LIST_Q] = answer
    await client.connect("127.0.0.1", ctl.port)
    result = await client.request("JOBFILE_LIST_INQUIRE")
    assert result["summary"] == {"absolutepath": ["/job/R1/"], "jobfilenum": [12]}
    assert [p["listnum"] for p in result["parts"]] == [10, 2]
    assert result["end"] is None
    # A list push that nobody asked for still reaches subscribers, not a stale collector.
    got = []
    client.subscribe(LIST_PART, lambda f, p: got.append(p))
    ctl.push(LIST_PART, {"robot": 2, "listnum": 0, "jobfilelist": []})
    await wait_for(lambda: got)
    assert got == [{"robot": 2, "listnum": 0, "jobfilelist": []}]


async def test_request_for_command_without_reply_says_use_send(client):
    with pytest.raises(NoReply, match="use send"):
        await client.request("JOG_OPERATION_STOP", {"axis": 1})


def test_xx02_words_without_a_reply_wait_for_nothing():
    # Regression: GO_HOME (0x3002) and ROBOTMOVELINEAR (0x4502) end in 02 but get no reply; the
    # xx02 -> xx03 guess made `pendant send` wait for GO_POSITION / ROBOTMOVECIRULAR and time out.
    for name in ("GO_HOME", "ROBOTMOVELINEAR", "FAULT_RESET_RESPOND", "RUNJOB_NOFILE", "CRAFT_JUMP_LINE_NUM"):
        assert ControllerClient.reply_words(name) == (), name
    for c in CATALOG:  # whatever the client waits for is an answer, never another request
        for word in ControllerClient.reply_words(c.code):
            assert CATALOG.get(word).kind in ("respond", "push"), (c, word)
    assert ControllerClient.reply_words("SERVO_STATUS_INQUIRE") == (SERVO_R,)
    assert ControllerClient.reply_words(0x7F02) == (0x7F03,)  # a word the catalog lacks: the usual rule


async def test_unknown_command_name(client):
    with pytest.raises(ProtocolError, match="unknown command 'NO_SUCH'"):
        await client.send("NO_SUCH")


async def test_invalid_payload_names_field_and_sends_nothing(ctl, client):
    await client.connect("127.0.0.1", ctl.port)
    with pytest.raises(ProtocolError, match="status"):
        await client.send("SERVO_STATUS_SET", {"robot": 1, "status": "fast"})
    with pytest.raises(ProtocolError, match="over the 2000-byte limit"):
        await client.send("CONFIG_FILE_INQUIRY", "x" * 2001)
    await client.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    first = await ctl.next()
    assert first.command == SERVO_SET and first.json() == {"robot": 1, "status": 1}
    assert ctl.received_codes() == [SERVO_SET]


async def test_send_and_request_while_disconnected_fail_at_once(ctl):
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False)
    t0 = time.monotonic()
    with pytest.raises(NotConnected, match="not connected"):
        await c.send(SERVO_SET, {"robot": 1, "status": 1})
    with pytest.raises(NotConnected):
        await c.request(SERVO_Q, {"robot": 1})
    await c.connect("127.0.0.1", ctl.port)
    await c.close()
    with pytest.raises(NotConnected, match="closed by client"):
        await c.send(SERVO_SET, {"robot": 1, "status": 1})
    assert time.monotonic() - t0 < 1.0


async def test_connect_refused_is_a_clear_connect_error():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    c = ControllerClient(reconnect=False)
    with pytest.raises(ConnectError, match=f"cannot connect to 127.0.0.1:{port}: connection refused"):
        await c.connect("127.0.0.1", port, timeout=1.0)
    assert isinstance(ConnectError("x"), OSError)
    assert c.state is ConnectionState.CLOSED


async def test_pending_request_fails_when_link_drops(ctl, client):
    await client.connect("127.0.0.1", ctl.port)
    task = asyncio.create_task(client.request(SERVO_Q, {"robot": 1}, timeout=5.0))
    await ctl.next()
    ctl.drop_all()
    with pytest.raises(LinkLost, match="connection closed by controller"):
        await asyncio.wait_for(task, 2.0)


async def test_close_fails_pending_and_ends_iterators(ctl, client):
    await client.connect("127.0.0.1", ctl.port)
    stream = client.frames()
    req = asyncio.create_task(client.request(SERVO_Q, {"robot": 1}, timeout=5.0))

    async def drain():
        return [f async for f in stream]

    consumer = asyncio.create_task(drain())
    await ctl.next()
    await client.close()
    with pytest.raises(NotConnected):
        await req
    assert await asyncio.wait_for(consumer, 1.0) == []
    assert client.state is ConnectionState.CLOSED


# ------------------------------------------------------------- pushes


async def test_push_reaches_callback_and_async_iterator(ctl, client):
    await client.connect("127.0.0.1", ctl.port)
    by_word, every = [], []
    client.subscribe("SERVO_STATUS_RESPOND", lambda frame, payload: by_word.append(payload))
    unsubscribe_all = client.subscribe(None, lambda frame, payload: every.append(frame.command))
    stream = client.frames(SERVO_R)
    ctl.push(C("OPERATION_MODE_RESPOND"), {"robot": 1, "mode": 0})
    ctl.push(SERVO_R, {"robot": 1, "status": 3})
    frame = await asyncio.wait_for(stream.__anext__(), 2.0)
    assert frame.command == SERVO_R and frame.json() == {"robot": 1, "status": 3}
    await wait_for(lambda: len(every) == 2)
    assert by_word == [{"robot": 1, "status": 3}]
    assert every == [C("OPERATION_MODE_RESPOND"), SERVO_R]
    unsubscribe_all()
    ctl.push(SERVO_R, {"robot": 1, "status": 1})
    await wait_for(lambda: len(by_word) == 2)
    assert len(every) == 2
    await stream.aclose()


async def test_async_callback_and_reply_reaches_subscribers(ctl, client):
    ctl.handlers[SERVO_Q] = servo_handler()
    await client.connect("127.0.0.1", ctl.port)
    seen = []

    async def on_servo(frame, payload):
        seen.append(payload["status"])

    client.subscribe(SERVO_R, on_servo)
    assert (await client.request(SERVO_Q, {"robot": 1}))["status"] == 0
    await wait_for(lambda: seen == [0])


async def test_bad_bytes_never_kill_the_link(ctl, client):
    await client.connect("127.0.0.1", ctl.port)
    got = []
    client.subscribe(None, lambda frame, payload: got.append((frame.command, payload)))
    bad_crc = bytearray(encode_frame(SERVO_R, {"robot": 1, "status": 2}))
    bad_crc[-1] ^= 0xFF
    false_head = b"\x4e\x66\xff\xff\x20\x03"
    raw = encode_frame(RAW, b"\x00\xff\x10binary")
    ctl.push_raw(b"garbage\x4e" + bytes(bad_crc) + false_head + encode_frame(SERVO_R, {"robot": 1, "status": 1}) + raw)
    ctl.push(SERVO_R, {"status": "not json?"})
    await wait_for(lambda: len(got) == 3)
    assert got[0] == (SERVO_R, {"robot": 1, "status": 1})
    assert got[1][1] == b"\x00\xff\x10binary"  # not JSON: handed over as bytes
    assert client.connected
    assert client.decoder.stats.bad_crc == 1


# ------------------------------------------------------------- reconnect


async def test_reconnect_after_server_drops(ctl):
    events = []
    hooks = []
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=True, backoff=(0.05, 0.2))
    c.on_state_change(lambda state, detail: events.append((state, detail)))

    async def on_connect(client):
        hooks.append(await client.request(SERVO_Q, {"robot": 1}))

    ctl.handlers[SERVO_Q] = servo_handler()
    c.on_connect = on_connect
    await c.connect("127.0.0.1", ctl.port)
    try:
        assert hooks == [{"robot": 1, "status": 0}]  # connect() returns after the hook
        await wait_for(lambda: ctl.writers)
        ctl.drop_all()
        await wait_for(lambda: len(hooks) == 2, 3.0)
        states = [s for s, _ in events]
        assert states == [
            ConnectionState.CONNECTING,
            ConnectionState.PROBING,  # every new connection settles the generation first
            ConnectionState.CONNECTED,
            ConnectionState.LOST,
            ConnectionState.RECONNECTING,
            ConnectionState.PROBING,
            ConnectionState.CONNECTED,
        ]
        assert events[3][1] == "connection closed by controller"
        assert "attempt 1" in events[4][1]
        assert ctl.connections == 2
        assert await c.request(SERVO_Q, {"robot": 1}) == {"robot": 1, "status": 2}
    finally:
        await c.close()
    assert events[-1] == (ConnectionState.CLOSED, "closed by client")


async def test_reconnect_backs_off_while_controller_is_down():
    server = await FakeController().start()
    port = server.port
    events = []
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=True, backoff=(0.05, 0.1))
    c.on_state_change(lambda state, detail: events.append((state, detail)))
    await c.connect("127.0.0.1", port)
    await server.stop()  # listener and connection gone
    await wait_for(lambda: sum(s is ConnectionState.RECONNECTING for s, _ in events) >= 3, 3.0)
    assert "connection refused" in events[-1][1]
    with pytest.raises(NotConnected, match="reconnecting"):
        await c.send(SERVO_Q, {"robot": 1})
    # The controller comes back on the same port.
    server2 = FakeController()
    server2.server = await asyncio.start_server(server2._serve, "127.0.0.1", port)
    try:
        await wait_for(lambda: c.connected, 3.0)
    finally:
        await c.close()
        await server2.stop()


# ------------------------------------------------------------- motion


async def test_stop_all_motion_sends_stop_per_jogged_axis(ctl, client):
    await client.connect("127.0.0.1", ctl.port)
    await client.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    await client.send("JOG_OPERATION_MOVE", {"axis": 3, "direction": -1})
    await client.send("JOG_OPERATION_MOVE", {"axis": 8, "direction": 1})
    await client.send("JOG_OPERATION_STOP", {"axis": 1})
    assert client.jogging == {3, 8}
    assert await client.stop_all_motion() == [3, 8]
    await wait_for(lambda: len(ctl.received_codes()) == 7)
    stops = [f.json() for f in ctl.log if f.command == JOG_STOP]
    assert stops == [{"axis": 1}, {"axis": 3}, {"axis": 8}, {}]
    assert client.jogging == set()


async def test_close_stops_a_running_jog(ctl):
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False)
    await c.connect("127.0.0.1", ctl.port)
    await c.send(JOG_MOVE, {"axis": 2, "direction": 1})
    await c.close()
    await wait_for(lambda: len(ctl.received_codes()) == 3)
    assert [(f.command, f.json()) for f in ctl.after_probe()] == [
        (JOG_MOVE, {"axis": 2, "direction": 1}),
        (JOG_STOP, {"axis": 2}),
        (JOG_STOP, {}),
    ]


async def test_stop_all_motion_without_link_does_not_raise(client):
    assert await client.stop_all_motion() == []


# ------------------------------------------------------------- trace


async def test_trace_file_contents(ctl, tmp_path):
    ctl.handlers[SERVO_Q] = servo_handler()
    path = tmp_path / "trace.jsonl"
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False, trace=path)
    await c.connect("127.0.0.1", ctl.port)
    t0 = time.time()
    await c.request(SERVO_Q, {"robot": 1})
    ctl.push_raw(encode_frame(RAW, b"\x01\x02"))
    await wait_for(lambda: c.frames_received == 3)
    await c.close()
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    assert [(r["dir"], r["cmd"], r["name"]) for r in lines[:2]] == [
        ("tx", VERSION_Q, "VERSIONNUM_INQUIRE"),  # the generation probe comes first
        ("rx", VERSION_R, "VERSIONNUM_RESPOND"),
    ]
    lines = lines[2:]
    assert [(r["dir"], r["cmd"], r["name"]) for r in lines] == [
        ("tx", SERVO_Q, "SERVO_STATUS_INQUIRE"),
        ("rx", SERVO_R, "SERVO_STATUS_RESPOND"),
        ("rx", RAW, "VERSIONNUM_RESPOND"),
    ]
    assert lines[0]["payload"] == {"robot": 1} and "hex" not in lines[0]
    assert lines[1]["payload"] == {"robot": 1, "status": 0}
    assert lines[2]["payload"] is None and lines[2]["hex"] == "0102"
    assert all(isinstance(r["t"], float) and t0 - 1 < r["t"] < time.time() + 1 for r in lines)


async def test_cancelled_connect_leaves_the_client_reusable(ctl):
    # A listener that never accepts within the connect: a full backlog is hard to make portably,
    # so cancel the connect from outside right away instead.
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False)
    task = asyncio.create_task(c.connect("127.0.0.1", ctl.port))
    await asyncio.sleep(0)
    task.cancel()
    with pytest.raises(asyncio.CancelledError):
        await task
    assert c.state is ConnectionState.CLOSED
    await c.connect("127.0.0.1", ctl.port)
    assert c.connected
    await c.close()


async def test_controller_that_hangs_up_is_reported_and_not_hammered():
    """A busy controller accepts, says why in an ERROR_CODE push, and closes (one pendant at a time)."""
    accepted = []
    serving: list[asyncio.StreamWriter] = []

    async def handle(reader, writer):
        accepted.append(time.monotonic())
        if len(accepted) == 1:  # the first pendant gets in (it answers the probe) ...
            serving.append(writer)
            decoder = FrameDecoder()
            while data := await reader.read(65536):
                for f in decoder.feed(data):
                    if f.command == VERSION_Q:
                        writer.write(encode_frame(VERSION_R, {"version": "fake 1.0"}))
            return
        # ... later ones find it busy
        writer.write(encode_frame(C("ERROR_CODE"), {"code": 1001, "data": "controller busy", "kind": 2, "robot": 1}))
        await writer.drain()
        writer.close()

    server = await asyncio.start_server(handle, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    events = []
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=True, backoff=(0.1, 0.8))
    c.on_state_change(lambda state, detail: events.append((state, detail)))
    try:
        await c.connect("127.0.0.1", port)
        serving[0].close()  # the link drops; from now on the controller is busy
        await wait_for(lambda: len(accepted) >= 5, 4.0)
        retries = [d for s, d in events if s is ConnectionState.RECONNECTING]
        assert "connection closed by controller (controller said: controller busy), before it answered" in retries[-1]
        # Each short-lived link doubles the wait instead of starting again at the minimum.
        gaps = [b - a for a, b in zip(accepted[1:], accepted[2:])]
        assert gaps[1] > gaps[0] * 1.5 and gaps[2] > gaps[1] * 1.5
        # A first connect to the busy controller fails at once, saying why (and sends nothing but the probe).
        other = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False)
        with pytest.raises(ConnectError, match="controller busy"):
            await other.connect("127.0.0.1", port)
        assert other.state is ConnectionState.CLOSED and other.frames_sent == 1
    finally:
        await c.close()
        server.close()
        await server.wait_closed()

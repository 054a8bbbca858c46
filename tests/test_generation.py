"""The protocol generation guard: a controller that does not speak RTL-22.07 gets nothing but the
version queries, from the client, the pendant app and the command-line tools.

Against the real simulator (its ``--generation 24.03`` mode answers 0x1010 and 0x1200 and rejects
every other word with the 0x1110 push, as such a controller does) and small in-test servers for the
cases the simulator does not play (silence, a controller that rejects both version words).
"""

from __future__ import annotations

import asyncio
import os
import re
import subprocess
import sys
import time

import pytest

from pendant_helpers import make_app, read_trace, screen_text, text_with, until_live, wait_for
from protocol import CATALOG, ConnectionState, ControllerClient, FrameDecoder, NoAnswer, NotConnected, WrongGeneration, encode_frame
from protocol.generation import (
    GEN_2207,
    GEN_2403,
    GEN_NONE,
    GEN_OTHER,
    RTL2403,
    Probe,
    named_generation,
    rejected_word,
    verdict_from_2207_version,
    verdict_from_2403_version,
)
from pendant_tui.simulator.rtl2403 import no_such_command
from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig, Simulator

C = CATALOG.code
VERSION_Q, VERSION_R = C("VERSIONNUM_INQUIRE"), C("VERSIONNUM_RESPOND")
V2403_Q, V2403_R = RTL2403.code("SYSTEM_VERSION_INQUIRE"), RTL2403.code("SYSTEM_VERSION_RESPOND")
REJECT = RTL2403.code("ERROR_PUSH")
PROBE = [VERSION_Q, V2403_Q]
HOST = "127.0.0.1"
ENV = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "200"}


def sim_config(tmp_path, generation: str = "24.03", **kw) -> SimConfig:
    return SimConfig(port=0, file_port=0, control_port=None, state_dir=str(tmp_path / "sim"),
                     trace=str(tmp_path / "trace.jsonl"), generation=generation, **kw)


def rx_words(tmp_path, name: str = "trace.jsonl") -> list[int]:
    """Every word the simulator received, in order."""
    return [r["cmd"] for r in read_trace(tmp_path / name) if r["dir"] == "rx"]


# ------------------------------------------------------------------------------------------ the rules


def test_version_texts_name_their_generation():
    assert named_generation("24.03.16") == "24.03"
    assert named_generation("RTL-22.07.05") == "22.07"
    assert named_generation("22.08.0") == "22.08"
    assert named_generation("", "C1102-rtl-24.03-6.0.9-20250408") == "24.03"
    assert named_generation("", "v1.0-rc1-67-gf34dae7") is None  # a build string names nothing
    assert named_generation("dev6.5.9") is None


def test_a_2207_version_answer_means_2207_unless_it_names_a_later_generation():
    assert verdict_from_2207_version({"version": "v1.0-rc1-67-gf34dae7", "rtlVersion": "22.08.0"}).ok
    assert verdict_from_2207_version({"version": "pendant-sim 0.1"}).ok  # no rtlVersion: the word itself is 22.07
    assert verdict_from_2207_version({"rtlVersion": "21.10.2"}).ok
    later = verdict_from_2207_version({"version": "x", "rtlVersion": "24.03.16"})
    assert later.generation == GEN_2403 and not later.ok
    assert verdict_from_2207_version({"rtlVersion": "25.01.1"}).generation == GEN_OTHER


def test_a_2403_version_answer_is_never_2207():
    v = verdict_from_2403_version({"rtlVersion": "24.03.16", "version": "v1.0"})
    assert v.generation == GEN_2403 and v.version_text == "24.03.16 (v1.0)"
    assert verdict_from_2403_version({"rtlVersion": "dev6.5.9"}).generation == GEN_2403  # the dev line keeps 24.03 numbering
    assert verdict_from_2403_version({"rtlVersion": "25.06.1"}).generation == GEN_OTHER
    assert verdict_from_2403_version({"rtlVersion": "22.07.05"}).generation == GEN_OTHER


def test_the_rejected_word_is_read_from_the_no_such_command_push():
    assert rejected_word(no_such_command(VERSION_Q)) == VERSION_Q
    assert rejected_word({"code": 28680, "data": "指令[0x5743]不存在", "kind": 2}) == 0x5743  # text only
    assert rejected_word({"code": 1001, "data": "指令[0x5743]不存在"}) is None  # another error


def test_probe_order_22_07_word_first_then_the_24_03_word():
    p = Probe(step=1.0)
    assert [w for w, _ in p.start(0.0)] == [VERSION_Q]
    assert p.feed(REJECT, no_such_command(VERSION_Q), 0.01) == [(V2403_Q, {"version": ""})]  # at once, no wait
    assert p.feed(V2403_R, {"rtlVersion": "24.03.16"}, 0.02) == []
    assert p.verdict.generation == GEN_2403 and p.verdict.rejected == (VERSION_Q,)

    quiet = Probe(step=1.0)
    quiet.start(0.0)
    assert quiet.tick(0.5) == [] and quiet.wake == 1.0
    assert [w for w, _ in quiet.tick(1.0)] == [V2403_Q]  # silence: ask the other word too
    assert quiet.feed(VERSION_R, {"version": "slow 22.07"}, 3.0) == []  # a late 22.07 answer still counts
    assert quiet.verdict.ok

    silent = Probe(step=1.0)
    silent.start(0.0)
    silent.tick(1.0)
    assert silent.finish().generation == GEN_NONE and not silent.finish().answered

    neither = Probe(step=1.0)
    neither.start(0.0)
    neither.feed(REJECT, no_such_command(VERSION_Q), 0.01)
    neither.feed(REJECT, no_such_command(V2403_Q), 0.02)
    assert neither.verdict.generation == GEN_OTHER and neither.verdict.reason == "rejected"

    mute = Probe(step=1.0)
    mute.start(0.0)
    mute.feed(REJECT, no_such_command(VERSION_Q), 0.01)
    assert mute.tick(0.5) == [] and mute.verdict is None
    mute.tick(1.02)
    assert mute.verdict.generation == GEN_OTHER and "rejected the RTL-22.07 version query" in mute.verdict.describe()


def test_the_simulator_refuses_an_unknown_generation(tmp_path):
    with pytest.raises(ValueError, match="generation"):
        Simulator(sim_config(tmp_path, generation="25.01"))


# ------------------------------------------------------------------------------------------ the client


async def test_on_a_2207_controller_the_probe_comes_first_and_all_goes_on_as_before(tmp_path):
    sim = Simulator(sim_config(tmp_path, generation="22.07"))
    await sim.start()
    c = ControllerClient(reconnect=False)
    states = []
    c.on_state_change(lambda s, d: states.append(s))
    try:
        await c.connect(HOST, sim.port)
        assert c.verdict.ok and c.verdict.answered and "RTL-22.07" in c.verdict.version
        assert (await c.request("SERVO_STATUS_INQUIRE", {"robot": 1}))["robot"] == 1
    finally:
        await c.close()
        await sim.stop()
    assert rx_words(tmp_path)[:2] == [VERSION_Q, C("SERVO_STATUS_INQUIRE")]
    assert states[:3] == [ConnectionState.CONNECTING, ConnectionState.PROBING, ConnectionState.CONNECTED]


async def test_a_2403_controller_gets_nothing_but_the_version_queries(tmp_path):
    sim = Simulator(sim_config(tmp_path))
    await sim.start()
    c = ControllerClient(heartbeat_interval=0.1, link_timeout=0.5, reconnect=True, backoff=(0.05, 0.1))
    try:
        with pytest.raises(WrongGeneration) as err:
            await c.connect(HOST, sim.port)
        assert str(err.value).startswith("RTL-24.03 controller, version 24.03.16")
        assert "this pendant speaks RTL-22.07" in str(err.value)
        assert err.value.verdict.generation == GEN_2403 and c.verdict is err.value.verdict
        assert c.state is ConnectionState.CLOSED
        with pytest.raises(NotConnected):
            await c.send("JOG_OPERATION_STOP", {})
        await asyncio.sleep(0.5)  # past several heartbeat intervals and reconnect delays
    finally:
        await c.close()
        await sim.stop()
    assert rx_words(tmp_path) == PROBE


async def test_a_reconnect_onto_a_2403_controller_stops_there_without_even_a_jog_stop(tmp_path):
    old = Simulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=str(tmp_path / "old"), preset="ready"))
    await old.start()
    port = old.port
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=True, backoff=(0.05, 0.2))
    states = []
    c.on_state_change(lambda s, d: states.append((s, d)))
    new = None
    try:
        await c.connect(HOST, port)
        await c.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
        assert c.jogging == {1}  # a reconnect would stop it first ...
        await old.stop()
        new = Simulator(SimConfig(port=port, file_port=None, control_port=None, state_dir=str(tmp_path / "new"),
                                  trace=str(tmp_path / "trace.jsonl"), generation="24.03"))
        await new.start()
        deadline = time.monotonic() + 5
        while not (c.state is ConnectionState.CLOSED and c.verdict.generation == GEN_2403) and time.monotonic() < deadline:
            await asyncio.sleep(0.02)
        assert c.state is ConnectionState.CLOSED, states
        assert states[-1][1].startswith("RTL-24.03 controller")
        await asyncio.sleep(0.5)  # no more reconnects: it stopped at the verdict
    finally:
        await c.close()
        if new is not None:
            await new.stop()
    assert rx_words(tmp_path) == PROBE  # ... but on another generation even 0x2902 means something else


async def _server(answer):
    """An in-test controller: ``answer(frame)`` -> frames to send back; records what it got."""
    got: list[int] = []

    async def handle(reader, writer):
        dec = FrameDecoder()
        try:
            while data := await reader.read(65536):
                for f in dec.feed(data):
                    got.append(f.command)
                    for code, payload in answer(f):
                        writer.write(encode_frame(code, payload))
        except (ConnectionError, asyncio.CancelledError):
            pass

    server = await asyncio.start_server(handle, HOST, 0)
    return server, server.sockets[0].getsockname()[1], got


async def test_a_silent_port_is_no_answer_not_a_verdict():
    server, port, got = await _server(lambda f: [])
    c = ControllerClient(heartbeat_interval=0.1, link_timeout=0.6, reconnect=False)
    t0 = time.monotonic()
    try:
        with pytest.raises(NoAnswer, match="no answer from the controller in 0.6 s"):
            await c.connect(HOST, port)
        elapsed = time.monotonic() - t0
        assert c.verdict.generation == GEN_NONE and c.state is ConnectionState.CLOSED
    finally:
        await c.close()
        server.close()
    assert 0.55 <= elapsed < 2.0
    assert got == PROBE  # no heartbeat, nothing else, though heartbeats were due


async def test_a_controller_that_rejects_both_version_words_is_unrecognised():
    server, port, got = await _server(lambda f: [(REJECT, no_such_command(f.command))])
    c = ControllerClient(reconnect=False)
    try:
        with pytest.raises(WrongGeneration, match="unrecognised controller") as err:
            await c.connect(HOST, port)
        assert err.value.verdict.rejected == tuple(PROBE)
    finally:
        await c.close()
        server.close()
    assert got == PROBE


async def test_a_cancel_as_the_probe_is_answered_is_never_swallowed():
    # Ctrl-C in pendant watch landed just as the version answer came in: connect() went on and the
    # tool never ended (Python 3.11's wait_for() returns the result instead of the cancel).
    server, port, got = await _server(lambda f: [(VERSION_R, {"version": "fake"})] if f.command == VERSION_Q else [])
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False)
    task = asyncio.create_task(c.connect(HOST, port))
    c.subscribe(VERSION_R, lambda f, p: task.cancel())  # runs right after the probe has its answer
    try:
        with pytest.raises(asyncio.CancelledError):
            await task
        assert c.state is ConnectionState.CLOSED and not c.connected
    finally:
        await c.close()
        server.close()


async def test_protocol_22_07_skips_the_probe(tmp_path):
    sim = Simulator(sim_config(tmp_path))
    await sim.start()
    c = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False, protocol="22.07")
    rejected = []
    c.subscribe(REJECT, lambda f, p: rejected.append(p))
    try:
        await c.connect(HOST, sim.port)
        assert c.connected and not c.verdict.answered
        await c.send("JOG_OPERATION_STOP", {})
        await wait_for_true(lambda: rejected)
    finally:
        await c.close()
        await sim.stop()
    assert rx_words(tmp_path)[0] == C("JOG_OPERATION_STOP")
    assert rejected[0]["data"] == "指令[0x2902]不存在"


async def wait_for_true(cond, timeout: float = 3.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, "condition not reached in time"
        await asyncio.sleep(0.01)


# ------------------------------------------------------------------------------------------ the pendant


async def test_the_pendant_on_a_2403_controller_says_what_it_is_and_sends_nothing_else(tmp_path):
    from pendant_tui import i18n

    app = make_app(tmp_path, start_page="status", preset="ready", generation="24.03")
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: app.store is not None and app.store.state.wrong_generation is not None, 5.0, what="verdict")
        text = " ".join((await text_with(pilot, app, "Wrong protocol", "press ctrl+r")).split())
        assert "Not connected: RTL-24.03 controller, version 24.03.16" in text, text
        assert "this pendant speaks RTL-22.07; nothing but the version queries was sent" in text
        assert "No automatic retry" in text and "Wrong protocol" in text and "wrong protocol, nothing sent" in text
        assert not app.store.state.live
        # The operator tries everything: STOP, the Jog page, a jog key, the bring-up keys.
        for key in ("space", "f2", "q", "q", "v", "b", "m"):
            await pilot.press(key)
        jog = " ".join((await text_with(pilot, app, "Cannot jog: the controller does not speak RTL-22.07")).split())
        assert "Cannot jog: the controller does not speak RTL-22.07; nothing was sent to it. Press ^r to ask again." in jog, jog
        await pilot.press("f1")
        await pilot.pause(1.2)  # more than two reconnect delays of this config (0.2-0.5 s)
        assert rx_words(tmp_path, "sim-trace.jsonl") == PROBE
        await pilot.press("ctrl+l")
        try:
            zh = " ".join((await text_with(pilot, app, "协议不符", "RTL-24.03 控制器")).split())
            assert "RTL-24.03 控制器，版本 24.03.16" in zh and "除版本查询外未发送任何指令" in zh and "按 ctrl+r 再试" in zh
        finally:
            await pilot.press("ctrl+l")
        assert i18n.language() == "en"
        await pilot.press("ctrl+r")  # an explicit retry asks again, and only that
        await wait_for(pilot, lambda: len(rx_words(tmp_path, "sim-trace.jsonl")) >= 4, 5.0, what="a second probe")
        await pilot.pause(0.3)
        assert rx_words(tmp_path, "sim-trace.jsonl") == PROBE * 2
        assert app.store.state.wrong_generation is not None
    assert rx_words(tmp_path, "sim-trace.jsonl") == PROBE * 2  # quitting sends no stop either: nothing was started there


async def test_the_pendant_on_a_2207_controller_probes_first_then_stops_and_syncs(tmp_path):
    app = make_app(tmp_path, start_page="status")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        assert app.store.state.wrong_generation is None and "RTL-22.07" in (app.store.state.version or "")
        assert "Wrong protocol" not in screen_text(app)
    names = [r["name"] for r in read_trace(tmp_path / "sim-trace.jsonl") if r["dir"] == "rx" and r["name"] != "HEARTBEAT_RECV"]
    assert names[:2] == ["VERSIONNUM_INQUIRE", "JOG_OPERATION_STOP"]


async def test_a_silent_port_still_shows_connected_no_answer_during_the_probe(tmp_path):
    from pendant_tui.config import Config
    from pendant_tui.store import Conn, Store

    server, port, got = await _server(lambda f: [])
    cfg = Config(path=tmp_path / "config.toml")
    cfg.connection.link_timeout = 1.2
    cfg.connection.reconnect_min = cfg.connection.reconnect_max = 5.0
    store = Store(HOST, port, cfg)
    seen = []
    store.subscribe(lambda _c: seen.append((store.state.conn, store.state.no_answer, store.state.conn_detail)))
    try:
        await store.start()
        deadline = time.monotonic() + 4
        while store.state.conn is not Conn.LOST and time.monotonic() < deadline:
            await asyncio.sleep(0.02)
    finally:
        await store.close()
        server.close()
    assert any(conn is Conn.SYNCING and no_answer for conn, no_answer, _d in seen), seen
    lost = [d for conn, _n, d in seen if conn is Conn.LOST]
    assert lost and lost[0].startswith("connected, but no answer from the controller in 1.2 s"), seen
    assert store.state.wrong_generation is None and got == PROBE


# ------------------------------------------------------------------------------------------ the tools


def pendant(*args: str, timeout: float = 30.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pendant_tui.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=ENV)


@pytest.fixture
def sim2403(tmp_path):
    emb = EmbeddedSimulator(sim_config(tmp_path))
    emb.start()
    yield emb
    emb.stop()


def test_the_tools_refuse_a_2403_controller_with_exit_5(sim2403, tmp_path):
    addr = f"{HOST}:{sim2403.port}"
    for args in (("send", addr, "SERVO_STATUS_INQUIRE", '{"robot": 1}'), ("send", addr, "--script", "-"),
                 ("jobs", addr), ("watch", addr, "--hide-heartbeat")):
        proc = subprocess.run([sys.executable, "-m", "pendant_tui.cli", *args], input="JOG_OPERATION_STOP {}\n",
                              capture_output=True, text=True, timeout=30, env=ENV)
        assert proc.returncode == 5, (args, proc.stderr)
        last = proc.stderr.strip().splitlines()[-1]
        assert last.startswith(f"pendant {args[0]}: RTL-24.03 controller, version 24.03.16"), last
        assert "--protocol 22.07 skips this check" in last and "Traceback" not in proc.stderr
    assert rx_words(tmp_path) == PROBE * 4
    proc = pendant("get", f"{HOST}:{sim2403.file_port}", "job/R1/A.JBR", "-")
    assert proc.returncode == 5 and "Traceback" not in proc.stderr
    assert "answered download request 0x5504 with 'no such command'" in proc.stderr
    assert proc.stdout == ""


def test_the_tools_with_protocol_22_07_skip_the_check(sim2403, tmp_path):
    proc = pendant("send", f"{HOST}:{sim2403.port}", "SERVO_STATUS_INQUIRE", '{"robot": 1}', "--protocol", "22.07", "--timeout", "0.5")
    assert proc.returncode == 1 and "no SERVO_STATUS_RESPOND reply" in proc.stderr  # it answered 0x1110 instead
    assert rx_words(tmp_path) == [C("SERVO_STATUS_INQUIRE")]


def test_pendant_sim_generation_24_03_from_the_command_line(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "pendant_tui.cli", "sim", "--generation", "24.03", "--port", "0", "--file-port", "0",
         "--control-port", "0", "--state-dir", str(tmp_path / "state")],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=ENV,
    )
    try:
        line = proc.stdout.readline()
        assert "RTL-24.03 mode" in line, line
        port = re.search(r"listening on 127\.0\.0\.1:(\d+)", line).group(1)
        probe = pendant("send", f"{HOST}:{port}", "OPERATION_MODE_INQUIRE")
        assert probe.returncode == 5 and "RTL-24.03 controller" in probe.stderr
    finally:
        proc.terminate()
        proc.wait(10)


def test_watch_ends_with_exit_5_when_it_reconnects_to_a_2403_controller(tmp_path):
    old = EmbeddedSimulator(SimConfig(port=0, file_port=None, control_port=None, state_dir=str(tmp_path / "old")))
    old.start()
    port = old.port
    proc = subprocess.Popen([sys.executable, "-m", "pendant_tui.cli", "watch", f"{HOST}:{port}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    new = None
    try:
        assert "VERSIONNUM_RESPOND" in proc.stdout.readline()  # connected: the probe was answered
        old.stop()
        new = EmbeddedSimulator(SimConfig(port=port, file_port=None, control_port=None, state_dir=str(tmp_path / "new"),
                                          trace=str(tmp_path / "trace.jsonl"), generation="24.03"))
        new.start()
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        if new is not None:
            new.stop()
    assert proc.returncode == 5, err
    assert err.strip().splitlines()[-1].startswith("pendant watch: RTL-24.03 controller, version 24.03.16"), err
    assert rx_words(tmp_path) == PROBE

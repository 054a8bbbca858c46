"""Live state: values count as live only once the controller answers; motor load; 80-column footers.

Real sockets only: an in-test asyncio server that accepts TCP and never speaks the protocol,
the simulator's file port (it echoes heartbeats but answers no query), and the embedded simulator.
"""

from __future__ import annotations

import asyncio
import time

import pytest

from pendant_tui import i18n
from pendant_tui.config import Config
from pendant_tui.store import Conn, Store

from pendant_helpers import screen_text, wait_for


def _cfg(tmp_path, link_timeout: float = 1.2) -> Config:
    cfg = Config(path=tmp_path / "config.toml")
    cfg.connection.link_timeout = link_timeout
    cfg.connection.heartbeat_interval = 0.3
    cfg.connection.timeout = 1.0
    cfg.connection.reconnect_min = 5.0  # one attempt is enough to look at
    cfg.connection.reconnect_max = 5.0
    cfg.messages.log = str(tmp_path / "messages.jsonl")
    return cfg


async def _silent_server():
    """Accepts, reads and discards everything, never sends a byte."""
    writers = []

    async def handle(reader, writer):
        writers.append(writer)
        try:
            while await reader.read(4096):
                pass
        except (ConnectionError, asyncio.CancelledError):
            pass

    server = await asyncio.start_server(handle, "127.0.0.1", 0)
    return server, server.sockets[0].getsockname()[1]


async def _record_states(store: Store, seconds: float) -> list[tuple[str, bool, bool, str]]:
    seen: list[tuple[str, bool, bool, str]] = []

    def cb(_changed):
        s = store.state
        seen.append((s.conn.value, s.live, s.no_answer, s.conn_detail))

    store.subscribe(cb)
    await store.start()
    await asyncio.sleep(seconds)
    return seen


async def test_a_silent_tcp_server_is_never_live_and_is_dropped_with_the_reason(tmp_path):
    server, port = await _silent_server()
    store = Store("127.0.0.1", port, _cfg(tmp_path, link_timeout=1.2))
    try:
        t0 = time.monotonic()
        seen = await _record_states(store, 0.0)
        while store.state.conn is not Conn.LOST and time.monotonic() - t0 < 4.0:
            await asyncio.sleep(0.02)
        elapsed = time.monotonic() - t0
    finally:
        await store.close()
        server.close()
    assert not any(live for _c, live, _n, _d in seen), seen
    assert "connected" not in [c for c, *_ in seen], "a link nobody answered was reported connected"
    assert any(c == "syncing" and n for c, _l, n, _d in seen), "no 'connected, no answer' state was shown"
    lost = [d for c, _l, _n, d in seen if c == "lost"]
    assert lost and "no answer from the controller" in lost[0], seen
    assert 1.0 <= elapsed < 3.0, f"dropped after {elapsed:.2f} s, link timeout 1.2 s"


async def test_the_simulators_file_port_echoes_heartbeats_but_is_not_a_controller(tmp_path):
    from pendant_tui.simulator.server import SimConfig, Simulator

    sim = Simulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=str(tmp_path / "sim")))
    await sim.start()
    store = Store("127.0.0.1", sim.file_port, _cfg(tmp_path, link_timeout=1.5))
    try:
        seen = await _record_states(store, 0.0)
        await asyncio.sleep(0.1)
        t0 = time.monotonic()
        while store.state.conn is not Conn.LOST and time.monotonic() - t0 < 4.0:
            await asyncio.sleep(0.02)
    finally:
        await store.close()
        await sim.stop()
    assert not any(live for _c, live, _n, _d in seen), seen
    assert [d for c, _l, _n, d in seen if c == "lost"][0].startswith("connected, but no answer"), seen


async def test_a_real_controller_becomes_live_and_never_shows_no_answer(tmp_path):
    from pendant_tui.simulator.server import SimConfig, Simulator

    sim = Simulator(SimConfig(port=0, file_port=None, control_port=None, state_dir=str(tmp_path / "sim")))
    await sim.start()
    store = Store("127.0.0.1", sim.port, _cfg(tmp_path, link_timeout=3.0))
    try:
        seen = await _record_states(store, 0.0)
        t0 = time.monotonic()
        while not store.state.live and time.monotonic() - t0 < 5.0:
            await asyncio.sleep(0.02)
        assert store.state.live and store.state.version
    finally:
        await store.close()
        await sim.stop()
    assert not any(n for _c, _l, n, _d in seen), "an answering controller was shown as 'no answer'"


async def test_the_pendant_screen_says_connected_no_answer_in_words(tmp_path):
    from pendant_tui.app import PendantApp

    server, port = await _silent_server()
    app = PendantApp(_cfg(tmp_path, link_timeout=2.5), host="127.0.0.1", port=port, start_page="status", watch_terminal=False)
    try:
        async with app.run_test(size=(100, 30)) as pilot:
            await wait_for(pilot, lambda: app.store is not None and app.store.state.no_answer, 3.0, what="no-answer state")
            await wait_for(pilot, lambda: "no answer from the controller" in screen_text(app), 2.0, what="banner")
            text = screen_text(app)
            assert "Connected, no answer" in text and f"127.0.0.1:{port}, live" not in text, text
            await pilot.press("ctrl+l")
            try:
                await wait_for(pilot, lambda: "控制器无应答" in screen_text(app), 2.0, what="Chinese banner")
            finally:
                await pilot.press("ctrl+l")
            assert i18n.language() == "en"
            await wait_for(pilot, lambda: app.store.state.conn is Conn.LOST, 3.0, what="dropped after the link timeout")
            await wait_for(pilot, lambda: "no answer from the controller in 2.5 s" in screen_text(app), 2.0, what="loss reason")
    finally:
        server.close()


# ---------------------------------------------------------------------------------------------- motor load


def _load_cell(text: str, axis: str) -> str:
    """The load % figure of one axis row: the third motor number (speed, torque, load)."""
    import re

    for line in text.splitlines():
        cells = line.split()
        if axis in cells:
            nums = [c for c in cells[cells.index(axis) + 1:] if re.fullmatch(r"-?\d+(\.\d+)?(°|mm)?", c)]
            # joint value, Cartesian value, then speed, torque, load
            return nums[4] if len(nums) >= 5 else ""
    return ""


async def _fake_controller(load: list[float]):
    """A minimal protocol speaker: every query gets its catalog reply word; the motor figures say
    zero torque but ``load`` % (so a load derived from torque would read 0)."""
    from protocol.catalog import CATALOG
    from protocol.frames import FrameDecoder, encode_frame

    canned = {
        "VERSIONNUM_INQUIRE": {"version": "fake 1.0"},
        "CURRENTPOS_INQUIRE": {"robot": 1, "pos": [0.0] * 6},
        "CURRENTVEL_INQUIRE": {"robot": 1, "vel": [0.0] * 6, "maxVel": [3000.0] * 6},
        "CURRENTTORQ_INQUIR": {"robot": 1, "torq": [0.0] * 6, "maxTorq": [100.0] * 6},
        "MOTOR_LOAD_": {"robot": 1, "motorOverload": load, "motorOverloadSync": []},
    }
    asked: list[str] = []

    async def handle(reader, writer):
        dec = FrameDecoder()
        try:
            while data := await reader.read(65536):
                for f in dec.feed(data):
                    name = CATALOG.name(f.command)
                    asked.append(name)
                    if name == "HEARTBEAT_RECV":
                        writer.write(encode_frame(CATALOG.code("HEARTBEAT_SEND"), f.json()))
                        continue
                    entry = CATALOG.get(f.command)
                    reply = getattr(entry, "reply", None) if entry else None
                    if reply:
                        payload = dict(canned.get(name, {"robot": 1}))
                        if name == "CURRENTPOS_INQUIRE":
                            payload["coord"] = (f.json() or {}).get("coord", 0)
                        writer.write(encode_frame(reply, payload))
                await writer.drain()
        except (ConnectionError, asyncio.CancelledError):
            pass

    server = await asyncio.start_server(handle, "127.0.0.1", 0)
    return server, server.sockets[0].getsockname()[1], asked


async def test_the_status_page_shows_the_controllers_reported_load_not_one_derived_from_torque(tmp_path):
    from pendant_tui.app import PendantApp

    server, port, asked = await _fake_controller([11.0, 42.0, 33.0, 4.0, 5.0, 6.0])
    app = PendantApp(_cfg(tmp_path, link_timeout=3.0), host="127.0.0.1", port=port, start_page="status", watch_terminal=False)
    try:
        async with app.run_test(size=(160, 48)) as pilot:
            await wait_for(pilot, lambda: app.store is not None and app.store.state.live, 5.0, what="live")
            await wait_for(pilot, lambda: _load_cell(screen_text(app), "J2") == "42", 3.0,
                           what=f"J2 load 42 on screen:\n{screen_text(app)}")
            assert app.store.state.motor_load == [11.0, 42.0, 33.0, 4.0, 5.0, 6.0]
            assert _load_cell(screen_text(app), "J3") == "33"
            assert app.store.state.torque == [0.0] * 6  # a load derived from torque would show 0
            # only while a page wants motor data: the Messages page does not
            await app.action_page("messages")
            await pilot.pause(0.3)
            n = asked.count("MOTOR_LOAD_")
            await pilot.pause(0.6)
            assert asked.count("MOTOR_LOAD_") == n, "motor load polled with no page showing motor figures"
    finally:
        server.close()


async def test_the_simulators_reported_load_reaches_the_status_page(tmp_path):
    import json

    from pendant_helpers import make_app, read_trace

    app = make_app(tmp_path, start_page="status", preset="ready")
    async with app.run_test(size=(160, 48)) as pilot:
        await wait_for(pilot, lambda: app.store is not None and app.store.state.live, 8.0, what="live")
        store = app.store
        store.set_deadman(True)  # servo ready -> running: the arm holds itself against gravity
        await wait_for(pilot, lambda: store.state.servo == 3, what="servo running")

        def reported():
            for r in reversed(read_trace(app.trace_path)):
                if r.get("dir") == "tx" and r.get("name") == "MOTOR_LOAD__2A0B":
                    p = r.get("payload", r.get("json", r.get("data")))
                    return json.loads(p) if isinstance(p, str) else p
            return None

        await wait_for(pilot, lambda: (store.state.motor_load or [0, 0])[1] > 1.0, 4.0, what="J2 load from 0x2A0B")
        rep = reported()
        assert rep is not None and store.state.motor_load == rep["motorOverload"]
        want = f"{rep['motorOverload'][1]:4.0f}".strip()
        await wait_for(pilot, lambda: _load_cell(screen_text(app), "J2") == want, 3.0,
                       what=f"J2 load {want} on screen:\n{screen_text(app)}")


# ---------------------------------------------------------------------------------------------- footer


@pytest.mark.parametrize("size", [(80, 24), (160, 48)])
async def test_every_pages_footer_shows_stop_quit_and_the_pages_unclipped(tmp_path, size):
    from textual.widgets._footer import FooterKey

    from pendant_helpers import make_app, until, until_live

    app = make_app(tmp_path, start_page="status", preset="ready")
    async with app.run_test(size=size) as pilot:
        await until_live(pilot, app)
        for page in ("status", "jog", "messages"):
            await app.action_page(page)
            want = ["space/^c STOP", "^q Quit", "f1 Status", "f2 Jog", "f3 Messages", "^p palette"]
            if size[0] >= 160:  # wide: every page key (f4 Programs ... f9 Vision)
                want += ["f4 Programs", "f5 Positions", "f6 IO", "f7 Welding", "f8 Palletizing", "f9 Vision"]
            # the footer composes a moment after the page (once its bindings are ready)
            await wait_for(pilot, lambda: all(w in screen_text(app).splitlines()[-1] for w in want), 3.0,
                           what=f"{page} footer:\n{screen_text(app)}")
            def settled():  # Textual recomposes the footer after each bindings refresh (late under load)
                line = screen_text(app).splitlines()[-1]
                keys = list(app.screen.query(FooterKey))
                return (all(w in line for w in want) and any(k.has_class("-command-palette") for k in keys)
                        and line.index("space/^c STOP") < line.index("^q Quit") < line.index("f1 Status"))

            await until(pilot, settled, 3.0)  # then every assert below, with no await in between
            footer_line = screen_text(app).splitlines()[-1]
            assert footer_line.index("space/^c STOP") < footer_line.index("^q Quit") < footer_line.index("f1 Status")
            keys = list(app.screen.query(FooterKey))
            palette = [k for k in keys if k.has_class("-command-palette")][0]
            for k in keys:
                if k is not palette:  # none cut off at the right or hidden under the palette key
                    assert k.region.right <= palette.region.x and k.description in footer_line, (page, k.description, footer_line)
            page_keys = [k for k in keys if k is not palette and not k.action.startswith(("stop", "quit", "page("))]
            if size[0] >= 160:  # wide: after the nine page keys, room for the page's own first keys
                # (at 80 columns STOP, quit and the page keys that fit come first: issue 9)
                assert page_keys, f"no room for any of the {page} page's own keys: {footer_line}"

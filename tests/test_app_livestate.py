"""Live state: values count as live only once the controller answers; motor load; 80-column footers.

Real sockets only: an in-test asyncio server that accepts TCP and never speaks the protocol,
the simulator's file port (it echoes heartbeats but answers no query), and the embedded simulator.
"""

from __future__ import annotations

import asyncio
import time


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

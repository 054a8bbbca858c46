"""The state store without the UI, against the real simulator over loopback."""

from __future__ import annotations

import asyncio
import time

from pendant_helpers import received
from pendant_tui.config import Config
from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig
from pendant_tui.store import Conn, Store


async def _live(store, timeout=5.0):
    deadline = time.monotonic() + timeout
    while not store.state.live:
        assert time.monotonic() < deadline, f"store not live: {store.state.conn} {store.state.conn_detail}"
        await asyncio.sleep(0.02)


async def test_sync_fills_the_state_and_polls_never_pile_up(tmp_path):
    trace = tmp_path / "trace.jsonl"
    sim = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, trace=str(trace)))
    host, port = await asyncio.to_thread(sim.start)
    store = Store(host, port, Config(), label="simulator")
    changes: list[set[str]] = []
    store.subscribe(changes.append)
    try:
        await store.start()
        await _live(store)
        s = store.state
        assert s.version and s.robot_count == 1 and s.mode == 0 and s.servo == 0 and s.deadman == 0
        assert s.speed == 10 and s.coord == 0 and s.tool == 0 and s.user == 0 and s.run_status == 0
        assert s.positions[0] == [0.0] * 6 and len(s.positions[1]) == 6
        assert any("servo" in c for c in changes)
        # A page that shows positions: >= 10 Hz.
        owner = object()
        store.want("positions", owner)
        t0 = time.time()
        await asyncio.sleep(1.0)
        n_fast = len([r for r in received(trace, "CURRENTPOS_INQUIRE", since=t0) if r["payload"].get("coord") == 0])
        assert n_fast >= 9
        # A slow controller: every reply 300 ms late. The next poll waits for the answer.
        sim.call(sim.sim.fault, "delay", 0.3)
        await asyncio.sleep(0.4)
        t1 = time.time()
        await asyncio.sleep(1.5)
        asked = received(trace, "CURRENTPOS_INQUIRE", since=t1)
        assert 1 <= len(asked) <= 6, len(asked)  # 10 Hz of piled-up polls would be 15+ (30 with two frames)
        sim.call(sim.sim.fault, "delay", 0)
        store.unwant(None, owner)
    finally:
        await store.close()
        await asyncio.to_thread(sim.stop)
    assert store.state.conn is Conn.CLOSED and store.state.stale


async def test_intents_reach_the_controller_and_pushes_come_back(tmp_path):
    sim = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None))
    host, port = await asyncio.to_thread(sim.start)
    store = Store(host, port, Config())
    try:
        await store.start()
        await _live(store)
        assert store.set_servo_ready()
        assert store.set_deadman(True)
        for _ in range(100):
            if store.state.servo == 3:
                break
            await asyncio.sleep(0.02)
        assert store.state.servo == 3 and store.jog_block_reason() is None
        assert store.speed_step(-1) and store.set_coord(1) and store.set_tool(2) and store.set_user(3)
        for _ in range(100):
            s = store.state
            if (s.speed, s.coord, s.tool, s.user) == (5, 1, 2, 3):
                break
            await asyncio.sleep(0.02)
        assert (store.state.speed, store.state.coord, store.state.tool, store.state.user) == (5, 1, 2, 3)
        assert store.set_mode(2)
        for _ in range(100):
            if store.state.mode == 2:
                break
            await asyncio.sleep(0.02)
        assert store.jog_block_reason() == "why.not_teach"
    finally:
        await store.close()
        await asyncio.to_thread(sim.stop)
    assert not store.set_servo_ready()  # closed: intents say no, never raise


async def test_position_polls_keep_a_10_hz_cadence_on_a_busy_loop(tmp_path):
    """Polls chain (never two in flight) on a cadence from the previous start: a pendant loop that
    wakes up late (busy painting) must not stretch every period (10 Hz became 9.9 Hz)."""
    trace = tmp_path / "trace.jsonl"
    sim = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, trace=str(trace)))
    host, port = await asyncio.to_thread(sim.start)
    store = Store(host, port, Config(), label="simulator")
    running = True

    async def busy_loop():
        # 9 ms of every 10 the loop is busy: every timer fires up to 9 ms late
        while running:
            time.sleep(0.009)
            await asyncio.sleep(0.001)

    hog = None
    try:
        await store.start()
        await _live(store)
        store.want("positions", object())
        hog = asyncio.create_task(busy_loop())
        await asyncio.sleep(0.5)
        t0 = time.time()
        await asyncio.sleep(4.2)
        starts = [r["t"] for r in received(trace, "CURRENTPOS_INQUIRE", since=t0) if r["payload"].get("coord") == 0]
        assert len(starts) >= 30, len(starts)
        mean = (starts[-1] - starts[0]) / (len(starts) - 1)
        # on the cadence: 100 ms on average (late wake-ups added ~4 ms to each period before)
        assert mean < 0.1015, f"mean poll period {mean * 1000:.1f} ms over {len(starts)} polls"
    finally:
        running = False
        if hog is not None:
            await hog
        await store.close()
        await asyncio.to_thread(sim.stop)

"""Disconnect during a jog: the simulator is restarted on the same port under a held jog key."""

from __future__ import annotations

import asyncio
import time

from pendant_helpers import LOADED_JOG, hold, hold_until_moving, make_app, read_trace, received, screen_text, until, until_live, wait_for
from pendant_tui.jog import JogState
from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig
from pendant_tui.store import Conn


async def test_simulator_restart_during_jog(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await hold_until_moving(pilot, "q", 8)
        assert app.jog.state is JogState.MOVING
        port = app.port

        old, app.simulator = app.simulator, None

        async def keep_holding():  # the operator holds the key while the controller goes away
            while app.store.state.conn is not Conn.LOST:
                await pilot.press("q")

        holding = asyncio.get_running_loop().create_task(keep_holding())
        await asyncio.to_thread(old.stop)  # (slow on a loaded machine: longer than a release timeout)
        await wait_for(pilot, lambda: app.store.state.conn is Conn.LOST, 3.0, what="link lost")
        await holding
        assert app.jog.state is JogState.LATCHED and app.jog.latch_reason == "disconnected"
        await until(pilot, lambda: "Jog stopped: the link was lost" in screen_text(app) and "Servo RUNNING?" in screen_text(app))
        text = " ".join(screen_text(app).split())
        assert "Link lost" in text and "(stale)" in text
        assert "Link to the controller lost" in text and "Values shown are stale" in text
        assert "Servo RUNNING?" in text  # the last known value, marked stale, never shown as live
        assert "Jog stopped: the link was lost" in text

        trace2 = tmp_path / "sim2-trace.jsonl"
        new = EmbeddedSimulator(SimConfig(port=port, file_port=0, control_port=None, trace=str(trace2), preset="idle"))
        await asyncio.to_thread(new.start)
        app.simulator = new  # the app stops it on exit
        # The operator keeps holding the key through the reconnect.
        t_hold = time.time()
        deadline = time.monotonic() + 6.0
        while app.store.state.conn is not Conn.CONNECTED and time.monotonic() < deadline:
            await hold(pilot, "q", 2)
        await hold(pilot, "q", 6)
        assert app.store.state.live
        # Re-synced from the new controller (idle: servo stopped, deadman off), not the old values.
        assert app.store.state.servo == 0 and app.store.state.deadman == 0
        await until(pilot, lambda: "Servo STOP" in screen_text(app) and "(stale)" not in screen_text(app))
        text = screen_text(app)
        assert "Servo STOP" in text and "(stale)" not in text
        # No motion after the reconnect: the first thing sent after the generation probe (the
        # version query) is a stop, never a jog.
        rx = [r for r in read_trace(trace2) if r["dir"] == "rx" and r["name"] != "HEARTBEAT_RECV"]
        assert [r["name"] for r in rx[:2]] == ["VERSIONNUM_INQUIRE", "JOG_OPERATION_STOP"]
        assert not received(trace2, "JOG_OPERATION_MOVE", since=t_hold)
        assert new.call(lambda: new.sim.robot(1).joints[0]) == 0.0
        assert not new.call(lambda: new.sim.motion.is_moving())

"""The client's link watchdog against the real simulator: a live link is never cut for being busy."""

from __future__ import annotations

import asyncio
import time

from pendant_helpers import SIM_HOST, sim  # noqa: F401 (fixture)
from protocol import ConnectionState, ControllerClient


async def test_a_jog_stream_alone_keeps_the_link(sim):  # noqa: F811
    # The simulator answers no 0x2901, so a script that only streams jog words hears nothing back.
    # The outgoing side is never silent; heartbeats must still go out on the incoming side's
    # silence, or the watchdog cuts this live link at link_timeout. (Timings are the defaults'
    # ratio, 2 s / 6 s, scaled down: the stream runs for 2.7 link timeouts.)
    c = ControllerClient(heartbeat_interval=0.3, link_timeout=0.9, reconnect=False)
    states = []
    c.on_state_change(lambda s, d: states.append((s, d)))
    await c.connect(SIM_HOST, sim.port)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 2.4:
            await c.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
            await asyncio.sleep(0.1)
            assert c.connected, states
        assert c.heartbeats_sent >= 3 and c.heartbeats_echoed >= 3, (c.heartbeats_sent, c.heartbeats_echoed)
        assert sim.motion.is_moving(1)  # the stream really was a live jog all along
    finally:
        await c.close()
    assert [s for s, _ in states if s is ConnectionState.LOST] == []
    assert not sim.motion.is_moving()

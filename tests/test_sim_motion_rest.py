"""Simulator: after a move arrives the motors are at rest (issue 7, item 7: a go-home left
-0.54 rpm and an inertia torque in 0x2A05/0x2A07 for good)."""

from __future__ import annotations

import asyncio

from pendant_helpers import client, sim  # noqa: F401  (fixtures)


async def _run_status(client) -> int:
    ans = await client.request("PROGRAMRUN_STATUS_INQUIRE", {"robot": 1})
    return int(ans["status"])


async def test_motor_speed_and_inertia_torque_are_zero_after_go_home(sim, client):  # noqa: F811
    await client.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    await client.send("DEADMAN_STATUS_SET", {"deadman": 1})
    for _ in range(100):
        if (await client.request("SERVO_STATUS_INQUIRE", {"robot": 1}))["status"] == 3:
            break
        await asyncio.sleep(0.02)
    r = sim.robot(1)
    r.joints[0], r.joints[1], r.joints[2] = 30.0, -15.0, 20.0
    await client.send("GO_HOME", {"robot": 1, "type": 0})
    for _ in range(50):
        if await _run_status(client) == 2:
            break
        await asyncio.sleep(0.02)
    moving = await client.request("CURRENTVEL_INQUIRE", {"robot": 1})
    assert any(abs(v) > 0.01 for v in moving["vel"]), "the go-home moves (motor speed while moving)"
    for _ in range(1500):
        if await _run_status(client) == 0:
            break
        await asyncio.sleep(0.02)
    assert await _run_status(client) == 0
    assert r.joints[:6] == [0.0] * 6
    vel = await client.request("CURRENTVEL_INQUIRE", {"robot": 1})
    assert vel["vel"] == [0.0] * 6, vel["vel"]
    torq = (await client.request("CURRENTTORQ_INQUIR", {"robot": 1}))["torq"]
    await asyncio.sleep(0.3)
    # At rest only gravity holds the arm: the same torque now and later, no inertia term left.
    assert (await client.request("CURRENTTORQ_INQUIR", {"robot": 1}))["torq"] == torq
    assert sim.robot(1).velocity == [0.0] * len(sim.robot(1).velocity)
    assert sim.robot(1).accel == [0.0] * len(sim.robot(1).accel)

"""Go to a point (0x3003 GO_POSITION), hold-to-run: a real interpolated trajectory at the current
speed that keeps moving only while the pendant keeps resending, stopped by 0x2902 and by the jog
watchdog, and refused (a message naming the cause) when it cannot start. Loopback, real simulator."""

from __future__ import annotations

import asyncio
import math

import pytest

from protocol.client import ControllerClient
from protocol.instructions import Instruction
from protocol.models import RobotInstruction

from pendant_helpers import SIM_HOST
from pendant_helpers import client, sim  # noqa: F401  (fixtures)

RESEND = 0.1  # how often a held key resends (the simulator's watchdog is 0.4 s in these tests)


def goto(point: str, kind: str = "MOVJ") -> RobotInstruction:
    """The 0x3003 payload the Positions page sends for a held G on ``point``."""
    return RobotInstruction(robot=1, cmd=Instruction.move(kind, point, 10 if kind == "MOVJ" else 100))


class Holder:
    """A held key: resends 0x3003 every RESEND s until released."""

    def __init__(self, client: ControllerClient, payload):
        self.client, self.payload = client, payload
        self.sent = 0
        self.last_sent = 0.0
        self._task = asyncio.get_running_loop().create_task(self._run())

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            await self.client.send("GO_POSITION", self.payload)
            self.sent += 1
            self.last_sent = loop.time()
            await asyncio.sleep(RESEND)

    async def release(self) -> float:
        self._task.cancel()
        try:
            await self._task
        except asyncio.CancelledError:
            pass
        return self.last_sent


class Pushes:
    def __init__(self, client, *names):
        self.seen: dict[str, list] = {n: [] for n in names}
        for n in names:
            client.subscribe(n, lambda f, p, n=n: self.seen[n].append(p))

    async def wait(self, name, pred=lambda p: True, timeout=5.0):
        loop = asyncio.get_running_loop()
        end = loop.time() + timeout
        while loop.time() < end:
            for p in self.seen[name]:
                if pred(p):
                    return p
            await asyncio.sleep(0.02)
        raise AssertionError(f"no {name} matching within {timeout}s; got {self.seen[name]}")


async def set_point(client, name, pos, coord=0, **extra):
    await client.send("GLOBAL_POSITION_SET", {"robot": 1, "posName": name, "coord": coord, "pos": pos, **extra}, validate=False)
    reply = await client.request("GLOBAL_POSITION_INQUIRE", {"robot": 1, "posName": name})
    assert reply["posValue"], reply


async def samples_while(sim, cond, period=0.03, timeout=10.0) -> list[list[float]]:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout
    out = []
    while loop.time() < end:
        out.append(list(sim.robot(1).joints))
        if not cond():
            return out
        await asyncio.sleep(period)
    raise AssertionError("still moving")


async def test_held_go_to_follows_a_joint_trajectory_and_arrives(sim, client):
    target = [20.0, -10.0, 15.0, 0.0, 30.0, 0.0]
    await set_point(client, "G001", target)  # the spec's spelling names GP0001
    pushes = Pushes(client, "PROGRAMRUN_STATUS_RESPOND")
    holder = Holder(client, goto("GP0001"))
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 2)
    path = await samples_while(sim, lambda: sim.motion.is_moving(1))
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert sim.robot(1).joints == pytest.approx(target)
    # joint interpolation: every sample is the same fraction of the way on every axis, and it only advances
    fractions = []
    for q in path:
        s = q[0] / target[0]
        assert [a for a in q] == pytest.approx([s * t for t in target], abs=1e-6)
        fractions.append(s)
    assert len([f for f in fractions if 0.05 < f < 0.95]) >= 3  # really on the way, not a jump
    assert fractions == sorted(fractions)
    # still held at the target: nothing restarts, nothing more is pushed
    n = len(pushes.seen["PROGRAMRUN_STATUS_RESPOND"])
    await asyncio.sleep(0.5)
    assert len(pushes.seen["PROGRAMRUN_STATUS_RESPOND"]) == n and not sim.motion.is_moving(1)
    await holder.release()


async def test_held_movl_goes_straight_at_the_cartesian_jog_speed(sim, client):
    await client.send("SPEED_SET", {"robot": 1, "speed": 100})
    await asyncio.sleep(0.1)
    start = sim.motion.position(1, 1)
    end = [start[0] + 40.0, start[1] + 30.0, start[2] - 50.0] + start[3:]
    await set_point(client, "GP0002", end, coord=1)
    pushes = Pushes(client, "PROGRAMRUN_STATUS_RESPOND")
    holder = Holder(client, goto("GP0002", "MOVL"))
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 2)
    tcp = []
    loop = asyncio.get_running_loop()
    while sim.motion.is_moving(1):
        tcp.append((loop.time(), sim.motion.position(1, 1)))
        await asyncio.sleep(0.03)
    await holder.release()
    assert sim.motion.position(1, 1)[:3] == pytest.approx(end[:3], abs=0.01)
    d = [e - s for s, e in zip(start[:3], end[:3])]
    length = math.sqrt(sum(x * x for x in d))
    for _, p in tcp:
        w = [p[i] - start[i] for i in range(3)]
        along = sum(w[i] * d[i] for i in range(3)) / length
        off = math.sqrt(max(0.0, sum(x * x for x in w) - along * along))
        assert off < 0.2, f"{off:.3f} mm off the straight line"
    # the peak speed stays within the Cartesian jog speed at 100 % (0x2607 MaxSpeed 100 mm/s)
    # (over ~150 ms windows: the simulator moves in 10 ms ticks, the samples land between them)
    speeds = [math.dist(a[:3], b[:3]) / (tb - ta) for (ta, a), (tb, b) in zip(tcp, tcp[5:]) if tb - ta > 0.1]
    assert speeds and max(speeds) <= 100 * 1.15


async def test_a_released_go_to_stops_within_the_watchdog(sim, client):
    await set_point(client, "GP0003", [90.0, 0, 0, 0, 0, 0])  # about 6 s at 10 %
    pushes = Pushes(client, "PROGRAMRUN_STATUS_RESPOND", "INFO_CODE")
    holder = Holder(client, goto("GP0003"))
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 2)
    await asyncio.sleep(0.8)
    await holder.release()
    at_release = sim.robot(1).joints[0]
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=3)
    stopped = sim.robot(1).joints[0]
    await asyncio.sleep(0.3)
    assert sim.robot(1).joints[0] == stopped and not sim.motion.is_moving(1)
    assert 1.0 < stopped < 60.0  # it moved, and it did not go on to the target
    # after the last resend it ran at most the watchdog (0.4 s) plus a tick, at <= 1.5 x 21 deg/s
    assert stopped - at_release <= 31.5 * (sim.config.jog_timeout + 0.15)
    info = await pushes.wait("INFO_CODE", lambda p: "released" in p["data"])
    assert "go to position" in info["data"]


@pytest.mark.parametrize("stop", [{}, {"axis": 1}])
async def test_jog_stop_ends_a_held_go_to_at_once(sim, client, stop):
    await set_point(client, "GP0004", [-90.0, 0, 0, 0, 0, 0])
    pushes = Pushes(client, "PROGRAMRUN_STATUS_RESPOND")
    holder = Holder(client, goto("GP0004"))
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 2)
    await asyncio.sleep(0.5)
    await holder.release()
    await client.send("JOG_OPERATION_STOP", stop)
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=0.3)
    stopped = sim.robot(1).joints[0]
    await asyncio.sleep(0.2)
    assert sim.robot(1).joints[0] == stopped and -60.0 < stopped < -1.0


async def refused_once(client, sim, payload, text: str) -> dict:
    """Hold a go-to that must be refused: one warning naming ``text`` for the whole hold, no motion."""
    warnings: list = []
    client.subscribe("WARING_CODE", lambda f, p: warnings.append(p))
    before = list(sim.robot(1).joints)
    holder = Holder(client, payload)
    await asyncio.sleep(0.7)  # several resends
    await holder.release()
    await asyncio.sleep(sim.config.jog_timeout + 0.1)  # a real release: the next hold is a new press
    assert holder.sent >= 4
    assert [w["data"] for w in warnings if text in w["data"]] and len(warnings) == 1, warnings
    assert sim.robot(1).joints == before and not sim.motion.is_moving(1)
    return warnings[0]


async def test_go_to_refusals_name_the_cause(sim, client):
    await set_point(client, "GP0005", [10.0, 0, 0, 0, 0, 0])
    await refused_once(client, sim, goto("GP0042"), "go to position refused: point GP0042 is not defined")
    await set_point(client, "GP0006", [3000.0, 0, 200, 180, 0, 0], coord=1)
    await refused_once(client, sim, goto("GP0006"), "go to position refused: target unreachable")
    await client.send("TOOLPARAMETER_SET", {"robot": 1, "toolNum": 3, "tool": {"x": 0, "y": 0, "z": 100, "A": 0, "B": 0, "C": 0}},
                      validate=False)
    await set_point(client, "GP0007", sim.motion.position(1, 1), coord=1, tool=3)
    await refused_once(client, sim, goto("GP0007"), "point GP0007 was taught with tool 3, the current tool is 0")
    # servo not running: the deadman let go
    await client.send("DEADMAN_STATUS_SET", {"deadman": 0})
    await asyncio.sleep(0.1)
    await refused_once(client, sim, goto("GP0005"), "servo is not running")
    # not in teach mode
    await client.send("OPERATION_MODE_SET", {"mode": 2})
    await asyncio.sleep(0.1)
    await refused_once(client, sim, goto("GP0005"), "direct moves need teach mode")

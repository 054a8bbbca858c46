"""Simulator core at the protocol level: real sockets, raw frames, no Textual."""

from __future__ import annotations

import asyncio
import json
import math
import socket

import pytest

from protocol.catalog import CATALOG
from protocol.frames import FrameDecoder, encode_frame
from pendant_tui.simulator import EmbeddedSimulator, MotionError, MotionStopped, SimConfig, Simulator
from pendant_tui.simulator import control

JOG_TIMEOUT = 0.2


class Link:
    """A raw pendant connection: sends frames by name, collects every inbound frame."""

    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        self.reader, self.writer = reader, writer
        self.decoder = FrameDecoder()
        self.frames: list = []
        self.cursor = 0
        self.consumed: set[int] = set()  # frames already returned by expect/ask
        self.closed = asyncio.Event()
        self._new = asyncio.Event()
        self._task = asyncio.get_running_loop().create_task(self._read())

    @classmethod
    async def open(cls, port: int) -> "Link":
        r, w = await asyncio.open_connection("127.0.0.1", port)
        return cls(r, w)

    async def _read(self) -> None:
        try:
            while True:
                data = await self.reader.read(65536)
                if not data:
                    break
                self.frames += self.decoder.feed(data)
                self._new.set()
        except (ConnectionError, OSError):
            pass
        finally:
            self.closed.set()
            self._new.set()

    async def send(self, name: str, payload=None) -> None:
        self.writer.write(encode_frame(CATALOG.code(name), payload))
        await self.writer.drain()

    async def expect(self, name: str, timeout: float = 2.0, where=None, start: int | None = None):
        """The payload of the next frame ``name`` (after the cursor) matching ``where``; moves the cursor.

        With ``start``, searches from that index and leaves the cursor alone."""
        if start is not None:
            saved, self.cursor = self.cursor, start
            try:
                return await self.expect(name, timeout, where)
            finally:
                self.cursor = saved
        code = CATALOG.code(name)
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while True:
            for i in range(self.cursor, len(self.frames)):
                f = self.frames[i]
                if f.command == code and i not in self.consumed:
                    payload = f.json() if f.is_json() else f.data
                    if where is None or where(payload):
                        self.consumed.add(i)
                        self.cursor = i + 1
                        return payload
            left = deadline - loop.time()
            if left <= 0 or self.closed.is_set():
                raise AssertionError(f"no {name} within {timeout}s; got {[f.name for f in self.frames[self.cursor:]]}")
            self._new.clear()
            try:
                await asyncio.wait_for(self._new.wait(), left)
            except asyncio.TimeoutError:
                pass

    async def ask(self, name: str, payload, reply: str, timeout: float = 2.0):
        """Send a query and wait for its reply (pushes before it stay unread for ``expect``)."""
        start = len(self.frames)
        await self.send(name, payload)
        return await self.expect(reply, timeout, start=start)

    def skip(self) -> None:
        self.cursor = len(self.frames)

    def seen(self, name: str, since: int = 0) -> list:
        code = CATALOG.code(name)
        return [f.json() for f in self.frames[since:] if f.command == code]

    async def close(self) -> None:
        self.writer.close()
        self._task.cancel()


def make_config(tmp_path, **kw) -> SimConfig:
    base = dict(port=0, file_port=0, state_dir=tmp_path / "state", jog_timeout=JOG_TIMEOUT)
    base.update(kw)
    return SimConfig(**base)


@pytest.fixture
async def sim(tmp_path):
    s = Simulator(make_config(tmp_path))
    await s.start()
    yield s
    await s.stop()


@pytest.fixture
async def link(sim):
    lk = await Link.open(sim.port)
    yield lk
    await lk.close()


async def bring_up(link: Link, speed: int = 100) -> None:
    await link.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    await link.send("DEADMAN_STATUS_SET", {"deadman": 1})
    await link.expect("SERVO_STATUS_RESPOND", where=lambda p: p["status"] == 3)
    await link.send("SPEED_SET", {"robot": 1, "speed": speed})
    if speed != 10:
        await link.expect("SPEED_RESPOND")


async def pos(link: Link, coord: int) -> list[float]:
    p = await link.ask("CURRENTPOS_INQUIRE", {"robot": 1, "coord": coord}, "CURRENTPOS_RESPOND")
    return p["posDeg"]


async def warnings(link: Link, timeout: float = 1.0) -> str:
    p = await link.expect("WARING_CODE", timeout)
    return p["data"]


# --- bring-up and the state machine ------------------------------------------------------------------------


async def test_bring_up_to_servo_running(sim, link):
    assert await link.ask("SERVO_STATUS_INQUIRE", {"robot": 1}, "SERVO_STATUS_RESPOND") == {"mode": 0, "robot": 1, "status": 0}
    assert await link.ask("OPERATION_MODE_INQUIRE", None, "OPERATION_MODE_RESPOND") == {"mode": 0}
    await link.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    assert (await link.expect("SERVO_STATUS_RESPOND"))["status"] == 1
    await link.send("DEADMAN_STATUS_SET", {"deadman": 1})
    assert await link.expect("DEADMAN_STATUS_RESPOND") == {"deadman": 1}
    assert (await link.expect("SERVO_STATUS_RESPOND"))["status"] == 3
    assert (await link.ask("DEADMAN_STATUS_INQUIRE", None, "DEADMAN_STATUS_RESPOND")) == {"deadman": 1}
    # releasing the deadman: running -> ready
    await link.send("DEADMAN_STATUS_SET", {"deadman": 0})
    assert (await link.expect("SERVO_STATUS_RESPOND"))["status"] == 1


async def test_servo_refusals_and_fault_reset(sim, link):
    await link.send("SERVO_STATUS_SET", {"robot": 1, "status": 3})
    assert "only be set to 0" in await warnings(link)
    assert sim.robot(1).servo == 0
    sim.fault("servo-error")
    assert (await link.expect("SERVO_STATUS_RESPOND"))["status"] == 2
    assert "servo error" in (await link.expect("ERROR_CODE"))["data"]
    await link.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    assert "fault reset" in await warnings(link)
    assert sim.robot(1).servo == 2
    reply = await link.ask("FAULT_RESET", {"robot": 1}, "FAULT_RESET_RESPOND")
    assert reply == {"clearErrflag": True, "robot": 1}
    assert sim.robot(1).servo == 0


async def test_mode_change_drops_deadman_and_running_servo(sim, link):
    await bring_up(link)
    link.skip()
    await link.send("OPERATION_MODE_SET", {"mode": 2})
    assert await link.expect("OPERATION_MODE_RESPOND") == {"mode": 2}
    assert await link.expect("DEADMAN_STATUS_RESPOND") == {"deadman": 0}
    assert (await link.expect("SERVO_STATUS_RESPOND"))["status"] == 1
    await link.send("OPERATION_MODE_SET", {"mode": 9})
    assert "operation mode must be" in await warnings(link)


async def test_speed_coord_tool_user_changes_are_pushed(sim, link):
    await link.send("SPEED_SET", {"robot": 1, "speed": "55"})  # numbers arrive as strings too
    assert await link.expect("SPEED_RESPOND") == {"robot": 1, "speed": 55}
    await link.send("SPEED_SET", {"robot": 1, "speed": 104})
    assert "speed must be" in await warnings(link)
    await link.send("COORD_MODE_SET", {"robot": 1, "coord": 1})
    assert await link.expect("COORD_MODE_RESPOND") == {"coord": 1, "robot": 1}
    await link.send("TOOLNUMBER_SWITCH", {"robot": 1, "curToolNum": 2})
    assert await link.expect("TOOLNUMBER_RESPOND") == {"curToolNum": 2, "robot": 1}
    await link.send("USERCOORDINATE_SWITCH", {"robot": 1, "userNum": 3})
    assert await link.expect("USERCOORDINATE_RESPOND") == {"curUserNum": 3, "robot": 1}
    assert await link.ask("TOOLNUMBER_INQUIRE", {"robot": 1}, "TOOLNUMBER_RESPOND") == {"curToolNum": 2, "robot": 1}


async def test_heartbeat_is_echoed(sim, link):
    assert await link.ask("HEARTBEAT_RECV", {"time": 1765650000123}, "HEARTBEAT_SEND") == {"time": 1765650000123}


async def test_connect_time_queries_all_answer(sim, link):
    for inquire, reply in [("VERSIONNUM_INQUIRE", "VERSIONNUM_RESPOND"), ("ROBOT_SUM_INQUIRE", "ROBOT_SUM_RESPOND"),
                           ("ROBOT_INQUIRE", "ROBOT_RESPOND"), ("ROBOT_TYPE_INQUIRE", "ROBOT_TYPE_RESPOND"),
                           ("CONTROLLER_LIMIT_INQUIRE", "CONTROLLER_LIMIT_RESPOND"),
                           ("PROGRAMRUN_STATUS_INQUIRE", "PROGRAMRUN_STATUS_RESPOND"),
                           ("USERCOORDINATE_INQUIRE", "USERCOORDINATE_RESPOND"), ("COORD_MODE_INQUIRE", "COORD_MODE_RESPOND")]:
        payload = await link.ask(inquire, {"robot": 1}, reply)
        assert isinstance(payload, dict) and payload, inquire
    limits = await link.ask("CONTROLLER_LIMIT_INQUIRE", None, "CONTROLLER_LIMIT_RESPOND")
    assert limits["robotsum"] == 1 and limits["robottype"]["R_GENERAL_6S"] is True


# --- reply style ---------------------------------------------------------------------------------------------


async def test_reply_style_compact_sorted_newline_doubles(sim, link):
    await link.ask("CURRENTPOS_INQUIRE", {"coord": 1, "robot": 1}, "CURRENTPOS_RESPOND")
    raw = next(f.data for f in reversed(link.frames) if f.name == "CURRENTPOS_RESPOND")
    assert raw.endswith(b"\n") and b" " not in raw
    doc = json.loads(raw)
    assert raw == json.dumps(doc, separators=(",", ":"), sort_keys=True, ensure_ascii=False).encode() + b"\n"
    assert b"349.0," in raw  # whole doubles keep their .0


async def test_messages_in_chinese_are_raw_utf8(tmp_path):
    s = Simulator(make_config(tmp_path, language="zh"))
    await s.start()
    lk = await Link.open(s.port)
    try:
        await lk.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
        await lk.expect("WARING_CODE")
        raw = next(f.data for f in lk.frames if f.name == "WARING_CODE")
        assert "点动被拒绝".encode("utf-8") in raw and b"\\u" not in raw
        payload = json.loads(raw)
        assert set(payload) == {"code", "data", "kind", "robot"} and payload["kind"] == 1
    finally:
        await lk.close()
        await s.stop()


async def test_bad_frames_are_dropped_and_stream_recovers(sim, link):
    good = encode_frame(CATALOG.code("HEARTBEAT_RECV"), {"time": 7})
    bad = bytearray(encode_frame(CATALOG.code("HEARTBEAT_RECV"), {"time": 8}))
    bad[-1] ^= 0xFF
    link.writer.write(b"\x00\x4e\x4egarbage" + bytes(bad) + good)
    await link.writer.drain()
    assert await link.expect("HEARTBEAT_SEND") == {"time": 7}
    await asyncio.sleep(0.1)
    assert link.seen("HEARTBEAT_SEND") == [{"time": 7}]


# --- jogging -------------------------------------------------------------------------------------------------


async def hold(link: Link, axis: int, direction: int, seconds: float, every: float = 0.05) -> None:
    loop = asyncio.get_running_loop()
    end = loop.time() + seconds
    while loop.time() < end:
        await link.send("JOG_OPERATION_MOVE", {"axis": axis, "direction": direction})
        await asyncio.sleep(every)


async def test_joint_jog_moves_and_stops_on_0x2902(sim, link):
    await bring_up(link)
    before = await pos(link, 0)
    await hold(link, 2, 1, 0.3)
    await link.send("JOG_OPERATION_STOP", {"axis": 2})
    await asyncio.sleep(0.05)
    after = await pos(link, 0)
    assert after[1] > before[1] + 2.0
    assert after[0] == before[0] and after[2:] == before[2:]
    await asyncio.sleep(0.15)
    assert await pos(link, 0) == after  # stopped at once, not by the watchdog later
    # negative direction, as a gamepad float
    await hold(link, 2, -1, 0.2)
    await link.send("JOG_OPERATION_STOP", {})
    await asyncio.sleep(0.05)
    assert (await pos(link, 0))[1] < after[1]


async def test_jog_watchdog_stops_without_refresh(sim, link):
    await bring_up(link)
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    await asyncio.sleep(JOG_TIMEOUT + 0.15)
    assert not sim.motion.is_moving(1)
    stopped = await pos(link, 0)
    assert stopped[0] > 0
    await asyncio.sleep(0.15)
    assert await pos(link, 0) == stopped


async def test_cartesian_jog_moves_along_base_x(sim, link):
    await bring_up(link)
    await link.send("COORD_MODE_SET", {"robot": 1, "coord": 1})
    start = await pos(link, 1)
    await hold(link, 1, 1, 0.3)
    await link.send("JOG_OPERATION_STOP", {"axis": 1})
    await asyncio.sleep(0.05)
    end = await pos(link, 1)
    assert end[0] > start[0] + 5
    assert abs(end[1] - start[1]) < 0.05 and abs(end[2] - start[2]) < 0.05
    for i in (3, 4, 5):
        assert abs(math.remainder(end[i] - start[i], 360)) < 0.01
    # -Z
    await hold(link, 3, -1, 0.2)
    await link.send("JOG_OPERATION_STOP", {"axis": 3})
    await asyncio.sleep(0.05)
    low = await pos(link, 1)
    assert low[2] < end[2] - 2 and abs(low[0] - end[0]) < 0.05


async def test_tool_frame_and_tool_offset(sim, link):
    await bring_up(link)
    home_tcp = await pos(link, 1)
    await link.send("TOOLPARAMETER_SET", {"toolNum": 1, "tool": {"note": "torch", "x": 0, "y": 0, "z": 100, "A": 0, "B": 0, "C": 0}})
    stored = await link.expect("TOOLPARAMETER_RESPOND")
    assert stored["tool"]["z"] == 100.0 and stored["tool"]["note"] == "torch"
    await link.send("TOOLNUMBER_SWITCH", {"robot": 1, "curToolNum": 1})
    await link.expect("TOOLNUMBER_RESPOND")
    with_tool = await pos(link, 1)
    # the flange points down at home, so a 100 mm tool puts the TCP 100 mm lower
    assert with_tool[2] == pytest.approx(home_tcp[2] - 100, abs=1e-3)
    await link.send("COORD_MODE_SET", {"robot": 1, "coord": 2})
    await hold(link, 3, 1, 0.25)  # tool +Z = base -Z here
    await link.send("JOG_OPERATION_STOP", {})
    await asyncio.sleep(0.05)
    moved = await pos(link, 1)
    assert moved[2] < with_tool[2] - 2
    assert abs(moved[0] - with_tool[0]) < 0.05 and abs(moved[1] - with_tool[1]) < 0.05
    assert (await link.ask("TOOLPARAMETER_INQUIRE", {"toolNum": 1}, "TOOLPARAMETER_RESPOND"))["tool"]["z"] == 100.0


async def test_user_frame_jog_and_position(sim, link):
    await bring_up(link)
    # user frame 1: origin at (300, 0, 0), rotated +90 deg about Z (user X = base Y)
    await link.send("USERPARAMETER_SET", {"userNum": 1, "pos": [300, 0, 0, 0, 0, 90]})
    await link.expect("USERPOSDATA_RESPOND")
    await link.send("USERCOORDINATE_SWITCH", {"robot": 1, "userNum": 1})
    await link.send("COORD_MODE_SET", {"robot": 1, "coord": 3})
    await link.expect("COORD_MODE_RESPOND")
    base = await pos(link, 1)
    user = await pos(link, 3)
    assert user[0] == pytest.approx(0.0, abs=1e-3) and user[1] == pytest.approx(-(base[0] - 300), abs=1e-3)
    assert user[2] == pytest.approx(base[2], abs=1e-3)
    await hold(link, 1, 1, 0.25)  # user +X
    await link.send("JOG_OPERATION_STOP", {})
    await asyncio.sleep(0.05)
    after = await pos(link, 1)
    assert after[1] > base[1] + 2 and abs(after[0] - base[0]) < 0.05
    data = await link.ask("USERPOSDATA_INQUIRE", {"userNum": 1, "inquire": "Calibration"}, "USERPOSDATA_RESPOND")
    assert data["pos"] == [300.0, 0.0, 0.0, 0.0, 0.0, 90.0] and data["status"] is True


async def test_jog_refusals_say_why(sim, link):
    # servo stopped; a held key (refreshes) gives one warning, not one per refresh
    await hold(link, 1, 1, 0.3)
    assert "servo is stopped" in await warnings(link)
    await asyncio.sleep(0.05)
    assert len(link.seen("WARING_CODE")) == 1
    await link.send("JOG_OPERATION_STOP", {"axis": 1})  # released: the next press is judged again
    # servo ready, deadman not held
    await link.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    assert "deadman" in await warnings(link)
    await link.send("JOG_OPERATION_STOP", {})
    await link.send("DEADMAN_STATUS_SET", {"deadman": 1})
    await link.expect("SERVO_STATUS_RESPOND", where=lambda p: p["status"] == 3)
    for axis, text in [(7, "no J7"), (8, "external axis 8 is not configured"), (0, "no axis 0")]:
        await link.send("JOG_OPERATION_MOVE", {"axis": axis, "direction": 1})
        assert text in await warnings(link)
    await link.send("COORD_MODE_SET", {"robot": 1, "coord": 1})
    await link.send("JOG_OPERATION_MOVE", {"axis": 7, "direction": 1})
    assert "psi" in await warnings(link)
    # run mode: no jogging
    await link.send("OPERATION_MODE_SET", {"mode": 2})
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    assert "teach mode" in await warnings(link)
    assert sim.robot(1).joints == [0.0] * 6


async def test_stop_all_releases_a_refused_press_in_teach_mode(sim, link):
    # Regression: 0x2902 {} in teach mode left a refused press latched, so pressing the same key
    # again within the watchdog (deadman now held) neither moved nor said why.
    await link.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    assert "deadman" in await warnings(link)
    await link.send("JOG_OPERATION_STOP", {})  # the key released
    await link.send("DEADMAN_STATUS_SET", {"deadman": 1})
    await link.expect("SERVO_STATUS_RESPOND", where=lambda p: p["status"] == 3)
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})  # a new press at once
    await asyncio.sleep(0.05)
    assert sim.motion.is_moving(1)
    await link.send("JOG_OPERATION_STOP", {})


async def test_inching_one_step_per_press(sim, link):
    await bring_up(link, speed=101)
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})  # a refresh while held: no new step
    await asyncio.sleep(0.05)
    assert (await pos(link, 0))[0] == pytest.approx(0.1)
    await link.send("JOG_OPERATION_STOP", {"axis": 1})
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    await link.send("JOG_OPERATION_STOP", {"axis": 1})
    assert (await pos(link, 0))[0] == pytest.approx(0.2)
    await link.send("SPEED_SET", {"robot": 1, "speed": 103})
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": -1})
    await link.send("JOG_OPERATION_STOP", {"axis": 1})
    assert (await pos(link, 0))[0] == pytest.approx(0.199)
    # after the watchdog gap, the next 0x2901 is a new press
    await link.send("SPEED_SET", {"robot": 1, "speed": 102})
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    await asyncio.sleep(JOG_TIMEOUT + 0.1)
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    assert (await pos(link, 0))[0] == pytest.approx(0.219)
    # Cartesian inching: 0.01 mm
    await link.send("JOG_OPERATION_STOP", {})
    await link.send("COORD_MODE_SET", {"robot": 1, "coord": 1})
    x0 = (await pos(link, 1))[0]
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    assert (await pos(link, 1))[0] == pytest.approx(x0 + 0.01, abs=1e-5)


async def test_soft_limit_stops_jog_with_warning(sim, link):
    await bring_up(link)
    await link.send("JOINTPARAMETER_SET", {"Joint": {"AxisNum": 1, "PosSWLimit": 3.0, "NegSWLimit": -170.0}})
    reply = await link.expect("JOINTPARAMETER_RESPOND")
    assert reply["Joint"]["PosSWLimit"] == 3.0
    await hold(link, 1, 1, 0.5)
    text = await warnings(link)
    assert "soft limit" in text
    assert (await pos(link, 0))[0] == pytest.approx(3.0)
    assert len(link.seen("WARING_CODE")) == 1  # the key stayed held: one warning
    await link.send("JOG_OPERATION_STOP", {})
    await hold(link, 1, -1, 0.1)  # away from the limit is allowed
    await link.send("JOG_OPERATION_STOP", {})
    assert (await pos(link, 0))[0] < 3.0
    # an invalid joint parameter changes nothing
    await link.send("JOINTPARAMETER_SET", {"Joint": {"AxisNum": 1, "PosSWLimit": -200.0}})
    assert "NegSWLimit" in (await link.expect("ERROR_CODE"))["data"]
    assert (await link.ask("JOINTPARAMETER_INQUIRE", {"AxisNum": 1}, "JOINTPARAMETER_RESPOND"))["Joint"]["PosSWLimit"] == 3.0


async def test_jog_speed_parameter_takes_effect(sim, link):
    await bring_up(link)
    await link.send("JOG_JOINTPARAMETER_SET", {"AxisNum": 6, "MaxSpeed": 200, "MaxAcc": 5000})
    assert (await link.expect("JOG_JOINTPARAMETER_RESPOND"))["MaxSpeed"] == 200.0
    await hold(link, 6, 1, 0.3)
    await hold(link, 5, 1, 0.3)
    await link.send("JOG_OPERATION_STOP", {})
    j = await pos(link, 0)
    assert j[5] > 2.5 * j[4]  # J6 at 200 deg/s, J5 at the default 45


async def test_dh_change_moves_the_tcp(sim, link):
    before = await pos(link, 1)
    await link.send("DHPARAMETER_SET", {"Link": {"axis6": {"d": 178.5}}})
    await link.expect("DHPARAMETER_RESPOND")
    after = await pos(link, 1)
    assert after[2] == pytest.approx(before[2] - 100.0, abs=1e-6)


# --- direct moves ----------------------------------------------------------------------------------------------


async def test_movej_reaches_target_with_status_pushes(sim, link):
    await bring_up(link)
    link.skip()
    await link.send("ROBOTMOVEJOINT", {"robot": 1, "vel": 100, "coord": 0, "pos": [10, 5, -5, 20, 10, 30]})
    assert await link.expect("PROGRAMRUN_STATUS_RESPOND") == {"robot": 1, "status": 2}
    await asyncio.sleep(0.05)
    mid = await pos(link, 0)
    assert 0 < mid[5] < 30  # on its way
    assert await link.expect("PROGRAMRUN_STATUS_RESPOND", timeout=3) == {"robot": 1, "status": 0}
    assert await pos(link, 0) == pytest.approx([10, 5, -5, 20, 10, 30])


async def test_movel_is_straight_and_reaches_target(sim, link):
    await bring_up(link)
    start = await pos(link, 1)
    target = [start[0] + 60, start[1] - 40, start[2] - 30, start[3], start[4], start[5]]
    await link.send("ROBOTMOVELINEAR", {"robot": 1, "vel": 500, "coord": 1, "pos": target})
    await link.expect("PROGRAMRUN_STATUS_RESPOND", where=lambda p: p["status"] == 2)
    samples = []
    while sim.motion.is_moving(1):
        samples.append(await pos(link, 1))
        await asyncio.sleep(0.02)
    await link.expect("PROGRAMRUN_STATUS_RESPOND", where=lambda p: p["status"] == 0)
    end = await pos(link, 1)
    assert end[:3] == pytest.approx(target[:3], abs=1e-3)
    d = [b - a for a, b in zip(start[:3], target[:3])]
    norm = math.sqrt(sum(x * x for x in d))
    assert len(samples) >= 2
    for p in samples:
        v = [b - a for a, b in zip(start[:3], p[:3])]
        cross = [v[1] * d[2] - v[2] * d[1], v[2] * d[0] - v[0] * d[2], v[0] * d[1] - v[1] * d[0]]
        assert math.sqrt(sum(x * x for x in cross)) / norm < 0.05  # distance from the line, mm


async def test_movec_passes_the_arc_and_reaches_end(sim, link):
    await bring_up(link)
    s = await pos(link, 1)
    via = [s[0] + 50, s[1] + 50, s[2], s[3], s[4], s[5]]
    end = [s[0] + 100, s[1], s[2], s[3], s[4], s[5]]
    await link.send("ROBOTMOVECIRULAR", {"robot": 1, "vel": 800, "coord": 1, "posOne": via, "posTwo": end})
    await link.expect("PROGRAMRUN_STATUS_RESPOND", where=lambda p: p["status"] == 2)
    radii = []
    while sim.motion.is_moving(1):
        p = await pos(link, 1)
        radii.append(math.hypot(p[0] - (s[0] + 50), p[1] - s[1]))
        await asyncio.sleep(0.02)
    await link.expect("PROGRAMRUN_STATUS_RESPOND", where=lambda p: p["status"] == 0)
    assert (await pos(link, 1))[:3] == pytest.approx(end[:3], abs=1e-3)
    assert radii and all(abs(r - 50) < 0.05 for r in radii)


async def test_unreachable_and_refused_moves(sim, link):
    await link.send("ROBOTMOVEJOINT", {"robot": 1, "vel": 50, "coord": 0, "pos": [10, 0, 0, 0, 0, 0]})
    assert "servo is not running" in await warnings(link)
    await bring_up(link)
    link.skip()
    await link.send("ROBOTMOVELINEAR", {"robot": 1, "vel": 100, "coord": 1, "pos": [3000, 0, 500, 180, 0, 0]})
    assert "unreachable" in await warnings(link)
    await link.send("ROBOTMOVEJOINT", {"robot": 1, "vel": 50, "coord": 0, "pos": [400, 0, 0, 0, 0, 0]})
    assert "soft limit" in await warnings(link)
    await link.send("ROBOTMOVECIRULAR", {"robot": 1, "vel": 100, "coord": 1, "posOne": [349, 0, 583, 180, 0, 0],
                                         "posTwo": [349, 0, 583, 180, 0, 0]})
    assert "one line" in await warnings(link)
    await asyncio.sleep(0.05)
    assert link.seen("PROGRAMRUN_STATUS_RESPOND") == []  # nothing started
    assert sim.robot(1).joints == [0.0] * 6


async def test_go_home_and_stop_all_interrupts_a_move(sim, link):
    await bring_up(link)
    await link.send("ROBOTMOVEJOINT", {"robot": 1, "vel": 100, "coord": 0, "pos": [30, 10, 10, 0, 0, 0]})
    await link.expect("PROGRAMRUN_STATUS_RESPOND", timeout=3, where=lambda p: p["status"] == 0)
    await link.send("SPEED_SET", {"robot": 1, "speed": 100})
    await link.send("GO_HOME", {"robot": 1, "type": 0})
    await link.expect("PROGRAMRUN_STATUS_RESPOND", where=lambda p: p["status"] == 2)
    await link.expect("PROGRAMRUN_STATUS_RESPOND", timeout=3, where=lambda p: p["status"] == 0)
    assert await pos(link, 0) == pytest.approx([0.0] * 6, abs=1e-9)
    await link.send("ROBOTMOVEJOINT", {"robot": 1, "vel": 5, "coord": 0, "pos": [90, 0, 0, 0, 0, 0]})
    await link.expect("PROGRAMRUN_STATUS_RESPOND", where=lambda p: p["status"] == 2)
    await asyncio.sleep(0.1)
    await link.send("JOG_OPERATION_STOP", {})
    await link.expect("PROGRAMRUN_STATUS_RESPOND", where=lambda p: p["status"] == 0)
    held = await pos(link, 0)
    assert 0 < held[0] < 90
    await asyncio.sleep(0.1)
    assert await pos(link, 0) == held


async def test_a_stop_sent_after_a_move_wins_even_in_the_same_read(sim, link):
    # Regression: move handlers run as tasks, after every frame of the same read; a 0x2902 {}
    # sent right after a MOVJ ran first, then the MOVJ started anyway and the robot moved.
    await bring_up(link)
    move = encode_frame(CATALOG.code("ROBOTMOVEJOINT"), {"robot": 1, "vel": 100, "coord": 0, "pos": [30, 0, 0, 0, 0, 0]})
    home = encode_frame(CATALOG.code("GO_HOME"), {"robot": 1, "type": 0})
    stop = encode_frame(CATALOG.code("JOG_OPERATION_STOP"), {})
    for first in (move, home):
        link.writer.write(first + stop)
        await link.writer.drain()
        assert "not started: a stop came after it" in await warnings(link)
        await asyncio.sleep(0.1)
        assert not sim.motion.is_moving(1) and sim.robot(1).joints == [0.0] * 6
    # a move sent after the stop still runs
    link.writer.write(stop + move)
    await link.writer.drain()
    await link.expect("PROGRAMRUN_STATUS_RESPOND", where=lambda p: p["status"] == 2)
    await link.send("JOG_OPERATION_STOP", {})


# --- motion API (for the job runner) ---------------------------------------------------------------------------


async def test_motion_api_moves_refusals_and_cancel(sim):
    with pytest.raises(MotionError) as err:
        await sim.motion.move_joint(1, [10, 0, 0, 0, 0, 0], 100)
    assert "servo" in err.value.text_en and err.value.text_zh
    sim.set_servo(1, 3)
    await sim.motion.move_joint(1, [5, 5, 5, 5, 5, 5], 100)
    assert sim.robot(1).joints == pytest.approx([5.0] * 6)
    pose = sim.kin(1).fk([0.0] * 6)
    await sim.motion.move_linear(1, pose, 1000)
    assert sim.robot(1).joints == pytest.approx([0.0] * 6, abs=1e-3)
    task = asyncio.ensure_future(sim.motion.move_joint(1, [90, 0, 0, 0, 0, 0], 5))
    await asyncio.sleep(0.1)
    assert sim.motion.is_moving(1)
    task.cancel()
    with pytest.raises(asyncio.CancelledError):
        await task
    assert not sim.motion.is_moving(1)
    moving = asyncio.ensure_future(sim.motion.move_joint(1, [90, 0, 0, 0, 0, 0], 5))
    await asyncio.sleep(0.05)
    sim.set_servo(1, 1)  # servo off stops the move
    with pytest.raises(MotionStopped):
        await moving
    with pytest.raises(MotionError):
        sim.motion.to_joints(1, [5000, 0, 0, 0, 0, 0], 1)


# --- IO --------------------------------------------------------------------------------------------------------


async def test_io_set_push_and_outside_inputs(sim, link):
    await link.send("GPIO_DOUT_SET", {"port": 5, "status": 1.0})
    dout = await link.expect("GPIO_DOUT_RESPOND")
    assert len(dout["status"]) == 16 and dout["status"][4] == 1
    sim.set_din(3, 1)
    assert (await link.expect("GPIO_DIN_RESPOND"))["status"][2] == 1
    ain = await link.ask("ANALOG_IN_INQUIRE", None, "ANALOG_IN_RESPOND")
    assert ain["value"][4:] == [-1.0] * 12 and len(ain["value"]) == 16
    await link.send("ANALOG_OUT_SET", {"port": 2, "value": 1.33})
    assert (await link.expect("ANALOG_OUT_RESPOND"))["value"][1] == 1.33
    await link.send("GPIO_DOUT_SET", {"port": 40, "status": 1})
    assert "does not exist" in await warnings(link)
    # Regression: a missing level was reported in float()'s words ("... not 'NoneType'")
    for bad in ({"port": 2}, {"port": 2, "status": "half"}):
        await link.send("GPIO_DOUT_SET", bad)
        text = await warnings(link)
        assert "level must be 0/1" in text and "float" not in text
    # the control socket (what pendant sim-io uses)
    answer = await control.request("127.0.0.1", sim.control_port, {"op": "ain", "port": 1, "value": 2.5})
    assert answer["ok"] and sim.io.ain[0] == 2.5
    # Regression: nan was stored and answered as NaN, which is not JSON
    for bad in ("nan", "inf"):
        answer = await control.request("127.0.0.1", sim.control_port, {"op": "ain", "port": 1, "value": float(bad)})
        assert not answer["ok"] and "finite" in answer["error"]
    assert sim.io.ain[0] == 2.5
    await link.send("ANALOG_IN_INQUIRE", {"robot": 1})
    assert (await link.expect("ANALOG_IN_RESPOND"))["value"][0] == 2.5
    bad = await control.request("127.0.0.1", sim.control_port, {"op": "din", "port": 99, "value": 1})
    assert not bad["ok"] and "does not exist" in bad["error"]
    # WAIT support: wait_for wakes on a change
    waiter = asyncio.ensure_future(sim.io.wait_for(lambda: sim.io.din[7] == 1, timeout=2))
    await asyncio.sleep(0.02)
    sim.set_din(8, 1)
    assert await waiter is True
    assert await sim.io.wait_for(lambda: sim.io.din[9] == 1, timeout=0.05) is False


async def test_sim_io_cli(sim):
    from pendant_tui.cli import main

    rc = await asyncio.to_thread(main, ["sim-io", f"127.0.0.1:{sim.control_port}", "din", "4", "1"])
    assert rc == 0 and sim.io.din[3] == 1
    rc = await asyncio.to_thread(main, ["sim-fault", f"127.0.0.1:{sim.control_port}", "alarm", "door", "open"])
    assert rc == 0 and sim.messages[-1]["data"] == "door open"


async def test_io_names(sim, link):
    names = await link.ask("DIN_ANNOTATION_NAME_INQUIRE", None, "DIN_ANNOTATION_NAME_RESPOND")
    assert names["name"] == [""] * 32
    await link.send("DIN_ANNOTATION_NAME_SET", {"name": ["start", "", "clamp"]})
    pushed = await link.expect("DIN_ANNOTATION_NAME_RESPOND")
    assert pushed["name"][:3] == ["start", "", "clamp"] and len(pushed["name"]) == 32


# --- parameter store -------------------------------------------------------------------------------------------


async def test_parameter_store_defaults_set_and_inquire(sim, link):
    # nothing stored: the spec's example
    ip = await link.ask("CONTROLLER_IP_INQUIRE", None, "CONTROLLER_IP_RESPOND")
    assert ip["network"][0]["address"] == "192.168.1.13"
    interp = await link.ask("INTERPOLATION_MODE_INQUIRE", None, "INTERPOLATION_MODE_RESPOND")
    assert interp["stopTime"] == 240
    await link.send("INTERPOLATION_MODE_SET", {"interpolationMethod": 0, "absolutePosResolution": 0.02,
                                               "runDelayTime": 100, "stopTime": 120})
    assert (await link.expect("INTERPOLATION_MODE_RESPOND"))["stopTime"] == 120
    assert (await link.ask("INTERPOLATION_MODE_INQUIRE", None, "INTERPOLATION_MODE_RESPOND"))["runDelayTime"] == 100
    # selectors keep sets apart
    await link.send("USERANNOTATION_SET", {"userNum": 2, "note": "fixture A"})
    await link.send("USERANNOTATION_SET", {"userNum": 3, "note": "fixture B"})
    assert (await link.ask("USERANNOTATION_INQUIRE", {"userNum": 2}, "USERANNOTATION_RESPOND"))["note"] == "fixture A"
    assert (await link.ask("USERANNOTATION_INQUIRE", {"userNum": 3}, "USERANNOTATION_RESPOND"))["note"] == "fixture B"


async def test_invalid_set_changes_nothing_and_names_the_field(sim, link):
    await link.send("TEACHTYPE_SET", {"teachType": 1})
    await link.expect("TEACHTYPE_RESPOND")
    await link.send("TEACHTYPE_SET", {"teachType": 7})
    err = await link.expect("ERROR_CODE")
    assert "teachType" in err["data"] and "nothing changed" in err["data"]
    assert (await link.ask("TEACHTYPE_INQUIRE", None, "TEACHTYPE_RESPOND")) == {"teachType": 1}
    # Regression: an extra key the model lacks (pendants add "robot") refused the whole SET
    await link.send("INTERPOLATION_MODE_SET", {"robot": 1, "interpolationMethod": 0, "absolutePosResolution": 0.02,
                                               "runDelayTime": 100, "stopTime": 77})
    assert (await link.expect("INTERPOLATION_MODE_RESPOND"))["stopTime"] == 77
    await link.send("INTERPOLATION_MODE_SET", {"robot": 1, "stopTime": "soon"})  # a bad known field still refuses
    assert "stopTime" in (await link.expect("ERROR_CODE"))["data"]


# --- persistence -----------------------------------------------------------------------------------------------


async def test_state_survives_a_restart(tmp_path):
    cfg = make_config(tmp_path)
    s = Simulator(cfg)
    await s.start()
    lk = await Link.open(s.port)
    await bring_up(lk)
    await lk.send("ROBOTMOVEJOINT", {"robot": 1, "vel": 100, "coord": 0, "pos": [12, 3, 4, 5, 6, 7]})
    await lk.expect("PROGRAMRUN_STATUS_RESPOND", timeout=3, where=lambda p: p["status"] == 0)
    await lk.send("TOOLPARAMETER_SET", {"toolNum": 4, "tool": {"x": 1, "y": 2, "z": 30, "A": 0, "B": 0, "C": 0}})
    await lk.send("JOINTPARAMETER_SET", {"Joint": {"AxisNum": 2, "PosSWLimit": 100.0, "NegSWLimit": -100.0}})
    await lk.send("INTERPOLATION_MODE_SET", {"interpolationMethod": 0, "absolutePosResolution": 0.02, "runDelayTime": 100, "stopTime": 99})
    await lk.send("GPIO_DOUT_SET", {"port": 2, "status": 1})
    await lk.send("SPEED_SET", {"robot": 1, "speed": 42})
    await lk.expect("SPEED_RESPOND", where=lambda p: p["speed"] == 42)
    await lk.close()
    await s.stop()

    s2 = Simulator(cfg)
    await s2.start()
    lk2 = await Link.open(s2.port)
    try:
        assert (await pos(lk2, 0)) == pytest.approx([12, 3, 4, 5, 6, 7])
        assert (await lk2.ask("TOOLPARAMETER_INQUIRE", {"toolNum": 4}, "TOOLPARAMETER_RESPOND"))["tool"]["z"] == 30.0
        assert s2.robot(1).axis[1].pos_limit == 100.0
        assert (await lk2.ask("INTERPOLATION_MODE_INQUIRE", None, "INTERPOLATION_MODE_RESPOND"))["stopTime"] == 99
        assert (await lk2.ask("GPIO_DOUT_INQUIRE", None, "GPIO_DOUT_RESPOND"))["status"][1] == 1
        assert (await lk2.ask("SPEED_INQUIRE", {"robot": 1}, "SPEED_RESPOND"))["speed"] == 42
        # a power-up never starts with the servo on
        assert (await lk2.ask("SERVO_STATUS_INQUIRE", {"robot": 1}, "SERVO_STATUS_RESPOND"))["status"] == 0
    finally:
        await lk2.close()
        await s2.stop()


# --- faults, link loss, one pendant ---------------------------------------------------------------------------------


async def test_fault_silence_and_delay(sim, link):
    sim.fault("silence", 0.3)
    await link.send("HEARTBEAT_RECV", {"time": 1})
    await asyncio.sleep(0.15)
    assert link.seen("HEARTBEAT_SEND") == []
    await asyncio.sleep(0.25)
    assert await link.ask("HEARTBEAT_RECV", {"time": 2}, "HEARTBEAT_SEND") == {"time": 2}
    assert link.seen("HEARTBEAT_SEND") == [{"time": 2}]  # what arrived during the silence was never answered
    sim.fault("delay", 0.25)
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    await link.ask("HEARTBEAT_RECV", {"time": 3}, "HEARTBEAT_SEND")
    assert loop.time() - t0 >= 0.2
    sim.fault("delay", 0)
    # Regression: a negative time was taken ("silent for -1s", nothing happened); now refused
    for kind, arg in [("silence", -1), ("delay", "inf"), ("delay", "soon")]:
        with pytest.raises(ValueError, match=f"{kind} "):
            sim.fault(kind, arg)
    bad = await control.request("127.0.0.1", sim.control_port, {"op": "fault", "kind": "silence", "arg": -2})
    assert not bad["ok"] and "0..3600" in bad["error"]
    assert not sim.faults.silent() and sim.faults.delay == 0


async def test_fault_garbage_then_frames_still_decode(sim, link):
    await control.request("127.0.0.1", sim.control_port, {"op": "fault", "kind": "garbage"})
    assert await link.ask("HEARTBEAT_RECV", {"time": 5}, "HEARTBEAT_SEND") == {"time": 5}
    assert link.decoder.stats.bad_crc >= 1 and link.decoder.stats.skipped_bytes > 0
    assert link.seen("SERVO_STATUS_RESPOND") == []  # the bad-CRC frame was not delivered


async def test_fault_drop_stops_motion_and_drops_deadman(sim, link):
    await bring_up(link)
    await link.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    await asyncio.sleep(0.05)
    assert sim.motion.is_moving(1)
    sim.fault("drop")
    await asyncio.wait_for(link.closed.wait(), 2)
    await asyncio.sleep(0.05)
    assert not sim.motion.is_moving(1)
    assert sim.deadman == 0 and sim.robot(1).servo == 1
    # a new pendant may connect
    lk2 = await Link.open(sim.port)
    assert await lk2.ask("HEARTBEAT_RECV", {"time": 9}, "HEARTBEAT_SEND") == {"time": 9}
    await lk2.close()


async def test_link_timeout_stops_motion(tmp_path):
    s = Simulator(make_config(tmp_path, link_timeout=0.4, jog_timeout=5.0))
    await s.start()
    lk = await Link.open(s.port)
    try:
        await bring_up(lk)
        await lk.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
        await asyncio.sleep(0.1)
        assert s.motion.is_moving(1)  # the long jog watchdog would not stop it
        await lk.expect("DEADMAN_STATUS_RESPOND", timeout=2, where=lambda p: p["deadman"] == 0)
        assert not s.motion.is_moving(1)
        assert s.robot(1).servo == 1
    finally:
        await lk.close()
        await s.stop()


async def test_second_pendant_is_refused(sim, link):
    assert await link.ask("HEARTBEAT_RECV", {"time": 1}, "HEARTBEAT_SEND") == {"time": 1}
    other = await Link.open(sim.port)
    err = await other.expect("ERROR_CODE")
    assert "another pendant" in err["data"]
    await asyncio.wait_for(other.closed.wait(), 2)
    assert sim.refused == 1
    assert await link.ask("HEARTBEAT_RECV", {"time": 2}, "HEARTBEAT_SEND") == {"time": 2}
    await other.close()


# --- robots ------------------------------------------------------------------------------------------------------


async def test_two_robots_switch(tmp_path):
    s = Simulator(make_config(tmp_path, robots=2))
    await s.start()
    lk = await Link.open(s.port)
    try:
        assert (await lk.ask("ROBOT_SUM_INQUIRE", None, "ROBOT_SUM_RESPOND")) == {"sum": 2}
        await lk.send("ROBOT_SWITCH", {"mode": 0, "robot": 2})
        assert await lk.expect("ROBOT_RESPOND") == {"mode": 0, "robot": 2}
        await lk.send("SERVO_STATUS_SET", {"robot": 2, "status": 1})
        await lk.send("DEADMAN_STATUS_SET", {"deadman": 1})
        await lk.expect("SERVO_STATUS_RESPOND", where=lambda p: p["robot"] == 2 and p["status"] == 3)
        await lk.send("SPEED_SET", {"robot": 2, "speed": 100})
        await hold(lk, 1, 1, 0.2)
        await lk.send("JOG_OPERATION_STOP", {})
        assert s.robot(2).joints[0] > 0 and s.robot(1).joints[0] == 0
        await lk.send("ROBOT_SWITCH", {"mode": 0, "robot": 5})
        assert "no robot 5" in await warnings(lk)
    finally:
        await lk.close()
        await s.stop()


async def test_scara_positions_and_cartesian_jog(tmp_path):
    s = Simulator(make_config(tmp_path, robot_type="R_SCARA", preset="ready"))
    await s.start()
    lk = await Link.open(s.port)
    try:
        j = await pos(lk, 0)
        assert len(j) == 6 and j[4:] == [0.0, 0.0]
        await lk.send("SPEED_SET", {"robot": 1, "speed": 100})
        await lk.send("COORD_MODE_SET", {"robot": 1, "coord": 1})
        start = await pos(lk, 1)
        await hold(lk, 2, 1, 0.25)
        await lk.send("JOG_OPERATION_STOP", {})
        end = await pos(lk, 1)
        assert end[1] > start[1] + 2 and abs(end[0] - start[0]) < 0.05 and abs(end[2] - start[2]) < 0.05
        await lk.send("JOG_OPERATION_MOVE", {"axis": 4, "direction": 1})
        assert "SCARA" in await warnings(lk)
        assert (await lk.ask("ROBOT_TYPE_INQUIRE", None, "ROBOT_TYPE_RESPOND"))["robotType"] == "R_SCARA"
    finally:
        await lk.close()
        await s.stop()


async def test_external_axis_jog(tmp_path):
    s = Simulator(make_config(tmp_path, external_axes=1, preset="ready"))
    await s.start()
    lk = await Link.open(s.port)
    try:
        await lk.send("SPEED_SET", {"robot": 1, "speed": 100})
        await hold(lk, 8, 1, 0.2)
        await lk.send("JOG_OPERATION_STOP", {})
        p = await pos(lk, 0)
        assert len(p) == 7 and p[6] > 1 and p[:6] == [0.0] * 6
    finally:
        await lk.close()
        await s.stop()


def test_embedded_simulator_in_a_thread(tmp_path):
    emb = EmbeddedSimulator(make_config(tmp_path, preset="ready"))
    host, port = emb.start()
    try:
        with socket.create_connection((host, port), timeout=2) as sock:
            sock.sendall(encode_frame(CATALOG.code("SERVO_STATUS_INQUIRE"), {"robot": 1}))
            dec = FrameDecoder()
            frames = []
            while not frames:
                frames = dec.feed(sock.recv(4096))
            assert frames[0].name == "SERVO_STATUS_RESPOND" and frames[0].json()["status"] == 3
        emb.call(emb.sim.set_din, 2, 1)
        assert emb.call(lambda: emb.sim.io.din[1]) == 1
    finally:
        emb.stop()
    assert emb._thread is None


async def test_point_conversion_between_frames(sim, link):
    reply = await link.ask("POS_TRANS_COORD", {"robot": 1, "name": "P001", "pos": [0, 0, 0, 0, 0, 0, 0, 0], "targetCoord": 1},
                           "POS_TRANS_COORD_RESPOND")
    assert reply["name"] == "P001" and reply["pos"][:5] == [1.0, 0.0, 349.0, 0.0, 583.0]
    back = await link.ask("POS_TRANS_COORD", {"robot": 1, "name": "P001", "pos": reply["pos"], "targetCoord": 0},
                          "POS_TRANS_COORD_RESPOND")
    assert back["pos"][2:] == pytest.approx([0.0] * 6, abs=1e-4)


async def held_until_stopped(link: Link, name: str, payload, timeout: float = 5.0) -> None:
    """Send ``name`` as a held key does (resent every 50 ms, well within the watchdog) until the
    move it started ends (0x3D03 status 0)."""
    start = len(link.frames)
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while loop.time() < deadline:
        await link.send(name, payload)
        await asyncio.sleep(0.05)
        if any(p.get("status") == 0 for p in link.seen("PROGRAMRUN_STATUS_RESPOND", start)):
            assert any(p.get("status") == 2 for p in link.seen("PROGRAMRUN_STATUS_RESPOND", start))
            link.skip()
            return
    raise AssertionError(f"{name}: the move did not end within {timeout}s")


async def test_go_to_position_and_job_point(sim, link):
    await bring_up(link)
    await held_until_stopped(link, "GO_POSITION", {"robot": 1, "cmd": {"type": 1, "ParaV": {"data": 100, "m_vUnit": 2},
                                                                     "RobotPos": {"ctype": 0, "key": "P0001", "data": [5, 6, 7, 8, 9, 10]}}})
    assert await pos(link, 0) == pytest.approx([5, 6, 7, 8, 9, 10])
    # a point of a job (jobs.py resolves it)
    await link.send("JOBFILE_CREATE", {"robot": 1, "jobName": "GOTO"})
    await link.send("JOB_INSERT_POS", {"robotpos": {"key": "P0007", "ctype": 0, "data": [1, 2, 3, 4, 5, 6]}})
    await held_until_stopped(link, "GO_JOB_POSITION", {"robot": 1, "jobName": "GOTO", "suffixname": ".JBR", "posName": "P0007"})
    assert await pos(link, 0) == pytest.approx([1, 2, 3, 4, 5, 6])
    await link.send("GO_JOB_POSITION", {"robot": 1, "jobName": "GOTO", "posName": "P0099"})
    assert "not found" in await warnings(link)


async def test_motor_values_follow_the_motion(sim, link):
    still = await link.ask("CURRENTVEL_INQUIRE", {"robot": 1}, "CURRENTVEL_RESPOND")
    assert still["vel"] == [0.0] * 6 and len(still["maxVel"]) == 6 and still["maxVel"][0] > 0
    await bring_up(link)
    torque = await link.ask("CURRENTTORQ_INQUIR", {"robot": 1}, "CURRENTTORQ_RESPON")
    assert abs(torque["torq"][1]) > 1 and torque["torq"][0] == 0.0  # gravity on J2, none on J1
    await hold(link, 1, 1, 0.3)
    moving = await link.ask("CURRENTVEL_INQUIRE", {"robot": 1}, "CURRENTVEL_RESPOND")
    load = await link.ask("MOTOR_LOAD_", {"robot": 1}, "MOTOR_LOAD__2A0B")
    track = await link.ask("CURRENTTRACKINGERROR_INQUIRE", {"robot": 1}, "CURRENTTRACKINGERROR_RESPOND")
    await link.send("JOG_OPERATION_STOP", {})
    assert moving["vel"][0] > 100 and moving["vel"][1:] == [0.0] * 5  # rpm through a 1:100 gear
    assert len(load["motorOverload"]) == 6 and load["motorOverload"][1] > 0
    assert track["trackingError"][0] > 0


async def test_isdeg_switches_pos_to_radians(sim, link):
    await bring_up(link)
    await link.send("ISDEG_PARAM_SET", {"isDeg": 0})
    await link.send("ROBOTMOVEJOINT", {"robot": 1, "vel": 100, "coord": 0, "pos": [math.pi / 6, 0, 0, 0, 0, 0]})
    await link.expect("PROGRAMRUN_STATUS_RESPOND", timeout=3, where=lambda p: p["status"] == 0)
    reply = await link.ask("CURRENTPOS_INQUIRE", {"robot": 1, "coord": 0}, "CURRENTPOS_RESPOND")
    assert reply["posDeg"][0] == pytest.approx(30.0) and reply["pos"][0] == pytest.approx(math.pi / 6)
    cart = await link.ask("CURRENTPOS_INQUIRE", {"robot": 1, "coord": 1}, "CURRENTPOS_RESPOND")
    assert cart["pos"][:3] == cart["posDeg"][:3] and cart["pos"][5] == pytest.approx(math.radians(cart["posDeg"][5]))


async def test_positions_are_saved_once_motion_settles(sim, link):
    await bring_up(link)
    await hold(link, 1, 1, 0.15)
    await link.send("JOG_OPERATION_STOP", {})
    # The simulator saves within half a second of settling, without a clean stop (polled: later
    # than that on a loaded machine).
    loop = asyncio.get_running_loop()
    deadline = loop.time() + 3.0
    while True:
        try:
            saved = json.loads((sim.state_dir / "robots.json").read_text())
        except (OSError, ValueError):
            saved = None
        if (saved and saved["1"]["joints"][0] == pytest.approx(sim.robot(1).joints[0])) or loop.time() > deadline:
            break
        await asyncio.sleep(0.05)
    assert saved is not None, "robots.json never written"
    assert saved["1"]["joints"][0] == pytest.approx(sim.robot(1).joints[0]) and saved["1"]["joints"][0] > 0


async def test_every_inquiry_in_the_catalog_is_answered(sim, link):
    inquiries = [c for c in CATALOG if c.kind == "inquire" and c.direction != "to_pendant" and c.reply is not None]
    assert len(inquiries) > 150
    start = len(link.frames)
    for c in inquiries:
        await link.send(c.name, {"robot": 1})
    await asyncio.sleep(0.3)
    unanswered = []
    for c in inquiries:
        try:
            await link.expect(CATALOG.name(c.reply), timeout=1.0, start=start)
        except AssertionError:
            unanswered.append(c.name)
    assert unanswered == []
    assert link.seen("ERROR_CODE", start) == []  # and none of them made the simulator fail


async def test_failed_start_leaves_nothing_bound(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        s = Simulator(make_config(tmp_path, file_port=busy.getsockname()[1]))
        with pytest.raises(OSError):
            await s.start()
    assert s.port is not None
    with pytest.raises(OSError):  # the command port it had bound is closed again
        await asyncio.open_connection("127.0.0.1", s.port)


async def test_ready_preset_with_two_robots(tmp_path):
    s = Simulator(make_config(tmp_path, robots=2, preset="ready"))
    await s.start()
    try:
        assert s.deadman == 1 and s.robot(1).servo == 3 and s.robot(2).servo == 1
    finally:
        await s.stop()


async def test_linear_move_near_the_wrist_singularity_slows_down(sim):
    sim.set_servo(1, 3)
    await sim.motion.move_joint(1, [0, 20, -20, 30, -95, 0], 100)
    target = sim.kin(1).fk([0, 20, -20, -30, -85, 0])  # a few mm away, but the wrist has to swing round
    peak = [0.0] * 6

    async def watch():
        while True:
            peak[:] = [max(p, abs(v)) for p, v in zip(peak, sim.robot(1).velocity[:6])]
            await asyncio.sleep(0.01)

    w = asyncio.ensure_future(watch())
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    await sim.motion.move_linear(1, target, 200)
    took = loop.time() - t0
    w.cancel()
    assert sim.kin(1).fk(sim.robot(1).joints[:6])[:3] == pytest.approx(target[:3], abs=1e-3)
    assert took > 0.5  # 200 mm/s alone would take a few hundredths of a second
    for p, a in zip(peak, sim.robot(1).axis):
        assert p <= a.max_vel * 1.25


async def test_a_silent_dead_link_does_not_lock_out_a_reconnect(tmp_path):
    s = Simulator(make_config(tmp_path, link_timeout=0.3))
    await s.start()
    old = await Link.open(s.port)
    try:
        assert await old.ask("HEARTBEAT_RECV", {"time": 1}, "HEARTBEAT_SEND") == {"time": 1}
        await asyncio.sleep(0.8)  # silent past the link timeout, socket still open (half-open link)
        new = await Link.open(s.port)
        assert await new.ask("HEARTBEAT_RECV", {"time": 2}, "HEARTBEAT_SEND") == {"time": 2}
        await asyncio.wait_for(old.closed.wait(), 2)
        await new.close()
    finally:
        await old.close()
        await s.stop()


async def test_control_socket_status_and_bad_requests(sim, link):
    st = await control.request("127.0.0.1", sim.control_port, {"op": "status"})
    assert st["ok"] and st["result"]["port"] == sim.port and st["result"]["pendant"] is not None
    assert st["result"]["robots"]["1"]["servo"] == 0
    for bad, text in [({"op": "nope"}, "unknown op"), ({"op": "din", "value": 1}, "'port'"),
                      ({"op": "fault", "kind": "explode"}, "unknown fault")]:
        answer = await control.request("127.0.0.1", sim.control_port, bad)
        assert not answer["ok"] and text in answer["error"]
    reader, writer = await asyncio.open_connection("127.0.0.1", sim.control_port)
    writer.write(b"this is not json\n")
    await writer.drain()
    answer = json.loads(await asyncio.wait_for(reader.readline(), 2))
    assert answer["ok"] is False
    writer.close()


def test_embedded_start_failure_is_raised_in_the_caller(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        emb = EmbeddedSimulator(make_config(tmp_path, port=busy.getsockname()[1]))
        with pytest.raises(OSError):
            emb.start()
        emb.stop()


async def test_reboot_drops_the_link_and_servo(sim, link):
    await bring_up(link)
    await link.send("REBOOT_CONTROLLER", None)
    assert "restarting" in (await link.expect("INFO_CODE"))["data"]
    await asyncio.wait_for(link.closed.wait(), 2)
    assert sim.robot(1).servo == 0 and sim.deadman == 0
    again = await Link.open(sim.port)
    assert (await again.ask("SERVO_STATUS_INQUIRE", {"robot": 1}, "SERVO_STATUS_RESPOND"))["status"] == 0
    await again.close()


async def test_factory_reset_restores_parameters(sim, link):
    await link.send("JOINTPARAMETER_SET", {"Joint": {"AxisNum": 1, "PosSWLimit": 10.0, "NegSWLimit": -10.0}})
    await link.send("TOOLPARAMETER_SET", {"toolNum": 1, "tool": {"x": 0, "y": 0, "z": 50, "A": 0, "B": 0, "C": 0}})
    await link.send("TOOLNUMBER_SWITCH", {"robot": 1, "curToolNum": 1})
    await link.send("INTERPOLATION_MODE_SET", {"interpolationMethod": 0, "absolutePosResolution": 0.02, "runDelayTime": 1, "stopTime": 1})
    await link.expect("INTERPOLATION_MODE_RESPOND")
    await link.send("RETURN_FACTORY_SET", None)
    assert "factory" in (await link.expect("INFO_CODE"))["data"]
    assert sim.robot(1).axis[0].pos_limit == 170.0 and sim.robot(1).tool == 0 and sim.robot(1).tools == {}
    assert (await link.ask("INTERPOLATION_MODE_INQUIRE", None, "INTERPOLATION_MODE_RESPOND"))["stopTime"] == 240


async def test_malformed_payloads_never_break_a_handler(tmp_path):
    """Every registered handler (core, jobs, files, crafts) gets wrong types: clear refusals, no internal errors."""
    from pendant_tui.simulator.registry import HANDLERS

    s = Simulator(make_config(tmp_path, preset="ready"))
    await s.start()
    lk = await Link.open(s.port)
    try:
        payloads = [None, [], "str", 5, {"robot": "abc"}, {"robot": 99},
                    {"robot": 1, "axis": [1], "pos": "x", "port": "x", "value": {}, "status": [], "speed": None,
                     "jobname": 5, "jobName": [], "name": {}, "cmd": "x"},
                    {"robot": 1, "pos": [1e308, -1e308], "AxisNum": 1e9, "toolNum": -1, "userNum": "x", "Joint": [],
                     "Link": "x", "tool": 3}]
        for code in sorted(HANDLERS):
            if code == CATALOG.code("REBOOT_CONTROLLER"):
                continue
            for p in payloads:
                lk.writer.write(encode_frame(code, p))
            await lk.writer.drain()
        await lk.send("HEARTBEAT_RECV", {"time": 12345})
        await lk.expect("HEARTBEAT_SEND", timeout=10, where=lambda p: p == {"time": 12345})  # still answering
        await asyncio.sleep(0.3)
        assert [m["data"] for m in s.messages if m["code"] in (9000, 9001)] == []
        assert not lk.closed.is_set()
    finally:
        await lk.close()
        await s.stop()

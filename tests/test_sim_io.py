"""The simulator's IO over loopback with ControllerClient: boards, reads and writes, names, refusals,
persistence, the wiring delay (iofunc.py, docs/io.md)."""

from __future__ import annotations

import asyncio
import time

import pytest

from pendant_helpers import SIM_HOST, start_sim
from protocol.client import ControllerClient
from protocol.models import PayloadError
from protocol.models.io import IO_NAME_MAX, IoType
from pendant_tui.simulator import control
from pendant_tui.simulator.iofunc import parse_io, parse_wire
from test_sim_jobs import Pushes


async def connect(sim) -> tuple[ControllerClient, Pushes]:
    c = ControllerClient(reconnect=False)
    await c.connect(SIM_HOST, sim.port)
    return c, Pushes(c)


@pytest.fixture
async def iosim(tmp_path):
    s = await start_sim(tmp_path, control_port=0)
    yield s
    await s.stop()


@pytest.fixture
async def link(iosim):
    c, pushes = await connect(iosim)
    yield c, pushes
    await c.close()


async def ctl(sim, **request):
    return await control.request(SIM_HOST, sim.control_port, request)


async def refused(pushes: Pushes, *needles: str) -> str:
    """The next refusal warning; it must name every needle."""
    msg = await pushes.wait("WARING_CODE", lambda p: "refused" in p["data"])
    pushes.items.clear()
    for n in needles:
        assert n in msg["data"], msg["data"]
    assert "nothing changed" in msg["data"]
    return msg["data"]


# --- boards -------------------------------------------------------------------------------------------


async def test_default_boards_16_16_4_4(link):
    c, _ = link
    t = IoType.inbound(await c.request("IO_TYPE_INQUIRE"))
    assert (t.num, t.portNum, t.simuNum) == (1, [[16, 16, 4, 4]], 0)
    assert t.totals() == {"din": 16, "dout": 16, "ain": 4, "aout": 4}
    assert (await c.request("GPIO_DIN_INQUIRE"))["status"] == [0] * 16
    ain = (await c.request("ANALOG_IN_INQUIRE"))["value"]
    assert ain == [0.0] * 4 + [-1.0] * 12  # -1: no such port


async def test_four_boards_and_virtual_io(tmp_path):
    sim = await start_sim(tmp_path, io="32/32/8/8,32/32/8/8,32/32/8/8,32/32/8/8,virtual:16/16")
    c, pushes = await connect(sim)
    try:
        t = IoType.inbound(await c.request("IO_TYPE_INQUIRE"))
        assert t.num == 5 and t.simuNum == 1 and t.type[-1] == "虚拟IO" and t.portNum[-1] == [16, 16, 0, 0]
        assert t.totals() == {"din": 144, "dout": 144, "ain": 32, "aout": 32}
        assert t.board_of("dout", 33) == (2, 1) and t.board_of("dout", 144) == (5, 16) and t.board_of("dout", 145) is None
        await c.send("GPIO_DOUT_SET", {"port": 144, "status": 1})
        dout = await pushes.wait("GPIO_DOUT_RESPOND", lambda p: len(p["status"]) == 144 and p["status"][143] == 1)
        assert dout["status"].count(1) == 1
        await c.send("GPIO_DOUT_SET", {"port": 145, "status": 1})
        await refused(pushes, "DOUT 145 does not exist", "1..144")
        # virtual IO off (0x2F21): the arrays shrink, 0x2F23 says so, and it persists
        await c.send("IO_TYPE_SET", {"simuNum": 0})
        t = IoType.inbound(await pushes.wait("IO_TYPE_RESPOND"))
        assert t.num == 4 and t.simuNum == 0
        assert len((await c.request("GPIO_DIN_INQUIRE"))["status"]) == 128
    finally:
        await c.close()
        await sim.stop()


async def test_virtual_io_switch_persists(tmp_path):
    sim = await start_sim(tmp_path)
    c, pushes = await connect(sim)
    await c.send("IO_TYPE_SET", {"simuNum": 1, "serialAnalog": {"type": "DAC_ANAIO", "port": 2, "baudRate": 9600}})
    t = await pushes.wait("IO_TYPE_RESPOND")
    assert t["portNum"] == [[16, 16, 4, 4], [16, 16, 0, 0]] and t["serialAnalog"]["type"] == "DAC_ANAIO"
    await pushes.wait("GPIO_DIN_RESPOND", lambda p: len(p["status"]) == 32)
    await c.send("IO_TYPE_SET", {"simuNum": 2}, validate=False)
    await refused(pushes, "simuNum")
    # the serial module alone leaves the virtual board as it is
    await c.send("IO_TYPE_SET", {"serialAnalog": {"type": "DAC_ANAIO", "port": 2, "baudRate": 9600}})
    assert (await pushes.wait("IO_TYPE_RESPOND"))["simuNum"] == 1
    await c.close()
    await sim.stop()
    sim = await start_sim(tmp_path)
    c, _ = await connect(sim)
    try:
        t = await c.request("IO_TYPE_INQUIRE")
        assert t["simuNum"] == 1 and t["serialAnalog"] == {"type": "DAC_ANAIO", "port": 2, "baudRate": 9600, "isConnect": False}
        assert len((await c.request("GPIO_DOUT_INQUIRE"))["status"]) == 32
    finally:
        await c.close()
        await sim.stop()


@pytest.mark.parametrize("text, why", [
    ("16/16/4", "DIN/DOUT/AIN/AOUT"),
    ("16/16/4/x", "DIN/DOUT/AIN/AOUT"),
    ("33/16/4/4", "at most 32"),
    ("1/1/1/1," * 4 + "1/1/1/1", "at most 4 boards"),
    ("virtual:16/16,16/16/4/4", "comes last"),
    ("16/16/4/4,virtual:16/16,virtual:8/8", "one virtual"),
    ("16/16/4/4,,8/8", "empty board"),
])
def test_bad_io_option_says_why(text, why):
    with pytest.raises(ValueError, match=why):
        parse_io(text)


@pytest.mark.parametrize("text, why", [("5", "DOUT:DIN"), ("5:7:soon", "DOUT:DIN"), ("5:7:9999", "0-3600")])
def test_bad_wire_option_says_why(text, why):
    with pytest.raises(ValueError, match=why):
        parse_wire(text)


async def test_wire_to_a_port_the_boards_lack_is_refused_at_start(tmp_path):
    from pendant_tui.simulator.server import SimConfig, Simulator

    with pytest.raises(ValueError, match="DIN 17 does not exist"):
        Simulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=tmp_path, wires=("5:17:0.1",)))


# --- writes the controller takes, and the ones it refuses -----------------------------------------------


async def test_dout_and_aout_writes_are_read_back_from_outside(iosim, link):
    c, pushes = link
    await c.send("GPIO_DOUT_SET", {"port": 5, "status": 1})
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][4] == 1)
    assert (await ctl(iosim, op="dout", port=5)) == {"ok": True, "result": 1}
    await c.send("ANALOG_OUT_SET", {"port": 2, "value": 7.25})
    await pushes.wait("ANALOG_OUT_RESPOND", lambda p: p["value"][1] == 7.25)
    assert (await ctl(iosim, op="aout", port=2))["result"] == 7.25
    everything = await ctl(iosim, op="dout")
    assert everything["result"] == [0, 0, 0, 0, 1] + [0] * 11
    missing = await ctl(iosim, op="dout", port=17)
    assert not missing["ok"] and "does not exist" in missing["error"]


@pytest.mark.parametrize("word, payload, needles", [
    ("GPIO_DOUT_SET", {"port": 17, "status": 1}, ["DOUT 17 does not exist", "1..16"]),
    ("GPIO_DOUT_SET", {"port": 0, "status": 1}, ["DOUT 0 does not exist"]),
    ("GPIO_DOUT_SET", {"port": "two", "status": 1}, ["'two' is not a port number"]),
    ("GPIO_DOUT_SET", {"port": 3, "status": "half"}, ["level must be 0/1"]),
    ("GPIO_DOUT_SET", {"port": 3}, ["level must be 0/1"]),
    ("ANALOG_OUT_SET", {"port": 1, "value": 12.5}, ["12.5 V is outside the analog range 0..10 V"]),
    ("ANALOG_OUT_SET", {"port": 1, "value": -0.5}, ["outside the analog range"]),
    ("ANALOG_OUT_SET", {"port": 1, "value": "lots"}, ["must be a number of volts", "'lots'"]),
    ("ANALOG_OUT_SET", {"port": 1}, ["must be a number of volts"]),
    ("ANALOG_OUT_SET", {"port": 5, "value": 1}, ["AOUT 5 does not exist", "1..4"]),
])
async def test_bad_writes_are_refused_naming_the_cause(iosim, link, word, payload, needles):
    c, pushes = link
    before = {k: list(getattr(iosim.io, k)) for k in ("dout", "aout")}
    await c.send(word, payload, validate=False)
    await refused(pushes, *needles)
    assert {k: getattr(iosim.io, k) for k in ("dout", "aout")} == before
    assert not pushes.of("GPIO_DOUT_RESPOND") and not pushes.of("ANALOG_OUT_RESPOND")


def test_the_pendant_side_refuses_an_out_of_range_analog_value_before_sending():
    from protocol.models import dump_outbound

    with pytest.raises(PayloadError, match="0.0..10.0"):
        dump_outbound("ANALOG_OUT_SET", {"port": 1, "value": 10.5})
    with pytest.raises(PayloadError, match=f"at most {IO_NAME_MAX}"):
        dump_outbound("DOUT_ANNOTATION_NAME_SET", {"name": ["x" * (IO_NAME_MAX + 1)]})


async def test_inputs_driven_from_outside_refuse_bad_values(iosim, link):
    c, pushes = link
    assert (await ctl(iosim, op="ain", port=1, value=9.5))["ok"]
    await pushes.wait("ANALOG_IN_RESPOND", lambda p: p["value"][0] == 9.5)
    for value, text in ((10.5, "outside the analog range"), ("wet", "number of volts")):
        answer = await ctl(iosim, op="ain", port=1, value=value)
        assert not answer["ok"] and text in answer["error"]
    assert (await ctl(iosim, op="din", port=3, value="on"))["result"] == "DIN 3 = 1"
    assert iosim.io.ain[0] == 9.5 and iosim.io.din[2] == 1


# --- names -----------------------------------------------------------------------------------------------


async def test_names_edited_persist_across_a_restart(tmp_path):
    sim = await start_sim(tmp_path)
    c, pushes = await connect(sim)
    await c.send("DOUT_ANNOTATION_NAME_SET", {"name": ["", "", "", "", "gripper close", "", "夹爪打开"]})
    pushed = await pushes.wait("DOUT_ANNOTATION_NAME_RESPOND")
    assert len(pushed["name"]) == 32 and pushed["name"][4] == "gripper close"
    await c.send("AIN_ANNOTATION_NAME_SET", {"name": ["pressure"]})
    await pushes.wait("AIN_ANNOTATION_NAME_RESPOND")
    await c.close()
    await sim.stop()
    sim = await start_sim(tmp_path)
    c, _ = await connect(sim)
    try:
        names = (await c.request("DOUT_ANNOTATION_NAME_INQUIRE"))["name"]
        assert names[4] == "gripper close" and names[6] == "夹爪打开" and len(names) == 32
        assert (await c.request("AIN_ANNOTATION_NAME_INQUIRE"))["name"][0] == "pressure"
        assert (await c.request("DIN_ANNOTATION_NAME_INQUIRE"))["name"] == [""] * 32
    finally:
        await c.close()
        await sim.stop()


@pytest.mark.parametrize("names, needles", [
    (["x" * (IO_NAME_MAX + 1)], [f"DIN 1 is {IO_NAME_MAX + 1} characters long (at most {IO_NAME_MAX})"]),
    ([""] * 19 + ["ghost"], ["DIN 20 does not exist (1..16)"]),
    ([""] * 33, ["33 names", "at most 32"]),
    ("start", ["must be a list of texts"]),
    ([1, 2], ["must be a list of texts"]),
])
async def test_bad_names_are_refused_and_nothing_changes(iosim, link, names, needles):
    c, pushes = link
    await c.send("DIN_ANNOTATION_NAME_SET", {"name": ["start"]})
    await pushes.wait("DIN_ANNOTATION_NAME_RESPOND")
    await c.send("DIN_ANNOTATION_NAME_SET", {"name": names}, validate=False)
    await refused(pushes, *needles)
    assert (await c.request("DIN_ANNOTATION_NAME_INQUIRE"))["name"][:2] == ["start", ""]


# --- wiring ------------------------------------------------------------------------------------------------


async def test_a_wired_dout_drives_its_din_after_the_delay(tmp_path):
    sim = await start_sim(tmp_path, control_port=0, wires=("5:7:0.3", "5:!8:0.3"))
    c, pushes = await connect(sim)
    try:
        assert sim.io.din[6:8] == [0, 1]  # at start the sensors match the valve (off)
        t0 = time.monotonic()
        await c.send("GPIO_DOUT_SET", {"port": 5, "status": 1})
        await pushes.wait("GPIO_DIN_RESPOND", lambda p: p["status"][6] == 1, timeout=3)
        waited = time.monotonic() - t0
        assert waited >= 0.29, waited  # not before the delay (the upper bound is the machine's load)
        assert sim.io.din[6:8] == [1, 0]
        # the valve switched back within the delay: the sensor never sees the first change
        await c.send("GPIO_DOUT_SET", {"port": 5, "status": 0})
        await asyncio.sleep(0.05)
        await c.send("GPIO_DOUT_SET", {"port": 5, "status": 1})
        await asyncio.sleep(0.05)
        await c.send("GPIO_DOUT_SET", {"port": 5, "status": 0})
        await pushes.wait("GPIO_DIN_RESPOND", lambda p: p["status"][6] == 0, timeout=3)
        pushes.items.clear()
        await asyncio.sleep(0.5)
        assert sim.io.din[6] == 0 and not any(p["status"][6] == 1 for p in pushes.of("GPIO_DIN_RESPOND"))
        # wires are listed, and one more can be added at run time through the control socket
        assert (await ctl(sim, op="wires"))["result"] == ["5:7:0.3", "5:!8:0.3"]
        added = await ctl(sim, op="wire", dout=2, din=3, delay=0)
        assert added["ok"] and "DOUT 2 drives DIN 3" in added["result"]
        await c.send("GPIO_DOUT_SET", {"port": 2, "status": 1})
        await pushes.wait("GPIO_DIN_RESPOND", lambda p: p["status"][2] == 1)
        bad = await ctl(sim, op="wire", dout=4, din=7)
        assert not bad["ok"] and "already driven" in bad["error"]
        assert (await ctl(sim, op="unwire", dout=2))["ok"]
        assert (await ctl(sim, op="wires"))["result"] == ["5:7:0.3", "5:!8:0.3"]
    finally:
        await c.close()
        await sim.stop()


async def test_wait_on_a_wired_sensor_in_a_job(tmp_path):
    from test_sim_jobs import make_job, to_run_mode

    sim = await start_sim(tmp_path, wires=("5:7:0.2",))
    c, pushes = await connect(sim)
    try:
        # gripper valve on, wait for the gripper-closed sensor, then signal "part held"
        await make_job(c, "GRIP", [{"type": 16, "port": 5, "value": 1}, {"type": 18, "port": 7, "value": 1, "time": 0},
                                   {"type": 16, "port": 6, "value": 1}])
        await to_run_mode(c, pushes)
        await c.send("START_JOB_RUN", {"robot": 1, "jobname": "GRIP", "line": 1, "continueRun": 0})
        await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=5)
        assert sim.io.dout[4:6] == [1, 1] and sim.io.din[6] == 1 and not pushes.of("ERROR_CODE")
    finally:
        await c.close()
        await sim.stop()

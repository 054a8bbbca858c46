"""The IO function settings of the simulator over loopback: stored, validated, persisted, and in
effect (IO reset on stop, status-indication outputs, safety monitoring, IO-triggered messages)."""

from __future__ import annotations

import asyncio

import pytest

from pendant_helpers import start_sim
from test_sim_io import connect, ctl, refused
from test_sim_jobs import make_job, to_run_mode

WAIT_FOREVER = {"type": 18, "port": 16, "value": 1, "time": 0}  # WAIT IN#(16)=ON, never wired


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


def table(n: int = 16, **ports) -> tuple[list[int], list[int]]:
    """enable/value lists with ``{port: level}`` enabled."""
    enable, value = [0] * n, [0] * n
    for p, level in ports.items():
        enable[int(p[1:]) - 1] = 1
        value[int(p[1:]) - 1] = level
    return enable, value


async def start_job(c, pushes, name: str, instructions: list[dict]) -> None:
    await make_job(c, name, instructions)
    if (await c.request("OPERATION_MODE_INQUIRE"))["mode"] != 2:
        await to_run_mode(c, pushes)
    pushes.items.clear()  # Pushes.wait looks at everything received: only what follows the start
    await c.send("START_JOB_RUN", {"robot": 1, "jobname": name, "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 2)


# --- IO reset on stop (0x2F0D..0x2F0F) -----------------------------------------------------------------------


async def test_io_reset_on_stop_resets_the_configured_outputs(iosim, link):
    c, pushes = link
    enable, value = table(d3=0, d4=1)
    await c.send("IO_CONTROL_IORESET_SET", {"robot": 1, "type": 1, "enable": enable, "value": value})
    stored = await pushes.wait("IO_CONTROL_IORESET_RESPOND")
    assert stored == {"robot": 1, "type": 1, "enable": enable, "value": value}
    other = await c.request("IO_CONTROL_IORESET_INQUIRE", {"robot": 1, "type": 3})
    assert other == {"robot": 1, "type": 3, "enable": [0] * 16, "value": [0] * 16}  # tables are kept apart
    await start_job(c, pushes, "R", [{"type": 16, "port": 3, "value": 1}, {"type": 16, "port": 5, "value": 1}, WAIT_FOREVER])
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][4] == 1)
    assert iosim.io.dout[2:5] == [1, 0, 1]
    pushes.items.clear()
    await c.send("STOP_JOB_RUN", {"robot": 1})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert iosim.io.dout[2:5] == [0, 1, 1]  # DOUT 3 reset to 0, DOUT 4 to 1, DOUT 5 not configured


async def test_io_reset_on_a_program_error_and_on_a_mode_change(iosim, link):
    c, pushes = link
    for rtype, port in ((2, 9), (3, 10)):
        enable, value = table(**{f"d{port}": 1})
        await c.send("IO_CONTROL_IORESET_SET", {"robot": 1, "type": rtype, "enable": enable, "value": value})
        await pushes.wait("IO_CONTROL_IORESET_RESPOND", lambda p, t=rtype: p["type"] == t)
    # a program error (WAIT on a DIN the board lacks) stops the job: table 3
    await start_job(c, pushes, "E", [{"type": 7, "time": 0.1}, {"type": 18, "port": 40, "value": 1, "time": 0}])
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert iosim.io.dout[8:10] == [0, 1]
    # a mode change stops the job: table 2
    await start_job(c, pushes, "M", [WAIT_FOREVER])
    pushes.items.clear()
    await c.send("OPERATION_MODE_SET", {"mode": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert iosim.io.dout[8:10] == [1, 1]


@pytest.mark.parametrize("payload, needles", [
    ({"robot": 1, "type": 4, "enable": [0] * 16, "value": [0] * 16}, ["type: must be 1 or 2 or 3"]),
    ({"robot": 1, "type": 1, "enable": [0] * 16, "value": [0] * 15}, ["one entry per 'enable' entry"]),
    ({"robot": 1, "type": 1, "enable": [0] * 16 + [1], "value": [0] * 17}, ["17 entries for 16 DOUT"]),
    ({"robot": 1, "type": 1, "enable": [2] + [0] * 15, "value": [0] * 16}, ["enable.0"]),
    ({"robot": 3, "type": 1, "enable": [0] * 16, "value": [0] * 16}, ["robot 3 does not exist"]),
])
async def test_bad_io_reset_settings_are_refused(iosim, link, payload, needles):
    c, pushes = link
    await c.send("IO_CONTROL_IORESET_SET", payload, validate=False)
    await refused(pushes, *needles)
    assert (await c.request("IO_CONTROL_IORESET_INQUIRE", {"robot": 1, "type": 1}))["enable"] == [0] * 16


# --- status-indication outputs (0x2F09..0x2F0B) ----------------------------------------------------------------


async def test_status_outputs_follow_mode_run_status_and_faults(iosim, link):
    c, pushes = link
    robot = {"faultIsFickler": 0, "fault": 13, "running": 11, "stop": 12, "suspeed": 15}
    await c.send("IO_CONTROL_OUTPUT_SET", {"startUp": 14, "teachOut": 9, "runOut": 10, "remoteOut": 0, "outPut": [robot]})
    stored = await pushes.wait("IO_CONTROL_OUTPUT_RESPOND")
    assert stored["runOut"] == 10 and stored["outPut"][0]["running"] == 11 and len(stored["outPut"]) == 4
    d = iosim.io.dout
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][13] == 1)
    assert (d[13], d[8], d[9], d[11], d[10]) == (1, 1, 0, 1, 0)  # powered, teach, stopped
    await start_job(c, pushes, "S", [WAIT_FOREVER])
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][10] == 1)
    assert (d[8], d[9], d[10], d[11]) == (0, 1, 1, 0)  # run mode, running
    # the pendant cannot force an output the controller drives
    await c.send("GPIO_DOUT_SET", {"port": 11, "status": 0})
    await refused(pushes, "DOUT 11 is the status-indication output 'running of robot 1'")
    assert d[10] == 1
    await c.send("JOBEXE_MODE_SET", {"robot": 1, "type": 1})
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][14] == 1)
    assert (d[10], d[14]) == (0, 1)
    await ctl(iosim, op="fault", kind="servo-error")
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][12] == 1)
    assert await c.request("IO_CONTROL_OUTPUT_INQUIRE") == stored


async def test_a_blinking_fault_lamp_blinks(iosim, link):
    c, pushes = link
    await c.send("IO_CONTROL_OUTPUT_SET", {"outPut": [{"faultIsFickler": 1, "fault": 13}]})
    await pushes.wait("IO_CONTROL_OUTPUT_RESPOND")
    await ctl(iosim, op="fault", kind="servo-error")
    for level in (1, 0, 1):  # on, off, on again
        await pushes.wait("GPIO_DOUT_RESPOND", lambda p, v=level: p["status"][12] == v, timeout=3)
        pushes.items.clear()
    await c.send("FAULT_RESET", {"robot": 1}, validate=False)
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] != 2)
    await asyncio.sleep(0.7)  # longer than a blink
    assert iosim.io.dout[12] == 0


@pytest.mark.parametrize("payload, needles", [
    ({"runOut": 17}, ["runOut: DOUT 17 does not exist (1..16)"]),
    ({"outPut": [{"running": 99}]}, ["outPut.0.running: DOUT 99 does not exist"]),
    ({"outPut": [{"faultIsFickler": 3}]}, ["faultIsFickler"]),
    ({"teachOut": "nine"}, ["teachOut"]),
    ({"outPut": [{}] * 5}, ["at most 4 robots"]),
])
async def test_bad_status_outputs_are_refused(iosim, link, payload, needles):
    c, pushes = link
    await c.send("IO_CONTROL_OUTPUT_SET", payload, validate=False)
    await refused(pushes, *needles)
    got = await c.request("IO_CONTROL_OUTPUT_INQUIRE")
    assert got["runOut"] == 0 and got["outPut"][0]["running"] == 0


# --- safety monitoring (0x2F31..0x2F33) ----------------------------------------------------------------------


async def test_safety_screen_pauses_and_quick_stop_stops_with_a_servo_error(iosim, link):
    c, pushes = link
    defaults = await c.request("IO_SAFE_CHECK_INQUIRE", {"robot": 1})
    assert defaults["safeScreen"]["enable"] is False and defaults["quickStop"]["shieldTime"] == 30
    pushes.items.clear()  # the reply above is an IO_SAFE_CHECK_RESPOND too
    screen = {"enable": True, "port1": 5, "value1": 1, "port2": 0, "value2": 1}
    quick = {"enable": True, "port1": 6, "value1": 1, "port2": 0, "value2": 1, "time": 60, "shieldFlag1": False,
             "shieldFlag2": False, "shieldTime": 30}
    await c.send("IO_SAFE_CHECK_SET", {"robot": 1, "safeScreen": screen, "quickStop": quick})
    stored = await pushes.wait("IO_SAFE_CHECK_RESPOND")
    assert stored["safeScreen"]["port1"] == 5 and stored["quickStop"]["port1"] == 6
    await c.send("IO_CONTROL_OUTPUT_SET", {"outPut": [{"quickStopOut1": 12}]})
    await start_job(c, pushes, "G", [WAIT_FOREVER])
    await ctl(iosim, op="din", port=5, value=1)  # the light curtain trips
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 1)
    warn = await pushes.wait("WARING_CODE", lambda p: "safety screen" in p["data"])
    assert "DIN 5 = 1" in warn["data"] and "job paused" in warn["data"]
    await ctl(iosim, op="din", port=6, value=1)  # the IO emergency stop
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] == 2)
    err = await pushes.wait("ERROR_CODE", lambda p: "quick stop" in p["data"])
    assert "DIN 6 = 1" in err["data"]
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][11] == 1)  # quickStopOut1 follows
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    pushes.items.clear()
    await ctl(iosim, op="din", port=6, value=0)
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][11] == 0)


async def test_a_masked_quick_stop_channel_does_nothing(iosim, link):
    c, pushes = link
    await c.send("IO_SAFE_CHECK_SET", {"robot": 1, "quickStop": {"enable": True, "port1": 6, "value1": 1, "shieldFlag1": True}})
    await pushes.wait("IO_SAFE_CHECK_RESPOND")
    await ctl(iosim, op="din", port=6, value=1)
    await pushes.wait("GPIO_DIN_RESPOND", lambda p: p["status"][5] == 1)
    await asyncio.sleep(0.1)
    assert iosim.robot(1).servo == 3 and not pushes.of("ERROR_CODE")


@pytest.mark.parametrize("payload, needles", [
    ({"robot": 1, "safeScreen": {"enable": True, "port1": 17}}, ["safeScreen.port1: DIN 17 does not exist (1..16)"]),
    ({"robot": 1, "quickStop": {"enable": True, "value1": 2}}, ["quickStop.value1"]),
    ({"robot": 1, "quickStop": {"shieldTime": -1}}, ["quickStop.shieldTime"]),
    ({"robot": 2, "quickStop": {"enable": False}}, ["robot 2 does not exist"]),
])
async def test_bad_safety_settings_are_refused(iosim, link, payload, needles):
    c, pushes = link
    await c.send("IO_SAFE_CHECK_SET", payload, validate=False)
    await refused(pushes, *needles)
    got = await c.request("IO_SAFE_CHECK_INQUIRE", {"robot": 1})
    assert got["safeScreen"]["enable"] is False and got["quickStop"]["shieldTime"] == 30


# --- messages triggered by inputs and outputs (0x2F41..0x2F46) -------------------------------------------------


async def test_a_message_triggered_by_an_input_or_output_is_pushed(iosim, link):
    c, pushes = link
    enable, value = table(32, d3=1)
    msg = [""] * 32
    msg[2] = "part present"
    await c.send("IN_TRIGGER_MSG_SET", {"enable": enable, "value": value, "msg": msg})
    assert (await pushes.wait("DIN_TRIGGER_MSG_RESPOND"))["msg"][2] == "part present"
    dmsg = [""] * 32
    dmsg[4] = "夹爪已关闭"
    await c.send("DOUT_TRIGGER_MSG_SET", {"enable": table(32, d5=0)[0], "value": [0] * 32, "msg": dmsg})
    await pushes.wait("DOUT_TRIGGER_MSG_RESPOND")
    await ctl(iosim, op="din", port=3, value=1)
    info = await pushes.wait("INFO_CODE", lambda p: p["data"] == "part present")
    assert info["code"] == 6550
    pushes.items.clear()
    await ctl(iosim, op="din", port=3, value=0)  # the other level: no message
    await c.send("GPIO_DOUT_SET", {"port": 5, "status": 1})
    await c.send("GPIO_DOUT_SET", {"port": 5, "status": 0})  # the DOUT message's level is 0
    await pushes.wait("INFO_CODE", lambda p: p["data"] == "夹爪已关闭")
    assert [p["data"] for p in pushes.of("INFO_CODE")] == ["夹爪已关闭"]
    assert (await c.request("DIN_TRIGGER_MSG_INQUIRE"))["enable"][2] == 1


@pytest.mark.parametrize("payload, needles", [
    ({"enable": [1], "value": [1], "msg": [""]}, ["msg.0: DIN 1 is enabled without a message"]),
    ({"enable": [0] * 19 + [1], "value": [1] * 20, "msg": ["x"] * 20}, ["enable.19: DIN 20 does not exist"]),
    ({"enable": [1], "value": [1], "msg": ["x" * 65]}, ["msg.0", "at most 64"]),
    ({"enable": [0] * 33, "value": [], "msg": []}, ["33 entries", "at most 32"]),
    ({"enable": [1], "value": [5], "msg": ["x"]}, ["value.0"]),
])
async def test_bad_trigger_messages_are_refused(iosim, link, payload, needles):
    c, pushes = link
    await c.send("IN_TRIGGER_MSG_SET", payload, validate=False)
    await refused(pushes, *needles)
    assert (await c.request("DIN_TRIGGER_MSG_INQUIRE"))["enable"] == [0] * 32


# --- persistence -----------------------------------------------------------------------------------------------


async def test_every_io_setting_survives_a_restart(tmp_path):
    sim = await start_sim(tmp_path)
    c, pushes = await connect(sim)
    enable, value = table(d2=1)
    writes = [
        ("IO_CONTROL_IORESET_SET", {"robot": 1, "type": 2, "enable": enable, "value": value}, "IO_CONTROL_IORESET_RESPOND"),
        ("IO_CONTROL_OUTPUT_SET", {"runOut": 7, "outPut": [{"fault": 8, "faultIsFickler": 1}]}, "IO_CONTROL_OUTPUT_RESPOND"),
        ("IO_SAFE_CHECK_SET", {"robot": 1, "safeScreen": {"enable": True, "port1": 4, "value1": 0}}, "IO_SAFE_CHECK_RESPOND"),
        ("DOUT_TRIGGER_MSG_SET", {"enable": [1], "value": [1], "msg": ["valve on"]}, "DOUT_TRIGGER_MSG_RESPOND"),
    ]
    before = {}
    for word, payload, answer in writes:
        await c.send(word, payload)
        before[answer] = await pushes.wait(answer)
    await c.close()
    await sim.stop()
    sim = await start_sim(tmp_path)
    c, _ = await connect(sim)
    try:
        assert await c.request("IO_CONTROL_IORESET_INQUIRE", {"robot": 1, "type": 2}) == before["IO_CONTROL_IORESET_RESPOND"]
        assert await c.request("IO_CONTROL_OUTPUT_INQUIRE") == before["IO_CONTROL_OUTPUT_RESPOND"]
        assert await c.request("IO_SAFE_CHECK_INQUIRE", {"robot": 1}) == before["IO_SAFE_CHECK_RESPOND"]
        assert await c.request("DOUT_TRIGGER_MSG_INQUIRE") == before["DOUT_TRIGGER_MSG_RESPOND"]
    finally:
        await c.close()
        await sim.stop()


async def test_a_damaged_io_settings_file_is_ignored_part_by_part(tmp_path):
    import json

    (tmp_path / "io_settings.json").write_text(json.dumps({
        "simuNum": "yes", "names": {"din": ["ok", 5, "third"], "nope": ["x"]},
        "reset": {"1/1": {"robot": 1, "type": 1, "enable": [1], "value": [7]}},
        "status_outputs": {"runOut": 3}, "messages": {"din": {"enable": "all"}},
    }))
    sim = await start_sim(tmp_path)
    c, _ = await connect(sim)
    try:
        assert (await c.request("IO_TYPE_INQUIRE"))["simuNum"] == 0
        assert (await c.request("DIN_ANNOTATION_NAME_INQUIRE"))["name"][:3] == ["ok", "", "third"]
        assert (await c.request("IO_CONTROL_IORESET_INQUIRE", {"robot": 1, "type": 1}))["enable"] == [0] * 16
        assert (await c.request("IO_CONTROL_OUTPUT_INQUIRE"))["runOut"] == 3
        assert (await c.request("DIN_TRIGGER_MSG_INQUIRE"))["enable"] == [0] * 32
    finally:
        await c.close()
        await sim.stop()

"""Simulator jobs at protocol level: job files, edits, the list with MD5, running, errors, stop,
variables and persistence. Real Simulator on loopback ephemeral ports, real ControllerClient."""

from __future__ import annotations

import asyncio
import hashlib

import pytest

from pendant_tui.simulator.jobfile import Job, JobFormatError, from_listing, normalize, to_listing
from pendant_tui.simulator.server import SimConfig, Simulator
from protocol.client import ControllerClient
from protocol.filetransfer import download

from pendant_helpers import SIM_HOST as HOST
from pendant_helpers import client, sim, start_sim  # noqa: F401  (fixtures)


class Pushes:
    """Every frame the client receives, with a way to wait for one."""

    def __init__(self, client: ControllerClient):
        self.items: list[tuple[str, object]] = []
        self._changed = asyncio.Event()
        client.subscribe(None, self._on)

    def _on(self, frame, payload) -> None:
        self.items.append((frame.name, payload))
        self._changed.set()

    def of(self, name: str) -> list:
        return [p for n, p in self.items if n == name]

    async def wait(self, name: str, pred=lambda p: True, timeout: float = 5.0):
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        seen = 0
        while True:
            for n, p in self.items[seen:]:
                if n == name and pred(p):
                    return p
            seen = len(self.items)
            left = deadline - loop.time()
            if left <= 0:
                raise AssertionError(f"no {name} matching within {timeout} s; got {[n for n, _ in self.items][-15:]}")
            self._changed.clear()
            try:
                await asyncio.wait_for(self._changed.wait(), left)
            except asyncio.TimeoutError:
                pass




@pytest.fixture
def pushes(client):
    return Pushes(client)


def movj(point: str, speed: float = 100) -> dict:
    return {"type": 1, "positionId": point, "ParaV": {"data": speed, "m_vUnit": 2}, "ParaACC": {"data": 100}, "ParaDEC": {"data": 100}, "ParaPL": {"data": 0}}


async def make_job(client, name: str, instructions: list[dict], points: dict[str, list[float]] | None = None) -> None:
    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": name})
    for i, ins in enumerate(instructions):
        await client.send("JOB_INSERT_INSTR", {"pos": i + 2, "cmd": ins}, validate=False)
    for pname, data in (points or {}).items():
        await client.send("JOB_INSERT_POS", {"robotpos": {"key": pname, "ctype": 0, "data": data}})


async def job_list(client) -> dict[str, str]:
    r = await client.request("JOBFILE_LIST_INQUIRE", {})
    return {e["name"]: e["MD5"] for part in r["parts"] for e in part["jobfilelist"]}


async def to_run_mode(client, pushes) -> None:
    await client.send("SPEED_SET", {"robot": 1, "speed": 100})
    await client.send("OPERATION_MODE_SET", {"mode": 2})
    await pushes.wait("OPERATION_MODE_RESPOND", lambda p: p["mode"] == 2)


# --------------------------------------------------------------------------------------- format


def test_listing_round_trips_both_schemas():
    nested = {"type": 2, "positionId": "P0002", "ParaV": {"data": 200, "m_vUnit": 1, "secondvalue": 3}, "ParaACC": {"data": 20}, "ParaDEC": {"data": 20}, "ParaPL": {"data": 0}}
    flat = {"type": 2, "positionId": "P0002", "velocity": 200, "vUnit": 1, "acc": 20, "dec": 20, "pl": 0, "logout": True}
    line = to_listing(flat)
    assert line == "//MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20"
    assert from_listing(line) == normalize(flat)
    # a field the line cannot show rides along after ' ;; ' and comes back
    assert from_listing(to_listing(nested)) == normalize(nested)
    job = Job("Q1", instructions=[normalize(nested), normalize({"type": 16, "port": 3, "value": 1})],
              points={"P0002": {"ctype": 0, "data": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}}, variables={"I001": {"value": 4, "note": "n"}})
    text = job.to_text()
    assert "NOP\nMOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20 ;; " in text and "DOUT OT#(3) ON\nEND\n" in text
    again = Job.from_text(text)
    assert again.instructions == job.instructions and again.points == job.points and again.variables == job.variables


def test_bad_job_text_says_which_line():
    with pytest.raises(JobFormatError, match="line 3"):
        Job.from_text("JOB X\n/INST\nFROB 1 2\n")


# ------------------------------------------------------------------------------ files and edits


async def test_create_edit_list_md5_matches_download(sim, client, pushes):
    await make_job(client, "Q1", [movj("P0001"), {"type": 7, "time": 0.5}, {"type": 16, "port": 5, "value": 1}], {"P0001": [10, 0, 0, 0, -30, 0]})
    await client.send("JOB_MODIFY_INSTR", {"pos": 3, "cmd": {"type": 7, "time": 1.5}})
    await client.send("JOB_ERASE_INSTR", {"pos": 4})
    await client.send("JOB_INSERT_INSTR", {"pos": 99, "cmd": {"type": 125, "note": "last"}})  # clamped before END
    listing = await job_list(client)
    data = await download(HOST, sim.file_port, "job/R1/Q1.JBR")
    assert listing == {"Q1.JBR": hashlib.md5(data).hexdigest()}
    lines = data.decode().split("/INST\n")[1].split("\n/POS")[0].splitlines()
    assert lines == ["NOP", "MOVJ P0001 VJ=100% PL=0 ACC=100 DEC=100", "TIMER T=1.5", "CMDNOTE last", "END"]
    assert "P0001 = " in data.decode()
    assert not pushes.of("ERROR_CODE")
    # modifying NOP is refused with a message naming the job and line
    await client.send("JOB_MODIFY_INSTR", {"pos": 1, "cmd": {"type": 7, "time": 1}})
    err = await pushes.wait("ERROR_CODE")
    assert "Q1" in err["data"] and "line 1" in err["data"]


async def test_management_words(sim, client, pushes):
    await make_job(client, "A", [{"type": 7, "time": 0.1}])
    await client.send("JOBFILE_COPY", {"robot": 1, "oldjobName": "A", "newjobName": "B"})
    await client.send("JOBFILE_RENAME", {"robot": 1, "lastname": "B", "newname": "C"})
    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "D"})
    await client.send("JOBFILE_DELETE", {"robot": 1, "jobfilename": "D"})
    names = await job_list(client)
    assert sorted(names) == ["A.JBR", "C.JBR"]
    assert names["A.JBR"] != hashlib.md5(b"").hexdigest()
    await client.send("JOBFILE_MAINJOB_SET", {"robot": 1, "jobName": "C"})
    assert (await pushes.wait("JOBFILE_MAINJOB_RESPOND"))["jobName"] == "C"
    await client.send("JOBFILE_MAINJOB_", {"robot": 1}, validate=False)
    assert (await pushes.wait("JOBFILE_MAINJOB_RESPOND", lambda p: p["jobName"] == "C"))["robot"] == 1
    # refusals: a name that exists, a job that does not, a name with a path in it
    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "A"})
    assert "already exists" in (await pushes.wait("ERROR_CODE"))["data"]
    await client.send("JOBFILE_OPEN", {"robot": 1, "jobName": "nope"})
    assert "does not exist" in (await pushes.wait("ERROR_CODE", lambda p: "nope" in p["data"]))["data"]
    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "../x"}, validate=False)
    await pushes.wait("ERROR_CODE", lambda p: "invalid job name" in p["data"])
    await client.send("JOBFILE_EMPTY", {"robot": 1})
    await pushes.wait("INFO_CODE")
    assert await job_list(client) == {}


async def test_more_than_ten_files_come_in_parts(sim, client):
    for i in range(12):
        await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": f"J{i:02d}"})
    r = await client.request("JOBFILE_LIST_INQUIRE", {})
    assert r["summary"]["jobfilenum"] == [12]
    assert [p["listnum"] for p in r["parts"]] == [10, 2]


# --------------------------------------------------------------------------------------- running


async def test_run_pushes_lines_sets_dout_and_returns_servo(sim, client, pushes):
    await make_job(
        client,
        "RUN1",
        [movj("P0001"), {"type": 16, "port": 5, "value": 1}, {"type": 7, "time": 0.05}, movj("P0002"), {"type": 125, "note": "done"}],
        {"P0001": [5, 0, 0, 0, -20, 0], "P0002": [0, 5, 0, 0, -20, 0]},
    )
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "RUN1", "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 2)
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] == 3)
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=10)
    nums = [p["num"] for p in pushes.of("INSTRUCTION_COMPLETION") if p["jobname"] == "RUN1"]
    assert nums == [1, 2, 3, 4, 5, 6, 7]
    assert sim.io.dout[4] == 1
    await pushes.wait("GPIO_DOUT_RESPOND", lambda p: p["status"][4] == 1)
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] == 1)
    assert [round(j, 3) for j in sim.robot(1).joints[:6]] == [0, 5, 0, 0, -20, 0]
    cycle = await client.request("CYCLE_COUNT_INQUIRE", {"robot": 1})
    assert cycle["count"] == 1 and cycle["index"] == 1
    t = await client.request("RUNNING_TIME_INQUIRE", {"robot": 1})
    assert t["time"] > 0.04


async def test_missing_point_error_names_job_and_line_and_stops(sim, client, pushes):
    await make_job(client, "BAD", [{"type": 16, "port": 2, "value": 1}, movj("P0009")])
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "BAD", "line": 1, "continueRun": 0})
    err = await pushes.wait("ERROR_CODE")
    assert "BAD" in err["data"] and "line 3" in err["data"] and "P0009" in err["data"]
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] == 1)
    assert sim.robot(1).run_status == 0


async def test_unreachable_point_and_soft_limit_stop_the_run(sim, client, pushes):
    far = {"type": 2, "RobotPos": {"ctype": 1, "data": [5000, 0, 0, 0, 0, 0]}, "velocity": 500, "vUnit": 1, "acc": 100, "dec": 100, "pl": 0}
    await make_job(client, "FAR", [far])
    await make_job(client, "LIM", [movj("P0001")], {"P0001": [400, 0, 0, 0, 0, 0]})
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "FAR", "line": 1, "continueRun": 0})
    err = await pushes.wait("ERROR_CODE", lambda p: "FAR" in p["data"])
    assert "line 2" in err["data"]
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "LIM", "line": 1, "continueRun": 0})
    err = await pushes.wait("ERROR_CODE", lambda p: "LIM" in p["data"])
    assert "line 2" in err["data"] and "limit" in err["data"]


async def test_stop_ends_a_running_job(sim, client, pushes):
    await make_job(client, "LONG", [{"type": 7, "time": 30}])
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "LONG", "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 2)
    line = await client.request("INSTRUCTION_SHOW_INQUIRE", {})
    assert line == {"robot": 1, "jobname": "LONG", "num": 2}
    # a running job cannot be edited
    await client.send("JOB_ERASE_INSTR", {"pos": 2})
    await pushes.wait("ERROR_CODE", lambda p: "running" in p["data"])
    await client.send("STOP_JOB_RUN", {"robot": 1})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=1.0)
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] == 1, timeout=1.0)


async def test_mode_change_during_a_timer_stops_the_job(sim, client, pushes):
    await make_job(client, "LONG2", [{"type": 7, "time": 30}, {"type": 16, "port": 10, "value": 1}])
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "LONG2", "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 2)
    await client.send("OPERATION_MODE_SET", {"mode": 0})
    err = await pushes.wait("ERROR_CODE", timeout=1.0)
    assert "LONG2" in err["data"] and "servo" in err["data"]
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=1.0)
    assert sim.io.dout[9] == 0


async def test_refusals_before_running(sim, client, pushes):
    await make_job(client, "R", [{"type": 7, "time": 0.01}])
    await client.send("OPERATION_MODE_SET", {"mode": 2})
    await client.send("SERVO_STATUS_SET", {"robot": 1, "status": 0})
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] == 0)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "R", "line": 1, "continueRun": 0})
    assert "servo" in (await pushes.wait("ERROR_CODE"))["data"]
    await client.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "NOJOB", "line": 1, "continueRun": 0})
    assert "NOJOB" in (await pushes.wait("ERROR_CODE", lambda p: "NOJOB" in p["data"]))["data"]
    assert not pushes.of("PROGRAMRUN_STATUS_RESPOND")


async def test_control_flow_on_variables(sim, client, pushes):
    prog = [
        {"type": 41, "varname": "I001", "value": 0},
        {"type": 13, "condition": "I001<3"},
        {"type": 42, "varname": "I001", "value": 1},
        {"type": 14},
        {"type": 9, "condition": "I001==3 && IN#(1)==OFF"},
        {"type": 16, "port": 1, "value": 1},
        {"type": 11, "condition": "I001==2"},
        {"type": 16, "port": 2, "value": 1},
        {"type": 10},
        {"type": 16, "port": 3, "value": 1},
        {"type": 12},
        {"type": 16, "port": 4, "value": 1, "logout": True},  # commented out: skipped
        {"type": 51, "label": "SKIP"},
        {"type": 16, "port": 6, "value": 1},
        {"type": 50, "label": "SKIP"},
        {"type": 16, "port": 7, "value": 1},
    ]
    await make_job(client, "FLOW", prog)
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "FLOW", "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert sim.io.dout[:7] == [1, 0, 0, 0, 0, 0, 1]
    assert not pushes.of("ERROR_CODE")
    # the WHILE body (line 4) ran three times, its head (line 3) was checked four times;
    # the ELSEIF and ELSE branches (lines 9, 11) and the jumped-over line 15 never ran
    nums = [p["num"] for p in pushes.of("INSTRUCTION_COMPLETION")]
    assert nums.count(4) == 3 and nums.count(3) == 4
    assert 9 not in nums and 11 not in nums and 15 not in nums and nums[-1] == 18


async def test_wait_on_din_and_cycles(sim, client, pushes):
    await make_job(client, "W", [{"type": 18, "port": 3, "value": 1, "time": 0}, {"type": 16, "port": 8, "value": 1}])
    await to_run_mode(client, pushes)
    await client.send("CYCLE_INDEX_SET", {"robot": 1, "index": 2})
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "W", "line": 1, "continueRun": 0})
    await pushes.wait("INSTRUCTION_COMPLETION", lambda p: p["num"] == 1)
    await asyncio.sleep(0.1)
    assert sim.io.dout[7] == 0  # still waiting for DIN 3
    sim.set_din(3, 1)
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert sim.io.dout[7] == 1
    cycle = await client.request("CYCLE_COUNT_INQUIRE", {"robot": 1})
    assert cycle == {"robot": 1, "count": 2, "index": 2}


async def test_teach_mode_runs_one_line_and_step_mode(sim, client, pushes):
    await make_job(client, "T", [{"type": 16, "port": 1, "value": 1}, {"type": 16, "port": 2, "value": 1}])
    # teach mode, deadman held (preset ready): a trial run of line 2 only
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "T", "line": 2, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert sim.io.dout[:2] == [1, 0]
    assert sim.robot(1).servo == 3  # teach mode: the deadman keeps it running
    row = await client.request("CURRENTROWRUN_INQUIRE", {"robot": 1})
    assert row == {"robot": 1, "jobfilename": "T", "num": 3}
    # step mode in run mode: each start runs one line from the cursor
    await to_run_mode(client, pushes)
    await client.send("JOBEXE_MODE_SET", {"robot": 1, "type": 0})
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "T", "line": 3, "continueRun": 1})
    await pushes.wait("INSTRUCTION_COMPLETION", lambda p: p["num"] == 3)
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert sim.io.dout[:2] == [1, 1]


async def test_pause_and_resume(sim, client, pushes):
    await make_job(client, "P", [{"type": 7, "time": 0.3}, {"type": 16, "port": 9, "value": 1}])
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "P", "line": 1, "continueRun": 0})
    await pushes.wait("INSTRUCTION_COMPLETION", lambda p: p["num"] == 1)
    await client.send("JOBEXE_MODE_SET", {"robot": 1, "type": 1})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 1)
    await asyncio.sleep(0.4)
    assert sim.io.dout[8] == 0
    await client.send("JOBEXE_MODE_SET", {"robot": 1, "type": 2})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=3)
    assert sim.io.dout[8] == 1


async def test_exe_mode_without_a_type_is_refused_not_step_mode(sim, client, pushes):
    # Regression: a missing type defaulted to 0, so every later run stopped after one line
    await client.send("JOBEXE_MODE_SET", {"robot": 1}, validate=False)
    err = await pushes.wait("ERROR_CODE", lambda p: "JOBEXE_MODE_SET" in p["data"])
    assert "needs a type" in err["data"]
    await make_job(client, "S", [{"type": 16, "port": 4, "value": 1}, {"type": 16, "port": 5, "value": 1}])
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "S", "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=3)
    assert sim.io.dout[3:5] == [1, 1]  # the whole job ran


async def test_reverse_switch(sim, client, pushes):
    await client.send("REVERSEORDER_RUN", {"robot": 1, "switch": True}, validate=False)
    assert (await pushes.wait("REVERSEORDER_RUN_RESPOND"))["switch"] is True
    await client.send("REVERSEORDER_RUN_INQUIRE", {"robot": 1}, validate=False)
    await pushes.wait("REVERSEORDER_RUN_RESPOND", lambda p: p["switch"] is True)


# -------------------------------------------------------------------------------- variables


async def test_global_and_local_variables(sim, client, pushes):
    await client.send("GLOBAL_VARIANT_SET", {"varName": "GI001", "varType": 2, "varValue": 14.0, "varNote": "count"}, validate=False)
    one = await client.request("GLOBAL_VARIANT_INQUIRE_560B", {"varType": 2, "varName": "GI001"}, validate=False)
    assert one == {"varType": 2, "varName": "GI001", "varValue": 14.0, "varNote": "count"}
    all_ = await client.request("GLOBAL_VARIANT_INQUIRE", {"varType": 2}, validate=False)
    assert all_["varNum"] == 1 and all_["varList"][0]["varName"] == "GI001"
    await client.send("GLOBAL_POSITION_SET", {"robot": 1, "posName": "G001", "coord": 0, "pos": [1, 2, 3, 4, 5, 6], "note": "home"}, validate=False)
    p = await client.request("GLOBAL_POSITION_INQUIRE", {"robot": 1, "posName": "G001"}, validate=False)
    assert p["posValue"] == [0, 0, 1, 2, 3, 4, 5, 6] and p["posNote"] == "home"
    await make_job(client, "V", [{"type": 42, "varname": "GI001", "value": 1}], {"P0001": [1, 2, 3, 4, 5, 6]})
    await client.send("JOB_MODIFY_VALUEVAR", {"varType": 2, "varName": "I002", "varValue": 7}, validate=False)
    lv = await client.request("LOCAL_POS_VALUE_VAR_INQUIRE", {"robot": 1, "vartype": 2, "varname": "I002"}, validate=False)
    assert lv["isExist"] is True and lv["value"] == 7 and lv["jobname"] == "V"
    lp = await client.request("LOCAL_POS_P_VAR_INQUIRE", {"robot": 1, "varname": "P001"}, validate=False)
    assert lp["pos"] == [0, 0, 1, 2, 3, 4, 5, 6]
    # a job changes a global variable
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "V", "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    one = await client.request("GLOBAL_VARIANT_INQUIRE_560B", {"varType": 2, "varName": "GI001"}, validate=False)
    assert one["varValue"] == 15.0


async def test_state_survives_a_restart(tmp_path):
    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    await make_job(c, "KEEP", [{"type": 16, "port": 3, "value": 1}])
    await c.send("JOBFILE_MAINJOB_SET", {"robot": 1, "jobName": "KEEP"})
    await c.send("CYCLE_INDEX_SET", {"robot": 1, "index": 5})
    await c.send("GLOBAL_VARIANT_SET", {"varName": "GD002", "varType": 3, "varValue": 2.5, "varNote": ""}, validate=False)
    await c.send("ROBOT_INTERFERRANGE_SET", {"robot": 1, "num": 2, "param": {"maxX": "10", "minX": "-10", "port": 3, "value": 1, "enable": True}}, validate=False)
    before = await job_list(c)
    await c.close()
    await sim.stop()

    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    try:
        assert await job_list(c) == before
        main = await c.request("JOBFILE_MAINJOB_", {"robot": 1}, validate=False)
        assert main["jobName"] == "KEEP"
        assert (await c.request("CYCLE_COUNT_INQUIRE", {"robot": 1}))["index"] == 5
        v = await c.request("GLOBAL_VARIANT_INQUIRE_560B", {"varType": 3, "varName": "GD002"}, validate=False)
        assert v["varValue"] == 2.5
        z = await c.request("ROBOT_INTERFERRANGE_INQUIRE", {"robot": 1, "num": 2}, validate=False)
        assert z["param"]["maxX"] == "10" and z["param"]["enable"] is True
        z1 = await c.request("ROBOT_INTERFERRANGE_INQUIRE", {"robot": 1, "num": 1}, validate=False)
        assert z1["param"]["enable"] is False
    finally:
        await c.close()
        await sim.stop()


async def test_linear_and_circular_moves_reach_their_points(sim, client, pushes):
    here = (await client.request("CURRENTPOS_INQUIRE", {"robot": 1, "coord": 1}))["pos"][:6]
    x, y, z = here[:3]
    pts = {"P0001": [x, y, z - 20, *here[3:]], "P0002": [x + 40, y + 40, z - 20, *here[3:]], "P0003": [x + 80, y, z - 20, *here[3:]]}

    def mv(t, n):
        return {"type": t, "positionId": n, "velocity": 500, "vUnit": 1, "acc": 100, "dec": 100, "pl": 0}

    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "ARC"})
    for i, ins in enumerate([mv(2, "P0001"), mv(3, "P0001"), mv(3, "P0002"), mv(3, "P0003")]):
        await client.send("JOB_INSERT_INSTR", {"pos": i + 2, "cmd": ins}, validate=False)
    for n, v in pts.items():
        await client.send("JOB_INSERT_POS", {"robotpos": {"key": n, "ctype": 1, "data": v}})
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "ARC", "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=10)
    assert not pushes.of("ERROR_CODE")
    end = (await client.request("CURRENTPOS_INQUIRE", {"robot": 1, "coord": 1}))["pos"][:3]
    assert [round(a - b, 1) for a, b in zip(end, pts["P0003"][:3])] == [0, 0, 0]


async def test_unclosed_block_is_refused_before_anything_moves(sim, client, pushes):
    await make_job(client, "OPEN", [{"type": 13, "condition": "I001<3"}, {"type": 16, "port": 11, "value": 1}])
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "OPEN", "line": 1, "continueRun": 0})
    err = await pushes.wait("ERROR_CODE")
    assert "OPEN" in err["data"] and "line 2" in err["data"] and "never closed" in err["data"]
    assert not pushes.of("PROGRAMRUN_STATUS_RESPOND") and sim.io.dout[10] == 0


async def test_second_robot_has_its_own_jobs(tmp_path):
    sim = Simulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=tmp_path, robots=2, preset="ready"))
    await sim.start()
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    p = Pushes(c)
    try:
        await c.send("JOBFILE_CREATE", {"robot": 2, "jobName": "R2JOB"})
        await c.send("JOBFILE_CREATE", {"robot": 1, "jobName": "R1JOB"})
        r = await c.request("JOBFILE_LIST_INQUIRE", {})
        assert r["summary"] == {"absolutepath": ["/job/R1/", "/job/R2/"], "jobfilenum": [1, 1]}
        assert [(x["robot"], x["jobfilelist"][0]["name"]) for x in r["parts"]] == [(1, "R1JOB.JBR"), (2, "R2JOB.JBR")]
        assert (tmp_path / "job" / "R2" / "R2JOB.JBR").is_file()
        await c.send("JOBFILE_CREATE", {"robot": 3, "jobName": "X"})
        assert "robot 3 does not exist" in (await p.wait("ERROR_CODE"))["data"]
    finally:
        await c.close()
        await sim.stop()


async def test_losing_the_pendant_stops_the_job(tmp_path):
    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    p = Pushes(c)
    try:
        await make_job(c, "LOST", [{"type": 7, "time": 0.3}, {"type": 16, "port": 12, "value": 1}])
        await to_run_mode(c, p)
        await c.send("START_JOB_RUN", {"robot": 1, "jobname": "LOST", "line": 1, "continueRun": 0})
        await p.wait("PROGRAMRUN_STATUS_RESPOND", lambda x: x["status"] == 2)
        await c.close()
        for _ in range(50):
            if sim.robot(1).run_status == 0:
                break
            await asyncio.sleep(0.02)
        await asyncio.sleep(0.4)
        assert sim.robot(1).run_status == 0 and sim.io.dout[11] == 0
        assert any("pendant" in m["data"] and "LOST" in m["data"] for m in sim.messages)
    finally:
        await sim.stop()


async def test_incremental_move(sim, client, pushes):
    imov = {"type": 5, "positionId": "P0001", "ParaV": {"data": 100, "m_vUnit": 2}, "ParaACC": {"data": 100}, "ParaDEC": {"data": 100}, "ParaPL": {"data": 0}}
    await make_job(client, "INC", [imov, imov], {"P0001": [2, 0, 0, 0, 0, 0]})
    start = list(sim.robot(1).joints)
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "INC", "line": 1, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0, timeout=5)
    assert not pushes.of("ERROR_CODE")
    assert round(sim.robot(1).joints[0] - start[0], 6) == 4.0


async def test_reverse_trial_goes_back_to_the_previous_point(sim, client, pushes):
    await make_job(client, "BACK", [movj("P0001"), movj("P0002")], {"P0001": [3, 0, 0, 0, -10, 0], "P0002": [6, 0, 0, 0, -10, 0]})
    await client.send("SPEED_SET", {"robot": 1, "speed": 100})
    # teach mode with the deadman held (preset ready): one line forward, then reverse from line 3
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "BACK", "line": 3, "continueRun": 0})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert round(sim.robot(1).joints[0], 6) == 6
    await client.send("REVERSEORDER_RUN", {"robot": 1, "switch": True}, validate=False)
    n = len(pushes.of("PROGRAMRUN_STATUS_RESPOND"))
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "BACK", "line": 3, "continueRun": 0})
    for _ in range(200):
        if len(pushes.of("PROGRAMRUN_STATUS_RESPOND")) >= n + 2:
            break
        await asyncio.sleep(0.01)
    assert round(sim.robot(1).joints[0], 6) == 3
    assert pushes.of("INSTRUCTION_COMPLETION")[-1]["num"] == 2


async def test_paused_job_is_a_new_run_after_a_mode_change(sim, client, pushes):
    await make_job(client, "PM", [{"type": 16, "port": 13, "value": 1}, {"type": 7, "time": 0.3}, {"type": 16, "port": 14, "value": 1}])
    await to_run_mode(client, pushes)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "PM", "line": 1, "continueRun": 0})
    await pushes.wait("INSTRUCTION_COMPLETION", lambda p: p["num"] == 2)
    await client.send("JOBEXE_MODE_SET", {"robot": 1, "type": 1})
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 1)
    await client.send("OPERATION_MODE_SET", {"mode": 1})  # remote
    await pushes.wait("OPERATION_MODE_RESPOND", lambda p: p["mode"] == 1)
    sim.set_dout(13, 0)
    await client.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "PM", "line": 1, "continueRun": 1})
    await pushes.wait("INSTRUCTION_COMPLETION", lambda p: p["num"] == 4, timeout=3)
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    # a new run (the paused one was dropped) that continues from the cursor: line 3 again, not line 2
    assert sim.io.dout[12] == 0 and sim.io.dout[13] == 1
    assert [p["num"] for p in pushes.of("INSTRUCTION_COMPLETION")][-3:] == [3, 4, 5]


async def test_instruction_without_a_job_file_and_the_socket_queue(sim, client, pushes):
    here = list(sim.robot(1).joints)
    target = [here[0] + 4, *here[1:6]]
    # 0x3001: one instruction, no job file (teach mode, deadman held)
    await client.send("FILE_INSTRUCTION", {"robot": 1, "type": 16, "port": 15, "value": 1}, validate=False)
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    assert sim.io.dout[14] == 1
    # 0x50B4 is refused until 0x50B1 opens the socket motion mode
    move = {"type": 1, "RobotPos": {"ctype": 0, "data": target}, "ParaV": {"data": 100, "m_vUnit": 2}, "ParaACC": {"data": 100}, "ParaDEC": {"data": 100}, "ParaPL": {"data": 0}}
    await client.send("SOCKET_MOTION_QUEUE_SEND", {"robot": 1, "data": [move]}, validate=False)
    assert "socket motion mode is off" in (await pushes.wait("ERROR_CODE"))["data"]
    assert (await client.request("SOCKET_MOTION_MODE_SET", {"robot": 1, "open": True}, validate=False))["open"] is True
    n = len(pushes.of("PROGRAMRUN_STATUS_RESPOND"))
    await client.send("SOCKET_MOTION_QUEUE_SEND", {"robot": 1, "data": [move, {"type": 16, "port": 16, "value": 1}]}, validate=False)
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0 and len(pushes.of("PROGRAMRUN_STATUS_RESPOND")) > n + 1, timeout=5)
    assert round(sim.robot(1).joints[0] - target[0], 6) == 0 and sim.io.dout[15] == 1
    assert not pushes.of("ERROR_CODE")[1:]
    # Regression: an error in a queue read "job  line 2: ..." (no job name)
    await client.send("SOCKET_MOTION_QUEUE_SEND", {"robot": 1, "data": [{"type": 16, "port": 99, "value": 1}]}, validate=False)
    err = await pushes.wait("ERROR_CODE", lambda p: "line" in p["data"])
    assert err["data"].startswith("instruction queue line 2: ") and "job " not in err["data"]


from hypothesis import given, settings
from hypothesis import strategies as st


@settings(max_examples=60, deadline=None)
@given(
    notes=st.lists(st.text(max_size=20), min_size=1, max_size=3),
    values=st.lists(st.integers(-1000, 1000), min_size=1, max_size=3),
    created=st.text(max_size=30),
    data=st.lists(st.floats(-1000, 1000, allow_nan=False), min_size=6, max_size=7),
)
def test_job_text_round_trips_whatever_notes_and_values(notes, values, created, data):
    variables = {f"I{i + 1:03d}": {"value": v, "note": n} for i, (v, n) in enumerate(zip(values, notes))}
    job = Job("H", created=created, instructions=[normalize({"type": 125, "note": notes[0]})],
              points={"P0001": {"ctype": 0, "data": data}}, variables=variables)
    again = Job.from_text(job.to_text())
    assert again.instructions == job.instructions
    assert again.points == job.points
    assert {k: v["value"] for k, v in again.variables.items()} == values_by_name(variables)
    assert [v["note"] for v in again.variables.values()] == [" ".join(v["note"].split()) for v in variables.values()]
    assert Job.from_text(again.to_text()).to_text() == again.to_text()


def values_by_name(variables):
    return {k: v["value"] for k, v in variables.items()}


def test_message_codes_are_distinct_and_named():
    from pendant_tui.simulator import refusals

    names = [k for k, v in vars(refusals).items() if k.isupper() and isinstance(v, int) and k != "CODES"]
    values = [getattr(refusals, k) for k in names]
    assert len(set(values)) == len(values)  # one meaning per code
    assert sorted(refusals.CODES) == sorted(values) and 0 not in refusals.CODES


async def test_job_and_run_refusals_push_their_codes(sim, client, pushes):
    from pendant_tui.simulator import refusals as codes

    def code_of(fragment: str):
        return lambda p: fragment in p["data"]

    await make_job(client, "A", [{"type": 7, "time": 0.01}])
    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "A"})
    assert (await pushes.wait("ERROR_CODE", code_of("already exists")))["code"] == codes.JOB_EXISTS
    await client.send("JOBFILE_OPEN", {"robot": 1, "jobName": "nope"})
    assert (await pushes.wait("ERROR_CODE", code_of("nope")))["code"] == codes.JOB_NOT_FOUND
    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "../x"}, validate=False)
    assert (await pushes.wait("ERROR_CODE", code_of("invalid job name")))["code"] == codes.JOB_BAD_NAME
    await client.send("JOBFILE_CREATE", {"robot": 9, "jobName": "Z"}, validate=False)
    assert (await pushes.wait("ERROR_CODE", code_of("robot 9")))["code"] == codes.JOB_NO_ROBOT
    # the runner: a JobError's code survives into the run refusal; readiness and a failed run differ
    await client.send("OPERATION_MODE_SET", {"mode": 2})
    await client.send("SERVO_STATUS_SET", {"robot": 1, "status": 0})
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] == 0)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "A", "line": 1, "continueRun": 0})
    assert (await pushes.wait("ERROR_CODE", code_of("servo")))["code"] == codes.RUN_NOT_READY
    await client.send("SERVO_STATUS_SET", {"robot": 1, "status": 1})
    await pushes.wait("SERVO_STATUS_RESPOND", lambda p: p["status"] == 1)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "NOJOB", "line": 1, "continueRun": 0})
    assert (await pushes.wait("ERROR_CODE", code_of("NOJOB")))["code"] == codes.JOB_NOT_FOUND
    await make_job(client, "BAD", [movj("P0009")])
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "BAD", "line": 1, "continueRun": 0})
    assert (await pushes.wait("ERROR_CODE", code_of("P0009")))["code"] == codes.RUN_FAILED
    await pushes.wait("PROGRAMRUN_STATUS_RESPOND", lambda p: p["status"] == 0)
    await client.send("OPERATION_MODE_SET", {"mode": 0})
    await client.send("JOBFILE_EMPTY", {"robot": 1})
    assert (await pushes.wait("INFO_CODE", code_of("deleted")))["code"] == codes.JOBS_DELETED
    assert all(p["code"] != 0 for p in pushes.of("ERROR_CODE"))

"""Global points and variables, job points and local variables in the simulator: names, type
checks, persistence across a restart, load-time validation and the refusals. Over loopback with
ControllerClient against the real simulator."""

from __future__ import annotations

import asyncio
import json

import pytest

from protocol.catalog import CATALOG
from protocol.client import ControllerClient
from pendant_tui.simulator import refusals as codes
from pendant_tui.simulator.vars import vars_store

from pendant_helpers import SIM_HOST, start_sim
from pendant_helpers import client, sim  # noqa: F401  (fixtures)


class Pushes:
    """Every frame of the given words, as they arrive."""

    def __init__(self, client, *names: str):
        self.q: dict[str, asyncio.Queue] = {n: asyncio.Queue() for n in names}
        for n in names:
            client.subscribe(n, lambda f, p, n=n: self.q[n].put_nowait(p))

    async def next(self, name: str, timeout: float = 3.0):
        return await asyncio.wait_for(self.q[name].get(), timeout)

    def drain(self, name: str) -> list:
        out = []
        while not self.q[name].empty():
            out.append(self.q[name].get_nowait())
        return out


async def connect(sim) -> ControllerClient:
    c = ControllerClient(reconnect=False)
    await c.connect(SIM_HOST, sim.port)
    return c


async def send(client, name, payload):
    await client.send(name, payload, validate=False)  # the simulator's own checks are under test


# --- global points ------------------------------------------------------------------------------------------


async def test_global_points_take_both_names_answer_gp_and_survive_a_restart(tmp_path):
    sim = await start_sim(tmp_path)
    c = await connect(sim)
    try:
        pushes = Pushes(c, "GLOBAL_POSITION_RESPOUND")
        await send(c, "GLOBAL_POSITION_SET", {"robot": 1, "posName": "G001", "coord": 0, "pos": [1, 2, 3, 4, 5, 6], "note": "home"})
        pushed = await pushes.next("GLOBAL_POSITION_RESPOUND")
        assert pushed["posName"] == "GP0001" and pushed["posValue"] == [0, 0, 1, 2, 3, 4, 5, 6]
        # the same point under its other spellings; GP0001 written later overwrites it
        await send(c, "GLOBAL_POSITION_SET", {"robot": 1, "posName": "gp1", "coord": 1, "pos": [400, 0, 500, 180, 0, 0],
                                               "configuration": 2, "note": "over the table"})
        await pushes.next("GLOBAL_POSITION_RESPOUND")
        for spelling in ("GP0001", "G001", "G1"):
            p = await c.request("GLOBAL_POSITION_INQUIRE", {"robot": 1, "posName": spelling}, validate=False)
            assert p["posName"] == "GP0001" and p["posValue"] == [1, 2, 400, 0, 500, 180, 0, 0], spelling
            assert p["posNote"] == "over the table" and p["tool"] == 0 and p["user"] == 0
        await send(c, "GLOBAL_POSITION_SET", {"robot": 1, "posName": "GP0012", "coord": 0, "pos": [0, 0, 0, 0, -90, 0]})
        await pushes.next("GLOBAL_POSITION_RESPOUND")
        listing = await c.request("GLOBAL_ALLPOSITION_INQUIRE", {"robot": 1})
        assert sorted(listing["globalPosition"]) == ["GP0001", "GP0012"] and "next" not in listing
        assert listing["note"]["GP0001"] == "over the table" and listing["tool"] == {"GP0001": 0, "GP0012": 0}
    finally:
        await c.close()
        await sim.stop()
    # a restart on the same state dir serves the same points
    sim = await start_sim(tmp_path)
    c = await connect(sim)
    try:
        listing = await c.request("GLOBAL_ALLPOSITION_INQUIRE", {"robot": 1})
        assert listing["globalPosition"] == {"GP0001": [1, 2, 400, 0, 500, 180, 0, 0], "GP0012": [0, 0, 0, 0, 0, 0, -90, 0]}
        # clearing (pos []) removes it, and that survives a restart too
        await send(c, "GLOBAL_POSITION_SET", {"robot": 1, "posName": "GP0012", "pos": []})
        p = await c.request("GLOBAL_POSITION_INQUIRE", {"robot": 1, "posName": "GP0012"})
        assert p["posValue"] == []
    finally:
        await c.close()
        await sim.stop()
    saved = json.loads((tmp_path / "vars.json").read_text("utf-8"))
    assert list(saved["points"]["1"]) == ["GP0001"]


async def test_global_point_refusals_name_the_cause(sim, client):
    errors = Pushes(client, "ERROR_CODE")
    bad = [
        ({"posName": "P001", "pos": [0] * 6}, "invalid global point name 'P001'"),
        ({"posName": "GP0000", "pos": [0] * 6}, "invalid global point name 'GP0000'"),
        ({"posName": "GP0002", "pos": [1, "x", 3]}, "GP0002: 'pos' must be a list of 1-16 finite numbers"),
        ({"posName": "GP0002", "pos": [1, 2, 3], "coord": 1}, "GP0002: a Cartesian point needs six values"),
        ({"posName": "GP0002", "pos": [0] * 6, "coord": 7}, "GP0002: 'coord' must be 0 joint"),
        ({"posName": "GP0002", "pos": [400, 0, 500, 180, 0, 0], "coord": 1, "tool": 3}, "GP0002: tool 3 is not defined"),
        ({"posName": "GP0002", "pos": [10, 0, 5, 0, 0, 0], "coord": 3, "user": 4}, "GP0002: user frame 4 is not defined"),
        ({"posName": "GP0002", "pos": [0] * 6, "note": "two\nlines"}, "GP0002: the note must be one line"),
    ]
    for payload, text in bad:
        await send(client, "GLOBAL_POSITION_SET", {"robot": 1, "coord": 0, **payload})
        err = await errors.next("ERROR_CODE")
        assert text in err["data"] and err["code"] == codes.VAR_REFUSED, (payload, err)
    listing = await client.request("GLOBAL_ALLPOSITION_INQUIRE", {"robot": 1})
    assert listing["globalPosition"] == {}  # nothing was stored
    # a defined tool is fine: the point keeps the tool it was taught with
    await send(client, "TOOLPARAMETER_SET", {"robot": 1, "toolNum": 3, "tool": {"x": 0, "y": 0, "z": 100, "A": 0, "B": 0, "C": 0}})
    await send(client, "GLOBAL_POSITION_SET", {"robot": 1, "posName": "GP0002", "pos": [400, 0, 500, 180, 0, 0], "coord": 1, "tool": 3})
    p = await client.request("GLOBAL_POSITION_INQUIRE", {"robot": 1, "posName": "GP0002"})
    assert p["tool"] == 3 and p["posValue"][0] == 1


async def test_999_global_points_are_answered_in_pages_that_fit_a_frame(sim, client):
    st = vars_store(sim)
    for i in range(1, 1000):
        st.robot_points(1)[f"GP{i:04d}"] = {"coord": 0, "pos": [i + 0.123456, -45.5, 30.25, 0.0, -90.0, 180.0],
                                            "note": f"point number {i}", "configuration": 0, "tool": 0, "user": 0}
    st.save()
    seen: dict = {}
    start = None
    pages = 0
    while True:
        payload = {"robot": 1} if start is None else {"robot": 1, "start": start}
        page = await client.request("GLOBAL_ALLPOSITION_INQUIRE", payload, timeout=5)
        pages += 1
        assert not set(page["globalPosition"]) & set(seen)
        seen.update(page["globalPosition"])
        start = page.get("next")
        if start is None:
            break
    assert len(seen) == 999 and pages >= 2
    assert seen["GP0999"][2] == pytest.approx(999.123456)


# --- global variables ---------------------------------------------------------------------------------------


async def test_setting_a_global_variable_pushes_the_word_the_catalog_names(sim, client):
    # issue 8 item 8: catalog and simulator agree on the push of 0x5607
    respond = CATALOG.resolve("GLOBAL_VARIANT_SET").respond
    assert respond == CATALOG.code("GLOBAL_VARIANT_RESPOUND")
    got: asyncio.Queue = asyncio.Queue()
    client.subscribe(None, lambda f, p: got.put_nowait((f.command, p)) if f.command in (respond, CATALOG.code("GLOBAL_VARIANT_RESPOND")) else None)
    await send(client, "GLOBAL_VARIANT_SET", {"varName": "GI001", "varType": 2, "varValue": 7, "varNote": "parts"})
    code, payload = await asyncio.wait_for(got.get(), 3)
    assert code == respond and payload == {"varName": "GI001", "varNote": "parts", "varType": 2, "varValue": 7.0}


async def test_global_variables_check_their_type_and_survive_a_restart(tmp_path):
    sim = await start_sim(tmp_path)
    c = await connect(sim)
    try:
        errors = Pushes(c, "ERROR_CODE")
        pushes = Pushes(c, "GLOBAL_VARIANT_RESPOUND")
        bad = [
            ({"varName": "GI001", "varType": 2, "varValue": 1.5}, "GI001 is an int: 1.5 is not a whole number"),
            ({"varName": "GB003", "varType": 1, "varValue": 2}, "GB003 is a bool: 2 is not 0 or 1"),
            ({"varName": "GI001", "varType": 3, "varValue": 1.5}, "GI001 is a int (varType 2), not varType 3"),
            ({"varName": "GD001", "varType": 3, "varValue": "abc"}, "GD001: 'abc' is not a finite number"),
            ({"varName": "GX001", "varType": 3, "varValue": 1}, "invalid global variable name 'GX001'"),
            ({"varName": "GS001", "varType": 4, "varString": "a\nb"}, "GS001 is a string: 'varString' must be one line"),
        ]
        for payload, text in bad:
            await send(c, "GLOBAL_VARIANT_SET", payload)
            err = await errors.next("ERROR_CODE")
            assert text.replace("a int", "an int") in err["data"].replace("a int", "an int") and err["code"] == codes.VAR_REFUSED, (payload, err)
        assert pushes.drain("GLOBAL_VARIANT_RESPOUND") == []  # nothing was set
        good = [
            ({"varName": "GI1", "varType": 2, "varValue": -3, "varNote": "offset"}, ("GI001", -3.0)),
            ({"varName": "GD002", "varType": 3, "varValue": 1.5}, ("GD002", 1.5)),
            ({"varName": "GB003", "varType": 1, "varValue": 1}, ("GB003", 1.0)),
        ]
        for payload, (name, value) in good:
            await send(c, "GLOBAL_VARIANT_SET", payload)
            p = await pushes.next("GLOBAL_VARIANT_RESPOUND")
            assert (p["varName"], p["varValue"]) == (name, value)
        await send(c, "GLOBAL_VARIANT_SET", {"varName": "GS001", "varType": 4, "varString": "weld seam A", "varNote": "label"})
        p = await pushes.next("GLOBAL_VARIANT_RESPOUND")
        assert p["varString"] == "weld seam A" and p["varType"] == 4
    finally:
        await c.close()
        await sim.stop()
    sim = await start_sim(tmp_path)
    c = await connect(sim)
    try:
        ints = await c.request("GLOBAL_VARIANT_INQUIRE", {"varType": 2})
        assert ints["varNum"] == 1 and ints["varList"] == [{"varName": "GI001", "varNote": "offset", "varValue": -3.0}]
        one = await c.request("GLOBAL_VARIANT_INQUIRE_560B", {"varType": 3, "varName": "GD002"})
        assert one["varValue"] == 1.5
        strings = await c.request("GLOBAL_VARIANT_INQUIRE", {"varType": 4}, validate=False)
        assert strings["varList"][0]["varString"] == "weld seam A"
    finally:
        await c.close()
        await sim.stop()


async def test_invalid_state_files_are_reported_and_never_served(tmp_path, caplog):
    (tmp_path / "vars.json").write_text(json.dumps({
        "points": {"1": {
            "G001": {"coord": 0, "pos": [1, 2, 3, 4, 5, 6], "note": ""},  # an older file's name: read as GP0001
            "GP0002": {"coord": 9, "pos": [1, 2, 3, 4, 5, 6], "note": ""},
            "GP0003": {"coord": 0, "pos": ["a", 2], "note": ""},
            "GP0004": {"coord": 1, "pos": [1e400, 0, 0, 0, 0, 0], "note": ""},  # Infinity in the file
            "Q7": {"coord": 0, "pos": [0], "note": ""},
        }},
        "variables": {"GI001": {"type": 2, "value": 1.5, "note": ""}, "GD001": {"type": 3, "value": 2.5, "note": "ok"},
                      "GB001": {"type": 1, "value": "yes", "note": ""}},
    }).replace("1e+400", "Infinity"), "utf-8")
    (tmp_path / "tables.json").write_text(json.dumps({"tool_calibration": {"1:2": {"0": [0, 0, "x"], "1": [1, 2, 3, 4, 5, 6]}},
                                                       "user_calibration": {"1:1": "nope"}}), "utf-8")
    sim = await start_sim(tmp_path)
    c = await connect(sim)
    try:
        listing = await c.request("GLOBAL_ALLPOSITION_INQUIRE", {"robot": 1})
        assert listing["globalPosition"] == {"GP0001": [0, 0, 1, 2, 3, 4, 5, 6]}
        doubles = await c.request("GLOBAL_VARIANT_INQUIRE", {"varType": 3})
        assert [v["varName"] for v in doubles["varList"]] == ["GD001"]
        assert (await c.request("GLOBAL_VARIANT_INQUIRE", {"varType": 2}))["varList"] == []
        marks = await c.request("TOOL_CALIBRATION_MARK_INQUIRE", {"robot": 1, "toolNum": 2}, validate=False)
        assert marks["state"] == [0, 1, 0, 0, 0, 0, 0]
        problems = vars_store(sim).load_problems
        assert any("GP0002" in p for p in problems) and any("GP0003" in p for p in problems)
        assert any("GP0004" in p for p in problems) and any("'Q7'" in p for p in problems)
        assert any("GI001" in p for p in problems) and any("GB001" in p for p in problems)
        assert any("user_calibration" in p for p in problems)
        assert "dropped; defaults stand" in caplog.text
        # the next save writes only what was valid (and strict JSON: no Infinity)
        await send(c, "GLOBAL_VARIANT_SET", {"varName": "GI002", "varType": 2, "varValue": 4})
        await c.request("GLOBAL_VARIANT_INQUIRE_560B", {"varType": 2, "varName": "GI002"})
    finally:
        await c.close()
        await sim.stop()
    saved = json.loads((tmp_path / "vars.json").read_text("utf-8"), parse_constant=lambda c: pytest.fail(f"{c} written"))
    assert list(saved["points"]["1"]) == ["GP0001"] and sorted(saved["variables"]) == ["GD001", "GI002"]


# --- job points and local variables -------------------------------------------------------------------------


async def make_job(client, name: str) -> None:
    await send(client, "JOBFILE_CREATE", {"robot": 1, "jobName": name})
    await send(client, "JOB_INSERT_POS", {"robotpos": {"key": "P0001", "ctype": 0, "data": [1, 2, 3, 4, 5, 6]}})
    await send(client, "JOB_MODIFY_VALUEVAR", {"varType": 2, "varName": "I001", "varValue": 3})
    await send(client, "JOB_MODIFY_VALUEVAR", {"varType": 3, "varName": "D001", "varValue": 0.25})


async def test_job_point_and_variable_edits_change_the_file_and_type_check(sim, client):
    errors = Pushes(client, "ERROR_CODE")
    await make_job(client, "EDIT")
    await send(client, "JOB_MODIFY_POS", {"robotpos": {"key": "P0001", "ctype": 0, "data": [9, 8, 7, 6, 5, 4]}})
    await send(client, "JOB_MODIFY_VALUEVAR", {"varType": 2, "varName": "I001", "varValue": 1.5})
    err = await errors.next("ERROR_CODE")
    assert "I001 is an int: 1.5 is not a whole number" in err["data"] and err["code"] == codes.JOB_BAD_EDIT
    await send(client, "JOB_MODIFY_VALUEVAR", {"varType": 3, "varName": "I001", "varValue": 2})
    err = await errors.next("ERROR_CODE")
    assert "I001 is varType 2, not 3" in err["data"]
    p = await client.request("LOCAL_POS_P_VAR_INQUIRE", {"robot": 1, "varname": "P001", "jobname": "EDIT"})
    assert p["jobname"] == "EDIT" and p["pos"] == [0, 0, 9, 8, 7, 6, 5, 4]
    v = await client.request("LOCAL_POS_VALUE_VAR_INQUIRE", {"robot": 1, "vartype": 2, "varname": "I001", "jobname": "EDIT"})
    assert v["isExist"] is True and v["value"] == 3  # the refused 1.5 changed nothing
    text = (sim.state_dir / "job" / "R1" / "EDIT.JBR").read_text("utf-8")
    assert "P0001" in text and "9" in text and "I001" in text
    # another job, named in the query, while EDIT stays open
    await make_job(client, "OTHER")
    await send(client, "JOBFILE_OPEN", {"robot": 1, "jobName": "EDIT"})
    v = await client.request("LOCAL_POS_VALUE_VAR_INQUIRE", {"robot": 1, "vartype": 3, "varname": "D001", "jobname": "OTHER"})
    assert v["jobname"] == "OTHER" and v["value"] == 0.25
    v = await client.request("LOCAL_POS_VALUE_VAR_INQUIRE", {"robot": 1, "vartype": 3, "varname": "D001", "jobname": "NOPE"})
    assert v["isExist"] is False and v["jobname"] == ""
    err = await errors.next("ERROR_CODE")
    assert "NOPE" in err["data"]


async def test_job_edits_are_refused_while_that_job_runs(sim, client):
    errors = Pushes(client, "ERROR_CODE")
    await make_job(client, "BUSY")
    await send(client, "JOB_INSERT_INSTR", {"pos": 2, "cmd": {"type": 7, "time": 30}})  # TIMER 30 s keeps it running
    await send(client, "OPERATION_MODE_SET", {"mode": 2})
    status: asyncio.Queue = asyncio.Queue()
    client.subscribe("PROGRAMRUN_STATUS_RESPOND", lambda f, p: status.put_nowait(p))
    await send(client, "START_JOB_RUN", {"robot": 1, "jobname": "BUSY", "line": 1, "continueRun": 0})
    while (await asyncio.wait_for(status.get(), 5)).get("status") != 2:
        pass
    before = (sim.state_dir / "job" / "R1" / "BUSY.JBR").read_text("utf-8")
    for name, payload in (
        ("JOB_MODIFY_POS", {"robotpos": {"key": "P0001", "ctype": 0, "data": [0, 0, 0, 0, 0, 0]}}),
        ("JOB_INSERT_POS", {"robotpos": {"key": "P0002", "ctype": 0, "data": [0, 0, 0, 0, 0, 0]}}),
        ("JOB_MODIFY_VALUEVAR", {"varType": 2, "varName": "I001", "varValue": 5}),
    ):
        await send(client, name, payload)
        err = await errors.next("ERROR_CODE")
        assert "job BUSY is running" in err["data"] and err["code"] == codes.JOB_RUNNING, name
    assert (sim.state_dir / "job" / "R1" / "BUSY.JBR").read_text("utf-8") == before
    # the running job's local values are what the query answers
    v = await client.request("LOCAL_POS_VALUE_VAR_INQUIRE", {"robot": 1, "vartype": 2, "varname": "I001", "jobname": "BUSY"})
    assert v["isExist"] is True and v["value"] == 3
    await send(client, "STOP_JOB_RUN", {"robot": 1})

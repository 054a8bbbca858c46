"""Simulator crafts at protocol level: pallet preview numbers and state, weld hand operations and
weld state (also from a running job), keyed tables, persistence."""

from __future__ import annotations

import asyncio

import pytest

from pendant_tui.simulator.crafts import layout
from protocol.client import ControllerClient

from pendant_helpers import SIM_HOST as HOST
from pendant_helpers import client, sim, start_sim  # noqa: F401  (fixtures)


async def ask(client, name, payload):
    return await client.request(name, payload, validate=False)


def xy(pieces):
    return [(p["X"], p["Y"], p["t"]) for p in pieces]


async def set_workpiece(client, **kw):
    wp = {"workpieceLength": 400, "workpieceWidth": 300, "workpieceHeight": 200, "workpieceGapX": 10, "workpieceGapY": 20, **kw}
    await client.send("PAL_WORKPIECE_PARM_SET", {"robot": 1, "craftID": 1, "pallet": wp}, validate=False)


async def test_rows_columns_preview(sim, client):
    await set_workpiece(client)
    await client.send(
        "PAL_PLANE_PARM_SET",
        {"robot": 1, "craftID": 1, "graphic": 1, "pallet": {"graphicType": 0, "transLenX": 5, "transLenY": 0,
                                                            "ranks": {"numX": 2, "numY": 2, "rotationAngleWhole": 0, "rotationAngleSingle": 0}}},
        validate=False,
    )
    r = await ask(client, "PAL_PLANE_PREVIEW_INQUIRE", {"robot": 1, "craftID": 1, "graphic": 1})
    p = r["pallet"]
    assert (p["workpieceLength"], p["workpieceWidth"], p["sum"], p["start"], p["count"]) == (400, 300, 4, 1, 4)
    # centres: pitch = size + gap, shifted 5 mm in X
    assert xy(p["eachVec"]) == [(205, 150, 0), (615, 150, 0), (205, 470, 0), (615, 470, 0)]


async def test_whole_rotation_and_other_layouts(sim, client):
    await set_workpiece(client, workpieceGapY=10)
    await client.send(
        "PAL_PLANE_PARM_SET",
        {"robot": 1, "craftID": 1, "graphic": 2, "pallet": {"graphicType": 0, "ranks": {"numX": 2, "numY": 1, "rotationAngleWhole": 90}}},
        validate=False,
    )
    r = await ask(client, "PAL_PLANE_PREVIEW_INQUIRE", {"robot": 1, "craftID": 1, "graphic": 2})
    got = [(round(x, 6), round(y, 6), t) for x, y, t in xy(r["pallet"]["eachVec"])]
    assert got == [(-150, 200, 90), (-150, 610, 90)]
    wp = {"workpieceLength": 400, "workpieceWidth": 300, "workpieceGapX": 10, "workpieceGapY": 10}
    inter = layout({"graphicType": 1, "intertwining": {"numX": 2, "numY": 2}}, wp)
    # row 1 lengthwise, row 2 crosswise (turned 90, 300 wide, 400 deep)
    assert xy(inter) == [(200, 150, 0), (610, 150, 0), (150, 510, 90), (460, 510, 90)]
    pin = layout({"graphicType": 2, "gearType": {}}, wp)
    assert xy(pin) == [(200, 150, 0), (560, 200, 90), (510, 560, 180), (150, 510, 270)]
    # pinwheel pieces never overlap: their footprints are disjoint boxes
    boxes = []
    for x, y, t in xy(pin):
        w, h = (400, 300) if t in (0, 180) else (300, 400)
        boxes.append((x - w / 2, y - h / 2, x + w / 2, y + h / 2))
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]
    custom = layout({"graphicType": 3, "custom": {"eachVec": [{"X": 1, "Y": 2, "t": 45, "dir": 0, "h": 0}]}}, wp)
    assert xy(custom) == [(1, 2, 45)]


async def test_big_preview_comes_in_pages(sim, client):
    got = []
    client.subscribe("PAL_PLANE_PREVIEW_RESPOND", lambda f, p: got.append(p))
    await client.send("PAL_PLANE_PARM_SET", {"robot": 1, "craftID": 3, "graphic": 1, "pallet": {"graphicType": 0, "ranks": {"numX": 10, "numY": 7}}}, validate=False)
    await client.send("PAL_PLANE_PREVIEW_INQUIRE", {"robot": 1, "craftID": 3, "graphic": 1}, validate=False)
    for _ in range(100):
        if len(got) >= 3:
            break
        await asyncio.sleep(0.02)
    assert [(p["pallet"]["start"], p["pallet"]["count"], p["pallet"]["sum"]) for p in got] == [(1, 30, 70), (31, 30, 70), (61, 10, 70)]


async def test_pallet_state_from_layers(sim, client):
    await set_workpiece(client)
    await client.send("PAL_PLANE_PARM_SET", {"robot": 1, "craftID": 1, "graphic": 1, "pallet": {"graphicType": 0, "ranks": {"numX": 3, "numY": 2}}}, validate=False)
    await client.send("PAL_PLANE_PARM_SET", {"robot": 1, "craftID": 1, "graphic": 2, "pallet": {"graphicType": 2}}, validate=False)
    await client.send("PAL_OVERLAP_PARM_SET", {"robot": 1, "craftID": 1, "pallet": {"floorSum": 3, "overlapType": 1, "graphicNum": [1, 2]}}, validate=False)
    await client.send("PAL_STATE_SET", {"robot": 1, "craftID": 1, "pallet": {"curLayerNum": 2, "curLayerPalletedWpNum": 3}}, validate=False)
    s = (await ask(client, "PAL_STATE_INQUIRE", {"robot": 1, "craftID": 1}))["pallet"]
    # layers: 6 (rows) + 4 (pinwheel) + 6 (rows)
    assert s == {"totalWpNum": 16, "totalLayerNum": 3, "curPalletedWpSum": 9, "curLayerNum": 2, "curLayerPalletedWpNum": 3, "curLayerWpSum": 4}
    # another craft keeps its own parameters
    other = await ask(client, "PAL_WORKPIECE_PARM_INQUIRE", {"robot": 1, "craftID": 2})
    assert other["craftID"] == 2 and other["pallet"]["workpieceGapY"] == 10
    mine = await ask(client, "PAL_WORKPIECE_PARM_INQUIRE", {"robot": 1, "craftID": 1})
    assert mine["pallet"]["workpieceGapY"] == 20


async def test_weld_hand_operations_and_state(sim, client):
    s = await ask(client, "WELDSTATE_INQUIRE", {})
    assert s["pistolSwitch"] == 0 and s["weldCurrent"] == 0
    await client.send("WELD_CURVOL_DIRECTSET", {"type": 1, "value": 180}, validate=False)
    await client.send("WELD_HANDOP_SET", {"type": 2, "value": 1}, validate=False)  # arc on, but welding disabled
    assert (await ask(client, "WELDSTATE_INQUIRE", {}))["pistolSwitch"] == 0
    await client.send("WELD_HANDOP_SET", {"type": 1, "value": 1}, validate=False)  # enable
    h = await ask(client, "WELD_HANDOP_INQUIRE", {})
    assert h["weldEnabled"] == 1 and h["handArconMode"] == 1 and h["newCurrent"] == 180
    await asyncio.sleep(0.05)
    s = await ask(client, "WELDSTATE_INQUIRE", {})
    assert s["pistolSwitch"] == 1 and s["arcingSuccess"] == 1 and s["weldCurrent"] == 180 and s["weldRunTime"] > 0
    await client.send("WELD_HANDOP_SET", {"type": 1, "value": 0}, validate=False)
    s = await ask(client, "WELDSTATE_INQUIRE", {})
    assert s["pistolSwitch"] == 0 and s["weldCurrent"] == 0


async def test_weld_state_follows_the_running_job(sim, client):
    pushed = []
    client.subscribe("WELDSTATE_RESPOND", lambda f, p: pushed.append(p))
    await client.send("WELD_HANDOP_SET", {"type": 1, "value": 1}, validate=False)
    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "WELD"})
    for i, ins in enumerate([{"type": 60}, {"type": 7, "time": 0.3}, {"type": 61}]):
        await client.send("JOB_INSERT_INSTR", {"pos": i + 2, "cmd": ins}, validate=False)
    await client.send("OPERATION_MODE_SET", {"mode": 2})
    await asyncio.sleep(0.05)
    await client.send("START_JOB_RUN", {"robot": 1, "jobname": "WELD", "line": 1, "continueRun": 0})
    await asyncio.sleep(0.15)
    assert (await ask(client, "WELDSTATE_INQUIRE", {}))["pistolSwitch"] == 1
    for _ in range(100):
        if sim.robot(1).run_status == 0 and pushed[-1]["pistolSwitch"] == 0:
            break
        await asyncio.sleep(0.02)
    # pushed on ARCON (torch on) and on ARCOF (off); the inquiry's reply is in between
    assert pushed[0]["pistolSwitch"] == 1 and pushed[-1]["pistolSwitch"] == 0
    assert (await ask(client, "WELDSTATE_INQUIRE", {}))["pistolSwitch"] == 0


async def test_tables_and_pallet_survive_restart(tmp_path):
    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    await c.send("PAL_WORKPIECE_PARM_SET", {"robot": 1, "craftID": 4, "pallet": {"workpieceLength": 123}}, validate=False)
    jobs = [{"name": "Q1", "times": 3}, {"name": "Q2", "times": 1}]
    await c.send("REMOTE_JOBFILE_SET", {"robot": 1, "jobFile": jobs, "remoteDefaultSpeed": 20}, validate=False)
    await c.send("VISION_RANGE_SET", {"robot": 1, "visionNum": 2, "visionRange": {"maxX": "1.5", "minX": "0"}}, validate=False)
    await c.close()
    await sim.stop()
    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    try:
        wp = await ask(c, "PAL_WORKPIECE_PARM_INQUIRE", {"robot": 1, "craftID": 4})
        assert wp["pallet"]["workpieceLength"] == 123 and wp["pallet"]["workpieceWidth"] == 300
        rj = await ask(c, "REMOTE_JOBFILE_INQUIRE", {"robot": 1})
        assert rj["jobFile"][:2] == jobs and len(rj["jobFile"]) == 10 and rj["remoteDefaultSpeed"] == 20
        res = await ask(c, "RESERVE_EXE_STATE_INQUIRE", {"robot": 1})
        assert [q["status"] for q in res["queue"][:3]] == [3, 3, 0]
        vr = await ask(c, "VISION_RANGE_INQUIRE", {"robot": 1, "visionNum": 2})
        assert vr["maxX"] == "1.5" and vr["maxY"] == ""
    finally:
        await c.close()
        await sim.stop()


async def test_tool_calibration_from_seven_points(sim, client):
    from pendant_tui.simulator.kinematics import inverse, mat_mul, pose_to_mat

    tool = [10.0, 20.0, 150.0, 0.0, 0.0, 30.0]  # what the calibration should find
    t_mat = pose_to_mat(tool)
    kin = sim.motion.kin(1)
    seed = [0.0, 10.0, 10.0, 0.0, 60.0, 0.0]

    def joints_for_tcp(pose):
        flange = mat_mul(pose_to_mat(pose), inverse(t_mat))
        return kin.ik_mat(flange, seed, [0.0] * 6)

    spot = [420.0, 30.0, 300.0]
    poses = [spot + [180.0, 0.0, 0.0], spot + [160.0, 0.0, 0.0], spot + [180.0, 20.0, 0.0], spot + [170.0, -15.0, 40.0]]
    joints = [joints_for_tcp(p) for p in poses]
    ref = pose_to_mat(poses[0])  # point 4: the reference, then straight along the tool's X and Z
    x_dir = [ref[i][0] for i in range(3)]
    z_dir = [ref[i][2] for i in range(3)]
    joints.append(joints_for_tcp(poses[0]))
    for d in (x_dir, z_dir):
        joints.append(joints_for_tcp([spot[i] + 50 * d[i] for i in range(3)] + poses[0][3:]))
    for n, q in enumerate(joints):
        sim.robot(1).joints[: len(q)] = q
        rec = await ask(client, "TOOLCALIBRATION_INQUIRE", {"robot": 1, "toolNum": 2, "pointNum": n})
        assert rec["pointNum"] == n and [round(a, 6) for a in rec["pos"][:6]] == [round(a, 6) for a in q[:6]]
    marks = await ask(client, "TOOL_CALIBRATION_MARK_INQUIRE", {"robot": 1, "toolNum": 2})
    assert marks["state"] == [1] * 7
    results = []
    client.subscribe("TOOLCALIBRATION_RESULT", lambda f, p: results.append(p))

    async def calibrate():
        n = len(results)
        await client.send("TOOLCALIBRATION_SET", {"robot": 1, "toolNum": 2}, validate=False)
        for _ in range(100):
            if len(results) > n:
                return results[-1]
            await asyncio.sleep(0.01)
        raise AssertionError("no TOOLCALIBRATION_RESULT")

    result = await calibrate()
    assert result["result"] is True and result["error"] < 0.01
    got = (await ask(client, "TOOLPARAMETER_INQUIRE", {"robot": 1, "toolNum": 2}))["tool"]
    assert [round(got[k], 2) for k in ("x", "y", "z", "A", "B", "C")] == tool
    # without all seven points it says which are missing
    await client.send("TOOL_CALIBRATION_MARK_CLEAR", {"robot": 1, "toolNum": 2, "pointNum": 3}, validate=False)
    assert (await calibrate())["result"] is False


async def test_craft_and_variable_refusals_carry_their_codes(sim, client):
    from pendant_tui.simulator import refusals as codes

    errors: asyncio.Queue = asyncio.Queue()
    client.subscribe("ERROR_CODE", lambda frame, payload: errors.put_nowait(payload))
    await client.send("WELD_HANDOP_SET", {"type": 42, "value": 1}, validate=False)
    err = await asyncio.wait_for(errors.get(), 5)
    assert "type 42" in err["data"] and err["code"] == codes.WELD_REFUSED
    await client.send("PAL_STATE_SET", {"robot": 1, "pallet": 3}, validate=False)
    err = await asyncio.wait_for(errors.get(), 5)
    assert "PAL_STATE_SET" in err["data"] and err["code"] == codes.CRAFT_REFUSED
    await client.send("GLOBAL_POSITION_SET", {"robot": 1, "posName": "nope", "pos": [0]}, validate=False)
    err = await asyncio.wait_for(errors.get(), 5)
    assert "global point name" in err["data"] and err["code"] == codes.VAR_REFUSED

"""Tool (7 points) and user frame (3 points) calibration in the simulator: poses made with the
simulator's own kinematics for a known tool / frame are recovered within tolerance, the residual is
reported, and point sets that cannot give a result are refused with the cause. Loopback, real simulator."""

from __future__ import annotations

import asyncio
import math
import random

import pytest

from protocol.client import ControllerClient
from pendant_tui.simulator import refusals as codes
from pendant_tui.simulator.calibration import CalibrationError, tcp_fit, user_frame_from_points
from pendant_tui.simulator.kinematics import inverse, mat_mul, pose_to_mat

from pendant_helpers import SIM_HOST, start_sim
from pendant_helpers import client, sim  # noqa: F401  (fixtures)

TOOL = [12.0, -8.0, 160.0, 0.0, 0.0, 45.0]  # what the calibration should find
SPOT = [420.0, 30.0, 300.0]
#: tool tip on SPOT in five orientations (point 4 last: the orientation the tool frame gets)
SPOT_ORIENTATIONS = [[180.0, 0.0, 0.0], [160.0, 0.0, 10.0], [180.0, 20.0, 0.0], [170.0, -15.0, 40.0], [175.0, 5.0, -20.0]]
SEED = [0.0, 10.0, 10.0, 0.0, 60.0, 0.0]


def joints_for_tcp(sim, tool, pose):
    flange = mat_mul(pose_to_mat(pose), inverse(pose_to_mat(tool)))
    return sim.motion.kin(1).ik_mat(flange, SEED, [0.0] * 6)


def seven_poses(ref_orientation=None, spot_orientations=SPOT_ORIENTATIONS, spot=SPOT):
    """TCP poses of the seven points for TOOL: 0-4 on the spot, 5/6 straight along the reference's X/Z."""
    poses = [list(spot) + o for o in spot_orientations]
    ref = pose_to_mat(poses[4])
    for col in (0, 2):
        d = [ref[i][col] for i in range(3)]
        poses.append([spot[i] + 60.0 * d[i] for i in range(3)] + poses[4][3:])
    return poses


async def record_tool_points(sim, client, poses, tool_num=2, tool=TOOL):
    for n, pose in enumerate(poses):
        q = joints_for_tcp(sim, tool, pose)
        sim.robot(1).joints[: len(q)] = q
        rec = await client.request("TOOLCALIBRATION_INQUIRE", {"toolNum": tool_num, "pointNum": n})
        assert rec["pointNum"] == n and rec["pos"][:6] == pytest.approx(q[:6])


async def calibrate_tool(client, tool_num=2) -> dict:
    got: asyncio.Queue = asyncio.Queue()
    unsub = client.subscribe("TOOLCALIBRATION_RESULT", lambda f, p: got.put_nowait(p))
    try:
        await client.send("TOOLCALIBRATION_SET", {"toolNum": tool_num})
        return await asyncio.wait_for(got.get(), 3)
    finally:
        unsub()


def tool_values(d: dict) -> list[float]:
    return [d[k] for k in ("x", "y", "z", "A", "B", "C")]


async def test_tool_from_seven_points_recovers_the_tcp_and_survives_a_restart(tmp_path):
    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(SIM_HOST, sim.port)
    try:
        await record_tool_points(sim, c, seven_poses())
        marks = await c.request("TOOL_CALIBRATION_MARK_INQUIRE", {"toolNum": 2})
        assert marks["state"] == [1] * 7
        result = await calibrate_tool(c)
        assert result["result"] is True and result["toolNum"] == 2
        assert 0 <= result["error"] < 0.01 and result["maxError"] < 0.01
        assert tool_values(result["tool"]) == pytest.approx(TOOL, abs=0.01)
        got = (await c.request("TOOLPARAMETER_INQUIRE", {"toolNum": 2}))["tool"]
        assert tool_values(got) == pytest.approx(TOOL, abs=0.01)
        # the calibrated tool is the robot's: with it selected, the TCP is on the spot at point 4
        q = joints_for_tcp(sim, TOOL, seven_poses()[4])
        sim.robot(1).joints[: len(q)] = q
        await c.send("TOOLNUMBER_SWITCH", {"robot": 1, "curToolNum": 2})
        await asyncio.sleep(0.1)
        assert sim.motion.position(1, 1)[:3] == pytest.approx(SPOT, abs=0.01)
    finally:
        await c.close()
        await sim.stop()
    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(SIM_HOST, sim.port)
    try:
        assert tool_values((await c.request("TOOLPARAMETER_INQUIRE", {"toolNum": 2}))["tool"]) == pytest.approx(TOOL, abs=0.01)
        assert (await c.request("TOOL_CALIBRATION_MARK_INQUIRE", {"toolNum": 2}))["state"] == [1] * 7
    finally:
        await c.close()
        await sim.stop()


async def test_an_imprecise_touch_is_reported_as_the_residual(sim, client):
    poses = seven_poses()
    poses[3] = [poses[3][0] + 0.6] + poses[3][1:]  # point 3 touched 0.6 mm beside the spot
    await record_tool_points(sim, client, poses)
    result = await calibrate_tool(client)
    assert result["result"] is True
    assert 0.05 < result["error"] < 0.6 and result["error"] <= result["maxError"] < 0.6
    assert tool_values(result["tool"])[:3] == pytest.approx(TOOL[:3], abs=1.0)


@pytest.mark.parametrize(
    "case, text",
    [
        ("one_axis", "points 0-4 only rotate about one axis"),
        ("same", "points 0-4 have (nearly) the same orientation"),
        ("off_spot", "point 2 is 15.0 mm from the spot the other points share"),  # 20 mm off; the fit shares it
        ("turned", "point 5 is rotated"),
        ("short", "point 6 is only 3.0 mm from point 4"),
    ],
)
async def test_tool_point_sets_that_give_no_tool_are_refused_with_the_cause(sim, client, case, text):
    errors: asyncio.Queue = asyncio.Queue()
    client.subscribe("ERROR_CODE", lambda f, p: errors.put_nowait(p))
    if case == "one_axis":
        # turning about the tool's own axis only (J6): the tool length along that axis stays unknown
        poses = seven_poses(spot_orientations=[[180.0, 0.0, c] for c in (0.0, 30.0, 60.0, 90.0, 120.0)])
    elif case == "same":
        poses = seven_poses(spot_orientations=[[180.0, 0.0, 0.0]] * 5)
    else:
        poses = seven_poses()
        if case == "off_spot":
            poses[2] = [poses[2][0], poses[2][1] + 20.0] + poses[2][2:]
        elif case == "turned":
            poses[5] = poses[5][:3] + [poses[5][3] - 10.0] + poses[5][4:]
        else:
            p4 = poses[4]
            poses[6] = [p4[i] + (poses[6][i] - p4[i]) * 3.0 / 60.0 for i in range(3)] + p4[3:]
    await record_tool_points(sim, client, poses)
    before = (await client.request("TOOLPARAMETER_INQUIRE", {"toolNum": 2}))["tool"]
    result = await calibrate_tool(client)
    err = await asyncio.wait_for(errors.get(), 3)
    assert result["result"] is False and text in result["reason"], result
    assert "tool 2 calibration failed" in err["data"] and text in err["data"] and err["code"] == codes.TOOL_CALIBRATION_FAILED
    assert (await client.request("TOOLPARAMETER_INQUIRE", {"toolNum": 2}))["tool"] == before  # nothing set


async def test_tool_calibration_names_missing_points_and_refuses_tool_0(sim, client):
    errors: asyncio.Queue = asyncio.Queue()
    client.subscribe("ERROR_CODE", lambda f, p: errors.put_nowait(p))
    await record_tool_points(sim, client, seven_poses()[:3])
    result = await calibrate_tool(client)
    assert result["result"] is False and "points 3, 4, 5, 6 are not recorded" in result["reason"]
    await client.send("TOOLCALIBRATION_INQUIRE", {"toolNum": 0, "pointNum": 1}, validate=False)
    errors.get_nowait()  # the first refusal
    err = await asyncio.wait_for(errors.get(), 3)
    assert "tool 0 is the bare flange" in err["data"]


def test_tcp_fit_recovers_random_tools_exactly():
    rng = random.Random(7)
    for _ in range(20):
        tool = [rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(50, 250), 0, 0, 0]
        spot = [rng.uniform(200, 500), rng.uniform(-200, 200), rng.uniform(100, 400)]
        flanges = []
        for _ in range(5):
            pose = spot + [180 + rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(-90, 90)]
            flanges.append(mat_mul(pose_to_mat(pose), inverse(pose_to_mat(tool))))
        t, c, dists = tcp_fit(flanges)
        assert t == pytest.approx(tool[:3], abs=1e-6) and c == pytest.approx(spot, abs=1e-6) and max(dists) < 1e-6


# --- user frame ---------------------------------------------------------------------------------------------

FRAME = [350.0, -120.0, 150.0, 10.0, 0.0, 30.0]  # a tilted, turned user frame


def frame_points(frame=FRAME):
    """O, a point 80 mm along +X, and a point at (50, 70) in the XY plane (not square on purpose)."""
    m = pose_to_mat(frame)

    def at(x, y):
        return [m[i][3] + x * m[i][0] + y * m[i][1] for i in range(3)]

    return at(0, 0), at(80, 0), at(50, 70)


async def move_tcp_to(sim, xyz):
    q = sim.motion.to_joints(1, list(xyz) + [180.0, 0.0, 0.0], 1)
    sim.robot(1).joints = q


async def test_user_frame_from_three_recorded_points(tmp_path):
    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(SIM_HOST, sim.port)
    pushed: list = []
    c.subscribe("USERPOSDATA_RESPOND", lambda f, p: pushed.append(p))
    try:
        for which, xyz in zip("OXY", frame_points()):
            await move_tcp_to(sim, xyz)
            rec = await c.request("USERCALIBRATION_RECORD", {"userNum": 2, "inquire": which})
            assert rec["status"] is True and rec["inquire"] == which and rec["pos"][:3] == pytest.approx(xyz, abs=1e-3)
        result = await c.request("USERCALIBRATION_CALC", {"userNum": 2})
        assert result["result"] is True and result["status"] == {"O": True, "X": True, "Y": True}
        assert result["pos"] == pytest.approx(FRAME, abs=0.01)
        assert result["xyAngle"] == pytest.approx(math.degrees(math.atan2(70, 50)), abs=0.01)
        frame = await c.request("USERPOSDATA_INQUIRE", {"userNum": 2, "inquire": "Calibration"})
        assert frame["status"] is True and frame["pos"] == pytest.approx(FRAME, abs=0.01)
        assert pushed and pushed[-1]["pos"] == pytest.approx(FRAME, abs=0.01)
        # in that frame the recorded X point is at (80, 0, 0)
        await c.send("USERCOORDINATE_SWITCH", {"robot": 1, "userNum": 2})
        await asyncio.sleep(0.1)
        assert sim.motion.position(1, 3)[:3] == pytest.approx([50, 70, 0], abs=0.01)  # the robot is still at Y
    finally:
        await c.close()
        await sim.stop()
    sim = await start_sim(tmp_path)
    c = ControllerClient(reconnect=False)
    await c.connect(SIM_HOST, sim.port)
    try:
        o = await c.request("USERPOSDATA_INQUIRE", {"userNum": 2, "inquire": "O"})
        assert o["status"] is True and o["pos"][:3] == pytest.approx(frame_points()[0], abs=1e-3)
        assert (await c.request("USERPOSDATA_INQUIRE", {"userNum": 2}))["pos"] == pytest.approx(FRAME, abs=0.01)
    finally:
        await c.close()
        await sim.stop()


async def test_user_frame_from_points_sent_in_cacl(sim, client):
    pts = [list(p) + [180.0, 0.0, 0.0] for p in frame_points([0.0, 500.0, 80.0, 0.0, 0.0, -90.0])]
    result = await client.request("USERCALIBRATION_CALC", {"userNum": 4, "cacl": pts})
    assert result["result"] is True and result["pos"] == pytest.approx([0.0, 500.0, 80.0, 0.0, 0.0, -90.0], abs=0.01)


async def test_user_frame_refusals_name_the_cause(sim, client):
    errors: asyncio.Queue = asyncio.Queue()
    client.subscribe("ERROR_CODE", lambda f, p: errors.put_nowait(p))
    o, x, _ = frame_points()
    # Y 2 mm beside the O-X line: collinear
    m = pose_to_mat(FRAME)
    y = [o[i] + 40 * m[i][0] + 2.0 * m[i][1] for i in range(3)]
    result = await client.request("USERCALIBRATION_CALC", {"userNum": 3, "cacl": [p + [0.0, 0.0, 0.0] for p in (o, x, y)]})
    assert result["result"] is False and "O, X and Y are (nearly) on one line: Y is 2.0 mm from the O-X line" in result["reason"]
    err = await asyncio.wait_for(errors.get(), 3)
    assert "user frame 3 calibration failed" in err["data"] and err["code"] == codes.USER_CALIBRATION_FAILED
    assert (await client.request("USERPOSDATA_INQUIRE", {"userNum": 3}))["status"] is False  # nothing set
    # X on top of O
    result = await client.request("USERCALIBRATION_CALC", {"userNum": 3, "cacl": [p + [0.0] * 3 for p in (o, [o[0] + 4, o[1], o[2]], y)]})
    assert "the X point is only 4.0 mm from the origin" in result["reason"]
    # only O recorded
    await move_tcp_to(sim, o)
    await client.request("USERCALIBRATION_RECORD", {"userNum": 5, "inquire": "O"})
    result = await client.request("USERCALIBRATION_CALC", {"userNum": 5})
    assert result["result"] is False and result["status"] == {"O": True, "X": False, "Y": False}
    assert "points X, Y not recorded" in result["reason"]
    # user 0 is the base frame
    await client.send("USERCALIBRATION_RECORD", {"userNum": 0, "inquire": "O"}, validate=False)
    while True:
        err = await asyncio.wait_for(errors.get(), 3)
        if "user 0 is the base frame" in err["data"]:
            break


def test_user_frame_math_refuses_collinear_points():
    with pytest.raises(CalibrationError, match="on one line"):
        user_frame_from_points([0, 0, 0], [100, 0, 0], [250, 0.5, 0])
    r = user_frame_from_points([10, 20, 30], [10, 120, 30], [0, 20, 30])  # X along base +Y, Y along base -X
    assert r.pose == pytest.approx([10, 20, 30, 0, 0, 90], abs=1e-9) and r.xy_angle == pytest.approx(90)


async def test_go_to_a_recorded_calibration_point_is_held(sim, client):
    o, x, _ = frame_points()
    await move_tcp_to(sim, x)
    await client.request("USERCALIBRATION_RECORD", {"userNum": 2, "inquire": "X"})
    await move_tcp_to(sim, o)
    status: list = []
    client.subscribe("PROGRAMRUN_STATUS_RESPOND", lambda f, p: status.append(p["status"]))
    loop = asyncio.get_running_loop()
    end = loop.time() + 10
    while loop.time() < end and not (2 in status and status[-1] == 0):  # held until it arrives
        await client.send("GO_USER_CALIBRATION_POSITION", {"robot": 1, "userNum": 2, "posType": 1})
        await asyncio.sleep(0.1)
    assert status[:1] == [2] and status[-1] == 0
    assert sim.motion.position(1, 1)[:3] == pytest.approx(x, abs=0.01)


async def test_tool_and_user_frames_keep_values_and_notes_and_select(sim, client):
    await client.send("TOOLPARAMETER_SET", {"toolNum": 4, "tool": {"note": "gripper", "x": 1, "y": 2, "z": 90, "A": 0, "B": 0, "C": 0}})
    tool = await client.request("TOOLPARAMETER_INQUIRE", {"toolNum": 4})
    assert tool["tool"]["note"] == "gripper" and tool["tool"]["z"] == 90
    await client.send("USERPARAMETER_SET", {"userNum": 6, "pos": [100, 0, 0, 0, 0, 90]})
    await client.send("USERANNOTATION_SET", {"userNum": 6, "note": "fixture B"})
    assert (await client.request("USERANNOTATION_INQUIRE", {"userNum": 6}))["note"] == "fixture B"
    assert (await client.request("USERPOSDATA_INQUIRE", {"userNum": 6}))["pos"] == [100, 0, 0, 0, 0, 90]
    await client.send("TOOLNUMBER_SWITCH", {"robot": 1, "curToolNum": 4})
    await client.send("USERCOORDINATE_SWITCH", {"robot": 1, "userNum": 6})
    assert (await client.request("TOOLNUMBER_INQUIRE", {"robot": 1}))["curToolNum"] == 4
    assert (await client.request("USERCOORDINATE_INQUIRE", {"robot": 1}))["curUserNum"] == 6

"""Axis tables, jog keys and units from the robot type and the controller's external-axis count,
and the tool frame's values, against the real embedded simulator (SCARA, external axes)."""

from __future__ import annotations

import time

from pendant_helpers import bring_up, hold, make_app, received, screen_text, text_with, until, until_live, wait_for
from pendant_tui.axes import axis_layout, external_count, key_rows


def test_layouts_follow_the_robot_type_and_the_external_axes():
    scara = axis_layout("R_SCARA", 0, external=1)
    assert [(a.name, a.wire, a.index, a.unit) for a in scara] == [
        ("J1", 1, 0, "°"), ("J2", 2, 1, "°"), ("J3", 3, 2, "mm"), ("J4", 4, 3, "°"), ("E1", 8, 6, "")]
    assert [a.joint for a in scara] == [1, 2, 3, 4, None]  # E1 has no 0x3B02 joint limits
    # a SCARA cannot rotate about X or Y: X Y Z C, which 0x2901 calls 1 2 3 6
    assert [(a.name, a.wire) for a in axis_layout("R_SCARA", 1)] == [("X", 1), ("Y", 2), ("Z", 3), ("C", 6)]
    six = axis_layout("R_GENERAL_6S", 2, external=3)
    assert [a.name for a in six] == ["TX", "TY", "TZ", "TA", "TB", "TC", "E1", "E2", "E3"]
    assert [a.wire for a in six[6:]] == [8, 9, 10] and [a.index for a in six[6:]] == [6, 7, 8]
    # no count reported: what the joint position carries beyond the six (padded) robot values
    assert external_count("R_SCARA", None, 7) == 1 and external_count("R_GENERAL_6S", None, 9) == 3
    assert external_count("R_GENERAL_6S", 2, 9) == 2 and external_count(None, None, 7) == 0
    # key pairs: rows in order; the external bank puts E1.. on the first pairs
    rows = axis_layout("R_GENERAL_6S", 0, external=3)
    assert {p: a.name for p, a in key_rows(rows, "robot").items()} == {1: "J1", 2: "J2", 3: "J3", 4: "J4", 5: "J5", 6: "J6", 7: "E1"}
    assert {p: a.name for p, a in key_rows(rows, "external").items()} == {1: "E1", 2: "E2", 3: "E3"}


def axis_app(tmp_path, robot_type, external, **kw):
    app = make_app(tmp_path, **kw)
    app.sim_config.robot_type = robot_type
    app.sim_config.external_axes = external
    return app


def moves(app, since):
    return [r["payload"].get("axis") for r in received(app.trace_path, "JOG_OPERATION_MOVE", since=since)]


async def test_a_scara_with_one_external_axis(tmp_path):
    app = axis_app(tmp_path, "R_SCARA", 1)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        await wait_for(pilot, lambda: app.store.state.external_axes == {1: 1} and len(app.store.state.soft_limits) == 4,
                       what="axis map and limits read")
        assert sorted(app.store.state.soft_limits) == [1, 2, 3, 4]  # E1's limits are not J5's
        text = await text_with(pilot, app, "E1", "0.000mm")
        rows = [line.split() for line in text.splitlines() if line.split()[:1] and line.split()[0] in ("q/a", "w/s", "e/d", "r/f", "t/g", "y/h", "u/j")]
        assert [r[1] for r in rows] == ["J1", "J2", "J3", "J4", "E1"], text
        assert rows[2][2].endswith("mm") and rows[0][2].endswith("°")  # the quill is linear
        assert not any(n in text.split() for n in ("J5", "J6", "J7"))
        # t/g moves E1 (0x2901 axis 8); y/h and u/j have no axis here: nothing is sent
        t0 = time.time()
        await hold(pilot, "t", 8)
        await wait_for(pilot, lambda: 8 in moves(app, t0), 2.0, what="E1 jog as axis 8")
        await wait_for(pilot, lambda: app.jog.state.value == "idle", 3.0, what="released")
        await pilot.pause(0.7)  # the latch after a release clears
        t1 = time.time()
        await hold(pilot, "u", 6)
        await hold(pilot, "y", 6)
        await pilot.pause(0.3)
        assert moves(app, t1) == []
        assert "no axis on this key" in screen_text(app)


async def test_three_external_axes_have_their_own_keys(tmp_path):
    app = axis_app(tmp_path, "R_GENERAL_6S", 3, start_page="jog")
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        await wait_for(pilot, lambda: app.store.state.external_axes == {1: 3}, what="axis map read")
        text = await text_with(pilot, app, "E3")
        assert all(n in text.split() for n in ("E1", "E2", "E3")) and "J7" not in text.split()
        await pilot.press("z")  # the key pairs now move the external axes
        text = await text_with(pilot, app, "q/a    E1")
        assert "w/s    E2" in text and "e/d    E3" in text
        await pilot.pause(0.7)  # the latch the bank key set (any key stops a jog) clears
        for key, axis in (("w", 9), ("e", 10)):
            t0 = time.time()
            await hold(pilot, key, 8)
            await wait_for(pilot, lambda: axis in moves(app, t0), 2.0, what=f"axis {axis}")
            assert set(moves(app, t0)) == {axis}
            await wait_for(pilot, lambda: app.jog.state.value == "idle", 3.0, what="released")
            await pilot.pause(0.7)
        t1 = time.time()
        await hold(pilot, "r", 6)  # a fourth pair: no fourth external axis
        await pilot.pause(0.3)
        assert moves(app, t1) == []
        joints = app.simulator.call(lambda: list(app.simulator.sim.robot(1).joints))
        assert joints[7] != 0.0 and joints[8] != 0.0 and joints[:6] == [0.0] * 6


async def test_the_status_page_lists_the_external_axes(tmp_path):
    app = axis_app(tmp_path, "R_GENERAL_6S", 3, start_page="status", preset="idle")
    async with app.run_test(size=(160, 48)) as pilot:
        await until_live(pilot, app)
        text = await text_with(pilot, app, "E3", "J6")
        assert all(f"E{i}" in text.split() for i in (1, 2, 3)) and "J7" not in text.split()


async def test_the_tool_frame_shows_the_base_pose_under_base_labels(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        await pilot.press("c")
        await pilot.press("c")  # joint -> Cartesian -> tool
        await wait_for(pilot, lambda: app.store.state.coord == 2, what="tool frame")
        text = await text_with(pilot, app, "Base pose", "TZ")
        assert "values are the base pose" in text and "keys move along TX..TC" in text
        tz = next(line.split() for line in text.splitlines() if "TZ" in line.split())
        base_z = app.store.state.positions[1][2]
        assert tz[2] == "Z" and float(tz[3].rstrip("m")) == round(base_z, 3), tz
        # while TZ+ is held the base pose changes; what is shown is labelled and valued as the base pose
        await pilot.pause(0.7)
        t0 = time.time()
        await hold(pilot, "e", 10)
        await wait_for(pilot, lambda: 3 in moves(app, t0), 2.0, what="TZ jog")
        await wait_for(pilot, lambda: app.jog.state.value == "idle", 3.0, what="released")
        sim = app.simulator
        await wait_for(pilot, lambda: not sim.call(lambda: sim.sim.motion.is_moving()), 3.0, what="the arm stopped")

        def tz_row():
            return next(line.split() for line in screen_text(app).splitlines() if "TZ" in line.split())

        def shown_is_base():  # positions come a poll later, the screen a paint after that
            return app.store.state.positions[1][2] != base_z and abs(float(tz_row()[3].rstrip("m")) - app.store.state.positions[1][2]) < 0.01

        await until(pilot, shown_is_base)
        tz = tz_row()
        assert tz[2] == "Z" and app.store.state.positions[1][2] != base_z
        assert abs(float(tz[3].rstrip("m")) - app.store.state.positions[1][2]) < 0.01, tz

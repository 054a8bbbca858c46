"""The Positions page (f5) against the real embedded simulator: learn a point and find it again
after a restart on the same state dir, forms that refuse bad input naming the field (nothing
sent), the int variable refusing 1.5, a tool calibration by 7 points end to end with the old
values written back when the operator declines, and snapshots."""

from __future__ import annotations

import dataclasses
import time

import pytest

import asyncio

from pendant_helpers import LOADED_JOG, bring_up, hold, hold_until_moving, make_app, received, screen_text, text_with, until_live, wait_for
from pendant_tui.jog import JogState
from pendant_tui.store import Conn
from pendant_tui.widgets.confirm import Confirm
from pendant_tui.widgets.form import FieldRow, ParamForm


def app_on(tmp_path, state, **kw):
    """make_app with the simulator's state in ``state`` (a restart on it keeps points)."""
    app = make_app(tmp_path, **kw)
    app.sim_config = dataclasses.replace(app.sim_config, state_dir=str(state))
    return app


async def open_page(pilot, app):
    await until_live(pilot, app)
    await pilot.press("f5")
    await wait_for(pilot, lambda: getattr(app.screen, "PAGE_ID", "") == "positions", what="positions page")
    await wait_for(pilot, lambda: app.store.points.state.gpoints_read, what="points read")
    await pilot.pause(0.1)
    return app.screen


def sim_of(app):
    return app.simulator.sim


def form_row(form: ParamForm, path: str) -> FieldRow:
    return next(r for r in form.query(FieldRow) if r.desc.path == path)


async def type_into(pilot, form: ParamForm, path: str, text: str) -> None:
    form_row(form, path).focus()
    await pilot.press("enter")
    editor = form_row(form, path).query_one("FieldInput")
    editor.value = text
    await pilot.press("enter")
    await pilot.pause()


async def test_learned_point_is_read_back_and_still_there_after_a_restart(tmp_path):
    state = tmp_path / "state"
    app = app_on(tmp_path, state)
    async with app.run_test(size=(100, 30)) as pilot:
        page = await open_page(pilot, app)
        sim_of(app).robot(1).joints[:6] = [10.0, -20.0, 30.0, 0.0, 45.0, 5.0]
        await wait_for(pilot, lambda: (app.store.state.positions.get(0) or [0])[0] == 10.0, what="live position")
        # a new point: n fills in the current position, ctrl+s applies, the controller answers
        await pilot.press("n")
        await wait_for(pilot, lambda: isinstance(app.screen.focused, FieldRow), what="form")
        form = app.screen.query_one(ParamForm)
        await type_into(pilot, form, "note", "over the fixture")
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: "GP0001" in app.store.points.state.gpoints, what="GP0001 read back")
        await pilot.press("escape")
        await wait_for(pilot, lambda: app.screen is page, what="back on the page")
        pt = app.store.points.state.gpoints["GP0001"]
        assert pt.values[:6] == pytest.approx([10.0, -20.0, 30.0, 0.0, 45.0, 5.0]) and pt.note == "over the fixture"
        # l on a point with values asks first; anything but y keeps it
        sim_of(app).robot(1).joints[:6] = [11.0, -21.0, 31.0, 0.0, 46.0, 6.0]
        await wait_for(pilot, lambda: (app.store.state.positions.get(0) or [0])[0] == 11.0, what="moved")
        await pilot.press("l")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="overwrite question")
        assert "Overwrite GP0001 with the current position?" in screen_text(app)
        await pilot.press("n")
        await pilot.pause(0.3)
        assert app.store.points.state.gpoints["GP0001"].values[0] == pytest.approx(10.0)
        assert "Cancelled" in page.message
        await pilot.pause(1.2)  # the l that opened it is no longer "held"
        await pilot.press("l")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="overwrite question")
        await pilot.press("y")
        await wait_for(pilot, lambda: app.store.points.state.gpoints["GP0001"].values[0] == pytest.approx(11.0), what="learned")
        text = await text_with(pilot, app, "11.00 -21.00 31.00")
        assert "GP0001" in text and "over the fix" in text  # the note is kept
    # the same state dir: a new app, a new simulator, the point is there
    app = app_on(tmp_path / "second", state)
    (tmp_path / "second").mkdir()
    async with app.run_test(size=(100, 30)) as pilot:
        await open_page(pilot, app)
        pt = app.store.points.state.gpoints["GP0001"]
        assert pt.values[:6] == pytest.approx([11.0, -21.0, 31.0, 0.0, 46.0, 6.0]) and pt.note == "over the fixture"
        text = await text_with(pilot, app, "GP0001", "11.00 -21.00")
        assert "over the fix" in text


async def test_bad_input_is_refused_in_the_form_naming_the_field_and_nothing_is_sent(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=(100, 30)) as pilot:
        await open_page(pilot, app)
        await pilot.press("n")
        await wait_for(pilot, lambda: isinstance(app.screen.focused, FieldRow), what="form")
        form = app.screen.query_one(ParamForm)
        t0 = time.time()
        await type_into(pilot, form, "posName", "P001")  # not a global point name
        assert "posName" in form.errors
        await pilot.press("ctrl+s")
        await pilot.pause(0.3)
        assert "global point name" in screen_text(app)
        await type_into(pilot, form, "pos", "1 2 abc")  # a string in a numeric field
        assert "pos" in form.errors
        await pilot.press("ctrl+s")
        await pilot.pause(0.3)
        assert "'abc' is not a number" in screen_text(app)
        # a Cartesian point in a tool that is not defined
        await type_into(pilot, form, "posName", "GP0042")
        await type_into(pilot, form, "pos", "400 0 500 180 0 0")
        await type_into(pilot, form, "coord", "1")
        await type_into(pilot, form, "tool", "7")
        assert not form.errors
        await pilot.press("ctrl+s")
        await pilot.pause(0.4)
        assert "tool 7 is not defined" in screen_text(app)
        assert received(app.trace_path, "GLOBAL_POSITION_SET", since=t0) == []  # nothing sent


async def test_an_int_variable_refuses_1_5_before_sending(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=(100, 30)) as pilot:
        page = await open_page(pilot, app)
        await pilot.press("2")
        await pilot.press("n")
        await wait_for(pilot, lambda: isinstance(app.screen.focused, FieldRow), what="form")
        form = app.screen.query_one(ParamForm)
        t0 = time.time()
        await type_into(pilot, form, "varName", "GI001")
        await type_into(pilot, form, "varType", "2")
        await type_into(pilot, form, "varValue", "1.5")
        assert "varValue" in form.errors
        await pilot.press("ctrl+s")
        await pilot.pause(0.3)
        assert "whole number" in screen_text(app)
        assert received(app.trace_path, "GLOBAL_VARIANT_SET", since=t0) == []
        await type_into(pilot, form, "varValue", "7")
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: "GI001" in app.store.points.state.gvars, what="GI001 read back")
        assert app.store.points.state.gvars["GI001"].value == 7
        await pilot.press("escape")
        await wait_for(pilot, lambda: app.screen is page, what="back")
        text = await text_with(pilot, app, "GI001")
        assert "int" in text


async def test_tool_calibration_by_seven_points_end_to_end_and_declined_writes_back(tmp_path):
    from test_sim_calibration import TOOL, joints_for_tcp, seven_poses

    app = make_app(tmp_path)
    async with app.run_test(size=(100, 34)) as pilot:
        page = await open_page(pilot, app)
        await pilot.press("4")
        await wait_for(pilot, lambda: len(app.store.points.state.tools) == 10, what="tools read")
        page.table().select(2)
        await pilot.press("k")
        await text_with(pilot, app, "Tool 2: calibration by 7 points")
        sim = sim_of(app)
        for n, pose in enumerate(seven_poses()):
            assert page._cal["step"] == n
            q = joints_for_tcp(sim, TOOL, pose)
            sim.robot(1).joints[: len(q)] = q
            await pilot.press("l")
            await wait_for(pilot, lambda: app.store.points.state.tool_marks.get(2, [0] * 7)[n] == 1, what=f"point {n}")
            await pilot.pause(0.1)
        await pilot.press("C")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="apply question")
        text = screen_text(app)
        assert "Apply the calibrated tool 2" in text and "RMS error 0.00" in text
        await pilot.press("n")  # declined: the old (zero) values are written back
        await wait_for(pilot, lambda: "old values were written back" in page.message, what="restored")
        tool = app.store.points.state.tools[2]
        assert tool.values == pytest.approx([0.0] * 6)
        # again, applied this time
        await pilot.pause(1.2)
        await pilot.press("C")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="apply question")
        await pilot.press("y")
        await wait_for(pilot, lambda: app.store.points.state.tools[2].values[2] == pytest.approx(TOOL[2], abs=0.01), what="applied")
        assert app.store.points.state.tools[2].values == pytest.approx(TOOL, abs=0.01)


async def test_a_user_frame_from_collinear_points_is_refused_with_the_cause(tmp_path):
    from test_sim_calibration import move_tcp_to

    app = make_app(tmp_path)
    async with app.run_test(size=(100, 34)) as pilot:
        page = await open_page(pilot, app)
        await pilot.press("5")
        await wait_for(pilot, lambda: len(app.store.points.state.users) == 10, what="users read")
        page.table().select(3)
        await pilot.press("k")
        await text_with(pilot, app, "User frame 3: calibration by 3 points")
        sim = sim_of(app)
        for n, xyz in enumerate(([400.0, 0.0, 300.0], [480.0, 0.0, 300.0], [520.0, 1.0, 300.0])):
            await move_tcp_to(sim, xyz)
            await pilot.press("l")
            await wait_for(pilot, lambda: sum(app.store.points.state.user_marks.get(3, {}).values()) == n + 1, what=f"point {n}")
        await pilot.press("C")
        text = await text_with(pilot, app, "on one line")
        assert "Calibration refused" in text
        assert not isinstance(app.screen, Confirm)


async def test_a_jobs_points_and_variables_are_edited_and_read_back(tmp_path):
    state = tmp_path / "state"
    (state / "job" / "R1").mkdir(parents=True)
    (state / "job" / "R1" / "WELD1.JBR").write_text(
        "JOB WELD1\nROBOT 1\n/INST\nNOP\nMOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10\nEND\n/POS\n"
        'P0001 = {"ctype":0,"data":[1.0,2.0,3.0,4.0,5.0,6.0]}\n/VAR\nI001 = 3\nD001 = 0.25\n', "utf-8")
    app = app_on(tmp_path, state)
    async with app.run_test(size=(100, 30)) as pilot:
        page = await open_page(pilot, app)
        sim = sim_of(app)
        await pilot.press("3")  # no job shown yet: the picker opens
        await text_with(pilot, app, "Choose a job")
        await text_with(pilot, app, "WELD1")
        await pilot.press("enter")
        await wait_for(pilot, lambda: "P0001" in app.store.points.state.job_points and "I001" in app.store.points.state.job_vars,
                       what="job read")
        text = await text_with(pilot, app, "P0001", "I001", "D001")
        assert "job WELD1" in text and "1.00 2.00 3.00 4.00 5.00 6.00" in text
        page.table().select("I001")
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen.focused, FieldRow), what="form")
        form = app.screen.query_one(ParamForm)
        t0 = time.time()
        await type_into(pilot, form, "varValue", "1.5")
        await pilot.press("ctrl+s")
        await pilot.pause(0.3)
        assert "varValue" in form.errors and received(app.trace_path, "JOB_MODIFY_VALUEVAR", since=t0) == []
        await type_into(pilot, form, "varValue", "5")
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: app.store.points.state.job_vars["I001"].value == 5, what="I001 read back")
        await pilot.press("escape")
        page.table().select("P0001")
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen.focused, FieldRow), what="form")
        form = app.screen.query_one(ParamForm)
        await type_into(pilot, form, "robotpos.data", "9 8 7 6 5 4")
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: app.store.points.state.job_points["P0001"].values == [9, 8, 7, 6, 5, 4], what="P0001 read back")
        await pilot.press("escape")
        # n: a new point of the job at the current position (0x3124)
        await pilot.press("n")
        await wait_for(pilot, lambda: "P0002" in app.store.points.state.job_points, what="P0002 inserted")
        assert app.store.points.state.job_points["P0002"].values[:6] == pytest.approx(joints(app)[:6])
        text = (sim.state_dir / "job" / "R1" / "WELD1.JBR").read_text("utf-8")
        assert '"data":[9.0,8.0,7.0,6.0,5.0,4.0]' in text.replace(" ", "") and "I001 = 5" in text and "P0002" in text


async def test_a_running_jobs_points_are_read_only(tmp_path):
    state = tmp_path / "state"
    (state / "job" / "R1").mkdir(parents=True)
    (state / "job" / "R1" / "BUSY.JBR").write_text(
        "JOB BUSY\nROBOT 1\n/INST\nNOP\nTIMER T=30\nEND\n/POS\n"
        'P0001 = {"ctype":0,"data":[1.0,2.0,3.0,4.0,5.0,6.0]}\n/VAR\nI001 = 3\n', "utf-8")
    app = app_on(tmp_path, state)
    async with app.run_test(size=(100, 30)) as pilot:
        page = await open_page(pilot, app)
        await pilot.press("3")
        await text_with(pilot, app, "BUSY")
        await pilot.press("enter")
        await wait_for(pilot, lambda: "P0001" in app.store.points.state.job_points, what="job read")
        app.store.set_mode(2)
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
        await app.store.points.ask("START_JOB_RUN", {"robot": 1, "jobname": "BUSY", "line": 1, "continueRun": 0})
        await wait_for(pilot, lambda: app.store.state.run_status == 2, 5.0, what="running")
        await text_with(pilot, app, "running: read-only")
        t0 = time.time()
        page.table().select("I001")
        await pilot.press("enter")
        await pilot.pause(0.3)
        assert app.screen is page, "no form for a running job"
        assert "Job BUSY is running" in page.message
        out = await app.store.points.set_job_point("P0001", 0, [0.0] * 6)
        assert not out.ok and "BUSY is running" in out.reason
        assert received(app.trace_path, "JOB_MODIFY_POS", since=t0) == [] and received(app.trace_path, "JOB_MODIFY_VALUEVAR", since=t0) == []
        app.store.stop_job()


async def test_the_live_position_is_polled_at_10_hz_or_more_while_the_page_is_shown(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await open_page(pilot, app)
        await pilot.pause(0.5)
        t0 = time.time()
        await pilot.pause(2.0)
        n = len([r for r in received(app.trace_path, "CURRENTPOS_INQUIRE", since=t0) if r["payload"].get("coord") == 0])
        assert n >= 2.0 * 9.5, f"{n} joint position queries in 2 s"


# --- held go-to (G) ----------------------------------------------------------------------------------------

FAR = [60.0, -10.0, 15.0, 0.0, 30.0, 0.0]  # seconds away at 10 %


def joints(app):
    sim = app.simulator
    return sim.call(lambda: list(sim.sim.robot(1).joints))


def moving(app) -> bool:
    sim = app.simulator
    return sim.call(lambda: sim.sim.motion.is_moving(1))


async def goto_ready(pilot, app, name="GP0003", values=FAR):
    await bring_up(pilot, app)
    page = await open_page(pilot, app)
    out = await app.store.points.set_point({"robot": 1, "posName": name, "coord": 0, "pos": values, "note": "far"})
    assert out.ok, out.reason
    await wait_for(pilot, lambda: page.table().select(name), what="row selected")
    await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="page-change latch cleared")
    return page


async def test_held_g_goes_to_the_selected_point_and_release_stops_it(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await goto_ready(pilot, app)
        j0 = joints(app)
        t0 = time.time()
        await hold_until_moving(pilot, "G", 10)
        assert app.jog.state is JogState.MOVING and app.jog.motion_name == "go to GP0003"
        sent = received(app.trace_path, "GO_POSITION", since=t0)
        assert len(sent) >= 2, "sent and re-sent while held"
        assert {r["payload"]["positionId"] for r in sent} == {"GP0003"} and sent[0]["payload"]["type"] == 1  # MOVJ to the point
        await wait_for(pilot, lambda: moving(app), 2.0, what="the robot moves")
        assert "going to GP0003" in screen_text(app)
        last_key = time.time()
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 2.0, what="release detected")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=last_key), 2.0, what="0x2902")
        await wait_for(pilot, lambda: not moving(app), 2.0, what="the robot stopped")
        j1 = joints(app)
        assert j1 != j0 and 0.0 < j1[0] < FAR[0], "moved part of the way, then stopped"
        assert app.store.points.state.goto_target is None
        t1 = time.time()
        await pilot.pause(0.5)
        assert not received(app.trace_path, "GO_POSITION", since=t1) and joints(app) == j1


async def test_a_held_go_to_stops_on_another_key_and_on_a_lost_link(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        page = await goto_ready(pilot, app)
        await hold_until_moving(pilot, "G", 8)
        assert app.jog.state is JogState.MOVING
        t = time.time()
        await pilot.press("4")  # a view key: it only stops (the view stays)
        assert app.jog.state is JogState.LATCHED and app.jog.latch_reason == "another key"
        assert page.view == "points"
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), 2.0, what="0x2902")
        await wait_for(pilot, lambda: not moving(app), 2.0, what="the robot stopped")
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="latch cleared")
        # a page change while held (the palette's way: no key of the page): stopped
        await hold_until_moving(pilot, "G", 8)
        assert app.jog.state is JogState.MOVING
        t = time.time()
        await app.action_page("status")
        assert app.jog.state is JogState.LATCHED and app.jog.latch_reason == "screen change"
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), 2.0, what="0x2902")
        await wait_for(pilot, lambda: not moving(app), 2.0, what="the robot stopped")
        await app.action_page("positions")
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="latch cleared")
        # the link goes while G is held: stopped (the controller stops on the lost link too)
        await hold_until_moving(pilot, "G", 8)
        assert app.jog.state is JogState.MOVING
        old, app.simulator = app.simulator, None

        async def keep_holding():
            while app.store.state.conn is not Conn.LOST:
                await pilot.press("G")

        holding = asyncio.get_running_loop().create_task(keep_holding())
        await asyncio.to_thread(old.stop)
        await wait_for(pilot, lambda: app.store.state.conn is Conn.LOST, 3.0, what="link lost")
        await holding
        assert app.jog.state is JogState.LATCHED and app.jog.latch_reason == "disconnected"
        assert app.store.points.state.goto_target is None


async def test_the_jog_keys_jog_on_this_page(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await goto_ready(pilot, app)
        j0 = joints(app)
        await hold_until_moving(pilot, "q", 10)  # J1+
        assert app.jog.state is JogState.MOVING and app.jog.motion_name == "J1 +"
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 2.0, what="released")
        await wait_for(pilot, lambda: not moving(app), 2.0, what="stopped")
        assert joints(app)[0] > j0[0] and joints(app)[1:] == j0[1:]
        await wait_for(pilot, lambda: "J1 " in screen_text(app) and f"{joints(app)[0]:.3f}" in screen_text(app), what="live position")


async def test_a_go_to_that_cannot_start_says_why_and_sends_nothing(tmp_path):
    app = make_app(tmp_path, preset="idle", **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        page = await open_page(pilot, app)
        out = await app.store.points.set_point({"robot": 1, "posName": "GP0003", "coord": 0, "pos": FAR, "note": ""})
        assert out.ok
        await wait_for(pilot, lambda: page.table().select("GP0003"), what="row")
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="latch cleared")
        t0 = time.time()
        await hold(pilot, "G", 6)
        assert app.jog.state is not JogState.MOVING
        assert "servo is stopped" in page.message
        assert received(app.trace_path, "GO_POSITION", since=t0) == []


# --- snapshots --------------------------------------------------------------------------------------------


def _with_points(pilot_app):
    async def run(pilot):
        app = pilot.app
        await until_live(pilot, app)
        await app.store.points.set_point({"robot": 1, "posName": "GP0001", "coord": 0, "pos": [10, -20, 30, 0, 45, 5], "note": "pick"})
        await app.store.points.set_point({"robot": 1, "posName": "GP0002", "coord": 1, "pos": [400, 0, 500, 180, 0, 0], "note": "over the table"})
        await pilot.press("f5")
        await wait_for(pilot, lambda: len(app.store.points.state.gpoints) == 2 and app.store.points.state.gpoints_read, what="points")
        await pilot.pause(0.4)

    return run


def test_positions_page_80x24(snap_compare, tmp_path):
    app = make_app(tmp_path, preset="idle")
    assert snap_compare(app, terminal_size=(80, 24), run_before=_with_points(app))


def test_positions_page_160x48(snap_compare, tmp_path):
    app = make_app(tmp_path, preset="idle")
    assert snap_compare(app, terminal_size=(160, 48), run_before=_with_points(app))


def test_positions_page_chinese_80x24(snap_compare, tmp_path):
    from pendant_tui import i18n

    app = make_app(tmp_path, preset="idle")
    app.config.language = "zh"
    i18n.set_language("zh")
    try:
        app.localize_bindings(app)
        assert snap_compare(app, terminal_size=(80, 24), run_before=_with_points(app))
    finally:
        i18n.set_language("en")

"""The program editor's running side against the real simulator: forward / reverse order (0x2403,
0x2406) and the run speed on the run status line, the job really run backwards (and stepped
backwards); in teach mode the hold-to-run trial run (a held ``o``) and every trigger that stops it
(release, another key, focus lost, a page change, the link lost, the deadman released)."""

from __future__ import annotations

import asyncio
import time

import pytest
from textual import events

from editor_helpers import editor_app, job_file, open_editor
from pendant_helpers import LOADED_JOG, bring_up, hold, read_trace, received, screen_text, text_with, wait_for
from pendant_tui.jog import JogState
from pendant_tui.store import Conn

POINTS = {f"P000{i}": f'{{"ctype":0,"data":[{5 * i},0,0,0,-90,0]}}' for i in (1, 2, 3)}
THREE = {"RV.JBR": job_file("RV", [f"MOVJ P000{i} VJ=100% PL=0 ACC=100 DEC=100" for i in (1, 2, 3)], POINTS)}
# one slow line (J1 to 90 degrees at 2 % of 10 % speed): a trial run of it lasts far longer than any test
SLOW = {"SL.JBR": job_file("SL", ["MOVJ P0001 VJ=2% PL=0 ACC=10 DEC=10", "TIMER T=0.1"],
                           {"P0001": '{"ctype":0,"data":[90,0,0,0,-90,0]}'})}


def sim_running(app) -> bool:
    from pendant_tui.simulator.runner import is_running

    sim = app.simulator
    return sim.call(lambda: is_running(sim.sim, 1))


def moving(app) -> bool:
    sim = app.simulator
    return sim.call(lambda: sim.sim.motion.is_moving(1))


def j1(app) -> float:
    sim = app.simulator
    return sim.call(lambda: sim.sim.robot(1).joints[0])


def completions(app, since: float) -> list[int]:
    """The lines the simulator reported completed (0x3501 it sent) since ``since``."""
    return [r["payload"]["num"] for r in read_trace(app.trace_path)
            if r.get("dir") == "tx" and r.get("name") == "INSTRUCTION_COMPLETION" and r.get("t", 0) >= since]


async def run_mode(pilot, app):
    app.store.set_mode(2)
    await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
    if app.store.state.servo not in (1, 3):
        app.store.set_servo_ready()
        await wait_for(pilot, lambda: app.store.state.servo in (1, 3), what="servo ready")


async def test_reverse_order_runs_the_job_backwards_and_steps_back(tmp_path):
    app = editor_app(tmp_path, THREE)
    async with app.run_test(size=(80, 24)) as pilot:
        page = await open_editor(pilot, app, "RV")
        ed = app.store.editor
        await wait_for(pilot, lambda: ed.state.ed_reverse is False, what="the order asked (0x2405 -> 0x2406)")
        assert "order forward" in await text_with(pilot, app, "order forward")
        await run_mode(pilot, app)
        app.store.set_speed(100)
        await wait_for(pilot, lambda: app.store.state.speed == 100, what="speed 100 %")
        # R: reverse, as the controller says (0x2406), on the run status line
        t0 = time.time()
        await pilot.press("R")
        await wait_for(pilot, lambda: ed.state.ed_reverse is True, what="reverse order")
        sent = received(app.trace_path, "REVERSEORDER_RUN", since=t0)
        assert [r["payload"]["switch"] for r in sent] == [True]
        assert "order REVERSE" in await text_with(pilot, app, "order REVERSE")
        # from END: the motion lines backwards, 4 3 2, ending at P0001
        page._move_cursor(5)
        t1 = time.time()
        await pilot.press("o")
        await wait_for(pilot, lambda: completions(app, t1)[-1:] == [2] and not sim_running(app), 10, what="the reverse run")
        assert completions(app, t1) == [4, 3, 2]
        assert round(j1(app), 3) == 5.0
        # step backwards: from line 4, one motion line back (line 3, P0002), then it stops
        page._move_cursor(4)
        t2 = time.time()
        await pilot.press("O")
        await wait_for(pilot, lambda: completions(app, t2) == [3] and not sim_running(app), 10, what="one step back")
        assert round(j1(app), 3) == 10.0
        await asyncio.sleep(0.3)
        assert completions(app, t2) == [3], "a step runs one line"
        assert [r["payload"]["type"] for r in received(app.trace_path, "JOBEXE_MODE_SET", since=t2)] == [0]
        # R again: forward (what the controller answers, not what was asked)
        await pilot.press("R")
        await wait_for(pilot, lambda: ed.state.ed_reverse is False, what="forward order")
        assert "order forward" in await text_with(pilot, app, "order forward")


async def test_the_order_cannot_change_while_the_job_runs(tmp_path):
    jobs = {"LP.JBR": job_file("LP", ["WHILE 1==1", "TIMER T=0.05", "ENDWHILE"])}
    app = editor_app(tmp_path, jobs)
    async with app.run_test(size=(80, 24)) as pilot:
        page = await open_editor(pilot, app, "LP")
        ed = app.store.editor
        await wait_for(pilot, lambda: ed.state.ed_reverse is False, what="the order asked")
        await run_mode(pilot, app)
        page._move_cursor(1)
        await pilot.press("o")
        await wait_for(pilot, lambda: ed.running(), what="running")
        t0 = time.time()
        await pilot.press("R")
        assert "stop it to change the run order" in await text_with(pilot, app, "stop it to change the run order")
        await asyncio.sleep(0.2)
        assert received(app.trace_path, "REVERSEORDER_RUN", since=t0) == [], "nothing sent"
        assert ed.state.ed_reverse is False
        await pilot.press("space")
        await wait_for(pilot, lambda: app.store.state.run_status == 0, what="stopped")


async def test_speed_keys_set_the_run_speed_shown_on_the_run_line(tmp_path):
    app = editor_app(tmp_path, THREE)
    async with app.run_test(size=(80, 24)) as pilot:
        await open_editor(pilot, app, "RV")
        app.store.set_speed(50)
        await wait_for(pilot, lambda: app.store.state.speed == 50, what="speed 50 %")
        assert "speed 50%" in await text_with(pilot, app, "speed 50%")
        t0 = time.time()
        await pilot.press("plus")
        await wait_for(pilot, lambda: app.store.state.speed == 75, what="speed up a step")
        assert [r["payload"]["speed"] for r in received(app.trace_path, "SPEED_SET", since=t0)] == [75]
        await pilot.press("minus")
        await pilot.press("minus")
        await wait_for(pilot, lambda: app.store.state.speed == 30, what="two steps down")
        assert "speed 30%" in await text_with(pilot, app, "speed 30%")


async def test_run_line_in_chinese(tmp_path):
    from pendant_tui import i18n

    app = editor_app(tmp_path, THREE)
    async with app.run_test(size=(80, 24)) as pilot:
        await open_editor(pilot, app, "RV")
        await wait_for(pilot, lambda: app.store.editor.state.ed_reverse is False, what="the order asked")
        try:
            await pilot.press("ctrl+l")
            await wait_for(pilot, lambda: i18n.language() == "zh", what="Chinese")
            assert "顺序 正序" in await text_with(pilot, app, "顺序 正序")
        finally:
            i18n.set_language("en")


# ------------------------------------------------------------------------ teach mode: hold to run


async def trial_ready(pilot, app):
    """Teach mode, servo running (deadman on), the slow job open with the cursor on its motion line."""
    await bring_up(pilot, app)
    app.store.set_speed(10)
    await wait_for(pilot, lambda: app.store.state.speed == 10, what="speed 10 %")
    page = await open_editor(pilot, app, "SL")
    page._move_cursor(2)
    await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="page-change latch cleared")
    return page


async def held_trial(pilot, app, presses: int = 10) -> float:
    t0 = time.time()
    await hold(pilot, "o", presses)
    assert app.jog.state is JogState.MOVING and app.jog.motion_name.startswith("trial run SL"), (app.jog.state, app.jog.latch_reason)
    await wait_for(pilot, lambda: sim_running(app) and moving(app), 3.0, what="the trial run moves")
    starts = received(app.trace_path, "START_JOB_RUN", since=t0)
    assert [r["payload"]["line"] for r in starts][:1] == [2], starts
    return t0


async def stopped_by(pilot, app, since: float, reason: str | None):
    if reason is not None:
        await wait_for(pilot, lambda: app.jog.state is JogState.LATCHED, 2.0, what="stopped")
        assert app.jog.latch_reason == reason
    await wait_for(pilot, lambda: received(app.trace_path, "STOP_JOB_RUN", since=since), 2.0, what="0x2503 at the simulator")
    await wait_for(pilot, lambda: not sim_running(app) and not moving(app), 2.0, what="the simulator's job stopped")


async def test_held_o_trial_runs_and_release_stops_it(tmp_path):
    app = editor_app(tmp_path, SLOW, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await trial_ready(pilot, app)
        a = j1(app)
        t0 = await held_trial(pilot, app, 14)
        last_key = time.time()
        assert len(received(app.trace_path, "START_JOB_RUN", since=t0)) == 1, "one start for the line while it runs"
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="release detected")
        await stopped_by(pilot, app, last_key, None)
        b = j1(app)
        assert a < b < 90, "moved part of the way, then stopped"
        t1 = time.time()
        await asyncio.sleep(0.4)
        assert not received(app.trace_path, "START_JOB_RUN", since=t1), "nothing started after the release"
        assert j1(app) == b


async def test_held_o_runs_line_after_line_as_the_controller_goes(tmp_path):
    jobs = {"WL.JBR": job_file("WL", ["WHILE 1==1", "TIMER T=0.15", "ENDWHILE", "DOUT OT#(5) ON"])}
    app = editor_app(tmp_path, jobs, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        page = await open_editor(pilot, app, "WL")
        page._move_cursor(3)
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="page-change latch cleared")
        t0 = time.time()
        await hold(pilot, "o", 45)
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="released")
        await wait_for(pilot, lambda: not sim_running(app), 2.0, what="stopped")
        done = completions(app, t0)
        # one line per start, each after the last: the TIMER, ENDWHILE back to its WHILE, and round
        assert done[:4] == [3, 4, 2, 3], done
        assert 5 not in done, "the loop never falls through to the DOUT"
        sim = app.simulator
        assert sim.call(lambda: sim.sim.io.dout[4]) == 0
        texts = sim.call(lambda: [m["data"] for m in sim.sim.messages])
        assert not [m for m in texts if "already running" in m], texts


async def test_held_o_in_reverse_trial_runs_the_motion_lines_backwards(tmp_path):
    app = editor_app(tmp_path, THREE, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        app.store.set_speed(100)
        await wait_for(pilot, lambda: app.store.state.speed == 100, what="speed 100 %")
        page = await open_editor(pilot, app, "RV")
        await wait_for(pilot, lambda: app.store.editor.state.ed_reverse is False, what="the order asked")
        await pilot.press("R")
        await wait_for(pilot, lambda: app.store.editor.state.ed_reverse is True, what="reverse order")
        page._move_cursor(5)
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="latch cleared")
        t0 = time.time()
        await hold(pilot, "o", 45)
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE and not sim_running(app), 3.0, what="released, stopped")
        assert completions(app, t0)[:3] == [4, 3, 2]
        assert round(j1(app), 3) == 5.0


@pytest.mark.parametrize("trigger", ["key", "blur", "page", "deadman"])
async def test_a_stop_trigger_stops_the_trial_run(tmp_path, trigger):
    app = editor_app(tmp_path, SLOW, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await trial_ready(pilot, app)
        await held_trial(pilot, app)
        t = time.time()
        if trigger == "key":
            await pilot.press("down")  # a key of the page: it only stops (the cursor stays)
            reason = "another key"
            assert app.screen.cursor_line() == 2
        elif trigger == "blur":
            app.post_message(events.AppBlur())
            reason = "focus lost"
        elif trigger == "page":
            await app.action_page("status")
            reason = "screen change"
        else:
            app.store.set_deadman(False)  # the operator lets go of the enabling switch
            reason = "not permitted"
        await stopped_by(pilot, app, t, reason)
        entries = [e.text for e in app.message_log.entries]
        assert any("trial run SL" in e and "stopped" in e for e in entries), entries


async def test_a_lost_link_stops_the_trial_run(tmp_path):
    app = editor_app(tmp_path, SLOW, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await trial_ready(pilot, app)
        await held_trial(pilot, app)
        old, app.simulator = app.simulator, None
        from pendant_tui.simulator.runner import is_running

        async def keep_holding():  # the operator holds o while the controller goes away
            while app.store.state.conn is not Conn.LOST:
                await hold(pilot, "o", 2)

        holding = asyncio.get_running_loop().create_task(keep_holding())
        t = time.time()
        await asyncio.to_thread(old.stop)
        await wait_for(pilot, lambda: app.store.state.conn is Conn.LOST, 5.0, what="link lost")
        await holding
        assert app.jog.state is JogState.LATCHED and app.jog.latch_reason == "disconnected"
        # the stop word cannot reach a stopped controller: its job stopped, nothing was started late
        assert not is_running(old.sim, 1)
        assert not old.sim.motion.is_moving(1)
        assert not [r for r in received(app.trace_path, "START_JOB_RUN", since=t) if r["t"] > t + 0.3]
        assert "trial run SL" in " ".join(e.text for e in app.message_log.entries)


# ------------------------------------------------------------------------ painting while a job runs


def test_the_status_bar_repaints_only_the_cells_that_changed():
    from rich.console import Console
    from rich.text import Text

    from pendant_tui.widgets.status_bar import _cells, changed_span

    console = Console(width=80)

    def cells(s: str, style: str = "") -> list:
        return _cells(Text(s, style=style), console)

    same = cells("Program Running RUN1:6  Speed 10%")
    assert changed_span(same, cells("Program Running RUN1:6  Speed 10%"), 40) is None
    # one digit: one cell
    assert changed_span(same, cells("Program Running RUN1:7  Speed 10%"), 40) == (21, 22)
    # a wider number shifts what follows: from the change to the end of the longer text
    assert changed_span(same, cells("Program Running RUN1:10  Speed 10%"), 40) == (21, 34)
    # a style change is a change
    assert changed_span(same, cells("Program Running RUN1:6  Speed 10%", "bold"), 40) == (0, 33)
    # a wide character is never cut in half
    zh = cells("程序 运行 RUN1:6")
    assert changed_span(zh, cells("程序 停止 RUN1:6"), 40) == (5, 9)
    assert changed_span(cells("速度 5%"), cells("速度 50%"), 20) == (6, 8)

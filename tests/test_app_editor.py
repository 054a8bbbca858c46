"""The program editor against the real simulator: teach by jogging and ``l``, run and follow the
line, stop; every editing action and its undo; the syntax check; the verification catching the
simulator's wrong-edit fault; text mode with a scripted $EDITOR."""

from __future__ import annotations

import stat
import sys

import pytest

from editor_helpers import editor_app, job_file, listing, open_editor, settled
from pendant_helpers import bring_up, hold, screen_text, text_with, until, wait_for

P1 = '{"ctype":0,"data":[0,0,0,0,-90,0]}'
P2 = '{"ctype":0,"data":[10,0,0,0,-90,0]}'
BASIC = {
    "Q1.JBR": job_file("Q1", ["MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10", "TIMER T=0.1", "DOUT OT#(1) ON"], {"P0001": P1}),
}


async def test_teach_from_nothing_run_follow_and_stop(tmp_path):
    app = editor_app(tmp_path, {"T1.JBR": job_file("T1", [])})
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        await open_editor(pilot, app, "T1")
        ed = app.store.editor
        assert listing(app) == []
        # point 1: MOVJ where the robot is
        await pilot.press("l")
        await pilot.pause(0.3)
        await pilot.press("ctrl+s")
        await settled(pilot, app)
        assert listing(app) == ["MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10"]
        # jog J1+, point 2 as MOVL (the form's type stepped with the arrow keys)
        before = list(app.store.state.positions[0])
        await hold(pilot, "q", 10)
        await pilot.pause(0.8)
        assert app.store.state.positions[0][0] > before[0] + 0.01
        await pilot.press("l")
        await pilot.pause(0.3)
        for _ in range(5):
            await pilot.press("up")
        await pilot.press("right")
        await pilot.press("ctrl+s")
        await settled(pilot, app)
        # point 3 as MOVC (last used type remembered: MOVL, one more step)
        await hold(pilot, "a", 6)
        await pilot.pause(0.8)
        await pilot.press("l")
        await pilot.pause(0.3)
        for _ in range(5):
            await pilot.press("up")
        await pilot.press("right")
        await pilot.press("ctrl+s")
        await settled(pilot, app)
        got = listing(app)
        assert [ln.split()[:2] for ln in got] == [["MOVJ", "P0001"], ["MOVL", "P0002"], ["MOVC", "P0003"]], got
        assert set(ed.state.ed_points) == {"P0001", "P0002", "P0003"}
        assert ed.state.ed_points["P0002"]["data"][0] > ed.state.ed_points["P0001"]["data"][0]
        # the file on the simulator's disk has them
        assert "MOVC P0003" in (app.sim_state / "job" / "R1" / "T1.JBR").read_text()
        # a loop so the run lasts: WHILE 1 ... ENDWHILE around the three lines
        assert await ed.insert(1, __import__("protocol.instructions", fromlist=["Instruction"]).Instruction.make("WHILE", condition="1==1"))
        assert await ed.insert(5, __import__("protocol.instructions", fromlist=["Instruction"]).Instruction.make("ENDWHILE"))
        # run mode, servo on, run from the top
        app.store.set_mode(2)
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
        if app.store.state.servo not in (1, 3):
            app.store.set_servo_ready()
            await wait_for(pilot, lambda: app.store.state.servo in (1, 3), what="servo ready")
        app.store.set_speed(100)
        await wait_for(pilot, lambda: app.store.state.speed == 100, what="speed 100 %")
        app.screen._move_cursor(1)
        await pilot.press("o")
        await wait_for(pilot, lambda: app.store.state.run_status == 2, what="running")
        seen = set()

        def marker_follows():
            # the running line is marked and in view (the view follows it)
            ln = app.store.state.line
            page = app.screen
            body = page.table.body
            top, height = body.scroll_offset.y, body.scrollable_content_region.height
            rows = page.table.rows
            if ln and top <= ln - 1 < top + height and rows[ln - 1].cells[1] == "\u25b6":
                seen.add(ln)
            return len(seen) >= 3

        await wait_for(pilot, marker_follows, timeout=20, what="the cursor following the running line")
        assert "RUNNING" in screen_text(app)
        await pilot.press("space")  # STOP
        await wait_for(pilot, lambda: app.store.state.run_status == 0, what="stopped")


async def test_every_edit_and_its_undo(tmp_path):
    app = editor_app(tmp_path, BASIC)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
        page = await open_editor(pilot, app, "Q1")
        original = listing(app)
        # comment / uncomment line 3
        page._move_cursor(3)
        await pilot.pause(0.05)
        await pilot.press("c")
        await settled(pilot, app)
        assert listing(app)[1] == "//TIMER T=0.1"
        assert "//TIMER" in await text_with(pilot, app, "//TIMER")
        await pilot.press("ctrl+z")
        await settled(pilot, app)
        assert listing(app) == original
        await pilot.press("ctrl+y")
        await settled(pilot, app)
        assert listing(app)[1] == "//TIMER T=0.1"
        await pilot.press("c")
        await settled(pilot, app)
        assert listing(app) == original
        # edit a line in its form (enter): TIMER T=0.1 -> T=2
        await pilot.press("enter")
        await pilot.pause(0.2)
        inp = app.screen.query_one("#ask-input")
        inp.value = "TIMER T=2.5"
        await pilot.press("enter")
        await settled(pilot, app)
        assert listing(app)[1] == "TIMER T=2.5"
        # a bad value is refused in the form, nothing sent, the text kept
        await pilot.press("enter")
        await pilot.pause(0.2)
        inp = app.screen.query_one("#ask-input")
        inp.value = "TIMER T=abc"
        await pilot.press("enter")
        await pilot.pause(0.1)
        assert app.screen.query_one("#ask-input").value == "TIMER T=abc"
        assert "not a number" in screen_text(app) or "T" in app.screen.query_one(".ask-error").render().plain
        await pilot.press("escape")
        await pilot.pause(0.1)
        assert listing(app)[1] == "TIMER T=2.5"
        await pilot.press("ctrl+z")
        await settled(pilot, app)
        assert listing(app) == original
        # insert from the searchable list: type "wait", enter picks it, enter sends
        await pilot.press("i")
        await pilot.pause(0.2)
        for ch in "wait":
            await pilot.press(ch)
        await pilot.press("enter")
        await pilot.pause(0.2)
        await pilot.press("enter")
        await settled(pilot, app)
        assert listing(app)[2] == "WAIT IN#(1)=ON T=0.0"
        assert page.cursor_line() == 4
        # move it up, then undo the move
        await pilot.press("ctrl+up")
        await settled(pilot, app)
        assert listing(app)[1] == "WAIT IN#(1)=ON T=0.0"
        await pilot.press("ctrl+z")
        await settled(pilot, app)
        assert listing(app)[2] == "WAIT IN#(1)=ON T=0.0"
        # delete one line (no question), undo it
        page._move_cursor(4)
        await pilot.pause(0.05)
        await pilot.press("delete")
        await settled(pilot, app)
        assert listing(app) == original
        await pilot.press("ctrl+z")
        await settled(pilot, app)
        assert listing(app)[2] == "WAIT IN#(1)=ON T=0.0"
        # delete a range: asks first; "n" cancels, "y" deletes
        page._move_cursor(2)
        await pilot.pause(0.05)
        await pilot.press("shift+down", "shift+down")
        await pilot.press("delete")
        await pilot.pause(0.2)
        assert "Delete 3 lines" in screen_text(app)
        await pilot.press("n")
        await pilot.pause(0.1)
        assert len(listing(app)) == 4
        await pilot.press("delete")
        await pilot.pause(0.2)
        await pilot.press("y")
        await settled(pilot, app)
        assert listing(app) == ["DOUT OT#(1) ON"]
        await pilot.press("ctrl+z")
        await settled(pilot, app)
        assert len(listing(app)) == 4
        # go to line
        await pilot.press("ctrl+g")
        await pilot.pause(0.2)
        app.screen.query_one("#ask-input").value = "5"
        await pilot.press("enter")
        await pilot.pause(0.1)
        assert page.cursor_line() == 5


async def test_retouch_confirms_and_moves_the_point(tmp_path):
    app = editor_app(tmp_path, BASIC)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        page = await open_editor(pilot, app, "Q1")
        await hold(pilot, "q", 8)
        await pilot.pause(0.8)
        page._move_cursor(2)
        await pilot.pause(0.05)
        await pilot.press("L")
        await pilot.pause(0.2)
        assert "Overwrite P0001" in screen_text(app)
        await pilot.pause(1.2)  # a fresh press, not a repeat of L
        await pilot.press("y")
        await settled(pilot, app)
        now = app.store.state.positions[0]
        got = app.store.editor.state.ed_points["P0001"]["data"]
        assert abs(got[0] - now[0]) < 0.01 and got[4] != -90


async def test_syntax_check_lists_problems_and_refuses_the_run(tmp_path):
    bad = {"B1.JBR": job_file("B1", ["IF I001==1", "MOVJ P0009 VJ=10% PL=0 ACC=10 DEC=10", "JUMP *NOPE"], {"P0001": P1})}
    app = editor_app(tmp_path, bad)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
        await open_editor(pilot, app, "B1")
        await pilot.press("k")
        text = await text_with(pilot, app, "3 problem")
        assert "line 2: IF without its ENDIF" in text
        assert "line 3: MOVJ to P0009" in text
        assert "line 4: JUMP *NOPE" in text
        app.store.set_mode(2)
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
        since = __import__("time").time()
        await pilot.press("o")
        text = await text_with(pilot, app, "Not run")
        from pendant_helpers import received

        assert received(app.trace_path, "START_JOB_RUN", since) == []


async def test_syntax_problems_and_a_refused_edit_in_chinese(tmp_path):
    """The check's problems and an edit refused by protocol/jobedit.py are said in the UI
    language (by code), not in the English the checker writes for the CLI."""
    from pendant_tui import i18n
    from protocol.instructions import Instruction

    bad = {"B1.JBR": job_file("B1", ["WHILE I001<3", "MOVJ P0007 VJ=10% PL=0 ACC=10 DEC=10", "SET I001 1.5"], {"P0001": P1})}
    app = editor_app(tmp_path, bad)
    app.config.language = "zh"
    i18n.set_language("zh")
    try:
        async with app.run_test(size=(80, 24)) as pilot:
            app.localize_bindings(app)
            await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
            await open_editor(pilot, app, "B1")
            await pilot.press("k")
            text = await text_with(pilot, app, "语法检测：3 个问题")
            assert "第2行：WHILE 缺少对应的 ENDWHILE" in text
            assert "第3行：MOVJ 到 P0007：作业中没有该点" in text
            assert "第4行：SET I001 1.5：I001 为整型，1.5 不是整数" in text
            assert "without" not in text and "no such point" not in text
            # a form opened on a line that has changed since: refused before anything is sent
            ed = app.store.editor
            was = Instruction.from_listing("TIMER T=2")
            assert not await ed.modify(4, Instruction.from_listing("TIMER T=3"), previous=was)
            text = await text_with(pilot, app, "未发送：修改第4行：该行现在是 'SET I001 1.5'")
            assert "the line is now" not in text
            assert "the line is now" in ed.state.ed_status[1]["why"]  # the English stays for logs
    finally:
        i18n.set_language("en")


async def test_a_speed_typo_is_refused_before_it_is_sent(tmp_path):
    """``VJ=1O%`` (letter O) parses as a variable named 1O; the controller would store it and the
    job, read back, would no longer parse (read-only). The line form and the domain refuse it."""
    import time

    from pendant_helpers import received
    from protocol.instructions import Instruction

    typo = "MOVJ P0001 VJ=1O% PL=0 ACC=10 DEC=10"
    app = editor_app(tmp_path, BASIC)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
        page = await open_editor(pilot, app, "Q1")
        since = time.time()
        page._line_editor("Insert as line 2:", typo, lambda ins: page.ed.insert(1, ins))
        await wait_for(pilot, lambda: bool(app.screen.query("#ask-input")), what="line form")
        await pilot.press("enter")
        await pilot.pause(0.1)
        assert "VJ=1O: not a number and not a variable name" in app.screen.query_one(".ask-error").render().plain
        await pilot.press("escape")
        assert not await app.store.editor.insert(1, Instruction.from_listing(typo))
        assert app.store.editor.state.ed_status[0] == "ed.st.invalid"
        sent = sum(len(received(app.trace_path, w, since)) for w in ("JOB_INSERT_INSTR", "JOB_MODIFY_INSTR"))
        assert sent == 0 and not app.store.editor.state.ed_readonly and len(listing(app)) == 3


async def test_verification_catches_the_wrong_edit(tmp_path):
    app = editor_app(tmp_path, BASIC)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
        page = await open_editor(pilot, app, "Q1")
        app.simulator.sim.fault("wrong-edit")
        page._move_cursor(2)
        await pilot.pause(0.05)
        await pilot.press("c")  # comment line 2: the simulator writes it over line 3 instead
        await settled(pilot, app)
        s = app.store.editor.state
        assert s.ed_status[0] == "ed.st.mismatch"
        assert "-TIMER T=0.1" in s.ed_diff and "+MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10" in s.ed_diff, s.ed_diff
        text = await text_with(pilot, app, "VERIFY FAILED")
        assert "-TIMER T=0.1" in text
        # the editor shows what the controller holds, and nothing went on the undo stack
        assert listing(app)[:2] == ["MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10", "//MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10"]
        assert s.ed_undo == []


async def test_unreadable_job_opens_read_only(tmp_path):
    app = editor_app(tmp_path, {"X1.JBR": "NOP\nFROBNICATE 3\nEND\n"})
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
        await open_editor(pilot, app, "X1")
        text = await text_with(pilot, app, "READ-ONLY")
        assert "FROBNICATE" in text and "unknown instruction" in text
        await pilot.press("delete")
        await pilot.pause(0.1)
        assert "read-only" in screen_text(app)


def _script(tmp_path, body: str):
    path = tmp_path / "fake-editor"
    path.write_text(f"#!{sys.executable}\nimport sys\n{body}\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return path


async def test_text_mode_applies_the_smallest_edit_sequence(tmp_path, monkeypatch):
    # the scripted editor changes one line and appends one
    script = _script(tmp_path, "p = sys.argv[1]\nt = open(p).read()\nt = t.replace('TIMER T=0.1', 'TIMER T=3').replace('END', 'DOUT OT#(2) OFF\\nEND')\nopen(p, 'w').write(t)")
    monkeypatch.setenv("EDITOR", str(script))
    monkeypatch.delenv("VISUAL", raising=False)
    app = editor_app(tmp_path, BASIC)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
        await open_editor(pilot, app, "Q1")
        since = __import__("time").time()
        await pilot.press("ctrl+e")
        await settled(pilot, app)
        assert listing(app) == ["MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10", "TIMER T=3.0", "DOUT OT#(1) ON", "DOUT OT#(2) OFF"]
        from pendant_helpers import received

        assert len(received(app.trace_path, "JOB_MODIFY_INSTR", since)) == 1
        assert len(received(app.trace_path, "JOB_INSERT_INSTR", since)) == 1
        assert app.store.editor.state.ed_status[0] == "ed.st.verified"


async def test_text_mode_parse_error_reopens_with_the_error_and_sends_nothing(tmp_path, monkeypatch):
    # first save: an unknown instruction; the editor is reopened with the error on top; second: quit unsaved (exit 1)
    script = _script(tmp_path, (
        "import os\np = sys.argv[1]\nt = open(p).read()\nmark = os.environ['SEEN_TEXT'] + '.mark'\n"
        "if not os.path.exists(mark):\n    open(mark, 'w').write('1')\n    open(p, 'w').write(t.replace('TIMER T=0.1', 'TIMR T=1'))\n"
        "else:\n    open(os.environ['SEEN_TEXT'], 'w').write(t)\n    sys.exit(1)"
    ))
    seen = tmp_path / "second.txt"
    monkeypatch.setenv("EDITOR", str(script))
    monkeypatch.setenv("SEEN_TEXT", str(seen))
    app = editor_app(tmp_path, BASIC)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
        await open_editor(pilot, app, "Q1")
        since = __import__("time").time()
        await pilot.press("ctrl+e")
        await settled(pilot, app)
        second = seen.read_text()
        assert second.startswith("; [pendant] not applied, nothing sent: line 3: unknown instruction 'TIMR'")
        assert "TIMR T=1" in second  # what the user typed is kept
        from pendant_helpers import received

        assert received(app.trace_path, "JOB_MODIFY_INSTR", since) == []
        assert listing(app)[1] == "TIMER T=0.1"


async def test_runtime_error_moves_the_cursor_to_its_line(tmp_path):
    jobs = {"E1.JBR": job_file("E1", ["SET D001 0", "SET D002 1", "TIMER T=0.1", "DIV D002 D001", "TIMER T=0.1"])}
    app = editor_app(tmp_path, jobs)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live, 8)
        page = await open_editor(pilot, app, "E1")
        app.store.set_mode(2)
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
        if app.store.state.servo not in (1, 3):
            app.store.set_servo_ready()
            await wait_for(pilot, lambda: app.store.state.servo in (1, 3), what="servo ready")
        page._move_cursor(1)
        await pilot.press("o")
        await wait_for(pilot, lambda: app.store.editor.state.ed_runtime_error is not None, what="the runtime error")
        await wait_for(pilot, lambda: page.cursor_line() == 5, what="cursor on the failing line")
        assert "line 5" in await text_with(pilot, app, "Controller error at line 5")

"""The program editor's clipboard (ctrl+x cut, Y copy, p / P paste, one undo per paste) and a job
changed on the controller by someone else (a second protocol client), against the real simulator."""

from __future__ import annotations

import time

from editor_helpers import editor_app, job_file, listing, open_editor, settled
from pendant_helpers import received, screen_text, text_with, until, wait_for
from protocol.instructions import Instruction
from pendant_tui.widgets.confirm import Confirm

P1 = '{"ctype":0,"data":[0,0,0,0,-90,0]}'
P2 = '{"ctype":0,"data":[10,0,0,0,-90,0]}'
MOVJ = "MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10"
Q1 = job_file("Q1", [MOVJ, "TIMER T=0.1", "DOUT OT#(1) ON"], {"P0001": P1})


async def _live(pilot, app):
    await until(pilot, lambda: app.store is not None and app.store.state.live, 8)


async def _at(pilot, page, line: int):
    page._move_cursor(line)
    await pilot.pause(0.05)


def _edits(app, since: float) -> int:
    return sum(len(received(app.trace_path, w, since)) for w in ("JOB_INSERT_INSTR", "JOB_MODIFY_INSTR", "JOB_ERASE_INSTR"))


async def test_copy_paste_after_and_before_each_one_undo(tmp_path):
    app = editor_app(tmp_path, {"Q1.JBR": Q1})
    async with app.run_test(size=(80, 24)) as pilot:
        await _live(pilot, app)
        page = await open_editor(pilot, app, "Q1")
        ed = app.store.editor
        original = listing(app)
        await _at(pilot, page, 2)
        await pilot.press("shift+down", "Y")  # lines 2..3
        assert "Copied 2 line(s) (2..3)" in await text_with(pilot, app, "Copied 2")
        assert listing(app) == original  # copying changes nothing
        await _at(pilot, page, 4)
        since = time.time()
        await pilot.press("p")  # after DOUT (line 4): lines 5..6
        await settled(pilot, app)
        assert listing(app) == original + [MOVJ, "TIMER T=0.1"]
        assert len(received(app.trace_path, "JOB_INSERT_INSTR", since)) == 2
        text = await text_with(pilot, app, "Pasted 2")
        assert "as 5..6, verified; they move to the same points: P0001" in text
        assert page.cursor_line() == 6
        assert set(ed.state.ed_points) == {"P0001"}  # the same point, not a copy of it
        await pilot.press("ctrl+z")  # one undo takes the whole paste away
        await settled(pilot, app)
        assert listing(app) == original
        await pilot.press("ctrl+y")
        await settled(pilot, app)
        assert listing(app) == original + [MOVJ, "TIMER T=0.1"]
        await pilot.press("ctrl+z")
        await settled(pilot, app)
        # P: before the cursor line (the first instruction: the clipboard goes first)
        await _at(pilot, page, 2)
        await pilot.press("P")
        await settled(pilot, app)
        assert listing(app) == [MOVJ, "TIMER T=0.1", *original]
        await pilot.press("ctrl+z")
        await settled(pilot, app)
        assert listing(app) == original
        assert ed.state.ed_undo == [] and (app.sim_state / "job" / "R1" / "Q1.JBR").read_text().count("TIMER") == 1
        # the editor's own edits are not someone else's: shown again (a job list at once), no offer
        t0 = time.monotonic()
        await app.switch_mode("jog")
        await app.switch_mode("editor")
        await wait_for(pilot, lambda: ed.checked_at > t0, what="the job list compared")
        await pilot.pause(0.1)
        assert ed.state.ed_elsewhere == "" and app.screen is page


async def test_cut_a_range_asks_then_pastes_before_end_and_undoes(tmp_path):
    app = editor_app(tmp_path, {"Q1.JBR": Q1})
    async with app.run_test(size=(80, 24)) as pilot:
        await _live(pilot, app)
        page = await open_editor(pilot, app, "Q1")
        original = listing(app)
        await _at(pilot, page, 2)
        await pilot.press("shift+down", "ctrl+x")
        assert "Cut 2 lines (2..3)?" in await text_with(pilot, app, "Cut 2 lines")
        await pilot.press("n")  # cancelled: nothing cut, nothing on the clipboard
        await pilot.pause(0.1)
        assert listing(app) == original and app.store.editor.state.ed_clip == []
        await pilot.press("ctrl+x")
        await pilot.pause(0.2)
        await pilot.press("y")
        await settled(pilot, app)
        assert listing(app) == ["DOUT OT#(1) ON"]
        assert "Cut 2 line(s) (2..3), verified" in await text_with(pilot, app, "Cut 2 line(s)")
        # on END: p (after END) is refused, P (before END) pastes
        await _at(pilot, page, 3)
        since = time.time()
        await pilot.press("p")
        assert "after END" in await text_with(pilot, app, "after END")
        assert _edits(app, since) == 0
        await pilot.press("P")
        await settled(pilot, app)
        assert listing(app) == ["DOUT OT#(1) ON", MOVJ, "TIMER T=0.1"]
        await pilot.press("ctrl+z")  # the paste
        await settled(pilot, app)
        assert listing(app) == ["DOUT OT#(1) ON"]
        await pilot.press("ctrl+z")  # the cut
        await settled(pilot, app)
        assert listing(app) == original
        # one line cuts without a question
        await _at(pilot, page, 3)
        await pilot.press("ctrl+x")
        await settled(pilot, app)
        assert listing(app) == [MOVJ, "DOUT OT#(1) ON"]
        assert [i.to_listing() for i in app.store.editor.state.ed_clip] == ["TIMER T=0.1"]


async def test_nop_and_end_are_not_cut_copied_or_pasted_over(tmp_path):
    app = editor_app(tmp_path, {"Q1.JBR": Q1})
    async with app.run_test(size=(80, 24)) as pilot:
        await _live(pilot, app)
        page = await open_editor(pilot, app, "Q1")
        original = listing(app)
        since = time.time()
        await _at(pilot, page, 1)  # NOP
        await pilot.press("ctrl+x")
        assert "Line 1 is not an instruction line" in await text_with(pilot, app, "not an instruction")
        await pilot.press("Y")
        await pilot.pause(0.1)
        assert app.store.editor.state.ed_clip == []
        await pilot.press("p")  # nothing on the clipboard yet
        assert "Nothing to paste" in await text_with(pilot, app, "Nothing to paste")
        await _at(pilot, page, 5)  # END
        await pilot.press("ctrl+x")
        assert "Line 5 is not an instruction line" in await text_with(pilot, app, "Line 5 is not")
        # a range over NOP..2 copies the instruction only
        await _at(pilot, page, 2)
        await pilot.press("shift+up", "Y")
        await pilot.pause(0.1)
        assert [i.to_listing() for i in app.store.editor.state.ed_clip] == [MOVJ]
        await _at(pilot, page, 1)
        await pilot.press("P")  # before NOP
        assert "before NOP" in await text_with(pilot, app, "before NOP")
        await pilot.pause(0.2)
        assert _edits(app, since) == 0 and listing(app) == original
        await pilot.press("p")  # after NOP is the first line: allowed
        await settled(pilot, app)
        assert listing(app) == [MOVJ, *original]


async def test_paste_into_another_job_keeps_the_point_names_and_the_check_reports_missing_ones(tmp_path):
    jobs = {
        "Q1.JBR": Q1,
        "Q2.JBR": job_file("Q2", ["TIMER T=1"]),  # no points
        "Q3.JBR": job_file("Q3", ["TIMER T=1"], {"P0001": P2}),  # its own P0001
    }
    app = editor_app(tmp_path, jobs)
    async with app.run_test(size=(80, 24)) as pilot:
        await _live(pilot, app)
        page = await open_editor(pilot, app, "Q1")
        await _at(pilot, page, 2)
        await pilot.press("shift+down", "Y")
        await text_with(pilot, app, "Copied 2")
        assert await page.open("Q2")  # another job: the clipboard stays
        await wait_for(pilot, lambda: app.store.editor.state.ed_job == "Q2.JBR" and not app.store.editor.state.ed_loading)
        await _at(pilot, page, 2)
        await pilot.press("p")
        await settled(pilot, app)
        assert listing(app) == ["TIMER T=1.0", MOVJ, "TIMER T=0.1"]
        assert "this job has no P0001" in await text_with(pilot, app, "has no P0001")
        await pilot.press("k")
        assert "line 3: MOVJ to P0001" in await text_with(pilot, app, "1 problem")
        assert "MOVJ P0001" in (app.sim_state / "job" / "R1" / "Q2.JBR").read_text()
        # a job with a point of that name: the line moves to that job's P0001, said so
        assert await page.open("Q3")
        await wait_for(pilot, lambda: app.store.editor.state.ed_job == "Q3.JBR" and not app.store.editor.state.ed_loading)
        await _at(pilot, page, 2)
        await pilot.press("p")
        await settled(pilot, app)
        assert listing(app) == ["TIMER T=1.0", MOVJ, "TIMER T=0.1"]
        assert "same points: P0001" in await text_with(pilot, app, "same points")
        assert app.store.editor.check() == []


async def test_cut_and_paste_are_refused_while_the_job_runs(tmp_path):
    app = editor_app(tmp_path, {"R1.JBR": job_file("R1", ["TIMER T=0.05", "TIMER T=3"])})
    async with app.run_test(size=(80, 24)) as pilot:
        await _live(pilot, app)
        page = await open_editor(pilot, app, "R1")
        app.store.set_mode(2)
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
        if app.store.state.servo not in (1, 3):
            app.store.set_servo_ready()
            await wait_for(pilot, lambda: app.store.state.servo in (1, 3), what="servo ready")
        await _at(pilot, page, 2)
        await pilot.press("o")
        await wait_for(pilot, lambda: app.store.editor.running(), what="running")  # the first line done names the job
        since = time.time()
        await pilot.press("Y")  # copying changes nothing: allowed
        await pilot.pause(0.1)
        assert [i.to_listing() for i in app.store.editor.state.ed_clip] == ["TIMER T=0.05"]
        await pilot.press("ctrl+x")
        assert "The job is running" in await text_with(pilot, app, "The job is running")
        page._flash_until = 0.0  # the message gone: the next one is p's own
        page._paint_msg()
        assert "The job is running" not in screen_text(app)
        await pilot.press("p")
        assert "The job is running" in await text_with(pilot, app, "The job is running")
        assert _edits(app, since) == 0 and listing(app) == ["TIMER T=0.05", "TIMER T=3.0"]
        await pilot.press("space")  # STOP
        await wait_for(pilot, lambda: app.store.state.run_status == 0, what="stopped")


async def _edit_elsewhere(app, job: str, old: str, new: str) -> None:
    """Someone else changes ``job`` on the controller: another tool (an offline programming PC,
    ``pendant push``) through the file port, a connection of its own (the command port takes one
    pendant at a time), replacing the line ``old`` by ``new``."""
    from protocol.filetransfer import download, upload

    host, port, path = "127.0.0.1", app.sim_ports["file_port"], f"job/R1/{job}.JBR"
    text = (await download(host, port, path)).decode()
    assert old in text
    await upload(host, port, path, text.replace(old, new, 1).encode())


async def test_a_change_made_elsewhere_is_offered_for_reload_when_the_page_is_shown(tmp_path):
    app = editor_app(tmp_path, {"Q1.JBR": Q1})
    async with app.run_test(size=(80, 24)) as pilot:
        await _live(pilot, app)
        page = await open_editor(pilot, app, "Q1")
        opened_md5 = app.store.editor.state.ed_md5
        await _edit_elsewhere(app, "Q1", "TIMER T=0.1", "TIMER T=7")
        await app.switch_mode("jog")
        await app.switch_mode("editor")  # shown: the job list is asked at once
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="the reload offer")
        assert "Q1.JBR was changed on the controller by someone else" in await text_with(pilot, app, "someone else")
        assert app.store.editor.state.ed_elsewhere not in ("", opened_md5)
        await pilot.press("y")
        await wait_for(pilot, lambda: listing(app)[1] == "TIMER T=7.0", what="the new content")
        await settled(pilot, app)
        assert app.store.editor.state.ed_elsewhere == "" and app.screen is page
        assert "CHANGED ON CONTROLLER" not in await text_with(pilot, app, "Q1.JBR (robot 1")
        assert "TIMER T=7" in await text_with(pilot, app, "TIMER T=7")


async def test_keep_editing_then_an_edit_is_warned_not_sent_and_the_form_keeps_its_text(tmp_path):
    app = editor_app(tmp_path, {"Q1.JBR": Q1})
    async with app.run_test(size=(80, 24)) as pilot:
        await _live(pilot, app)
        page = await open_editor(pilot, app, "Q1")
        await _at(pilot, page, 3)
        await pilot.press("enter")  # the line's form, opened on TIMER T=0.1
        await pilot.pause(0.2)
        app.screen.query_one("#ask-input").value = "TIMER T=2"
        await _edit_elsewhere(app, "Q1", "TIMER T=0.1", "TIMER T=7")  # meanwhile, someone else
        since = time.time()
        await pilot.press("enter")  # send: the job list is asked first, the MD5 differs
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="the reload offer")
        assert _edits(app, since) == 0
        assert "changed on the controller" in await text_with(pilot, app, "someone else")
        await pilot.press("n")  # keep editing
        await wait_for(pilot, lambda: not isinstance(app.screen, Confirm), what="offer closed")
        await pilot.pause(0.1)
        form = app.screen.query_one("#ask-input")
        assert form.value == "TIMER T=2"  # nothing typed is lost
        assert "was changed on the controller since it was read" in app.screen.query_one(".ask-error").render().plain
        await pilot.press("enter")  # again: warned again, still not sent
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="the reload offered again")
        assert _edits(app, since) == 0
        await pilot.press("y")  # reload now: the form stays open on top of the new listing
        await wait_for(pilot, lambda: listing(app)[1] == "TIMER T=7.0", what="reloaded")
        await settled(pilot, app)
        assert app.screen.query_one("#ask-input").value == "TIMER T=2"
        assert "Read Q1.JBR again" in app.screen.query_one(".ask-error").render().plain
        await pilot.press("enter")  # the line is no longer what the form was opened on: refused
        await settled(pilot, app)
        assert "the line is now 'TIMER T=7.0'" in app.screen.query_one(".ask-error").render().plain
        assert _edits(app, since) == 0 and listing(app)[1] == "TIMER T=7.0"
        await pilot.press("escape")
        # and a plain edit now goes out (the expected MD5 is the reloaded one)
        await pilot.pause(0.1)
        await pilot.press("c")
        await settled(pilot, app)
        assert listing(app)[1] == "//TIMER T=7.0"
        assert app.store.editor.state.ed_status[0] == "ed.st.verified"


async def test_an_edit_right_after_a_change_elsewhere_is_not_sent(tmp_path):
    app = editor_app(tmp_path, {"Q1.JBR": Q1})
    async with app.run_test(size=(80, 24)) as pilot:
        await _live(pilot, app)
        page = await open_editor(pilot, app, "Q1")
        await _edit_elsewhere(app, "Q1", "MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10", "TIMER T=9")  # the poll has not seen it yet
        await _at(pilot, page, 4)
        since = time.time()
        await pilot.press("c")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="the reload offer")
        assert _edits(app, since) == 0
        await pilot.press("n")
        await pilot.pause(0.2)
        assert "CHANGED ON CONTROLLER" in await text_with(pilot, app, "CHANGED ON")
        assert listing(app)[0] == MOVJ  # still the old listing, marked old
        await pilot.press("ctrl+t")  # reload by hand
        await wait_for(pilot, lambda: listing(app)[0] == "TIMER T=9.0", what="reloaded")
        await settled(pilot, app)
        assert "CHANGED ON CONTROLLER" not in await text_with(pilot, app, "Q1.JBR (robot 1")

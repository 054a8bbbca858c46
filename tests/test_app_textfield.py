"""Text fields and STOP, against the real embedded simulator: STOP stays one key press away in a
text field. A space is text in a text field only while nothing moves (no hold, no direct move, no
program); ctrl+c is STOP always, text fields included, and the footer names it. While a text field
has focus letters are text: never jog keys, never page actions."""

from __future__ import annotations

import time

import pytest

from pendant_helpers import LOADED_JOG, bring_up, hold, make_app, received, screen_text, text_with, until, until_live, wait_for
from pendant_tui.jog import JogState
from pendant_tui.widgets.form import FieldInput, FieldRow, ParamForm
from pendant_tui.widgets.table import BigTable, Column, Row
from protocol.models import ToolParameter
from screens.jog import JogPage

TOOL3 = {"toolNum": 3, "tool": {"note": "gripper", "x": 0.0, "y": 0.0, "z": 120.0, "A": 0.0, "B": 0.0, "C": 0.0}}


class FormJogPage(JogPage):
    """A page where jogging works (the Jog page's axis keys and actions) with a form and a table."""

    def compose_page(self):
        yield from super().compose_page()
        yield ParamForm(ToolParameter, fixed={"toolNum": 3})
        yield BigTable([Column("name", "Name", width=8), Column("note", "Note", width=20, flex=True)], id="tbl")



async def open_page(pilot, app) -> FormJogPage:
    await bring_up(pilot, app)
    page = FormJogPage()
    app.push_screen(page)
    await wait_for(pilot, lambda: app.screen is page and len(page.query(FieldRow)) > 0, what="page")
    await pilot.pause(0.1)
    page.query_one(ParamForm).current = TOOL3
    page.query_one(BigTable).rows = [Row(f"GP{i:04d}", (f"GP{i:04d}", f"point {i}")) for i in range(1, 30)]
    await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="page-change latch cleared")
    return page


async def edit_note(pilot, page) -> FieldInput:
    row = next(r for r in page.query(FieldRow) if r.desc.path == "tool.note")
    row.focus()
    await pilot.press("enter")
    editor = row.query_one(FieldInput)
    await wait_for(pilot, lambda: page.app.focused is editor, what="editing the note")
    editor.value = ""
    return editor


async def test_typing_qa_into_a_form_field_on_a_jog_page_moves_nothing(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(120, 50)) as pilot:
        page = await open_page(pilot, app)
        editor = await edit_note(pilot, page)
        t = time.time()
        await hold(pilot, "q", 8)  # held, as a jog key would be
        await hold(pilot, "a", 8)
        await pilot.press("c", "m", "x")  # page actions of the Jog page: frame, teach mode, reset
        await pilot.pause(0.3)
        assert editor.value == "qqqqqqqqaaaaaaaacmx"
        assert app.jog.state is JogState.IDLE and app.jog.starts_sent == 0
        assert not received(app.trace_path, "JOG_OPERATION_MOVE", since=t), "a letter in a text field jogged"
        assert not received(app.trace_path, "COORD_SET", since=t) and app.store.state.coord == 0
        # Out of the field the same keys jog again.
        await pilot.press("escape")
        await wait_for(pilot, lambda: app.text_field() is None, what="edit left")
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="idle")
        t = time.time()
        await hold(pilot, "q", 10)
        assert received(app.trace_path, "JOG_OPERATION_MOVE", since=t)


async def test_a_space_in_a_note_is_text_while_nothing_moves_and_ctrl_c_still_stops(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(120, 50)) as pilot:
        page = await open_page(pilot, app)
        editor = await edit_note(pilot, page)
        t = time.time()
        await pilot.press("a", "space", "b", "space", "space", "c")
        await pilot.pause(0.3)
        assert editor.value == "a b  c"
        # The field consumes the space, so Textual drops the STOP binding: the footer still shows it.
        footer = (await text_with(pilot, app, "space/^c STOP")).splitlines()[-1]
        assert footer.lstrip().startswith("space/^c STOP"), footer
        assert not received(app.trace_path, "JOG_OPERATION_STOP", since=t), "a space typed as text sent a STOP"
        t = time.time()
        await pilot.press("ctrl+c")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), what="ctrl+c is STOP in a text field")
        assert editor.value == "a b  c" and app.focused is editor


async def test_text_typed_in_one_burst_keeps_its_spaces_in_place(tmp_path):
    """A terminal delivers a fast typist's (or a paste's) keys in one read: the space, typed by the
    app while the field still has the letters before it to handle, went to the front."""
    from textual import events

    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(120, 50)) as pilot:
        page = await open_page(pilot, app)
        editor = await edit_note(pilot, page)
        for ch in "part present":
            event = events.Key("space" if ch == " " else ch, ch)
            event.set_sender(app)
            app._driver.send_message(event)  # all at once, as one read of the terminal gives them
        await wait_for(pilot, lambda: len(editor.value) == len("part present"), what="all typed")
        assert editor.value == "part present"
        # and it is on screen while being typed (a focused Input's tall border hid it in one line)
        assert app.focused is editor
        assert await until(pilot, lambda: "part present" in screen_text(app), 2.0), screen_text(app)


async def test_a_space_in_a_numeric_field_is_stop(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(120, 50)) as pilot:
        page = await open_page(pilot, app)
        row = next(r for r in page.query(FieldRow) if r.desc.path == "tool.x")
        row.focus()
        await pilot.press("enter")
        editor = row.query_one(FieldInput)
        await wait_for(pilot, lambda: app.focused is editor, what="editing x")
        assert editor.takes_space is False
        t = time.time()
        await pilot.press("space")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), what="space is STOP")
        assert " " not in editor.value


async def test_a_space_in_a_text_field_is_stop_while_the_robot_moves_home(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(120, 50)) as pilot:
        sim = app.simulator
        page = await open_page(pilot, app)
        sim.call(lambda: sim.sim.robot(1).joints.__setitem__(0, 60.0))  # away from home
        await pilot.pause(0.3)
        editor = await edit_note(pilot, page)
        app.store.go_home()  # a direct move is running (as after a confirmed go-home)
        await wait_for(pilot, lambda: app.store.state.run_status == 2, 3.0, what="homing")
        assert not app.nothing_moves()
        t = time.time()
        await pilot.press("space")
        await wait_for(pilot, lambda: app.store.state.run_status == 0, 3.0, what="stopped")
        assert received(app.trace_path, "JOG_OPERATION_STOP", since=t)
        assert editor.value == "", "the space stopped the robot: it was not typed"
        j = sim.call(lambda: sim.sim.robot(1).joints[0])
        assert 0.0 < j < 60.0


async def test_the_table_filter_is_a_text_field_too(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(120, 50)) as pilot:
        page = await open_page(pilot, app)
        table = page.query_one(BigTable)
        table.focus()
        await pilot.press("slash")
        await wait_for(pilot, lambda: app.text_field() is not None, what="filter line")
        t = time.time()
        await pilot.press("p", "o", "i", "n", "t", "space", "2")
        await pilot.pause(0.3)
        assert app.text_field().value == "point 2"
        footer = (await text_with(pilot, app, "space/^c STOP")).splitlines()[-1]
        assert footer.lstrip().startswith("space/^c STOP"), footer
        assert not received(app.trace_path, "JOG_OPERATION_MOVE", since=t)
        assert not received(app.trace_path, "JOG_OPERATION_STOP", since=t)
        t = time.time()
        await pilot.press("ctrl+c")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), what="ctrl+c")


@pytest.mark.parametrize("language", ["en", "zh"])
async def test_the_footer_names_both_stop_keys_at_80_columns(tmp_path, language):
    from pendant_tui import i18n

    app = make_app(tmp_path)
    try:
        async with app.run_test(size=(80, 24)) as pilot:
            await until_live(pilot, app)
            if language == "zh":
                await pilot.press("ctrl+l")
                await wait_for(pilot, lambda: i18n.language() == "zh", what="Chinese")
            stop = i18n.t("act.stop.short")
            footer = (await text_with(pilot, app, f"space/^c {stop}")).splitlines()[-1]
            assert footer.lstrip().startswith(f"space/^c {stop}"), footer
    finally:
        i18n.set_language("en")

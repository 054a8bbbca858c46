"""An alarm reaches the screen at once: the alarm line (every page) and the status bar are painted
when the alarm arrives, not at the next paint tick, and the toast follows. Speed is measured in
bench/bench_alarm_paint.py; these tests pin the behaviour."""

from __future__ import annotations

import time

import pytest

import pendant_tui.app as app_module
from pendant_helpers import make_app, screen_text, text_with, until_live, wait_for
from pendant_tui import i18n


def alarm_line(app) -> str:
    return next((x.strip() for x in screen_text(app).splitlines() if "⚠ Alarm" in x or "⚠ 报警" in x), "")


@pytest.mark.parametrize("page", ["jog", "messages", "status"])
async def test_an_alarm_does_not_wait_for_the_paint_tick(tmp_path, monkeypatch, page):
    app = make_app(tmp_path, start_page=page)
    async with app.run_test(size=(80, 24), notifications=True) as pilot:
        await until_live(pilot, app)
        # "Speed 10%" also matches the stale "Speed 10%?" painted before live: wait for the live bar
        await text_with(pilot, app, "No alarms")
        assert alarm_line(app) == "" and "No alarms" in screen_text(app)
        # From now on a state change waits 5 s for its paint (a paint tick far away)...
        monkeypatch.setattr(app_module, "PAINT_HZ", 0.2)
        if app._paint_handle is not None:  # a paint already due (the Status page polls) goes to the new tick
            app._paint_handle.cancel()
            app._paint_handle = None
        app._last_paint = time.monotonic()
        sim = app.simulator
        sim.call(sim.sim.set_speed, 1, 37)
        await wait_for(pilot, lambda: app.store.state.speed == 37, what="speed pushed")
        await pilot.pause(0.3)
        assert "Speed 37%" not in screen_text(app)  # ...as this one does
        # ...but an alarm is painted when it arrives, and with it what was waiting
        sim.call(sim.sim.fault, "alarm", "Collision on axis 3 (test)")
        await wait_for(pilot, lambda: "Collision on axis 3 (test)" in alarm_line(app), timeout=1.5, what="alarm line")
        assert alarm_line(app).startswith("⚠ Alarm 3001: Collision on axis 3 (test)")
        # the bar's items (what was waiting among them) move to its third line a frame later:
        # long before the 5 s paint tick
        await wait_for(pilot, lambda: "1 alarm(s)" in screen_text(app) and "Speed 37%" in screen_text(app),
                       timeout=0.5, what="the bar's items with the alarm")
        # the toast comes after that paint, not instead of it
        await wait_for(pilot, lambda: any("Collision on axis 3" in n.message for n in app._notifications),
                       timeout=1.5, what="toast")


async def test_alarm_line_shows_the_newest_counts_the_rest_and_goes_with_a_reset(tmp_path):
    app = make_app(tmp_path, start_page="status")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        sim = app.simulator
        sim.call(sim.sim.fault, "alarm", "first alarm")
        sim.call(sim.sim.message, "warning", 2102, "a warning is no alarm")
        sim.call(sim.sim.fault, "alarm", "second alarm")
        await wait_for(pilot, lambda: "second alarm" in alarm_line(app), what="newest alarm")
        assert alarm_line(app) == "⚠ Alarm 3001: second alarm  (+1 more)"
        await pilot.press("f2")  # every page has it
        await wait_for(pilot, lambda: "second alarm" in alarm_line(app), what="on the jog page")
        await pilot.press("ctrl+l")
        try:
            await wait_for(pilot, lambda: alarm_line(app) == "⚠ 报警 3001: second alarm  （另有 1 条）", what="Chinese")
        finally:
            if i18n.language() != "en":
                await pilot.press("ctrl+l")  # the language is process-wide
        await pilot.press("f1", "x")  # fault reset on the Status page
        await wait_for(pilot, lambda: not app.store.state.alarms, what="reset")
        await wait_for(pilot, lambda: alarm_line(app) == "" and "No alarms" in screen_text(app), what="line gone")


@pytest.mark.parametrize("page", ["status", "jog"])
async def test_the_alarm_line_covers_nothing_of_the_page(tmp_path, page):
    """The alarm takes the status bar's second line and that line moves to a third a frame later
    (so the alarm does not wait for the page to move): once shown, nothing of the bar or the page
    is hidden, and with the reset the bar and the page move back up."""
    app = make_app(tmp_path, start_page=page)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await text_with(pilot, app, "No alarms")
        await pilot.pause(0.3)
        before = screen_text(app).splitlines()
        second_line, first_body_row = before[1], before[2]
        assert "Program" in second_line and "Speed" in second_line
        assert first_body_row.strip() and "⚠" not in first_body_row
        sim = app.simulator
        sim.call(sim.sim.fault, "alarm", "covers nothing (test)")
        await wait_for(pilot, lambda: "covers nothing (test)" in alarm_line(app), what="alarm line")
        await wait_for(pilot, lambda: screen_text(app).splitlines()[3] == first_body_row, what="the page moved down a row")
        rows = screen_text(app).splitlines()
        assert "covers nothing (test)" in rows[1]
        assert "Program" in rows[2] and "Speed" in rows[2] and "1 alarm(s)" in rows[2]
        await pilot.press("x")  # fault reset (the Status and Jog pages both have it)
        await wait_for(pilot, lambda: alarm_line(app) == "", what="line gone")
        await wait_for(pilot, lambda: screen_text(app).splitlines()[2] == first_body_row, what="the page moved back up")
        assert "Program" in screen_text(app).splitlines()[1]


@pytest.mark.parametrize("page", ["status", "messages"])
async def test_an_alarm_is_painted_without_a_layout_pass(tmp_path, page):
    """The frame that first shows an alarm follows no layout pass (the full reflow of the page a
    layout costs is what made the first alarm after a reset the slowest); the page's move down a
    row, which needs one, comes in a later frame."""
    from textual.screen import Screen

    app = make_app(tmp_path, start_page=page)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await text_with(pilot, app, "No alarms")
        await pilot.pause(0.3)
        events: list[tuple[str, bool]] = []

        def shown() -> bool:  # what the compositor paints now, from the layout it has now
            return "layout test alarm" in screen_text(app)

        real_layout, real_display = Screen._refresh_layout, app._display

        def layout(screen, *args, **kw):
            events.append(("layout", shown()))
            return real_layout(screen, *args, **kw)

        def display(screen, renderable):
            events.append(("frame", shown()))
            return real_display(screen, renderable)

        Screen._refresh_layout = layout
        app._display = display
        try:
            sim = app.simulator
            sim.call(sim.sim.fault, "alarm", "layout test alarm")
            await wait_for(pilot, lambda: "layout test alarm" in alarm_line(app), what="alarm line")
            await wait_for(pilot, lambda: ("layout", True) in events, what="the page's move (a layout)")
        finally:
            Screen._refresh_layout = real_layout
            del app._display
        first = next(i for i, (kind, on) in enumerate(events) if kind == "frame" and on)
        since_last_frame = [kind for kind, _ in reversed(events[:first])]
        since_last_frame = since_last_frame[: since_last_frame.index("frame")] if "frame" in since_last_frame else since_last_frame
        assert "layout" not in since_last_frame, events
        assert any(kind == "layout" for kind, _ in events[first + 1:]), events

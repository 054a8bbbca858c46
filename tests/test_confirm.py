"""The kit's confirmation modal (pendant_tui/widgets/confirm.py): y confirms, anything else
cancels, and a key already auto-repeating when it opened is never an answer."""

from __future__ import annotations

import asyncio
import time

from textual.app import App

from pendant_tui.widgets.confirm import Confirm


class ConfirmApp(App):
    def __init__(self) -> None:
        super().__init__()
        self.answers: list[bool] = []

    def ask(self, **kw) -> Confirm:
        modal = Confirm("Overwrite G003 with the current position?", **kw)
        self.push_screen(modal, self.answers.append)
        return modal


async def test_y_confirms_and_any_other_key_cancels():
    app = ConfirmApp()
    async with app.run_test() as pilot:
        app.ask()
        await pilot.pause()
        assert "Overwrite G003" in str(app.screen.query_one("Static").render())
        await pilot.press("y")
        app.ask()
        await pilot.pause()
        await pilot.press("n")
        app.ask()
        await pilot.pause()
        await pilot.press("enter")
        await pilot.pause()
        assert app.answers == [True, False, False]


async def test_a_held_y_never_confirms_until_it_has_been_quiet():
    app = ConfirmApp()
    async with app.run_test() as pilot:
        # The operator was holding y (the J6+ jog key) when the question came up.
        modal = app.ask(held=("y", time.monotonic()), quiet=0.4)
        await pilot.pause()
        for _ in range(8):  # its auto-repeat, ~30 Hz
            await pilot.press("y")
            await asyncio.sleep(0.03)
        assert app.answers == [] and modal.ignored == 8
        assert "still held" in str(modal.query_one("Static").render())
        await asyncio.sleep(0.5)  # released; a fresh press is an answer
        await pilot.press("y")
        await pilot.pause()
        assert app.answers == [True]


async def test_another_held_key_is_ignored_but_a_new_key_answers():
    app = ConfirmApp()
    async with app.run_test() as pilot:
        modal = app.ask(held=("h", time.monotonic()), quiet=0.4)
        await pilot.pause()
        await pilot.press("h")
        await pilot.press("h")
        assert app.answers == [] and modal.ignored == 2
        await pilot.press("y")  # only the last pressed key repeats: a y now is a new press
        await pilot.pause()
        assert app.answers == [True]


async def test_a_held_key_that_stops_repeating_then_pressed_again_cancels():
    app = ConfirmApp()
    async with app.run_test() as pilot:
        app.ask(held=("q", time.monotonic()), quiet=0.3)
        await pilot.pause()
        await asyncio.sleep(0.35)
        await pilot.press("q")
        await pilot.pause()
        assert app.answers == [False]

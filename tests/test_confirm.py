"""The kit's confirmation modal (pendant_tui/widgets/confirm.py): y confirms, anything else
cancels, space STOPs and cancels, a key already auto-repeating when it opened is never an answer
(the app's key_fresh), and app.confirm logs what was confirmed or cancelled."""

from __future__ import annotations

import asyncio
import time
import weakref

from textual import events
from textual.app import App
from textual.binding import Binding

from pendant_helpers import make_app, received, until_live, wait_for
from pendant_tui.jog import JogTiming, RepeatFilter
from pendant_tui.widgets.confirm import Confirm

TIMING = JogTiming(initial_window=0.5, repeat_timeout=0.2)


class ConfirmApp(App):
    """A bare app that knows each key's freshness the way PendantApp does (one RepeatFilter fed
    every key event before anything handles it)."""

    BINDINGS = [Binding("space", "stop", "STOP", priority=True)]

    def __init__(self) -> None:
        super().__init__()
        self.answers: list[bool] = []
        self.stops = 0
        self._repeats = RepeatFilter(TIMING)
        self._fresh: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

    async def on_event(self, event: events.Event) -> None:
        if isinstance(event, events.Key) and not event.is_forwarded:
            self._fresh[event] = self._repeats.feed(event.key, event.time)
        await super().on_event(event)

    def key_fresh(self, event: events.Key) -> bool:
        return self._fresh.get(event, True)

    def action_stop(self) -> None:
        self.stops += 1
        if isinstance(self.screen, Confirm):
            self.screen.cancel("stop")

    def ask(self) -> Confirm:
        modal = Confirm("Overwrite G003 with the current position?")
        self.push_screen(modal, self.answers.append)
        return modal


def key(app, name: str, at: float) -> None:
    """A key event read by the terminal at ``at`` (monotonic), as a held key delivers them."""
    ev = events.Key(name, name)
    ev.time = at
    app.post_message(ev)


async def test_y_confirms_and_any_other_key_cancels():
    app = ConfirmApp()
    async with app.run_test() as pilot:
        app.ask()
        await pilot.pause()
        text = str(app.screen.query_one("Static").render())
        assert "Overwrite G003" in text and "y = yes" in text and "space = STOP" in text
        await pilot.press("y")
        for k in ("n", "enter", "escape", "Y"):
            app.ask()
            await pilot.pause()
            await pilot.press(k)
        await pilot.pause()
        assert app.answers == [True, False, False, False, False]


async def test_space_stops_and_cancels():
    app = ConfirmApp()
    async with app.run_test() as pilot:
        modal = app.ask()
        await pilot.pause()
        await pilot.press("space")
        await pilot.pause()
        assert app.stops == 1 and app.answers == [False] and modal.answered_by == "stop"


async def test_a_held_y_never_confirms_until_it_was_released():
    app = ConfirmApp()
    async with app.run_test() as pilot:
        # The operator was holding y (the J6+ jog key) when the question came up.
        t0 = time.monotonic()
        key(app, "y", t0)
        await pilot.pause()
        modal = app.ask()
        await pilot.pause()
        await asyncio.sleep(max(0.0, t0 + 0.4 - time.monotonic()))  # no event from the future
        for i in range(8):  # its auto-repeat, ~30 Hz, after the initial delay
            key(app, "y", t0 + 0.4 + 0.03 * i)
        await pilot.pause(0.1)
        assert app.answers == [] and modal.ignored == 8
        assert "still held" in str(modal.query_one("Static").render())
        await asyncio.sleep(0.4)  # released; a fresh press is an answer
        await pilot.press("y")
        await pilot.pause()
        assert app.answers == [True]


async def test_another_held_key_is_ignored_but_a_new_key_answers():
    app = ConfirmApp()
    async with app.run_test() as pilot:
        t0 = time.monotonic()
        key(app, "h", t0)
        await pilot.pause()
        modal = app.ask()
        await pilot.pause()
        await asyncio.sleep(max(0.0, t0 + 0.4 - time.monotonic()))
        key(app, "h", t0 + 0.4)
        key(app, "h", t0 + 0.43)
        await pilot.pause(0.1)
        assert app.answers == [] and modal.ignored == 2
        await pilot.press("y")  # only the last pressed key repeats: a y now is a new press
        await pilot.pause()
        assert app.answers == [True]


async def test_app_confirm_logs_what_was_confirmed_or_cancelled_and_stop_cancels(tmp_path):
    app = make_app(tmp_path, start_page="status")
    done: list[str] = []
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        app.confirm("Overwrite GP0003 with the current position?", lambda: done.append("yes"),
                    on_no=lambda: done.append("no"), log="overwrite GP0003")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await pilot.press("y")
        await wait_for(pilot, lambda: done == ["yes"], what="confirmed")
        app.confirm("Clear GP0004?", lambda: done.append("yes"), on_no=lambda: done.append("no"))
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await pilot.press("x")
        await wait_for(pilot, lambda: done == ["yes", "no"], what="cancelled")
        t = time.time()
        app.confirm("Clear GP0005?", lambda: done.append("yes"))
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await pilot.press("space")
        await wait_for(pilot, lambda: not isinstance(app.screen, Confirm), what="STOP cancels")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), what="STOP sent")
        assert done == ["yes", "no"]
        logged = [e.text for e in app.message_log.entries if e.source == "pendant"]
        assert logged[-3:] == ["Confirmed: overwrite GP0003", "Cancelled: Clear GP0004?", "Cancelled by STOP: Clear GP0005?"]

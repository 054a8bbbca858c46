"""The one confirmation for dangerous actions (overwrite a point, leave teach mode, delete a job...).

``Confirm(question)`` names what will happen; ``y`` confirms, any other key cancels. It is
dismissed with True/False. A key that was already auto-repeating when it opened (a held J6+
``y``, or any held jog key) is ignored until it has been quiet: a repeat is never an answer.

Repeat detection works without key-release events: the app passes the last key it saw before
opening (``held=(key, time)``); while events of that same key keep arriving less than ``quiet``
seconds apart they are taken as the same hold and ignored. ``quiet`` must exceed the terminal's
initial repeat delay (up to 1 s), since the first repeat comes only after it.
"""

from __future__ import annotations

import time

from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.screen import ModalScreen
from textual.widgets import Static

from ..i18n import t

#: Longer than any initial repeat delay a terminal uses (X11: 660 ms; calibration accepts up to 1 s).
DEFAULT_QUIET = 1.1


class Confirm(ModalScreen[bool]):
    DEFAULT_CSS = """
    Confirm { align: center middle; }
    Confirm > Static { width: 72; max-width: 95%; height: auto; padding: 1 2; border: heavy $warning; background: $surface; }
    """

    def __init__(self, question: str, *, held: tuple[str, float] | None = None, quiet: float = DEFAULT_QUIET) -> None:
        super().__init__()
        self.question = question
        self.quiet = quiet
        self._held_key, self._held_at = held if held else (None, 0.0)
        self.ignored = 0  # repeats of a held key that were not taken as an answer

    def compose(self) -> ComposeResult:
        yield Static(self._text())

    def _text(self) -> Text:
        text = Text(self.question, style="bold")
        text.append("\n\n")
        text.append(t("confirm.keys"))
        if self.ignored:
            text.append("\n")
            text.append(t("confirm.held"), style="yellow")
        return text

    def on_key(self, event: events.Key) -> None:
        event.stop()
        event.prevent_default()
        now = event.time if getattr(event, "time", None) else time.monotonic()
        if event.key == self._held_key and now - self._held_at < self.quiet:
            # Same key, still coming faster than a person presses: the hold that was on before.
            self._held_at = now
            self.ignored += 1
            self.query_one(Static).update(self._text())
            return
        self.dismiss(event.key == "y")

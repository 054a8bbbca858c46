"""The one confirmation for dangerous actions (overwrite a point, leave teach mode, go home...).

``Confirm(question)`` names what will happen; ``y`` confirms, any other key cancels; space is
STOP (the app's priority binding: it stops all motion and cancels, ``cancel("stop")``). It is
dismissed with True/False. Pages do not push it themselves: ``app.confirm(question, on_yes,
on_no=None, log=...)`` does, and logs what was confirmed or cancelled in the message log.

A key that was already auto-repeating when it opened (a held J6+ ``y``, the key that opened it)
is never an answer. The app knows each key event's freshness (``app.key_fresh(event)``: its
``RepeatFilter`` sees every key, including the ones before the modal opened); the modal asks it.
An app without ``key_fresh`` (a bare Textual app) takes every key as fresh.
"""

from __future__ import annotations

from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.screen import ModalScreen
from textual.widgets import Static

from ..i18n import t


class Confirm(ModalScreen[bool]):
    DEFAULT_CSS = """
    Confirm { align: center middle; }
    Confirm > Static { width: 72; max-width: 95%; height: auto; padding: 1 2; border: heavy $warning; background: $surface; }
    """

    def __init__(self, question: str) -> None:
        super().__init__()
        self.question = question
        self.ignored = 0  # auto-repeats of a held key that were not taken as an answer
        self.answer: bool | None = None
        self.answered_by = ""  # the key that answered, or "stop"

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
        fresh = getattr(self.app, "key_fresh", None)
        if fresh is not None and not fresh(event):
            # A key that was already held (its auto-repeat): no answer, and say why nothing happens.
            self.ignored += 1
            self.query_one(Static).update(self._text())
            return
        self._answer(event.key == "y", event.key)

    def cancel(self, by: str = "stop") -> None:
        """Cancel from outside (STOP)."""
        self._answer(False, by)

    def _answer(self, yes: bool, by: str) -> None:
        if self.answer is not None:
            return  # one answer only (a key and STOP in the same frame)
        self.answer, self.answered_by = yes, by
        self.dismiss(yes)

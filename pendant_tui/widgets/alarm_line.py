"""The alarm line: the newest current alarm in words, on every page, under the status bar.

"Current" is what the store keeps in ``state.alarms``: the errors since the last fault reset.
The line is always mounted (hidden while there is no alarm) and updated in place, so an alarm is
painted in the frame after it arrives; a toast, mounted per message, appears frames later.

The line floats on a layer of its own over the row under the status bar, and an empty
``AlarmRoom`` in the page's flow makes room for it: a first alarm shows the line at once (only its
own row is repainted) and opens the room a frame later (every row below moves down, a full layout
and repaint of 15-40 ms here), so the alarm does not wait for the page to move.
"""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static

from .. import i18n
from ..glyphs import g
from ..i18n import t
from ..state import StoreState


class AlarmRoom(Static):
    """The alarm line's row in the page's flow (the line itself floats over it)."""

    DEFAULT_CSS = """
    AlarmRoom { height: 1; width: 1fr; display: none; }
    AlarmRoom.-alarm { display: block; }
    """


class AlarmLine(Static):
    #: the status bar's two rows above it (StatusBar: always two lines)
    DEFAULT_CSS = """
    AlarmLine { layer: alarm; dock: top; offset-y: 2; height: 1; width: 1fr; padding: 0 1; visibility: hidden;
                background: $error 35%; color: $text; }
    AlarmLine.-alarm { visibility: visible; }
    """

    def __init__(self, **kw) -> None:
        super().__init__("", **kw)
        self._sig: tuple | None = None

    _room_w: "AlarmRoom | None" = None

    def _room(self) -> "AlarmRoom | None":
        """The page's room for this line (found once: a DOM query cost 1-3 ms an alarm)."""
        if self._room_w is None and self.is_attached:
            try:
                self._room_w = self.parent.get_child_by_id("alarm-room", AlarmRoom)
            except Exception:  # not a page with a room (nothing to open)
                return None
        return self._room_w

    def show_state(self, s: StoreState) -> None:
        newest = s.alarms[-1] if s.alarms else None
        sig = (id(newest), len(s.alarms), s.stale, i18n.language())
        if sig == self._sig:
            return
        shown_before = self.has_class("-alarm")
        self._sig = sig
        self.set_class(newest is not None, "-alarm")
        room = self._room()
        if newest is None:
            self.update("")
            if room is not None:
                room.remove_class("-alarm")
            return
        if room is not None and not room.has_class("-alarm"):
            self.call_after_refresh(room.add_class, "-alarm")
        out = Text(no_wrap=True, overflow="ellipsis")
        code = "" if newest.code is None else f" {newest.code}"
        out.append(f"{g('alarm')} {t('alarm.line.title')}{code}", "bold")
        out.append(": " + (newest.text or newest.source).replace("\n", " "), "bold" if not s.stale else "italic")
        if len(s.alarms) > 1:
            out.append("  " + t("alarm.line.more", n=len(s.alarms) - 1), "dim")
        # One line: a layout pass only when the line appears (an alarm must paint at once)
        self.update(out, layout=not shown_before)


STRINGS: dict[str, tuple[str, str]] = {
    "alarm.line.title": ("Alarm", "报警"),
    "alarm.line.more": ("(+{n} more)", "（另有 {n} 条）"),
}
for _k, _v in STRINGS.items():
    i18n.STRINGS.setdefault(_k, _v)

"""The alarm line: the newest current alarm in words, on every page, under the status bar.

"Current" is what the store keeps in ``state.alarms``: the errors since the last fault reset.
The line is always mounted (hidden while there is no alarm) and updated in place, so an alarm is
painted in the frame after it arrives; a toast, mounted per message, appears frames later.
"""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static

from .. import i18n
from ..glyphs import g
from ..i18n import t
from ..state import StoreState


class AlarmLine(Static):
    DEFAULT_CSS = """
    AlarmLine { height: 1; width: 1fr; padding: 0 1; display: none; background: $error 35%; color: $text; }
    AlarmLine.-alarm { display: block; }
    """

    def __init__(self, **kw) -> None:
        super().__init__("", **kw)
        self._sig: tuple | None = None

    def show_state(self, s: StoreState) -> None:
        newest = s.alarms[-1] if s.alarms else None
        sig = (id(newest), len(s.alarms), s.stale, i18n.language())
        if sig == self._sig:
            return
        self._sig = sig
        self.set_class(newest is not None, "-alarm")
        if newest is None:
            self.update("")
            return
        out = Text(no_wrap=True, overflow="ellipsis")
        code = "" if newest.code is None else f" {newest.code}"
        out.append(f"{g('alarm')} {t('alarm.line.title')}{code}", "bold")
        out.append(": " + (newest.text or newest.source).replace("\n", " "), "bold" if not s.stale else "italic")
        if len(s.alarms) > 1:
            out.append("  " + t("alarm.line.more", n=len(s.alarms) - 1), "dim")
        self.update(out)


STRINGS: dict[str, tuple[str, str]] = {
    "alarm.line.title": ("Alarm", "报警"),
    "alarm.line.more": ("(+{n} more)", "（另有 {n} 条）"),
}
for _k, _v in STRINGS.items():
    i18n.STRINGS.setdefault(_k, _v)

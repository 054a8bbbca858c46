"""The status bar shown on every page, and the connection banner under it.

Both render from ``store.state`` and are updated in place (``update``) by the page when the
store reports a change; they never recompose. Values are words, with colour as a help only;
when the state is stale every value carries a "?" and the connection item says so.
"""

from __future__ import annotations

import time

from rich.cells import cell_len
from rich.text import Text
from textual.app import ComposeResult
from textual.geometry import Region
from textual.widget import Widget
from textual.widgets import Static

from ..glyphs import g
from ..i18n import stale_mark, t, value_name
from ..state import INCH_STEP_TEXT, Conn, StoreState

SERVO_STYLE = {0: "bold", 1: "bold yellow", 2: "bold white on red", 3: "bold green"}
MODE_STYLE = {0: "bold cyan", 1: "bold magenta", 2: "bold yellow"}
CONN_STYLE = {
    Conn.CONNECTED: "bold green",
    Conn.SYNCING: "bold yellow",
    Conn.CONNECTING: "bold yellow",
    Conn.LOST: "bold white on red",
    Conn.CLOSED: "bold white on red",
}
CONN_MARK = {Conn.CONNECTED: "conn.connected", Conn.SYNCING: "conn.syncing", Conn.CONNECTING: "conn.connecting", Conn.LOST: "conn.lost", Conn.CLOSED: "conn.lost"}


def speed_text(speed: int | None) -> str:
    if speed is None:
        return t("sb.unknown")
    if speed > 100:
        return t("speed.inch", step=INCH_STEP_TEXT.get(speed, str(speed)))
    return f"{speed}%"


def target_text(s: StoreState) -> str:
    return t("conn.simulator") if s.target == "simulator" else s.target


def generation_text(verdict) -> str:
    """What a controller that does not speak RTL-22.07 is, in words (``protocol.generation.Verdict``)."""
    if verdict.generation == "24.03":
        return t("gen.24.03", version=verdict.version_text)
    key = "gen.version" if verdict.reason == "version" else f"gen.{verdict.reason}"
    return t(key, version=verdict.version_text, named=verdict.named or "?")


def conn_text(s: StoreState) -> str:
    key = {
        Conn.CONNECTED: "conn.connected",
        Conn.SYNCING: "conn.syncing",
        Conn.CONNECTING: "conn.connecting",
        Conn.LOST: "conn.lost",
        Conn.CLOSED: "conn.closed",
    }[s.conn]
    if s.wrong_generation is not None:
        key = "conn.generation"
    elif s.conn is Conn.LOST and s.synced_at is None:
        key = "conn.none"
    elif s.no_answer:
        key = "conn.no_answer"
    return t(key)


def _cells(text: Text, console) -> list[tuple[str, object]]:
    """(character, style) per terminal cell; the second cell of a wide character is ("", style)."""
    out: list[tuple[str, object]] = []
    base = console.get_style(text.style) if text.style else None  # Text.render leaves it out
    for seg in text.render(console):
        style = base + seg.style if base is not None and seg.style is not None else (seg.style or base)
        for ch in seg.text:
            if ch == "\n":
                continue
            out.append((ch, style))
            if cell_len(ch) == 2:
                out.append(("", style))
    return out


def changed_span(old: list, new: list, width: int) -> tuple[int, int] | None:
    """The cells [x0, x1) that differ between two lines of ``width`` cells (None: none differ).

    Never splits a wide character (its two cells go together)."""
    blank = (" ", None)
    a = old[:width] + [blank] * (width - len(old))
    b = new[:width] + [blank] * (width - len(new))
    x0 = 0
    while x0 < width and a[x0] == b[x0]:
        x0 += 1
    if x0 == width:
        return None
    x1 = width
    while x1 > x0 and a[x1 - 1] == b[x1 - 1]:
        x1 -= 1
    while x0 > 0 and (a[x0][0] == "" or b[x0][0] == ""):
        x0 -= 1  # the second half of a wide character: take its first half too
    while x1 < width and (a[x1][0] == "" or b[x1][0] == ""):
        x1 += 1
    return x0, x1


class _BarLine(Static):
    """One line of the bar. ``show`` repaints only the cells that changed: while a job runs the
    program item changes at every job line, and a whole line is ~700 bytes of escape codes."""

    _only: Region | None = None

    def __init__(self, **kw) -> None:
        super().__init__("", **kw)
        self._cells: list | None = None

    def show(self, text: Text) -> None:
        width = self.size.width
        cells = _cells(text, self.app.console)
        span = None
        if self._cells is not None and width and len(cells) <= width and len(self._cells) <= width:
            span = changed_span(self._cells, cells, width)
            if span is None:
                return
        self._cells = cells
        self._only = Region(span[0], 0, span[1] - span[0], 1) if span else None
        try:
            self.update(text, layout=False)  # one line, always: no layout pass for a new value
        finally:
            self._only = None

    def refresh(self, *regions: Region, repaint: bool = True, layout: bool = False, recompose: bool = False):
        if self._only is not None and not regions and not layout and not recompose:
            regions = (self._only,)  # what update() repaints: only the changed cells
        return super().refresh(*regions, repaint=repaint, layout=layout, recompose=recompose)

    def on_resize(self) -> None:
        self._cells = None  # the next show repaints the whole line


def alarm_text(s: StoreState) -> Text | None:
    """The newest current alarm in words, with how many more there are (None: no alarm).

    "Current" is what the store keeps in ``state.alarms``: the errors since the last fault reset."""
    newest = s.alarms[-1] if s.alarms else None
    if newest is None:
        return None
    out = Text(no_wrap=True, overflow="ellipsis")
    code = "" if newest.code is None else f" {newest.code}"
    out.append(f"{g('alarm')} {t('alarm.line.title')}{code}", "bold")
    out.append(": " + (newest.text or newest.source).replace("\n", " "), "bold" if not s.stale else "italic")
    if len(s.alarms) > 1:
        out.append("  " + t("alarm.line.more", n=len(s.alarms) - 1), "dim")
    return out


class StatusBar(Widget):
    """Two lines: link, robot, mode, servo, deadman / program, speed, frame, tool, user, alarms;
    with a current alarm, three: the alarm in words takes the second line and the second line
    moves to the third.

    Each line is its own widget, repainted only where its cells changed: while a job runs the
    program item changes at every line of the job and nothing else does (repainting both lines
    cost ~1.4 KiB a frame, most of the terminal output of a page showing a running job).

    An alarm is painted in the frame after it arrives, with no layout pass: it only changes the
    text and background of a line that is always there. The third line, which moves the page
    down a row (a layout and full repaint, 15-40 ms here), opens a frame later, so the alarm does
    not wait for the page to move; for that one frame the second line's items are not shown."""

    DEFAULT_CSS = """
    StatusBar { height: auto; width: 1fr; background: $panel; color: $text; }
    StatusBar > .sb-line { height: 1; width: 1fr; background: transparent; padding: 0 1; }
    StatusBar > .sb-line.-alarm { background: $error 35%; }
    StatusBar > #sb-moved { display: none; }
    """

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        self._last: list[tuple[str, list] | None] = [None, None, None]
        self._line_w: list[_BarLine] | None = None
        self._alarm = False  # an alarm holds the second line

    def compose(self) -> ComposeResult:
        yield _BarLine(classes="sb-line")
        yield _BarLine(classes="sb-line", id="sb-slot")  # the second line, or the alarm
        yield _BarLine(classes="sb-line", id="sb-moved")  # the second line while an alarm holds it

    def show_state(self, s: StoreState, *, alarm_first: bool = False) -> None:
        """Show ``s``. ``alarm_first``: an alarm that arrives now is painted alone first, and the
        second line's move to the third (which moves the page) follows a frame later."""
        if not self._line_w:  # once composed: a query a paint cost ~1 ms
            self._line_w = list(self.query(".sb-line").results(_BarLine))
            if len(self._line_w) < 3:
                self._line_w = None
                return
        l1, l2 = self.fit_lines(s, self.size.width or 80)
        alarm = alarm_text(s)
        slot, moved = self._line_w[1], self._line_w[2]
        if alarm is not None and not self._alarm:
            self._alarm = True
            slot.add_class("-alarm")
            if alarm_first:
                self.call_after_refresh(self._open_moved)
            else:
                moved.display = True
        elif alarm is None and self._alarm:
            self._alarm = False
            slot.remove_class("-alarm")
            moved.display = False
        for i, text in enumerate((l1, alarm or l2, l2)):
            key = (text.plain, list(text.spans))
            if key != self._last[i]:
                self._last[i] = key
                self._line_w[i].show(text)

    def _open_moved(self) -> None:
        if self._alarm and self._line_w:
            self._line_w[2].display = True

    def on_resize(self) -> None:
        app = self.app
        store = getattr(app, "store", None)
        if store is not None:
            self.show_state(store.state)

    @staticmethod
    def fit_lines(s: StoreState, width: int = 80) -> tuple[Text, Text]:
        """The two lines of items, fitted to the width: full labels first, then shorter ones."""
        room = max(20, width - 2)
        for level in range(4):
            l1, l2 = StatusBar._lines(s, level, width)
            if max(l1.cell_len, l2.cell_len) <= room:
                break
        for line in (l1, l2):
            line.no_wrap, line.overflow = True, "ellipsis"
        return l1, l2

    @staticmethod
    def render_state(s: StoreState, width: int = 80) -> Text:
        """Both lines as one text (what the bar shows)."""
        l1, l2 = StatusBar.fit_lines(s, width)
        out = Text(no_wrap=True, overflow="ellipsis")
        out.append_text(l1)
        out.append("\n")
        out.append_text(l2)
        return out

    @staticmethod
    def _lines(s: StoreState, level: int, width: int) -> tuple[Text, Text]:
        stale = s.stale
        vstyle = (lambda st: "dim italic") if stale else (lambda st: st)
        sep = f"  {g('sep')}  " if width >= 110 else ("  " if level < 2 else " ")
        unknown = t("sb.unknown")

        def item(line: Text, label: str, value: str, style: str = "bold") -> None:
            if line.plain:
                line.append(sep, "dim")
            if label:
                line.append(label + " ", "dim" if not stale else "dim italic")
            line.append(stale_mark(value, stale), vstyle(style))

        l1 = Text(no_wrap=True, overflow="ellipsis")
        conn_style = CONN_STYLE[s.conn]
        l1.append(f"{g(CONN_MARK[s.conn])} {conn_text(s)} ", conn_style)
        name = target_text(s)
        target = name if level < 3 or len(name) <= 12 else name[:11] + g("ellipsis")
        l1.append(target, "bold" if not stale else "dim")
        if stale:
            l1.append(f" ({t('conn.stale')})", "bold red")
        n = s.robot_count
        robot = f"{s.robot}/{n}" if n else f"{s.robot}"
        if level == 0:
            item(l1, t("sb.robot"), robot)
            item(l1, t("sb.mode"), value_name("mode", s.mode).upper(), MODE_STYLE.get(s.mode, "bold"))
        else:
            item(l1, "", "R" + robot)
            item(l1, "", value_name("mode", s.mode).upper(), MODE_STYLE.get(s.mode, "bold"))
        item(l1, t("sb.servo"), value_name("servo", s.servo).upper(), SERVO_STYLE.get(s.servo, "bold"))
        item(l1, t("sb.deadman"), value_name("deadman", s.deadman).upper(), "bold green" if s.deadman == 1 else "bold")

        l2 = Text(no_wrap=True, overflow="ellipsis")
        prog = value_name("run", s.run_status)
        if s.run_status == 2 and s.direct_move:  # a direct move the pendant started: no program runs
            prog = t("run." + s.direct_move)
        elif s.job:
            prog += f" {s.job}"
            if s.line is not None:
                prog += f":{s.line}"
        item(l2, t("sb.program"), prog, "bold green" if s.run_status == 2 else ("bold yellow" if s.run_status == 1 else "bold"))
        item(l2, t("sb.speed"), speed_text(s.speed), "bold magenta" if s.inching else "bold")
        item(l2, t("sb.frame") if level == 0 else "", value_name("coord", s.coord).upper(), "bold cyan")
        item(l2, t("sb.tool"), unknown if s.tool is None else str(s.tool))
        item(l2, t("sb.user"), unknown if s.user is None else str(s.user))
        alarms = len(s.alarms) + (1 if s.servo == 2 and not s.alarms else 0)
        l2.append(sep, "dim")
        if alarms:
            l2.append(stale_mark(f"{g('alarm')} {t('sb.alarms', n=alarms)}", stale), "bold white on red")
        elif s.synced_at is None:  # never read: not known, not "none"
            l2.append(t("sb.alarms_unknown"), "dim italic")
        else:
            l2.append(stale_mark(t("sb.no_alarms"), stale), "dim italic" if stale else "dim")
        return l1, l2


class ConnectionBanner(Static):
    """A one-line banner while not live: connecting, syncing, or lost with a countdown."""

    DEFAULT_CSS = """
    ConnectionBanner { height: auto; width: 1fr; padding: 0 1; display: none; }
    ConnectionBanner.-lost { background: $error; color: $text; text-style: bold; display: block; }
    ConnectionBanner.-connecting { background: $warning 40%; color: $text; display: block; }
    """

    retry_key = "ctrl+r"

    def __init__(self, **kw) -> None:
        super().__init__("", **kw)
        self._last = ""

    def show_state(self, s: StoreState) -> None:
        if s.conn is Conn.CONNECTED and not s.stale:
            text, cls = "", ""
        elif s.wrong_generation is not None:
            text = t("conn.banner.generation", what=generation_text(s.wrong_generation), key=self.retry_key)
            cls = "-lost"
        elif s.conn is Conn.LOST or s.conn is Conn.CLOSED:
            secs = max(0, round((s.retry_at or time.monotonic()) - time.monotonic()))
            key = "conn.banner.failed" if s.synced_at is None else "conn.banner.lost"
            text = t(key, detail=s.conn_detail or "?", secs=secs, key=self.retry_key, target=target_text(s))
            cls = "-lost"
        elif s.no_answer:
            secs = max(0, round((s.answer_deadline or time.monotonic()) - time.monotonic()))
            text, cls = t("conn.banner.no_answer", target=target_text(s), secs=secs), "-lost"
        elif s.conn is Conn.CONNECTED and s.silent_since is not None:  # link up, controller silent
            secs = round(time.monotonic() - s.silent_since)
            text, cls = t("conn.banner.silent", target=target_text(s), secs=secs), "-lost"
        elif s.conn is Conn.CONNECTED and s.frozen_since is not None:
            text, cls = t("conn.banner.frozen", target=target_text(s)), "-lost"
        elif s.conn is Conn.SYNCING:
            text, cls = t("conn.banner.syncing", target=target_text(s)), "-connecting"
        else:
            text, cls = t("conn.banner.connecting", target=target_text(s)), "-connecting"
        if text != self._last:
            self._last = text
            self.update(text)
        self.set_class(cls == "-lost", "-lost")
        self.set_class(cls == "-connecting", "-connecting")


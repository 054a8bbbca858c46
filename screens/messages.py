"""Messages page: every controller message and error, with time, kind, code and text.

*Current* = what arrived in this session and was not acknowledged (``a``); *History* = the
whole persistent log, earlier sessions included (``h`` switches). ``f`` cycles the kind filter
(``1``-``5`` pick one directly), ``x`` exports what is shown to a CSV file and says where.
The log itself is ``app.message_log`` (pendant_tui/messagelog.py), filled from the store even
while this page is not shown. The list is virtual (:class:`MessageList`, Textual's Line API): it
renders only the rows on screen, so the history pages through the whole log, however long.
A message that arrives is appended in place (oldest at the top; the cursor follows the newest
row while it is on the last one) and painted in the same frame; the row list is rebuilt only on
a filter, view or acknowledge change.
"""

from __future__ import annotations

from functools import partial

import time
from typing import Iterable

from rich.segment import Segment
from rich.style import Style
from rich.text import Text
from textual import events
from textual.binding import Binding
from textual.css.query import NoMatches
from textual.geometry import Size
from textual.message import Message
from textual.scroll_view import ScrollView
from textual.strip import Strip
from textual.widgets import Static

from pendant_tui import i18n
from pendant_tui.glyphs import g
from pendant_tui.i18n import t
from pendant_tui.messagelog import KINDS, LogEntry, short_path
from screens.base import PendantPage

FILTERS: tuple[str, ...] = ("all", *KINDS)  # "all", "error", "warning", "info", "link"
KIND_STYLE = {"error": "bold red", "warning": "bold yellow", "info": "bold cyan", "link": "bold magenta"}
KIND_MARK = {k: f"kind.{k}" for k in ("error", "warning", "info", "link")}  # glyph names
WIDE = 120


def time_text(epoch: float, wide: bool) -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S" if wide else "%m-%d %H:%M:%S", time.localtime(epoch))


def kind_text(kind: str) -> Text:
    return Text(f"{g(KIND_MARK[kind]) if kind in KIND_MARK else '?'} {t('msgs.kind.' + kind)}", style=KIND_STYLE.get(kind, "bold"))


class MessageList(ScrollView, can_focus=True):
    """The message rows, virtual: only the rows on screen are rendered (Line API), so a list of
    any length costs what one screen of it costs. ``rows`` is the page's filtered entry list;
    ``columns`` the (width, cell) pairs of a row. The cursor is a row index."""

    BINDINGS = [
        Binding("up", "cursor(-1)", show=False),
        Binding("down", "cursor(1)", show=False),
        Binding("pageup", "page(-1)", show=False),
        Binding("pagedown", "page(1)", show=False),
        Binding("home", "jump(0)", show=False),
        Binding("end", "jump(-1)", show=False),
    ]
    COMPONENT_CLASSES = {"message-list--cursor", "message-list--even-row"}
    DEFAULT_CSS = """
    MessageList { background: $surface; overflow-x: hidden; }
    MessageList > .message-list--even-row { background: $surface-lighten-1 50%; }
    MessageList > .message-list--cursor { background: $block-cursor-blurred-background; color: $block-cursor-blurred-foreground; }
    MessageList:focus > .message-list--cursor { background: $block-cursor-background; color: $block-cursor-foreground; text-style: $block-cursor-text-style; }
    """

    class Highlighted(Message):
        def __init__(self, entry: LogEntry | None) -> None:
            super().__init__()
            self.entry = entry

    def __init__(self, row_cells, **kw) -> None:
        super().__init__(**kw)
        self.rows: list[LogEntry] = []
        self.cursor = -1
        self._row_cells = row_cells  # entry -> list of (width, Text) cells
        self._cache: dict[tuple, Strip] = {}

    def set_rows(self, rows: list[LogEntry]) -> None:
        """A new row list (filter, view, width): the cursor goes to the newest row."""
        self.rows = rows
        self._cache.clear()
        self.virtual_size = Size(0, len(rows))
        self._move(len(rows) - 1)
        self.refresh()

    def append(self, entry: LogEntry) -> None:
        """One new row at the end; followed when the cursor was on the last row."""
        follow = self.cursor >= len(self.rows) - 1
        self.rows.append(entry)
        self.virtual_size = Size(0, len(self.rows))
        if follow:
            self._move(len(self.rows) - 1)
        self.refresh()

    def restyle(self) -> None:
        """Cells changed (width, language): render the rows again."""
        self._cache.clear()
        self.refresh()

    @property
    def highlighted(self) -> LogEntry | None:
        return self.rows[self.cursor] if 0 <= self.cursor < len(self.rows) else None

    def _move(self, row: int) -> None:
        row = max(0, min(row, len(self.rows) - 1)) if self.rows else -1
        changed = row != self.cursor
        self.cursor = row
        height = self.scrollable_content_region.height or self.size.height or 1
        top = round(self.scroll_y)
        if row >= 0 and row < top:
            top = row
        elif row >= top + height:
            top = row - height + 1
        # scrolled now, not after the next refresh: the new row is painted in this frame
        # (forced: the scrollbar that allows it only appears with the next layout)
        self.scroll_to(y=max(0, min(top, len(self.rows) - height)), animate=False, immediate=True, force=True)
        self.refresh()
        if changed:
            self.post_message(self.Highlighted(self.highlighted))

    def action_cursor(self, delta: int) -> None:
        self._move(self.cursor + delta)

    def action_page(self, direction: int) -> None:
        self._move(self.cursor + direction * max(1, self.scrollable_content_region.height - 1))

    def action_jump(self, row: int) -> None:
        self._move(row if row >= 0 else len(self.rows) - 1)

    def on_click(self, event: events.Click) -> None:
        self._move(round(self.scroll_y) + event.y)

    def on_resize(self, event) -> None:
        self._move(self.cursor)

    def render_line(self, y: int) -> Strip:
        width = self.scrollable_content_region.width or self.size.width
        i = round(self.scroll_y) + y
        if not 0 <= i < len(self.rows):
            return Strip.blank(width, self.rich_style)
        e = self.rows[i]
        key = (e.seq, e.acked, i == self.cursor, i % 2, width, self.has_focus)
        strip = self._cache.get(key)
        if strip is None:
            if len(self._cache) > 2000:
                self._cache.clear()
            strip = self._cache[key] = self._render_row(e, i, width)
        return strip

    def _render_row(self, e: LogEntry, i: int, width: int) -> Strip:
        base = self.rich_style
        if i == self.cursor:
            base = base + self.get_component_rich_style("message-list--cursor")
        elif i % 2 == 0:
            base = base + self.get_component_rich_style("message-list--even-row")
        line = Text(no_wrap=True, overflow="ellipsis")
        for w, cell in self._row_cells(e):
            cell = cell.copy()
            cell.truncate(w, overflow="ellipsis", pad=True)
            line.append(" ")
            line.append_text(cell)
            line.append(" ")
        segments = [Segment(seg.text, base + seg.style if seg.style else base)
                    for seg in line.render(self.app.console) if seg.text != "\n"]
        return Strip(segments).adjust_cell_length(width, base)


class MessagesPage(PendantPage):
    PAGE_ID = "messages"
    TITLE_KEY = "page.messages"

    BINDINGS = [
        Binding("f", "filter_next", "msgs.act.filter.short", id="messages.filter"),
        Binding("h", "toggle_view", "msgs.act.view.short", id="messages.view"),
        Binding("a", "acknowledge", "msgs.act.ack.short", id="messages.ack"),
        Binding("x", "export", "msgs.act.export.short", id="messages.export"),
        *[
            Binding(str(i + 1), f"filter('{f}')", f"msgs.act.only.{f}", show=False, id=f"messages.filter.{f}")
            for i, f in enumerate(FILTERS)
        ],
    ]

    DEFAULT_CSS = """
    MessagesPage #msg-bar { height: auto; padding: 0 1; background: $boost; }
    MessagesPage #msg-head { height: 1; background: $panel; text-style: bold; }
    MessagesPage #msg-list { height: 1fr; }
    MessagesPage #msg-detail { height: auto; max-height: 5; padding: 0 1; border-top: solid $primary 50%; }
    """

    def __init__(self) -> None:
        super().__init__()
        self.view = "current"  # "current" | "history"
        self.kind = "all"
        self._unlisten = None
        self._text_w = 40
        self._built_wide: bool | None = None
        self._built_width = 0
        self._bar_sig = None

    @property
    def msglog(self):
        return getattr(self.app, "message_log", None)

    def compose_page(self) -> Iterable:
        yield Static("", id="msg-bar")
        yield Static("", id="msg-head")
        yield MessageList(self._cells, id="msg-list")
        yield Static("", id="msg-detail")

    @property
    def msg_list(self) -> MessageList:
        return self.query_one("#msg-list", MessageList)

    def on_mount(self) -> None:
        super().on_mount()
        log = self.msglog
        if log is not None:
            self._unlisten = log.listen(self._new_entry)
        self.rebuild()
        self.msg_list.focus()

    def on_unmount(self) -> None:
        if self._unlisten is not None:
            self._unlisten()
            self._unlisten = None

    def on_resize(self, event) -> None:
        if event.size.width != self._built_width:
            self._layout_columns(event.size.width)

    def relabel(self) -> None:
        """The language changed: headers, cells and bar again; the rows and the cursor stay."""
        self._layout_columns(self._built_width or self.size.width or 80)
        self._bar_sig = None
        self._show_bar()
        try:
            self._show_detail(self.msg_list.highlighted)
        except Exception:
            pass

    # ------------------------------------------------------------------ what is shown
    def _wide_for(self, width: int) -> bool:
        return width >= WIDE

    def _text_width(self, width: int) -> int:
        # time, kind, code (+ robot, source when wide), a space either side of each and the scrollbar
        fixed = (19 + 10 + 5 + 3 + 20 + 5 * 2) if self._wide_for(width) else (14 + 10 + 5 + 3 * 2)
        return max(20, width - fixed - 2 - 2)

    def _widths(self) -> list[int]:
        wide = bool(self._built_wide)
        return ([19, 10, 5, 3, 20] if wide else [14, 10, 5]) + [self._text_w]

    def _cells(self, e: LogEntry) -> list[tuple[int, Text]]:
        wide = bool(self._built_wide)
        cells: list[Text] = [
            Text(time_text(e.time, wide), style="dim" if e.acked else ""),
            kind_text(e.kind),
            Text("" if e.code is None else str(e.code)),
        ]
        if wide:
            cells += [Text("" if e.robot is None else f"R{e.robot}"), Text(e.source)]
        cells.append(Text(e.text.replace("\n", " "), style="dim" if e.acked and self.view == "history" else ""))
        return list(zip(self._widths(), cells))

    def _layout_columns(self, width: int) -> None:
        """Column widths for ``width`` and the header line; the rows are rendered again."""
        self._built_width = width
        self._built_wide = self._wide_for(width)
        self._text_w = self._text_width(width)
        titles = ["time", "kind", "code"] + (["robot", "source"] if self._built_wide else []) + ["text"]
        head = Text(no_wrap=True, overflow="ellipsis")
        for w, key in zip(self._widths(), titles):
            cell = Text(t("msgs.col." + key))
            cell.truncate(w, overflow="ellipsis", pad=True)
            head.append(" ")
            head.append_text(cell)
            head.append(" ")
        try:
            self.query_one("#msg-head", Static).update(head)
            self.msg_list.restyle()
        except Exception:  # not composed yet
            pass

    def entries(self) -> list[LogEntry]:
        """The entries the page shows now (view and filter applied), oldest first."""
        log = self.msglog
        if log is None:
            return []
        rows = log.current() if self.view == "current" else log.entries
        return [e for e in rows if self.kind == "all" or e.kind == self.kind]

    def _matches(self, e: LogEntry) -> bool:
        if self.kind != "all" and e.kind != self.kind:
            return False
        log = self.msglog
        return self.view == "history" or (log is not None and not e.acked and e.session == log.session)

    def rebuild(self) -> None:
        try:
            lst = self.msg_list
        except Exception:
            return
        self._layout_columns(self.size.width or self.app.size.width or 80)
        lst.set_rows(self.entries())
        self._show_bar()
        self._show_detail(lst.highlighted)

    def _new_entry(self, e: LogEntry) -> None:
        # After the frame that shows an alarm in the alarm line: the list's new row, its scroll
        # and the detail panel are a layout pass that would delay that frame.
        self.after_alarm_frame(partial(self._add_entry, e))

    def _add_entry(self, e: LogEntry) -> None:
        try:
            msg_list = self.msg_list
        except NoMatches:  # the page is going (or not composed yet): its next rebuild reads the log
            return
        if msg_list.rows and msg_list.rows[-1].seq >= e.seq:
            return  # a rebuild since it arrived has it already
        if self._matches(e):
            msg_list.append(e)
        self._show_bar()

    def on_message_list_highlighted(self, event: MessageList.Highlighted) -> None:
        self._show_detail(event.entry)

    def _show_bar(self) -> None:
        log = self.msglog
        n_cur = len(log.current()) if log else 0
        n_all = len(log.entries) if log else 0
        try:
            shown = len(self.msg_list.rows)
        except Exception:
            shown = 0
        sig = (self.view, self.kind, n_cur, n_all, shown, log.error if log else None, i18n.language())
        if sig == self._bar_sig:
            return
        self._bar_sig = sig
        out = Text(no_wrap=False, overflow="fold")
        view = t("msgs.view.current") if self.view == "current" else t("msgs.view.history")
        out.append(view, style="bold reverse")
        out.append("  ")
        out.append(t("msgs.filter", kind=t("msgs.filter." + self.kind)), style="bold")
        out.append("  ")
        out.append(t("msgs.counts", shown=shown, current=n_cur, total=n_all), style="dim")
        if log is not None:
            out.append("\n")
            out.append(t("msgs.logfile", path=short_path(log.path)), style="dim")
            if log.error:
                out.append(f"  {g('alarm')} " + log.error, style="bold red")
        else:
            out.append("\n" + t("msgs.nolog"), style="bold red")
        try:
            self.query_one("#msg-bar", Static).update(out)
        except Exception:
            pass

    def _show_detail(self, e: LogEntry | None) -> None:
        if e is None:
            text = Text(t("msgs.empty.current") if self.view == "current" else t("msgs.empty.history"), style="dim")
        else:
            text = Text(no_wrap=False, overflow="fold")
            text.append_text(kind_text(e.kind))
            if e.code is not None:
                text.append(f" {e.code}", style=KIND_STYLE.get(e.kind, "bold"))
            text.append(f"  {time_text(e.time, True)}", style="dim")
            where = []
            if e.robot is not None:
                where.append(t("msgs.detail.robot", n=e.robot))
            if e.source:
                cmd = f" 0x{e.command:04X}" if e.command else ""
                where.append(f"{e.source}{cmd}")
            if where:
                text.append("  (" + ", ".join(where) + ")", style="dim")
            if e.acked and (self.msglog is None or e.session != self.msglog.session):
                text.append("  " + t("msgs.detail.earlier"), style="dim")
            text.append("\n" + e.text)
        try:
            self.query_one("#msg-detail", Static).update(text)
        except Exception:
            pass

    # ------------------------------------------------------------------ actions
    def action_filter_next(self) -> None:
        i = FILTERS.index(self.kind) if self.kind in FILTERS else 0
        self.action_filter(FILTERS[(i + 1) % len(FILTERS)])

    def action_filter(self, kind: str) -> None:
        if kind in FILTERS:
            self.kind = kind
            self.rebuild()

    def action_toggle_view(self) -> None:
        self.view = "history" if self.view == "current" else "current"
        self.rebuild()

    def action_acknowledge(self) -> None:
        log = self.msglog
        n = log.acknowledge() if log is not None else 0
        self.notify(t("msgs.acked", n=n) if n else t("msgs.acked.none"), timeout=3)
        self.rebuild()

    def action_export(self) -> None:
        log = self.msglog
        if log is None:
            self.notify(t("msgs.nolog"), severity="error")
            return
        rows = self.entries()
        try:
            path = log.export(rows)
        except OSError as exc:
            self.notify(t("msgs.export.failed", error=exc.strerror or str(exc), dir=short_path(log.export_dir)), severity="error", timeout=8)
            return
        self.last_export = path
        self.notify(t("msgs.exported", n=len(rows), path=short_path(path)), timeout=8, markup=False)


def _register() -> None:
    for k, v in STRINGS.items():
        i18n.STRINGS.setdefault(k, v)
    # long (command palette) descriptions by binding id, as for the app's own bindings
    for b in MessagesPage.BINDINGS:
        long_id = b.description[: -len(".short")] if b.description.endswith(".short") else b.description
        i18n.ACTION_DESCRIPTIONS.setdefault(b.id, long_id)


STRINGS: dict[str, tuple[str, str]] = {
    "msgs.act.filter": ("Messages: next kind filter (all, errors, warnings, info, link)", "消息：下一个类别筛选（全部、错误、警告、信息、连接）"),
    "msgs.act.filter.short": ("Filter", "筛选"),
    "msgs.act.view": ("Messages: switch current / history", "消息：切换 当前 / 历史"),
    "msgs.act.view.short": ("Cur/Hist", "当前/历史"),
    "msgs.act.ack": ("Messages: acknowledge all current messages", "消息：确认所有当前消息"),
    "msgs.act.ack.short": ("Ack", "确认"),
    "msgs.act.export": ("Messages: export the shown messages to a CSV file", "消息：将显示的消息导出为 CSV 文件"),
    "msgs.act.export.short": ("Export", "导出"),
    "msgs.act.only.all": ("Messages: show all kinds", "消息：显示全部类别"),
    "msgs.act.only.error": ("Messages: show errors only", "消息：只显示错误"),
    "msgs.act.only.warning": ("Messages: show warnings only", "消息：只显示警告"),
    "msgs.act.only.info": ("Messages: show info only", "消息：只显示信息"),
    "msgs.act.only.link": ("Messages: show link events only", "消息：只显示连接事件"),
    "msgs.kind.error": ("Error", "错误"),
    "msgs.kind.warning": ("Warning", "警告"),
    "msgs.kind.info": ("Info", "信息"),
    "msgs.kind.link": ("Link", "连接"),
    "msgs.col.time": ("Time", "时间"),
    "msgs.col.kind": ("Kind", "类别"),
    "msgs.col.code": ("Code", "代码"),
    "msgs.col.robot": ("Rb", "机"),
    "msgs.col.source": ("Source", "来源"),
    "msgs.col.text": ("Message", "消息"),
    "msgs.view.current": (" CURRENT ", " 当前 "),
    "msgs.view.history": (" HISTORY ", " 历史 "),
    "msgs.filter": ("Kind: {kind}", "类别：{kind}"),
    "msgs.filter.all": ("all", "全部"),
    "msgs.filter.error": ("errors", "错误"),
    "msgs.filter.warning": ("warnings", "警告"),
    "msgs.filter.info": ("info", "信息"),
    "msgs.filter.link": ("link events", "连接事件"),
    "msgs.counts": ("{shown} shown, {current} current, {total} in the log", "显示 {shown}，当前 {current}，日志共 {total}"),
    "msgs.logfile": ("Log: {path}", "日志：{path}"),
    "msgs.nolog": ("No message log (the app has not started it).", "没有消息日志（应用未启动它）。"),
    "msgs.empty.current": ("No current messages. h shows the history, f changes the kind filter.", "没有当前消息。h 显示历史，f 更改类别筛选。"),
    "msgs.empty.history": ("No messages in the log for this filter.", "日志中没有符合此筛选的消息。"),
    "msgs.detail.robot": ("robot {n}", "机器人 {n}"),
    "msgs.detail.earlier": ("earlier session", "之前的会话"),
    "msgs.acked": ("{n} message(s) acknowledged; they stay in the history (h).", "已确认 {n} 条消息；它们保留在历史中（h）。"),
    "msgs.acked.none": ("No current messages to acknowledge.", "没有需要确认的当前消息。"),
    "msgs.exported": ("Exported {n} message(s) to {path}", "已导出 {n} 条消息到 {path}"),
    "msgs.export.failed": ("Export failed: {error}. Check that {dir} is writable ([messages] export_dir).", "导出失败：{error}。请检查 {dir} 是否可写（[messages] export_dir）。"),
}
_register()

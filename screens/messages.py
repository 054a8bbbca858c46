"""Messages page: every controller message and error, with time, kind, code and text.

*Current* = what arrived in this session and was not acknowledged (``a``); *History* = the
whole persistent log, earlier sessions included (``h`` switches). ``f`` cycles the kind filter
(``1``-``5`` pick one directly), ``x`` exports what is shown to a CSV file and says where.
The log itself is ``app.message_log`` (pendant_tui/messagelog.py), filled from the store even
while this page is not shown. Rows are added in place as messages arrive (oldest at the top,
the cursor follows the newest row while it is on the last one); the table is rebuilt only on
a filter, view, acknowledge or width change.
"""

from __future__ import annotations

import time
from typing import Iterable

from rich.text import Text
from textual.binding import Binding
from textual.widgets import DataTable, Static

from pendant_tui import i18n
from pendant_tui.glyphs import g
from pendant_tui.i18n import t
from pendant_tui.messagelog import KINDS, LogEntry, short_path
from screens.base import PendantPage

FILTERS: tuple[str, ...] = ("all", *KINDS)  # "all", "error", "warning", "info", "link"
KIND_STYLE = {"error": "bold red", "warning": "bold yellow", "info": "bold cyan", "link": "bold magenta"}
KIND_MARK = {k: f"kind.{k}" for k in ("error", "warning", "info", "link")}  # glyph names
WIDE = 120
MAX_ROWS = 500  # newest rows in the table: a rebuild (a filter key) stays ~0.1 s; 5000 rows took 1.4 s


def time_text(epoch: float, wide: bool) -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S" if wide else "%m-%d %H:%M:%S", time.localtime(epoch))


def kind_text(kind: str) -> Text:
    return Text(f"{g(KIND_MARK[kind]) if kind in KIND_MARK else '?'} {t('msgs.kind.' + kind)}", style=KIND_STYLE.get(kind, "bold"))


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
    MessagesPage #msg-table { height: 1fr; }
    MessagesPage #msg-detail { height: auto; max-height: 5; padding: 0 1; border-top: solid $primary 50%; }
    """

    def __init__(self) -> None:
        super().__init__()
        self.view = "current"  # "current" | "history"
        self.kind = "all"
        self._unlisten = None
        self._row_entries: dict[str, LogEntry] = {}
        self._text_w = 40
        self._built_wide: bool | None = None
        self._bar_sig = None
        self._hidden = 0

    @property
    def msglog(self):
        return getattr(self.app, "message_log", None)

    def compose_page(self) -> Iterable:
        yield Static("", id="msg-bar")
        table = DataTable(id="msg-table", cursor_type="row", zebra_stripes=True, show_cursor=True)
        yield table
        yield Static("", id="msg-detail")

    def on_mount(self) -> None:
        super().on_mount()
        log = self.msglog
        if log is not None:
            self._unlisten = log.listen(self._new_entry)
        self.rebuild()
        self.query_one("#msg-table", DataTable).focus()

    def on_unmount(self) -> None:
        if self._unlisten is not None:
            self._unlisten()
            self._unlisten = None

    def on_resize(self, event) -> None:
        if self._wide_for(event.size.width) != self._built_wide or self._text_width(event.size.width) != self._text_w:
            self.rebuild()

    def relabel(self) -> None:
        self.rebuild()

    # ------------------------------------------------------------------ what is shown
    def _wide_for(self, width: int) -> bool:
        return width >= WIDE

    def _text_width(self, width: int) -> int:
        # time, kind, code (+ robot, source when wide), cell padding and the scrollbar
        fixed = (19 + 10 + 6 + 3 + 20 + 5 * 2) if self._wide_for(width) else (14 + 10 + 5 + 4 * 2)
        return max(20, width - fixed - 3)

    def entries(self) -> list[LogEntry]:
        """The entries the page shows now (view and filter applied), oldest first."""
        log = self.msglog
        if log is None:
            return []
        rows = log.current() if self.view == "current" else log.history()
        return [e for e in rows if self.kind == "all" or e.kind == self.kind]

    def _matches(self, e: LogEntry) -> bool:
        if self.kind != "all" and e.kind != self.kind:
            return False
        log = self.msglog
        return self.view == "history" or (log is not None and not e.acked and e.session == log.session)

    def rebuild(self) -> None:
        try:
            table = self.query_one("#msg-table", DataTable)
        except Exception:
            return
        width = self.size.width or self.app.size.width or 80
        wide = self._wide_for(width)
        self._built_wide = wide
        self._text_w = self._text_width(width)
        table.clear(columns=True)
        table.add_column(t("msgs.col.time"), key="time", width=19 if wide else 14)
        table.add_column(t("msgs.col.kind"), key="kind", width=10)
        table.add_column(t("msgs.col.code"), key="code", width=5)
        if wide:
            table.add_column(t("msgs.col.robot"), key="robot", width=3)
            table.add_column(t("msgs.col.source"), key="source", width=20)
        table.add_column(t("msgs.col.text"), key="text", width=self._text_w)
        self._row_entries.clear()
        rows = self.entries()
        self._hidden = max(0, len(rows) - MAX_ROWS)  # older rows: in the export and the file, not the table
        for e in rows[self._hidden:]:
            self._add_row(table, e)
        if table.row_count:
            table.move_cursor(row=table.row_count - 1)
        self._show_bar()
        self._show_detail(self._highlighted())

    def _add_row(self, table: DataTable, e: LogEntry) -> None:
        wide = bool(self._built_wide)
        text = e.text.replace("\n", " ")
        if len(text) > self._text_w:
            text = text[: self._text_w - 1] + g("ellipsis")
        cells: list = [
            Text(time_text(e.time, wide), style="dim" if e.acked else ""),
            kind_text(e.kind),
            "" if e.code is None else str(e.code),
        ]
        if wide:
            cells += ["" if e.robot is None else f"R{e.robot}", e.source]
        cells.append(Text(text, style="dim" if e.acked and self.view == "history" else ""))
        key = str(e.seq)
        self._row_entries[key] = e
        table.add_row(*cells, key=key)

    def _new_entry(self, e: LogEntry) -> None:
        if not self._matches(e):
            self._show_bar()
            return
        try:
            table = self.query_one("#msg-table", DataTable)
        except Exception:
            return
        at_end = table.row_count == 0 or table.cursor_row >= table.row_count - 1
        self._add_row(table, e)
        if at_end:  # follow the newest message unless the operator is reading further up
            table.move_cursor(row=table.row_count - 1)
        self._show_bar()

    def _highlighted(self) -> LogEntry | None:
        try:
            table = self.query_one("#msg-table", DataTable)
        except Exception:
            return None
        if not table.row_count:
            return None
        try:
            key = table.coordinate_to_cell_key(table.cursor_coordinate).row_key.value
        except Exception:
            return None
        return self._row_entries.get(key or "")

    def on_data_table_row_highlighted(self, event: DataTable.RowHighlighted) -> None:
        self._show_detail(self._row_entries.get(event.row_key.value or ""))

    def _show_bar(self) -> None:
        log = self.msglog
        n_cur = len(log.current()) if log else 0
        n_all = len(log.entries) if log else 0
        shown = len(self._row_entries)
        sig = (self.view, self.kind, n_cur, n_all, shown, self._hidden, log.error if log else None, i18n.language())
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
        if self._hidden:
            out.append("  " + t("msgs.older", n=self._hidden), style="yellow")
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
    from pendant_tui import app as app_module

    for k, v in STRINGS.items():
        i18n.STRINGS.setdefault(k, v)
    # long (command palette) descriptions by binding id, as for the app's own bindings
    for b in MessagesPage.BINDINGS:
        long_id = b.description[: -len(".short")] if b.description.endswith(".short") else b.description
        app_module.ACTION_DESCRIPTIONS.setdefault(b.id, long_id)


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
    "msgs.older": ("({n} older not listed; x exports all)", "（另有 {n} 条更早的未列出；x 导出全部）"),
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

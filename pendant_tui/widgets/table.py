"""The kit's table for long lists (points, jobs, IO ports, program lines, log entries).

``BigTable(columns)`` draws only the rows on screen (Textual's Line API: one ``Strip`` per
visible line, cached), so 10,000 rows cost what 20 do. Binding rule of the kit: the page sets
``table.rows`` (a list of :class:`Row`: a stable ``key`` and the cell texts) at its paint rate;
the table never reads the store. Setting rows that did not change repaints nothing (0 bytes to
the terminal while idle); changed rows repaint only their own lines.

The selection is a row key, so it stays on the same point/job across refreshes, re-sorts and
filters (falling back to the nearest row when its row is gone). ``/`` opens the filter line:
rows are filtered as you type (every word must appear in the row, case-insensitive); enter keeps
the filter and returns to the table, escape clears it. Posts :class:`BigTable.Selected` when the
selection moves and :class:`BigTable.Activated` on enter.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from rich.cells import cell_len
from rich.segment import Segment
from rich.style import Style
from rich.text import Text
from textual import events, on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.geometry import Region, Size
from textual.message import Message
from textual.reactive import reactive
from textual.scroll_view import ScrollView
from textual.strip import Strip
from textual.widgets import Input, Static

from .. import i18n
from ..i18n import t


@dataclass(frozen=True)
class Column:
    key: str
    en: str
    zh: str = ""
    width: int = 10  # cells; the last column takes what is left when ``flex``
    align: str = "left"  # "left" | "right"
    flex: bool = False

    def label(self) -> str:
        return self.zh if i18n.language() == "zh" and self.zh else self.en


@dataclass(frozen=True)
class Row:
    key: Any
    cells: tuple[str, ...]
    #: A Rich style for the whole row ("dim" for stale, "bold" for the running job...)
    style: str = ""
    #: Extra text the filter matches besides the cells (a note, a zh name)
    search: str = ""

    def haystack(self) -> str:
        return (" ".join(self.cells) + " " + self.search).lower()


def matches(row: Row, query: str) -> bool:
    words = query.lower().split()
    hay = row.haystack()
    return all(w in hay for w in words)


def _fit(text: str, width: int, align: str) -> Text:
    cell = Text(text, no_wrap=True, overflow="ellipsis")
    cell.truncate(width, overflow="ellipsis", pad=True)
    if align == "right" and cell.cell_len <= width:
        # pad by cells, not characters: a Chinese header is two cells a character
        cell = Text(" " * (width - cell_len(text)) + text, no_wrap=True)
        cell.truncate(width, overflow="ellipsis")
    return cell


class _Body(ScrollView, can_focus=True):
    """The rows: one line each, only the visible ones rendered."""

    DEFAULT_CSS = """
    _Body { height: 1fr; scrollbar-size-vertical: 1; }
    """
    # The cursor moves, not just the view (these replace ScrollView's scrolling keys).
    BINDINGS = [
        Binding("down", "cursor(1)", show=False),
        Binding("up", "cursor(-1)", show=False),
        Binding("pagedown", "page(1)", show=False),
        Binding("pageup", "page(-1)", show=False),
        Binding("home", "edge(0)", show=False),
        Binding("end", "edge(1)", show=False),
    ]

    def action_cursor(self, delta: int) -> None:
        self.table._move_to(self.table.cursor + delta)

    def action_page(self, delta: int) -> None:
        self.table._move_to(self.table.cursor + delta * max(1, self.scrollable_content_region.height - 1))

    def action_edge(self, end: int) -> None:
        self.table._move_to(len(self.table.view) - 1 if end else 0)

    def __init__(self, table: "BigTable") -> None:
        super().__init__()
        self.table = table
        self._cache: dict[tuple, Strip] = {}

    def render_line(self, y: int) -> Strip:
        scroll_x, scroll_y = self.scroll_offset
        index = scroll_y + y
        width = self.scrollable_content_region.width
        view = self.table.view
        if index >= len(view):
            return Strip.blank(width, self.rich_style)
        row = view[index]
        selected = index == self.table.cursor
        key = (row, selected, width, self.has_focus)
        strip = self._cache.get(key)
        if strip is None:
            strip = self._render_row(row, selected, width)
            if len(self._cache) > 4096:
                self._cache.clear()
            self._cache[key] = strip
        return strip.crop(scroll_x, scroll_x + width)

    def _render_row(self, row: Row, selected: bool, width: int) -> Strip:
        line = Text(no_wrap=True)
        for i, (col, w) in enumerate(zip(self.table.columns, self.table.widths(width))):
            if i:
                line.append(" ")
            line.append_text(_fit(row.cells[i] if i < len(row.cells) else "", w, col.align))
        line.truncate(width, pad=True)
        base = self.rich_style + Style.parse(row.style) if row.style else self.rich_style
        if selected:
            base = base + Style(reverse=True, bold=self.has_focus)
        segments = [Segment(s.text, base + s.style) if s.style else Segment(s.text, base) for s in line.render(self.app.console)]
        return Strip(segments, width).simplify()

    def on_focus(self) -> None:
        self.refresh()

    def on_blur(self) -> None:
        self.refresh()

    def on_resize(self, event: events.Resize) -> None:
        self._cache.clear()


class BigTable(Vertical):
    """See the module docstring."""

    DEFAULT_CSS = """
    BigTable { height: 1fr; }
    BigTable > .bt-head { height: 1; text-style: bold; }
    BigTable > .bt-filter { display: none; }
    BigTable > .bt-filter, BigTable > .bt-filter:focus { height: 1; border: none; padding: 0 1; }
    BigTable > .bt-filter.-open { display: block; }
    BigTable > .bt-foot { height: 1; color: $text-muted; }
    """

    BINDINGS = [Binding("slash", "filter", "table.filter", id="table.filter")]

    rows: reactive[list[Row]] = reactive(list, always_update=True, layout=False, repaint=False)
    filter_text: reactive[str] = reactive("", repaint=False)

    class Selected(Message):
        def __init__(self, table: "BigTable", key: Any) -> None:
            super().__init__()
            self.table = table
            self.key = key

    class Activated(Message):
        def __init__(self, table: "BigTable", key: Any) -> None:
            super().__init__()
            self.table = table
            self.key = key

    def __init__(self, columns: Sequence[Column], *, empty: str = "", **kw) -> None:
        super().__init__(**kw)
        self.columns = list(columns)
        self.empty = empty
        self.view: list[Row] = []  # rows that pass the filter, in order
        self.cursor = 0
        self.selected_key: Any = None
        self._index: dict[Any, int] = {}
        self._foot_text: str | None = None

    def compose(self) -> ComposeResult:
        yield Static(classes="bt-head")
        yield _Body(self)
        yield Input(classes="bt-filter", placeholder=t("table.filter.hint"))
        yield Static(classes="bt-foot")

    def on_mount(self) -> None:
        if hasattr(self.app, "localize_bindings"):  # the footer shows "Filter", not its i18n id
            self.app.localize_bindings(self)
        self.relabel()
        self._rebuild(repaint_all=True)

    @property
    def body(self) -> _Body:
        return self.query_one(_Body)

    def focus(self, scroll_visible: bool = True):  # the body takes the keys
        self.body.focus(scroll_visible)
        return self

    # ---------------------------------------------------------------- layout
    def widths(self, total: int) -> list[int]:
        fixed = sum(c.width for c in self.columns if not c.flex) + len(self.columns) - 1
        out = []
        for c in self.columns:
            out.append(max(4, total - fixed) if c.flex else c.width)
        return out

    def relabel(self) -> None:
        width = self.size.width or 80
        head = Text(no_wrap=True)
        for i, (c, w) in enumerate(zip(self.columns, self.widths(width))):
            if i:
                head.append(" ")
            head.append_text(_fit(c.label(), w, c.align))
        self.query_one(".bt-head", Static).update(head)
        self._paint_foot()

    def on_resize(self) -> None:
        self.relabel()
        self.body.refresh()

    # ---------------------------------------------------------------- data
    def watch_rows(self, old: list[Row], new: list[Row]) -> None:
        if self.is_mounted:
            self._rebuild(old_view=list(self.view))

    def watch_filter_text(self) -> None:
        if self.is_mounted:
            self._rebuild(repaint_all=True)

    def _rebuild(self, old_view: list[Row] | None = None, repaint_all: bool = False) -> None:
        query = self.filter_text.strip()
        view = [r for r in self.rows if matches(r, query)] if query else list(self.rows)
        self.view = view
        self._index = {r.key: i for i, r in enumerate(view)}
        old_cursor = self.cursor
        if self.selected_key in self._index:
            self.cursor = self._index[self.selected_key]
        else:
            self.cursor = min(self.cursor, max(0, len(view) - 1))
        new_key = view[self.cursor].key if view else None
        body = self.body
        size = Size(0, len(view))  # rows are cut to the width: never a horizontal scroll
        if body.virtual_size != size:
            body.virtual_size = size
        if repaint_all or old_view is None or len(old_view) != len(view) or old_cursor != self.cursor:
            body.refresh()
        else:
            top = body.scroll_offset.y
            height = body.scrollable_content_region.height
            for y in range(height):
                i = top + y
                if i < len(view) and old_view[i] != view[i]:
                    body.refresh(Region(0, y, body.size.width, 1))
        if new_key != self.selected_key:
            self.selected_key = new_key
            self.post_message(self.Selected(self, new_key))
        self._paint_foot()

    def _paint_foot(self) -> None:
        total, shown = len(self.rows), len(self.view)
        if not total:
            text = self.empty
        elif self.filter_text.strip():
            text = t("table.filtered", shown=shown, total=total, query=self.filter_text.strip())
        else:
            text = t("table.count", n=total)
        if text != self._foot_text:  # an unchanged update still repaints (and re-lays out) the screen
            self._foot_text = text
            self.query_one(".bt-foot", Static).update(Text(text, no_wrap=True, overflow="ellipsis"))

    def select(self, key: Any) -> bool:
        if key not in self._index:
            return False
        self._move_to(self._index[key])
        return True

    # ---------------------------------------------------------------- keys
    def _move_to(self, index: int) -> None:
        if not self.view:
            return
        index = max(0, min(len(self.view) - 1, index))
        if index == self.cursor and self.selected_key == self.view[index].key:
            return
        old = self.cursor
        self.cursor = index
        self.selected_key = self.view[index].key
        body = self.body
        top, height = body.scroll_offset.y, body.scrollable_content_region.height
        if index < top:
            body.scroll_to(y=index, animate=False)
        elif index >= top + height:
            body.scroll_to(y=index - height + 1, animate=False)
        if body.scroll_offset.y != top:
            body.refresh()  # scrolled: every line moved
        else:
            # not scrolled: only the two rows whose selection changed (a whole-body refresh
            # re-rendered and re-sent every visible row at every cursor key)
            for i in (old, index):
                y = i - top
                if 0 <= y < height:
                    body.refresh(Region(0, y, body.size.width, 1))
        self.post_message(self.Selected(self, self.selected_key))

    def on_key(self, event: events.Key) -> None:
        if event.key == "enter" and self.body.has_focus and self.view:
            event.stop()
            self.post_message(self.Activated(self, self.selected_key))
        elif event.key == "escape" and (self.filter_text or self.query_one(".bt-filter", Input).has_class("-open")):
            event.stop()
            self.clear_filter()

    def action_filter(self) -> None:
        box = self.query_one(".bt-filter", Input)
        box.add_class("-open")
        box.value = self.filter_text
        box.focus()

    @on(Input.Changed, ".bt-filter")
    def _filter_changed(self, event: Input.Changed) -> None:
        event.stop()
        self.filter_text = event.value

    @on(Input.Submitted, ".bt-filter")
    def _filter_kept(self, event: Input.Submitted) -> None:
        event.stop()
        box = self.query_one(".bt-filter", Input)
        if not box.value.strip():
            box.remove_class("-open")
        self.body.focus()

    def clear_filter(self) -> None:
        box = self.query_one(".bt-filter", Input)
        box.value = ""
        box.remove_class("-open")
        self.filter_text = ""
        self.body.focus()

"""The Status page's axis table: one line per axis, one widget per column.

Reactive: the page sets ``widths``, ``header`` and ``rows`` (plain data: Rich ``Text`` per cell)
from the store's state at the paint rate. Each column keeps what its cells show and repaints only
the cells that changed, so a moving robot repaints the few values that changed (a whole-table
repaint cost ~30 KiB/s at 80x24), and a row's cells can never drift onto another line (a column
draws its cells line by line: a Chinese header once wrapped and put every position one row below
its motor bars). The widget never reads the store.

A widget per column, not per cell nor one for the table: a frame of a moving robot's table
rendered ~50 cell widgets, each walking its ancestors for its background (10-15 ms a frame here,
and every layout pass arranged them all); one widget for the whole table doubled the bytes
written, as Textual writes a changed span from the start of the widget's piece of the line.
"""

from __future__ import annotations

from rich.cells import cell_len
from rich.segment import Segment
from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.geometry import Region, Size
from textual.reactive import reactive
from textual.strip import Strip
from textual.widget import Widget


def fit(text: Text, width: int) -> Text:
    """``text`` cut (with an ellipsis) or padded to exactly ``width`` terminal cells."""
    out = text.copy()
    out.no_wrap = True
    if cell_len(out.plain) > width:
        out.truncate(width, overflow="ellipsis")
    else:
        out.pad_right(width - cell_len(out.plain))
    return out


def _cell_key(text: Text) -> tuple:
    return (text.plain, tuple((s.start, s.end, str(s.style)) for s in text.spans), str(text.style))


class AxisColumn(Widget):
    """One column of the table: its header cell (line 0) and a cell per row, drawn line by line."""

    DEFAULT_CSS = "AxisColumn { height: auto; }"

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        self.cell_width = 0
        self.lines = 1  # header + rows shown
        self._keys: dict[int, tuple] = {}
        self._texts: dict[int, Text] = {}
        self._strips: dict[int, Strip] = {}

    def set_width(self, width: int) -> None:
        if width != self.cell_width:
            self.cell_width = width
            self.styles.width = max(width, 1)  # a layout pass, only when the width changes
            self._keys.clear()
            self._texts.clear()
            self._strips.clear()
        visible = width > 0
        if self.display != visible:  # only on a change: setting it refreshes the whole column
            self.display = visible

    def set_lines(self, lines: int) -> None:
        if lines != self.lines:
            for y in range(lines, self.lines):
                self._keys.pop(y, None)
                self._texts.pop(y, None)
                self._strips.pop(y, None)
            self.lines = lines
            self.refresh(layout=True)

    def put(self, y: int, text: Text) -> None:
        key = _cell_key(text)
        if self._keys.get(y) == key:
            return
        self._keys[y] = key
        self._texts[y] = fit(text, self.cell_width)
        self._strips.pop(y, None)
        self.refresh(Region(0, y, max(1, self.cell_width), 1))

    def get_content_height(self, container: Size, viewport: Size, width: int) -> int:
        return self.lines

    def render_line(self, y: int) -> Strip:
        width = self.size.width
        strip = self._strips.get(y)
        if strip is None:
            text = self._texts.get(y)
            if text is None:
                return Strip.blank(width, self.rich_style)
            segments = [s for s in text.render(self.app.console) if s.text != "\n"]
            strip = Strip(Segment.apply_style(segments, self.rich_style)).adjust_cell_length(width, self.rich_style)
            self._strips[y] = strip
        return strip

    def on_resize(self) -> None:
        self._strips.clear()


class AxisTable(Horizontal):
    """``widths``: cell widths of a line (0: the column is not shown); ``header``: one Text per
    cell; ``rows``: per axis, one Text per cell. At most ``max_rows`` rows are shown."""

    DEFAULT_CSS = "AxisTable { height: auto; width: 1fr; }"

    # repaint=False: the columns repaint the cells that changed; a reactive's own repaint would
    # refresh the whole table on every change
    widths: reactive[tuple[int, ...]] = reactive((), repaint=False)
    header: reactive[tuple[Text, ...]] = reactive((), repaint=False)
    rows: reactive[tuple[tuple[Text, ...], ...]] = reactive((), repaint=False)

    def __init__(self, columns: int, max_rows: int, **kw) -> None:
        super().__init__(**kw)
        self.columns = columns
        self.max_rows = max_rows
        self._cols: list[AxisColumn] = []

    def compose(self) -> ComposeResult:
        for c in range(self.columns):
            yield AxisColumn(classes=f"c{c}")

    def on_mount(self) -> None:
        self._cols = list(self.query(AxisColumn))  # once: DOM queries on every paint cost more than the painting
        self._paint_all()

    def watch_widths(self, _old, _new) -> None:
        self._paint_all()

    def watch_header(self, _old, new) -> None:
        self._paint_line(0, new)

    def watch_rows(self, old, new) -> None:
        if not self._cols:
            return
        lines = 1 + min(len(new), self.max_rows)
        for col in self._cols:
            col.set_lines(lines)
        for i, row in enumerate(new[: self.max_rows]):
            if i >= len(old) or old[i] != row:
                self._paint_line(i + 1, row)

    def _paint_all(self) -> None:
        if not self._cols:
            return
        widths = self.widths
        for c, col in enumerate(self._cols):
            col.set_width(widths[c] if c < len(widths) else 0)
            col.set_lines(1 + min(len(self.rows), self.max_rows))
        self._paint_line(0, self.header)
        for i, row in enumerate(self.rows[: self.max_rows]):
            self._paint_line(i + 1, row)

    def _paint_line(self, y: int, cells: tuple[Text, ...]) -> None:
        for c, col in enumerate(self._cols):
            if col.cell_width > 0:
                col.put(y, cells[c] if c < len(cells) else Text(""))

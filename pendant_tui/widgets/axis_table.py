"""The Status page's axis table: one line per axis, one widget per cell.

Reactive: the page sets ``header`` and ``rows`` (plain data: Rich ``Text`` per cell) from the
store's state at the paint rate; the watchers put each cell's text into its own fixed-width
``Static`` and only when it changed, so a moving robot repaints the few cells that changed (a
whole-table repaint cost ~30 KiB/s at 80x24), and a row's cells can never drift onto another
line (each row is one line: a Chinese header once wrapped and put every position one row below
its motor bars). The widget never reads the store.
"""

from __future__ import annotations

from rich.cells import cell_len
from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.reactive import reactive
from textual.widgets import Static


class Cell(Static):
    """A fixed-width, one-line cell that repaints only when its text (or style) changed."""

    DEFAULT_CSS = "Cell { height: 1; }"

    def __init__(self, **kw) -> None:
        super().__init__("", **kw)
        self._key: tuple | None = None
        self._width: int | None = None

    def put(self, text: Text, width: int) -> None:
        key = (text.plain, tuple((s.start, s.end, str(s.style)) for s in text.spans), str(text.style))
        relayout = width != self._width
        if relayout:
            self._width = width
            self.styles.width = width
        if key == self._key and not relayout:
            return
        self._key = key
        self.update(fit(text, width), layout=relayout)


def fit(text: Text, width: int) -> Text:
    """``text`` cut (with an ellipsis) or padded to exactly ``width`` terminal cells."""
    out = text.copy()
    out.no_wrap = True
    if cell_len(out.plain) > width:
        out.truncate(width, overflow="ellipsis")
    else:
        out.pad_right(width - cell_len(out.plain))
    return out


class AxisTable(Vertical):
    """``widths``: cell widths of a line; ``header``: one Text per cell; ``rows``: per axis, one
    Text per cell. Extra rows are hidden; at most ``max_rows``."""

    DEFAULT_CSS = """
    AxisTable { height: auto; width: 1fr; }
    AxisTable > Horizontal { height: 1; width: 1fr; }
    """

    # repaint=False: the watchers repaint the cells that changed; a reactive's own repaint would
    # refresh the whole table (every cell, header included) on every change
    widths: reactive[tuple[int, ...]] = reactive((), repaint=False)
    header: reactive[tuple[Text, ...]] = reactive((), repaint=False)
    rows: reactive[tuple[tuple[Text, ...], ...]] = reactive((), repaint=False)

    def __init__(self, columns: int, max_rows: int, **kw) -> None:
        super().__init__(**kw)
        self.columns = columns
        self.max_rows = max_rows

    def compose(self) -> ComposeResult:
        for r in range(self.max_rows + 1):  # line 0: the header
            with Horizontal(classes="head" if r == 0 else "row"):
                for c in range(self.columns):
                    yield Cell(classes=f"c{c}")

    def on_mount(self) -> None:
        # the lines and their cells, once: DOM queries on every paint cost more than the painting
        self._lines = list(self.query(Horizontal))
        self._cells = [list(line.query(Cell)) for line in self._lines]
        self._paint_all()

    def watch_widths(self, _old, _new) -> None:
        self._paint_all()

    def watch_header(self, _old, _new) -> None:
        self._paint_line(0, self.header)

    def watch_rows(self, old, new) -> None:
        if not self._ready():
            return
        for i in range(self.max_rows):
            _show(self._lines[i + 1], i < len(new))
            if i < len(new) and (i >= len(old) or old[i] != new[i]):
                self._paint_line(i + 1, new[i])

    def _ready(self) -> bool:
        return len(getattr(self, "_cells", ())) == self.max_rows + 1

    def _paint_all(self) -> None:
        if not self._ready():
            return
        for i in range(self.max_rows):
            _show(self._lines[i + 1], i < len(self.rows))
        self._paint_line(0, self.header)
        for i, row in enumerate(self.rows[: self.max_rows]):
            self._paint_line(i + 1, row)

    def _paint_line(self, index: int, cells: tuple[Text, ...]) -> None:
        if not self._ready():
            return
        widths = self.widths
        for c, cell in enumerate(self._cells[index]):
            w = widths[c] if c < len(widths) else 0
            _show(cell, w > 0)
            if w > 0:
                cell.put(cells[c] if c < len(cells) else Text(""), w)


def _show(widget, visible: bool) -> None:
    # only on a change: setting ``display`` refreshes the widget's whole region (the row)
    if widget.display != visible:
        widget.display = visible

"""The kit's big table (pendant_tui/widgets/table.py): virtual rows, `/` filter, selection by key,
repaints only what changed. Pages set ``rows``; these tests do the same."""

from __future__ import annotations

from textual.app import App, ComposeResult

from pendant_tui.widgets.table import BigTable, Column, Row, matches

COLUMNS = [Column("name", "Name", "名称", 8), Column("value", "Value", "数值", 10, align="right"), Column("note", "Note", "注释", flex=True)]


def points(n: int, note: str = "") -> list[Row]:
    return [Row(f"G{i:03d}", (f"G{i:03d}", f"{i * 1.5:.3f}", note or ("gripper" if i % 100 == 7 else ""))) for i in range(1, n + 1)]


class TableApp(App):
    def __init__(self) -> None:
        super().__init__()
        self.table = BigTable(COLUMNS, empty="no points")
        self.selected: list = []
        self.activated: list = []

    def compose(self) -> ComposeResult:
        yield self.table

    def on_mount(self) -> None:
        self.table.focus()

    def on_big_table_selected(self, m: BigTable.Selected) -> None:
        self.selected.append(m.key)

    def on_big_table_activated(self, m: BigTable.Activated) -> None:
        self.activated.append(m.key)


def screen_lines(app: App) -> list[str]:
    from textual.geometry import Region

    strips = app.screen._compositor.render_strips()  # what the terminal shows
    return ["".join(seg.text for seg in strip) for strip in strips]


def foot(app: TableApp) -> str:
    return str(app.table.query_one(".bt-foot").render())


def test_filter_words_all_must_match_case_insensitive():
    row = Row("G007", ("G007", "10.500", "Gripper close"), search="夹爪")
    assert matches(row, "grip g007") and matches(row, "夹爪") and not matches(row, "grip G008")


async def test_thousands_of_rows_render_only_what_is_visible():
    app = TableApp()
    async with app.run_test(size=(60, 12)) as pilot:
        app.table.rows = points(5000)
        await pilot.pause()
        body = app.table.body
        assert body.virtual_size.height == 5000
        # Only the visible rows have been rendered (and cached): not 5,000 strips.
        assert 0 < len(body._cache) <= body.size.height + 2
        assert "5000 rows" in foot(app)
        await pilot.press("end")
        await pilot.pause()
        assert app.table.selected_key == "G5000"
        assert any("G5000" in line for line in screen_lines(app))


async def test_slash_filters_as_you_type_enter_keeps_escape_clears():
    app = TableApp()
    async with app.run_test(size=(60, 12)) as pilot:
        app.table.rows = points(999)
        await pilot.pause()
        await pilot.press("slash", "g", "r", "i")
        await pilot.pause()
        assert [r.key for r in app.table.view] == [f"G{i:03d}" for i in range(7, 1000, 100)]
        assert "10 of 999 rows match 'gri'" in foot(app)
        await pilot.press("enter")
        await pilot.pause()
        assert app.focused is app.table.body, "enter returns to the table with the filter kept"
        assert len(app.table.view) == 10
        await pilot.press("down")
        assert app.table.selected_key == "G107"
        await pilot.press("escape")
        await pilot.pause()
        assert len(app.table.view) == 999 and app.table.selected_key == "G107", "the selection survives the filter"


async def test_selection_is_kept_by_key_across_refreshes():
    app = TableApp()
    async with app.run_test(size=(60, 12)) as pilot:
        app.table.rows = points(50)
        await pilot.pause()
        app.table.select("G030")
        await pilot.pause()
        # A refresh with a row inserted above and values changed: still on G030.
        app.table.rows = [Row("G000", ("G000", "0", ""))] + points(50, note="changed")
        await pilot.pause()
        assert app.table.selected_key == "G030" and app.table.view[app.table.cursor].key == "G030"
        # Its row disappears: the selection moves to the row now at that place, and says so.
        app.table.rows = [r for r in app.table.rows if r.key != "G030"]
        await pilot.pause()
        assert app.table.selected_key == "G031" and app.selected[-1] == "G031"
        await pilot.press("enter")
        await pilot.pause()
        assert app.activated == ["G031"]


async def test_setting_the_same_rows_repaints_nothing_and_a_change_repaints_its_line():
    app = TableApp()
    async with app.run_test(size=(60, 12)) as pilot:
        app.table.rows = points(200)
        await pilot.pause()
        body = app.table.body
        calls: list[int] = []
        original = body.render_line

        def counting(y: int):
            calls.append(y)
            return original(y)

        body.render_line = counting  # type: ignore[method-assign]
        app.table.rows = points(200)
        await pilot.pause()
        await pilot.pause()
        assert calls == [], "identical rows: no line is rendered again"
        changed = points(200)
        changed[3] = Row("G004", ("G004", "99.000", "moved"))
        app.table.rows = changed
        await pilot.pause()
        await pilot.pause()
        assert set(calls) == {3}, f"only the changed row's line is rendered again, got {sorted(set(calls))}"
        assert any("99.000" in line and "moved" in line for line in screen_lines(app))


async def test_empty_table_says_so():
    app = TableApp()
    async with app.run_test(size=(60, 12)) as pilot:
        await pilot.pause()
        assert foot(app) == "no points"
        await pilot.press("enter", "down")
        assert app.activated == []


def test_a_right_aligned_chinese_cell_is_padded_by_cells_not_characters():
    from rich.cells import cell_len

    from pendant_tui.widgets.table import _fit

    cell = _fit("大小", 7, "right")
    assert cell.plain == "   大小" and cell_len(cell.plain) == 7


async def test_the_filter_line_shows_what_is_typed_and_its_key_is_labelled():
    from textual.app import App
    from textual.widgets import Input

    from pendant_tui.widgets.table import BigTable, Column, Row

    class One(App):
        def compose(self):
            yield BigTable([Column("a", "A", flex=True)])

        def localize_bindings(self, node):  # what PendantApp does: binding descriptions are i18n ids
            from pendant_tui.app import PendantApp

            PendantApp.localize_bindings(self, node)

    app = One()
    async with app.run_test(size=(40, 10)) as pilot:
        table = app.query_one(BigTable)
        table.rows = [Row(i, (f"row {i}",)) for i in range(20)]
        table.focus()
        await pilot.press("slash", "1", "5")
        box = table.query_one(Input)
        assert box.region.height == 1 and box.styles.border_top[0] in ("", "none")
        assert box.value == "15" and [r.cells[0] for r in table.view] == ["row 15"]
        assert any(b.description == "Filter" for bs in table._bindings.key_to_bindings.values() for b in bs)

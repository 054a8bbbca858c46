"""Positions page (f5): global points, global variables, a job's points and variables, tool and
user frames, and the calibration wizards (docs/points-and-frames.md for what the controller does).

Views (keys 1-5): points, variables, job, tools, user frames, each a BigTable. Enter edits the
selected row in a ParamForm (modal); ``n`` a new point / variable; ``l`` learns the current
position into the selected point (a confirmation when it has values); ``x`` clears it (confirmed);
held ``G`` goes to it (hold-to-run: the app's hold engine re-sends 0x3003 while the key repeats,
a release or any other key stops it); ``c`` makes the selected tool / user frame current; ``k``
opens its calibration wizard. The jog keys jog here as on the Jog page (routed to the same
engine); every page action is off the jog key map.

Binding rule of the kit: the page reads ``store.points.state`` and ``store.state`` and calls the
points domain's intents; every edit is read back from the controller and shown as it answered.
"""

from __future__ import annotations

import logging
import time
from typing import Any

from rich.text import Text
from textual import events, on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Input, Static

from pendant_tui import i18n
from pendant_tui.axes import key_rows, state_layout
from pendant_tui.domains.points import Outcome, Point, Var
from pendant_tui.glyphs import g
from pendant_tui.i18n import t, value_name
from pendant_tui.jog import HoldMotion, JogKey, JogState, jog_keymap
from pendant_tui.widgets.form import ParamForm
from pendant_tui.widgets.table import BigTable, Column, Row
from protocol.models import (
    GlobalPositionSet,
    GlobalVariantSet,
    ModifyValueVar,
    PositionEdit,
    ToolParameter,
    UserAnnotation,
    UserParameter,
)
from screens.base import PendantPage

log = logging.getLogger(__name__)

VIEWS = ("points", "vars", "job", "tools", "users")
FRAME_SHORT = {0: "joint", 1: "base", 2: "tool", 3: "user"}
TOOL_STEPS = 7
USER_STEPS = ("O", "X", "Y")


def fmt(values: list[float] | None, digits: int = 2) -> str:
    if not values:
        return ""
    out = []
    for v in values:
        s = f"{v:.{digits}f}"
        out.append("0" + s[2:] if s.startswith("-0") and float(s) == 0 else s)
    return " ".join(out)


def frame_text(p: Point) -> str:
    word = t("pts.frame." + FRAME_SHORT.get(p.coord, "joint"))
    if p.coord == 3:
        return f"{word} U{p.user or 0} T{p.tool or 0}"
    if p.coord in (1, 2):
        return f"{word} T{p.tool or 0}"
    return word


def var_value_text(v: Var) -> str:
    if v.vtype == 4:
        return v.text or ""
    if v.vtype in (1, 2):
        return str(int(v.value))
    return f"{v.value:g}"


COLUMNS = {
    "points": [Column("name", "Point", "点", 6), Column("frame", "Frame", "坐标系", 12), Column("values", "Values", "数值", 10, flex=True),
               Column("cfg", "Cfg", "形态", 4, "right"), Column("note", "Note", "注释", 14)],
    "vars": [Column("name", "Var", "变量", 6), Column("type", "Type", "类型", 7), Column("value", "Value", "数值", 18),
             Column("note", "Note", "注释", 10, flex=True)],
    "job": [Column("name", "Name", "名称", 6), Column("frame", "Frame/type", "坐标系/类型", 12),
            Column("values", "Values", "数值", 10, flex=True)],
    "tools": [Column("name", "Tool", "工具", 5), Column("cur", "", "", 1), Column("values", "x y z A B C", "x y z A B C", 10, flex=True),
              Column("note", "Note", "注释", 14)],
    "users": [Column("name", "User", "用户", 5), Column("cur", "", "", 1), Column("values", "x y z A B C", "x y z A B C", 10, flex=True),
              Column("note", "Note", "注释", 14)],
}


class EditScreen(ModalScreen[None]):
    """One or more ParamForms over the page; each Apply runs ``apply(form, wire)`` (an async
    callable returning an Outcome with the controller's read-back in ``readback`` as a wire dict).
    Escape closes (an open field editor takes the first escape)."""

    DEFAULT_CSS = """
    EditScreen { align: center middle; }
    EditScreen > Vertical { width: 90%; max-width: 100; height: auto; max-height: 90%; border: heavy $accent; background: $surface; padding: 0 1; }
    EditScreen .es-hint { color: $text-muted; height: auto; }
    """

    BINDINGS = [Binding("escape", "close", show=False)]

    def __init__(self, forms: list[tuple[ParamForm, dict, Any]], hint: str = "", prefill: dict | None = None) -> None:
        super().__init__()
        self.forms = forms
        self.hint = hint
        self.prefill = prefill or {}

    def compose(self) -> ComposeResult:
        with Vertical():
            for form, _current, _apply in self.forms:
                yield form
            yield Static(self.hint, classes="es-hint")

    def on_mount(self) -> None:
        for form, current, _apply in self.forms:
            form.current = current
        for (form_i, path), text in self.prefill.items():
            self.forms[form_i][0].set_field(path, text)
        first = self.forms[0][0]
        rows = first._rows()
        editable = [r for r in rows if not getattr(getattr(r, "desc", None), "fixed", False)]
        (editable or rows)[0].focus()

    def action_close(self) -> None:
        self.dismiss(None)

    @on(ParamForm.Apply)
    async def _apply(self, message: ParamForm.Apply) -> None:
        message.stop()
        for form, _current, apply in self.forms:
            if form is message.form:
                try:
                    out: Outcome = await apply(message.sent)
                except Exception as exc:  # a broken reply must never take the page down
                    log.exception("apply failed")
                    out = Outcome(False, f"{type(exc).__name__}: {exc}")
                if out.ok and isinstance(out.readback, dict):
                    form.applied(out.readback)
                    form.form_error = ""
                else:
                    if isinstance(out.readback, dict):
                        form.applied(out.readback)
                    form.apply_failed(out.reason or t("pts.not_taken"))


class JobPicker(ModalScreen[str | None]):
    """The robot's jobs (0x5532) in a BigTable: enter picks, escape cancels; a name can be typed."""

    DEFAULT_CSS = """
    JobPicker { align: center middle; }
    JobPicker > Vertical { width: 60; max-width: 95%; height: 18; border: heavy $accent; background: $surface; }
    JobPicker Input { height: 1; border: none; padding: 0; }
    """

    BINDINGS = [Binding("escape", "close", show=False)]

    def __init__(self, jobs: list[str]) -> None:
        super().__init__()
        self.jobs = jobs

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Static(t("pts.job.pick"))
            yield BigTable([Column("name", "Job", "作业", 20, flex=True)], empty=t("pts.job.none"), id="job-list")
            yield Input(placeholder=t("pts.job.type"), id="job-name")

    def on_mount(self) -> None:
        table = self.query_one(BigTable)
        table.rows = [Row(j, (j,)) for j in self.jobs]
        table.focus()

    def action_close(self) -> None:
        self.dismiss(None)

    @on(BigTable.Activated)
    def _picked(self, event: BigTable.Activated) -> None:
        event.stop()
        self.dismiss(str(event.key))

    @on(Input.Submitted, "#job-name")
    def _typed(self, event: Input.Submitted) -> None:
        event.stop()
        name = event.value.strip()
        self.dismiss(name or None)


class PositionsPage(PendantPage):
    PAGE_ID = "positions"
    TITLE_KEY = "page.positions"
    WANTS = ("positions",)  # the live position at the top, >= 10 Hz while shown

    BINDINGS = [
        Binding("1", "view('points')", "pts.view.points.short", id="pos.points"),
        Binding("2", "view('vars')", "pts.view.vars.short", id="pos.vars"),
        Binding("3", "view('job')", "pts.view.job.short", id="pos.job"),
        Binding("4", "view('tools')", "pts.view.tools.short", id="pos.tools"),
        Binding("5", "view('users')", "pts.view.users.short", id="pos.users"),
        Binding("l", "learn", "pts.learn.short", id="pos.learn"),
        Binding("n", "new", "pts.new.short", show=False, id="pos.new"),
        Binding("x", "clear", "pts.clear.short", show=False, id="pos.clear"),
        Binding("c", "select_current", "pts.current.short", show=False, id="pos.current"),
        Binding("k", "calibrate", "pts.calibrate.short", show=False, id="pos.calibrate"),
        Binding("o", "open_job", "pts.open_job.short", show=False, id="pos.open_job"),
        Binding("R", "refresh", "pts.refresh.short", show=False, id="pos.refresh"),
        # the calibration wizard's keys (only while it is open)
        Binding("left_square_bracket", "cal_step(-1)", "pts.cal.prev", key_display="[", show=False, id="pos.cal_prev"),
        Binding("right_square_bracket", "cal_step(1)", "pts.cal.next", key_display="]", show=False, id="pos.cal_next"),
        Binding("C", "cal_compute", "pts.cal.compute", show=False, id="pos.cal_compute"),
        Binding("escape", "cal_close", show=False),
    ]

    DEFAULT_CSS = """
    PositionsPage #pos-live { height: 2; padding: 0 1; }
    PositionsPage #pos-tabs { height: 1; padding: 0 1; }
    PositionsPage #pos-body { height: 1fr; padding: 0 1; }
    PositionsPage #pos-cal { height: 1fr; padding: 0 1; display: none; }
    PositionsPage.-cal #pos-cal { display: block; }
    PositionsPage.-cal #pos-body { display: none; }
    PositionsPage #pos-msg { height: 1; padding: 0 1; }
    PositionsPage #pos-msg.-bad { color: $warning; text-style: bold; }
    PositionsPage #pos-msg.-good { color: $success; }
    PositionsPage #pos-legend { height: auto; padding: 0 1; color: $text-muted; }
    """

    def __init__(self) -> None:
        super().__init__()
        self.view = "points"
        self._keys: dict[str, JogKey] = {}
        self._last: dict[str, Any] = {}
        self._loaded: set[str] = set()
        self._cal: dict | None = None  # {"kind": "tool"|"user", "num": n, "step": i}
        self.last_outcome: Outcome | None = None
        self._msg_until = 0.0
        self._selected: dict[str, Any] = {}  # view -> its selected row (one table shows them all)

    # ------------------------------------------------------------------ layout
    def compose_page(self) -> ComposeResult:
        yield Static("", id="pos-live")
        yield Static("", id="pos-tabs")
        # One table for every view (its columns change with the view): a page of five tables took
        # twice as long to open.
        with Vertical(id="pos-body"):
            yield BigTable(COLUMNS[self.view], empty=t("pts.empty." + self.view), id="pos-table")
        yield Static("", id="pos-cal")
        yield Static("", id="pos-msg")
        yield Static("", id="pos-legend")

    def on_mount(self) -> None:
        super().on_mount()
        cfg = getattr(self.app, "config", None)
        self._keys = jog_keymap(cfg.keys if cfg else None)
        if hasattr(self.app, "localize_bindings"):  # the table's own key (/ filter) in the footer
            self.app.localize_bindings(self.table())
        self._show_view(self.view)

    @property
    def domain(self):
        return self.store.points

    def table(self) -> BigTable:
        return self.query_one("#pos-table", BigTable)

    def relabel(self) -> None:
        self._last.clear()
        tbl = self.table()
        tbl.empty = t("pts.empty." + self.view)
        tbl.relabel()
        self.store_changed({"*"})

    def on_screen_resume(self) -> None:
        super().on_screen_resume()
        self._load(self.view, force=True)

    # ------------------------------------------------------------------ loading
    def _load(self, view: str, force: bool = False) -> None:
        store = getattr(self.app, "store", None)
        if store is None or not store.state.connected:
            return
        if view in self._loaded and not force:
            return
        self._loaded.add(view)
        dom = self.domain

        async def run() -> None:
            try:
                if view == "points":
                    await dom.read_points()
                elif view == "vars":
                    await dom.read_vars()
                elif view in ("tools", "users"):
                    await dom.read_frames()
                elif view == "job" and dom.state.job_name:
                    await dom.read_job(dom.state.job_name)
            except Exception as exc:  # never crash on a reply of an odd shape
                log.exception("positions: loading %s", view)
                self._say(f"{type(exc).__name__}: {exc}", bad=True)
            self.store_changed({"*"})

        self.run_worker(run, group=f"load-{view}", exclusive=True)

    def on_store_change(self, changed) -> None:
        if "conn" in changed and self.store.state.live and not self._loaded:
            self._load(self.view)
        elif self.store.state.live and self.view not in self._loaded:
            self._load(self.view)
        self._paint_live()
        self._paint_tabs()
        self._paint_table()
        self._paint_cal()
        self._paint_legend()

    # ------------------------------------------------------------------ painting
    def _live_frame(self) -> tuple[int, list[float] | None]:
        s = self.store.state
        coord = s.coord if s.coord in (0, 1, 2, 3) else 0
        return coord, s.positions.get(1 if coord == 2 else coord)

    def _paint_live(self) -> None:
        s = self.store.state
        coord, vals = self._live_frame()
        rows = state_layout(s, coord)
        head = Text(no_wrap=True, overflow="ellipsis")
        head.append(f"{t('sb.frame')} ", "dim")
        head.append(value_name("coord", s.coord).upper(), "bold cyan")
        head.append(f"  {t('sb.tool')} {s.tool if s.tool is not None else '?'}  {t('sb.user')} {s.user if s.user is not None else '?'}", "")
        target = self.domain.state.goto_target
        if target:
            head.append(f"  {g('sep')} ", "dim")
            head.append(t("pts.going", name=target), "bold reverse green")
        stale = s.stale
        line = Text(no_wrap=True, overflow="ellipsis")
        if vals:
            for ax in rows:
                if ax.index < len(vals):
                    v = vals[ax.index]
                    line.append(f"{ax.name} ", "dim")
                    line.append(f"{(v if abs(v) >= 0.0005 else 0.0):.3f}{'?' if stale else ''}  ", "dim italic" if stale else "bold")
        else:
            line.append(t("pts.no_position"), "dim")
        text = Text.assemble(head, "\n", line)
        key = text.plain
        if key != self._last.get("live"):
            self._last["live"] = key
            self.query_one("#pos-live", Static).update(text)

    def _paint_tabs(self) -> None:
        text = Text(no_wrap=True, overflow="ellipsis")
        for i, v in enumerate(VIEWS, start=1):
            label = f" {i} {t('pts.view.' + v + '.short')} "
            text.append(label, "bold reverse" if v == self.view else "")
            text.append(" ")
        dom = self.domain.state
        if self.view == "job":
            text.append(f"{g('sep')} {t('pts.job.shown', job=dom.job_name) if dom.job_name else t('pts.job.none_open')}", "dim")
            if dom.job_name and self.domain.job_running():
                text.append(" " + t("pts.job.running_ro"), "bold yellow")
        if dom.pt_busy:
            text.append(f" {g('ellipsis')} {t('pts.reading')}", "dim")
        if dom.pt_problems:
            text.append(f"  {t('pts.problems', n=len(dom.pt_problems))}", "yellow")
        if text.plain != self._last.get("tabs"):
            self._last["tabs"] = text.plain
            self.query_one("#pos-tabs", Static).update(text)

    def _rows(self, view: str) -> list[Row]:
        st = self.domain.state
        s = self.store.state
        style = "dim" if s.stale else ""
        if view == "points":
            return [Row(p.name, (p.name, frame_text(p), fmt(p.values), str(p.configuration), p.note), style)
                    for p in sorted(st.gpoints.values(), key=lambda p: p.name)]
        if view == "vars":
            return [Row(v.name, (v.name, t("pts.vtype." + str(v.vtype)), var_value_text(v), v.note), style, v.text or "")
                    for v in sorted(st.gvars.values(), key=lambda v: (v.vtype, v.name))]
        if view == "job":
            out = [Row(p.name, (p.name, t("pts.frame." + FRAME_SHORT.get(p.coord, "joint")), fmt(p.values)), style)
                   for p in sorted(st.job_points.values(), key=lambda p: p.name)]
            out += [Row(v.name, (v.name, t("pts.vtype." + str(v.vtype)), var_value_text(v)), style)
                    for v in sorted(st.job_vars.values(), key=lambda v: (v.vtype, v.name))]
            return out
        if view == "tools":
            rows = []
            for n in range(10):
                f = st.tools.get(n)
                cur = g("marker") if s.tool == n else ""
                vals = fmt(f.values) if f and f.values is not None else "?"
                rows.append(Row(n, (f"T{n}", cur, vals, f.note if f else ""), "bold" if s.tool == n else style))
            return rows
        rows = []
        for n in range(10):
            f = st.users.get(n)
            cur = g("marker") if s.user == n else ""
            if n == 0:
                vals = t("pts.user.base")
            elif f is None:
                vals = "?"
            else:
                vals = fmt(f.values) if f.defined and f.values else t("pts.user.undefined")
            rows.append(Row(n, (f"U{n}", cur, vals, f.note if f else ""), "bold" if s.user == n else style))
        return rows

    def _paint_table(self) -> None:
        rows = self._rows(self.view)
        tbl = self.table()
        if rows != tbl.rows:
            tbl.rows = rows

    def _paint_legend(self) -> None:
        k = self.key_for
        items = [("enter", t("pts.edit.short"))]
        if self.view == "points":
            items += [(k("pos.learn"), t("pts.learn.short")), ("G", t("pts.goto.short")), (k("pos.new"), t("pts.new.short")),
                      (k("pos.clear"), t("pts.clear.short"))]
        elif self.view == "vars":
            items += [(k("pos.new"), t("pts.new.short"))]
        elif self.view == "job":
            items += [(k("pos.open_job"), t("pts.open_job.short")), (k("pos.learn"), t("pts.learn.short")),
                      (k("pos.new"), t("pts.new_job_point"))]
        else:
            items += [(k("pos.current"), t("pts.current.short")), (k("pos.calibrate"), t("pts.calibrate.short"))]
        items += [("/", t("table.filter")), (k("pos.refresh"), t("pts.refresh.short")), ("q..j", t("pts.jog_keys"))]
        if self._cal is not None:
            items = [(k("pos.learn"), t("pts.cal.record")), ("[ ]", t("pts.cal.steps")), (k("pos.cal_compute"), t("pts.cal.compute")),
                     ("esc", t("pts.cal.close")), ("q..j", t("pts.jog_keys"))]
        text = Text()
        room = max(20, (self.size.width or 80) - 2)
        used = 0
        for i, (key, label) in enumerate(items):
            need = len(key) + 1 + i18n_cells(label)
            if i:
                sep = "\n" if used + 2 + need > room else "  "
                text.append(sep)
                used = 0 if sep == "\n" else used + 2
            text.append(key, "bold")
            text.append(" " + label)
            used += need
        if text.plain != self._last.get("legend"):
            self._last["legend"] = text.plain
            self.query_one("#pos-legend", Static).update(text)

    def _say(self, text: str, bad: bool = False, good: bool = False, secs: float = 6.0) -> None:
        w = self.query_one("#pos-msg", Static)
        w.update(Text(text, no_wrap=True, overflow="ellipsis"))
        w.set_class(bad, "-bad")
        w.set_class(good, "-good")
        self._msg_until = time.monotonic() + secs
        self._last["msg"] = text

    @property
    def message(self) -> str:
        return str(self._last.get("msg", ""))

    def _why(self, reason: str, name: str = "") -> str:
        if reason.startswith("pts."):
            return t(reason, name=name)
        return t(reason, key=t("pts.on_jog_page"), secs="?")

    # ------------------------------------------------------------------ views
    def _show_view(self, view: str) -> None:
        tbl = self.table()
        if view != self.view or tbl.columns != COLUMNS[view]:
            self._selected[self.view] = tbl.selected_key
            tbl.clear_filter()
            self.view = view
            tbl.columns = list(COLUMNS[view])
            tbl.empty = t("pts.empty." + view)
            tbl.selected_key = self._selected.get(view)
            tbl.relabel()
        self._paint_tabs()
        self._paint_table()
        self._paint_legend()
        self.table().focus()

    def action_view(self, view: str) -> None:
        if view not in VIEWS:
            return
        self._cal_close()
        self._show_view(view)
        self._load(view)
        if view == "job" and not self.domain.state.job_name:
            self.action_open_job()

    def action_refresh(self) -> None:
        self._load(self.view, force=True)

    def selected(self) -> Any:
        return self.table().selected_key

    # ------------------------------------------------------------------ jog keys and held go-to
    def _typing(self) -> bool:
        return isinstance(self.focused, Input)

    def hold_motion(self, event: events.Key) -> HoldMotion | None:
        """What a held key moves here (the app feeds it to its one hold-to-run engine): a jog key
        jogs its axis as on the Jog page; ``G`` goes to the selected global point (0x3003,
        re-sent while held; released or any other key: the jog stop). None: not a hold key."""
        if self.app.screen is not self or self.too_small or self._typing():
            return None
        app = self.app
        jk = self._keys.get(event.key)
        if jk is not None:
            return self.jog_motion(key_rows(state_layout(self.store.state), "robot").get(jk.axis), jk.direction)
        if event.key != "G" or self.view != "points" or self._cal is not None:
            return None
        name = self.selected()
        dom = self.domain
        reason = "pts.err.none_selected" if name is None else dom.goto_refusal(str(name))
        target = str(name or "")
        return HoldMotion(
            t("pts.goto.name", name=target),
            lambda: dom.goto_send(target),
            dom.goto_stop,
            key=("goto", target),
            blocked=reason,
            check=lambda: _goto_check(app),
        )

    def hold_fed(self, motion) -> None:
        """After the engine took the key: say why it cannot move (unless the latch says more)."""
        reason = motion.blocked
        if reason is not None and self.app.jog.state is not JogState.LATCHED:
            self._say(self._why(reason, str(self.selected() or "")), bad=True, secs=3.0)

    def stopped(self) -> None:
        self._say(t("jog.stopped"), secs=2.0)

    # ------------------------------------------------------------------ actions: points
    def _confirm(self, question: str, on_yes, key: str = "") -> None:
        """The kit's one confirmation (app.confirm: y confirms, it is logged); cancelled: said here."""
        self.app.confirm(question, on_yes, on_no=lambda: self._say(t("pts.cancelled"), secs=3.0))

    def _run(self, coro, done=None) -> None:
        async def run() -> None:
            try:
                out = await coro
            except Exception as exc:
                log.exception("positions: intent failed")
                out = Outcome(False, f"{type(exc).__name__}: {exc}")
            self.last_outcome = out
            if done is not None:
                done(out)
            self.store_changed({"*"})

        self.run_worker(run, group="intent")

    def _report(self, ok_text: str):
        def done(out: Outcome) -> None:
            if out.ok:
                self._say(ok_text, good=True)
            else:
                self._say(t("pts.refused", reason=out.reason), bad=True, secs=10.0)

        return done

    def action_learn(self) -> None:
        if self._cal is not None:
            self._cal_record()
            return
        if self.view == "job":
            return self._learn_job_point()
        if self.view != "points":
            self._say(t("pts.learn.where"), secs=3.0)
            return
        name = self.selected()
        if name is None:
            self._say(t("pts.err.none_selected"), bad=True)
            return
        if self.domain.learn_values() is None or self.store.state.stale:
            self._say(t("pts.err.no_position"), bad=True)
            return
        dom = self.domain

        def go() -> None:
            self._run(dom.learn_point(str(name)), self._report(t("pts.learned", name=name)))

        pt = dom.state.gpoints.get(str(name))
        if pt is not None and pt.defined:
            self._confirm(t("pts.confirm.overwrite", name=name), go, "l")
        else:
            go()

    def _learn_job_point(self) -> None:
        dom = self.domain
        name = self.selected()
        if not dom.state.job_name:
            self._say(t("pts.err.no_job"), bad=True)
            return
        if name not in dom.state.job_points:
            self._say(t("pts.err.none_selected"), bad=True)
            return
        got = dom.learn_values()
        if got is None or self.store.state.stale:
            self._say(t("pts.err.no_position"), bad=True)
            return
        coord, values = got
        self._confirm(t("pts.confirm.overwrite_job", name=name, job=dom.state.job_name),
                      lambda: self._run(dom.set_job_point(str(name), coord, values), self._report(t("pts.learned", name=name))), "l")

    def action_clear(self) -> None:
        if self.view != "points":
            return
        name = self.selected()
        if name is None:
            return
        dom = self.domain
        self._confirm(t("pts.confirm.clear", name=name), lambda: self._run(dom.clear_point(str(name)), self._report(t("pts.cleared", name=name))), "x")

    def next_free_point(self) -> str:
        used = set(self.domain.state.gpoints)
        for i in range(1, 10000):
            if f"GP{i:04d}" not in used:
                return f"GP{i:04d}"
        return "GP9999"

    def action_new(self) -> None:
        if self.view == "points":
            self._edit_point(None)
        elif self.view == "vars":
            self._edit_var(None)
        elif self.view == "job":
            self._new_job_point()

    def _new_job_point(self) -> None:
        """n in the job view: a new point of the job (0x3124) at the current position."""
        dom = self.domain
        if not dom.state.job_name:
            self._say(t("pts.err.no_job"), bad=True)
            return
        got = dom.learn_values()
        if got is None or self.store.state.stale:
            self._say(t("pts.err.no_position"), bad=True)
            return
        used = set(dom.state.job_points)
        name = next((f"P{i:04d}" for i in range(1, 10000) if f"P{i:04d}" not in used), None)
        if name is None:
            return
        coord, values = got
        self._run(dom.set_job_point(name, coord, values, insert=True), self._report(t("pts.learned", name=name)))

    @on(BigTable.Activated)
    def _activated(self, event: BigTable.Activated) -> None:
        event.stop()
        self.action_edit()

    def action_edit(self) -> None:
        key = self.selected()
        if key is None and self.view not in ("points", "vars"):
            return
        if self.view == "points":
            self._edit_point(key)
        elif self.view == "vars":
            self._edit_var(key)
        elif self.view == "job":
            self._edit_job(key)
        elif self.view == "tools":
            self._edit_tool(int(key))
        elif self.view == "users":
            self._edit_user(int(key))

    def _edit_point(self, name: str | None) -> None:
        dom = self.domain
        s = self.store.state
        robot = s.robot
        pt = dom.state.gpoints.get(name) if name else None

        def wire(p: Point | None) -> dict:
            if p is None or not p.defined:
                return {}
            return {"robot": robot, "posName": p.name, "coord": p.coord, "pos": list(p.values[:6] if p.coord else p.values),
                    "note": p.note, "configuration": p.configuration, "tool": p.tool, "user": p.user}

        async def apply(sent: dict) -> Outcome:
            out = await dom.set_point(sent)
            if isinstance(out.readback, Point):
                out.readback = wire(out.readback) or {**sent, "pos": []}
            return out

        fixed = {"robot": robot}
        prefill = {}
        if name:
            fixed["posName"] = name
        else:
            prefill[(0, "posName")] = self.next_free_point()
            got = dom.learn_values()
            if got is not None:
                prefill[(0, "coord")] = str(got[0])
                prefill[(0, "pos")] = fmt(got[1], 3)
                if got[0]:
                    prefill[(0, "tool")] = str(s.tool or 0)
                if got[0] == 3:
                    prefill[(0, "user")] = str(s.user or 0)
        title = t("pts.form.point", name=name) if name else t("pts.form.new_point")
        form = ParamForm(GlobalPositionSet, fixed=fixed, title=title)
        self.app.push_screen(EditScreen([(form, wire(pt), apply)], t("pts.form.hint"), prefill))

    def _edit_var(self, name: str | None) -> None:
        dom = self.domain
        v = dom.state.gvars.get(name) if name else None

        def wire(x: Var | None) -> dict:
            if x is None:
                return {}
            d = {"varName": x.name, "varType": x.vtype, "varNote": x.note}
            if x.vtype == 4:
                d["varString"] = x.text or ""
            else:
                d["varValue"] = x.value
            return d

        async def apply(sent: dict) -> Outcome:
            out = await dom.set_var(sent)
            if isinstance(out.readback, Var):
                out.readback = wire(out.readback)
            return out

        if v is not None:
            only = ("varString", "varNote") if v.vtype == 4 else ("varValue", "varNote")
            form = ParamForm(GlobalVariantSet, fixed={"varName": v.name, "varType": v.vtype}, only=only, title=t("pts.form.var", name=v.name))
            prefill = {}
        else:
            form = ParamForm(GlobalVariantSet, title=t("pts.form.new_var"))
            used = set(dom.state.gvars)
            free = next((f"GI{i:03d}" for i in range(1, 1000) if f"GI{i:03d}" not in used), "GI999")
            prefill = {(0, "varName"): free, (0, "varType"): "2"}  # an int: the most common; both editable
        self.app.push_screen(EditScreen([(form, wire(v), apply)], t("pts.form.hint"), prefill))

    def _edit_job(self, key: Any) -> None:
        dom = self.domain
        st = dom.state
        if dom.job_running():
            self._say(t("pts.err.job_running", job=st.job_name), bad=True)
            return
        if key in st.job_points:
            p = st.job_points[key]

            async def apply_p(sent: dict) -> Outcome:
                rp = sent.get("robotpos", {})
                out = await dom.set_job_point(str(key), int(rp.get("ctype", 0)), list(rp.get("data", [])))
                if isinstance(out.readback, Point):
                    out.readback = {"robotpos": {"key": key, "ctype": out.readback.coord, "data": out.readback.values}}
                return out

            form = ParamForm(PositionEdit, fixed={"robotpos.key": key}, only=("robotpos.ctype", "robotpos.data"),
                             title=t("pts.form.job_point", name=key, job=st.job_name))
            cur = {"robotpos": {"key": key, "ctype": p.coord, "data": p.values}}
            self.app.push_screen(EditScreen([(form, cur, apply_p)], t("pts.form.hint")))
        elif key in st.job_vars:
            v = st.job_vars[key]

            async def apply_v(sent: dict) -> Outcome:
                out = await dom.set_job_var(sent)
                if isinstance(out.readback, Var):
                    out.readback = {"varName": v.name, "varType": v.vtype, "varValue": out.readback.value}
                return out

            form = ParamForm(ModifyValueVar, fixed={"varName": v.name, "varType": v.vtype}, only=("varValue",),
                             title=t("pts.form.job_var", name=key, job=st.job_name))
            self.app.push_screen(EditScreen([(form, {"varName": v.name, "varType": v.vtype, "varValue": v.value}, apply_v)], t("pts.form.hint")))

    def _edit_tool(self, n: int) -> None:
        dom = self.domain
        f = dom.state.tools.get(n)
        keys = ("x", "y", "z", "A", "B", "C")
        cur = {"toolNum": n, "tool": {"note": f.note if f else "", **dict(zip(keys, f.values or [0.0] * 6))}} if f else {}

        async def apply(sent: dict) -> Outcome:
            out = await dom.set_tool(sent)
            return out

        form = ParamForm(ToolParameter, fixed={"toolNum": n}, title=t("pts.form.tool", n=n))
        self.app.push_screen(EditScreen([(form, cur, apply)], t("pts.form.hint")))

    def _edit_user(self, n: int) -> None:
        if n == 0:
            self._say(t("pts.user.base_fixed"), bad=True)
            return
        dom = self.domain
        f = dom.state.users.get(n)

        async def apply_pos(sent: dict) -> Outcome:
            out = await dom.set_user(n, list(sent.get("pos", [])))
            return out

        async def apply_note(sent: dict) -> Outcome:
            t0 = time.time()
            await dom.ask("USERANNOTATION_SET", sent)
            back = await dom.ask("USERANNOTATION_INQUIRE", {"userNum": n})
            refusals = dom._errors_since(t0)
            return Outcome(not refusals and isinstance(back, dict), "; ".join(refusals), readback=back)

        pos_form = ParamForm(UserParameter, fixed={"userNum": n}, title=t("pts.form.user", n=n))
        note_form = ParamForm(UserAnnotation, fixed={"userNum": n}, only=("note",), title="")
        cur_pos = {"userNum": n, "pos": f.values} if f and f.defined and f.values else {}
        cur_note = {"userNum": n, "note": f.note if f else ""}
        self.app.push_screen(EditScreen([(pos_form, cur_pos, apply_pos), (note_form, cur_note, apply_note)], t("pts.form.hint")))

    # ------------------------------------------------------------------ actions: jobs, frames
    def action_open_job(self) -> None:
        if self.view != "job":
            return
        dom = self.domain

        async def run() -> None:
            jobs = await dom.read_jobs()

            def picked(name: str | None) -> None:
                if name:
                    self._run(dom.read_job(name), lambda out: None if out.ok else self._say(t("pts.refused", reason=out.reason), bad=True))

            self.app.push_screen(JobPicker(jobs), picked)

        self.run_worker(run, group="jobs", exclusive=True)

    def action_select_current(self) -> None:
        key = self.selected()
        if key is None:
            return
        if self.view == "tools":
            self.store.set_tool(int(key))
            self._say(t("pts.current.tool", n=key), good=True)
        elif self.view == "users":
            f = self.domain.state.users.get(int(key))
            if int(key) and f is not None and not f.defined:
                self._say(t("pts.err.user_undefined", n=key), bad=True)
                return
            self.store.set_user(int(key))
            self._say(t("pts.current.user", n=key), good=True)

    # ------------------------------------------------------------------ calibration wizard
    def action_calibrate(self) -> None:
        if self.view not in ("tools", "users"):
            return
        n = self.selected()
        if n is None or int(n) == 0:
            self._say(t("pts.cal.not_zero"), bad=True)
            return
        kind = "tool" if self.view == "tools" else "user"
        self._cal = {"kind": kind, "num": int(n), "step": 0, "result": None}
        self.add_class("-cal")
        dom = self.domain
        self._run(dom.tool_marks(int(n)) if kind == "tool" else dom.user_marks(int(n)), lambda _out: self._paint_cal())
        self._paint_cal()
        self._paint_legend()

    def _cal_close(self) -> None:
        if self._cal is not None:
            self._cal = None
            self.remove_class("-cal")
            self._last.pop("cal", None)
            self._paint_legend()
            self.table().focus()

    def action_cal_close(self) -> None:
        self._cal_close()

    def action_cal_step(self, delta: int) -> None:
        if self._cal is None:
            return
        steps = TOOL_STEPS if self._cal["kind"] == "tool" else len(USER_STEPS)
        self._cal["step"] = (self._cal["step"] + delta) % steps
        self._paint_cal()

    def _marks(self) -> list[bool]:
        cal = self._cal
        st = self.domain.state
        if cal["kind"] == "tool":
            return [bool(m) for m in st.tool_marks.get(cal["num"], [0] * 7)]
        m = st.user_marks.get(cal["num"], {})
        return [bool(m.get(w)) for w in USER_STEPS]

    def _cal_record(self) -> None:
        cal = self._cal
        dom = self.domain
        n, step = cal["num"], cal["step"]
        name = str(step) if cal["kind"] == "tool" else USER_STEPS[step]

        def done(out: Outcome) -> None:
            if out.ok:
                self._say(t("pts.cal.recorded", point=name), good=True)
                marks = self._marks()
                nxt = next((i for i in range(len(marks)) if not marks[i]), None)
                if self._cal is not None and nxt is not None:
                    self._cal["step"] = nxt
            else:
                self._say(t("pts.refused", reason=out.reason), bad=True, secs=10.0)
            self._paint_cal()

        coro = dom.record_tool_point(n, step) if cal["kind"] == "tool" else dom.record_user_point(n, name)
        self._run(coro, done)

    def action_cal_compute(self) -> None:
        cal = self._cal
        if cal is None:
            return
        dom = self.domain
        n, kind = cal["num"], cal["kind"]

        def done(out: Outcome) -> None:
            info = out.readback if isinstance(out.readback, dict) else {}
            result = info.get("result") or {}
            if self._cal is not None:
                self._cal["result"] = result
            self._paint_cal()
            if not out.ok:
                self._say(t("pts.cal.failed", reason=out.reason), bad=True, secs=15.0)
                return
            old = info.get("old")
            if kind == "tool":
                tool = result.get("tool") or {}
                vals = fmt([float(tool.get(k, 0)) for k in ("x", "y", "z", "A", "B", "C")], 3)
                question = t("pts.cal.keep_tool", n=n, values=vals, error=f"{float(result.get('error') or 0):.3f}",
                             max=f"{float(result.get('maxError') or 0):.3f}")
                restore = (lambda: dom.restore_tool(n, old)) if old else None
            else:
                question = t("pts.cal.keep_user", n=n, values=fmt(result.get("pos") or [], 3),
                             angle=f"{float(result.get('xyAngle') or 0):.2f}")
                restore = lambda: dom.restore_user(n, old)  # noqa: E731

            def keep() -> None:  # the controller already holds the new values
                self._say(t("pts.cal.applied", what=f"{'T' if kind == 'tool' else 'U'}{n}"), good=True, secs=10.0)
                self._cal_close()
                self._load("tools" if kind == "tool" else "users", force=True)

            def decline() -> None:
                if restore is None:
                    self._say(t("pts.cal.no_old"), bad=True)
                    return
                self._run(restore(), self._report(t("pts.cal.declined", what=f"{'T' if kind == 'tool' else 'U'}{n}")))

            self.app.confirm(question, keep, on_no=decline)

        self._run(dom.calibrate_tool(n) if kind == "tool" else dom.calibrate_user(n), done)

    def _paint_cal(self) -> None:
        cal = self._cal
        if cal is None:
            return
        marks = self._marks()
        kind, n, step = cal["kind"], cal["num"], cal["step"]
        text = Text()
        text.append(t("pts.cal.title_" + kind, n=n) + "\n", "bold")
        names = [str(i) for i in range(TOOL_STEPS)] if kind == "tool" else list(USER_STEPS)
        for i, name in enumerate(names):
            here = i == step
            mark = "x" if marks[i] else " "
            line = f"{g('marker') if here else ' '} [{mark}] {name}: {t(f'pts.cal.{kind}.{name}')}"
            text.append(line + "\n", "bold reverse" if here else ("" if marks[i] else "dim"))
        result = cal.get("result")
        if result:
            if result.get("result"):
                if kind == "tool":
                    text.append(t("pts.cal.result_tool", error=f"{float(result.get('error') or 0):.3f}",
                                  max=f"{float(result.get('maxError') or 0):.3f}"), "green")
                else:
                    text.append(t("pts.cal.result_user", angle=f"{float(result.get('xyAngle') or 0):.2f}"), "green")
            else:
                text.append(t("pts.cal.failed", reason=result.get("reason") or "?"), "bold yellow")
        else:
            text.append(t("pts.cal.hint", key=self.key_for("pos.learn"), compute=self.key_for("pos.cal_compute")), "dim")
        if text.plain != self._last.get("cal"):
            self._last["cal"] = text.plain
            self.query_one("#pos-cal", Static).update(text)


def _goto_check(app) -> str | None:
    """While a go-to is held: the reasons that stop it at once (besides the engine's own)."""
    store = app.store
    if store is None or not store.state.connected:
        return "why.disconnected"
    s = store.state
    if s.mode != 0:
        return "why.not_teach"
    if s.servo != 3:
        return "why.servo_not_running"
    return None


def i18n_cells(text: str) -> int:
    from rich.cells import cell_len

    return cell_len(text)


STRINGS: dict[str, tuple[str, str]] = {
    "pts.view.points.short": ("Points", "全局点"),
    "pts.view.vars.short": ("Variables", "变量"),
    "pts.view.job.short": ("Job", "作业"),
    "pts.view.tools.short": ("Tools", "工具"),
    "pts.view.users.short": ("User frames", "用户坐标"),
    "act.pos.view": ("Positions: show a view", "位置：切换视图"),
    "pts.learn.short": ("learn", "示教"),
    "pts.new.short": ("new", "新建"),
    "pts.new_job_point": ("new point here", "在此新建点"),
    "pts.clear.short": ("clear", "清除"),
    "pts.edit.short": ("edit", "编辑"),
    "pts.goto.short": ("(hold) go to", "（按住）移到"),
    "pts.goto.name": ("go to {name}", "移到 {name}"),
    "pts.going": ("going to {name}", "正在移到 {name}"),
    "pts.current.short": ("make current", "设为当前"),
    "pts.calibrate.short": ("calibrate", "标定"),
    "pts.open_job.short": ("choose job", "选择作业"),
    "pts.refresh.short": ("re-read", "重新读取"),
    "pts.jog_keys": ("jog", "点动"),
    "pts.frame.joint": ("joint", "关节"),
    "pts.frame.base": ("base", "基座"),
    "pts.frame.tool": ("tool", "工具"),
    "pts.frame.user": ("user", "用户"),
    "pts.vtype.1": ("bool", "布尔"),
    "pts.vtype.2": ("int", "整数"),
    "pts.vtype.3": ("double", "实数"),
    "pts.vtype.4": ("string", "字符串"),
    "pts.empty.points": ("No global points yet: n makes one, l learns the current position into the selected one.",
                         "还没有全局点：n 新建，l 把当前位置示教到所选点。"),
    "pts.empty.vars": ("No global variables yet: n makes one.", "还没有全局变量：n 新建。"),
    "pts.empty.job": ("No job shown: o chooses one.", "未显示作业：o 选择作业。"),
    "pts.empty.tools": ("Reading the tools...", "正在读取工具……"),
    "pts.empty.users": ("Reading the user frames...", "正在读取用户坐标……"),
    "pts.no_position": ("position not known yet", "位置未知"),
    "pts.reading": ("reading", "读取中"),
    "pts.problems": ("{n} unreadable answer part(s), see the log", "{n} 处应答无法读取，见日志"),
    "pts.job.shown": ("job {job}", "作业 {job}"),
    "pts.job.none_open": ("no job chosen (o)", "未选择作业（o）"),
    "pts.job.running_ro": ("running: read-only", "运行中：只读"),
    "pts.job.pick": ("Choose a job (enter), or type its name below:", "选择作业（回车），或在下面输入名称："),
    "pts.job.none": ("The controller lists no jobs.", "控制器没有作业。"),
    "pts.job.type": ("job name", "作业名"),
    "pts.user.base": ("the base frame", "基座坐标系"),
    "pts.user.undefined": ("not defined", "未定义"),
    "pts.user.base_fixed": ("User frame 0 is the base frame: it cannot be changed.", "用户坐标 0 是基座坐标系，不能修改。"),
    "pts.on_jog_page": ("its key on the Jog page (f2)", "点动页面（f2）上的对应键"),
    "pts.err.none_selected": ("No point selected.", "未选择点。"),
    "pts.learn.where": ("l learns into a global point (view 1) or a job point (view 3).", "l 示教到全局点（视图 1）或作业点（视图 3）。"),
    "pts.confirm.overwrite": ("Overwrite {name} with the current position?", "用当前位置覆盖 {name}？"),
    "pts.confirm.overwrite_job": ("Overwrite {name} of job {job} with the current position?", "用当前位置覆盖作业 {job} 的 {name}？"),
    "pts.confirm.clear": ("Clear global point {name}? Its values and note are lost.", "清除全局点 {name}？其数值和注释将丢失。"),
    "pts.cancelled": ("Cancelled: nothing was changed.", "已取消：未做任何修改。"),
    "pts.learned": ("{name}: the controller holds the current position now.", "{name}：控制器已保存当前位置。"),
    "pts.cleared": ("{name} cleared.", "{name} 已清除。"),
    "pts.refused": ("Not done: {reason}", "未完成：{reason}"),
    "pts.not_taken": ("the controller did not take it", "控制器未接受"),
    "pts.current.tool": ("Tool {n} asked to be the current tool.", "已请求将工具 {n} 设为当前工具。"),
    "pts.current.user": ("User frame {n} asked to be the current user frame.", "已请求将用户坐标 {n} 设为当前。"),
    "pts.form.point": ("Global point {name}", "全局点 {name}"),
    "pts.form.new_point": ("New global point (the current position is filled in)", "新建全局点（已填入当前位置）"),
    "pts.form.var": ("Global variable {name}", "全局变量 {name}"),
    "pts.form.new_var": ("New global variable", "新建全局变量"),
    "pts.form.job_point": ("Point {name} of job {job}", "作业 {job} 的点 {name}"),
    "pts.form.job_var": ("Variable {name} of job {job}", "作业 {job} 的变量 {name}"),
    "pts.form.tool": ("Tool {n}", "工具 {n}"),
    "pts.form.user": ("User frame {n}", "用户坐标 {n}"),
    "pts.form.hint": ("enter edits a row, ctrl+s applies (read back from the controller), esc closes.",
                      "回车编辑一行，ctrl+s 应用（从控制器读回），esc 关闭。"),
    "pts.cal.prev": ("Calibration: previous point", "标定：上一点"),
    "pts.cal.next": ("Calibration: next point", "标定：下一点"),
    "pts.cal.compute": ("compute", "计算"),
    "pts.cal.record": ("record this point", "记录此点"),
    "pts.cal.steps": ("point", "选点"),
    "pts.cal.close": ("close", "关闭"),
    "pts.cal.not_zero": ("Choose tool / user frame 1-9: number 0 is the flange / base and is not calibrated.",
                         "请选择 1-9 号：0 号是法兰 / 基座，不标定。"),
    "pts.cal.title_tool": ("Tool {n}: calibration by 7 points (jog between the points with the jog keys)",
                           "工具 {n}：七点标定（用点动键在各点之间移动）"),
    "pts.cal.title_user": ("User frame {n}: calibration by 3 points (jog between the points with the jog keys)",
                           "用户坐标 {n}：三点标定（用点动键在各点之间移动）"),
    "pts.cal.tool.0": ("tool tip on a fixed spot, orientation 1", "工具尖端对准固定点，姿态 1"),
    "pts.cal.tool.1": ("the same spot, orientation 2", "同一点，姿态 2"),
    "pts.cal.tool.2": ("the same spot, orientation 3", "同一点，姿态 3"),
    "pts.cal.tool.3": ("the same spot, orientation 4", "同一点，姿态 4"),
    "pts.cal.tool.4": ("the same spot, in the orientation the tool frame should have", "同一点，工具坐标系应有的姿态"),
    "pts.cal.tool.5": ("from point 4 straight along the wanted tool +X", "从第 4 点沿期望的工具 +X 直线移动"),
    "pts.cal.tool.6": ("from point 4 straight along the wanted tool +Z", "从第 4 点沿期望的工具 +Z 直线移动"),
    "pts.cal.user.O": ("the origin of the frame", "坐标系原点"),
    "pts.cal.user.X": ("a point on the +X axis (at least 10 mm from O)", "+X 轴上的一点（距原点至少 10 mm）"),
    "pts.cal.user.Y": ("a point on the +Y side of the XY plane", "XY 平面 +Y 侧的一点"),
    "pts.cal.hint": ("{key} records the marked point with the robot where it is now; {compute} computes when all are recorded.",
                     "{key} 以机器人当前位置记录所选点；全部记录后 {compute} 计算。"),
    "pts.cal.recorded": ("Point {point} recorded.", "点 {point} 已记录。"),
    "pts.cal.failed": ("Calibration refused: {reason}", "标定被拒绝：{reason}"),
    "pts.cal.result_tool": ("Result: RMS error {error} mm, largest {max} mm.", "结果：均方根误差 {error} mm，最大 {max} mm。"),
    "pts.cal.result_user": ("Result: angle between O->X and O->Y {angle} deg.", "结果：O->X 与 O->Y 夹角 {angle} 度。"),
    "pts.cal.keep_tool": ("Apply the calibrated tool {n} = {values} (RMS error {error} mm, largest {max} mm)?",
                          "应用标定结果 工具 {n} = {values}（均方根误差 {error} mm，最大 {max} mm）？"),
    "pts.cal.keep_user": ("Apply the calibrated user frame {n} = {values} (O->X / O->Y angle {angle} deg)?",
                          "应用标定结果 用户坐标 {n} = {values}（O->X 与 O->Y 夹角 {angle} 度）？"),
    "pts.cal.applied": ("{what}: calibrated values applied.", "{what}：已应用标定结果。"),
    "pts.cal.declined": ("{what}: the old values were written back.", "{what}：已写回原来的数值。"),
    "pts.cal.no_old": ("The old values could not be read: the calibrated values stay.", "无法读取原来的数值：保留标定结果。"),
}
for _k, _v in STRINGS.items():
    i18n.STRINGS.setdefault(_k, _v)

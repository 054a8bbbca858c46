"""Program editor: a job's listing as the controller holds it, taught, edited and run by keyboard.

Reached from the Programs page (``await EditorPage.open(job, robot)`` on the page once it is
shown: ``await app.switch_mode("editor"); await app.screen.open(job, robot)``) or from ctrl+p
"Open the Program editor page" (it asks for the job's name). State and intents are the editor
domain's (``store.editor``, pendant_tui/domains/editor.py); this page only shows them.

The listing is a BigTable (virtual: a 10,000-line job costs what a screenful does): line numbers
NOP = 1 .. END, commented lines dimmed with their ``//``, the cursor line, the running line
marked live (the core's ``state.job``/``state.line``, from 0x3501/0x3504) and followed unless the
operator moved the cursor (ctrl+f follows again, and puts the cursor on it). The detail panel of a motion line (point,
frame, values, parameters) sits beside the listing from 120 columns, under it below.

Jog keys work here as on the Jog page (the app asks ``hold_motion`` first), so the
page's own keys stay off q/a w/s e/d r/f t/g y/h u/j and z: ``l`` teaches (learns) a point.

Running: the run line under the head shows the controller's run order (``R`` toggles it,
0x2403/0x2406), the speed (``+``/``-``, the one speed 0x2601) and the cycles (``#``). In run mode
``o`` runs and ``O`` steps from the cursor; in teach mode a held ``o`` is the trial run.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import tempfile
import time
from typing import Any

from rich.text import Text
from textual import events, on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Input, OptionList, Static
from textual.widgets.option_list import Option

from pendant_tui import i18n
from pendant_tui.axes import key_rows, state_layout
from pendant_tui.glyphs import g
from pendant_tui.i18n import t, value_name
from pendant_tui.jog import HoldMotion, JogKey, jog_keymap
from pendant_tui.widgets.confirm import Confirm
from pendant_tui.widgets.form import ParamForm
from pendant_tui.widgets.status_bar import speed_text
from pendant_tui.widgets.table import BigTable, Column, Row
from protocol.instructions import Instruction, ListingError
from protocol.jobcheck import PROBLEM_TEXTS, Problem
from protocol.jobedit import EDIT_ERROR_TEXTS, format_listing, listing_lines, number_problem
from protocol.models.base import PayloadError
from protocol.models.teach import TeachMotion
from screens.base import PendantPage

WIDE = 120  # columns from which the detail panel sits beside the listing

#: The instructions the insert list offers: a template line each (edited before it is sent).
TEMPLATES: tuple[str, ...] = (
    "MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10",
    "MOVL P0001 V=100mm/s PL=0 ACC=10 DEC=10",
    "MOVC P0001 V=100mm/s PL=0 ACC=10 DEC=10",
    "MOVCA P0001 V=100mm/s PL=0 ACC=10 DEC=10",
    "IMOV P0001 V=100mm/s PL=0 ACC=10 DEC=10",
    "MOVS P0001 V=100mm/s PL=0 ACC=10 DEC=10",
    "DOUT OT#(1) ON",
    "DIN B001 IN#(1)",
    "AOUT AO#(1) 0",
    "AIN D001 AI#(1)",
    "PULSEOUT OT#(1) T=0.5",
    "WAIT IN#(1)=ON T=0",
    "TIMER T=1",
    "IF I001==1",
    "ELSEIF I001==2",
    "ELSE",
    "ENDIF",
    "WHILE I001<10",
    "ENDWHILE",
    "UNTIL I001>=10",
    "ENDUNTIL",
    "SET I001 0",
    "ADD I001 1",
    "SUB I001 1",
    "MUL D001 2",
    "DIV D001 2",
    "MOD I001 2",
    "LABEL *L1",
    "JUMP *L1",
    "SPEED SP=50",
    "ARCON",
    "ARCOF",
    "CRAFTLINE 1",
    "CMDNOTE note",
)

COLUMNS = [
    Column("line", "#", "#", width=5, align="right"),
    Column("mark", "", "", width=1),
    Column("text", "Instruction", "指令", flex=True),
]


class AskText(ModalScreen[str | None]):
    """One line of input (a job name, a line number, a cycle count, an instruction line).
    ``check(text) -> error or None``: the modal stays open with the error and the text."""

    DEFAULT_CSS = """
    AskText { align: center middle; }
    AskText > Vertical { width: 76; max-width: 95%; height: auto; padding: 1 2; border: heavy $accent; background: $surface; }
    AskText .ask-error { color: $error; height: auto; }
    """
    BINDINGS = [Binding("escape", "cancel", show=False)]

    def __init__(self, question: str, value: str = "", check=None) -> None:
        super().__init__()
        self.question, self.value, self.check = question, value, check

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Static(self.question)
            yield Input(self.value, id="ask-input")
            yield Static("", classes="ask-error")
            yield Static(t("ed.ask.keys"), classes="ask-keys")

    def on_mount(self) -> None:
        self.query_one(Input).focus()

    def show_error(self, text: str) -> None:
        self.query_one(".ask-error", Static).update(Text(text))

    @on(Input.Submitted)
    def _submitted(self, event: Input.Submitted) -> None:
        event.stop()
        problem = self.check(event.value) if self.check else None
        if problem:
            self.show_error(problem)  # nothing sent, the text stays
            return
        self.dismiss(event.value)

    def action_cancel(self) -> None:
        self.dismiss(None)


class InsertList(ModalScreen[str | None]):
    """The searchable list of instructions: type to filter, enter picks one (its template)."""

    DEFAULT_CSS = """
    InsertList { align: center middle; }
    InsertList > Vertical { width: 60; max-width: 95%; height: 80%; border: heavy $accent; background: $surface; }
    InsertList OptionList { height: 1fr; }
    """
    BINDINGS = [Binding("escape", "cancel", show=False)]

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Static(t("ed.insert.title"))
            yield Input(placeholder=t("ed.insert.filter"), id="ins-filter")
            yield OptionList(*[Option(tpl, id=str(i)) for i, tpl in enumerate(TEMPLATES)], id="ins-list")

    def on_mount(self) -> None:
        self.query_one(Input).focus()

    @on(Input.Changed, "#ins-filter")
    def _filter(self, event: Input.Changed) -> None:
        words = event.value.upper().split()
        ol = self.query_one(OptionList)
        ol.clear_options()
        ol.add_options([Option(tpl, id=str(i)) for i, tpl in enumerate(TEMPLATES) if all(w in tpl.upper() for w in words)])
        if ol.option_count:
            ol.highlighted = 0

    def on_key(self, event: events.Key) -> None:
        ol = self.query_one(OptionList)
        if event.key in ("down", "up") and self.focused is not ol:
            event.stop()
            ol.focus()
            ol.action_cursor_down() if event.key == "down" else ol.action_cursor_up()

    @on(Input.Submitted, "#ins-filter")
    def _pick_first(self, event: Input.Submitted) -> None:
        event.stop()
        ol = self.query_one(OptionList)
        if ol.option_count:
            self.dismiss(str(ol.get_option_at_index(ol.highlighted or 0).prompt))

    @on(OptionList.OptionSelected)
    def _picked(self, event: OptionList.OptionSelected) -> None:
        event.stop()
        self.dismiss(str(event.option.prompt))

    def action_cancel(self) -> None:
        self.dismiss(None)


class MotionForm(ModalScreen[dict | None]):
    """The teach / motion-line form (the kit's ParamForm over TeachMotion). It stays open
    until the page says the edit was verified (``done``) or failed (``failed``: values kept)."""

    DEFAULT_CSS = """
    MotionForm { align: center middle; }
    MotionForm > Vertical { width: 78; max-width: 98%; height: auto; border: heavy $accent; background: $surface; padding: 0 1; }
    """
    BINDINGS = [Binding("escape", "cancel", show=False)]

    def __init__(self, title: str, values: dict, on_apply) -> None:
        super().__init__()
        self.title_text, self.values, self.on_apply = title, values, on_apply

    def compose(self) -> ComposeResult:
        with Vertical():
            yield ParamForm(TeachMotion, title=self.title_text, id="motion-form")
            yield Static(t("ed.form.keys"))

    def on_mount(self) -> None:
        form = self.query_one(ParamForm)
        form.current = dict(self.values)
        self.call_after_refresh(lambda: form.query_one("#pf-apply").focus())

    @on(ParamForm.Apply)
    def _apply(self, event: ParamForm.Apply) -> None:
        event.stop()
        self.on_apply(self, event.payload)

    def done(self) -> None:
        self.dismiss(None)

    def failed(self, reason: str) -> None:
        self.query_one(ParamForm).apply_failed(reason)

    def action_cancel(self) -> None:
        self.dismiss(None)


class EditorPage(PendantPage):
    PAGE_ID = "editor"
    TITLE_KEY = "page.editor"
    WANTS = ("positions", "edjob", "io_wait")  # edjob: has the job changed on the controller (job list MD5)?

    DEFAULT_CSS = """
    EditorPage #ed-head { height: 1; padding: 0 1; text-style: bold; }
    EditorPage #ed-run { height: 1; padding: 0 1; }
    EditorPage #ed-keys { height: 1; padding: 0 1; color: $text-muted; }
    EditorPage #ed-body { height: 1fr; }
    EditorPage #ed-listing { width: 1fr; }
    EditorPage #ed-detail { height: 3; padding: 0 1; color: $text-muted; }
    EditorPage.-wide #ed-detail { width: 44; height: 1fr; max-height: 100%; border-left: solid $accent; }
    EditorPage #ed-msg { height: auto; max-height: 7; padding: 0 1; }
    EditorPage #ed-msg.-error { color: $error; }
    """

    BINDINGS = [
        Binding("l", "teach", "ed.act.teach.short", id="editor.teach"),
        Binding("L", "retouch", "ed.act.retouch", show=False, id="editor.retouch"),
        Binding("i", "insert", "ed.act.insert.short", id="editor.insert"),
        Binding("delete", "delete", "ed.act.delete.short", id="editor.delete"),
        Binding("c", "comment", "ed.act.comment.short", show=False, id="editor.comment"),
        # vi's cut / yank / put: y is a jog key (J6+), so copy is Y; p/P paste after/before the cursor
        # not x: that is fault reset on the Jog and Status pages, and here it would change the job
        Binding("ctrl+x", "cut", "ed.act.cut.short", show=False, id="editor.cut"),
        Binding("Y", "copy", "ed.act.copy.short", show=False, id="editor.copy"),
        Binding("p", "paste(1)", "ed.act.paste.short", show=False, id="editor.paste"),
        Binding("P", "paste(0)", "ed.act.paste_before", show=False, id="editor.paste_before"),
        Binding("ctrl+z", "undo", "ed.act.undo.short", show=False, id="editor.undo"),
        Binding("ctrl+y", "redo", "ed.act.redo", show=False, id="editor.redo"),
        Binding("shift+up", "extend(-1)", "ed.act.select_up", show=False, id="editor.select_up"),
        Binding("shift+down", "extend(1)", "ed.act.select_down", show=False, id="editor.select_down"),
        Binding("ctrl+up", "move_lines(-1)", "ed.act.move_up", show=False, id="editor.move_up"),
        Binding("ctrl+down", "move_lines(1)", "ed.act.move_down", show=False, id="editor.move_down"),
        Binding("k", "check", "ed.act.check.short", id="editor.check"),
        Binding("ctrl+g", "goto", "ed.act.goto", show=False, id="editor.goto"),
        Binding("o", "run", "ed.act.run.short", id="editor.run"),
        Binding("O", "step", "ed.act.step", show=False, id="editor.step"),
        Binding("number_sign", "cycles", "ed.act.cycles", key_display="#", show=False, id="editor.cycles"),
        Binding("R", "reverse", "ed.act.reverse", show=False, id="editor.reverse"),
        Binding("plus,equals_sign", "speed(1)", "ed.act.speed_up", key_display="+", show=False, id="editor.speed_up"),
        Binding("minus", "speed(-1)", "ed.act.speed_down", key_display="-", show=False, id="editor.speed_down"),
        Binding("ctrl+f", "follow", "ed.act.follow", show=False, id="editor.follow"),
        Binding("ctrl+e", "text_mode", "ed.act.text", show=False, id="editor.text"),
        Binding("ctrl+n", "open_job", "ed.act.open", show=False, id="editor.open"),
        Binding("ctrl+t", "reload", "ed.act.reload", show=False, id="editor.reload"),
        Binding("I", "show_io", "io.act.show", show=False, id="editor.io"),  # screens.base.IO_LINK_KEY
    ]

    def __init__(self) -> None:
        super().__init__()
        self._keys: dict[str, JogKey] = {}
        self._rows: list[Row] = []
        self._rows_version = -1
        self._live: int | None = None  # the running line shown
        self._follow = True
        self._anchor: int | None = None  # range selection: the other end (a line number)
        self._last_detail = self._last_head = self._last_msg = None
        self._last_run: str | None = None
        self._asked_name = False
        self._job_given = False  # a job was handed over by another page
        self._pending_edit_text: str | None = None  # an instruction line whose send failed

    # ------------------------------------------------------------------ layout
    def compose_page(self) -> ComposeResult:
        yield Static("", id="ed-head")
        yield Static("", id="ed-run")
        yield Static("", id="ed-keys")
        with Horizontal(id="ed-body"):
            yield BigTable(COLUMNS, empty=t("ed.empty"), id="ed-listing")
            yield Static("", id="ed-detail")
        yield Static("", id="ed-msg")

    def on_mount(self) -> None:
        super().on_mount()
        cfg = getattr(self.app, "config", None)
        self._keys = jog_keymap(cfg.keys if cfg else None)
        self.query_one("#ed-keys", Static).update(Text(t("ed.keys"), no_wrap=True, overflow="ellipsis"))
        self._layout()

    def on_resize(self, event) -> None:
        super().on_resize(event)
        self._layout()

    def _layout(self) -> None:
        wide = (self.app.size.width or 80) >= WIDE
        self.set_class(wide, "-wide")
        body = self.query_one("#ed-body", Horizontal)
        body.styles.layout = "horizontal" if wide else "vertical"

    def relabel(self) -> None:
        self.query_one("#ed-keys", Static).update(Text(t("ed.keys"), no_wrap=True, overflow="ellipsis"))
        self._last_detail = self._last_head = self._last_msg = self._last_run = None
        self.query_one(BigTable).relabel()
        self.store_changed({"*"})

    @property
    def ed(self):
        return self.store.editor

    @property
    def table(self) -> BigTable:
        return self.query_one("#ed-listing", BigTable)

    # ------------------------------------------------------------------ opening
    async def open(self, job: str, robot: int | None = None) -> bool:
        """Open ``job`` (of ``robot``, the current robot when None) in this page."""
        self._follow, self._anchor = True, None
        ok = await self.ed.open(job, robot)
        self.store_changed({"*"})  # the rows first, then the cursor on the first instruction
        self._move_cursor(2)
        self._paint_detail()
        return ok

    def on_screen_resume(self) -> None:
        super().on_screen_resume()
        self.table.focus()
        if not self.ed.state.ed_job and not self._asked_name:
            self._asked_name = True
            self.call_after_refresh(self._ask_for_a_job)

    def _ask_for_a_job(self) -> None:
        # Shown with no job: ask for one, unless a page opened one meanwhile (Programs' enter)
        if not self.ed.state.ed_job and not self._job_given:
            self.action_open_job()

    def action_open_job(self) -> None:
        def done(name: str | None) -> None:
            if name and name.strip():
                self.run_worker(self.open(name.strip()), group="editor")

        self.app.push_screen(AskText(t("ed.ask.job"), self.ed.state.ed_job), done)

    def action_reload(self) -> None:
        if self.ed.state.ed_job:
            # changed elsewhere: the undo batches describe the old job
            self.run_worker(self.ed.reload(forget_undo=bool(self.ed.state.ed_elsewhere)), group="editor")

    # ------------------------------------------------------------------ jog keys
    def hold_motion(self, event: events.Key) -> HoldMotion | None:
        """The app asks this before any binding. Jog keys jog (as on the Jog page); in teach mode
        a held ``o`` is the trial run: lines run one after another while it is held (and the
        deadman is on), and the engine's stop triggers (release, another key, blur...) stop it."""
        if self.app.screen is not self or self.too_small or isinstance(self.focused, Input):
            return None
        store = self.store
        app = self.app
        if event.key == "o" and store is not None and store.state.mode == 0 and self.ed.state.ed_job:
            engine = app.jog
            if engine.moving and engine.key == ("trial", self.ed.state.ed_job) and engine.motion is not None:
                return engine.motion  # an auto-repeat of the trial run: the same hold (no new check)
            return self._trial_run()
        jk = self._keys.get(event.key)
        if jk is None:
            return None
        return self.jog_motion(key_rows(state_layout(store.state), "robot").get(jk.axis) if store else None, jk.direction)

    def _trial_run(self) -> HoldMotion:
        store, ed = self.store, self.ed
        start = self.cursor_line()
        # ``asked``: the line the last 0x2501 asked for; ``ran``: the controller was seen running it
        # (0x3D03 2, or its 0x3501), ``done``: the last line it reported completed.
        state = {"line": start, "asked": 0.0, "ran": False, "done": None}
        why = None
        if ed.state.ed_readonly:
            why = "ed.why.readonly"
        elif check_problems := ed.check():
            why = t("ed.st.run_refused", n=len(check_problems))
        elif store.state.deadman != 1 or store.state.servo != 3:
            why = "why.deadman_off" if store.state.deadman != 1 else "why.servo_not_running"
        line_before = store.state.line

        def send() -> None:
            # One line per 0x2501 in teach mode: the next only once the controller has run the
            # last (a start sent before it is seen would skip a line or be refused as busy).
            s = store.state
            if s.run_status == 2:
                return
            now = time.monotonic()
            if state["asked"]:
                if not state["ran"]:
                    if now - state["asked"] < 1.0:
                        return
                    # not seen running within a second (refused, or lost): ask for the same line again
                else:
                    done = state["done"] or state["line"]
                    if ed.state.ed_reverse:
                        state["line"] = done  # reverse: the controller runs the motion line before it
                    else:
                        state["line"] = done + 1 if done + 1 <= len(ed.state.ed_lines) + 2 else 2
            # After the first line, continueRun 1: the controller goes on from its own cursor (the
            # line after the one it ran, a loop's head after ENDWHILE, the motion line before in
            # reverse); ``line`` is the pendant's guess for a controller that does not keep one.
            cont = 1 if state["asked"] and state["ran"] else 0
            state["asked"], state["ran"], state["done"] = now, False, None
            ed.queue("START_JOB_RUN", {"robot": ed.state.ed_robot, "jobname": ed.word_name(), "line": state["line"], "continueRun": cont})

        def stop() -> None:
            ed.stop_run()

        seen = {"line": line_before}

        def check() -> str | None:
            # asked on every store change while held: it also watches the run of the asked line
            s = store.state
            if state["asked"] and (s.run_status == 2 or s.line != seen["line"]):
                state["ran"] = True
            if s.line != seen["line"]:
                seen["line"] = s.line
                state["done"] = s.line
            return None if s.connected and s.deadman == 1 and s.servo == 3 and s.mode == 0 else "why.deadman_off"

        return HoldMotion(t("ed.trial", job=ed.state.ed_job, line=start), send, stop, key=("trial", ed.state.ed_job),
                          blocked=why, check=check)

    def hold_fed(self, motion: HoldMotion) -> None:
        if motion.blocked is not None:
            self._flash(self.why_text(motion.blocked))

    def open_job(self, job: str, robot: int | None = None) -> None:
        """What the Programs page calls once this page is shown (it has sent 0x3114 itself)."""
        self._asked_name = self._job_given = True
        self.run_worker(self.open(job, robot), group="editor")

    def stopped(self) -> None:
        self._flash(t("ed.stopped"))

    def _flash(self, text: str) -> None:
        self._flash_text, self._flash_until = text, time.monotonic() + 2.0
        self._paint_msg()
        self.set_timer(2.05, self._paint_msg)

    _flash_text = ""
    _flash_until = 0.0

    # ------------------------------------------------------------------ painting
    def on_store_change(self, changed) -> None:
        if not hasattr(self.store, "editor"):
            return
        self._paint_rows()
        err = self.ed.state.ed_runtime_error
        if err is not None and err != self._shown_error:
            self._shown_error = err
            self._follow = False  # the cursor stays on the line that failed
            self._move_cursor(err[0])
        self._paint_head()
        self._paint_run()
        self._paint_detail()
        self._paint_msg()
        self._offer_reload()

    def _live_line(self) -> int | None:
        return self.store.state.line if self.ed.running() else None

    def _paint_rows(self) -> None:
        s = self.ed.state
        live = self._live_line()
        err = s.ed_runtime_error[0] if s.ed_runtime_error else None
        sel = self._selection()
        key = (s.ed_version, live, err, tuple(sel) if self._anchor is not None else (), s.ed_readonly, i18n.language())
        if key == self._rows_version:
            return
        rebuild = not self._rows or self._rows_version == -1 or self._rows_version[0] != s.ed_version or self._rows_version[4:] != key[4:]
        self._rows_version = key
        if rebuild:
            self._rows = self._build_rows()
        marks = {}
        for ln in sel if self._anchor is not None else ():
            marks[ln] = "+"
        if err is not None:
            marks[err] = g("kind.error")
        if live is not None:
            marks[live] = g("arrow.plus")
        rows = list(self._rows)
        for ln, (old_mark) in list(self._marked.items()):
            if ln not in marks and 0 < ln <= len(rows):
                rows[ln - 1] = self._base_row(ln)
        for ln, mark in marks.items():
            if 0 < ln <= len(rows):
                base = self._rows[ln - 1]
                style = "bold reverse" if ln == live else ("bold red" if ln == err else "bold cyan")
                rows[ln - 1] = Row(base.key, (base.cells[0], mark, base.cells[2]), style, base.search)
        self._marked = marks
        self.table.rows = rows
        if live is not None and self._follow and live != self._live and not self.table.filter_text:
            self._select_live(live)
        self._live = live

    _marked: dict[int, str] = {}
    _shown_error: tuple[int, str] | None = None

    def _base_row(self, ln: int) -> Row:
        return self._rows[ln - 1]

    def _build_rows(self) -> list[Row]:
        s = self.ed.state
        if s.ed_readonly:
            text = self.ed.raw_text.splitlines()
            return [Row(i + 1, (str(i + 1), "", line), "dim") for i, line in enumerate(text)]
        if not s.ed_job:
            return []
        rows = [Row(1, ("1", "", "NOP"))]
        for i, ins in enumerate(s.ed_lines):
            ln = i + 2
            rows.append(Row(ln, (str(ln), "", ins.to_listing()), "dim italic" if ins.logout else ""))
        n = len(s.ed_lines) + 2
        rows.append(Row(n, (str(n), "", "END")))
        return rows

    def _paint_head(self) -> None:
        s = self.ed.state
        if not s.ed_job:
            text = t("ed.head.none")
        else:
            parts = [t("ed.head.job", job=s.ed_job, robot=s.ed_robot, n=len(s.ed_lines) + 2)]
            if s.ed_loading:
                parts.append(t("ed.head.loading"))
            elif s.ed_readonly:
                parts.append(t("ed.head.readonly"))
            elif self.ed.running():
                parts.append(t("ed.head.running"))  # the line is in the status bar and marked: not a third time
                parts.append(t("ed.head.follow") if self._follow else t("ed.head.nofollow"))
            if s.ed_elsewhere:
                parts.append(t("ed.head.elsewhere"))
            if s.ed_busy:
                parts.append(t(s.ed_busy))
            if s.ed_undo:
                parts.append(t("ed.head.undo", n=len(s.ed_undo)))
            text = f" {g('sep')} ".join(parts)
        if text != self._last_head:
            self._last_head = text
            self.query_one("#ed-head", Static).update(Text(text, no_wrap=True, overflow="ellipsis"))

    def cursor_line(self) -> int:
        key = self.table.selected_key
        return int(key) if isinstance(key, int) else 1

    def _paint_detail(self) -> None:
        s = self.ed.state
        ln = self.cursor_line()
        ins = self.ed.instruction_at(ln) if s.ed_job and not s.ed_readonly else None
        io_note = self.store.io.line_note(s.ed_job, s.ed_robot, ln, ins, self.io_link_hint()) if hasattr(self.store, "io") else ""
        key = (s.ed_version, ln, i18n.language(), self.has_class("-wide"), io_note)
        if key == self._last_detail:
            return
        self._last_detail = key
        wide = self.has_class("-wide")
        out = Text(no_wrap=not wide, overflow="ellipsis")  # narrow: three lines, never a fourth
        if ins is not None and ins.is_motion:
            name = ins.positionId or t("ed.detail.inline")
            p = s.ed_points.get(ins.positionId or "") if ins.positionId else (ins.RobotPos.wire_dict() if ins.RobotPos else None)
            out.append(t("ed.detail.point", name=name), "bold")
            if p is None:
                out.append("  " + (t("ed.detail.global") if name.upper().startswith("G") else t("ed.detail.undefined")), "yellow")
            else:
                ctype = p.get("ctype", 0)
                out.append("  " + t("ed.detail.frame", frame=value_name("coord", ctype)))
                tool, user = p.get("toolNum", p.get("tool")), p.get("userNum", p.get("user"))
                if tool is not None or user is not None:
                    out.append("  " + t("ed.detail.tool_user", tool=tool if tool is not None else "-", user=user if user is not None else "-"))
                if p.get("config") is not None:
                    out.append("  " + t("ed.detail.config", config=p.get("config")))
                vals = " ".join(f"{float(v):.3f}".rstrip("0").rstrip(".") for v in p.get("data", []))
                out.append("\n" + t("ed.detail.values", values=vals))
            params = TeachMotion.of(ins)
            out.append("\n" + t("ed.detail.params", v=_v(ins), pl=_n(params["pl"]), acc=_n(params["acc"]), dec=_n(params["dec"])))
        elif ins is not None:
            out.append(ins.name, "bold")
            if ins.logout:
                out.append("  " + t("ed.detail.commented"), "yellow")
        if io_note:  # the job's wait on an input (first: the narrow panel has 3 lines), else the line's port named
            note, sep = Text(io_note, "bold yellow"), Text("\n", no_wrap=out.no_wrap, overflow="ellipsis")
            out = sep.join([note, out] if self.store.io.job_wait() else [out, note]) if out.plain else note
        # Its size is fixed (3 lines, or the side panel): no layout pass at every cursor key
        self.query_one("#ed-detail", Static).update(out, layout=False)

    def _paint_msg(self) -> None:
        s = self.ed.state
        lines: list[tuple[str, str]] = []
        now = time.monotonic()
        if self._flash_text and now < self._flash_until:
            lines.append((self._flash_text, "bold yellow"))
        if s.ed_readonly:
            lines.append((t("ed.msg.readonly", why=s.ed_readonly), "bold red"))
        if s.ed_elsewhere:
            lines.append((t("ed.msg.elsewhere", job=s.ed_job), "bold red"))
        if s.ed_runtime_error:
            lines.append((t("ed.msg.runtime", line=s.ed_runtime_error[0], text=s.ed_runtime_error[1]), "bold red"))
        if s.ed_status:
            lines.append((status_text(s.ed_status), "bold red" if s.ed_error else "green"))
        for p in s.ed_problems[:5]:
            lines.append((t("ed.msg.problem", line=p.line, text=problem_text(p)), "red"))
        if len(s.ed_problems) > 5:
            lines.append((t("ed.msg.more", n=len(s.ed_problems) - 5), "red"))
        for d in [d for d in s.ed_diff if not d.startswith(("---", "+++"))][:6]:
            lines.append((d, "red" if d.startswith("-") else ("green" if d.startswith("+") else "dim")))
        key = (tuple(lines), i18n.language())
        if key == self._last_msg:
            return
        self._last_msg = key
        text = Text(no_wrap=True, overflow="ellipsis")
        for i, (line, style) in enumerate(lines):
            if i:
                text.append("\n")
            text.append(line, style)
        self.query_one("#ed-msg", Static).update(text)

    def _select_live(self, line: int) -> None:
        """Keep the running line in view. The view follows, not the cursor: moving the cursor
        repaints the whole listing and the detail panel at every line (tens of KiB/s while a
        job runs); scrolling only when the line leaves the view costs a marker row or two."""
        body = self.table.body
        top, height = body.scroll_offset.y, max(1, body.scrollable_content_region.height)
        index = line - 1  # rows are the lines 1..END in order (no filter while following)
        if not top <= index < top + height:
            body.scroll_to(y=max(0, index - height // 3), animate=False)

    def on_big_table_selected(self, event: BigTable.Selected) -> None:
        if self.ed.running() and event.key != self._live:
            self._follow = False  # the operator moved away from the running line
        self._paint_detail()
        self._paint_head()

    def _move_cursor(self, line: int) -> None:
        self.table.select(max(1, min(line, len(self.ed.state.ed_lines) + 2)))

    # ------------------------------------------------------------------ selection
    def _selection(self) -> list[int]:
        cur = self.cursor_line() if self.is_mounted else 1
        if self._anchor is None:
            return [cur]
        lo, hi = sorted((self._anchor, cur))
        return list(range(lo, hi + 1))

    def _edit_lines(self) -> list[int]:
        """The instruction lines selected (NOP and END are not instructions)."""
        n = len(self.ed.state.ed_lines)
        return [ln for ln in self._selection() if 2 <= ln <= n + 1]

    def action_extend(self, delta: int) -> None:
        if self._anchor is None:
            self._anchor = self.cursor_line()
        self._move_cursor(self.cursor_line() + delta)
        self.store_changed({"ed_selection"})

    def on_key(self, event: events.Key) -> None:
        if event.key in ("up", "down", "pageup", "pagedown", "home", "end") and self._anchor is not None:
            self._anchor = None  # a plain move ends the range
            self.call_after_refresh(lambda: self.store_changed({"ed_selection"}))
        if event.key == "escape" and self._anchor is not None:
            self._anchor = None
            self.store_changed({"ed_selection"})

    # ------------------------------------------------------------------ changed elsewhere
    _offered: tuple[str, int] | None = None  # the change (MD5, refusals) the reload was offered for

    def _offer_reload(self) -> None:
        """The job changed on the controller by someone else: offer to read it again, once per
        change and again each time an edit was not sent because of it. Whatever form is open
        stays open under the question (nothing typed is lost)."""
        s = self.ed.state
        if not s.ed_elsewhere:
            self._offered = None
            return
        key = (s.ed_elsewhere, s.ed_elsewhere_refused)
        top = self.app.screen
        if key == self._offered or isinstance(top, Confirm):
            return  # one question at a time: asked at the next change once it is answered
        if top is not self and not isinstance(top, (MotionForm, AskText, InsertList)):
            return  # another page is shown: offered when the editor is back
        self._offered = key
        job = s.ed_job
        question = t("ed.confirm.elsewhere_gone" if s.ed_elsewhere == "gone" else "ed.confirm.elsewhere", job=job)

        async def reread() -> None:
            await self.ed.reload(forget_undo=True)
            self.store_changed({"*"})  # the listing under a form that stays open shows the new job too
            top = self.app.screen
            if isinstance(top, AskText):  # its "not sent" is old news: say what it now edits
                top.show_error(self._status_text())
            elif isinstance(top, MotionForm):
                top.failed(self._status_text())

        def reload() -> None:
            if self.ed.state.ed_job == job:
                self.run_worker(reread(), group="editor")

        self.app.confirm(question, reload, log=t("ed.log.elsewhere", job=job))

    # ------------------------------------------------------------------ actions
    def _blocked(self) -> bool:
        why = self.ed.edit_block()
        if why is not None:
            self._flash(self.why_text(why))
            return True
        return False

    def _work(self, coro) -> None:
        async def run() -> None:
            try:
                await coro
            finally:
                # after the failure path has put its form back: the reload offer goes on top of it
                self._offer_reload()

        self.run_worker(run(), group="editor", exclusive=False)

    def action_teach(self) -> None:
        if self._blocked():
            return
        if self.ed.current_pose() is None:
            self._flash(t("ed.st.no_position"))
            return
        s = self.ed.state
        values = {"kind": {"MOVJ": 1, "MOVL": 2, "MOVC": 3}.get(s.ed_kind, 1), "speed": 10 if s.ed_kind == "MOVJ" else 100,
                  "pl": 0, "acc": 10, "dec": 10}
        after = min(self.cursor_line(), len(s.ed_lines) + 1)
        point = self.ed.next_point()

        def apply(form: MotionForm, payload: TeachMotion) -> None:
            async def go() -> None:
                ok = await self.ed.teach(after, payload.name, payload.speed, pl=payload.pl, acc=payload.acc, dec=payload.dec)
                if ok:
                    form.done()
                    self._move_cursor(after + 1)
                else:
                    form.failed(self._status_text())
            self._work(go())

        self.app.push_screen(MotionForm(t("ed.form.teach", point=point, line=after + 1), values, apply))

    def _status_text(self) -> str:
        st = self.ed.state.ed_status
        return status_text(st) if st else ""

    def action_retouch(self) -> None:
        if self._blocked():
            return
        ln = self.cursor_line()
        ins = self.ed.instruction_at(ln)
        if ins is None or not ins.is_motion or not ins.positionId:
            self._flash(t("ed.st.not_job_point", line=ln))
            return

        self.app.confirm(t("ed.confirm.retouch", point=ins.positionId, line=ln), lambda: self._work(self.ed.retouch(ln)))

    def on_big_table_activated(self, event: BigTable.Activated) -> None:
        event.stop()
        self.action_edit()

    def action_edit(self) -> None:
        if self._blocked():
            return
        ln = self.cursor_line()
        ins = self.ed.instruction_at(ln)
        if ins is None:
            self._flash(t("ed.st.no_line", line=ln))
            return
        if ins.is_motion and ins.name in ("MOVJ", "MOVL", "MOVC") and ins.positionId:
            def apply(form: MotionForm, payload: TeachMotion) -> None:
                async def go() -> None:
                    new = payload.instruction(ins.positionId).model_copy(update={"logout": ins.logout})
                    if await self.ed.modify(ln, new, ins):
                        form.done()
                    else:
                        form.failed(self._status_text())
                self._work(go())

            self.app.push_screen(MotionForm(t("ed.form.edit", line=ln), TeachMotion.of(ins), apply))
            return
        self._line_editor(t("ed.ask.edit", line=ln), ins.to_listing(), lambda new: self.ed.modify(ln, new, ins))

    def _line_editor(self, question: str, text: str, send) -> None:
        """An instruction line in a one-line form: parsed and validated before anything is sent;
        a refused or failed send reopens it with the text and the reason."""

        def check(value: str) -> str | None:
            try:
                ins = Instruction.from_listing(value)
                Instruction.strict(ins.wire_dict())
            except (ListingError, PayloadError) as exc:
                return str(exc)
            return number_problem(ins)  # what the listing would refuse once read back

        def done(value: str | None) -> None:
            if value is None:
                return
            ins = Instruction.from_listing(value)

            async def go() -> None:
                if not await send(ins):
                    modal = AskText(question, value, check)
                    await self.app.push_screen(modal, done)  # enter sends again
                    modal.show_error(self._status_text())
            self._work(go())

        self.app.push_screen(AskText(question, text, check), done)

    def action_insert(self) -> None:
        if self._blocked():
            return
        after = min(self.cursor_line(), len(self.ed.state.ed_lines) + 1)

        def picked(template: str | None) -> None:
            if template:
                if template.split()[0] in ("MOVJ", "MOVL", "MOVC", "MOVCA", "IMOV", "MOVS"):
                    template = template.replace("P0001", self._last_point())
                self._line_editor(t("ed.ask.insert", line=after + 1), template, lambda ins: self._insert(after, ins))

        self.app.push_screen(InsertList(), picked)

    async def _insert(self, after: int, ins: Instruction) -> bool:
        ok = await self.ed.insert(after, ins)
        if ok:
            self._move_cursor(after + 1)
        return ok

    def _last_point(self) -> str:
        pts = sorted(self.ed.state.ed_points)
        return pts[-1] if pts else "P0001"

    def action_delete(self) -> None:
        self._remove_lines(self.ed.delete, "ed.confirm.delete")

    def _remove_lines(self, remove, question: str) -> None:
        """Delete or cut the line or the selected range: more than one line asks first."""
        if self._blocked():
            return
        lines = self._edit_lines()
        if not lines:
            self._flash(t("ed.st.no_line", line=self.cursor_line()))
            return
        if len(lines) == 1:
            self._work(remove(lines))
            return

        def yes() -> None:
            self._anchor = None
            self._work(remove(lines))

        self.app.confirm(t(question, n=len(lines), lo=lines[0], hi=lines[-1]), yes)

    def action_comment(self) -> None:
        if self._blocked():
            return
        lines = self._edit_lines()
        if lines:
            self._work(self.ed.toggle_comment(lines))

    # -- the clipboard (store.editor.state.ed_clip: kept when another job is opened)
    def action_copy(self) -> None:
        # Copying changes nothing on the controller: allowed while the job runs.
        if not self.ed.state.ed_job or self.ed.state.ed_readonly:
            self._flash(t("ed.why.readonly" if self.ed.state.ed_readonly else "ed.why.no_job"))
            return
        lines = self._edit_lines()
        if not lines:
            self._flash(t("ed.st.no_line", line=self.cursor_line()))
            return
        self.ed.copy(lines)
        self._anchor = None
        self.store_changed({"ed_selection"})

    def action_cut(self) -> None:
        """Copy, then delete: NOP and END stay; more than one line asks first, like delete."""
        self._remove_lines(self.ed.cut, "ed.confirm.cut")

    def action_paste(self, after_cursor: int) -> None:
        """``p`` inserts the clipboard after the cursor line, ``P`` before it (one undo)."""
        if self._blocked():
            return
        if not self.ed.state.ed_clip:
            self._flash(t("ed.st.clip_empty"))
            return
        cur = self.cursor_line()
        end = len(self.ed.state.ed_lines) + 2
        after = cur if after_cursor else cur - 1
        if after < 1 or after >= end:  # before NOP, after END
            self._flash(t("ed.st.paste_where"))
            return
        n = len(self.ed.state.ed_clip)

        async def go() -> None:
            if await self.ed.paste(after):
                self._anchor = None
                self.store_changed({"ed_lines"})  # the rows first: the last line pasted may be new
                self._move_cursor(after + n)
        self._work(go())

    def action_move_lines(self, delta: int) -> None:
        if self._blocked():
            return
        lines = self._edit_lines()
        if not lines:
            return

        async def go() -> None:
            if await self.ed.move_lines(lines, delta):
                if self._anchor is not None:
                    self._anchor += delta
                self._move_cursor(self.cursor_line() + delta)
        self._work(go())

    def action_undo(self) -> None:
        if not self._blocked():
            self._work(self.ed.undo())

    def action_redo(self) -> None:
        if not self._blocked():
            self._work(self.ed.redo())

    def action_check(self) -> None:
        if self.ed.state.ed_job:
            self.ed.check()

    def action_goto(self) -> None:
        n = len(self.ed.state.ed_lines) + 2

        def check(v: str) -> str | None:
            return None if v.strip().isdigit() and 1 <= int(v) <= n else t("ed.ask.goto_bad", n=n)

        def done(v: str | None) -> None:
            if v:
                self.table.clear_filter() if self.table.filter_text else None
                self._move_cursor(int(v))

        self.app.push_screen(AskText(t("ed.ask.goto", n=n), "", check), done)

    def action_follow(self) -> None:
        self._follow = True
        live = self._live_line()
        if live is not None:
            self.table.select(live)
            self._select_live(live)
        self._paint_head()

    # ------------------------------------------------------------------ running
    def _run_block(self) -> str | None:
        s = self.store.state
        if not self.ed.state.ed_job:
            return "ed.why.no_job"
        if s.mode == 0:
            return "ed.why.teach_run"  # a trial run is hold-to-run: hold_motion takes a held o
        if self.ed.running():
            return "ed.why.running"
        return None

    def action_run(self) -> None:
        why = self._run_block()
        if why:
            self._flash(self.why_text(why))
            return
        self.ed.step_mode(False)
        self.ed.run_from(self.cursor_line())

    def action_step(self) -> None:
        why = self._run_block()
        if why:
            self._flash(self.why_text(why))
            return
        self.ed.step_mode(True)
        self.ed.run_from(self.cursor_line())

    def action_cycles(self) -> None:
        def check(v: str) -> str | None:
            return None if v.strip().isdigit() else t("ed.ask.cycles_bad")

        def done(v: str | None) -> None:
            if v is not None:
                ok = self.ed.set_cycles(int(v))
                self._flash(t("ed.cycles.set", n=int(v)) if ok else t("ed.st.offline"))

        self.app.push_screen(AskText(t("ed.ask.cycles"), "1", check), done)

    def action_reverse(self) -> None:
        """Forward / reverse run order (0x2403); the line shows what the controller answers (0x2406)."""
        self.ed.set_reverse(not self.ed.state.ed_reverse)  # a refusal is in the status line

    def action_speed(self, delta: int) -> None:
        # The one speed: the jog speed in teach mode, the run speed (override) of a job
        self.store.speed_step(delta)

    def _paint_run(self) -> None:
        """The run status line: order, speed, cycles (done / set, 0 = endless)."""
        s, rev = self.store.state, self.ed.state.ed_reverse
        order = t("ed.run.unknown") if rev is None else (t("ed.run.reverse") if rev else t("ed.run.forward"))
        total = s.cycle_total
        cycles = t("ed.run.cycles", count=s.cycle_count if s.cycle_count is not None else "-",
                   total=t("ed.run.endless") if total == 0 else (total if total is not None else "-"))
        text = t("ed.run.line", order=order, speed=speed_text(s.speed), cycles=cycles)
        if text != self._last_run:
            self._last_run = text
            line = Text(no_wrap=True, overflow="ellipsis")
            line.append(text, "bold yellow" if rev else "")
            self.query_one("#ed-run", Static).update(line, layout=False)  # always one line

    # ------------------------------------------------------------------ text mode
    def action_text_mode(self) -> None:
        if self._blocked():
            return
        self._work(self._text_mode(format_listing(self.ed.state.ed_lines), None))

    async def _text_mode(self, text: str, error: str | None) -> None:
        """$EDITOR on the listing; on save the difference is sent as the smallest edit sequence
        and verified. A listing that does not parse reopens the editor with the error on top
        (as ``;`` comment lines, which the parser skips) and sends nothing."""
        while True:
            body = text if error is None else "".join(f"; {ln}\n" for ln in (t("ed.text.error", why=error)).splitlines()) + _strip_error(text)
            new_text = self._run_editor(body)
            if new_text is None:
                self._flash(t("ed.text.failed"))
                return
            text = _strip_error(new_text)
            try:
                new = [ins for _, ins in listing_lines(text)]
                from protocol.jobedit import check_instructions

                check_instructions(new)
            except ListingError as exc:
                error = str(exc)
                continue
            await self.ed.replace_all(new)
            return

    def _run_editor(self, text: str) -> str | None:
        editor = os.environ.get("VISUAL") or os.environ.get("EDITOR") or "vi"
        fd, path = tempfile.mkstemp(prefix=f"{self.ed.stem or 'job'}-", suffix=".listing")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            from textual.app import SuspendNotSupported

            try:
                with self.app.suspend():
                    rc = subprocess.call([*shlex.split(editor), path])
            except SuspendNotSupported:  # no terminal to hand over (headless, a test): run it as it is
                rc = subprocess.call([*shlex.split(editor), path], stdin=subprocess.DEVNULL)
            if rc != 0:
                return None
            with open(path, encoding="utf-8") as f:
                return f.read()
        except Exception:
            return None
        finally:
            try:
                os.unlink(path)
            except OSError:
                pass


def _strip_error(text: str) -> str:
    """The listing without the error lines text mode put on top."""
    lines = text.split("\n")
    while lines and lines[0].startswith("; ") and _ERR_MARK in lines[0]:
        lines.pop(0)
        while lines and lines[0].startswith("; ") and lines[0].startswith(";   "):
            lines.pop(0)
    return "\n".join(lines)


_ERR_MARK = "[pendant]"


def _n(v: Any) -> str:
    f = float(v)
    return str(int(f)) if f.is_integer() else f"{f:g}"


def _v(ins: Instruction) -> str:
    line = ins.to_listing().split()
    return next((tok for tok in line if tok.startswith(("VJ=", "V="))), "")


def problem_text(p: Problem) -> str:
    """A syntax-check problem in the UI language (``chk.<code>``); its English text when the
    code has no string (never the bare id)."""
    key = f"chk.{p.code}"
    return t(key, **p.args) if key in i18n.STRINGS else p.text


def status_text(status: tuple[str, dict]) -> str:
    """``ed_status`` in words. Its ``why`` is an i18n id, or English from ``protocol/`` that
    ``why_id``/``why_args`` translate (see domains/editor.py)."""
    key, args = status
    args = dict(args)
    why_id, why_args = args.pop("why_id", None), args.pop("why_args", None) or {}
    if why_id in i18n.STRINGS:
        args["why"] = t(why_id, **why_args)
    elif "why" in args and args["why"] in i18n.STRINGS:
        args["why"] = t(args["why"])
    return t(key, **args)


STRINGS: dict[str, tuple[str, str]] = {
    "ed.keys": ("l teach  enter edit  i insert  del delete  c comment  ^z undo  k check  o run  ^x Y p cut copy paste  / search  ^g line  ^e text  jog keys move",
                "l 示教  回车 编辑  i 插入  del 删除  c 注释  ^z 撤销  k 检测  o 运行  ^x Y p 剪切 复制 粘贴  / 搜索  ^g 转行  ^e 文本  点动键移动"),
    "ed.empty": ("No job open (ctrl+n opens one).", "未打开作业（ctrl+n 打开）。"),
    "ed.head.none": ("No job open: ctrl+n opens one, or Enter on a job in Programs (f4).", "未打开作业：ctrl+n 打开，或在程序页面（f4）按回车。"),
    "ed.head.job": ("{job} (robot {robot}, {n} lines)", "{job}（机器人 {robot}，{n} 行）"),
    "ed.head.loading": ("reading...", "读取中……"),
    "ed.head.readonly": ("READ-ONLY", "只读"),
    "ed.head.running": ("RUNNING", "运行中"),
    "ed.head.follow": ("following", "跟随"),
    "ed.head.nofollow": ("not following (ctrl+f)", "未跟随（ctrl+f）"),
    "ed.head.undo": ("{n} undo", "可撤销 {n}"),
    "ed.busy.edit": ("sending edit...", "发送编辑……"),
    "ed.busy.undo": ("undoing...", "撤销中……"),
    "ed.busy.redo": ("redoing...", "重做中……"),
    "ed.busy.teach": ("teaching...", "示教中……"),
    "ed.busy.text": ("applying text...", "应用文本……"),
    "ed.why.no_job": ("No job is open.", "未打开作业。"),
    "ed.why.readonly": ("This job is read-only: the pendant cannot read its format.", "此作业只读：示教器无法读取其格式。"),
    "ed.why.running": ("The job is running: edits wait until it stops.", "作业运行中：停止后才能编辑。"),
    "ed.why.busy": ("An edit is being verified: wait for it.", "编辑正在校验：请稍候。"),
    "ed.why.offline": ("Not connected to the controller.", "未连接控制器。"),
    "ed.why.teach_run": ("Teach mode: hold o to trial-run (deadman on); release stops.", "示教模式：按住 o 试运行（使能接通）；松开即停。"),
    "ed.trial": ("trial run {job} from line {line}", "试运行 {job} 自第{line}行"),
    "ed.st.no_name": ("Give a job name.", "请输入作业名。"),
    "ed.st.opened": ("Opened {job}: {n} lines.", "已打开 {job}：{n} 行。"),
    "ed.st.read_failed": ("Cannot read {job}: {why}", "无法读取 {job}：{why}"),
    "ed.st.refused": ("Not sent: {why}", "未发送：{why}"),
    "ed.st.invalid": ("Not sent: {why}", "未发送：{why}"),
    "ed.st.offline": ("Not sent: not connected to the controller.", "未发送：未连接控制器。"),
    "ed.st.no_answer": ("The controller did not answer after the edit: job reloaded.", "编辑后控制器无应答：已重新读取作业。"),
    "ed.st.mismatch": ("VERIFY FAILED: after {n} edit(s) the job differs from what was sent (reloaded). {heard}", "校验失败：{n} 个编辑后作业与发送内容不符（已重新读取）。{heard}"),
    "ed.st.controller_said": ("The controller refused: {heard}", "控制器拒绝：{heard}"),
    "ed.st.verified": ("{n} edit(s) sent and verified ({ms} ms).", "{n} 个编辑已发送并校验（{ms} 毫秒）。"),
    "ed.st.nothing_undo": ("Nothing to undo.", "没有可撤销的操作。"),
    "ed.st.nothing_redo": ("Nothing to redo.", "没有可重做的操作。"),
    "ed.st.undone": ("Undone ({n} edit(s) reversed), verified.", "已撤销（{n} 个编辑），已校验。"),
    "ed.st.no_line": ("Line {line} is not an instruction line.", "第{line}行不是指令行。"),
    "ed.st.no_position": ("No live position: cannot teach.", "无实时位置：无法示教。"),
    "ed.st.taught": ("Taught {point} on line {line}, verified.", "已示教 {point}（第{line}行），已校验。"),
    "ed.st.not_job_point": ("Line {line} has no job point to re-teach.", "第{line}行没有可重新示教的作业点。"),
    "ed.st.retouched": ("{point} re-taught to the current position, verified.", "{point} 已重新示教为当前位置，已校验。"),
    "ed.st.unchanged": ("No change.", "没有变化。"),
    "ed.st.copied": ("Copied {n} line(s) ({lines}): p pastes after the cursor, P before.", "已复制 {n} 行（{lines}）：p 粘贴到光标后，P 粘贴到光标前。"),
    "ed.st.cut": ("Cut {n} line(s) ({lines}), verified: p pastes them.", "已剪切 {n} 行（{lines}），已校验：p 粘贴。"),
    "ed.st.clip_empty": ("Nothing to paste: Y copies, ctrl+x cuts.", "没有可粘贴的内容：Y 复制，ctrl+x 剪切。"),
    "ed.st.paste_where": ("Nothing goes before NOP or after END: paste on another line.", "NOP 之前和 END 之后不能放指令：请在其他行粘贴。"),
    "ed.st.pasted": ("Pasted {n} line(s) as {lines}, verified.", "已粘贴 {n} 行为第{lines}行，已校验。"),
    "ed.st.pasted_points": ("Pasted {n} line(s) as {lines}, verified; they move to the same points: {points}.", "已粘贴 {n} 行为第{lines}行，已校验；运动到相同的点：{points}。"),
    "ed.st.pasted_missing": ("Pasted {n} line(s) as {lines}, verified; this job has no {missing} (k checks: teach them or copy the points).", "已粘贴 {n} 行为第{lines}行，已校验；此作业没有 {missing}（k 检测：请示教或复制这些点）。"),
    "ed.st.no_list": ("Not sent: the controller did not answer the job list, so a change made elsewhere cannot be ruled out.", "未发送：控制器未应答作业列表，无法排除他处的修改。"),
    "ed.st.elsewhere_refused": ("Not sent: {job} was changed on the controller since it was read here. Reload it (ctrl+t) first.", "未发送：{job} 读取后已在控制器上被修改。请先重新读取（ctrl+t）。"),
    "ed.st.reloaded_elsewhere": ("Read {job} again: {n} lines as the controller holds them now (the undo history is cleared).", "已重新读取 {job}：{n} 行，即控制器上现在的内容（撤销记录已清除）。"),
    "ed.head.elsewhere": ("CHANGED ON CONTROLLER", "控制器上已修改"),
    "ed.msg.elsewhere": ("{job} was changed on the controller by someone else: what is shown is old; ctrl+t reloads.", "{job} 已在控制器上被他人修改：显示的是旧内容；ctrl+t 重新读取。"),
    "ed.confirm.elsewhere": ("{job} was changed on the controller by someone else since it was read here. Reload it? (the undo history is cleared; n keeps editing, but no edit is sent until it is reloaded)", "{job} 读取后已在控制器上被他人修改。重新读取？（撤销记录将清除；n 继续编辑，但重新读取前不会发送任何编辑）"),
    "ed.confirm.elsewhere_gone": ("{job} is no longer in the controller's job list (deleted or renamed elsewhere). Try to read it again?", "{job} 已不在控制器的作业列表中（已在他处删除或改名）。尝试重新读取？"),
    "ed.log.elsewhere": ("reload {job}, changed on the controller", "重新读取 {job}（控制器上已修改）"),
    "ed.confirm.cut": ("Cut {n} lines ({lo}..{hi})? (they stay on the clipboard)", "剪切 {n} 行（{lo}..{hi}）？（保留在剪贴板）"),
    "ed.st.checked": ("Syntax check: {n} problem(s).", "语法检测：{n} 个问题。"),
    "ed.st.check_ok": ("Syntax check: no problems.", "语法检测：没有问题。"),
    "ed.st.run_refused": ("Not run: the syntax check found {n} problem(s).", "未运行：语法检测发现 {n} 个问题。"),
    "ed.st.started": ("Run started at line {line}.", "已从第{line}行开始运行。"),
    "ed.stopped": ("STOP sent.", "已发送停止。"),
    "ed.msg.readonly": ("Read-only: {why}", "只读：{why}"),
    "ed.msg.runtime": ("Controller error at line {line}: {text}", "控制器错误，第{line}行：{text}"),
    "ed.msg.problem": ("line {line}: {text}", "第{line}行：{text}"),
    "ed.msg.more": ("... {n} more (k lists them again)", "……还有 {n} 个"),
    "ed.detail.point": ("Point {name}", "点 {name}"),
    "ed.detail.inline": ("(inline)", "（内嵌）"),
    "ed.detail.global": ("global point", "全局点"),
    "ed.detail.undefined": ("NOT DEFINED in the job", "作业中未定义"),
    "ed.detail.frame": ("frame {frame}", "坐标系 {frame}"),
    "ed.detail.tool_user": ("tool {tool} user {user}", "工具 {tool} 用户 {user}"),
    "ed.detail.config": ("config {config}", "形态 {config}"),
    "ed.detail.values": ("values {values}", "数值 {values}"),
    "ed.detail.params": ("{v} PL={pl} ACC={acc} DEC={dec}", "{v} PL={pl} ACC={acc} DEC={dec}"),
    "ed.detail.commented": ("commented out", "已注释"),
    "ed.ask.keys": ("enter accepts, escape cancels", "回车确认，Esc 取消"),
    "ed.ask.job": ("Open which job? (name, e.g. Q1)", "打开哪个作业？（名称，如 Q1）"),
    "ed.ask.edit": ("Edit line {line}:", "编辑第{line}行："),
    "ed.ask.insert": ("Insert as line {line}:", "插入为第{line}行："),
    "ed.ask.goto": ("Go to line (1..{n}):", "转到行（1..{n}）："),
    "ed.ask.goto_bad": ("A line number 1..{n}.", "行号 1..{n}。"),
    "ed.ask.cycles": ("Cycles (0 = endless):", "循环次数（0 = 无限）："),
    "ed.ask.cycles_bad": ("A whole number, 0 or more.", "0 或更大的整数。"),
    "ed.cycles.set": ("Cycles set to {n}.", "循环次数设为 {n}。"),
    "ed.run.line": ("order {order} (R)  speed {speed} (+/-)  {cycles} (#)", "顺序 {order}（R）  速度 {speed}（+/-）  {cycles}（#）"),
    "ed.run.forward": ("forward", "正序"),
    "ed.run.reverse": ("REVERSE", "倒序"),
    "ed.run.unknown": ("?", "?"),
    "ed.run.cycles": ("cycle {count}/{total}", "循环 {count}/{total}"),
    "ed.run.endless": ("endless", "无限"),
    "ed.why.order_running": ("A job is running: stop it to change the run order.", "作业运行中：停止后才能更改运行顺序。"),
    "ed.insert.title": ("Insert an instruction (type to search, enter picks)", "插入指令（输入搜索，回车选择）"),
    "ed.insert.filter": ("search", "搜索"),
    "ed.form.teach": ("Teach {point} as line {line}", "示教 {point} 为第{line}行"),
    "ed.form.edit": ("Edit motion line {line}", "编辑运动指令 第{line}行"),
    "ed.form.keys": ("enter on a row edits it, left/right steps; ctrl+s or enter on Apply sends; escape closes", "行上回车编辑，左右切换；ctrl+s 或在应用上回车发送；Esc 关闭"),
    "ed.confirm.retouch": ("Overwrite {point} (line {line}) with the current position?", "用当前位置覆盖 {point}（第{line}行）？"),
    "ed.confirm.delete": ("Delete {n} lines ({lo}..{hi})?", "删除 {n} 行（{lo}..{hi}）？"),
    "ed.text.error": ("[pendant] not applied, nothing sent: {why}\n  fix the listing and save again, or quit without saving to cancel", "[pendant] 未应用，未发送：{why}\n  修改后再保存，或不保存退出以取消"),
    "ed.text.failed": ("The editor did not save (nothing sent).", "编辑器未保存（未发送）。"),
    "ed.act.teach.short": ("Teach", "示教"),
    "ed.act.teach": ("Teach: a motion line to the current position", "示教：插入到当前位置的运动指令"),
    "ed.act.retouch": ("Re-teach the point at the cursor", "重新示教光标处的点"),
    "ed.act.insert.short": ("Insert", "插入"),
    "ed.act.insert": ("Insert an instruction", "插入指令"),
    "ed.act.delete.short": ("Delete", "删除"),
    "ed.act.delete": ("Delete the line(s)", "删除行"),
    "ed.act.comment.short": ("Comment", "注释"),
    "ed.act.comment": ("Comment / uncomment the line(s)", "注释 / 取消注释"),
    "ed.act.cut.short": ("Cut", "剪切"),
    "ed.act.cut": ("Cut the line(s) to the clipboard", "剪切行到剪贴板"),
    "ed.act.copy.short": ("Copy", "复制"),
    "ed.act.copy": ("Copy the line(s) to the clipboard", "复制行到剪贴板"),
    "ed.act.paste.short": ("Paste", "粘贴"),
    "ed.act.paste": ("Paste the clipboard after the cursor line", "在光标行后粘贴"),
    "ed.act.paste_before": ("Paste the clipboard before the cursor line", "在光标行前粘贴"),
    "ed.act.undo.short": ("Undo", "撤销"),
    "ed.act.undo": ("Undo the last edit", "撤销上一编辑"),
    "ed.act.redo": ("Redo", "重做"),
    "ed.act.select_up": ("Select lines upwards", "向上选择行"),
    "ed.act.select_down": ("Select lines downwards", "向下选择行"),
    "ed.act.move_up": ("Move the line(s) up", "上移行"),
    "ed.act.move_down": ("Move the line(s) down", "下移行"),
    "ed.act.check.short": ("Check", "检测"),
    "ed.act.check": ("Syntax check", "语法检测"),
    "ed.act.goto": ("Go to line", "转到行"),
    "ed.act.run.short": ("Run", "运行"),
    "ed.act.run": ("Run from the cursor line", "从光标行运行"),
    "ed.act.step": ("Step: one line per start", "单步：每次运行一行"),
    "ed.act.cycles": ("Set the cycle count", "设置循环次数"),
    "ed.act.reverse": ("Run order: forward / reverse", "运行顺序：正序 / 倒序"),
    "ed.act.speed_up": ("Speed up (run and jog)", "速度加（运行与点动）"),
    "ed.act.speed_down": ("Speed down (run and jog)", "速度减（运行与点动）"),
    "ed.act.follow": ("Follow the running line", "跟随运行行"),
    "ed.act.text": ("Edit as text in $EDITOR", "在 $EDITOR 中以文本编辑"),
    "ed.act.open": ("Open a job", "打开作业"),
    "ed.act.reload": ("Reload the job", "重新读取作业"),
}
#: The syntax check's problems (protocol/jobcheck.py) in Chinese, by code; the English is the
#: checker's own text. tests/test_jobcheck.py holds every code to having both.
CHECK_ZH: dict[str, str] = {
    "else_outside": "{op} 不在 IF 块内",
    "close_without_open": "{op} 缺少对应的 {opener}",
    "close_mismatch": "{op} 结束的是第{at}行的 {top}，它需要 {needs}",
    "open_without_close": "{op} 缺少对应的 {closer}",
    "label_twice": "标签 *{label} 与第{other}行重复",
    "no_label": "JUMP *{label}：作业中没有跳转目标标签 *{label}",
    "no_point": "{op} 到 {point}：作业中没有该点",
    "din_type": "DIN 把输入（0/1）读入 {var}：请用布尔型（B）或整型（I）变量",
    "ain_type": "AIN 把电压读入 {var}：请用实数型（D）变量",
    "int_fraction": "{op} {var} {value}：{var} 为整型，{value} 不是整数",
    "bool_value": "{op} {var} {value}：{var} 为布尔型（0 或 1）",
    "string_number": "{op} {var}：{var} 为字符串，不是数值",
    "string_var": "{op} {var} {value}：{value} 是字符串变量",
    "bool_arith": "{op} {var}：不能对布尔型变量做算术运算",
    "param_bool": "{op} {param}={var}：布尔型变量不是数值",
    "param_string": "{op} {param}={var}：字符串变量不是数值",
}

#: An edit that no longer fits the job (protocol/jobedit.py EditError), in Chinese, by code.
EDIT_ERROR_ZH: dict[str, str] = {
    "insert_beyond": "在第{line}行插入：作业只有第 2..{last} 行（END）",
    "modify_no_line": "修改第{line}行：该行没有指令",
    "delete_no_line": "删除第{line}行：该行没有指令",
    "modify_changed": "修改第{line}行：该行现在是 {now!r}，不是 {was!r}（作业已改变）",
    "delete_changed": "删除第{line}行：该行现在是 {now!r}，不是 {was!r}（作业已改变）",
}

for _code, _en in PROBLEM_TEXTS.items():
    STRINGS[f"chk.{_code}"] = (_en, CHECK_ZH.get(_code, ""))
for _code, _en in EDIT_ERROR_TEXTS.items():
    STRINGS[f"ed.err.{_code}"] = (_en, EDIT_ERROR_ZH.get(_code, ""))
for _k, _v2 in STRINGS.items():
    i18n.STRINGS.setdefault(_k, _v2)


def _register_palette() -> None:
    for bid, long_id in (("editor.teach", "ed.act.teach"), ("editor.insert", "ed.act.insert"), ("editor.delete", "ed.act.delete"),
                         ("editor.comment", "ed.act.comment"), ("editor.cut", "ed.act.cut"), ("editor.copy", "ed.act.copy"),
                         ("editor.paste", "ed.act.paste"), ("editor.undo", "ed.act.undo"), ("editor.check", "ed.act.check"),
                         ("editor.run", "ed.act.run"), ("editor.reverse", "ed.act.reverse")):
        i18n.ACTION_DESCRIPTIONS.setdefault(bid, long_id)


_register_palette()

"""IO page (f6): digital and analog inputs and outputs, live, with names; forcing outputs safely.

Layout: the four kinds side by side (DIN, DOUT, AIN, AOUT), one port a line. At 80x24 a column is
19 cells (port, symbol, value in words, a cut name) and 16 ports per kind fit; from WIDE columns
each column also shows the board and the whole name, and a tall terminal shows more ports. Values
read without colour: ``● ON`` / ``○ OFF`` / ``2.50 V``, ``·  --`` for a port the controller says it
does not have (-1), ``?`` before a value that is stale, ``→`` a write not confirmed yet, ``✖`` a
write the controller did not take.

Cost: :class:`IoGrid` keeps its lines and repaints only the lines that changed, so one input
toggling repaints one line, and nothing changing paints nothing. The page asks for the "io" poll
(>= 5 Hz) only while it is shown.
"""

from __future__ import annotations

import asyncio
import time
from typing import Any, Iterable

from rich.segment import Segment
from rich.style import Style
from rich.text import Text
from textual import events, on
from textual.binding import Binding
from textual.containers import Vertical, VerticalScroll
from textual.geometry import Region
from textual.reactive import reactive
from textual.screen import ModalScreen
from textual.strip import Strip
from textual.widget import Widget
from textual.widgets import Input, Static

from pendant_tui import i18n
from pendant_tui.domains.io import DIGITAL, KIND_LABEL, IoNameEdit, IoPortMessage, IoPortReset
from pendant_tui.glyphs import g
from pendant_tui.i18n import t
from pendant_tui.widgets.confirm import Confirm
from pendant_tui.widgets.form import ParamForm
from protocol.models.io import IO_KINDS, AoutSet, IoSafeCheck, IoStatusOutputs, RobotStatusOutputs
from screens.base import PendantPage

WIDE = 120  # columns from which each column shows the board and whole names
#: How long a forced output waits for its read-back before the form says so (seconds).
READBACK_S = 1.5


class IoGrid(Widget):
    """Lines of (text, style) runs; setting ``lines`` repaints only the lines that differ."""

    DEFAULT_CSS = "IoGrid { height: 1fr; }"

    lines: reactive[tuple] = reactive(tuple, always_update=True, repaint=False, layout=False)

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        self._strips: dict[int, Strip] = {}

    def watch_lines(self, old: tuple, new: tuple) -> None:
        width = self.size.width
        for y in range(max(len(old), len(new))):
            a = old[y] if y < len(old) else None
            b = new[y] if y < len(new) else None
            if a != b:
                self._strips.pop(y, None)
                self.refresh(Region(0, y, width, 1))

    def on_resize(self) -> None:
        self._strips.clear()

    def render_line(self, y: int) -> Strip:
        width = self.size.width
        strip = self._strips.get(y)
        if strip is None:
            line = self.lines[y] if y < len(self.lines) else ()
            base = self.rich_style
            segs = [Segment(text, base + Style.parse(style) if style else base) for text, style in line]
            strip = Strip(segs).adjust_cell_length(width, base)
            self._strips[y] = strip
        return strip


def _fit(text: str, width: int) -> str:
    cut = Text(text, no_wrap=True)
    cut.truncate(width, overflow="ellipsis", pad=True)
    return cut.plain


class FormModal(ModalScreen[None]):
    """ParamForms over the page: each form's Apply runs its async ``apply(form, payload)``."""

    DEFAULT_CSS = """
    FormModal { align: center middle; }
    FormModal > Vertical { width: 76; max-width: 98%; height: auto; max-height: 95%; border: heavy $accent; background: $surface; padding: 0 1; }
    FormModal VerticalScroll { height: auto; max-height: 1fr; }
    FormModal .fm-hint { height: 1; color: $text-muted; }
    """
    BINDINGS = [Binding("escape", "close", show=False)]

    def __init__(self, forms: list[tuple[ParamForm, Any]]) -> None:
        super().__init__()
        self.forms = forms

    def compose(self):
        with Vertical():
            with VerticalScroll():
                for form, _apply in self.forms:
                    yield form
            yield Static(t("io.form.hint"), classes="fm-hint")

    def on_mount(self) -> None:
        self.forms[0][0].focus()
        rows = list(self.forms[0][0].query("FieldRow"))
        editable = [r for r in rows if not r.desc.fixed]
        (editable or rows or [self.forms[0][0]])[0].focus()

    def action_close(self) -> None:
        self.dismiss(None)

    @on(ParamForm.Apply)
    def _apply(self, event: ParamForm.Apply) -> None:
        event.stop()
        for form, apply in self.forms:
            if form is event.form:
                # A worker, not awaited here: the apply may open a Confirm over this modal, which
                # needs this screen's message pump free.
                self.run_worker(self._run(form, apply, event.payload), group="io-apply")

    @staticmethod
    async def _run(form: ParamForm, apply, payload) -> None:
        try:
            await apply(form, payload)
        except Exception as exc:  # a failed apply keeps every edit and says why
            form.apply_failed(f"{type(exc).__name__}: {exc}")


class IoPage(PendantPage):
    PAGE_ID = "io"
    TITLE_KEY = "page.io"
    WANTS = ("io",)

    DEFAULT_CSS = """
    IoPage > #io-body { height: 1fr; }
    IoPage #io-detail { height: 1; padding: 0 1; }
    IoPage #io-result { height: 1; padding: 0 1; }
    IoPage #io-keys { height: 1; padding: 0 1; color: $text-muted; }
    IoPage #io-input { height: 1; border: none; padding: 0 1; display: none; }
    IoPage #io-input.-open { display: block; }
    """

    BINDINGS = [
        Binding("enter", "activate", "io.act.activate", id="io.activate"),
        Binding("1", "force(1)", "io.act.on", show=False, id="io.on"),
        Binding("0", "force(0)", "io.act.off", show=False, id="io.off"),
        Binding("g", "goto", "io.act.goto", id="io.goto"),
        Binding("slash", "filter", "io.act.filter", id="io.filter", key_display="/"),
        Binding("o", "only_on", "io.act.only_on", id="io.only_on"),
        Binding("n", "only_named", "io.act.only_named", id="io.only_named"),
        Binding("e", "edit_name", "io.act.name", id="io.name"),
        Binding("p", "port_settings", "io.act.port", show=False, id="io.port"),
        Binding("f", "functions", "io.act.functions", show=False, id="io.functions"),
        Binding("left", "move(-1, 0)", show=False),
        Binding("right", "move(1, 0)", show=False),
        Binding("up", "move(0, -1)", show=False),
        Binding("down", "move(0, 1)", show=False),
        Binding("pageup", "move(0, -8)", show=False),
        Binding("pagedown", "move(0, 8)", show=False),
        Binding("home", "edge(0)", show=False),
        Binding("end", "edge(1)", show=False),
    ]

    def __init__(self) -> None:
        super().__init__()
        self.kind = "din"  # the selected column
        self.port: dict[str, int] = dict.fromkeys(IO_KINDS, 1)  # the selected port of each kind
        self.top: dict[str, int] = dict.fromkeys(IO_KINDS, 0)  # first row shown of each kind
        self.name_filter = ""
        self.only_on = False
        self.only_named = False
        self.result = ""  # the last action's outcome, in words
        self._input_for: str | None = None  # "goto" | "filter" while the input line is open

    def compose_page(self) -> Iterable:
        with Vertical(id="io-body"):
            yield IoGrid(id="io-grid")
            yield Static("", id="io-detail")
            yield Static("", id="io-result")
            yield Static("", id="io-keys")
            yield Input(id="io-input", disabled=True)  # closed: never takes the focus (nor the keys)

    @property
    def io(self):
        return self.store.io

    # ---------------------------------------------------------------- which ports show
    def ports(self, kind: str) -> list[int]:
        """The ports of ``kind`` that pass the filters, in order (absent ports too, unfiltered)."""
        io = self.io
        n = max(io.count(kind), len(io.state.io_values.get(kind, ())))
        out = []
        query = self.name_filter.lower().split()
        for p in range(1, n + 1):
            v = io.value(kind, p)
            name = io.name(kind, p)
            if self.only_on and not v:
                continue  # OFF, 0 V and absent ports
            if self.only_named and not name:
                continue
            if query:
                hay = f"{KIND_LABEL[kind]} {p} {name}".lower()
                if not all(w in hay for w in query):
                    continue
            out.append(p)
        return out

    # ---------------------------------------------------------------- painting
    def on_store_change(self, changed) -> None:
        self.paint()

    def on_resize(self, event) -> None:
        super().on_resize(event)
        self.call_after_refresh(self.paint)

    def _cell(self, kind: str, port: int, width: int, wide: bool, stale: bool) -> list[tuple[str, str]]:
        io = self.io
        v = io.value(kind, port)
        w = io.state.io_writes.get((kind, port))
        selected = kind == self.kind and port == self.port[kind]
        if v is None:
            sym, word, style = g("io.absent"), t("io.absent"), "dim"
        elif kind in DIGITAL:
            on = v >= 0.5
            sym, word, style = (g("io.on"), t("io.on"), "bold") if on else (g("io.off"), t("io.off"), "")
        else:
            sym, word, style = " ", f"{v:5.2f} V", "bold" if v else ""
        mark = " "
        if stale:
            mark, style = "?", "dim"
        if w is not None:
            mark = g("io.pending") if w.taken is None else g("io.refused")
            style = "bold yellow" if w.taken is None else "bold reverse"
        head = f"{port:>3}{mark}{sym} {word:<7}" if kind not in DIGITAL else f"{port:>3}{mark}{sym} {word:<3}"
        name = io.name(kind, port)
        board = io.board_of(kind, port) if wide else None
        if board is not None:  # wide: the whole name, then where the port is (board.port)
            text = _fit(f"{head} {_fit(name, 16)} {t('io.board.short', board=board[0], port=board[1])}", width)
        else:
            text = _fit(f"{head} {name}", width)
        if selected:
            style = (style + " reverse").strip() if "reverse" not in style else "bold underline"
        return [(text, style)]

    def paint(self) -> None:
        grid = self.query_one(IoGrid)
        width, height = grid.size.width or self.app.size.width, grid.size.height
        if height <= 1:
            return
        wide = width >= WIDE
        colw = max(8, (width - 3) // 4)
        rows = height - 1
        lines: list[list[tuple[str, str]]] = [[] for _ in range(height)]
        sep = (g("sep"), "dim")
        for i, kind in enumerate(IO_KINDS):
            ports = self.ports(kind)
            stale = self.io.stale(kind)
            sel = self.port[kind]
            if ports and sel not in ports:  # the filter took it away: the nearest shown port
                sel = self.port[kind] = min(ports, key=lambda p: abs(p - sel))
            idx = ports.index(sel) if sel in ports else 0
            top = self.top[kind]
            if idx < top:
                top = idx
            elif idx >= top + rows:
                top = idx - rows + 1
            top = self.top[kind] = max(0, min(top, max(0, len(ports) - rows)))
            more = f" {top + 1}-{min(len(ports), top + rows)}/{len(ports)}" if len(ports) > rows else f" {len(ports)}"
            more = more if len(ports) > rows else f" {self.io.count(kind)}"
            title = KIND_LABEL[kind] + (" " + t("io.stale") if stale else more)
            head_style = "bold reverse" if kind == self.kind else "bold"
            if i:
                lines[0].append(sep)
            lines[0].append((_fit(title, colw), head_style))
            for r in range(rows):
                if i:
                    lines[r + 1].append(sep)
                if top + r < len(ports):
                    lines[r + 1].extend(self._cell(kind, ports[top + r], colw, wide, stale))
                else:
                    lines[r + 1].append((" " * colw, ""))
        grid.lines = tuple(tuple(line) for line in lines)
        self._paint_detail()

    def _paint_detail(self) -> None:
        io = self.io
        kind, port = self.kind, self.port[self.kind]
        v = io.value(kind, port)
        name = io.name(kind, port)
        label = f"{KIND_LABEL[kind]} {port}" + (f" {name}" if name else "")
        if v is None:
            value = t("io.absent.long")
        elif kind in DIGITAL:
            value = t("io.on") if v >= 0.5 else t("io.off")
        else:
            value = f"{v:.2f} V"
        board = io.board_of(kind, port)
        where = t("io.board", board=board[0], port=board[1]) if board else ""
        w = io.state.io_writes.get((kind, port))
        state = ""
        if w is not None and w.taken is None:
            state = t("io.write.pending", want=self._words(kind, w.want))
        elif w is not None:
            state = t("io.write.refused", want=self._words(kind, w.want), got=self._words(kind, w.got))
        filters = [f for f, on in ((t("io.filter.on"), self.only_on), (t("io.filter.named"), self.only_named)) if on]
        if self.name_filter:
            filters.append(f"/{self.name_filter}")
        parts = [label, value + (" " + t("io.stale") if io.stale(kind) else ""), where, state]
        if filters:
            parts.append(t("io.filters", which=", ".join(filters)))
        text = Text(f" {g('sep')} ".join(p for p in parts if p), no_wrap=True, overflow="ellipsis")
        detail = self.query_one("#io-detail", Static)
        if getattr(self, "_detail_text", None) != text.plain:
            self._detail_text = text.plain
            detail.update(text)
        result = self.query_one("#io-result", Static)
        if getattr(self, "_result_text", None) != self.result:
            self._result_text = self.result
            result.update(Text(self.result, no_wrap=True, overflow="ellipsis"))

    @staticmethod
    def _words(kind: str, v: float | None) -> str:
        if v is None:
            return t("io.absent")
        if kind in DIGITAL:
            return t("io.on") if v >= 0.5 else t("io.off")
        return f"{v:.2f} V"

    def say(self, text: str) -> None:
        self.result = text
        self._paint_detail()

    def relabel(self) -> None:
        self.query_one("#io-keys", Static).update(Text(t("io.keys"), no_wrap=True, overflow="ellipsis"))
        self.paint()

    def on_mount(self) -> None:
        super().on_mount()
        self.relabel()

    # ---------------------------------------------------------------- moving
    def action_move(self, dk: int, dp: int) -> None:
        if dk:
            i = (IO_KINDS.index(self.kind) + dk) % len(IO_KINDS)
            self.kind = IO_KINDS[i]
        if dp:
            ports = self.ports(self.kind)
            if ports:
                cur = self.port[self.kind]
                idx = ports.index(cur) if cur in ports else 0
                self.port[self.kind] = ports[max(0, min(len(ports) - 1, idx + dp))]
        self.paint()

    def action_edge(self, end: int) -> None:
        ports = self.ports(self.kind)
        if ports:
            self.port[self.kind] = ports[-1] if end else ports[0]
        self.paint()

    def select(self, kind: str, port: int) -> None:
        self.kind = kind
        self.port[kind] = port
        self.paint()

    # ---------------------------------------------------------------- the input line (g, /)
    def _open_input(self, what: str, placeholder: str, value: str = "") -> None:
        box = self.query_one("#io-input", Input)
        self._input_for = what
        box.placeholder = placeholder
        box.value = value
        box.disabled = False
        box.takes_space = what == "filter"  # a name has spaces; the app's STOP rule reads this (as for FieldInput)
        box.add_class("-open")
        box.focus()

    def _close_input(self) -> None:
        box = self.query_one("#io-input", Input)
        box.remove_class("-open")
        box.disabled = True
        self._input_for = None
        self.set_focus(None)

    def action_goto(self) -> None:
        self._open_input("goto", t("io.goto.hint", kind=KIND_LABEL[self.kind]))

    def action_filter(self) -> None:
        self._open_input("filter", t("io.filter.hint"), self.name_filter)

    @on(Input.Changed, "#io-input")
    def _typed(self, event: Input.Changed) -> None:
        if self._input_for == "filter":
            self.name_filter = event.value.strip()
            self.paint()

    @on(Input.Submitted, "#io-input")
    def _submitted(self, event: Input.Submitted) -> None:
        self._submit(event.value)

    def _submit(self, value: str) -> None:
        what, text = self._input_for, value.strip()
        if what == "goto":
            why = self.goto(text)
            if why:
                self.say(why)  # the line stays open with the text: nothing is lost
                return
            self.say("")
        self._close_input()
        self.paint()

    def _keys_for(self, action: str) -> set[str]:
        return {k for k, bs in self._bindings.key_to_bindings.items() for b in bs if b.action == action}

    def on_key(self, event: events.Key) -> None:
        box = self.query_one("#io-input", Input)
        if self._input_for is None and not self.too_small:
            # g and / open the line at once, not as a binding's action (which runs after the keys
            # already queued): "g dout5 enter" typed in one burst all lands in the line.
            for action in ("goto", "filter"):
                if event.key in self._keys_for(action):
                    event.stop()
                    event.prevent_default()
                    getattr(self, f"action_{action}")()
                    return
        if self._input_for is not None and not box.has_focus:
            # Typed right after g or / (a paste, a fast typist): the focus has not reached the
            # line yet. The keys are the line's, not the page's (o, n, 1, 0 would act on ports).
            if event.key == "enter":
                event.stop()
                event.prevent_default()
                self._submit(box.value)
                return
            if event.is_printable and event.character:
                event.stop()
                event.prevent_default()
                box.insert_text_at_cursor(event.character)
                return
        if event.key == "escape" and self._input_for is not None:
            event.stop()
            if self._input_for == "filter":
                self.name_filter = ""
            self._close_input()
            self.paint()

    def goto(self, text: str) -> str | None:
        """Jump to "5" (in the selected kind) or "dout 5"; the reason when there is no such port."""
        words = text.lower().replace(":", " ").split()
        kind = self.kind
        if words and words[0].rstrip("0123456789") in IO_KINDS:
            head = words[0].rstrip("0123456789")
            rest = words[0][len(head):]
            kind, words = head, ([rest] if rest else []) + words[1:]
        if len(words) != 1 or not words[0].isdigit():
            return t("io.goto.bad", text=text)
        port = int(words[0])
        why = self.io.port_problem(kind, port)
        if why:
            return t("io.goto.none", why=why)
        if port not in self.ports(kind):  # hidden by a filter: clear the filters to show it
            self.only_on = self.only_named = False
            self.name_filter = ""
        self.select(kind, port)
        return None

    def show_port(self, kind: str, port: int) -> None:
        """Another page hands over a port to show (its IO link key), as Programs hands a job to the
        editor: selected, the filters cleared if they hid it; the reason when there is no such port."""
        why = self.goto(f"{kind} {port}")
        self.say(why or "")
        self.paint()

    def action_only_on(self) -> None:
        self.only_on = not self.only_on
        self.paint()

    def action_only_named(self) -> None:
        self.only_named = not self.only_named
        self.paint()

    # ---------------------------------------------------------------- forcing outputs
    def _label(self, kind: str, port: int) -> str:
        name = self.io.name(kind, port)
        return f"{KIND_LABEL[kind]} {port}" + (f" {name}" if name else "")

    def _risk(self) -> str | None:
        """Why forcing an output now needs a confirmation (words), None in teach mode with no job running."""
        s = self.store.state
        if s.run_status == 2:
            return t("io.risk.job", job=s.job or "?")
        if s.mode == 2:
            return t("io.risk.run")
        if s.mode == 1:
            return t("io.risk.remote")
        return None

    def action_activate(self) -> None:
        kind, port = self.kind, self.port[self.kind]
        if kind == "dout":
            v = self.io.value(kind, port)
            self.force_dout(port, not (v is not None and v >= 0.5))
        elif kind == "aout":
            self.open_aout_form(port)
        else:
            self.say(t("io.input.readonly", port=self._label(kind, port)))

    def action_force(self, level: int) -> None:
        if self.kind == "dout":
            self.force_dout(self.port["dout"], bool(level))
        else:
            self.say(t("io.force.only_dout"))

    def force_dout(self, port: int, on: bool) -> None:
        why = self.io.port_problem("dout", port)
        if why:
            self.say(why)
            return
        risk = self._risk()

        def go(ok: bool | None = True) -> None:
            if not ok:
                self.say(t("io.force.cancelled", port=self._label("dout", port)))
                return
            err = self.io.set_dout(port, on)
            word = t("io.on") if on else t("io.off")
            self.say(t("io.force.failed", port=self._label("dout", port), why=err) if err else
                     t("io.force.sent", port=self._label("dout", port), value=word))
            self.paint()

        if risk is None:
            go()
        else:
            word = t("io.on") if on else t("io.off")
            self.app.push_screen(Confirm(t("io.confirm", port=self._label("dout", port), value=word, risk=risk)), go)

    def open_aout_form(self, port: int) -> None:
        why = self.io.port_problem("aout", port)
        if why:
            self.say(why)
            return
        form = ParamForm(AoutSet, fixed={"port": port}, title=t("io.form.aout", port=self._label("aout", port)))
        v = self.io.value("aout", port)
        form.current = {"port": port, "value": v if v is not None else 0.0}
        risk = self._risk()

        async def apply(form: ParamForm, payload) -> None:
            if risk is not None:
                answer: asyncio.Future = asyncio.get_running_loop().create_future()
                question = t("io.confirm", port=self._label("aout", port), value=f"{payload.value:g} V", risk=risk)
                self.app.push_screen(Confirm(question), lambda ok: answer.done() or answer.set_result(bool(ok)))
                ok = await answer
                if not ok:
                    form.apply_failed(t("io.force.cancelled", port=self._label("aout", port)))
                    return
            err = self.io.set_aout(port, payload.value)
            if err:
                form.apply_failed(err)
                return
            got = await self._readback("aout", port)
            form.applied({"port": port, "value": got if got is not None else None})

        self.app.push_screen(FormModal([(form, apply)]))

    async def _readback(self, kind: str, port: int) -> float | None:
        """Wait for the write's read-back: the value the controller holds (confirmed or not)."""
        end = time.monotonic() + READBACK_S
        while time.monotonic() < end:
            w = self.io.state.io_writes.get((kind, port))
            if w is None or w.taken is False:
                break
            await asyncio.sleep(0.05)
        return self.io.value(kind, port)

    # ---------------------------------------------------------------- names and settings
    def action_edit_name(self) -> None:
        kind, port = self.kind, self.port[self.kind]
        why = self.io.port_problem(kind, port)
        if why:
            self.say(why)
            return
        form = ParamForm(IoNameEdit, fixed={"port": port}, title=t("io.form.name", port=f"{KIND_LABEL[kind]} {port}"))
        form.current = {"port": port, "name": self.io.name(kind, port)}

        async def apply(form: ParamForm, payload) -> None:
            taken, why = await self.io.set_name(kind, port, payload.name)
            if not taken and why and self.io.name(kind, port) == form.current.get("name"):
                form.apply_failed(why)
                return
            form.applied({"port": port, "name": self.io.name(kind, port)})
            self.paint()

        self.app.push_screen(FormModal([(form, apply)]))

    def action_port_settings(self) -> None:
        """IO reset on stop (a DOUT) and the message a DIN/DOUT triggers, for the selected port."""
        kind, port = self.kind, self.port[self.kind]
        if kind not in DIGITAL:
            self.say(t("io.port.digital_only"))
            return
        self.run_worker(self._port_settings(kind, port), exclusive=True, group="io-forms")

    async def _port_settings(self, kind: str, port: int) -> None:
        io, robot = self.io, self.store.state.robot
        forms: list[tuple[ParamForm, Any]] = []
        if kind == "dout":
            for rtype in (1, 2, 3):
                query = {"robot": robot, "type": rtype}
                table = await io.read_setting("reset", query) or {}
                form = ParamForm(IoPortReset, fixed={"type": rtype}, title=t("io.form.reset", port=self._label(kind, port)))
                form.current = _entry(table, port, rtype)

                async def apply(form, payload, query=query, rtype=rtype):
                    table = io.state.io_settings.get("reset") if io.state.io_settings.get("reset", {}).get("type") == rtype else None
                    table = table or await io.read_setting("reset", query) or {}
                    en, val = _put(table.get("enable"), port, payload.enable), _put(table.get("value"), port, payload.value)
                    back = await io.write_setting("reset", {"robot": robot, "type": rtype, "enable": en, "value": val}, query)
                    if back is None:
                        form.apply_failed(t("io.form.noanswer"))
                    else:
                        form.applied(_entry(back, port, rtype))

                forms.append((form, apply))
        key = f"{kind}_messages"
        msgs = await io.read_setting(key) or {}
        form = ParamForm(IoPortMessage, title=t("io.form.message", port=self._label(kind, port)))
        form.current = _msg_entry(msgs, port)

        async def apply_msg(form, payload):
            cur = io.state.io_settings.get(key) or {}
            body = {f: _put(cur.get(f), port, getattr(payload, f), "" if f == "msg" else 0) for f in ("enable", "value", "msg")}
            back = await io.write_setting(key, body)
            if back is None:
                form.apply_failed(t("io.form.noanswer"))
            else:
                form.applied(_msg_entry(back, port))

        forms.append((form, apply_msg))
        self.app.push_screen(FormModal(forms))

    def action_functions(self) -> None:
        self.run_worker(self._functions(), exclusive=True, group="io-forms")

    async def _functions(self) -> None:
        """The controller-wide IO functions: status-indication outputs (all and this robot's), safety monitoring."""
        io, robot = self.io, self.store.state.robot
        status = await io.read_setting("status_outputs") or {}
        safety = await io.read_setting("safety", {"robot": robot}) or {}
        top = ParamForm(IoStatusOutputs, only=("startUp", "teachOut", "runOut", "remoteOut"), title=t("io.form.status"))
        top.current = {k: v for k, v in status.items() if k != "outPut"}
        mine = ParamForm(RobotStatusOutputs, title=t("io.form.status_robot", robot=robot))
        outs = list(status.get("outPut") or [])
        mine.current = outs[robot - 1] if len(outs) >= robot and isinstance(outs[robot - 1], dict) else {}
        safe = ParamForm(IoSafeCheck, fixed={"robot": robot}, title=t("io.form.safety", robot=robot))
        safe.current = safety

        async def apply_top(form, payload):
            back = await io.write_setting("status_outputs", payload.wire_dict())
            form.apply_failed(t("io.form.noanswer")) if back is None else form.applied({k: v for k, v in back.items() if k != "outPut"})

        async def apply_mine(form, payload):
            cur = list((io.state.io_settings.get("status_outputs") or {}).get("outPut") or [])
            cur += [{}] * (robot - len(cur))
            cur[robot - 1] = {**(cur[robot - 1] or {}), **payload.wire_dict()}
            back = await io.write_setting("status_outputs", {"outPut": cur})
            got = list((back or {}).get("outPut") or [])
            form.apply_failed(t("io.form.noanswer")) if back is None else form.applied(got[robot - 1] if len(got) >= robot else {})

        async def apply_safe(form, payload):
            back = await io.write_setting("safety", payload.wire_dict(), {"robot": robot})
            form.apply_failed(t("io.form.noanswer")) if back is None else form.applied(back)

        self.app.push_screen(FormModal([(top, apply_top), (mine, apply_mine), (safe, apply_safe)]))


def _put(lst: Any, port: int, value: Any, fill: Any = 0) -> list:
    out = list(lst) if isinstance(lst, list) else []
    out += [fill] * max(0, port - len(out))
    out[port - 1] = value
    return out


def _entry(table: dict, port: int, rtype: int) -> dict:
    def at(name: str) -> int:
        lst = table.get(name)
        return int(lst[port - 1]) if isinstance(lst, list) and len(lst) >= port else 0

    return {"type": rtype, "enable": at("enable"), "value": at("value")}


def _msg_entry(table: dict, port: int) -> dict:
    def at(name: str, default: Any) -> Any:
        lst = table.get(name)
        return lst[port - 1] if isinstance(lst, list) and len(lst) >= port else default

    return {"enable": int(at("enable", 0)), "value": int(at("value", 1)), "msg": str(at("msg", ""))}


STRINGS: dict[str, tuple[str, str]] = {
    # "io.on" / "io.off": pendant_tui/domains/io.py (the job-wait texts use them too)
    "io.absent": ("--", "--"),
    "io.absent.long": ("no such port (the controller reports -1)", "无此端口（控制器返回 -1）"),
    "io.stale": ("STALE", "已过期"),
    "io.board": ("board {board} port {port}", "板 {board} 端口 {port}"),
    "io.board.short": ("B{board}.{port}", "板{board}.{port}"),
    "io.write.pending": ("set {want}: waiting for the read-back", "设为{want}：等待回读"),
    "io.write.refused": ("NOT TAKEN: asked {want}, controller has {got}", "未生效：请求{want}，控制器为{got}"),
    "io.filters": ("showing {which}", "筛选：{which}"),
    "io.filter.on": ("only ON", "仅开"),
    "io.filter.named": ("only named", "仅已命名"),
    "io.filter.hint": ("Filter by name (enter keeps it, escape clears it)", "按名称筛选（回车保留，Esc 清除）"),
    "io.goto.hint": ("Go to port: a number ({kind}) or 'dout 5' (enter goes, escape cancels)", "转到端口：编号（{kind}）或 'dout 5'（回车转到，Esc 取消）"),
    "io.goto.bad": ("'{text}' is not a port: type a number or 'dout 5'", "'{text}' 不是端口：请输入编号或 'dout 5'"),
    "io.goto.none": ("No such port: {why}", "无此端口：{why}"),
    "io.risk.job": ("while job {job} runs", "作业 {job} 运行中"),
    "io.risk.run": ("in run mode", "运行模式下"),
    "io.risk.remote": ("in remote mode", "远程模式下"),
    "io.confirm": ("{port}: set {value} {risk}?", "{port}：{risk}设为{value}？"),
    "io.force.sent": ("{port}: set {value} sent", "{port}：已发送设为{value}"),
    "io.force.failed": ("{port}: not sent: {why}", "{port}：未发送：{why}"),
    "io.force.cancelled": ("{port}: not changed (cancelled)", "{port}：未修改（已取消）"),
    "io.force.only_dout": ("Only a DOUT is set with 1/0 (enter sets an AOUT).", "只有数字输出可用 1/0 设置（回车设置模拟输出）。"),
    "io.input.readonly": ("{port} is an input: the controller reads it, the pendant cannot set it.", "{port} 是输入：由控制器读取，示教器不能设置。"),
    "io.port.digital_only": ("Reset and message settings are for DIN/DOUT ports.", "复位和消息设置仅用于数字输入/输出。"),
    "io.form.hint": ("enter edit, ctrl+s apply, escape close", "回车编辑，ctrl+s 应用，Esc 关闭"),
    "io.form.aout": ("Set {port}", "设置 {port}"),
    "io.form.name": ("Name of {port}", "{port} 的名称"),
    "io.form.reset": ("{port}: IO reset when a job stops", "{port}：作业停止时IO复位"),
    "io.form.message": ("{port}: message when it changes", "{port}：变化时的消息"),
    "io.form.status": ("Status-indication outputs (DOUT, 0 = none)", "状态提示输出（数字输出，0 = 无）"),
    "io.form.status_robot": ("Status-indication outputs of robot {robot} (DOUT, 0 = none)", "机器人 {robot} 的状态提示输出（数字输出，0 = 无）"),
    "io.form.safety": ("Safety monitoring of robot {robot} (DIN, 0 = none; the level that trips)", "机器人 {robot} 的安全监测（数字输入，0 = 无；触发电平）"),
    "io.form.noanswer": ("The controller did not answer the read-back: not confirmed.", "控制器未应答回读：未确认。"),
    # the page's keys (the footer at 80 columns has room for the app's keys only)
    "io.keys": ("enter toggle/set  1/0 ON/OFF  g go to  / find  o only ON  n named  e name  p port  f func",
                "回车 切换  1/0 开关  g 转到  / 查找  o 仅开  n 已命名  e 命名  p 端口  f 功能"),
    "io.act.activate": ("Toggle/set", "切换/设置"),
    "io.act.on": ("Set ON", "设为开"),
    "io.act.off": ("Set OFF", "设为关"),
    "io.act.goto": ("Go to", "转到"),
    "io.act.filter": ("Filter", "筛选"),
    "io.act.only_on": ("Only ON", "仅开"),
    "io.act.only_named": ("Named", "已命名"),
    "io.act.name": ("Name", "命名"),
    "io.act.port": ("Port settings", "端口设置"),
    "io.act.functions": ("IO functions", "IO功能"),
}
for _k, _v in STRINGS.items():
    i18n.STRINGS.setdefault(_k, _v)

"""Status page: everything an operator checks at a glance.

The status bar items in full, controller version and robot type, positions in the joint and
Cartesian frames, per-axis motor speed, torque and load (bars, and a load history at wide
sizes), run status, cycle count and run time, the current alarms.

Cost: five ``Static`` sections, each rebuilt only when what it shows changed (a signature of
the displayed strings is compared first), so an idle robot paints nothing and a moving one
repaints the axis table at the app's paint rate (<= 20 Hz) and the telemetry rate.
Layout: one column below 120 columns (scrolls at 80x24), two columns at 120 and wider.
"""

from __future__ import annotations

import asyncio
import time
from typing import Any, Iterable

from rich.table import Table
from rich.text import Text
from textual.binding import Binding
from textual.containers import Vertical, VerticalScroll
from textual.widgets import Static

from pendant_tui import i18n
from pendant_tui.axes import MAX_ROWS, robot_type_name, state_layout

from pendant_tui.glyphs import g
from pendant_tui.i18n import stale_mark, t, value_name
from pendant_tui.store import INCH_STEP_TEXT, Conn, StoreState
from pendant_tui.widgets.axis_table import AxisTable
from pendant_tui.widgets.bars import History, frac, hbar, spark
from pendant_tui.widgets.status_bar import target_text
from screens.base import IO_LINK_KEY, PendantPage

WIDE = 120  # columns from which the page uses two columns
SAMPLE_S = 0.25  # load history sample period (the telemetry poll rate)
HIST_W = 20  # samples shown (5 s)

#: axis table cells: name, joint value, Cartesian name, Cartesian value (+ motor cells, history)
POS_W = (4, 12, 4, 12)

SERVO_STYLE = {0: "bold", 1: "bold yellow", 2: "bold white on red", 3: "bold green"}
RUN_STYLE = {0: "bold", 1: "bold yellow", 2: "bold green"}
RECENT_STYLE = {"error": "bold red", "warning": "bold yellow", "info": "bold cyan", "link": "bold magenta"}
RECENT = 12  # log lines shown at wide sizes


def robot_type_text(rt: Any, limits: dict | None = None) -> str:
    """0x2E03 type in words: "6-axis articulated (R_GENERAL_6S)"; unknown codes stay visible."""
    name = robot_type_name(rt, limits)
    if name is None and isinstance(rt, (int, float)) and not isinstance(rt, bool):
        return t("st.type.code", code=int(rt))
    if name is None:
        return t("sb.unknown")
    key = f"st.type.{name}"
    return f"{t(key)} ({name})" if key in i18n.STRINGS else name


def speed_words(speed: int | None) -> str:
    if speed is None:
        return t("sb.unknown")
    if speed > 100:
        return t("st.speed.inch", step=INCH_STEP_TEXT.get(speed, str(speed)))
    return t("st.speed.pct", pct=speed)


def duration_text(seconds: float | None) -> str:
    if seconds is None:
        return t("sb.unknown")
    s = max(0, int(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


def cycles_text(count: int | None, total: int | None) -> str:
    if count is None:
        return t("sb.unknown")
    if total is None:
        return str(count)
    if total == 0:
        return t("st.cycles.endless", n=count)
    return t("st.cycles.of", n=count, total=total)


def clock_text(epoch: float) -> str:
    return time.strftime("%H:%M:%S", time.localtime(epoch))


def _fmt(v: float | None, width: int = 9, digits: int = 3) -> str:
    return ("?" if v is None else f"{v:.{digits}f}").rjust(width)


def _bar_style(f: float) -> str:
    return "green" if f < 0.6 else ("yellow" if f < 0.85 else "bold red")


def link_item(s: StoreState) -> tuple[str, str, str]:
    link = {
        Conn.CONNECTED: t("st.link.live", target=target_text(s)),
        Conn.SYNCING: t("st.link.syncing", target=target_text(s)),
        Conn.CONNECTING: t("st.link.connecting", target=target_text(s)),
        Conn.LOST: t("st.link.lost", target=target_text(s)),
        Conn.CLOSED: t("st.link.closed", target=target_text(s)),
    }[s.conn]
    if s.no_answer:
        link = t("st.link.no_answer", target=target_text(s))
    elif s.silent_since is not None and s.conn is Conn.CONNECTED:  # link up, controller silent
        link = t("st.link.silent", target=target_text(s), secs=f"{time.monotonic() - s.silent_since:.0f}")
    elif s.frozen_since is not None and s.conn is Conn.CONNECTED:
        link = t("st.link.frozen", target=target_text(s))
    if s.wrong_generation is not None:
        link = t("st.link.generation", target=target_text(s))
    return t("st.link"), link, "bold green" if s.live else "bold white on red"


def state_items(s: StoreState) -> list[tuple[str, str, str]]:
    """(label, value, style) of the status bar items, in full words, in display order."""
    robot = t("st.robot.of", n=s.robot, total=s.robot_count) if s.robot_count else str(s.robot)
    alarms = len(s.alarms) + (1 if s.servo == 2 and not s.alarms else 0)
    known = s.synced_at is not None  # never read: "?", not "none"
    alarm = t("st.alarm.n", n=alarms) if alarms else (t("st.alarm.none") if known else t("sb.unknown"))
    tool = t("st.tool.flange") if s.tool == 0 else ("?" if s.tool is None else str(s.tool))
    user = t("st.user.base") if s.user == 0 else ("?" if s.user is None else str(s.user))
    job = s.job if s.job else (t("st.job.none") if known else t("sb.unknown"))
    line = g("none") if s.line is None or not s.job else str(s.line)
    return [
        (t("sb.mode"), value_name("mode", s.mode), "bold cyan"),
        (t("sb.servo"), value_name("servo", s.servo), SERVO_STYLE.get(s.servo, "bold")),
        (t("sb.deadman"), value_name("deadman", s.deadman), "bold green" if s.deadman == 1 else "bold"),
        (t("sb.program"), value_name("run", s.run_status), RUN_STYLE.get(s.run_status, "bold")),
        (t("st.job"), job, "bold"),
        (t("st.line"), line, "bold"),
        (t("sb.speed"), speed_words(s.speed), "bold magenta" if s.inching else "bold"),
        (t("sb.frame"), value_name("coord", s.coord), "bold cyan"),
        (t("st.tool_user"), f"{tool}/{user}", "bold"),
        (t("sb.robot"), robot, "bold"),
        (t("st.alarm"), alarm, "bold white on red" if alarms else "bold green"),
        (t("st.teachbox"), {False: t("st.teachbox.out"), True: t("st.teachbox.ok")}.get(s.teach_box_plugged, t("st.teachbox.none")),
         "bold white on red" if s.teach_box_plugged is False else ("bold" if s.teach_box_plugged else "dim")),
        (t("st.cycles"), cycles_text(s.cycle_count, s.cycle_total), "bold"),
        (t("st.run_time"), duration_text(s.run_time), "bold"),
    ]


def _grid(items: list[tuple[str, str, str]], pairs: int, stale: bool) -> Table:
    g = Table.grid(padding=(0, 1), expand=True)
    for _ in range(pairs):
        g.add_column(style="dim", no_wrap=True)
        g.add_column(ratio=1, no_wrap=True, overflow="ellipsis")
    row: list[Any] = []
    for label, value, style in items:
        v = Text(stale_mark(value, stale), style="dim italic" if stale else style)
        row += [label, v]
        if len(row) == 2 * pairs:
            g.add_row(*row)
            row = []
    if row:
        row += [""] * (2 * pairs - len(row))
        g.add_row(*row)
    return g


class Section(Static):
    """A Static that only repaints when the signature of what it shows changed."""

    def __init__(self, **kw) -> None:
        super().__init__("", **kw)
        self.signature: Any = None
        self._last = 0.0
        self._pending: tuple[Any, Any] | None = None
        self._due = 0.0  # when the pending change is painted
        self._handle: asyncio.TimerHandle | None = None
        self._lines: int | None = None  # lines of the last no-wrap Text shown (None: unknown)

    def show(self, signature: Any, build, min_interval: float = 0.0) -> bool:
        """Repaint with ``build()`` if ``signature`` changed; at most every ``min_interval`` s
        (a change inside the interval is painted when it ends, the latest one wins).

        A deferred change is never lost: it is painted by an asyncio ``call_later`` (which
        always runs; Textual's one-shot timer skips a tick that is overdue before its first
        check, and a value that then never changed again stayed unpainted for good), or by the
        next ``show`` once it is due, whichever comes first."""
        if signature == self.signature:
            self._pending = None
            return False
        now = time.monotonic()
        wait = self._last + min_interval - now
        if wait > 0:
            self._pending = (signature, build)
            self._due = now + wait
            if self._handle is None:
                self._handle = asyncio.get_running_loop().call_later(wait, self._flush_pending)
            return False
        self._cancel()
        self._pending = None
        self._apply(signature, build)
        return True

    def _apply(self, signature: Any, build) -> None:
        self.signature = signature
        self._last = time.monotonic()
        content = build()
        # A layout pass only when the section's height may change: no-wrap text or a no-wrap table
        # with as many lines as before keeps its size (a full layout cost 8-19 ms a frame here).
        if isinstance(content, Text) and content.no_wrap:
            lines = content.plain.count("\n") + 1
        elif isinstance(content, Table) and all(c.no_wrap for c in content.columns):
            lines = content.row_count + (1 if content.show_header else 0)
        else:
            lines = None
        self.update(content, layout=lines is None or lines != self._lines)
        self._lines = lines

    def _cancel(self) -> None:
        if self._handle is not None:
            self._handle.cancel()
            self._handle = None

    def _flush_pending(self) -> None:
        self._handle = None
        if self._pending is None or not self.is_attached:
            return
        wait = self._due - time.monotonic()
        if wait > 0.0005:  # the loop's clock ran ahead of ours: not due yet
            self._handle = asyncio.get_running_loop().call_later(wait, self._flush_pending)
            return
        pending, self._pending = self._pending, None
        if pending[0] != self.signature:
            self._apply(*pending)

    def on_unmount(self) -> None:
        self._cancel()


class StatusPage(PendantPage):
    PAGE_ID = "status"
    TITLE_KEY = "page.status"
    WANTS = ("positions", "motor", "counters", "io_wait", "io_alarm")

    BINDINGS = [
        # not motion: clears the controller's fault state (servo error -> stop), as on the Jog page
        Binding("x", "reset", "act.reset.short", id="status.reset"),
        # the IO page on the port the job waits for / the alarm names
        Binding(IO_LINK_KEY, "show_io", "io.act.show.short", show=False, id="status.io"),
    ]

    DEFAULT_CSS = """
    StatusPage #status-body { height: 1fr; }
    StatusPage #status-cols { layout: vertical; height: auto; }
    StatusPage.-wide #status-cols { layout: horizontal; }
    StatusPage #status-left { height: auto; width: 1fr; }
    StatusPage.-wide #status-left { width: 58; margin-right: 1; }
    StatusPage #status-right { height: auto; width: 1fr; }
    StatusPage Section { height: auto; padding: 0 1; }
    StatusPage .title { color: $accent; text-style: bold; padding: 0 1; height: 1; }
    StatusPage .-stale-title { color: $error; }
    StatusPage #st-alarms { margin-top: 1; }
    StatusPage .st-wait { display: none; text-wrap: nowrap; text-overflow: ellipsis; }
    StatusPage .st-wait.-shown { display: block; }
    StatusPage #st-wait-wide { margin-top: 1; }
    StatusPage #st-axes-title { margin-top: 1; }
    StatusPage.-wide #st-axes-title { margin-top: 0; }
    StatusPage #st-axes { height: auto; width: 1fr; padding: 0 1; }
    StatusPage.-wide #st-alarms { display: none; }
    StatusPage #status-below { display: none; height: auto; }
    StatusPage.-wide #status-below { display: block; }
    StatusPage #st-alarms-wide { margin-top: 1; }
    StatusPage #st-recent { margin-top: 1; text-wrap: nowrap; text-overflow: ellipsis; }
    """

    def __init__(self) -> None:
        super().__init__()
        self.history = History(60)
        self._sample_timer = None

    def compose_page(self) -> Iterable:
        with VerticalScroll(id="status-body"):
            with Vertical(id="status-cols"):
                with Vertical(id="status-left"):
                    yield Section(id="st-controller")
                    yield Section(id="st-state")
                    yield Section(id="st-wait", classes="st-wait")  # what the running job waits for (only then)
                    yield Section(id="st-alarms")  # narrow layout
                with Vertical(id="status-right"):
                    yield Section(id="st-axes-title")
                    yield AxisTable(8, MAX_ROWS, id="st-axes")
            with Vertical(id="status-below"):  # wide layout: full width under both columns
                yield Section(id="st-wait-wide", classes="st-wait")
                yield Section(id="st-alarms-wide")
                yield Section(id="st-recent")

    def on_mount(self) -> None:
        super().on_mount()
        self._sample_timer = self.set_interval(SAMPLE_S, self._sample, name="status-history")
        self._apply_width(self.size.width or self.app.size.width)

    def on_resize(self, event) -> None:
        self._apply_width(event.size.width)
        self.store_changed({"*"})

    def _apply_width(self, width: int) -> None:
        self.set_class(width >= WIDE, "-wide")

    @property
    def wide(self) -> bool:
        return self.has_class("-wide")

    def relabel(self) -> None:
        """Language switched: rebuild every section."""
        for sec in self.query(Section):
            sec.signature = None
        self.store_changed({"*"})

    def action_reset(self) -> None:
        store = getattr(self.app, "store", None)
        if store is not None and store.reset_faults():
            self.notify(t("st.reset.sent"), timeout=3)
        else:
            self.notify(t("st.reset.offline"), severity="warning", timeout=5)

    def _reset_key(self) -> str:
        cfg = getattr(self.app, "config", None)
        return (getattr(cfg, "keys", {}) or {}).get("status.reset", "x")

    # ------------------------------------------------------------------ telemetry history
    def _sample(self) -> None:
        if not self.is_current:
            return
        store = getattr(self.app, "store", None)
        if store is None or not store.state.live:
            return
        self.history.add(load_values(store.state))
        if self.wide:
            self._show_axes(store.state)

    # ------------------------------------------------------------------ painting
    def on_store_change(self, changed) -> None:
        s = self.store.state
        self._show_controller(s)
        self._show_state(s)
        self._show_wait()
        self._show_axes(s)
        self._show_alarms(s)
        if self.wide:
            self._show_recent(s)

    def _show_controller(self, s: StoreState) -> None:
        sec = self.query_one("#st-controller", Section)
        version = s.version or t("sb.unknown")
        rtype = robot_type_text(s.robot_type, s.controller_limits)
        link = link_item(s)
        ports = getattr(self.app, "sim_ports", None)
        sig = (version, rtype, link, s.stale, i18n.language(), ports and tuple(ports.values()))

        def build():
            g = Table.grid(padding=(0, 1), expand=True)
            g.add_column(style="dim", no_wrap=True)
            g.add_column(ratio=1, no_wrap=True, overflow="ellipsis")
            st = "dim italic" if s.stale else "bold"
            g.add_row(t("st.controller"), Text(stale_mark(version, s.stale), style=st))
            g.add_row(t("st.robot_type"), Text(stale_mark(rtype, s.stale), style=st))
            g.add_row(link[0], Text(link[1], style=link[2]))
            if ports:  # the embedded simulator: what a second shell's tools connect to
                g.add_row(t("st.sim_ports"), Text(t("st.sim_ports.value", **ports), style="bold"))
            return g

        sec.show(sig, build)

    def _show_state(self, s: StoreState) -> None:
        sec = self.query_one("#st-state", Section)
        items = state_items(s)
        pairs = 2 if self.wide else 3
        sig = (tuple(items), pairs, s.stale)
        sec.show(sig, lambda: _grid(items, pairs, s.stale))

    def _show_wait(self) -> None:
        """One line under the job's state while the running job waits on an input (io domain)."""
        sec = self.query_one("#st-wait-wide" if self.wide else "#st-wait", Section)
        self.query_one("#st-wait" if self.wide else "#st-wait-wide", Section).set_class(False, "-shown")
        io = getattr(self.store, "io", None)
        w = io.job_wait() if io is not None else None
        text = t("io.wait.at", line=w.line).capitalize() + io.wait_text(w) if w is not None else ""
        hint = self.io_link_hint() if w is not None else ""
        sec.set_class(bool(text), "-shown")

        def build():
            out = Text(no_wrap=True, overflow="ellipsis")
            if text:
                out.append(text, style="bold yellow")
                out.append(f"  {hint}", style="dim")
            return out

        sec.show((text, hint), build)

    def _show_axes(self, s: StoreState) -> None:
        """The axis table (one widget per cell: a moving robot repaints only the changed cells):
        positions in the joint and Cartesian frames, motor speed, torque, load, load history."""
        joints = s.positions.get(0) or []
        cart = s.positions.get(1) or []
        # rows = the robot's axes (from its type) and its external axes E1..En
        jrows = state_layout(s, 0) if (joints or cart) else []
        crows = state_layout(s, 1)
        n = len(jrows)
        wide = self.wide
        stale = s.stale
        lang = i18n.language()
        vstyle = "dim italic" if stale else ""

        title = self.query_one("#st-axes-title", Section)
        flag = "stale" if stale else ("old" if s.positions_at is not None and time.monotonic() - s.positions_at > 3.0 else "")

        def build_title():
            head = Text(t("st.axes.title"), style="bold")
            if flag == "stale":
                head.append("  " + t("st.stale"), style="bold red")
            elif flag == "old":
                head.append("  " + t("st.not_updating"), style="bold yellow")
            if not n:
                head.append("\n" + t("st.axes.none"), style="dim")
            return head

        title.show((flag, n == 0, lang), build_title)

        # bars take what the fixed columns leave: positions, 3 numbers, the history when wide
        width = self.size.width or self.app.size.width or 80
        avail = width - (58 + 1 if wide else 0) - 4 - sum(POS_W) - 25 - (HIST_W + 2 if wide else 0)  # 4: padding, scrollbar
        bw = max(4, min(12, avail // 3))
        table = self.query_one("#st-axes", AxisTable)
        table.widths = (*POS_W, 8 + bw + 2, 8 + bw + 2, 5 + bw, HIST_W + 2 if wide else 0)
        bold = "bold"
        table.header = (Text(t("st.axes.axis"), style=bold), _right(t("st.axes.joint"), POS_W[1] - 2, bold), Text(""),
                        _right(t("st.axes.cart"), POS_W[3] - 2, bold), Text(t("st.axes.speed"), style=bold),
                        Text(t("st.axes.torque"), style=bold), Text(t("st.axes.load"), style=bold),
                        Text(" " + t("st.axes.history"), style=bold) if wide else Text(""))
        loads = load_values(s)
        rows = []
        for i, ax in enumerate(jrows):
            ca = crows[i] if i < len(crows) and not ax.external else None  # an external axis has one value
            cv = _at(cart, ca.index) if ca is not None else None
            motor = []
            if not ax.external:  # 0x2A05/0x2A07/0x2A0B: the robot's own motors
                sp, tq = _at(s.motor_speed, i), _at(s.torque, i)
                ld = loads[i] if i < len(loads) else None
                for num, f, w in ((_fmt(sp, 7, 1), frac(sp, _at(s.motor_speed_max, i)), 7),
                                  (_fmt(tq, 7, 1), frac(tq, _at(s.torque_max, i)), 7),
                                  (_fmt(ld, 4, 0), frac(ld, 100.0), 4)):
                    cell = Text(num + " ", style=vstyle, no_wrap=True)
                    _append_bar(cell, round(f * bw * 8) / (bw * 8), bw, stale)
                    motor.append(cell)
            else:
                motor = [Text(""), Text(""), Text("")]
            hist = Text(" " + spark(self.history.get(i), HIST_W, 100.0), style="dim" if stale else "cyan") if wide and not ax.external else Text("")
            rows.append((
                Text(ax.name, style="bold"),
                Text(_value(_at(joints, ax.index), ax.unit), style=vstyle),
                Text(f" {ca.name}" if ca is not None else "", style="bold"),
                Text(_value(cv, ca.unit) if ca is not None else "", style=vstyle),
                *motor,
                hist,
            ))
        table.rows = tuple(rows)

    def _show_alarms(self, s: StoreState) -> None:
        sec = self.query_one("#st-alarms-wide" if self.wide else "#st-alarms", Section)
        limit = 12 if self.wide else 4
        alarms = list(reversed(s.alarms))[:limit]
        more = max(0, len(s.alarms) - limit)
        servo_error = s.servo == 2 and not s.alarms
        key = self._reset_key()
        known = s.synced_at is not None
        io = getattr(self.store, "io", None)
        notes = [io.alarm_note(a.text) if io is not None else "" for a in alarms]  # the ports an alarm names, live
        link = self.io_link_hint() if any(notes) else ""
        sig = (tuple((a.time, a.code, a.text) for a in alarms), tuple(notes), more, servo_error, s.stale, known, key, i18n.language())

        def build():
            out = Text(no_wrap=False, overflow="fold")
            out.append(t("st.alarms.title"), style="bold")
            if s.stale:
                out.append("  " + t("st.stale"), style="bold red")
            if not alarms and not servo_error:
                none = t("st.alarms.none") if known else t("st.alarms.unknown")
                out.append("\n" + none, style="dim" if s.stale else "green")
            if servo_error:
                out.append(f"\n{g('alarm')} " + t("st.alarms.servo_error"), style="bold red")
            for a, note in zip(alarms, notes):
                code = f" {a.code}" if a.code is not None else ""
                out.append(f"\n{clock_text(a.time)} ", style="dim")
                out.append(f"{t('sev.' + a.severity)}{code}", style="bold red" if a.severity == "error" else "bold yellow")
                out.append(f"  {a.text}")
                if note:
                    out.append(f"  [{note}]", style="bold")
            if more:
                out.append("\n" + t("st.alarms.more", n=more), style="dim")
            if alarms or servo_error:
                out.append("\n" + t("st.alarms.hint", key=key) + (f"  {link}" if link else ""), style="dim")
            return out

        sec.show(sig, build)


    def _show_recent(self, s: StoreState) -> None:
        """Wide layout only: the last messages of the log (any kind), newest first."""
        sec = self.query_one("#st-recent", Section)
        log = getattr(self.app, "message_log", None)
        recent = list(reversed(log.entries[-RECENT:])) if log is not None else []
        sig = (tuple(e.seq for e in recent), i18n.language())

        def build():
            out = Text(no_wrap=True, overflow="ellipsis")
            out.append(t("st.recent.title"), style="bold")
            if not recent:
                out.append("\n" + t("st.recent.none"), style="dim")
            for e in recent:
                out.append(f"\n{clock_text(e.time)} ", style="dim")
                out.append(t("msgs.kind." + e.kind) if "msgs.kind." + e.kind in i18n.STRINGS else e.kind,
                           style=RECENT_STYLE.get(e.kind, "bold"))
                if e.code is not None:
                    out.append(f" {e.code}", style=RECENT_STYLE.get(e.kind, "bold"))
                out.append(f"  {e.text}", style="dim" if e.acked else "")
            return out

        sec.show(sig, build)


def _value(v: float | None, unit: str) -> str:
    """A position cell: the number right-aligned, its unit after it ("mm" for a SCARA's J3)."""
    return f"{_fmt(v, 10)}{unit:<2}"


def _right(text: str, width: int, style: str) -> Text:
    """Right-aligned in terminal cells (a Chinese character takes two)."""
    from rich.cells import cell_len

    return Text(" " * max(0, width - cell_len(text)) + text, style=style)


def _at(values: list[float] | None, i: int) -> float | None:
    return values[i] if values is not None and i < len(values) else None


def load_values(s: StoreState) -> list[float | None]:
    """Motor load % per axis: the controller's 0x2A0B figures when the store has them, else
    |torque| as a share of the rated maximum (what 0x2A0B reports for a healthy motor)."""
    direct = getattr(s, "motor_load", None)
    if direct:
        return list(direct)
    if not s.torque:
        return []
    return [None if m is None else frac(tq, m) * 100.0 for tq, m in zip(s.torque, (s.torque_max or [None] * len(s.torque)))]


def _append_bar(out: Text, f: float, width: int, stale: bool) -> None:
    filled = hbar(f, width).rstrip(" ")
    out.append(filled, style="dim" if stale else _bar_style(f))
    out.append(g("bar.empty") * (width - len(filled)), style="dim")


STRINGS: dict[str, tuple[str, str]] = {
    "st.controller": ("Controller", "控制器"),
    "st.sim_ports": ("Sim ports", "仿真端口"),
    # the command port is this pendant's; files: put/get; control: sim-io/sim-fault (README, --help)
    "st.sim_ports.value": ("command {port}, files {file_port}, control {control_port}", "命令 {port}，文件 {file_port}，控制 {control_port}"),
    "st.robot_type": ("Robot type", "机器人类型"),
    "st.type.code": ("type {code}", "类型 {code}"),
    "st.type.R_GENERAL_6S": ("6-axis articulated", "六轴通用"),
    "st.type.R_SCARA": ("SCARA", "SCARA"),
    "st.type.R_FOURAXIS_PALLET": ("4-axis palletizing", "四轴码垛"),
    "st.link": ("Link", "连接"),
    "st.link.live": ("{target}, live", "{target}，实时"),
    "st.link.silent": ("{target}, no answer for {secs} s: not live", "{target}，{secs} 秒无应答：非实时"),
    "st.link.frozen": ("{target}, positions not changing while motors turn: not live", "{target}，电机转动但位置不变：非实时"),
    "st.link.syncing": ("{target}, reading state", "{target}，读取状态中"),
    "st.link.no_answer": ("{target}, connected, no answer", "{target}，已连接，无应答"),
    "st.link.connecting": ("connecting to {target}", "正在连接 {target}"),
    "st.link.lost": ("LOST ({target})", "断开（{target}）"),
    "st.link.closed": ("closed", "已关闭"),
    "st.link.generation": ("{target}, wrong protocol, nothing sent", "{target}，协议不符，未发送指令"),
    "st.robot.of": ("{n} of {total}", "{n} / {total}"),
    "st.alarm": ("Alarm", "报警"),
    "st.alarm.n": ("{n} active", "{n} 个"),
    "st.alarm.none": ("none", "无"),
    "st.job": ("Job", "作业"),
    "st.job.none": ("none", "无"),
    "st.line": ("Line", "行"),
    "st.tool_user": ("Tool/User", "工具/用户"),
    "st.tool.flange": ("0 flange", "0 法兰"),
    "st.user.base": ("0 base", "0 基座"),
    "st.cycles": ("Cycles", "循环"),
    "st.cycles.of": ("{n} of {total}", "{n} / {total}"),
    "st.cycles.endless": ("{n} (endless)", "{n}（无限）"),
    "st.run_time": ("Run time", "运行时间"),
    "st.teachbox": ("Teach box", "示教盒"),
    "st.teachbox.ok": ("plugged in", "已插入"),
    "st.teachbox.none": ("no report", "无报告"),  # only unplug/replug events exist (0x7277/0x7278)
    "st.teachbox.out": ("UNPLUGGED", "已拔出"),
    "st.speed.pct": ("{pct} %", "{pct} %"),
    "st.speed.inch": ("inching {step} per press", "微动 每次 {step}"),
    "st.stale": ("STALE: not live", "已过期：非实时"),
    "st.not_updating": ("positions not updating", "位置未更新"),
    "st.axes.title": ("Axes: position, motor speed, torque, load", "各轴：位置、电机速度、扭矩、负载"),
    "st.axes.axis": ("Axis", "轴"),
    "st.axes.joint": ("Joint", "关节"),
    "st.axes.cart": ("Cartesian", "直角"),
    "st.axes.speed": ("Speed rpm", "速度 rpm"),
    "st.axes.torque": ("Torque Nm", "扭矩 Nm"),
    "st.axes.load": ("Load %", "负载 %"),
    "st.axes.history": ("Load, last 5 s", "负载，最近 5 秒"),
    "st.axes.none": ("No position received yet.", "尚未收到位置。"),
    "st.recent.title": ("Recent messages (all on the Messages page, f3)", "最近消息（全部见消息页面，f3）"),
    "st.recent.none": ("No messages yet.", "暂无消息。"),
    "msgs.kind.error": ("Error", "错误"),
    "msgs.kind.warning": ("Warning", "警告"),
    "msgs.kind.info": ("Info", "信息"),
    "msgs.kind.link": ("Link", "连接"),
    "st.alarms.title": ("Current alarms", "当前报警"),
    "st.alarms.none": ("No alarms.", "无报警。"),
    "st.alarms.unknown": ("Not known: the controller has not been read yet.", "未知：尚未读取控制器。"),
    "st.alarms.servo_error": ("Servo error (no message from the controller)", "伺服错误（控制器未给出消息）"),
    "st.alarms.more": ("... and {n} more (Messages page)", "……还有 {n} 条（消息页面）"),
    "st.alarms.hint": ("Press {key} to reset faults; all messages are on the Messages page (f3).", "按 {key} 复位故障；全部消息见消息页面（f3）。"),
    "st.reset.sent": ("Fault reset sent to the controller.", "已向控制器发送故障复位。"),
    "st.reset.offline": ("Cannot reset faults: not connected to the controller.", "无法复位故障：未连接控制器。"),
}
for _k, _v in STRINGS.items():
    i18n.STRINGS.setdefault(_k, _v)


def _register_palette() -> None:
    i18n.ACTION_DESCRIPTIONS.setdefault("status.reset", "act.reset")
    i18n.ACTION_DESCRIPTIONS.setdefault("status.io", "io.act.show")


_register_palette()

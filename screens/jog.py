"""Jog page: hold-to-jog axis keys, frame / speed / tool / user / mode / servo / deadman keys,
a live axis table with soft-limit bars, and why jogging is impossible when it is.

Axis keys are held motions: ``hold_motion`` (asked by the app before any binding) names the jog
of the key's axis and the app feeds it to the one hold-to-run engine (pendant_tui/jog.py);
every other key stops a jog first (the app does that too). Widgets are updated in
place from the store at the app's paint rate; rows repaint only when their text changes.
"""

from __future__ import annotations

import statistics
import time

from rich.cells import cell_len
from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Static

from pendant_tui import i18n
from pendant_tui.axes import MAX_ROWS, TOOL, Axis, axis_layout, key_rows, state_layout
from pendant_tui.glyphs import g
from pendant_tui.i18n import t, value_name
from pendant_tui.jog import MAX_INITIAL_WINDOW, HoldMotion, JogEngine, JogKey, JogState, jog_keymap, timing_from_calibration
from pendant_tui.widgets.status_bar import speed_text
from screens.base import PendantPage

BAR_WIDTH = 21


def pad(text: str, width: int, right: bool = False) -> str:
    """Pad to a width in terminal cells (Chinese characters take two)."""
    fill = " " * max(0, width - cell_len(text))
    return fill + text if right else text + fill


def limit_bar(value: float, lo: float, hi: float, width: int = BAR_WIDTH) -> tuple[str, str]:
    """A text bar with a marker at the value; returns (bar, style). Near a limit the marker is '!'."""
    span = hi - lo
    frac = 0.0 if span <= 0 else (value - lo) / span
    frac = min(max(frac, 0.0), 1.0)
    pos = round(frac * (width - 1))
    near = frac < 0.05 or frac > 0.95
    mark = "!" if near else g("marker")
    bar = "".join(mark if i == pos else g("rail") for i in range(width))
    style = "bold red" if frac <= 0.0 or frac >= 1.0 else ("bold yellow" if near else "cyan")
    return bar, style


class AxisRow(Horizontal):
    """One axis: three parts (value, limit bar, other frame + motion) so a change repaints only its part."""

    DEFAULT_CSS = """
    AxisRow { height: 1; width: 1fr; }
    AxisRow > Static { height: 1; }
    AxisRow > .part2 { width: 1fr; }
    """

    def __init__(self, axis: int, **kw) -> None:
        super().__init__(**kw)
        self.axis = axis
        self._keys: list = [None, None, None]

    def compose(self) -> ComposeResult:
        for i in range(3):
            yield Static("", classes=f"part{i}")

    _statics: list | None = None

    def show(self, parts: list[Text]) -> None:
        if self._statics is None:  # once: a DOM query every paint cost more than the painting
            self._statics = list(self.query(Static)) or None
        statics = self._statics or []
        for i, text in enumerate(parts):
            if i >= len(statics):
                break
            key = (text.plain, tuple((s.start, s.end, str(s.style)) for s in text.spans))
            if key == self._keys[i]:
                continue  # repaint only what changed
            self._keys[i] = key
            relayout = False
            if i < 2:  # fixed widths: a new value repaints the part without a layout pass
                width = text.cell_len
                if statics[i].styles.width is None or statics[i].styles.width.value != width:
                    statics[i].styles.width = width
                    relayout = True
            statics[i].update(text, layout=relayout)


class JogPage(PendantPage):
    PAGE_ID = "jog"
    TITLE_KEY = "page.jog"
    WANTS = ("positions", "motor")  # motor speeds: a jog whose positions freeze while motors turn stops

    BINDINGS = [
        # Most page keys are in the on-page legend; the footer keeps bring-up keys, STOP and pages.
        Binding("c", "frame", "act.frame.short", show=False, id="jog.frame"),
        Binding("plus,equals_sign", "speed(1)", "act.speed_up.short", key_display="+", show=False, id="jog.speed_up"),
        Binding("minus", "speed(-1)", "act.speed_down.short", key_display="-", show=False, id="jog.speed_down"),
        Binding("o", "tool(1)", "act.tool_next.short", show=False, id="jog.tool_next"),
        Binding("O", "tool(-1)", "act.tool_prev", show=False, id="jog.tool_prev"),
        Binding("p", "user(1)", "act.user_next.short", show=False, id="jog.user_next"),
        Binding("P", "user(-1)", "act.user_prev", show=False, id="jog.user_prev"),
        # Bring-up keys do what their label says whatever the state (never toggles): m, v, b ends
        # in servo RUNNING. Leaving teach mode asks first. All off the jog key map.
        Binding("m", "mode", "act.mode.short", show=False, id="jog.mode"),
        Binding("n", "leave_teach(2)", "act.run.short", show=False, id="jog.run"),
        Binding("M", "leave_teach(1)", "act.remote", show=False, id="jog.remote"),
        Binding("v", "servo", "act.servo.short", id="jog.servo"),
        Binding("V", "servo_off", "act.servo_off.short", show=False, id="jog.servo_off"),
        Binding("b", "deadman", "act.deadman.short", id="jog.deadman"),
        Binding("B", "deadman_off", "act.deadman_off.short", show=False, id="jog.deadman_off"),
        Binding("x", "reset", "act.reset.short", show=False, id="jog.reset"),
        Binding("i", "home", "act.home.short", show=False, id="jog.home"),
        Binding("k", "calibrate", "act.calibrate.short", show=False, id="jog.calibrate"),
        # the axis key pairs <-> the external axes E1..En (not motion)
        Binding("z", "axes_bank", "jog.bank.short", show=False, id="jog.axes_bank"),
    ]

    DEFAULT_CSS = """
    JogPage #jog-head { height: 1; padding: 0 1; }
    JogPage #jog-why { height: auto; padding: 0 1; }
    JogPage #jog-why.-ok { color: $success; }
    JogPage #jog-why.-blocked { color: $warning; text-style: bold; }
    JogPage #jog-why.-latched { background: $error; color: $text; text-style: bold; }
    JogPage #jog-table { height: auto; padding: 0 1; margin-top: 1; }
    JogPage #jog-table-head { height: auto; color: $text-muted; }
    JogPage #jog-legend { height: auto; padding: 0 1; margin-top: 1; color: $text-muted; }
    """

    def __init__(self) -> None:
        super().__init__()
        self._keys: dict[str, JogKey] = {}
        self._axis_keys: dict[JogKey, str] = {}
        self._flash_until = 0.0
        self._flash_text = ""
        self._flash_reason: str | None = None
        self._last_head = self._last_why = self._last_legend = None
        self._bank = "robot"  # which axes the key pairs move: "robot" or "external"
        self._last_table_head = None

    # ------------------------------------------------------------------ layout
    def compose_page(self) -> ComposeResult:
        yield Static("", id="jog-head")
        yield Static("", id="jog-why")
        with Vertical(id="jog-table"):
            yield Static("", id="jog-table-head")
            for row in range(1, MAX_ROWS + 1):
                yield AxisRow(row, id=f"axis-{row}")
        yield Static("", id="jog-legend")

    def on_mount(self) -> None:
        super().on_mount()
        cfg = getattr(self.app, "config", None)
        self._keys = jog_keymap(cfg.keys if cfg else None)
        self._axis_keys = {}
        for key, jk in self._keys.items():
            self._axis_keys.setdefault(jk, key)
        self.relabel()

    def relabel(self) -> None:
        self._last_head = self._last_why = self._last_legend = self._last_table_head = None
        self.store_changed({"*"})

    def _table_head(self, coord: int) -> Text:
        tool = coord == TOOL
        value = t("jog.value.base") if tool else t("jog.value")
        head = Text(pad(t("jog.keys"), 7) + pad(t("jog.axis"), 5) + pad(value, 15 if tool else 12, right=True) + "   " + t("jog.limits"),
                    no_wrap=True, overflow="ellipsis")
        if tool:  # what the keys move and what the values are differ in the tool frame: say so
            head.append("\n" + t("jog.tool_note"), "bold yellow")
        return head

    def _update_table_head(self, coord: int) -> None:
        key = (coord == TOOL, i18n.language())
        if key != self._last_table_head:
            self._last_table_head = key
            self.query_one("#jog-table-head", Static).update(self._table_head(coord))

    # ------------------------------------------------------------------ axes and keys
    def _layout(self) -> list[Axis]:
        store = self.store
        if store is None:
            return axis_layout(None, 0)
        return state_layout(store.state)

    def _key_rows(self, rows: list[Axis] | None = None) -> dict[int, Axis]:
        rows = self._layout() if rows is None else rows
        if self._bank == "external" and not any(r.external for r in rows):
            self._bank = "robot"  # the controller reports no external axes (any more)
        return key_rows(rows, self._bank)

    def _bar_width(self) -> int:
        width = self.size.width or 80
        if width >= 120:
            width -= 18  # the other-frame column
        return min(max(width - 60, BAR_WIDTH), 61)

    # ------------------------------------------------------------------ key path
    def hold_motion(self, event: events.Key) -> HoldMotion | None:
        """An axis key is the jog of its row's axis (None: not an axis key here)."""
        jk = self._keys.get(event.key)
        if jk is None or self.app.screen is not self or self.too_small:
            return None  # too small: the key is "another key" (it stops a jog, never starts one)
        # A key pair moves the axis of its row; a pair with no row sends nothing (axis 0 is
        # never permitted, and still stops a jog of another key).
        return self.jog_motion(self._key_rows().get(jk.axis), jk.direction)

    def hold_fed(self, motion: HoldMotion) -> None:
        """After the engine took the key: say why it cannot move (unless the latch says more)."""
        reason = motion.blocked
        if reason is not None and self.app.jog.state is not JogState.LATCHED:
            # "no such axis" stays true whatever the store says; the store's reasons can pass
            self._flash(self._why_text(reason), reason=None if reason == "why.no_axis" else reason)
        self._update_rows()

    def jog_changed(self, engine: JogEngine) -> None:
        self._update_head()
        self._update_why()
        self._update_rows()

    def stopped(self) -> None:
        self._flash(t("jog.stopped"))

    def _flash(self, text: str, secs: float = 2.0, reason: str | None = None) -> None:
        """Show ``text`` on the why line for ``secs``; a flash that gives a block ``reason`` goes
        as soon as that is no longer why the robot cannot jog (never a stale "cannot jog")."""
        self._flash_text = text
        self._flash_reason = reason
        self._flash_until = time.monotonic() + secs
        self._update_why()
        self.set_timer(secs + 0.05, self._update_why)

    # ------------------------------------------------------------------ painting
    def on_resize(self) -> None:
        self.call_after_refresh(self._update_rows)
        self.call_after_refresh(self._update_legend)  # it wraps between items at the width

    def on_store_change(self, changed) -> None:
        self._update_head()
        self._update_why()
        self._update_rows()
        self._update_legend()

    def _update_head(self) -> None:
        s = self.store.state
        engine: JogEngine = self.app.jog
        mode = t("jog.mode.inching") if s.inching else t("jog.mode.continuous")
        head = Text(no_wrap=True, overflow="ellipsis")
        head.append(f"{t('sb.frame')} ", "dim")
        head.append(value_name("coord", s.coord).upper(), "bold cyan")
        head.append(f"  {t('sb.speed')} ", "dim")
        head.append(speed_text(s.speed), "bold magenta" if s.inching else "bold")
        head.append(f" {mode}", "dim")
        head.append(f"  {g('sep')} ", "dim")
        moving = engine.moving or bool(s.direct_move and s.run_status == 2)
        head.append(self._engine_text(engine), "bold reverse" if moving else "bold")
        if head.plain != self._last_head:
            self._last_head = head.plain
            self.query_one("#jog-head", Static).update(head, layout=False)  # one line, always

    def _engine_text(self, engine: JogEngine) -> str:
        st = engine.state
        s = self.store.state
        if st is not JogState.LATCHED and s.direct_move and s.run_status == 2:
            return t("jog.moving_home")  # a direct move the pendant started (space stops it)
        if st in (JogState.MOVING, JogState.INCHING) and isinstance(engine.key, JogKey):
            wire = engine.key.axis
            name = next((r.name for r in self._layout() if r.wire == wire), f"E{wire - 7}" if wire >= 8 else str(wire))
            return t("jog.state." + st.value, axis=name, dir="+" if engine.key.direction > 0 else "-")
        if st is JogState.LATCHED:
            return t("jog.state.latched", reason=t("reason." + engine.latch_reason))
        return t("jog.state." + st.value)

    def _why_text(self, reason: str) -> str:
        if reason == "why.no_axis":
            rows = self._layout()
            text = t("why.no_axis.which", axes=" ".join(r.name for r in rows))
            if any(r.external for r in rows):
                text += " " + t("why.no_axis.bank", key=self.key_for("jog.axes_bank"))
            return text
        return self.why_text(reason)

    def _update_why(self) -> None:
        engine: JogEngine = self.app.jog
        store = self.store
        widget = self.query_one("#jog-why", Static)
        if self._flash_reason is not None and (store.jog_block_reason() if store else "why.disconnected") != self._flash_reason:
            self._flash_until = 0.0  # what it said is no longer true
            self._flash_reason = None
        if engine.state is JogState.LATCHED:
            text, cls = t("why.latched", reason=t("reason." + engine.latch_reason, **engine.latch_args)), "-latched"
        elif time.monotonic() < self._flash_until:
            text, cls = self._flash_text, "-blocked"
        else:
            reason = store.jog_block_reason() if store else "why.disconnected"
            if reason is None:
                text, cls = t("jog.jogging" if engine.moving else "jog.ready"), "-ok"
            else:
                text, cls = self._why_text(reason), "-blocked"
        if (text, cls) != self._last_why:
            self._last_why = (text, cls)
            widget.update(text)
            for c in ("-ok", "-blocked", "-latched"):
                widget.set_class(c == cls, c)

    def _update_rows(self) -> None:
        store = self.store
        if store is None:
            return
        s = store.state
        engine: JogEngine = self.app.jog
        coord = s.coord if s.coord in (0, 1, 2, 3) else 0
        rows = state_layout(s, coord)
        joint_rows = state_layout(s, 0)
        keys = {r.wire: pair for pair, r in self._key_rows(rows).items()}
        self._update_table_head(coord)
        # The tool frame: the controller answers coord 2 with the base pose, and a pose cannot be
        # given in a frame that moves with the tool. Keys move along TX..TC; the values shown are
        # the base pose, labelled X..C (never "TZ" going down while TZ+ is held).
        tool = coord == TOOL
        values = s.positions.get(1 if tool else coord)
        base_names = [r.name for r in state_layout(s, 1)] if tool else []
        joints = s.positions.get(0)
        stale = s.stale
        bw = self._bar_width()
        wide = (self.size.width or 80) >= 120
        other = 1 if coord == 0 else 0
        other_rows = state_layout(s, other) if wide else []
        ov = s.positions.get(other)
        if self._rows_w is None:  # once: DOM queries every paint cost more than the painting
            self._rows_w = [self.query_one(f"#axis-{i}", AxisRow) for i in range(1, MAX_ROWS + 1)]
        for i, row in enumerate(self._rows_w, start=1):
            row.display = i <= len(rows)
            if i > len(rows):
                continue
            ax = rows[i - 1]
            pair = keys.get(ax.wire)
            plus = self._axis_keys.get(JogKey(pair, 1), "?") if pair else ""
            minus = self._axis_keys.get(JogKey(pair, -1), "?") if pair else ""
            line = Text(no_wrap=True, overflow="ellipsis")
            mine = isinstance(engine.key, JogKey) and engine.key.axis == ax.wire
            moving = engine.moving and mine
            armed = engine.state is JogState.ARMED and mine
            line.append((f"{plus}/{minus}" if pair else "").ljust(7), "bold")
            line.append(f"{ax.name:<5}", "bold cyan" if pair else "dim cyan")
            if tool:
                label = base_names[i - 1] if i - 1 < len(base_names) and not ax.external else ""
                line.append(f"{label:>3}", "dim")
            unit = ax.unit
            v = values[ax.index] if values is not None and ax.index < len(values) else None
            if v is not None:
                vtxt = f"{(v if abs(v) >= 0.0005 else 0.0):>10.3f}{unit:<2}"  # no "-0.000"
                line.append(vtxt + ("?" if stale else " "), "dim italic" if stale else "bold")
            else:
                line.append(f"{'?':>10}  " + " ", "dim")
            line.append(" ")
            cut1 = len(line.plain)
            # Soft limits are joint limits: in other frames the bar shows the joint of the row, named.
            jrow = ax if coord == 0 else (joint_rows[i - 1] if i - 1 < len(joint_rows) else None)
            lim = s.soft_limits.get(jrow.joint) if jrow is not None and jrow.joint is not None else None
            jv = joints[jrow.index] if lim is not None and joints is not None and jrow.index < len(joints) else None
            if lim is not None and jv is not None:
                lo, hi = lim
                bar, style = limit_bar(jv, lo, hi, bw - (0 if coord == 0 else 3))
                if coord != 0:
                    line.append(f"{jrow.name} ", "dim")
                line.append(f"{lo:>6.0f} ", "dim")
                line.append(bar, "dim" if stale else style)
                line.append(f" {hi:<6.0f}", "dim")
            else:
                line.append(" " * (bw + 14))
            cut2 = len(line.plain)
            if wide:  # room for the same row in the other frame (joint <-> Cartesian)
                orow = other_rows[i - 1] if i - 1 < len(other_rows) else None
                if orow is not None and ov is not None and orow.index < len(ov):
                    o = ov[orow.index]
                    line.append(f"  {orow.name:>3} {(o if abs(o) >= 0.0005 else 0.0):>9.3f}{orow.unit:<2}", "dim italic" if stale else "")
                else:
                    line.append(" " * 17)
            if moving:
                d = "+" if engine.key.direction > 0 else "-"
                arrow = g("arrow.plus") if engine.key.direction > 0 else g("arrow.minus")
                line.append(f" {arrow} {t('jog.moving')} {d}", "bold reverse green")
            elif armed:
                line.append(f" {g('ellipsis')} " + t("jog.state.armed").split(" ")[0], "yellow")
            row.show([line[:cut1], line[cut1:cut2], line[cut2:]])

    _rows_w: list | None = None
    _legend_sig: tuple | None = None

    def _update_legend(self) -> None:
        external = any(r.external for r in self._layout())
        # what the legend depends on (the keys are the config's, fixed while the app runs)
        sig = (i18n.language(), self.size.width, self._bank, external)
        if sig == self._legend_sig:
            return
        self._legend_sig = sig
        k = self.key_for
        items = [
            (k("jog.frame"), t("act.frame.short")),
            (f"{k('jog.speed_up')}/{k('jog.speed_down')}", t("sb.speed")),
            (f"{k('jog.tool_next')}/{k('jog.tool_prev')}", t("sb.tool")),
            (f"{k('jog.user_next')}/{k('jog.user_prev')}", t("sb.user")),
            (k("jog.mode"), t("act.teach.short")),
            (f"{k('jog.run')}/{k('jog.remote')}", f"{t('mode.2')}/{t('mode.1')}"),
            (f"{k('jog.servo')}/{k('jog.servo_off')}", t("sb.servo") + " " + t("bring.on_off")),
            (f"{k('jog.deadman')}/{k('jog.deadman_off')}", t("sb.deadman") + " " + t("bring.on_off")),
            (k("jog.reset"), t("act.reset.short")),
            (k("jog.home"), t("act.home.short")),
            (k("jog.calibrate"), t("act.calibrate.short")),
            (k("stop"), t("act.stop.short")),
        ]
        if external:  # only a robot with external axes has the bank key
            items.insert(0, (k("jog.axes_bank"), t("jog.bank.external" if self._bank == "robot" else "jog.bank.robot")))
        text = Text()
        room = max(20, (self.size.width or 80) - 2)
        used = 0
        for i, (key, label) in enumerate(items):
            need = cell_len(key) + 1 + cell_len(label)
            if i:  # wrap between items, never inside one
                sep = "\n" if used + 2 + need > room else "  "
                text.append(sep)
                used = 0 if sep == "\n" else used + 2
            text.append(key, "bold")
            text.append(" " + label)
            used += need
        if text.plain != self._last_legend:
            self._last_legend = text.plain
            self.query_one("#jog-legend", Static).update(text)

    # ------------------------------------------------------------------ actions
    def action_axes_bank(self) -> None:
        if not any(r.external for r in self._layout()):
            self._flash(t("jog.bank.none"))
            return
        self._bank = "external" if self._bank == "robot" else "robot"
        self._flash(t("jog.bank.now_external" if self._bank == "external" else "jog.bank.now_robot"))
        self._update_rows()
        self._update_legend()

    def action_frame(self) -> None:
        self.store.cycle_coord()

    def action_speed(self, delta: int) -> None:
        self.store.speed_step(delta)

    def action_tool(self, delta: int) -> None:
        cur = self.store.state.tool or 0
        self.store.set_tool((cur + delta) % 16)

    def action_user(self, delta: int) -> None:
        cur = self.store.state.user or 0
        self.store.set_user((cur + delta) % 16)

    # Bring-up: every key does what its label says whatever the state, and says what it did. The
    # checks use ``store.expected``: keys typed in quick succession see what the previous asked for.
    def _sent(self, ok: bool, text: str) -> None:
        self._flash(text if ok else t("bring.not_connected"))

    def action_mode(self) -> None:
        """m: teach mode (idempotent)."""
        if self.store.expected("mode") == 0:
            self._flash(t("bring.already_teach"))
        else:
            self._sent(self.store.set_mode(0), t("bring.teach_sent"))

    def action_leave_teach(self, mode: int) -> None:
        """n run / M remote: a confirmation that names the mode."""
        if not self.store.state.connected:
            self._flash(t("bring.not_connected"))
            return
        current = self.store.expected("mode")
        name = value_name("mode", mode).upper()
        if current == mode:
            self._flash(t("bring.already_mode", mode=name))
            return
        cur_name = value_name("mode", current).upper()

        self.app.confirm(
            t("mode.confirm", mode=name, current=cur_name),
            lambda: self._sent(self.store.set_mode(mode), t("bring.mode_sent", mode=name)),
            on_no=lambda: self._flash(t("bring.mode_kept", mode=cur_name)),
            log=t("mode.confirm.log", mode=name, current=cur_name),
        )

    def action_servo(self) -> None:
        """v: servo ready (idempotent: ready or running stays as it is)."""
        servo = self.store.expected("servo")
        if servo == 2:
            self._flash(self._why_text("why.servo_error"))
        elif servo == 1:
            self._flash(t("bring.already_ready", key=self.key_for("jog.deadman")))
        elif servo == 3:
            self._flash(t("bring.already_running"))
        else:
            self._sent(self.store.set_servo_ready(), t("bring.servo_sent"))

    def action_servo_off(self) -> None:
        if self.store.expected("servo") == 0:
            self._flash(t("bring.already_servo_off"))
        else:
            self._sent(self.store.set_servo_off(), t("bring.servo_off_sent"))

    def action_deadman(self) -> None:
        """b: deadman on (idempotent); says what is missing instead of sending a refused request."""
        store = self.store
        servo = store.expected("servo")
        if store.expected("deadman") == 1:
            self._flash(t("bring.already_deadman"))
        elif store.state.connected and store.expected("mode") not in (0, None):
            self._flash(t("bring.deadman_needs_teach", key=self.key_for("jog.mode")))
        elif servo == 2:
            self._flash(self._why_text("why.servo_error"))
        elif servo == 0:
            self._flash(t("bring.deadman_needs_servo", key=self.key_for("jog.servo")))
        else:
            self._sent(store.set_deadman(True), t("bring.deadman_sent"))

    def action_deadman_off(self) -> None:
        if self.store.expected("deadman") == 0:
            self._flash(t("bring.already_deadman_off"))
        else:
            self._sent(self.store.set_deadman(False), t("bring.deadman_off_sent"))

    def action_reset(self) -> None:
        self.store.reset_faults()

    def action_home(self) -> None:
        reason = self.store.jog_block_reason()
        if reason is not None:
            self._flash(self._why_text(reason), reason=reason)
            return

        def go() -> None:
            if self.store.jog_block_reason() is None:  # still true after the question?
                self.store.go_home()
                self._flash(t("jog.home.sent"), 4.0)

        robot = self.store.state.robot
        self.app.confirm(t("jog.home.confirm", robot=robot), go, log=t("jog.home.log", robot=robot))

    def action_calibrate(self) -> None:
        self.app.push_screen(CalibrationScreen())


class CalibrationScreen(ModalScreen[None]):
    """Hold a key ~2 s: measures the terminal's initial repeat delay and repeat interval."""

    DEFAULT_CSS = """
    CalibrationScreen { align: center middle; }
    CalibrationScreen > Static { width: 76; max-width: 95%; height: auto; padding: 1 2; border: heavy $accent; background: $surface; }
    """

    QUIET = 0.5  # the key counts as released after this long without a repeat...
    # ...but the first repeat comes after the initial delay (X11: 660 ms; up to 1 s): wait as
    # long as the longest start window the engine accepts.
    FIRST_QUIET = MAX_INITIAL_WINDOW

    def __init__(self) -> None:
        super().__init__()
        self.times: list[float] = []
        self.key: str | None = None
        self.result: tuple[float, float] | None = None
        self._timer = None
        self._finished = False

    def compose(self) -> ComposeResult:
        yield Static(t("cal.title") + "\n\n" + t("cal.prompt"), id="cal-text")

    def on_key(self, event: events.Key) -> None:
        event.stop()
        if self._finished:
            if event.key == "enter" and self.result is None:
                self._restart()
            elif event.key in ("enter", "escape"):
                self.dismiss(None)
            return
        if event.key == "escape" and not self.times:
            self.dismiss(None)
            return
        if self.key is None:
            self.key = event.key
        if event.key != self.key:
            return
        self.times.append(event.time)
        self.query_one("#cal-text", Static).update(t("cal.title") + "\n\n" + t("cal.progress", n=len(self.times)))
        if self._timer is not None:
            self._timer.stop()
        self._timer = self.set_timer(self.FIRST_QUIET if len(self.times) == 1 else self.QUIET, self._finish)

    def _restart(self) -> None:
        self.times, self.key, self._finished = [], None, False
        self.query_one("#cal-text", Static).update(t("cal.title") + "\n\n" + t("cal.prompt"))

    def _finish(self) -> None:
        self._finished = True
        self.result = measure_repeat(self.times)
        text = self.query_one("#cal-text", Static)
        if self.result is None:
            text.update(t("cal.title") + "\n\n" + t("cal.failed", n=max(0, len(self.times) - 1)))
            return
        delay, interval = self.result
        app = self.app
        timing = timing_from_calibration(delay, interval, app.config.jog)
        app.config.jog = timing
        app.jog.set_timing(timing)
        from pendant_tui.config import default_path, save_values

        path = app.config.path or default_path()
        try:
            save_values(
                path,
                "jog",
                {
                    "initial_window": round(timing.initial_window, 3),
                    "repeat_timeout": round(timing.repeat_timeout, 3),
                    "quiet": round(timing.quiet, 3),
                    "measured_initial_delay": round(delay, 3),
                    "measured_repeat_interval": round(interval, 4),
                },
            )
            where = str(path)
        except (OSError, ValueError) as exc:
            where = t("cal.save_failed", error=str(exc))
        text.update(
            t("cal.title")
            + "\n\n"
            + t(
                "cal.result",
                delay=round(delay * 1000),
                interval=round(interval * 1000),
                window=round(timing.initial_window * 1000),
                timeout=round(timing.repeat_timeout * 1000),
                path=where,
            )
        )


def measure_repeat(times: list[float]) -> tuple[float, float] | None:
    """(initial delay, repeat interval) from the event times of one held key; None if too few."""
    if len(times) < 6:
        return None
    delay = times[1] - times[0]
    gaps = [b - a for a, b in zip(times[1:], times[2:])]
    interval = statistics.median(gaps)
    if interval <= 0 or delay <= 0:
        return None
    return delay, interval


STRINGS: dict[str, tuple[str, str]] = {
    "jog.value.base": ("Base pose", "基座位姿"),
    "mode.confirm.log": ("switch from {current} to {mode} mode", "从{current}切换到{mode}模式"),
    "jog.home.log": ("move robot {robot} home", "机器人 {robot} 回原点"),
    "jog.tool_note": ("Tool frame: keys move along TX..TC; values are the base pose (X..C).",
                      "工具坐标系：按键沿 TX..TC 移动；数值为基座位姿（X..C）。"),
    "why.no_axis.which": ("Cannot jog: no axis on this key (this robot: {axes}).", "无法点动：此按键没有轴（本机器人：{axes}）。"),
    "why.no_axis.bank": ("{key} switches the keys between robot and external axes.", "{key} 在机器人轴和外部轴之间切换按键。"),
    "jog.bank.short": ("ext. axes", "外部轴"),
    "act.axes_bank": ("Axis keys: robot / external axes", "轴按键：机器人轴 / 外部轴"),
    "jog.bank.external": ("keys to E-axes", "键→外部轴"),
    "jog.bank.robot": ("keys to robot", "键→机器人"),
    "jog.bank.none": ("This robot has no external axes.", "本机器人没有外部轴。"),
    "jog.bank.now_external": ("Axis keys now move the external axes (E1, E2 ...).", "轴按键现在移动外部轴（E1、E2 ……）。"),
    "jog.bank.now_robot": ("Axis keys now move the robot's axes.", "轴按键现在移动机器人轴。"),
}
for _k, _v in STRINGS.items():
    i18n.STRINGS.setdefault(_k, _v)

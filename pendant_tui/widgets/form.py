"""The one parameter form: built from a pydantic outbound model, edited by keyboard.

``ParamForm(ToolParameter, fixed={"toolNum": 3}, title=...)`` shows one row per field that
``protocol.models.fields.describe`` finds: label (en/zh) and unit, the value, the controller's
value beside an edited one (dirty marker ``*``), the rule (``1..100``) and an inline error.

Binding rule of the kit: the form never reads the store or the client. The page sets
``form.current`` (the controller's values, a wire dict) at its paint rate; the form posts
:class:`ParamForm.Apply` with a strictly validated payload, the page sends it (SET), reads it
back (INQUIRE) and calls ``form.applied(readback)`` (fields the controller did not take are
marked, their edits kept) or ``form.apply_failed(reason)`` (every edit kept). Validation is the
model's own (``Model.strict``): nothing is posted while any field is invalid.

Keys: up/down or tab/shift+tab move between rows; enter edits a row (enter again accepts,
escape cancels the edit); left/right step an enum or bool; ctrl+s applies (as does enter on the
Apply row); ctrl+z drops every edit. A text row takes spaces while it is being edited
(``FieldInput.takes_space``): the app decides whether space is STOP there.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

from rich.text import Text
from textual import events, on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, VerticalScroll
from textual.message import Message
from textual.reactive import reactive
from textual.widget import Widget
from textual.widgets import Input, Static

from protocol.models.base import PayloadError
from protocol.models.fields import FieldDesc, describe, get_path, set_path

from .. import i18n
from ..i18n import t

_TRUE = {"1", "true", "on", "yes", "开", "是"}
_FALSE = {"0", "false", "off", "no", "关", "否"}


class ParseError(ValueError):
    """A typed value that does not fit its field's kind (before the model is asked)."""


def parse_value(desc: FieldDesc, text: str) -> Any:
    """The typed text as the field's Python value; :class:`ParseError` with an operator's message."""
    raw = text.strip()
    if desc.kind == "str":
        return text  # spaces are content in a text field
    if desc.names and desc.kind in ("int", "str"):
        for value, (en, zh) in desc.names.items():
            if raw.lower() in (en.lower(), zh) and raw:
                return value
    if desc.kind == "bool":
        low = raw.lower()
        if low in _TRUE:
            return True
        if low in _FALSE:
            return False
        raise ParseError(t("form.err.bool"))
    if desc.kind == "int":
        try:
            number = float(raw)
        except ValueError:
            raise ParseError(t("form.err.int")) from None
        if not math.isfinite(number) or not number.is_integer():
            raise ParseError(t("form.err.int"))
        return int(number)
    if desc.kind == "float":
        try:
            number = float(raw)
        except ValueError:
            raise ParseError(t("form.err.float")) from None
        if not math.isfinite(number):
            raise ParseError(t("form.err.finite"))
        return number
    if desc.kind == "floats":
        parts = raw.replace(",", " ").split()
        values = []
        for p in parts:
            try:
                number = float(p)
            except ValueError:
                raise ParseError(t("form.err.floats", item=p)) from None
            if not math.isfinite(number):
                raise ParseError(t("form.err.finite"))
            values.append(number)
        return values
    raise ParseError(t("form.err.readonly"))


def format_value(desc: FieldDesc, value: Any) -> str:
    """A value as the operator reads (and types) it."""
    if value is None:
        return ""
    if desc.kind == "bool":
        return t("form.on") if value else t("form.off")
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return _num(value)
    if isinstance(value, list):
        return " ".join(_num(v) if isinstance(v, float) else str(v) for v in value)
    name = desc.value_name(value, i18n.language())
    return f"{value} {name}" if name else str(value)


def edit_text(desc: FieldDesc, value: Any) -> str:
    """What the editor starts with: the bare value (an enum's number, a bool's 1/0)."""
    if value is None:
        return ""
    if desc.kind == "bool" or isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, (float, list)):
        return format_value(desc, value)
    return str(value)


def _num(v: float) -> str:
    text = f"{v:.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def same_value(a: Any, b: Any) -> bool:
    """Equal as the controller means it: numbers within rounding (it writes up to ~12 decimals)."""
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool) and not isinstance(b, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-6)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b))
    return a == b


class FieldInput(Input):
    """The editor of one row. ``takes_space``: a space is content here (text fields only)."""

    BINDINGS = [Binding("escape", "cancel", show=False)]

    class Cancelled(Message):
        def __init__(self, field_input: "FieldInput") -> None:
            super().__init__()
            self.field_input = field_input

    def __init__(self, desc: FieldDesc, **kw) -> None:
        super().__init__(**kw)
        self.desc = desc
        self.takes_space = desc.kind == "str"

    def action_cancel(self) -> None:
        self.post_message(self.Cancelled(self))


class FieldRow(Horizontal, can_focus=True):
    """One field: label, value (or its editor), the controller's value, rule or error."""

    DEFAULT_CSS = """
    FieldRow { height: 1; width: 100%; }
    FieldRow:focus { background: $accent 30%; }
    FieldRow.-error .fr-msg { color: $error; }
    FieldRow.-not-taken .fr-msg { color: $warning; }
    FieldRow .fr-label { width: 18; }
    FieldRow .fr-value { width: 16; }
    FieldRow .fr-mark { width: 2; }
    FieldRow .fr-current { width: 14; color: $text-muted; }
    FieldRow .fr-msg { width: 1fr; color: $text-muted; }
    FieldRow FieldInput { width: 16; height: 1; border: none; padding: 0; }
    /* Input:focus gives a tall border, which in one line hides the text being typed */
    FieldRow FieldInput:focus { border: none; background: $boost; }
    FieldRow.-fixed .fr-value { color: $text-muted; }
    """

    def __init__(self, desc: FieldDesc) -> None:
        super().__init__(classes="-fixed" if desc.fixed else "")
        self.desc = desc

    def compose(self) -> ComposeResult:
        yield Static(classes="fr-label")
        yield Static(classes="fr-value")
        yield FieldInput(self.desc, classes="fr-input")
        yield Static(classes="fr-mark")
        yield Static(classes="fr-current")
        yield Static(classes="fr-msg")

    def on_mount(self) -> None:
        self.query_one(FieldInput).display = False

    @property
    def editing(self) -> bool:
        return bool(self.query_one(FieldInput).display)

    def paint(self, shown: str, current: str | None, dirty: bool, message: str, kind: str) -> None:
        """Update in place (called by the form's watchers)."""
        label = self.desc.label(i18n.language())
        if self.desc.unit:
            label = f"{label} ({self.desc.unit})"
        self.query_one(".fr-label", Static).update(Text(label, overflow="ellipsis", no_wrap=True))
        self.query_one(".fr-value", Static).update(Text(shown or "-", no_wrap=True, overflow="ellipsis"))
        self.query_one(".fr-mark", Static).update("*" if dirty else "")
        self.query_one(".fr-current", Static).update(
            Text(t("form.was", value=current), no_wrap=True, overflow="ellipsis") if dirty and current is not None else ""
        )
        self.query_one(".fr-msg", Static).update(Text(message, no_wrap=True, overflow="ellipsis"))
        self.set_class(kind == "error", "-error")
        self.set_class(kind == "not_taken", "-not-taken")


class ApplyRow(Static, can_focus=True):
    DEFAULT_CSS = """
    ApplyRow { height: 1; width: 100%; padding: 0 1; text-style: bold; }
    ApplyRow:focus { background: $accent 30%; }
    ApplyRow.-invalid { color: $text-muted; text-style: none; }
    """


class ParamForm(Widget):
    """See the module docstring."""

    DEFAULT_CSS = """
    ParamForm { height: auto; max-height: 100%; width: 100%; }
    ParamForm > .pf-title { height: 1; text-style: bold; }
    ParamForm > VerticalScroll { height: auto; max-height: 1fr; }
    ParamForm > .pf-status { height: auto; }
    """

    BINDINGS = [
        Binding("ctrl+s", "apply", "form.apply", id="form.apply"),
        Binding("ctrl+z", "revert", "form.revert", id="form.revert"),
        Binding("down", "move(1)", show=False),
        Binding("up", "move(-1)", show=False),
        Binding("left", "step(-1)", show=False),
        Binding("right", "step(1)", show=False),
    ]

    #: The controller's values (a wire dict, as the INQUIRE reply holds them).
    current: reactive[dict[str, Any]] = reactive(dict, always_update=True)
    #: Whether every field holds a valid value (the page may show it; Apply needs it).
    valid: reactive[bool] = reactive(True)

    class Apply(Message):
        """The operator applied a valid form: send ``payload`` (a strict model instance)."""

        def __init__(self, form: "ParamForm", payload: Any, sent: dict[str, Any]) -> None:
            super().__init__()
            self.form = form
            self.payload = payload
            self.sent = sent

    def __init__(
        self,
        model: type,
        *,
        fixed: dict[str, Any] | None = None,
        title: str = "",
        only: Iterable[str] | None = None,
        **kw,
    ) -> None:
        super().__init__(**kw)
        self.model = model
        self.fixed = dict(fixed or {})
        self.title = title
        descs = describe(model, fixed=tuple(self.fixed))
        if only is not None:
            keep = set(only)
            descs = [d for d in descs if d.path in keep or d.fixed]
        self.descs: list[FieldDesc] = [d for d in descs if d.kind != "other"]
        self.edits: dict[str, Any] = {}  # path -> parsed value
        self.texts: dict[str, str] = {}  # path -> text that did not parse
        self.parse_errors: dict[str, str] = {}  # path -> why that text did not parse
        self.errors: dict[str, str] = {}  # parse errors, then the model's
        self.not_taken: dict[str, Any] = {}  # path -> what the controller kept instead
        self.form_error = ""
        self.pending: dict[str, Any] | None = None  # what Apply sent, until applied()/apply_failed()

    # ---------------------------------------------------------------- composition
    def compose(self) -> ComposeResult:
        yield Static(self.title, classes="pf-title")
        with VerticalScroll():
            for d in self.descs:
                yield FieldRow(d)
            yield ApplyRow(id="pf-apply")
        yield Static(classes="pf-status")

    def on_mount(self) -> None:
        self._validate()
        self._paint()

    # ---------------------------------------------------------------- state
    @property
    def dirty(self) -> bool:
        return bool(self.edits or self.texts)

    def value_of(self, path: str) -> Any:
        if path in self.fixed:
            return self.fixed[path]
        if path in self.edits:
            return self.edits[path]
        desc = self._desc(path)
        return get_path(self.current, path, desc.default if desc else None)

    def candidate(self) -> dict[str, Any]:
        """The payload the form would send now (wire dict, before strict validation)."""
        data: dict[str, Any] = {}
        for d in self.descs:
            value = self.value_of(d.path)
            if value is None and not d.required:
                continue
            set_path(data, d.path, value)
        return data

    def _desc(self, path: str) -> FieldDesc | None:
        return next((d for d in self.descs if d.path == path), None)

    def _validate(self) -> Any:
        """Errors per field (parse errors first, then the model's); the strict payload or None."""
        self.errors = dict(self.parse_errors)
        self.form_error = ""
        payload = None
        if not self.errors:
            try:
                payload = self.model.strict(self.candidate())
            except PayloadError as exc:
                paths = {d.path for d in self.descs}
                for field, msg in exc.problems:
                    if field in paths:
                        self.errors.setdefault(field, msg)
                    else:
                        self.form_error = f"{field}: {msg}"
                if not exc.problems:
                    self.form_error = str(exc)
        self.valid = payload is not None
        return payload

    def watch_current(self, _old: dict, _new: dict) -> None:
        if self.is_mounted:
            self._validate()
            self._paint()

    # ---------------------------------------------------------------- paint
    def _paint(self) -> None:
        lang = i18n.language()
        for row in self.query(FieldRow):
            d = row.desc
            path = d.path
            ctrl = get_path(self.current, path)
            dirty = path in self.edits or path in self.texts
            shown = self.texts.get(path)
            if shown is None:
                shown = format_value(d, self.value_of(path))
            current = None if ctrl is None else format_value(d, ctrl)
            if path in self.errors:
                msg, kind = self.errors[path], "error"
            elif path in self.not_taken:
                msg, kind = t("form.not_taken", value=format_value(d, self.not_taken[path])), "not_taken"
            else:
                rule = d.rule()
                names = ", ".join(f"{v} {d.value_name(v, lang)}" for v in d.names) if d.names else ""
                msg, kind = (names or rule), ""
            row.paint(shown, current, dirty, msg, kind)
        apply_row = self.query_one(ApplyRow)
        n = len(self.edits) + len(self.texts)
        if self.pending is not None:
            apply_row.update(Text(t("form.applying")))
        elif not self.valid:
            apply_row.update(Text(t("form.invalid", n=len(self.errors) or 1)))
        else:
            apply_row.update(Text(t("form.apply_row", n=n)))  # plain text: "[ Apply ]" is no markup
        apply_row.set_class(not self.valid, "-invalid")
        self.query_one(".pf-status", Static).update(Text(self.form_error, style="bold red") if self.form_error else "")

    def relabel(self) -> None:
        self._paint()

    # ---------------------------------------------------------------- editing
    def _rows(self) -> list[Widget]:
        return [*self.query(FieldRow), self.query_one(ApplyRow)]

    def action_move(self, delta: int) -> None:
        rows = self._rows()
        focused = self.screen.focused
        if focused not in rows:
            rows[0].focus()
            return
        i = rows.index(focused)
        rows[max(0, min(len(rows) - 1, i + delta))].focus()

    def action_step(self, delta: int) -> None:
        row = self.screen.focused
        if not isinstance(row, FieldRow) or row.desc.fixed:
            return
        d = row.desc
        if d.kind == "bool":
            self._set_edit(d.path, not bool(self.value_of(d.path)))
        elif d.choices or d.names or (d.kind == "int" and d.lo is not None and d.hi is not None):
            options = list(d.choices or d.names or range(int(d.lo), int(d.hi) + 1))
            value = self.value_of(d.path)
            i = options.index(value) if value in options else (-1 if delta > 0 else 0)
            self._set_edit(d.path, options[(i + delta) % len(options)])

    def on_key(self, event: events.Key) -> None:
        row = self.screen.focused
        if event.key == "enter":
            if isinstance(row, FieldRow) and not row.desc.fixed:
                event.stop()
                self._open_editor(row)
            elif isinstance(row, ApplyRow):
                event.stop()
                self.action_apply()

    def _open_editor(self, row: FieldRow) -> None:
        editor = row.query_one(FieldInput)
        path = row.desc.path
        editor.value = self.texts[path] if path in self.texts else edit_text(row.desc, self.value_of(path))
        row.query_one(".fr-value", Static).display = False
        editor.display = True
        editor.focus()
        editor.cursor_position = len(editor.value)

    def _close_editor(self, editor: FieldInput) -> None:
        row = editor.parent
        editor.display = False
        if isinstance(row, FieldRow):
            row.query_one(".fr-value", Static).display = True
            row.focus()

    @on(Input.Submitted, ".fr-input")
    def _submitted(self, event: Input.Submitted) -> None:
        event.stop()
        editor = event.input
        assert isinstance(editor, FieldInput)
        self._close_editor(editor)
        self.set_field(editor.desc.path, editor.value)

    @on(FieldInput.Cancelled)
    def _cancelled(self, event: FieldInput.Cancelled) -> None:
        event.stop()
        self._close_editor(event.field_input)

    def _store_edit(self, path: str, value: Any) -> None:
        ctrl = get_path(self.current, path)
        self.not_taken.pop(path, None)
        if ctrl is not None and same_value(ctrl, value):
            self.edits.pop(path, None)  # back to what the controller holds: not an edit
        else:
            self.edits[path] = value

    def _set_edit(self, path: str, value: Any) -> None:
        self.texts.pop(path, None)
        self.parse_errors.pop(path, None)
        self._store_edit(path, value)
        self._validate()
        self._paint()

    def set_field(self, path: str, text: str) -> bool:
        """Type ``text`` into a field as the operator would (pages: prefill from a recorded pose)."""
        desc = self._desc(path)
        if desc is None or desc.fixed:
            return False
        try:
            value = parse_value(desc, text)
        except ParseError as exc:
            self.texts[path] = text
            self.edits.pop(path, None)
            self.parse_errors[path] = str(exc)
            self._validate()
            self._paint()
            return False
        self._set_edit(path, value)
        return path not in self.errors

    def action_revert(self) -> None:
        self.edits.clear()
        self.texts.clear()
        self.parse_errors.clear()
        self.not_taken.clear()
        self._validate()
        self._paint()

    # ---------------------------------------------------------------- apply
    def action_apply(self) -> None:
        if self.pending is not None:
            return
        payload = self._validate()
        if payload is None:
            self._paint()
            bad = next(iter(self.errors), None)
            if bad is not None:
                for row in self.query(FieldRow):
                    if row.desc.path == bad:
                        row.focus()
            return
        self.pending = payload.wire_dict()
        self._paint()
        self.post_message(self.Apply(self, payload, self.pending))

    def applied(self, readback: dict[str, Any]) -> list[str]:
        """The controller's values after Apply: marks (and returns) the fields it did not take."""
        sent = self.pending or {}
        self.pending = None
        refused: list[str] = []
        for path in list(self.edits):
            want = get_path(sent, path, self.edits[path])
            got = get_path(readback, path)
            if got is not None and same_value(got, want):
                self.edits.pop(path)
                self.not_taken.pop(path, None)
            else:
                self.not_taken[path] = got
                refused.append(path)
        self.current = dict(readback)
        return refused

    def apply_failed(self, reason: str) -> None:
        """Apply did not reach the controller (link down, refusal): every edit stays."""
        self.pending = None
        self.form_error = reason
        self._paint()

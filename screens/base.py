"""Base class for pendant pages: the shell (status bar, connection banner, footer) around a body.

A page subclasses :class:`PendantPage`, yields its body from ``compose_page()`` and updates its
widgets in place in ``on_store_change(changed)``; the app calls that (coalesced, at most
``PAINT_HZ`` times a second) only for the page on top, and once with ``ALL`` when the page is
shown again. Pages read ``self.store.state`` and call ``self.store`` intents; never the client.
Polls: ``WANTS = ("positions",)`` makes the store poll those at the fast rate while the page
is shown.
"""

from __future__ import annotations

import asyncio

from typing import ClassVar, Iterable

from textual.app import ComposeResult
from textual.css.query import NoMatches
from textual.screen import Screen
from rich.cells import cell_len
from textual.widgets import Footer, Static
from textual.widgets._footer import FooterKey

from pendant_tui import i18n
from pendant_tui.i18n import language, t
from pendant_tui.widgets import ConnectionBanner, StatusBar

ALL: frozenset[str] = frozenset({"*"})
#: The key of the IO link (binding ids "<page>.io"): free on the Status, Programs and Program
#: editor pages and outside the jog key map (i is insert / import there, I is free everywhere).
IO_LINK_KEY = "I"

#: The smallest terminal a page is laid out for; below it the page body is replaced by a notice.
MIN_COLS, MIN_ROWS = 80, 24
#: The shell's widgets: shown at any size (the status bar and the footer's STOP stay usable).
_SHELL = ("status-bar", "conn-banner", "too-small", "textual-toastrack", "textual-tooltip")


class PendantPage(Screen):
    #: Page id (also its mode name), e.g. "jog"
    PAGE_ID: ClassVar[str] = ""
    #: i18n id of the page title
    TITLE_KEY: ClassVar[str] = ""
    #: Store poll kinds shown by this page ("positions", "motor", "counters")
    WANTS: ClassVar[tuple[str, ...]] = ()

    DEFAULT_CSS = """
    PendantPage > #too-small { display: none; height: 1fr; padding: 1 2; color: $warning; text-style: bold; }
    PendantPage.-too-small > #too-small { display: block; }
    PendantPage.-too-small > .-page-body { display: none !important; }
    """

    @property
    def store(self):
        return self.app.store  # type: ignore[attr-defined]

    def compose(self) -> ComposeResult:
        yield StatusBar(id="status-bar")
        yield ConnectionBanner(id="conn-banner")
        yield Static("", id="too-small")
        yield from self.compose_page()
        yield PendantFooter()

    # ------------------------------------------------------------------ terminal too small
    @property
    def too_small(self) -> bool:
        """The terminal is below MIN_COLS x MIN_ROWS: the body is hidden, its keys are off."""
        return self.has_class("-too-small")

    def _check_size(self) -> None:
        size = self.app.size
        small = size.width < MIN_COLS or size.height < MIN_ROWS
        if small:
            self.query_one("#too-small", Static).update(
                t("term.too_small", cols=size.width, rows=size.height, min_cols=MIN_COLS, min_rows=MIN_ROWS)
            )
        if small != self.too_small:
            for w in self.children:  # the page body: everything but the shell
                if w.id not in _SHELL and not isinstance(w, Footer):
                    w.add_class("-page-body")
            self.set_class(small, "-too-small")
            self.refresh_bindings()

    def on_resize(self, event) -> None:
        self._check_size()

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        # While the body is hidden its keys do nothing (the app's STOP, quit and page keys do).
        return not self.too_small

    def compose_page(self) -> Iterable:
        return ()

    @property
    def active_bindings(self):
        # Display order only (Footer, key panel; key dispatch does not use this): the app's own
        # keys (STOP, quit, the pages) first, so at 80 columns a clipped footer loses page extras,
        # never STOP or the way to another page.
        merged = super().active_bindings
        if not any(b.binding.id == "stop" for b in merged.values()):
            # A focused text field consumes the space, and Textual then drops the STOP binding
            # from the chain: the footer must still show STOP (and its always-STOP key).
            from textual.binding import ActiveBinding

            for key, bindings in self.app._bindings.key_to_bindings.items():
                for b in bindings:
                    if b.id == "stop":
                        merged = {key: ActiveBinding(self.app, b, True), **merged}
        first = {k: b for k, b in merged.items() if b.node is self.app}
        first = dict(sorted(first.items(), key=lambda kb: kb[1].binding.id != "stop"))  # STOP leads
        return {**first, **{k: b for k, b in merged.items() if k not in first}}

    #: the language the page's labels are in (None: not labelled yet)
    _labels_language: str | None = None

    def on_mount(self) -> None:
        if hasattr(self.app, "localize_bindings"):
            self.app.localize_bindings(self)
        self.sub_title = t(self.TITLE_KEY) if self.TITLE_KEY else ""
        self._labels_language = language()
        self._check_size()

    def apply_language(self) -> None:
        """Bring the page's labels to the current language, if it changed since they were made.

        Called for the page on screen when the language is switched, and for every page when it
        is shown again (a page in another mode missed the switch)."""
        app = self.app
        if hasattr(app, "localize_bindings"):
            app.localize_bindings(self)
            self.refresh_bindings()
        if self._labels_language == language():
            return
        self._labels_language = language()
        if hasattr(app, "localize_bindings"):
            # the keys of widgets in the footer (a table's "/ filter"), localized when they mounted
            for node in self.walk_children():
                if hasattr(node, "_binding_keys"):
                    app.localize_bindings(node)
            self.refresh_bindings()
        self.sub_title = t(self.TITLE_KEY) if self.TITLE_KEY else ""
        relabel = getattr(self, "relabel", None)
        if relabel is not None:
            relabel()
        self._check_size()  # the too-small notice, if shown

    def on_screen_resume(self) -> None:
        app = self.app
        self.apply_language()  # the language may have changed while another page was shown
        self._check_size()  # and the terminal's size
        if hasattr(app, "page_shown"):
            app.page_shown(self)
        store = getattr(app, "store", None)
        for kind in self.WANTS if store is not None else ():
            store.want(kind, self)
        self.store_changed(ALL)

    def on_screen_suspend(self) -> None:
        app = self.app
        if hasattr(app, "page_hidden"):
            app.page_hidden(self)
        store = getattr(app, "store", None)
        if store is not None:
            store.unwant(None, self)

    def store_changed(self, changed: frozenset[str] | set[str]) -> None:
        """Called by the app (painting rate); updates the shell, then the page body."""
        store = getattr(self.app, "store", None)
        if store is None:
            return
        try:
            bar = self.query_one(StatusBar)
            banner = self.query_one(ConnectionBanner)
        except NoMatches:  # not composed yet
            return
        alarm_first = "alarms" in changed and "*" not in changed
        bar.show_state(store.state, alarm_first=alarm_first)
        banner.show_state(store.state)
        if alarm_first:
            # A new alarm goes out in a frame of its own (the status bar's line: no layout pass);
            # the body (an alarm list that grows, a toast) follows a frame later, so its layout
            # and full-screen repaint (15-25 ms here) do not delay the alarm.
            for w in (bar, *bar.walk_children()):
                # What the widget's idle handler does a moment later: the screen hears now that
                # it repaints, so the callback below waits for that frame (Textual runs "after
                # refresh" callbacks as soon as the screen is idle with nothing it knows is dirty).
                check = getattr(w, "_check_refresh", None)
                if check is not None:
                    check()
            self.call_after_refresh(self._body_changed, changed)
        else:
            self._body_changed(changed)

    def after_alarm_frame(self, callback) -> None:
        """Run ``callback`` after the frame that shows an alarm arriving now (for a page's own
        listeners, which hear of a message before the app paints the alarm: see store_changed)."""
        asyncio.get_running_loop().call_soon(self.call_after_refresh, callback)

    def _body_changed(self, changed: frozenset[str] | set[str]) -> None:
        try:
            self.on_store_change(changed)
        except NoMatches:  # the body is still being composed; the next paint catches up
            pass

    def on_store_change(self, changed: frozenset[str] | set[str]) -> None:
        """Override: update the body in place. ``"*" in changed`` means everything."""

    # ------------------------------------------------------------------ held motion
    # A page with held motion (hold G to go to a point, hold to trial-run a job) defines
    #     def hold_motion(self, event) -> HoldMotion | None
    # (pendant_tui/jog.py): the app asks it for every key before any binding and feeds what it
    # returns to the one hold-to-run engine; None means the key is no hold key here.

    def jog_motion(self, row, direction: int):
        """The held motion of a jog key on any page that jogs (Jog, Positions, Program editor):
        ``row`` is the axis table row of the key's pair (``pendant_tui.axes``), None when the robot
        has no such axis (then nothing moves, and another jog still stops)."""
        from pendant_tui.jog import HoldMotion, JogKey

        app, store = self.app, self.store
        reason = store.jog_block_reason() if store is not None else "why.disconnected"
        if row is None:
            reason = reason or "why.no_axis"
        wire = row.wire if row else 0

        def send() -> None:
            if app.store is not None:
                app.store.jog(wire, direction)

        def stop() -> None:
            if app.store is not None:
                app.store.jog_stop(wire)

        return HoldMotion(f"{row.name if row else '?'} {'+' if direction > 0 else '-'}", send, stop,
                          key=JogKey(wire, direction), blocked=reason, inching=bool(store and store.state.inching),
                          check=lambda: app.store.jog_block_reason() if app.store is not None else "why.disconnected")

    # ------------------------------------------------------------------ the IO link
    # A page that shows what the running job waits for, or alarms naming a port (Status, Programs,
    # Program editor), binds IO_LINK_KEY to "show_io": the IO page opens on that port.

    def io_link(self):
        """The port this page's IO link opens (``pendant_tui.domains.io.PortRef``), or None."""
        store = getattr(self.app, "store", None)
        return store.io.linked_port() if store is not None and hasattr(store, "io") else None

    def io_link_hint(self) -> str:
        """``I: IO page`` (the key as configured), for a line that names a port."""
        return t("io.link", key=self.key_for(f"{self.PAGE_ID}.io"))

    async def action_show_io(self) -> None:
        ref = self.io_link()
        if ref is None:
            self.app.notify(t("io.link.none"), timeout=4)
            return
        await self.app.action_page("io")
        show = getattr(self.app.screen, "show_port", None)
        if show is not None:
            show(ref.kind, ref.port)

    def hold_fed(self, motion) -> None:
        """After the engine took a hold key: a refused hold says why (a page may show it in place)."""
        from pendant_tui.jog import JogState

        if motion.blocked is not None and self.app.jog.state is not JogState.LATCHED:
            self.app.notify(self.why_text(motion.blocked), severity="warning", timeout=3)

    # ------------------------------------------------------------------ keys in texts
    #: the binding whose key clears each refusal: its text says "press {key}"
    WHY_KEYS: ClassVar[dict[str, str]] = {
        "why.disconnected": "retry",
        "why.wrong_generation": "retry",
        "why.not_teach": "jog.mode",
        "why.servo_error": "jog.reset",
        "why.servo_stop": "jog.servo",
        "why.deadman_off": "jog.deadman",
        "why.program_running": "stop",
        "why.moving_home": "stop",
    }

    def why_text(self, reason: str) -> str:
        """A refusal (an i18n id such as ``why.deadman_off``, or a text) in words, with the key
        that clears it as this page's user can press it."""
        if reason not in i18n.STRINGS:
            return reason
        store = self.store if hasattr(self.app, "store") else None
        secs = store.silent_for() if store is not None else None
        binding = self.WHY_KEYS.get(reason)
        return t(reason, key=self.key_for(binding) if binding else "", secs=f"{secs or 0.0:.1f}")

    def key_for(self, binding_id: str) -> str:
        """The key of a binding, as the footer shows it (remapped in the config or not). A key of
        another page (the deadman's, on the Jog page) says which page."""
        cfg = getattr(self.app, "config", None)
        remapped = cfg.keys.get(binding_id) if cfg else None
        first_remapped = remapped.split(",")[0].strip() if remapped else None
        for node in (self, self.app):
            for bindings in node._bindings.key_to_bindings.values():
                for b in bindings:
                    if b.id == binding_id:
                        return first_remapped or b.key_display or self.app.get_key_display(b)
        found = getattr(self.app, "page_binding", lambda _id: None)(binding_id)
        if found is not None:
            b, page_title, fkey = found
            key = first_remapped or b.key_display or b.key.split(",")[0]
            return t("key.on_page", key=key, page=page_title, fkey=fkey)
        return first_remapped or binding_id


class PendantFooter(Footer):
    """The footer, never clipped mid-key: STOP and quit always stay, then the page keys (f1...) and
    the page's own keys as many as fit the width, in order; the left-out ones are in the command
    palette (and on the page itself)."""

    _width = 0

    def compose(self) -> ComposeResult:
        items = list(super().compose())
        if not all(isinstance(w, FooterKey) for w in items):
            yield from items  # binding groups: leave Textual's layout alone
            return
        app_actions = {b.binding.action for b in self.screen.active_bindings.values() if b.node is self.app}
        stop_display = getattr(self.app, "stop_key_display", None)
        for w in items:  # STOP names its second key, the one that works in a text field too
            if w.action == "stop" and stop_display is not None:
                w.key_display = stop_display() or w.key_display
        width = self.size.width or self.app.size.width or 80
        palette = [w for w in items if w.has_class("-command-palette")]
        # STOP and quit always; then the app's page keys in order, then the page's own, as many as
        # fit (the rest are in the palette and on the pages).
        must = [w for w in items if w.action in app_actions and w.action in _ALWAYS and w not in palette]
        must_cells = sum(_key_cells(w) for w in must)
        if must_cells + sum(_key_cells(w) for w in palette) > width:
            palette = []  # a narrow terminal: STOP and quit win (ctrl+p still opens the palette)
        room = width - must_cells - sum(_key_cells(w) for w in palette)  # its border takes the padding it lacks
        for w in items:
            if w.has_class("-command-palette"):
                continue
            if w in must:
                yield w
                continue
            need = _key_cells(w)
            if need <= room:
                room -= need
                yield w
            else:
                room = -1  # keep the order: nothing after a key that did not fit
        yield from palette

    def on_resize(self, event) -> None:
        if event.size.width != self._width:
            self._width = event.size.width
            self.refresh(recompose=True)


#: the app's actions the footer never leaves out
_ALWAYS = ("stop", "quit")


def _key_cells(w: FooterKey) -> int:
    # " key " + "description " as FooterKey renders them (non-compact)
    return cell_len(w.key_display) + cell_len(w.description) + 3


class PlaceholderPage(PendantPage):
    """Shown for a page whose module is not there (yet)."""

    def __init__(self, page_id: str, title_key: str, error: str | None = None) -> None:
        super().__init__()
        self.PAGE_ID = page_id
        self.TITLE_KEY = title_key
        self.error = error  # its module is there but could not be loaded

    def _text(self) -> str:
        if self.error:
            return t("page.broken", page=t(self.TITLE_KEY), error=self.error)
        return t("page.unavailable.named", page=t(self.TITLE_KEY))

    def compose_page(self):
        yield Static(self._text(), classes="placeholder", id="placeholder")

    def relabel(self) -> None:
        self.query_one("#placeholder", Static).update(self._text())

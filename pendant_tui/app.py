"""The pendant application: shell, pages, the jog engine's clock, and safety hooks.

``pendant`` (no sub-command) calls :func:`run_app`. Without ``--host`` the protocol simulator
runs embedded (its own thread, a real TCP server on an ephemeral loopback port) and the
pendant connects to it through the same client and sockets as to a real controller.

Safety hooks (docs/architecture.md): every key event passes ``on_event`` first, so any key that is not the
held jog key stops a jog; focus loss, resize, page or modal change, disconnect, SIGHUP, a dead
terminal and quitting all stop motion through the jog engine and ``Store.stop_all``.
"""

from __future__ import annotations

import asyncio
import dataclasses
import gc
import importlib
import logging
import os
import select
import signal
import sys
import time
import weakref
from typing import TYPE_CHECKING, Any, Iterable

from textual import events
from textual.app import App
from textual.binding import Binding
from textual.command import CommandPalette, DiscoveryHit, Hit, Hits, Provider, SearchIcon
from textual.content import Content
from textual.notifications import Notification, Notify
from textual.screen import Screen

from protocol.filetransfer import DEFAULT_FILE_PORT

from . import glyphs, i18n
from .config import Config, ConfigError, load as load_config
from .i18n import t
from .jog import JogEngine, JogKey, JogState, RepeatFilter
from .store import Conn, Store

_hold_log = logging.getLogger("pendant.hold")

if TYPE_CHECKING:
    from .widgets.confirm import Confirm

PAINT_HZ = 20.0  # repaint at most this often (telemetry may arrive faster)

#: page id -> (module, class, i18n title, direct key ("" = from the command palette only)).
#: A page whose module is not there yet shows a placeholder page that says so.
PAGES: dict[str, tuple[str, str, str, str]] = {
    "status": ("screens.status", "StatusPage", "page.status", "f1"),
    "jog": ("screens.jog", "JogPage", "page.jog", "f2"),
    "messages": ("screens.messages", "MessagesPage", "page.messages", "f3"),
    "programs": ("screens.programs", "ProgramsPage", "page.programs", "f4"),
    "positions": ("screens.positions", "PositionsPage", "page.positions", "f5"),
    "io": ("screens.io", "IoPage", "page.io", "f6"),
    "welding": ("screens.welding", "WeldingPage", "page.welding", "f7"),
    "palletizing": ("screens.palletizing", "PalletizingPage", "page.palletizing", "f8"),
    "vision": ("screens.vision", "VisionPage", "page.vision", "f9"),
    "editor": ("screens.editor", "EditorPage", "page.editor", ""),
    "parameters": ("screens.parameters", "ParametersPage", "page.parameters", ""),
    "diagnostics": ("screens.diagnostics", "DiagnosticsPage", "page.diagnostics", ""),
}


def page_class(page_id: str) -> type[Screen] | None:
    """The page's class (None when its module is not there yet). The class is the one named in
    ``PAGES``, or else the module's page whose ``PAGE_ID`` is ``page_id`` (whatever its name)."""
    module, cls_name, _title, _key = PAGES[page_id]
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        if exc.name != module:  # the module is there but needs something that is not
            _page_broken(page_id, exc)
        return None
    except Exception as exc:  # a broken page must not take the pendant (and its STOP) down
        _page_broken(page_id, exc)
        return None
    cls = getattr(mod, cls_name, None)
    if isinstance(cls, type) and issubclass(cls, Screen):
        return cls
    for value in vars(mod).values():
        if isinstance(value, type) and issubclass(value, Screen) and getattr(value, "PAGE_ID", None) == page_id \
                and value.__module__ == mod.__name__:
            return value
    return None


#: page id -> why its module could not be loaded (the placeholder says so)
PAGE_ERRORS: dict[str, str] = {}


def _page_broken(page_id: str, exc: BaseException) -> None:
    if page_id not in PAGE_ERRORS:
        logging.getLogger("pendant.pages").error("page %s could not be loaded", page_id, exc_info=exc)
    PAGE_ERRORS[page_id] = f"{type(exc).__name__}: {exc}"


def _page_factory(page_id: str):
    def make() -> Screen:
        cls = page_class(page_id)
        if cls is None:
            from screens.base import PlaceholderPage

            screen = PlaceholderPage(page_id, PAGES[page_id][2], error=PAGE_ERRORS.get(page_id))
        else:
            screen = cls()
        _styles_current(screen)
        return screen

    return make


def _styles_current(screen: Screen) -> None:
    """A page made now has missed no style change: say so to Textual, which otherwise restyles
    every page already made (twice) when it first shows a new one, for a theme change it takes
    the new page to have missed (about 170 ms of the Positions page's first open). The page's
    own widgets are styled when they mount, with the stylesheet as it is."""
    try:
        from textual._context import active_app

        screen._css_update_count = active_app.get()._css_update_count
    except (LookupError, AttributeError):  # no app running, or another Textual: the slow way
        pass


@dataclasses.dataclass
class PaletteCommand:
    names: dict[str, str]  # language -> the command's name in it
    key: str  # the key that does the same ("" = none)
    run: Any  # callback (may be a coroutine function)


def _long_id(binding_id: str | None, desc_id: str) -> str:
    """The i18n id of a binding's palette description (the footer shows ``<id>.short``)."""
    if binding_id in ACTION_DESCRIPTIONS:
        return ACTION_DESCRIPTIONS[binding_id]
    return desc_id[: -len(".short")] if desc_id.endswith(".short") else desc_id


def palette_commands(app: "PendantApp") -> list[PaletteCommand]:
    """Every page and every action of the app and of every page, from the bindings (data).

    A page's actions come from its class's BINDINGS (with the config's key map), so a new page
    needs no palette code; choosing one opens that page first, then runs it there."""
    langs = i18n.LANGUAGES
    out: list[PaletteCommand] = []
    for page_id, (_m, _c, title, key) in PAGES.items():
        names = {lang: i18n.t_in(lang, "page.open", page=i18n.t_in(lang, title)) for lang in langs}
        out.append(PaletteCommand(names, key, lambda p=page_id: app.action_page(p)))

    def actions(cls, page_id: str | None):
        bindings = cls._merged_bindings.copy()
        if app.config.keys:
            bindings.apply_keymap(app.config.keys)
        seen: set[str] = set()
        for _key, bs in bindings.key_to_bindings.items():
            for b in bs:
                if not b.id or b.id in seen or b.action.startswith("page(") or b.action == "command_palette":
                    continue  # no id: Textual's own (focus, copy); pages are listed above
                seen.add(b.id)
                long_id = _long_id(b.id, b.description)
                names = {}
                for lang in langs:
                    desc = i18n.t_in(lang, long_id) if long_id in i18n.STRINGS else (b.description or b.id)
                    if page_id is not None:
                        page = i18n.t_in(lang, PAGES[page_id][2])
                        if not desc.startswith((page + ":", page + "：")):
                            desc = i18n.t_in(lang, "palette.page_action", page=page, action=desc)
                    names[lang] = desc
                yield PaletteCommand(names, app.get_key_display(b), _runner(app, page_id, b.action))

    out.extend(actions(type(app), None))
    for page_id in PAGES:
        cls = page_class(page_id)
        if cls is not None:
            out.extend(actions(cls, page_id))
    return out


def _runner(app: "PendantApp", page_id: str | None, action: str):
    async def run() -> None:
        if page_id is None:
            await app.run_action(action, app)
            return
        await app.action_page(page_id)
        page = next((s for s in reversed(app.screen_stack) if getattr(s, "PAGE_ID", None) == page_id), None)
        if page is not None:
            await app.run_action(action, page)

    return run


class PendantCommands(Provider):
    """Command palette: every page and every action (of every page), by its name in either language."""

    @staticmethod
    def _label(cmd: PaletteCommand) -> str:
        return f"{cmd.names[i18n.language()]}  {cmd.key}" if cmd.key else cmd.names[i18n.language()]

    async def discover(self) -> Hits:
        for cmd in palette_commands(self.app):  # type: ignore[arg-type]
            label = self._label(cmd)
            yield DiscoveryHit(Content(label).stylize("dim", len(cmd.names[i18n.language()])), cmd.run, text=label)

    async def search(self, query: str) -> Hits:
        matcher = self.matcher(query)
        here = i18n.language()
        for cmd in palette_commands(self.app):  # type: ignore[arg-type]
            label = self._label(cmd)
            score = matcher.match(label)
            # The name in the other language matches too; shown after the key when it matched better.
            other = max(((matcher.match(n), n) for lang, n in cmd.names.items() if lang != here), default=(0, ""))
            if other[0] > score:
                display = Content.assemble(Content(label).stylize("dim", len(cmd.names[here])), "  ", matcher.highlight(other[1]))
                yield Hit(other[0], display, cmd.run, text=f"{label}  {other[1]}")
            elif score > 0:
                yield Hit(score, matcher.highlight(label), cmd.run, text=label)


#: binding id -> i18n id of the long (palette) description; footer shows ``<id>.short`` (pages add theirs)
ACTION_DESCRIPTIONS = i18n.ACTION_DESCRIPTIONS


class PendantApp(App):
    CSS_PATH = "app.tcss"
    TITLE = "pendant"
    COMMANDS = {PendantCommands}
    ENABLE_COMMAND_PALETTE = True
    MODES = {page_id: _page_factory(page_id) for page_id in PAGES}

    BINDINGS = [
        # Space is the STOP key on every page (priority: no widget may swallow it). Never Esc.
        # In a text field a space is text while nothing moves (on_event); ctrl+c is STOP always,
        # text fields included (it reaches the app from every terminal and through tmux as ^C:
        # raw mode, no signal; no input method takes it, unlike ctrl+space). The footer shows both.
        Binding("space", "stop", "act.stop.short", priority=True, id="stop"),
        Binding("ctrl+c", "stop", "act.stop.short", priority=True, show=False, id="stop.always"),
        Binding("ctrl+q", "quit", "act.quit.short", priority=True, id="quit"),
        Binding("ctrl+r", "retry", "act.retry.short", show=False, id="retry"),
        Binding("ctrl+l", "language", "act.language", show=False, id="language"),
        Binding("ctrl+o", "next_robot", "act.robot_next", show=False, id="robot.next"),
        # Textual's own palette binding, with an id and a description in both languages
        Binding("ctrl+p", "command_palette", "act.palette.short", show=False, priority=True, id="palette"),
        *[Binding(key, f"page('{pid}')", title, show=True, id=f"page.{pid}") for pid, (_m, _c, title, key) in PAGES.items() if key],
    ]

    def __init__(
        self,
        config: Config | None = None,
        host: str | None = None,
        port: int | None = None,
        *,
        file_port: int | None = None,
        start_page: str = "status",
        sim_config: Any = None,
        watch_terminal: bool | None = None,
        own_process: bool = False,
    ) -> None:
        self.config = config or Config()
        i18n.set_language(self.config.language)
        glyphs.configure(self.config.glyphs)
        super().__init__()
        self._use_glyphs()
        self.host = host
        self.port = port or 6000
        self.file_port = file_port or DEFAULT_FILE_PORT  # the embedded simulator's once it has started
        self.start_page = start_page if start_page in PAGES else "status"
        self.sim_config = sim_config
        self.simulator: Any = None
        self.store: Store | None = None
        # The one hold-to-run engine: every held motion of every page (jog, go to a point...).
        self.jog = JogEngine(self._jog_start, self._jog_stop, self.config.jog, on_change=self._jog_changed)
        self.jog.on_hold = self._hold_logged
        self._repeats = RepeatFilter(self.config.jog)
        # key event -> fresh press? (events may queue: the app reads several before a modal gets one)
        self._fresh: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._pending: set[str] = set()
        self._paint_handle: asyncio.Handle | None = None
        self._last_paint = 0.0
        self._jog_timer = None
        self._quitting = False
        self._watch_terminal = watch_terminal
        self._own_process = own_process  # run_app's: the app may tune the interpreter (freeze_startup_heap)
        self._unsubs: list = []
        self._toasts: dict[tuple, tuple[Notification, int]] = {}  # (message, title, severity) -> (shown, count)
        self.first_paint_at: float | None = None
        self.started_at = time.monotonic()
        if self.config.theme:
            try:
                self.theme = self.config.theme
            except Exception:
                self.config.warnings.append(f"unknown theme {self.config.theme!r}; using the default")
        self.localize_bindings(self)

    # ---------------------------------------------------------------- bindings, i18n
    def localize_bindings(self, node) -> None:
        """Binding descriptions are i18n ids: replace them by the text in the current language.

        The per-node binding lists are replaced, never edited in place: Textual shares them
        between instances of the same class.
        """
        orig = getattr(node, "_binding_keys", None)
        if orig is None:
            orig = {}
            for key, bindings in node._bindings.key_to_bindings.items():
                for i, b in enumerate(bindings):
                    orig[(key, i)] = b.description
            node._binding_keys = orig
        k2b = node._bindings.key_to_bindings
        for key in list(k2b):
            new = []
            for i, b in enumerate(k2b[key]):
                desc_id = orig.get((key, i), b.description)
                new.append(dataclasses.replace(b, description=t(desc_id)) if desc_id in i18n.STRINGS else b)
            k2b[key] = new

    def _use_glyphs(self) -> None:
        """Textual's own symbols follow the glyph column: borders (app.tcss, ``.-ascii``) and
        scroll bars (a process-wide class attribute: set either way, so no app inherits another's)."""
        from textual.scrollbar import ScrollBar, ScrollBarRender

        ascii_ = glyphs.mode() == "ascii"
        ScrollBar.renderer = _AsciiScrollBar if ascii_ else ScrollBarRender
        self.set_class(ascii_, "-ascii")

    def action_command_palette(self) -> None:
        if glyphs.mode() == "ascii" and self.use_command_palette and not CommandPalette.is_open(self):
            self.push_screen(_GlyphPalette(id="--command-palette"))
        else:
            super().action_command_palette()

    # ---------------------------------------------------------------- lifecycle
    async def on_mount(self) -> None:
        if self.config.keys:
            self.set_keymap(self.config.keys)
        if self.host is None:
            try:
                await self._start_simulator()
            except Exception as exc:  # say what failed, no traceback
                self.exit(return_code=2, message=t("err.simulator", error=f"{type(exc).__name__}: {exc}"))
                return
            label = "simulator"  # the widgets show it in the current language
        else:
            label = f"{self.host}:{self.port}"
        self.store = Store(self.host, self.port, self.config, label=label, file_port=self.file_port)
        self._unsubs.append(self.store.subscribe(self._store_changed))
        self._unsubs.append(self.store.on_message(self._controller_message))
        from .messagelog import MessageLog  # the Messages page's persistent log (kept across restarts)

        self.message_log = MessageLog.from_config(getattr(self.config, "messages", None)).attach(self.store)
        await self.store.start()
        self._jog_timer = self.set_interval(0.01, self._jog_tick, pause=True, name="jog-tick")
        self.set_interval(1.0, self._banner_tick, name="banner")
        self._install_hangup_handlers()
        for w in self.config.warnings:
            self.notify(t("err.config", error=w), severity="warning", timeout=8)
        await self.switch_mode(self.start_page)

    async def _start_simulator(self) -> None:
        from pendant_tui.simulator.server import EmbeddedSimulator

        cfg = self.sim_config or embedded_sim_config(self.config)
        self.simulator = EmbeddedSimulator(cfg)
        self.host, self.port = await asyncio.to_thread(self.simulator.start)
        self.file_port = self.simulator.sim.file_port

    @property
    def sim_ports(self) -> dict[str, int | None] | None:
        """The embedded simulator's loopback ports (None: a real controller), for the Status page:
        the command port is the pendant's own, the others take a second shell's tools."""
        sim = getattr(self.simulator, "sim", None)
        if sim is None:
            return None
        return {"port": sim.port, "file_port": sim.file_port, "control_port": sim.control_port}

    async def on_unmount(self) -> None:
        if self._paint_handle is not None:
            self._paint_handle.cancel()
            self._paint_handle = None
        await self._pendant_shutdown()

    async def _pendant_shutdown(self) -> None:
        if self.store is not None:
            self.jog.trigger("quit", time.monotonic())
            store, self.store = self.store, None
            await store.close()
            self.store = store  # keep readable for tests after exit
        if self.simulator is not None:
            sim, self.simulator = self.simulator, None
            await asyncio.to_thread(sim.stop)
        self._remove_hangup_handlers()

    async def action_quit(self) -> None:
        """Stop any motion first, then exit."""
        if self._quitting:
            return
        self._quitting = True
        self.jog.trigger("quit", time.monotonic())
        if self.store is not None:
            self.store.stop_all()
            await self.store.stop_all_now(timeout=0.5)
        self.exit()

    # ---------------------------------------------------------------- hang-up / dead terminal
    def _install_hangup_handlers(self) -> None:
        loop = asyncio.get_running_loop()
        self._sighup_installed = False
        try:
            loop.add_signal_handler(signal.SIGHUP, self._hangup, "SIGHUP")
            self._sighup_installed = True
        except (NotImplementedError, RuntimeError, ValueError, AttributeError):
            pass
        watch = self._watch_terminal
        if watch is None:
            watch = not self.is_headless and os.isatty(0)
        if watch:
            self.set_interval(0.25, self._probe_terminal, name="tty-probe")

    def _remove_hangup_handlers(self) -> None:
        if getattr(self, "_sighup_installed", False):
            try:
                asyncio.get_running_loop().remove_signal_handler(signal.SIGHUP)
            except Exception:
                pass
            self._sighup_installed = False

    def _probe_terminal(self) -> None:
        # stdin at EOF without a SIGHUP makes Textual's input thread spin: leave instead.
        gone = False
        try:
            if not os.isatty(0):
                gone = True
            else:
                p = select.poll()
                p.register(0, select.POLLHUP | select.POLLERR | select.POLLNVAL)
                for _fd, ev in p.poll(0):
                    if ev & (select.POLLHUP | select.POLLERR | select.POLLNVAL):
                        gone = True
        except (OSError, ValueError):
            gone = True
        if gone:
            self._hangup("terminal gone")

    def _hangup(self, why: str = "SIGHUP") -> None:
        if self._quitting:
            return
        self._quitting = True
        self.jog.trigger("hang-up", time.monotonic())

        async def stop_and_exit() -> None:
            if self.store is not None:
                self.store.stop_all()
                await self.store.stop_all_now(timeout=0.3)
            if self.is_headless:
                self.exit(return_code=129)
                return
            # The terminal is gone: Textual's own shutdown writes to it and can block forever
            # (its writer queue), so close what matters here, bounded, and leave at once.
            try:
                if self.store is not None:
                    await asyncio.wait_for(self.store.close(), 1.0)
                if self.simulator is not None:
                    await asyncio.wait_for(asyncio.to_thread(self.simulator.stop, 2.0), 2.5)
            except Exception:
                pass
            os._exit(129)

        asyncio.get_running_loop().create_task(stop_and_exit())

    # ---------------------------------------------------------------- store -> screen
    def _store_changed(self, changed: set[str]) -> None:
        s = self.store.state if self.store else None
        if s is not None and ("conn" in changed or "stale" in changed) and not s.connected:
            self.jog.trigger("disconnected", time.monotonic())
        elif s is not None and s.silent_since is not None and (self.jog.moving or "silent_since" in changed):
            # The controller stopped answering: its watchdog may have stopped the axis long ago,
            # so nothing may go on looking (or being sent) as if it moved.
            self.jog.trigger("no answer", time.monotonic(), secs=f"{self.store.silent_for() or 0.0:.1f}")
        elif s is not None and s.frozen_since is not None and (self.jog.moving or "frozen_since" in changed):
            self.jog.trigger("positions frozen", time.monotonic())
        elif s is not None and self.jog.moving and self._hold_refusal() is not None:
            self.jog.trigger("jogging not permitted" if isinstance(self.jog.key, JogKey) else "not permitted", time.monotonic())
        if s is not None and "conn" in changed and s.conn.value == "connected" and s.synced_at and self._had_link:
            self.notify(t("conn.restored"), severity="information", timeout=4)
        if s is not None and "conn" in changed and s.conn.value == "connected":
            self._had_link = True
        self._pending |= changed
        if self._paint_handle is None:
            delay = max(0.0, self._last_paint + 1.0 / PAINT_HZ - time.monotonic())
            self._paint_handle = asyncio.get_running_loop().call_later(delay, self._paint)

    _had_link = False

    def _paint_now(self, changed: set[str]) -> None:
        self._pending |= changed
        if self._paint_handle is not None:
            self._paint_handle.cancel()
        self._paint_handle = asyncio.get_running_loop().call_soon(self._paint)

    def _paint(self) -> None:
        self._paint_handle = None
        self._last_paint = time.monotonic()
        changed, self._pending = self._pending, set()
        if not self.is_running or not self.screen_stack:
            return
        screen = self.screen
        if hasattr(screen, "store_changed"):
            screen.store_changed(changed)
            if self.first_paint_at is None and self.store and self.store.state.live:
                self.first_paint_at = time.monotonic()
                if self._own_process:
                    self.call_after_refresh(freeze_startup_heap)

    def _banner_tick(self) -> None:
        s = self.store.state if self.store else None
        if s is not None and not s.live:
            self._store_changed({"retry_at"})

    def page_shown(self, page) -> None:
        self.jog.trigger("screen change", time.monotonic())

    def page_hidden(self, page) -> None:
        self.jog.trigger("screen change", time.monotonic())

    def _controller_message(self, msg) -> None:
        sev = {"error": "error", "warning": "warning"}.get(msg.severity, "information")
        code = f" {msg.code}" if msg.code is not None else ""
        title = f"{t('sev.' + msg.severity)}{code}"
        toast = lambda: self.notify(msg.text or msg.source, title=title, severity=sev, timeout=10 if sev == "error" else 5, markup=False)  # noqa: E731
        if msg.severity == "error":
            # An alarm paints now, in place (alarm line, status bar, Status page), not at the next
            # paint tick. The toast is a widget Textual mounts (two or three frames): it comes
            # after that paint, so it does not weigh on the alarm's first frame.
            self._paint_now({"alarms"})
            self.call_after_refresh(toast)
        else:
            toast()

    # ---------------------------------------------------------------- jog engine glue
    def _jog_start(self, axis: int, direction: int) -> None:
        if self.store is not None:
            self.store.jog(axis, direction)

    def _jog_stop(self, axis: int | None) -> None:
        if self.store is not None:
            self.store.jog_stop(axis)

    def _jog_changed(self, engine: JogEngine) -> None:
        if self._jog_timer is not None:
            if engine.wants_tick:
                self._jog_timer.resume()
            else:
                self._jog_timer.pause()
        screen = self.screen if self.is_running else None
        if screen is not None and hasattr(screen, "jog_changed"):
            screen.jog_changed(engine)

    def _jog_tick(self) -> None:
        self.jog.tick(time.monotonic())
        if not self.jog.wants_tick and self._jog_timer is not None:
            self._jog_timer.pause()

    async def on_event(self, event: events.Event) -> None:
        if isinstance(event, events.Key) and not event.is_forwarded:
            self._repeats.timing = self.jog.timing  # calibration may have changed it
            self._fresh[event] = self._repeats.feed(event.key, event.time)
            field = self.text_field()
            if field is not None and event.key in self._stop_keys():
                # Textual drops every binding of a key a focused Input consumes (a space, a
                # letter), priority or not: the text field rule is decided here, not by bindings.
                if event.character == " " and getattr(field, "takes_space", True) and self.nothing_moves():
                    # A space typed in a text field while nothing moves is text (STOP would stop
                    # nothing; the always-STOP key in the footer still works here).
                    self.jog.other_key(time.monotonic(), event.time)
                    # In the field's own queue, after the keys typed before it that it has not
                    # handled yet ("part present" typed fast became " partpresent").
                    field.call_later(_type_space, field)
                else:
                    self.action_stop()
                return
            # In a text field letters are text: never a hold (jog) key, so no page motion.
            if field is None and self._hold_key(event):
                return  # a hold key of the page on screen: the engine has it
            if event.key not in self._stop_keys() | self._app_keys("quit", "ctrl+q"):
                if self.jog.other_key(time.monotonic(), event.time):
                    # It stopped a jog (or the latch is on): it only stops. Its own action needs
                    # a fresh press once the latch has cleared.
                    return
        await super().on_event(event)

    def _hold_key(self, event: events.Key) -> bool:
        """A key the page on screen holds a motion with (``hold_motion``) goes to the one engine."""
        screen = self.screen
        get = getattr(screen, "hold_motion", None)
        if get is None or getattr(screen, "too_small", False):
            return False
        motion = get(event)
        if motion is None:
            return False
        self.jog.inching = motion.inching
        self.jog.key_event(motion.identity, time.monotonic(), event.time, permitted=motion.blocked is None, motion=motion)
        fed = getattr(screen, "hold_fed", None)
        if fed is not None:
            fed(motion)
        return True

    def _hold_refusal(self) -> str | None:
        """Why the held motion may no longer move (its own ``check``; a jog: the store's reason)."""
        m = self.jog.motion
        if m is not None and m.check is not None:
            return m.check()
        if isinstance(self.jog.key, JogKey) and self.store is not None:
            return self.store.jog_block_reason()
        return None

    def _hold_logged(self, what: str, name: str, reason: str) -> None:
        """A held motion that a trigger stopped goes in the message log (why did it stop?);
        starts and releases only in the debug log (a jog is many of them)."""
        _hold_log.debug("hold %s: %s %s", what, name, reason)
        if what == "stop" and reason not in ("released", "new press"):
            why = t("reason." + reason, **self.jog.last_stop_args) if "reason." + reason in i18n.STRINGS else reason
            self.log_pendant(t("hold.stopped", name=name, reason=why))

    def text_field(self):
        """The focused text field (an ``Input``: a form's editor, a table's filter line), or None."""
        from textual.widgets import Input

        try:
            focused = self.screen.focused
        except Exception:
            return None
        return focused if isinstance(focused, Input) else None

    def nothing_moves(self) -> bool:
        """No held motion (or a hold about to start), no direct move, no program running or
        paused: the only state in which space may be text instead of STOP."""
        if self.jog.state not in (JogState.IDLE, JogState.LATCHED):
            return False
        s = self.store.state if self.store is not None else None
        return s is None or (s.direct_move is None and s.run_status not in (1, 2))

    def stop_key_display(self) -> str:
        """How the footer names STOP: the space key and the always-STOP key ("space/^c")."""
        keys = []
        for bid in ("stop", "stop.always"):
            b = next((b for bs in self._bindings.key_to_bindings.values() for b in bs if b.id == bid), None)
            if b is not None:
                keys.append(self.get_key_display(b))
        return "/".join(keys)

    def key_fresh(self, event: events.Key) -> bool:
        """Is this key event a fresh press (not the auto-repeat of a key already held)?"""
        return self._fresh.get(event, True)

    def _stop_keys(self) -> set[str]:
        return self._app_keys("stop", "space") | self._app_keys("stop.always", "ctrl+c")

    def _app_keys(self, binding_id: str, default: str) -> set[str]:
        keys = self.config.keys.get(binding_id, default)
        return {k.strip() for k in keys.split(",")}

    def on_app_blur(self, event: events.AppBlur) -> None:
        self.jog.trigger("focus lost", time.monotonic())

    def on_resize(self, event: events.Resize) -> None:
        self.jog.trigger("resize", time.monotonic())

    # ---------------------------------------------------------------- confirmations
    def confirm(self, question: str, on_yes, *, on_no=None, log: str | None = None) -> "Confirm":
        """Ask before a dangerous action (widgets/confirm.py): ``y`` runs ``on_yes()``, any other
        key (or STOP) ``on_no()`` if given. Both outcomes go in the message log, named by ``log``
        (default: the question), so what was confirmed is on record."""
        from .widgets.confirm import Confirm

        modal = Confirm(question)
        what = log or question

        def done(yes: bool | None) -> None:
            key = "confirm.log.yes" if yes else ("confirm.log.stop" if modal.answered_by == "stop" else "confirm.log.no")
            self.log_pendant(t(key, what=what), "info")
            if yes:
                on_yes()
            elif on_no is not None:
                on_no()

        self.push_screen(modal, done)
        return modal

    def log_pendant(self, text: str, kind: str = "info") -> None:
        """An entry of the pendant's own in the message log (never fails: the log must not)."""
        log = getattr(self, "message_log", None)
        if log is None:
            return
        from .messagelog import LogEntry

        try:
            log.add(LogEntry(time.time(), kind, text, source="pendant"))
        except Exception:
            pass

    # ---------------------------------------------------------------- actions
    def action_stop(self) -> None:
        self.jog.stop(time.monotonic())
        if self.store is not None:
            self.store.stop_all()
        from .widgets.confirm import Confirm

        for screen in self.screen_stack:  # STOP also answers "no" to an open question
            if isinstance(screen, Confirm):
                screen.cancel("stop")
        screen = self.screen
        if hasattr(screen, "stopped"):
            screen.stopped()

    def action_next_robot(self) -> None:
        s = self.store.state if self.store else None
        if s is not None and s.robot_count and s.robot_count > 1:
            self.jog.trigger("screen change", time.monotonic())
            self.store.select_robot(s.robot % s.robot_count + 1)

    def action_retry(self) -> None:
        if self.store is None:
            return
        s = self.store.state
        if s.conn in (Conn.LOST, Conn.CLOSED):
            self.store.retry_now()
            return
        # Up or on its way up: nothing to retry; say so instead of doing nothing.
        from .widgets.status_bar import target_text

        key = "conn.retry.connected" if s.live else "conn.retry.busy"
        self.notify(t(key, target=target_text(s)), timeout=4)

    def notify(self, message: str, *, title: str = "", severity="information", timeout: float | None = None, markup: bool = True) -> None:
        """Toasts, coalesced: the same toast again, while it is still shown, replaces it (with a
        count in its title) instead of stacking one more copy over the screen."""
        shown = {id(n) for n in self._notifications}  # iterating drops the expired ones
        self._toasts = {k: v for k, v in self._toasts.items() if id(v[0]) in shown}
        key = (message, title, severity)
        count = 1
        if key in self._toasts:
            prev, count = self._toasts[key]
            count += 1
            self._unnotify(prev, refresh=False)
        n = Notification(
            message,
            f"{title} {glyphs.g('times')}{count}".strip() if count > 1 else title,
            severity,
            self.NOTIFICATION_TIMEOUT if timeout is None else timeout,
            markup=markup,
        )
        self._toasts[key] = (n, count)
        self.post_message(Notify(n))

    def page_binding(self, binding_id: str):
        """(binding, page title, page key) of a page's binding by its id (``jog.deadman``), for a
        text on another page that names the key; None when no page has it."""
        page_id = binding_id.split(".", 1)[0]
        cls = page_class(page_id) if page_id in PAGES else None
        for b in getattr(cls, "BINDINGS", ()):
            if getattr(b, "id", None) == binding_id:
                return b, t(PAGES[page_id][2]), PAGES[page_id][3]
        return None

    def page_available(self, page_id: str) -> bool:
        """A page that exists (its module is there), for pages that open another one."""
        return page_id in PAGES and page_class(page_id) is not None

    async def action_page(self, page_id: str) -> None:
        if page_id in PAGES and self.current_mode != page_id:
            self.jog.trigger("screen change", time.monotonic())
            await self.switch_mode(page_id)

    def action_language(self) -> None:
        i18n.set_language("en" if i18n.language() == "zh" else "zh")
        self.localize_bindings(self)
        for screen in self.screen_stack:
            self.localize_bindings(screen)
        self.refresh_bindings()
        # The page on screen now; every other page when it is shown next (PendantPage.apply_language).
        screen = self.screen
        if hasattr(screen, "apply_language"):
            screen.apply_language()
        self._store_changed({"*"})


#: The app's own UI strings (registered here so i18n.py stays out of every page's diff).
STRINGS: dict[str, tuple[str, str]] = {
    "hold.stopped": ("{name} stopped: {reason}", "{name} 已停止：{reason}"),
    # Page titles: the footer and the palette name a page before (or without) its module.
    "page.programs": ("Programs", "程序"),
    "page.positions": ("Positions", "位置"),
    "page.io": ("IO", "IO"),
    "page.welding": ("Welding", "焊接"),
    "page.palletizing": ("Palletizing", "码垛"),
    "page.vision": ("Vision", "视觉"),
    "page.editor": ("Program editor", "程序编辑"),
    "page.parameters": ("Parameters", "参数"),
    "page.diagnostics": ("Diagnostics", "诊断"),
    "page.broken": ("The {page} page could not be loaded ({error}). STOP and every other page still work.",
                    "{page}页面无法加载（{error}）。停止键和其他页面仍可使用。"),
    "page.unavailable.named": ("The {page} page is not available yet: it comes in a later version of the pendant.",
                               "{page}页面尚不可用：将在以后的版本中提供。"),
    "act.stop_always": ("STOP all motion (also in a text field)", "停止所有运动（文本框中也有效）"),
    "reason.not permitted": ("the motion is no longer permitted", "不再允许该运动"),
    "confirm.log.yes": ("Confirmed: {what}", "已确认：{what}"),
    "confirm.log.no": ("Cancelled: {what}", "已取消：{what}"),
    "confirm.log.stop": ("Cancelled by STOP: {what}", "已被停止键取消：{what}"),
}
for _k, _v in STRINGS.items():
    i18n.STRINGS.setdefault(_k, _v)


from textual.scrollbar import ScrollBarRender as _ScrollBarRender  # noqa: E402


class _GlyphPalette(CommandPalette):
    """Textual's palette with its search icon from the glyph table."""

    def on_mount(self) -> None:
        for icon in self.query(SearchIcon):
            icon.icon = glyphs.g("search")


class _AsciiScrollBar(_ScrollBarRender):
    VERTICAL_BARS = [" "] * 8  # a thumb's ends in whole cells: no eighth blocks
    HORIZONTAL_BARS = [" "] * 8


def embedded_sim_config(cfg: Config, port: int = 0, file_port: int = 0, control_port: int | None = None):
    """The embedded simulator's settings: loopback, any free ports unless given (the control port
    for sim-io/sim-fault: ``port + 1`` as for ``pendant sim``, any free one when ``port`` is 0)."""
    from pendant_tui.simulator.server import SimConfig
    from pendant_tui.simulator.state import default_state_dir

    if control_port is None:
        control_port = port + 1 if port else 0
    # The same per-user state as `pendant sim`: jobs and points taught on the simulator are
    # still there next time.
    return SimConfig(port=port, file_port=file_port, control_port=control_port, language=cfg.language,
                     state_dir=str(default_state_dir()))


def _type_space(field) -> None:
    if field.selection.is_empty:
        field.insert_text_at_cursor(" ")
    else:
        field.replace(" ", *field.selection)


def resolve_target(args, cfg: Config) -> tuple[str | None, int | None]:
    host = getattr(args, "host", None)
    port = getattr(args, "port", None)
    if host and host in cfg.controllers:
        c = cfg.controllers[host]
        return c.host, port or c.port
    return host, port


def resolve_file_port(args, cfg: Config) -> int | None:
    """``--file-port``, else the named controller's ``file_port``, else None (the default)."""
    port = getattr(args, "controller_file_port", None)
    host = getattr(args, "host", None)
    if port is None and host and host in cfg.controllers:
        return cfg.controllers[host].file_port
    return port


def freeze_startup_heap() -> None:
    """Keep what start-up built out of the cyclic collector's walks: the catalog, the pages,
    Textual's styles (~100k objects). Each full collection walked them all (60-160 ms here, every
    few seconds while toasts came and went): the screen froze and keys queued meanwhile.
    Run once, when the first live screen has been painted (a collection first: garbage frozen
    would never be freed; what start-up built and later drops in a cycle is the one-off cost)."""
    gc.collect()
    gc.freeze()


def run_app(args) -> int:
    """Entry point for ``pendant`` without a sub-command (args: host, port, config, language)."""
    try:
        cfg = load_config(getattr(args, "config", None))
    except ConfigError as exc:
        print(f"pendant: {exc}", file=sys.stderr)
        return 2
    if getattr(args, "language", None):
        cfg.language = args.language
    host, port = resolve_target(args, cfg)
    if port is not None and not 0 < port < 65536:
        print(f"pendant: --port {port} is not a port number", file=sys.stderr)
        return 2
    file_port = resolve_file_port(args, cfg)
    if file_port is not None and not 0 < file_port < 65536:
        print(f"pendant: --file-port {file_port} is not a port number", file=sys.stderr)
        return 2
    if getattr(args, "controller_file_port", None) is not None and host is None:
        print("pendant: --file-port is a controller's; the embedded simulator's is --sim-file-port", file=sys.stderr)
        return 2
    sim_port, sim_file_port = getattr(args, "sim_port", None), getattr(args, "sim_file_port", None)
    sim_config = None
    if sim_port is not None or sim_file_port is not None:
        if host is not None:
            print("pendant: --sim-port and --sim-file-port are for the embedded simulator; not with --host", file=sys.stderr)
            return 2
        for opt, p, top in (("--sim-port", sim_port, 65534), ("--sim-file-port", sim_file_port, 65535)):
            if p is not None and not 0 < p <= top:  # the control port is --sim-port + 1
                print(f"pendant: {opt} {p} is not a port number (1-{top})", file=sys.stderr)
                return 2
        sim_config = embedded_sim_config(cfg, port=sim_port or 0, file_port=sim_file_port or 0)
    app = PendantApp(cfg, host, port, file_port=file_port, sim_config=sim_config, own_process=True)
    app.run()
    rc = app.return_code or 0
    if rc == 129 or not _terminal_alive():
        # Hang-up: motion is stopped and the link closed (on_unmount ran), but with the terminal
        # gone Textual's input thread can spin forever and block the interpreter's exit.
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except Exception:
            pass
        os._exit(rc or 129)
    return rc


def _terminal_alive() -> bool:
    try:
        if not os.isatty(0):
            return True  # not started on a terminal (pipes, tests): nothing to detect
        p = select.poll()
        p.register(0, select.POLLHUP | select.POLLERR | select.POLLNVAL)
        return not any(ev & (select.POLLHUP | select.POLLERR | select.POLLNVAL) for _fd, ev in p.poll(0))
    except (OSError, ValueError):
        return False

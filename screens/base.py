"""Base class for pendant pages: the shell (status bar, connection banner, footer) around a body.

A page subclasses :class:`PendantPage`, yields its body from ``compose_page()`` and updates its
widgets in place in ``on_store_change(changed)``; the app calls that (coalesced, at most
``PAINT_HZ`` times a second) only for the page on top, and once with ``ALL`` when the page is
shown again. Pages read ``self.store.state`` and call ``self.store`` intents; never the client.
Polls: ``WANTS = ("positions",)`` makes the store poll those at the fast rate while the page
is shown.
"""

from __future__ import annotations

from typing import ClassVar, Iterable

from textual.app import ComposeResult
from textual.css.query import NoMatches
from textual.screen import Screen
from textual.widgets import Footer

from pendant_tui.i18n import t
from pendant_tui.widgets import ConnectionBanner, StatusBar

ALL: frozenset[str] = frozenset({"*"})


class PendantPage(Screen):
    #: Page id (also its mode name), e.g. "jog"
    PAGE_ID: ClassVar[str] = ""
    #: i18n id of the page title
    TITLE_KEY: ClassVar[str] = ""
    #: Store poll kinds shown by this page ("positions", "motor", "counters")
    WANTS: ClassVar[tuple[str, ...]] = ()

    @property
    def store(self):
        return self.app.store  # type: ignore[attr-defined]

    def compose(self) -> ComposeResult:
        yield StatusBar(id="status-bar")
        yield ConnectionBanner(id="conn-banner")
        yield from self.compose_page()
        yield Footer()

    def compose_page(self) -> Iterable:
        return ()

    def on_mount(self) -> None:
        if hasattr(self.app, "localize_bindings"):
            self.app.localize_bindings(self)
        self.sub_title = t(self.TITLE_KEY) if self.TITLE_KEY else ""

    def on_screen_resume(self) -> None:
        app = self.app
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
        bar.show_state(store.state)
        banner.show_state(store.state)
        try:
            self.on_store_change(changed)
        except NoMatches:  # the body is still being composed; the next paint catches up
            pass

    def on_store_change(self, changed: frozenset[str] | set[str]) -> None:
        """Override: update the body in place. ``"*" in changed`` means everything."""


class PlaceholderPage(PendantPage):
    """Shown for a page whose module is not there (yet)."""

    def __init__(self, page_id: str, title_key: str) -> None:
        super().__init__()
        self.PAGE_ID = page_id
        self.TITLE_KEY = title_key

    def compose_page(self):
        from textual.widgets import Static

        yield Static(t("page.unavailable"), classes="placeholder")

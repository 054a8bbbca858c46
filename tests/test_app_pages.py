"""Pages on keys (issue 9's kit): f4 Programs ... f9 Vision, Parameters and Diagnostics from the
command palette; a page whose module is not there shows a page that says so, a module that is
there is used; the footer keeps STOP and quit and as many page keys as fit. Real simulator."""

from __future__ import annotations

import sys
import time
import types

import pytest

from pendant_helpers import make_app, received, screen_text, text_with, until_live, wait_for
from pendant_tui import i18n
from pendant_tui.app import PAGES, page_class, palette_commands
from screens.base import PendantPage, PlaceholderPage

KEYED = {"programs": "f4", "positions": "f5", "io": "f6", "welding": "f7", "palletizing": "f8", "vision": "f9"}


def test_every_page_of_the_issue_has_its_key_or_a_palette_entry():
    assert {pid: PAGES[pid][3] for pid in KEYED} == KEYED
    for pid in ("parameters", "diagnostics", "editor"):
        assert PAGES[pid][3] == "", "reached from the palette, no direct key"


def test_a_page_module_that_exists_is_used_whatever_its_class_is_called(monkeypatch):
    mod = types.ModuleType("screens.welding")

    class ArcPage(PendantPage):
        PAGE_ID = "welding"

    ArcPage.__module__ = mod.__name__
    mod.ArcPage = ArcPage
    monkeypatch.setitem(sys.modules, "screens.welding", mod)
    assert page_class("welding") is ArcPage
    monkeypatch.delitem(sys.modules, "screens.welding")
    monkeypatch.setitem(sys.modules, "screens.welding", None)  # a module that is not there
    assert page_class("welding") is None


async def test_a_broken_page_module_shows_why_and_the_pendant_keeps_working(tmp_path, monkeypatch):
    """A page whose module fails on import (a bug, a missing dependency) is no reason for the
    pendant not to start: its key shows why, the palette and STOP work."""
    import importlib.abc
    import importlib.util

    from pendant_tui import app as app_module

    class Broken(importlib.abc.MetaPathFinder, importlib.abc.Loader):
        def find_spec(self, name, path=None, target=None):
            return importlib.util.spec_from_loader(name, self) if name == "screens.vision" else None

        def create_module(self, spec):
            return None

        def exec_module(self, module):
            raise AttributeError("module 'pendant_tui.i18n' has no attribute 'SOMETHING'")

    monkeypatch.delitem(sys.modules, "screens.vision", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Broken(), *sys.meta_path])
    monkeypatch.setattr(app_module, "PAGE_ERRORS", {})
    assert page_class("vision") is None and "AttributeError" in app_module.PAGE_ERRORS["vision"]
    app = make_app(tmp_path, start_page="status")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        assert any(c.names["en"] == "Open the Vision page" for c in palette_commands(app))
        await pilot.press("f9")
        await wait_for(pilot, lambda: app.current_mode == "vision", what="vision page")
        text = " ".join((await text_with(pilot, app, "could not be loaded")).split())
        assert "The Vision page could not be loaded (AttributeError: module 'pendant_tui.i18n'" in text
        t = time.time()
        await pilot.press("space")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), what="STOP")


@pytest.mark.parametrize("pid", [p for p in KEYED if page_class(p) is None])
async def test_the_key_of_a_page_not_there_yet_shows_a_page_that_says_so(tmp_path, pid):
    app = make_app(tmp_path, start_page="status")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await pilot.press(KEYED[pid])
        await wait_for(pilot, lambda: app.current_mode == pid, what=f"{pid} page")
        assert isinstance(app.screen, PlaceholderPage)
        title = i18n.t(PAGES[pid][2])
        text = await text_with(pilot, app, f"The {title} page is not available yet")
        assert f"The {title} page is not available yet" in " ".join(text.split())
        t = time.time()
        await pilot.press("space")  # STOP works there too
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), what="STOP")
        await pilot.press("f2")
        await wait_for(pilot, lambda: app.current_mode == "jog", what="back to Jog")


async def test_parameters_and_diagnostics_open_from_the_palette_in_either_language(tmp_path):
    app = make_app(tmp_path, start_page="status")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        names = {c.names["en"]: c for c in palette_commands(app)}
        zh = {c.names["zh"] for c in palette_commands(app)}
        assert "Open the Parameters page" in names and "Open the Diagnostics page" in names
        assert "打开参数页面" in zh and "打开诊断页面" in zh
        await pilot.press("ctrl+p")
        await wait_for(pilot, lambda: type(app.screen).__name__ == "CommandPalette", what="palette")
        for ch in "Open the Parameters":
            await pilot.press(ch if ch != " " else "space")
        await text_with(pilot, app, "Open the Parameters page")
        await pilot.press("enter")
        await wait_for(pilot, lambda: app.current_mode == "parameters", what="parameters page")
        if page_class("parameters") is None:
            assert "The Parameters page is not available yet" in " ".join((await text_with(pilot, app, "not available")).split())


@pytest.mark.parametrize("size,language", [((80, 24), "en"), ((80, 24), "zh"), ((160, 48), "en")])
async def test_the_footer_keeps_stop_quit_and_the_page_keys_that_fit(tmp_path, size, language):
    app = make_app(tmp_path, start_page="jog")
    try:
        async with app.run_test(size=size) as pilot:
            await until_live(pilot, app)
            if language == "zh":
                await pilot.press("ctrl+l")  # the language switch relabels the footer
                await wait_for(pilot, lambda: i18n.language() == "zh", what="Chinese")
            footer = (await text_with(pilot, app, "space/^c")).splitlines()[-1]
            stop, quit_ = i18n.t("act.stop.short"), i18n.t("act.quit.short")
            assert footer.lstrip().startswith(f"space/^c {stop}") and f"^q {quit_}" in footer
            shown = [k for k in ("f1", "f2", "f3", "f4", "f5", "f6", "f7", "f8", "f9") if f" {k} " in footer]
            assert shown == ["f1", "f2", "f3", "f4", "f5", "f6", "f7", "f8", "f9"][: len(shown)], "in order, none skipped"
            assert len(shown) >= 3
            for k in shown:  # never a key without its label
                title = i18n.t(PAGES[next(p for p, v in PAGES.items() if v[3] == k)][2])
                assert f"{k} {title}" in footer, (k, footer)
            if size[0] >= 160:
                assert len(shown) == 9, footer
    finally:
        i18n.set_language("en")


async def test_a_tables_own_key_in_the_footer_follows_the_language_switch(tmp_path):
    """The "/ filter" key is the table's (a widget's binding, localized when it mounted): a language
    switch relabels it too (it stayed in the language the pendant started in)."""
    app = make_app(tmp_path, start_page="positions")
    try:
        async with app.run_test(size=(160, 48)) as pilot:
            await until_live(pilot, app)
            footer = lambda: screen_text(app).splitlines()[-1]  # noqa: E731
            await wait_for(pilot, lambda: "/ Filter" in footer(), what="English footer")
            await pilot.press("ctrl+l")
            await wait_for(pilot, lambda: i18n.language() == "zh" and "/ 筛选" in footer(), what="Chinese footer")
            await pilot.press("ctrl+l")
            await wait_for(pilot, lambda: i18n.language() == "en" and "/ Filter" in footer(), what="English again")
    finally:
        i18n.set_language("en")

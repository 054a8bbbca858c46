"""A refusal names the key that clears it, on every page that refuses (not a bare "{key}"), and a
key of another page says which page it is on."""

from __future__ import annotations

import pytest

from pendant_helpers import hold, make_app, screen_text, until, until_live, wait_for
from pendant_tui import i18n


async def deadman_off(pilot, app):
    await pilot.press("B")  # the Jog page's deadman off
    await wait_for(pilot, lambda: app.store.state.deadman == 0, 3.0, what="deadman off")
    await pilot.pause(0.7)  # a page key's latch clears before a jog key is taken


@pytest.mark.parametrize("lang, want", [("en", "Press b on the Jog page (f2) to enable the deadman"),
                                        ("zh", "按 点动页面（f2）的 b 接通使能")])
async def test_the_editor_says_where_the_deadman_key_is(tmp_path, lang, want):
    app = make_app(tmp_path, start_page="jog")
    app.config.language = lang
    async with app.run_test(size=(160, 48)) as pilot:
        try:
            i18n.set_language(lang)
            await until_live(pilot, app)
            await deadman_off(pilot, app)
            await app.action_page("editor")
            await pilot.pause(0.3)
            if getattr(app.screen, "PAGE_ID", None) != "editor":  # the job question: no job, the jog keys still answer
                await pilot.press("escape")
            await hold(pilot, "q", 3)  # J1+ with the deadman off: refused
            assert await until(pilot, lambda: want in screen_text(app), 3.0), screen_text(app)
            assert "{key}" not in screen_text(app)
        finally:
            i18n.set_language("en")


async def test_the_jog_page_names_its_own_key(tmp_path):
    app = make_app(tmp_path, start_page="jog")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await deadman_off(pilot, app)
        await hold(pilot, "q", 3)
        assert await until(pilot, lambda: "Press b to enable the deadman" in screen_text(app), 3.0), screen_text(app)

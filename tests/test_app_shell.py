"""The shell around the pages: language switch, command palette, flash lines and toasts,
small terminals (issue 8 items 11-14). Pilot tests against the real embedded simulator."""

from __future__ import annotations

import pytest

from pendant_helpers import make_app, screen_text, text_with, until_live, wait_for
from pendant_tui import i18n


@pytest.fixture(autouse=True)
def english_after():
    yield
    i18n.set_language("en")  # the language is process-wide


async def _page(pilot, app, key: str, page: str) -> None:
    await pilot.press(key)
    await wait_for(pilot, lambda: app.current_mode == page and getattr(app.screen, "PAGE_ID", "") == page, what=page)


async def test_language_switch_relabels_pages_that_are_not_on_screen(tmp_path):
    app = make_app(tmp_path, start_page="status", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        await _page(pilot, app, "f3", "messages")
        assert "Kind: all" in await text_with(pilot, app, "Kind: all")
        await _page(pilot, app, "f2", "jog")
        await pilot.press("ctrl+l")  # Chinese, switched on Jog
        await text_with(pilot, app, "按键")
        await _page(pilot, app, "f3", "messages")  # made in English, not on screen at the switch
        text = await text_with(pilot, app, "类别：全部", "时间")
        assert "类别：全部" in text and "时间" in text and "Kind: all" not in text
        await _page(pilot, app, "f1", "status")
        await pilot.press("ctrl+l")  # back to English, switched on Status
        await text_with(pilot, app, "Servo")
        await _page(pilot, app, "f2", "jog")  # its table header was made in Chinese
        text = await text_with(pilot, app, "Keys", "Axis", "Soft limits")
        assert "Keys" in text and "Soft limits" in text and "软限位" not in text and "按键" not in text

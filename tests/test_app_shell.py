"""The shell around the pages: language switch, command palette, flash lines and toasts,
small terminals (issue 8 items 11-14). Pilot tests against the real embedded simulator."""

from __future__ import annotations

import time

import pytest

from pendant_helpers import make_app, screen_text, text_with, until_live, wait_for
from pendant_tui import i18n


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


async def _palette(pilot, app, query: str) -> None:
    await pilot.press("ctrl+p")
    await wait_for(pilot, lambda: type(app.screen).__name__ == "CommandPalette", what="palette")
    for ch in query:
        await pilot.press(ch)


async def test_palette_lists_every_pages_actions_and_opens_the_page_first(tmp_path):
    app = make_app(tmp_path, start_page="messages", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        await _palette(pilot, app, "servo ready")  # a Jog page action, asked for on Messages
        text = await text_with(pilot, app, "Jog: Servo ready")
        assert "Jog: Servo ready (does nothing when already ready or running)" in text
        await pilot.press("enter")
        await wait_for(pilot, lambda: app.current_mode == "jog", what="the Jog page opened")
        await wait_for(pilot, lambda: app.store.state.servo == 1, what="servo ready, run on the Jog page")


async def test_palette_finds_an_action_by_its_name_in_the_other_language(tmp_path):
    app = make_app(tmp_path, start_page="status", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        await _palette(pilot, app, "使能")  # Chinese for the deadman, the UI in English
        text = await text_with(pilot, app, "Jog: Deadman on")
        assert "使能接通" in text  # the name that matched is shown too
        await pilot.press("escape")
        await pilot.press("ctrl+l")
        await _palette(pilot, app, "deadman")  # and English in the Chinese UI
        text = await text_with(pilot, app, "点动：使能接通")
        assert "Deadman on" in text


def test_palette_has_every_binding_of_the_app_and_every_page(tmp_path):
    """From the bindings (data): a binding with an id is in the palette, under its page."""
    from pendant_tui.app import PAGES, PendantApp, page_class, palette_commands
    from pendant_tui.config import Config

    app = PendantApp(Config(path=tmp_path / "c.toml"), watch_terminal=False)
    cmds = palette_commands(app)
    names = [c.names["en"] for c in cmds]
    assert len(names) == len(set(names)), "two commands with one name"
    for pid, (_m, _c, title, _k) in PAGES.items():
        assert f"Open the {i18n.t_in('en', title)} page" in names
        cls = page_class(pid)
        if cls is None:  # not there yet: its placeholder has no actions
            continue
        ids = {b.id for bs in cls._merged_bindings.key_to_bindings.values() for b in bs if b.id}
        page_cmds = [n for n in names if n.startswith(i18n.t_in("en", title) + ":")]
        assert len(page_cmds) == len(ids), (pid, ids, page_cmds)
    for c in cmds:
        assert c.names["zh"] and c.names["zh"] != c.names["en"], c.names
    assert any(c.names["en"] == "Switch language (English / Chinese)" and c.key == "^l" for c in cmds)


# ---------------------------------------------------------------------- item 13
def toasts(app, titles: bool = False) -> list[str]:
    """The toasts on screen (Pilot tests need ``run_test(notifications=True)`` for them)."""
    return [(f"{w._notification.title}: " if titles else "") + w._notification.message for w in app.screen.query("Toast")]


async def test_ctrl_r_while_connected_says_so(tmp_path):
    app = make_app(tmp_path, start_page="status", preset="idle")
    async with app.run_test(size=(100, 30), notifications=True) as pilot:
        await until_live(pilot, app)
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: toasts(app), what="a toast")
        assert toasts(app) == ["Already connected to simulator: nothing to reconnect."]
        assert app.store.state.live


async def test_a_cannot_jog_flash_goes_when_it_is_no_longer_true(tmp_path):
    app = make_app(tmp_path, start_page="jog", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        await pilot.press("q")  # a jog key with the servo stopped: the 2 s flash says why
        assert "Cannot jog: servo is stopped" in await text_with(pilot, app, "Cannot jog: servo is stopped")
        await pilot.press("v")
        await wait_for(pilot, lambda: app.store.state.servo == 1, what="servo ready")
        await pilot.pause(0.1)
        assert "servo is stopped" not in screen_text(app), "the flash went with its reason"
        # v says what it did for a moment; then the line gives the reason that holds now
        text = await text_with(pilot, app, "Cannot jog: deadman is off", timeout=3.0)
        assert "Cannot jog: deadman is off" in text and "servo is stopped" not in text
        assert app.jog.starts_sent == 0


async def test_the_same_toast_again_is_one_toast_with_a_count(tmp_path):
    app = make_app(tmp_path, start_page="status", preset="idle")
    async with app.run_test(size=(100, 30), notifications=True) as pilot:
        await until_live(pilot, app)
        for _ in range(6):
            await pilot.press("x")  # reset faults: one toast each
        await wait_for(pilot, lambda: any("×6" in s for s in toasts(app, titles=True)), what="a count of 6")
        shown = toasts(app, titles=True)
        assert len(shown) == 1, shown
        assert "Fault reset sent to the controller." in shown[0]


async def test_status_while_never_connected_says_unknown_once(tmp_path):
    import socket

    from pendant_tui.app import PendantApp
    from pendant_tui.config import Config

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    cfg = Config(path=tmp_path / "c.toml")
    cfg.connection.reconnect_min = cfg.connection.reconnect_max = 3.0
    app = PendantApp(cfg, "127.0.0.1", port, start_page="status", watch_terminal=False)
    async with app.run_test(size=(100, 30)) as pilot:
        text = await text_with(pilot, app, "Not connected", "Alarms ?", "Tool/User")
        bar = "\n".join(text.splitlines()[:2])
        assert "Alarms ?" in bar and "No alarms" not in bar, bar
        assert "??" not in text, text
        assert "none" not in text.split("Tool/User")[0].split("Mode")[1], text  # job and alarm: unknown, not "none"


# ---------------------------------------------------------------------- item 14
@pytest.mark.parametrize("page", ["status", "jog", "messages"])
async def test_below_80x24_a_notice_replaces_the_page_and_stop_still_works(tmp_path, page):
    from pendant_helpers import received

    app = make_app(tmp_path, start_page=page, preset="ready")
    async with app.run_test(size=(60, 20)) as pilot:
        await until_live(pilot, app)
        text = await text_with(pilot, app, "too small", "● Connected", "space/^c STOP")
        flat = " ".join(text.split())
        assert "The terminal is too small: 60x20" in flat and "at least 80x24" in flat, text
        assert "Connected" in text.splitlines()[0]  # the status bar stays
        footer = text.splitlines()[-1]
        # STOP and quit always, then the page keys that fit, whole (f1, f2 at 60 columns; never cut)
        assert "space/^c STOP" in footer and "^q Quit" in footer and "f1 Status" in footer and "f2 Jog" in footer, footer
        assert "f3" not in footer or "f3 Messages" in footer, footer
        for cut in ("Load", "Lo ", "Soft limits", "Message"):  # no half-drawn body
            assert cut not in text.split("\n", 2)[2].rsplit("\n", 1)[0], (cut, text)
        await pilot.press("q")  # a jog key does not jog with the page hidden
        await pilot.press("x")  # nor do the page's keys
        await pilot.pause(0.3)
        assert app.jog.starts_sent == 0
        assert not received(app.trace_path, "FAULT_RESET")
        assert not list(tmp_path.glob("**/messages-*.csv"))  # x on Messages: no export either
        t0 = time.time()
        await pilot.press("space")  # STOP still works
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t0 - 1), what="a stop sent")
        await pilot.resize_terminal(80, 24)  # big enough again: the page is back
        text = await text_with(pilot, app, {"status": "Load", "jog": "Soft limits", "messages": "Message"}[page])
        assert "too small" not in text


async def test_too_small_notice_in_chinese(tmp_path):
    app = make_app(tmp_path, start_page="jog", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        await pilot.press("ctrl+l")
        await pilot.resize_terminal(70, 30)
        text = await text_with(pilot, app, "终端太小")
        assert "终端太小：70x30" in "".join(text.split())


async def test_the_status_pages_link_row_names_the_simulator_in_chinese(tmp_path):
    app = make_app(tmp_path, start_page="status", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        await pilot.press("ctrl+l")
        text = await text_with(pilot, app, "仿真器，实时")
        assert "仿真器，实时" in text and "simulator" not in text

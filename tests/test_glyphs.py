"""ASCII fallbacks for a text console or a non-UTF-8 locale (issue 8 item 15)."""

from __future__ import annotations

import pytest
from rich.cells import cell_len

from pendant_helpers import make_app, screen_text, text_with, until_live, wait_for
from pendant_tui import glyphs
from pendant_tui.config import ConfigError, from_dict


@pytest.mark.parametrize(
    "env, ok",
    [
        ({"TERM": "xterm-256color", "LANG": "en_US.UTF-8"}, True),
        ({"TERM": "tmux-256color", "LANG": "C.UTF-8"}, True),
        ({"TERM": "xterm", "LANG": "zh_CN.utf8"}, True),
        ({"TERM": "linux", "LANG": "en_US.UTF-8"}, False),  # a text console
        ({"TERM": "vt100", "LANG": "en_US.UTF-8"}, False),
        ({"TERM": "xterm", "LANG": "C"}, False),
        ({"TERM": "xterm"}, False),  # no locale: C
        ({"TERM": "xterm", "LANG": "en_US.UTF-8", "LC_ALL": "en_US.ISO-8859-1"}, False),  # LC_ALL wins
        ({"TERM": "xterm", "LANG": "C", "LC_CTYPE": "de_DE.UTF-8"}, True),
    ],
)
def test_unicode_is_used_only_where_it_can_be_shown(env, ok):
    assert glyphs.unicode_ok(env) is ok
    assert glyphs.configure("auto", env) == ("unicode" if ok else "ascii")


def test_the_switch_forces_either_column():
    assert glyphs.configure("ascii", {"TERM": "xterm-256color", "LANG": "en_US.UTF-8"}) == "ascii"
    assert glyphs.g("conn.connected") == "*"
    assert glyphs.configure("unicode", {"TERM": "linux"}) == "unicode"
    assert glyphs.g("conn.connected") == "●"
    with pytest.raises(ValueError):
        glyphs.configure("fancy")
    assert from_dict({"glyphs": "ascii"}).glyphs == "ascii"
    with pytest.raises(ConfigError, match="glyphs must be"):
        from_dict({"glyphs": "yes"})


def test_every_ascii_glyph_is_ascii_and_as_wide_as_its_unicode_one():
    for name, (uni, asc) in glyphs.GLYPHS.items():
        assert asc.isascii() and asc.isprintable(), name
        assert cell_len(asc) == cell_len(uni), name  # layouts do not move
        assert len(asc) == len(uni) or name == "search", name


def _non_ascii(text: str) -> set[str]:
    return {c for c in text if not c.isascii()}


@pytest.mark.parametrize("page", ["status", "jog", "messages"])
async def test_a_text_console_gets_only_ascii(tmp_path, monkeypatch, page):
    monkeypatch.setenv("TERM", "linux")
    monkeypatch.setenv("LANG", "en_US.UTF-8")
    app = make_app(tmp_path, start_page=page, preset="ready", glyphs="auto")
    async with app.run_test(size=(160, 48), notifications=True) as pilot:
        await until_live(pilot, app)
        sim = app.simulator
        sim.call(sim.sim.message, "error", 1234, "Collision on axis 3")  # a toast, an alarm, a log entry
        text = await text_with(pilot, app, "Collision on axis 3", "Connected")
        assert "* Connected" in text and "Collision on axis 3" in text
        assert not _non_ascii(text), _non_ascii(text)
        await pilot.press("ctrl+p")
        await wait_for(pilot, lambda: type(app.screen).__name__.endswith("Palette"), what="palette")
        for ch in "servo":
            await pilot.press(ch)
        text = await text_with(pilot, app, "Servo ready")
        assert "Servo ready" in text and not _non_ascii(text), _non_ascii(text)
        if page == "jog":  # its dialogs: go home asks first
            await pilot.press("escape")
            await pilot.press("i")
            text = await text_with(pilot, app, "home position")
            assert "home position" in text and not _non_ascii(text), _non_ascii(text)
            await pilot.press("n")  # cancel: nothing moves


async def test_a_unicode_terminal_keeps_the_symbols(tmp_path, monkeypatch):
    monkeypatch.setenv("TERM", "xterm-256color")
    monkeypatch.setenv("LANG", "en_US.UTF-8")
    app = make_app(tmp_path, start_page="jog", preset="ready", glyphs="auto")
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        text = await text_with(pilot, app, "● Connected", "─")
        assert "● Connected" in text and "─" in text and "°" in text

"""Messages page and the persistent log, against the real embedded simulator over loopback."""

from __future__ import annotations

import asyncio
import csv
import json
import re
import time

import pytest

from pendant_helpers import make_app, screen_text, until_live, wait_for
from pendant_tui.messagelog import LogEntry

T0 = 1_767_225_600.0  # 2026-01-01 00:00:00 UTC


def messages_app(tmp_path, log_path=None, **kw):
    kw.setdefault("preset", "idle")  # servo stopped: a jog is refused with a warning
    app = make_app(tmp_path, start_page="messages", **kw)
    app.config.messages.log = str(log_path or tmp_path / "messages.jsonl")
    app.config.messages.export_dir = str(tmp_path / "exports")
    return app


def table_lines(app) -> list[str]:
    """Rows of the message table as shown (time, kind, code, text)."""
    return [line for line in screen_text(app).splitlines() if re.match(r"^\s*(\d{4}-)?\d\d-\d\d \d\d:\d\d:\d\d\s", line)]


def logged(path) -> list[dict]:
    return [json.loads(x) for x in path.read_text("utf-8").splitlines() if x.strip()]


async def refusal_and_alarm(pilot, app):
    """A jog with the servo off (the controller refuses it) and an injected alarm."""
    await until_live(pilot, app)
    app.store.jog(1, 1)
    app.store.jog_stop(1)
    sim = app.simulator
    sim.call(sim.sim.fault, "alarm", "Collision on axis 3 (test)")
    await wait_for(pilot, lambda: any("Collision on axis 3" in x for x in table_lines(app))
                   and any("jog refused" in x for x in table_lines(app)), what="both messages shown")


async def test_messages_arrive_are_shown_filtered_and_logged(tmp_path):
    app = messages_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await refusal_and_alarm(pilot, app)
        rows = table_lines(app)
        alarm = next(x for x in rows if "Collision" in x)
        refusal = next(x for x in rows if "jog refused" in x)
        assert "Error" in alarm and "3001" in alarm
        assert "Warning" in refusal
        await pilot.press("2")  # errors only
        await pilot.pause(0.05)
        assert table_lines(app) and all("Error" in x for x in table_lines(app))
        assert "Kind: errors" in screen_text(app)
        await pilot.press("3")  # warnings only
        await pilot.pause(0.05)
        assert any("jog refused" in x for x in table_lines(app)) and not any("Collision" in x for x in table_lines(app))
        await pilot.press("f")  # next filter: info (nothing of that kind arrived)
        await pilot.pause(0.05)
        assert "Kind: info" in screen_text(app) and table_lines(app) == []
        await pilot.press("1")
        await pilot.pause(0.05)
        # a new message while the page is open is added in place
        app.simulator.call(app.simulator.sim.fault, "alarm", "Second alarm (test)")
        await wait_for(pilot, lambda: any("Second alarm" in x for x in table_lines(app)), what="live row")
        # the detail line under the table tells the full story of the highlighted (newest) row
        assert "ERROR_CODE 0x2B03" in screen_text(app)
    entries = logged(tmp_path / "messages.jsonl")
    by_text = {e["text"]: e for e in entries}
    assert by_text["Collision on axis 3 (test)"]["kind"] == "error" and by_text["Collision on axis 3 (test)"]["code"] == 3001
    assert any(e["kind"] == "warning" and "jog refused" in e["text"] for e in entries)
    assert "Second alarm (test)" in by_text


async def test_acknowledge_history_and_restart(tmp_path):
    log_path = tmp_path / "messages.jsonl"
    app = messages_app(tmp_path, log_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await refusal_and_alarm(pilot, app)
        await pilot.press("a")
        await wait_for(pilot, lambda: table_lines(app) == [], what="current view empty after acknowledge")
        assert "No current messages" in screen_text(app)
        await pilot.press("h")
        await wait_for(pilot, lambda: any("Collision" in x for x in table_lines(app)), what="history shows them")
        assert "HISTORY" in screen_text(app)
        # the link going away is recorded too
        await asyncio.to_thread(app.simulator.stop)
        await wait_for(pilot, lambda: any("Link to simulator lost" in x for x in table_lines(app)), timeout=8,
                       what="link loss logged")
    (tmp_path / "second").mkdir()
    again = messages_app(tmp_path / "second", log_path)  # the next day: same log file
    async with again.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, again)
        await wait_for(pilot, lambda: "CURRENT" in screen_text(again), what="page shown")
        assert not any("Collision" in x for x in table_lines(again))  # earlier session: not current
        await pilot.press("h")
        await wait_for(pilot, lambda: any("Collision on axis 3" in x for x in table_lines(again)), what="old messages in history")
        assert any("Link to simulator lost" in x for x in table_lines(again))


async def test_export_writes_what_is_shown_and_says_where(tmp_path):
    app = messages_app(tmp_path)
    async with app.run_test(size=(120, 30)) as pilot:
        await refusal_and_alarm(pilot, app)
        await pilot.press("2")  # errors only: the export follows the filter
        await pilot.press("x")
        await wait_for(pilot, lambda: list((tmp_path / "exports").glob("messages-*.csv")), what="export file")
        files = list((tmp_path / "exports").glob("messages-*.csv"))
        assert len(files) == 1
        notes = [n.message for n in app._notifications]  # the toast the operator reads
        assert any(m.startswith("Exported 1 message(s) to ") and m.endswith(files[0].name) for m in notes), notes
        rows = list(csv.DictReader(files[0].open(encoding="utf-8", newline="")))
        assert rows and all(r["kind"] == "error" for r in rows)
        assert any(r["text"] == "Collision on axis 3 (test)" and r["code"] == "3001" and r["current"] == "yes" for r in rows)


async def test_history_pages_through_the_whole_log_and_exports_all_of_it(tmp_path):
    """10,000 entries over the live file and two backups: every one is reachable on the page (a
    virtual list: one screen of rows rendered, not 10,000 widgets) and every one is exported."""
    log_path = tmp_path / "messages.jsonl"
    lines = [LogEntry(T0 + i, "info", f"old message {i}", session="s0").to_json() + "\n" for i in range(10_000)]
    log_path.with_name("messages.jsonl.2").write_text("".join(lines[:3000]), "utf-8")
    log_path.with_name("messages.jsonl.1").write_text("".join(lines[3000:6000]), "utf-8")
    log_path.write_text("".join(lines[6000:]), "utf-8")
    app = messages_app(tmp_path, log_path)
    app.config.messages.max_kib = 4096  # the files above fit: nothing rotates away during the test
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await pilot.press("h")
        await wait_for(pilot, lambda: any("old message 9999" in x for x in table_lines(app)), what="newest row")
        assert re.search(r"10\d\d\d shown", screen_text(app)), screen_text(app)  # every entry, plus this session's
        assert len(app.screen.query("#msg-list *")) == 0  # rows are lines of one widget, not widgets
        await pilot.press("home")  # the oldest entry of the oldest file
        await wait_for(pilot, lambda: table_lines(app) and "old message 0" in table_lines(app)[0], what="oldest row")
        shown = screen_text(app).splitlines()
        rule = max(i for i, x in enumerate(shown) if x.startswith("─"))  # the detail line, under the list
        assert "old message 0" in [x.strip() for x in shown[rule:]]  # follows the cursor
        await pilot.click("#msg-list", offset=(20, 3))  # a click picks the row under the pointer
        await wait_for(pilot, lambda: app.screen.query_one("#msg-list").highlighted.text == "old message 3", what="clicked row")
        await pilot.press("home", "pagedown", "pagedown", "down")
        rows = table_lines(app)
        n = len(rows)
        await wait_for(pilot, lambda: any(f"old message {2 * (n - 1) + 1}" in x for x in table_lines(app)), what="paged down")
        await pilot.press("end")
        await wait_for(pilot, lambda: table_lines(app) and not any("old message 0 " in x for x in table_lines(app)), what="back at the end")
        await pilot.press("1", "x")  # all kinds: the export is the whole log
        await wait_for(pilot, lambda: list((tmp_path / "exports").glob("*.csv")), what="export")
        await pilot.pause(0.2)
        rows = list(csv.DictReader(next((tmp_path / "exports").glob("*.csv")).open(encoding="utf-8", newline="")))
        old = [r["text"] for r in rows if r["text"].startswith("old message ")]
        assert old == [f"old message {i}" for i in range(10_000)]


async def test_page_actions_are_in_the_command_palette(tmp_path):
    app = messages_app(tmp_path)
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        await pilot.press("ctrl+p")
        await pilot.pause(0.2)
        for ch in "export":
            await pilot.press(ch)
        await wait_for(pilot, lambda: "Messages: export the shown messages to a CSV file" in screen_text(app),
                       what="export in the palette")
        await pilot.press("enter")  # runs the page's action, as the key would
        await wait_for(pilot, lambda: list((tmp_path / "exports").glob("messages-*.csv")), what="export from the palette")
        footer = screen_text(app).splitlines()[-1]
        # at 100 columns STOP, quit and the page keys (f1...) come first; Export (in the palette) is left out
        assert footer.lstrip().startswith("space/^c STOP") and "f3 Messages" in footer and "Export" not in footer
        await pilot.press("ctrl+l")  # Chinese: headers, bar and footer follow
        await wait_for(pilot, lambda: "类别" in screen_text(app) and "f3 消息" in screen_text(app).splitlines()[-1],
                       what="Chinese labels")
        await pilot.press("ctrl+l")  # back to English (the language is process-wide)


# ---------------------------------------------------------------------- snapshots
@pytest.fixture
def fixed_env(tmp_path, monkeypatch):
    """Times in UTC and the log under a fake home, so the page reads the same on every machine."""
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.delenv("XDG_DATA_HOME", raising=False)
    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    log = tmp_path / ".local" / "share" / "pendant" / "messages.jsonl"
    log.parent.mkdir(parents=True)
    earlier = [
        LogEntry(T0 - 86400 + 3600, "info", "Program MAIN finished (3 cycles)", code=None, source="INFO_CODE", robot=1, session="s0"),
        LogEntry(T0 - 86400 + 3700, "warning", "jog refused: robot 1 servo is stopped", code=2102, source="WARING_CODE", robot=1, session="s0"),
        LogEntry(T0 - 86400 + 3800, "link", "Link to 192.168.1.13:6000 lost: connection reset", source="pendant", session="s0"),
    ]
    log.write_text("".join(e.to_json() + "\n" for e in earlier), "utf-8")
    yield tmp_path
    monkeypatch.undo()
    time.tzset()


def _snap_app(tmp_path):
    app = make_app(tmp_path, start_page="messages", preset="idle")
    app.config.messages.log = ""  # the default path, under the fake home
    return app


def _settle(history: bool):
    async def run(pilot):
        app = pilot.app
        await until_live(pilot, app)
        await wait_for(pilot, lambda: len(app.store.state.soft_limits) >= 6, what="limits read")
        await pilot.pause(0.4)
        log = app.message_log
        # start-up chatter of this session (its times vary) is left out; fixed-time messages instead
        log.entries = [e for e in log.entries if e.session != log.session]
        for i, (kind, code, text) in enumerate([
            ("error", 3001, "Collision detected on axis 3: the motor current exceeded its limit"),
            ("warning", 2102, "jog refused: robot 1 servo is stopped"),
            ("info", None, "Teach box plugged in again"),
        ]):
            log.add(LogEntry(T0 + 60 * i, kind, text, code=code, source={"error": "ERROR_CODE", "warning": "WARING_CODE", "info": "INFO_CODE"}[kind], robot=1))
        if history:
            await pilot.press("h")
        else:
            app.screen.rebuild()
        app.clear_notifications()
        await pilot.pause(0.2)

    return run


def test_snapshot_80x24_current(snap_compare, fixed_env):
    assert snap_compare(_snap_app(fixed_env), terminal_size=(80, 24), run_before=_settle(False))


def test_snapshot_160x48_history(snap_compare, fixed_env):
    assert snap_compare(_snap_app(fixed_env), terminal_size=(160, 48), run_before=_settle(True))

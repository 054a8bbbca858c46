"""Status page, against the real embedded simulator over loopback."""

from __future__ import annotations

import asyncio
import re
import time

import pytest

from pendant_helpers import make_app, screen_text, until, until_live, wait_for
from pendant_tui.widgets.bars import History, frac, hbar, spark
from screens.status import cycles_text, duration_text, robot_type_text, speed_words


def status_app(tmp_path, **kw):
    kw.setdefault("preset", "idle")  # servo stopped, deadman off: the state a cell starts in
    app = make_app(tmp_path, start_page="status", **kw)
    app.config.messages.log = str(tmp_path / "messages.jsonl")
    return app


def has_row(text: str, name: str) -> bool:
    return any(name in line.split() for line in text.splitlines())


def num(cell: str) -> float:
    """A position cell's number ("3.446°", "0.000mm")."""
    return float(cell.rstrip("°m"))


def axis_row(text: str, name: str) -> list[str]:
    """The cells of one axis row of the table ("J1  0.000  X  349.000 ...")."""
    for line in text.splitlines():
        cells = line.split()
        if name in cells:  # at wide sizes the left column shares the line
            i = cells.index(name)
            return cells[i:]
    raise AssertionError(f"no row {name} on screen:\n{text}")


def test_bars_and_sparklines():
    assert hbar(0.0, 4) == "    " and hbar(1.0, 4) == "████" and hbar(0.5, 4) == "██  "
    assert hbar(1 / 32, 4) == "▏   " and hbar(2.0, 3) == "███" and hbar(0.3, 0) == ""
    assert frac(-50, 100) == 0.5 and frac(5, 0) == 0.0 and frac(None, 10) == 0.0 and frac(300, 100) == 1.0
    assert spark([0, 0, 0], 5) == "     "  # idle: blank, however many samples
    assert spark([0, 50, 100], 3, 100) == " ▄█" and spark([100] * 10, 4, 100) == "████"
    h = History(3)
    for v in ([1, 2], [3, None], [5, 6], [7, 8]):
        h.add(v)
    assert list(h.get(0)) == [3, 5, 7] and list(h.get(1)) == [0.0, 6, 8] and list(h.get(5)) == []


def test_values_in_words():
    from pendant_tui import i18n

    i18n.set_language("en")  # the language is process-wide; another test may have switched it
    assert robot_type_text(1) == "6-axis articulated (R_GENERAL_6S)"
    assert robot_type_text("R_SCARA") == "SCARA (R_SCARA)"
    assert robot_type_text(9) == "type 9"  # an unknown code stays visible
    assert robot_type_text(9, {"robottype": {"R_SCARA": True, "R_GENERAL_6S": False}}) == "SCARA (R_SCARA)"
    assert speed_words(25) == "25 %" and speed_words(101) == "inching 0.1 per press" and speed_words(None) == "?"
    assert duration_text(3725.9) == "1:02:05" and cycles_text(2, 0) == "2 (endless)" and cycles_text(2, 5) == "2 of 5"


async def test_shows_the_simulators_identity_and_state_in_words(tmp_path):
    app = status_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await wait_for(pilot, lambda: "pendant-sim 0.1" in screen_text(app) and "flange" in screen_text(app)
                       and "STALE" not in screen_text(app), what="live values painted")
        # Sections paint independently; under load the last one can land a frame later.
        await wait_for(pilot, lambda: re.search(r"Cycles\s+0 of 1", screen_text(app))
                       and re.search(r"Run time\s+0:00:00", screen_text(app)), what="cycle count and run time painted")
        # the axis table too (positions come in their own poll): every section, then each assert
        await until(pilot, lambda: has_row(screen_text(app), "J1") and axis_row(screen_text(app), "J1")[1:4] == ["0.000°", "X", "349.000mm"]
                    and re.search(r"Program\s+Stopped", screen_text(app)) and "No alarms." in screen_text(app))
        text = screen_text(app)
        assert "6-axis articulated (R_GENERAL_6S)" in text
        assert re.search(r"Mode\s+Teach", text) and re.search(r"Servo\s+Stop", text) and re.search(r"Deadman\s+Off", text)
        assert re.search(r"Program\s+Stopped", text) and re.search(r"Frame\s+Joint", text)
        assert re.search(r"Speed\s+10 %", text) and "0 flange/0 base" in text
        assert re.search(r"Cycles\s+0 of 1", text) and re.search(r"Run time\s+0:00:00", text)
        assert "No alarms." in text and "STALE" not in text
        assert axis_row(text, "J1")[1:4] == ["0.000°", "X", "349.000mm"]  # each value with its unit


async def test_positions_torque_and_speed_follow_a_jog(tmp_path):
    app = status_app(tmp_path)
    async with app.run_test(size=(160, 48)) as pilot:
        await until_live(pilot, app)
        store = app.store
        store.set_servo_ready()
        await wait_for(pilot, lambda: store.state.servo == 1, what="servo ready")
        store.set_deadman(True)
        await wait_for(pilot, lambda: store.state.servo == 3, what="servo running")
        # holding the arm against gravity shows as torque and load on J2
        await wait_for(pilot, lambda: float(axis_row(screen_text(app), "J2")[6]) > 10.0, what="J2 holding torque")
        before = axis_row(screen_text(app), "J1")
        saw_speed = False
        start = time.monotonic()
        # What the jog engine does while a key is held; hold longer (up to 4 s) on a loaded machine.
        while time.monotonic() - start < (1.2 if saw_speed else 4.0):
            store.jog(1, 1)
            await pilot.pause(0.1)
            saw_speed = saw_speed or float(axis_row(screen_text(app), "J1")[4]) > 0.0
        store.jog_stop(1)
        await wait_for(pilot, lambda: num(axis_row(screen_text(app), "J1")[1]) > num(before[1]) + 0.5, what="J1 moved")
        after = axis_row(screen_text(app), "J1")
        assert after[3] != before[3]  # the Cartesian X of a J1 rotation changes too
        assert saw_speed, "motor speed never showed while jogging"
        # the load history column drew something for J2 (a non-blank sparkline)
        assert re.search(r"[▁▂▃▄▅▆▇█]", " ".join(axis_row(screen_text(app), "J2")[10:]))


async def test_alarm_appears_and_values_go_stale_when_the_link_drops(tmp_path):
    app = status_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        sim = app.simulator
        sim.call(sim.sim.fault, "alarm", "Collision on axis 3 (test)")
        await wait_for(pilot, lambda: "Collision on axis 3 (test)" in screen_text(app), what="alarm shown")
        await wait_for(pilot, lambda: "Press x to reset faults" in screen_text(app)
                       and re.search(r"Alarm\s+1 active", screen_text(app)), what="alarm indicator and hint painted")
        text = screen_text(app)
        assert re.search(r"Alarm\s+1 active", text) and "Error 3001" in text
        assert "Press x to reset faults" in text
        sim.call(sim.sim.fault, "servo-error")
        await wait_for(pilot, lambda: re.search(r"Servo\s+Error", screen_text(app)), what="servo error shown")
        await pilot.press("x")  # reset from this page: the controller leaves the error state
        await wait_for(pilot, lambda: app.store.state.servo == 0 and "No alarms." in screen_text(app), what="reset")
        await until(pilot, lambda: re.search(r"Servo\s+Stop", screen_text(app)))  # its own section
        assert re.search(r"Servo\s+Stop", screen_text(app))
        await asyncio.to_thread(sim.stop)  # the controller goes away: connection refused from now on
        await wait_for(pilot, lambda: "STALE" in screen_text(app), timeout=8, what="stale marker")
        await wait_for(pilot, lambda: "LOST" in screen_text(app), timeout=8, what="link lost")
        await until(pilot, lambda: re.search(r"Servo\s+Stop\?", screen_text(app)) and re.search(r"Mode\s+Teach\?", screen_text(app)))
        text = screen_text(app)
        assert re.search(r"Servo\s+Stop\?", text) and re.search(r"Mode\s+Teach\?", text)  # last known, marked
        assert axis_row(text, "J1")[1] == "0.000°"  # still shown (dimmed), under the STALE title


T0 = 1_767_225_600.0  # 2026-01-01 00:00:00 UTC


@pytest.fixture
def utc(monkeypatch):
    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    yield
    monkeypatch.undo()
    time.tzset()


async def _settle(pilot):
    from pendant_tui.messagelog import LogEntry

    app = pilot.app
    await until_live(pilot, app)
    await wait_for(pilot, lambda: len(app.store.state.soft_limits) >= 6 and app.store.state.motor_speed is not None,
                   what="limits and telemetry read")
    await pilot.pause(0.4)
    log = app.message_log  # start-up chatter (times vary) replaced by fixed-time messages
    log.entries = [e for e in log.entries if e.session != log.session]
    log.add(LogEntry(T0, "warning", "jog refused: robot 1 servo is stopped", code=2102, source="WARING_CODE", robot=1))
    log.add(LogEntry(T0 + 61, "link", "Link to simulator restored", source="pendant"))
    app.screen.store_changed({"messages"})
    app.clear_notifications()
    await pilot.pause(0.2)


@pytest.fixture
def fixed_sim_ports(monkeypatch):
    """The embedded simulator's ports are free ones, different every run: snapshots show fixed
    numbers in their place (test_app_docs checks the real ones on screen)."""
    from pendant_tui.app import PendantApp

    monkeypatch.setattr(PendantApp, "sim_ports", property(lambda self: {"port": 6000, "file_port": 5000, "control_port": 6001}))


@pytest.mark.parametrize("size", [(80, 24), (160, 48)], ids=["80x24", "160x48"])
def test_snapshot(snap_compare, tmp_path, utc, size, fixed_sim_ports):
    assert snap_compare(status_app(tmp_path), terminal_size=size, run_before=_settle)


async def test_a_deferred_repaint_is_never_lost(monkeypatch):
    """A change inside the repaint interval is painted when the interval ends, whatever the timing.

    Forced timing: the deferred repaint is due 1 ns after it is scheduled, so it is already overdue
    when the loop first looks at it (what a GIL switch or a busy loop does). Textual's one-shot timer
    skips a tick that is overdue before its first check: the value (a Cartesian column at start-up,
    with an idle robot that never changes it again) stayed "?" for good."""
    import screens.status as status_mod
    from textual.app import App

    class SectionApp(App):
        def compose(self):
            yield status_mod.Section(id="sec")

    real = time.monotonic
    clock = {"now": None}

    class FakeTime:
        @staticmethod
        def monotonic():
            return real() if clock["now"] is None else clock["now"]

    app = SectionApp()
    async with app.run_test() as pilot:
        sec = app.query_one(status_mod.Section)
        monkeypatch.setattr(status_mod, "time", FakeTime)
        assert sec.show("joints only", lambda: "J1 0.000 X ?", min_interval=0.1)
        # the Cartesian answer: 1 ns before the interval ends
        clock["now"] = sec._last + 0.1 - 1e-9
        assert not sec.show("with cart", lambda: "J1 0.000 X 349.000", min_interval=0.1)
        clock["now"] = None
        await until(pilot, lambda: sec.signature == "with cart", timeout=1.0)
        assert sec.signature == "with cart" and "349.000" in str(sec.render())
        # and with no timing trick at all: a burst of changes ends on the last one
        for i in range(20):
            sec.show(("burst", i), lambda i=i: f"value {i}", min_interval=0.05)
            await asyncio.sleep(0.004)
        await until(pilot, lambda: sec.signature == ("burst", 19), timeout=1.0)
        assert sec.signature == ("burst", 19) and "value 19" in str(sec.render())


def test_snapshot_chinese_80x24(snap_compare, tmp_path, utc, fixed_sim_ports):
    from pendant_tui import i18n

    app = status_app(tmp_path)
    app.config.language = "zh"
    i18n.set_language("zh")
    try:
        app.localize_bindings(app)
        assert snap_compare(app, terminal_size=(80, 24), run_before=_settle)
    finally:
        i18n.set_language("en")


@pytest.mark.parametrize("size", [(80, 24), (200, 50)], ids=["80x24", "200x50"])
async def test_chinese_axis_rows_keep_positions_and_motor_bars_on_one_line(tmp_path, size):
    """Each axis row: its positions and its own motor bars on the same line, in Chinese too ("直角"
    once wrapped onto its own line: J1 showed J2's torque, J6 had no bars)."""
    from pendant_tui import i18n

    app = status_app(tmp_path, preset="ready")
    app.config.language = "zh"
    i18n.set_language("zh")
    try:
        async with app.run_test(size=size) as pilot:
            await until_live(pilot, app)
            app.store.set_deadman(True)  # servo running: J2, J3 and J5 hold against gravity
            await wait_for(pilot, lambda: app.store.state.servo == 3 and app.store.state.torque is not None
                           and app.store.state.torque[1] > 10, what="holding torque")
            app.screen.query_one("#status-body").scroll_end(animate=False)  # the table is below the fold at 80x24
            torque = app.store.state.torque

            def rows_ok():
                text = screen_text(app)
                return all(has_row(text, f"J{i}") for i in range(1, 7)) and all(
                    len(axis_row(text, f"J{i}")) >= 10 and axis_row(text, f"J{i}")[6] == f"{torque[i - 1]:.1f}" for i in range(1, 7))

            await until(pilot, rows_ok)
            text = screen_text(app)
            head = next(line for line in text.splitlines() if "直角" in line)
            assert "关节" in head and "扭矩" in head, f"the header is one line: {head!r}"
            for i in range(1, 7):
                cells = axis_row(text, f"J{i}")
                assert len(cells) >= 10, f"J{i} has no motor bars on its line: {cells}"
                assert cells[6] == f"{torque[i - 1]:.1f}", f"J{i} shows torque {cells[6]}, its own is {torque[i - 1]:.1f}"
    finally:
        i18n.set_language("en")

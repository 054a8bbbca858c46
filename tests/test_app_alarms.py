"""Controller messages become notifications by severity and are kept in the store; alarms reset."""

from __future__ import annotations

from pendant_helpers import make_app, screen_text, text_with, until_live, wait_for


def notes(app):
    return list(app._notifications)


async def test_servo_error_alarm_notified_and_reset_through_the_ui(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        sim = app.simulator
        sim.call(sim.sim.fault, "servo-error")
        await wait_for(pilot, lambda: app.store.state.servo == 2 and app.store.state.alarms, 3.0, what="alarm")
        await pilot.pause(0.1)
        msg = app.store.messages[-1]
        assert msg.severity == "error" and msg.code == 2001 and "servo error" in msg.text
        assert msg.source == "ERROR_CODE"
        errs = [n for n in notes(app) if n.severity == "error"]
        assert errs and "servo error" in errs[-1].message and "2001" in errs[-1].title
        text = await text_with(pilot, app, "Servo ERROR", "1 alarm(s)", "Cannot jog: servo error.")
        assert "Servo ERROR" in text and "1 alarm(s)" in text
        assert "Cannot jog: servo error. Press x to reset faults." in text
        await pilot.press("x")
        await wait_for(pilot, lambda: app.store.state.servo == 0, 3.0, what="fault reset")
        text = await text_with(pilot, app, "No alarms", "Servo STOP")
        assert "No alarms" in text and "Servo STOP" in text


async def test_warning_and_info_messages(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        sim = app.simulator
        sim.call(sim.sim.message, "warning", 3001, "oil low (simulated)", "油位低（模拟）")
        sim.call(sim.sim.message, "info", 4001, "cycle done", "循环完成")
        await wait_for(pilot, lambda: len(app.store.messages) >= 2, 3.0, what="messages")
        sev = {m.code: m.severity for m in app.store.messages}
        assert sev[3001] == "warning" and sev[4001] == "info"
        by_sev = {n.severity for n in notes(app)}
        assert {"warning", "information"} <= by_sev
        assert not app.store.state.alarms  # warnings are not alarms


async def test_go_home_asks_first_and_space_stops_it(tmp_path):
    import time as _time

    from pendant_helpers import received
    from pendant_tui.widgets.confirm import Confirm

    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        sim = app.simulator
        sim.call(lambda: sim.sim.robot(1).joints.__setitem__(0, 60.0))  # away from home
        await pilot.press("i")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        assert "home position" in screen_text(app)
        await pilot.press("enter")  # Enter no longer confirms a go-home: only y does, like every confirmation
        await pilot.pause(0.2)
        assert not received(app.trace_path, "GO_HOME")
        await pilot.press("i")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await pilot.press("y")
        await wait_for(pilot, lambda: app.store.state.run_status == 2, 3.0, what="homing")
        logged = [e.text for e in app.message_log.entries if e.source == "pendant"]
        assert logged[-2:] == ["Cancelled: move robot 1 home", "Confirmed: move robot 1 home"], logged
        t = _time.time()
        await pilot.press("space")
        await wait_for(pilot, lambda: app.store.state.run_status == 0, 3.0, what="stopped")
        assert received(app.trace_path, "JOG_OPERATION_STOP", since=t)
        j1 = sim.call(lambda: sim.sim.robot(1).joints[0])
        assert 0.0 < j1 < 60.0  # stopped on the way, not at home
        await pilot.pause(0.3)
        assert sim.call(lambda: sim.sim.robot(1).joints[0]) == j1

"""Bring-up through the UI against the real embedded simulator (loopback TCP)."""

from __future__ import annotations

from pendant_helpers import make_app, screen_text, text_with, until_live, wait_for


async def test_idle_to_servo_running_through_the_ui(tmp_path):
    from pendant_tui.widgets.confirm import Confirm

    app = make_app(tmp_path, start_page="status", preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        assert app.store.state.target == "simulator"
        await pilot.press("f2")  # direct page key
        await wait_for(pilot, lambda: app.current_mode == "jog", what="jog page")
        text = await text_with(pilot, app, "Servo STOP", "Deadman OFF", "Mode TEACH", "Cannot jog: servo is stopped.")
        assert "Servo STOP" in text and "Deadman OFF" in text and "Mode TEACH" in text
        assert "Cannot jog: servo is stopped. Press v for servo ready." in text
        # Mode switch (teach -> run -> teach) through the page keys: leaving teach asks first.
        await pilot.press("n")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await pilot.press("y")
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
        text = await text_with(pilot, app, "Mode RUN", "not in teach mode")
        assert "Mode RUN" in text
        assert "not in teach mode" in text
        await pilot.press("m")
        await wait_for(pilot, lambda: app.store.state.mode == 0, what="teach mode")
        await pilot.press("v")
        await wait_for(pilot, lambda: app.store.state.servo == 1, what="servo ready")
        assert "deadman is off. Press b" in await text_with(pilot, app, "deadman is off. Press b")
        await pilot.press("b")
        await wait_for(pilot, lambda: app.store.state.servo == 3, what="servo running")
        text = await text_with(pilot, app, "Servo RUNNING", "Deadman ON", "Ready to jog")
        assert "Servo RUNNING" in text and "Deadman ON" in text
        assert "Ready to jog" in text
        # The simulator agrees.
        sim = app.simulator
        assert sim.call(lambda: sim.sim.robot(1).servo) == 3
        assert sim.call(lambda: sim.sim.deadman) == 1


async def test_status_bar_at_80_columns_has_every_item(tmp_path):
    app = make_app(tmp_path, start_page="jog", preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await pilot.pause(0.1)
        top = "\n".join(screen_text(app).splitlines()[:2])
        for word in ("Connected", "simulator", "Robot 1/1", "Mode TEACH", "Servo STOP", "Deadman OFF", "Program Stopped", "Speed 10%", "Frame JOINT", "Tool 0", "User 0", "No alarms"):
            assert word in top, word


async def test_unreachable_controller_shows_banner_and_retries(tmp_path):
    import socket

    from pendant_tui.app import PendantApp
    from pendant_tui.config import Config

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens here now
    cfg = Config(path=tmp_path / "c.toml")
    cfg.connection.reconnect_min = 3.0  # long enough to read the banner
    cfg.connection.reconnect_max = 3.0
    app = PendantApp(cfg, "127.0.0.1", port, start_page="jog", watch_terminal=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: app.store is not None and app.store.state.conn.value == "lost", what="lost")
        text = await text_with(pilot, app, "Not connected", "connection refused", "(stale)", "Cannot jog: not connected")
        assert "Not connected" in text and "connection refused" in text
        assert "press ctrl+r to retry now" in text.replace("\n", " ")
        assert "(stale)" in text
        assert "Cannot jog: not connected" in text
        await pilot.press("q")
        await pilot.press("q")
        assert app.jog.starts_sent == 0
        # Manual retry: a new attempt at once, not after the countdown.
        first_retry = app.store.state.retry_at
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: app.store.state.retry_at not in (None, first_retry), 2.0, what="a new attempt")

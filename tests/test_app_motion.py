"""Motion safety through the UI (issue 7): a stopping key only stops, a silent controller, the
bring-up keys, leaving teach mode, key-repeat calibration, what a go-home shows.

Real embedded simulator over loopback; its frame trace shows what reached its socket and when.
"""

from __future__ import annotations

import asyncio
import time

import pytest
from textual import events

from pendant_helpers import LOADED_JOG, bring_up, hold, hold_until_moving, make_app, received, screen_text, text_with, until_live, wait_for
from pendant_tui.jog import JogState


def sim_call(app, fn, *args):
    return app.simulator.call(fn, *args)


async def start_jog(pilot, app, key="q", presses=8):
    await bring_up(pilot, app)
    t = time.time()
    await hold_until_moving(pilot, key, presses)
    assert app.jog.state is JogState.MOVING
    assert received(app.trace_path, "JOG_OPERATION_MOVE", since=t)


# -- item 1: a key pressed during a jog stops it and does nothing else ---------------------------------


@pytest.mark.parametrize(
    "key, word",
    [
        ("c", "COORD_MODE_SET"),
        ("plus", "SPEED_SET"),
        ("minus", "SPEED_SET"),
        ("v", "SERVO_STATUS_SET"),
        ("V", "SERVO_STATUS_SET"),
        ("m", "OPERATION_MODE_SET"),
        ("b", "DEADMAN_STATUS_SET"),
        ("B", "DEADMAN_STATUS_SET"),
        ("x", "FAULT_RESET"),
    ],
)
async def test_a_key_that_stops_a_jog_only_stops(tmp_path, key, word):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        coord = app.store.state.coord
        t = time.time()
        await pilot.press(key)
        await wait_for(pilot, lambda: app.jog.state is JogState.LATCHED, 2.0, what="stopped and latched")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), 2.0, what="0x2902")
        await pilot.pause(0.3)
        assert not received(app.trace_path, word, since=t), f"{key} did its own action too"
        assert app.store.state.coord == coord
        assert app.screen.PAGE_ID == "jog"  # no modal either
        # Its action needs a fresh press once the latch has cleared.
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 4.0, what="latch cleared")
        if key == "c":
            await pilot.press("c")
            await wait_for(pilot, lambda: received(app.trace_path, word, since=t), 2.0, what="the fresh press acts")


@pytest.mark.parametrize("key", ["i", "n", "M", "k"])
async def test_a_modal_key_during_a_jog_opens_nothing(tmp_path, key):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        await pilot.press(key)
        await wait_for(pilot, lambda: app.jog.state is JogState.LATCHED, 2.0, what="stopped and latched")
        await pilot.pause(0.2)
        assert app.screen.PAGE_ID == "jog", f"{key} opened {type(app.screen).__name__}"


# -- item 2: a silent controller ---------------------------------------------------------------------


async def test_silent_controller_stops_the_jog_and_marks_values_stale(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app, presses=6)
        sim = app.simulator
        sim_call(app, sim.sim.fault, "silence", 4.5)  # under the 6 s heartbeat timeout: the link stays up
        t_silent = time.time()
        # keep holding the key, as the operator does
        deadline = time.monotonic() + 1.2
        while time.monotonic() < deadline and app.jog.state is not JogState.LATCHED:
            await pilot.press("q")
        assert app.jog.state is JogState.LATCHED
        assert app.jog.latch_reason == "no answer"
        assert app.store.state.stale and not app.store.state.live
        stopped_after = time.time() - t_silent
        # 3 poll periods at 10 Hz (0.3 s) plus a check; far less than the 6 s heartbeat timeout
        assert stopped_after < 1.2, stopped_after
        moves = received(app.trace_path, "JOG_OPERATION_MOVE", since=t_silent)
        assert len(moves) <= 12, f"{len(moves)} more 0x2901 after the controller went silent"
        text = await text_with(pilot, app, "no answer from the controller for")
        assert "Jog stopped: no answer from the controller for " in text
        assert "(stale)" in text and "MOVING" not in text
        # The key keeps repeating: nothing is sent while latched.
        t_after = time.time()
        await hold(pilot, "q", 4)
        assert not received(app.trace_path, "JOG_OPERATION_MOVE", since=t_after)
        # The status page says so too (not "live").
        await app.action_page("status")
        text = await text_with(pilot, app, "no answer for")
        assert "simulator, live" not in text
        # When the controller answers again, values are live again (the link never dropped).
        await wait_for(pilot, lambda: app.store.state.live and app.store.state.silent_since is None, 8.0, what="live again")


async def test_idle_page_marks_silence_stale_without_a_jog(tmp_path):
    app = make_app(tmp_path, preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await pilot.pause(0.3)
        sim_call(app, app.simulator.sim.fault, "silence", 2.0)
        t0 = time.monotonic()
        await wait_for(pilot, lambda: app.store.state.stale, 2.0, what="stale")
        assert time.monotonic() - t0 < 1.0
        assert app.store.state.conn.value == "connected"  # the link itself is still up
        text = await text_with(pilot, app, "Cannot jog: no answer from the controller")
        assert "Cannot jog: no answer from the controller for" in text


# -- item 5: bring-up keys do what their label says -----------------------------------------------------


async def test_servo_ready_key_after_hang_up_keeps_the_servo_ready(tmp_path):
    app = make_app(tmp_path, preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        sim = app.simulator.sim
        sim_call(app, sim.set_servo, 1, 1)  # as after a hang-up: ready, deadman released
        await wait_for(pilot, lambda: app.store.state.servo == 1, what="servo ready")
        t = time.time()
        await pilot.press("v")
        assert "Servo is already ready. Press b for deadman on." in await text_with(pilot, app, "Servo is already ready")
        await pilot.pause(0.3)
        assert app.store.state.servo == 1
        assert not received(app.trace_path, "SERVO_STATUS_SET", since=t)
        await pilot.press("b")
        await wait_for(pilot, lambda: app.store.state.servo == 3, what="servo running")
        # b again: the deadman stays on; V and B are the off keys.
        await pilot.press("b")
        assert "Deadman is already on." in await text_with(pilot, app, "Deadman is already on.")
        assert app.store.state.deadman == 1
        await pilot.press("B")
        await wait_for(pilot, lambda: app.store.state.deadman == 0, what="deadman off")
        await pilot.press("V")
        await wait_for(pilot, lambda: app.store.state.servo == 0, what="servo off")


async def test_m_v_b_typed_at_once_ends_running_from_run_mode(tmp_path):
    app = make_app(tmp_path, preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        sim_call(app, app.simulator.sim.set_mode, 2)
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
        await pilot.press("m", "v", "b")  # faster than the controller's answers
        await wait_for(pilot, lambda: app.store.state.servo == 3, 3.0, what="servo running")
        assert app.store.state.mode == 0 and app.store.state.deadman == 1


async def test_deadman_key_says_what_is_missing(tmp_path):
    app = make_app(tmp_path, preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        t = time.time()
        await pilot.press("b")  # servo stopped
        text = await text_with(pilot, app, "Deadman on needs servo ready. Press v")
        assert "Deadman on needs servo ready. Press v for servo ready first." in text
        assert not received(app.trace_path, "DEADMAN_STATUS_SET", since=t)


# -- item 6: leaving teach mode confirms, naming the mode -----------------------------------------------


async def test_leaving_teach_mode_asks_and_names_the_mode(tmp_path):
    from pendant_tui.widgets.confirm import Confirm

    app = make_app(tmp_path, preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        t = time.time()
        await pilot.press("m")  # teach already: nothing to do, and it says so
        assert "Already in teach mode." in await text_with(pilot, app, "Already in teach mode.")
        await pilot.press("n")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        text = await text_with(pilot, app, "to RUN mode?")
        assert "Switch from TEACH to RUN mode?" in text
        await pilot.press("z")  # anything else cancels
        await wait_for(pilot, lambda: not isinstance(app.screen, Confirm), what="cancelled")
        await pilot.pause(0.3)
        assert not received(app.trace_path, "OPERATION_MODE_SET", since=t)
        assert app.store.state.mode == 0
        await pilot.press("M")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        assert "to REMOTE mode?" in await text_with(pilot, app, "to REMOTE mode?")
        await pilot.press("y")
        await wait_for(pilot, lambda: app.store.state.mode == 1, what="remote mode")


async def test_a_held_key_never_confirms_the_mode_change(tmp_path):
    from pendant_tui.widgets.confirm import Confirm

    def key(name: str, at: float) -> None:  # a key event read by the terminal at ``at``
        ev = events.Key(name, name)
        ev.time = at
        app.post_message(ev)

    app = make_app(tmp_path, preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        t = time.time()
        # n held: its auto-repeats (after the initial delay, then every 30 ms) reach the modal it opened.
        t0 = time.monotonic()
        key("n", t0)
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await asyncio.sleep(max(0.0, t0 + 0.5 - time.monotonic()))  # no event from the future
        for i in range(4):
            key("n", t0 + 0.5 + 0.03 * i)
        await pilot.pause(0.2)
        assert isinstance(app.screen, Confirm), "the opening key's auto-repeat answered"
        app.pop_screen()
        await pilot.pause(app.jog.timing.initial_window + 0.1)
        # y (a jog key) held while the modal opens (from the palette): its repeats are no answer.
        t1 = time.monotonic()
        key("y", t1)
        await pilot.pause(0.05)
        app.screen.action_leave_teach(2)
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await asyncio.sleep(max(0.0, t1 + 0.5 - time.monotonic()))
        for i in range(4):
            key("y", t1 + 0.5 + 0.03 * i)
        await pilot.pause(0.2)
        assert isinstance(app.screen, Confirm)
        assert not received(app.trace_path, "OPERATION_MODE_SET", since=t)
        await pilot.pause(app.jog.timing.initial_window + 0.1)  # let go, then press y afresh
        await pilot.press("y")
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")


# -- item 4: calibration with long initial delays, slow and fast repeat ------------------------------


async def _calibrate(pilot, app, delay: float, rate: float, seconds: float = 1.2):
    from screens.jog import CalibrationScreen

    await pilot.press("k")
    await wait_for(pilot, lambda: isinstance(app.screen, CalibrationScreen), what="calibration")
    cal = app.screen
    t0 = time.monotonic()
    ev = events.Key("x", "x")
    ev.time = t0
    app.post_message(ev)
    # The first repeat comes only after the terminal's initial delay (real time: the screen's
    # release timer runs meanwhile); the repeats' own times are the terminal's.
    await asyncio.sleep(delay)
    n = int(seconds * rate)
    for i in range(n):
        ev = events.Key("x", "x")
        ev.time = t0 + delay + i / rate
        app.post_message(ev)
    await wait_for(pilot, lambda: cal._finished, 5.0, what="calibration finished")
    return cal


@pytest.mark.parametrize("delay, rate", [(1.0, 10), (1.0, 60), (0.66, 25)])
async def test_calibration_with_long_initial_delay(tmp_path, delay, rate):
    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        cal = await _calibrate(pilot, app, delay, rate)
        assert cal.result is not None, screen_text(app)
        measured_delay, interval = cal.result
        assert measured_delay == pytest.approx(delay, abs=1e-6)
        assert interval == pytest.approx(1 / rate, rel=1e-6)
        assert app.jog.timing.initial_window > delay
        assert "Saved to" in screen_text(app)
        await pilot.press("enter")
        await wait_for(pilot, lambda: app.screen.PAGE_ID == "jog", what="back on the jog page")
        # And jogging works at that terminal's timing: press, initial delay, repeats.
        await pilot.pause(app.jog.timing.quiet + 0.1)
        t = time.time()
        now = time.monotonic()
        ev = events.Key("q", "q")
        ev.time = now
        app.post_message(ev)
        await asyncio.sleep(delay)
        for i in range(int(0.5 * rate)):
            ev = events.Key("q", "q")
            ev.time = time.monotonic()
            app.post_message(ev)
            await asyncio.sleep(1 / rate)
            if app.jog.state is JogState.MOVING:
                break
        assert app.jog.state is JogState.MOVING, app.jog.state
        assert received(app.trace_path, "JOG_OPERATION_MOVE", since=t) or await wait_for(
            pilot, lambda: received(app.trace_path, "JOG_OPERATION_MOVE", since=t), 1.0, what="0x2901"
        )


# -- item 7: a go-home is not a program run ------------------------------------------------------------


async def test_go_home_shows_moving_home_not_the_last_program(tmp_path):
    from pendant_tui.widgets.confirm import Confirm

    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        sim = app.simulator.sim

        def displace():
            sim.robot(1).joints[0] = 40.0
            sim.robot(1).joints[1] = -20.0

        sim_call(app, displace)
        await pilot.pause(0.3)
        await pilot.press("i")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await pilot.press("y")
        await wait_for(pilot, lambda: app.store.state.run_status == 2, 3.0, what="the move runs")
        text = await text_with(pilot, app, "Moving home", "MOVING HOME")
        top = "\n".join(text.splitlines()[:2])
        assert "Program Moving home" in top and "Running" not in top
        assert "MOVING HOME" in text
        assert app.store.jog_block_reason() == "why.moving_home"
        await wait_for(pilot, lambda: app.store.state.run_status == 0, 15.0, what="arrived")
        text = await text_with(pilot, app, "Program Stopped")
        assert "Moving home" not in text and "MOVING HOME" not in text
        assert app.store.state.direct_move is None


async def test_frozen_positions_while_the_motors_turn_stop_the_jog(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app, presses=6)
        await wait_for(pilot, lambda: app.store.state.motor_speed and any(abs(v) > 1 for v in app.store.state.motor_speed), 2.0, what="motor speed seen")
        marks = []
        app.store.subscribe(lambda changed: marks.append((app.store.state.frozen_since, app.store.state.stale)) if "frozen_since" in changed else None)
        sim_call(app, app.simulator.sim.fault, "freeze", 3.0)
        t0 = time.time()
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline and app.jog.state is not JogState.LATCHED:
            await pilot.press("q")
        assert app.jog.state is JogState.LATCHED
        assert app.jog.latch_reason == "positions frozen"
        assert time.time() - t0 < 1.5
        assert marks and marks[0][0] is not None and marks[0][1], "marked stale while frozen"
        text = await text_with(pilot, app, "positions stopped changing")
        flat = " ".join(text.split())  # the why line wraps at 80 columns
        assert "Jog stopped: the positions stopped changing while the controller says the axis moves." in flat
        # At rest (the watchdog stopped the axis), unchanged positions are right: live again.
        await wait_for(pilot, lambda: app.store.state.live and app.store.state.frozen_since is None, 8.0, what="live again")


async def test_no_false_frozen_on_go_home_start_and_arrival(tmp_path):
    from pendant_tui.widgets.confirm import Confirm

    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        sim = app.simulator.sim
        sim_call(app, lambda: sim.robot(1).joints.__setitem__(0, 25.0))
        seen = []
        app.store.subscribe(lambda changed: seen.append(app.store.state.frozen_since) if "frozen_since" in changed else None)
        await pilot.press("i")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await pilot.press("y")
        await wait_for(pilot, lambda: app.store.state.run_status == 2, 3.0, what="the move runs")
        await wait_for(pilot, lambda: app.store.state.run_status == 0, 15.0, what="arrived")
        await pilot.pause(1.0)
        assert seen == [] and app.store.state.live


async def test_a_stall_of_the_pendants_own_loop_is_not_a_silent_controller(tmp_path):
    """A loaded machine can stop the pendant's loop for a moment while the controller answers on
    time: the answers wait unread in the socket. That is no silence of the controller (it latched
    jogs as "no answer" in the CI runs)."""
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        await hold_until_moving(pilot, "q", 8)
        asyncio.get_running_loop().call_soon(time.sleep, 0.45)  # the loop blocks; the simulator answers
        await hold(pilot, "q", 10)
        assert app.jog.latch_reason != "no answer"
        assert app.jog.state is JogState.MOVING, (app.jog.state, app.jog.latch_reason)
        assert app.store.state.silent_since is None

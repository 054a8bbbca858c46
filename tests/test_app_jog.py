"""Jogging through the UI against the real embedded simulator: held keys, release, every stop trigger.

Key repeats are simulated with ``pilot.press`` (about 50 ms apart: a 20 Hz terminal repeat); the
simulator's frame trace shows what reached its socket and when.
"""

from __future__ import annotations

import os
import signal
import time

import pytest
from textual import events

from pendant_helpers import LOADED_JOG, LoopStalls, bring_up, hold, hold_until_moving, make_app, received, screen_text, until_live, wait_for
from pendant_tui.jog import JogState


def joints(app):
    sim = app.simulator
    return sim.call(lambda: list(sim.sim.robot(1).joints))


async def start_jog(pilot, app, key="q", presses=8):
    await bring_up(pilot, app)
    j0 = joints(app)
    t_press = time.time()
    await hold_until_moving(pilot, key, presses)
    assert app.jog.state is JogState.MOVING
    assert received(app.trace_path, "JOG_OPERATION_MOVE", since=t_press)
    return j0


async def assert_stopped_and_latched(pilot, app, reason, since, key="q"):
    await wait_for(pilot, lambda: app.jog.state is not JogState.MOVING, 2.0, what="the trigger handled")
    assert app.jog.state is JogState.LATCHED, app.jog.state
    assert app.jog.latch_reason == reason
    await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=since), 2.0, what="0x2902 at the simulator")
    await wait_for(pilot, lambda: not app.simulator.call(lambda: app.simulator.sim.motion.is_moving()), 2.0, what="simulator stopped")
    # The key keeps repeating: latched, nothing starts again.
    t_after = time.time()
    await hold(pilot, key, 3)
    assert app.jog.state is JogState.LATCHED
    assert not received(app.trace_path, "JOG_OPERATION_MOVE", since=t_after)


async def test_held_key_moves_axis_and_release_stops_within_repeat_timeout(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        # Nothing is sent (or read) while a loop is stalled: the timing checks allow for that.
        stalls = LoopStalls().watch().watch(app.simulator.loop)
        keys_at: list[float] = []  # when the engine got each key event (a release is a gap in these)
        key_event = app.jog.key_event
        app.jog.key_event = lambda *a, **k: (keys_at.append(time.time()), key_event(*a, **k))[1]
        j0 = await start_jog(pilot, app, "q", presses=12)
        text = screen_text(app)
        assert "MOVING J1 +" in text and "moving +" in text
        last_key = time.time()
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 2.0, what="release detected")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=last_key), 2.0, what="0x2902")
        stop = received(app.trace_path, "JOG_OPERATION_STOP", since=last_key)[0]
        assert stop["payload"] == {"axis": 1}
        # Released = no repeat within repeat_timeout; the stop reaches the socket right after that.
        assert stop["t"] - last_key < app.jog.timing.repeat_timeout + 0.2 + stalls.during(last_key, stop["t"])
        moves = [r["t"] for r in received(app.trace_path, "JOG_OPERATION_MOVE")]
        stops = [r["t"] for r in received(app.trace_path, "JOG_OPERATION_STOP")]
        stalls.stop()
        assert len(moves) >= 3, "the start is re-sent while the key is held"
        # The keepalive: no gap over 200 ms between two 0x2901 of one jog. Under load Pilot's
        # presses can come further apart than the release timeout (each waits for the process to
        # go idle, up to 1 s); the engine then rightly sees a release, sends 0x2902 and starts
        # again on the next repeats. The gap across that stop is no keepalive gap.
        late = [
            (round(b - a, 3), round(stalls.during(a, b), 3))
            for a, b in zip(moves, moves[1:])
            if b - a > 0.2 + stalls.during(a, b) and not any(a <= s <= b for s in stops)
        ]
        assert not late, f"0x2901 re-sent at least every 200 ms (gap, loops stalled): {late}"
        # ...and a stop before the last key is only ever such a release: keys further apart than
        # the release timeout just before it.
        timeout = app.jog.timing.repeat_timeout
        for s in [s for s in stops if keys_at[0] < s < last_key]:
            before = [k for k in keys_at if k < s]
            assert before and s - before[-1] >= timeout - 0.02, f"0x2902 at {s - keys_at[0]:.3f} s while the key was held"
        await pilot.pause(0.2)
        j1 = joints(app)
        assert j1[0] > j0[0] + 0.1 and j1[1:] == j0[1:]
        await pilot.pause(0.3)
        assert joints(app) == j1  # really stopped
        await wait_for(pilot, lambda: f"{j1[0]:.3f}" in screen_text(app), 2.0, what="new position painted")


async def test_minus_key_moves_the_other_way(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        j0 = await start_jog(pilot, app, "s", presses=8)  # axis 2 minus
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 2.0)
        await pilot.pause(0.1)
        assert joints(app)[1] < j0[1]


async def test_single_press_does_not_move(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        t0 = time.time()
        await pilot.press("q")
        await pilot.pause(0.8)
        assert not received(app.trace_path, "JOG_OPERATION_MOVE", since=t0)
        assert app.jog.state is JogState.IDLE


async def test_inching_one_step_per_press(tmp_path):
    app = make_app(tmp_path, repeat_timeout=0.6, stale=1.0)  # a slow Pilot repeat is still the same hold
    async with app.run_test(size=(80, 24)) as pilot:
        await bring_up(pilot, app)
        for _ in range(4):  # 10% -> 5 -> 2 -> 1 -> inch 0.1
            await pilot.press("minus")
        await wait_for(pilot, lambda: app.store.state.speed == 101, what="inching 0.1")
        await pilot.pause(0.35)
        assert "inch 0.1" in screen_text(app)
        t0 = time.time()
        await hold(pilot, "q", 8)  # a held key is still one press: one step
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 2.0)
        assert len(received(app.trace_path, "JOG_OPERATION_MOVE", since=t0)) == 1
        await pilot.pause(0.3)
        j = joints(app)
        await pilot.press("q")  # a second press: a second step
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 2.0)
        assert len(received(app.trace_path, "JOG_OPERATION_MOVE", since=t0)) == 2
        await pilot.pause(0.3)
        assert joints(app)[0] == pytest.approx(j[0] + 0.1, abs=1e-6)


async def test_not_permitted_says_why_and_sends_nothing(tmp_path):
    app = make_app(tmp_path, preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        t0 = time.time()
        await hold(pilot, "q", 6)
        assert not received(app.trace_path, "JOG_OPERATION_MOVE", since=t0)
        await wait_for(pilot, lambda: "Cannot jog: servo is stopped. Press v for servo ready." in screen_text(app), 2.0, what="why not")


async def test_stop_key_space(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        await pilot.press("space")
        await assert_stopped_and_latched(pilot, app, "stop key", t)


async def test_stop_on_another_jog_key(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        await pilot.press("w")
        await assert_stopped_and_latched(pilot, app, "another key", t, key="w")


async def test_stop_on_a_non_jog_key(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        await pilot.press("z")  # bound to nothing
        await assert_stopped_and_latched(pilot, app, "another key", t)


async def test_stop_on_focus_loss(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        app.post_message(events.AppBlur())
        await pilot.pause(0.05)
        await assert_stopped_and_latched(pilot, app, "focus lost", t)


async def test_stop_on_resize(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        await pilot.resize_terminal(100, 30)
        await pilot.pause(0.05)
        await assert_stopped_and_latched(pilot, app, "resize", t)


async def test_stop_on_page_change(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        # f1 is a key (it stops as "another key" first); switching pages must stop on its own too.
        await app.action_page("status")
        await pilot.pause(0.05)
        # (Building the status page may take longer than the latch's quiet time: check the stop.)
        assert app.jog.last_stop_reason == "screen change"
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), 2.0)


async def test_stop_on_modal(tmp_path):
    from screens.jog import CalibrationScreen

    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        app.push_screen(CalibrationScreen())
        await pilot.pause(0.05)
        assert app.jog.last_stop_reason == "screen change"
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), 2.0)


async def test_stop_on_stale_key_event(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        ev = events.Key("q", "q")
        ev.time = time.monotonic() - app.jog.timing.stale - 0.5  # read long ago: the event loop was stalled
        app.post_message(ev)
        await pilot.pause(0.05)
        await assert_stopped_and_latched(pilot, app, "stale key event", t)


async def test_stop_on_burst_of_key_events(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        now = time.monotonic()
        for i in range(4):  # four repeats read within 2 ms: buffered input delivered at once
            ev = events.Key("q", "q")
            ev.time = now + i * 0.0005
            app.post_message(ev)
        await pilot.pause(0.05)
        await assert_stopped_and_latched(pilot, app, "burst of key events", t)


async def test_stop_on_disconnect(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        app.simulator.call(app.simulator.sim.fault, "drop")
        await wait_for(pilot, lambda: app.jog.state is JogState.LATCHED, 3.0, what="latched on disconnect")
        assert app.jog.latch_reason == "disconnected"


async def test_quit_stops_motion_first(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        t = time.time()
        await pilot.press("ctrl+q")
        await pilot.pause(0.1)
    stops = received(app.trace_path, "JOG_OPERATION_STOP", since=t)
    assert stops, "0x2902 sent before exit"
    assert not app.is_running


async def test_sighup_stops_motion_and_exits(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await start_jog(pilot, app)
        assert app._sighup_installed  # otherwise the signal would kill the test process
        t = time.time()
        os.kill(os.getpid(), signal.SIGHUP)
        await wait_for(pilot, lambda: app.return_code is not None, 3.0, what="exit after the hang-up")
    assert received(app.trace_path, "JOG_OPERATION_STOP", since=t)
    assert app.return_code == 129

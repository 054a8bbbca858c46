"""A held motion that is not a jog, through the app's one hold-to-run engine, against the real
embedded simulator: a page that holds "go to GP0001" on G (0x3003 GO_POSITION is hold-to-run in
the simulator: docs/points-and-frames.md) moves while G auto-repeats and stops on release and on
the engine's stop triggers, as a jog does."""

from __future__ import annotations

import time

from textual import events

from pendant_helpers import LOADED_JOG, bring_up, hold, hold_until_moving, make_app, received, wait_for
from pendant_tui.jog import HoldMotion, JogState
from protocol.instructions import Instruction
from protocol.models import RobotInstruction
from screens.base import PendantPage

TARGET = [25.0, -10.0, 15.0, 0.0, 30.0, 0.0]


class GoToPage(PendantPage):
    """The smallest page with held motion: G holds a go-to of GP0001."""

    PAGE_ID = "goto-test"

    def hold_motion(self, event: events.Key) -> HoldMotion | None:
        if event.key != "G":
            return None
        store = self.store
        payload = RobotInstruction(robot=1, cmd=Instruction.move("MOVJ", "GP0001", 10))

        def refusal() -> str | None:
            # While it goes there the controller reports run status 2: that is this motion.
            reason = store.jog_block_reason()
            return None if reason == "why.program_running" and self.app.jog.moving else reason

        return HoldMotion("go to GP0001", lambda: store._queue("GO_POSITION", payload), lambda: store.jog_stop(),
                          blocked=refusal(), check=refusal)


def joints(app):
    sim = app.simulator
    return sim.call(lambda: list(sim.sim.robot(1).joints))


def moving(app) -> bool:
    sim = app.simulator
    return sim.call(lambda: sim.sim.motion.is_moving(1))


async def open_goto_page(pilot, app):
    from pendant_tui.simulator.vars import vars_store

    await bring_up(pilot, app)
    sim = app.simulator
    sim.call(lambda: vars_store(sim.sim).set_point(1, "GP0001", 0, TARGET, "hold test"))
    app.push_screen(GoToPage())
    await wait_for(pilot, lambda: isinstance(app.screen, GoToPage), what="go-to page")
    await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 3.0, what="page-change latch cleared")


async def test_held_g_goes_to_the_point_and_release_stops_it(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await open_goto_page(pilot, app)
        j0 = joints(app)
        t0 = time.time()
        await hold_until_moving(pilot, "G", 10)
        assert app.jog.state is JogState.MOVING and app.jog.motion_name == "go to GP0001", (app.jog.latch_reason, app.store.jog_block_reason())
        assert len(received(app.trace_path, "GO_POSITION", since=t0)) >= 2, "sent and re-sent while held"
        await wait_for(pilot, lambda: moving(app), 2.0, what="the robot moves")
        last_key = time.time()
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 2.0, what="release detected")
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=last_key), 2.0, what="0x2902")
        await wait_for(pilot, lambda: not moving(app), 2.0, what="the robot stopped")
        j1 = joints(app)
        assert j1 != j0 and j1 != TARGET, "moved part of the way (a 10 % go-to takes seconds), then stopped"
        t1 = time.time()
        await pilot.pause(0.5)
        assert not received(app.trace_path, "GO_POSITION", since=t1), "nothing is re-sent after the release"
        assert joints(app) == j1


async def test_another_key_stops_a_held_go_to_and_only_stops(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await open_goto_page(pilot, app)
        await hold_until_moving(pilot, "G", 8)
        assert app.jog.state is JogState.MOVING
        t = time.time()
        await pilot.press("f3")  # a page key: it stops the go-to and does not change the page
        assert app.jog.state is JogState.LATCHED and app.jog.latch_reason == "another key"
        assert isinstance(app.screen, GoToPage)
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), 2.0, what="0x2902")
        await wait_for(pilot, lambda: not moving(app), 2.0, what="the robot stopped")
        entries = [e.text for e in app.message_log.entries]
        assert any("go to GP0001 stopped" in e for e in entries), entries


async def test_focus_loss_stops_a_held_go_to(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)
    async with app.run_test(size=(80, 24)) as pilot:
        await open_goto_page(pilot, app)
        await hold_until_moving(pilot, "G", 8)
        assert app.jog.state is JogState.MOVING
        t = time.time()
        app.post_message(events.AppBlur())
        await wait_for(pilot, lambda: app.jog.state is JogState.LATCHED, 2.0, what="stopped")
        assert app.jog.latch_reason == "focus lost"
        await wait_for(pilot, lambda: received(app.trace_path, "JOG_OPERATION_STOP", since=t), 2.0, what="0x2902")
        await wait_for(pilot, lambda: not moving(app), 2.0, what="the robot stopped")

"""What a running job waits for, named, on the Status, Programs and Program editor pages, and the
IO link key (I) that opens the IO page on that port; an alarm naming a port gets the port's name
and value. Against the real simulator: its runner blocks on WAIT; inputs are driven through its
control port (the way `pendant sim-io` does)."""

from __future__ import annotations

import asyncio
import dataclasses
import re
import time

from editor_helpers import editor_app, job_file, open_editor
from pendant_helpers import received, screen_text, until_live, wait_for
from pendant_tui.domains.io import PortRef, alarm_ports, instruction_port
from pendant_tui.simulator import control
from protocol.instructions import Instruction

WAITING = "waiting for DIN 5 «gripper closed» = ON (now OFF"
JOB = job_file("Q1", ["WAIT IN#(5)=ON T=0.0", "DOUT OT#(2) ON"])


def wait_app(tmp_path, start_page: str):
    app = editor_app(tmp_path, {"Q1.JBR": JOB, "Q2.JBR": job_file("Q2", ["TIMER T=0.6"])}, start_page=start_page)
    app.sim_config = dataclasses.replace(app.sim_config, control_port=0)  # the input control
    return app


def sim_call(app, fn, *args):
    return asyncio.to_thread(app.simulator.call, fn, *args)


async def drive(app, kind: str, port: int, value) -> None:
    """Set an input from outside, through the simulator's control port (as `pendant sim-io`)."""
    answer = await control.request("127.0.0.1", app.simulator.sim.control_port, {"op": kind, "port": port, "value": value})
    assert answer["ok"], answer


async def name_din(app, port: int, name: str) -> None:
    sim = app.simulator.sim

    def name_it():  # named on the controller: it pushes the table
        names = list(sim.io_functions.names("din"))
        names[port - 1] = name
        sim.io_functions.set_names("din", names)
        sim.push("DIN_ANNOTATION_NAME_RESPOND", {"name": sim.io_functions.names("din")})

    await sim_call(app, name_it)


async def start_job(app, name: str = "Q1", line: int | None = None) -> None:
    from pendant_tui.simulator import runner

    def run_it():
        s = app.simulator.sim
        s.mode = 2
        s.robots[1].servo = 1
        runner.start(s, 1, name, line)

    await sim_call(app, run_it)


async def test_a_job_waiting_on_a_named_din_is_shown_linked_and_goes_on_when_it_comes(tmp_path):
    app = wait_app(tmp_path, "programs")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await name_din(app, 5, "gripper closed")
        await wait_for(pilot, lambda: app.store.io.name("din", 5) == "gripper closed", what="name pushed")
        idle_from = time.time()
        await pilot.pause(0.3)  # more than one period of the wait watch
        await start_job(app, "Q2")  # a job with no WAIT line never waits
        await wait_for(pilot, lambda: app.store.state.run_status == 2, what="Q2 runs")
        await wait_for(pilot, lambda: app.store.state.run_status == 0, what="Q2 ended")
        # no job, or one with no WAIT line (its listing read once): the wait watch sends nothing
        # (and the IO page, not shown, nothing either)
        assert not received(app.trace_path, "INSTRUCTION_SHOW_INQUIRE", since=idle_from)
        assert not received(app.trace_path, "GPIO_DIN_INQUIRE", since=idle_from)

        await start_job(app)
        await wait_for(pilot, lambda: WAITING in screen_text(app), what="the wait on the Programs page")
        assert "▶ line 2: " + WAITING in screen_text(app)
        await pilot.press("f1")
        await wait_for(pilot, lambda: WAITING in screen_text(app), what="the wait on the Status page")
        assert "Line 2: " + WAITING in screen_text(app)

        await pilot.press("I")  # the IO link: the IO page on DIN 5
        await wait_for(pilot, lambda: getattr(app.screen, "PAGE_ID", "") == "io", what="IO page")
        page = app.screen
        assert (page.kind, page.port["din"]) == ("din", 5)
        await wait_for(pilot, lambda: "DIN 5 gripper closed" in str(page.query_one("#io-detail").render()), what="detail names it")

        await pilot.press("f4")
        await wait_for(pilot, lambda: WAITING in screen_text(app), what="the wait, Programs again")
        await drive(app, "din", 5, 1)
        await wait_for(pilot, lambda: "waiting for" not in screen_text(app), what="the wait text gone")
        await wait_for(pilot, lambda: app.simulator.sim.io.dout[1] == 1, what="the job went on (DOUT 2 on)")
        await wait_for(pilot, lambda: app.store.state.run_status == 0, what="the job ended")
        assert app.store.io.job_wait() is None


async def test_the_editor_detail_of_the_waiting_line_names_the_port_in_chinese(tmp_path):
    from pendant_tui import i18n

    app = wait_app(tmp_path, "jog")
    async with app.run_test(size=(160, 48)) as pilot:
        await name_din(app, 5, "夹爪闭合")
        page = await open_editor(pilot, app, "Q1")
        await pilot.press("ctrl+l")  # Chinese
        await wait_for(pilot, lambda: i18n.language() == "zh", what="Chinese")
        # from its WAIT line (the editor's o from the cursor): no line has finished, no 0x3501 has
        # named the job yet; the wait watch asks 0x3503
        await start_job(app, "Q1", 2)
        detail = lambda: str(page.query_one("#ed-detail").render())  # noqa: E731
        await wait_for(pilot, lambda: "等待 DIN 5「夹爪闭合」 = 开（当前 关" in detail(), what="the wait in the detail")
        assert "I：IO 页面" in detail()
        await pilot.press("I")
        await wait_for(pilot, lambda: getattr(app.screen, "PAGE_ID", "") == "io", what="IO page")
        assert (app.screen.kind, app.screen.port["din"]) == ("din", 5)
        await pilot.press("f1")  # wide: the Status page's wait line spans both columns, the link key in full
        await wait_for(pilot, lambda: re.search(r"第 2 行：等待 DIN 5「夹爪闭合」 = 开（当前 关，已等 [\d.]+ 秒）  I：IO 页面",
                                                screen_text(app)), what="the whole wait line, wide, in Chinese")
        await drive(app, "din", 5, 1)
        await wait_for(pilot, lambda: app.store.state.run_status == 0, what="the job ended")
        assert "等待" not in screen_text(app)


async def test_an_io_quick_stop_alarm_names_the_port_and_links_to_it(tmp_path):
    app = wait_app(tmp_path, "status")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await name_din(app, 3, "light curtain")
        sim = app.simulator.sim
        await sim_call(app, sim.io_functions.set_safety, {"robot": 1, "quickStop": {"enable": 1, "port1": 3, "value1": 1}})
        await pilot.press("I")  # nothing names a port yet: says so, stays
        await pilot.pause(0.1)
        assert app.screen.PAGE_ID == "status"
        await drive(app, "din", 3, 1)
        await wait_for(pilot, lambda: "[DIN 3 «light curtain» now ON]" in screen_text(app), what="the alarm names the port")
        await sim_call(app, sim.io.din.__setitem__, 2, 0)  # changed with no push: only the page's poll sees it
        await wait_for(pilot, lambda: "[DIN 3 «light curtain» now OFF]" in screen_text(app), what="the value follows")
        assert received(app.trace_path, "GPIO_DIN_INQUIRE")  # the Status page's "io_alarm" poll
        await pilot.press("I")
        await wait_for(pilot, lambda: getattr(app.screen, "PAGE_ID", "") == "io", what="IO page")
        assert (app.screen.kind, app.screen.port["din"]) == ("din", 3)


def test_which_port_a_line_or_an_alarm_refers_to():
    wait = instruction_port(Instruction.from_listing("WAIT IN#(5)=OFF T=2.5"))
    assert wait == PortRef("din", 5, wait=True, want=0.0, timeout=2.5)
    assert instruction_port(Instruction.from_listing("DOUT OT#(2) ON")) == PortRef("dout", 2)
    assert instruction_port(Instruction.from_listing("TIMER T=1.0")) is None
    assert alarm_ports("IO quick stop: DIN 3 = 1: robot 1 stopped, servo error") == [PortRef("din", 3)]
    assert alarm_ports("IO急停：数字输入3=1，机器人1已停止") == [PortRef("din", 3)]
    assert alarm_ports("Q1 line 2: DIN port 17 does not exist (1..16); DOUT 4, DIN 3") == [
        PortRef("din", 17), PortRef("dout", 4), PortRef("din", 3)]
    assert alarm_ports("Collision on axis 3") == []

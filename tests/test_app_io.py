"""The IO page (f6) against the real simulator: live inputs, forcing outputs (and the confirmation
outside teach mode), absent ports, names across a reconnect, bad input refused in the forms, a
write the controller did not take, nothing polled while the page is hidden."""

from __future__ import annotations

import asyncio
import sys
import time

from pendant_helpers import make_app, received, screen_text, text_with, until_live, wait_for
from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig
from pendant_tui.store import Conn
from pendant_tui.widgets.confirm import Confirm
from pendant_tui.widgets.form import ParamForm


def io_app(tmp_path, **kw):
    app = make_app(tmp_path, start_page="io", **kw)
    app.sim_config.control_port = 0  # `pendant sim-io` reaches it
    app.sim_config.state_dir = str(tmp_path / "sim-state")  # names persist across a simulator restart
    return app


def sim_call(app, fn, *args):
    return asyncio.to_thread(app.simulator.call, fn, *args)


async def until_io(pilot, app):
    await until_live(pilot, app)
    await wait_for(pilot, lambda: all(not app.store.io.stale(k) for k in ("din", "dout", "ain", "aout")), what="IO read")
    await pilot.pause(0.1)


def column(app, kind: str) -> list[str]:
    """The text of one kind's column on screen (the grid's lines cut at the separators)."""
    i = ("din", "dout", "ain", "aout").index(kind)
    out = []
    for line in app.screen.query_one("#io-grid").lines:
        cells = [text for text, _style in line if text != "│"]
        out.append(cells[i] if i < len(cells) else "")
    return out


def row_of(app, kind: str, port: int) -> str:
    return next((c for c in column(app, kind) if c[:3].strip() == str(port)), "")


async def goto(pilot, app, where: str):
    await pilot.press("g")
    for ch in where:
        await pilot.press("space" if ch == " " else ch)
    await pilot.press("enter")
    await pilot.pause(0.05)


async def type_text(pilot, text: str):
    for ch in text:
        await pilot.press("space" if ch == " " else ch)


async def test_input_changed_with_sim_io_is_painted(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_io(pilot, app)
        assert "OFF" in row_of(app, "din", 3)
        port = app.simulator.sim.control_port
        proc = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "pendant_tui.cli", "sim-io", f"127.0.0.1:{port}", "din", "3", "on",
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
        out, err = await proc.communicate()
        assert proc.returncode == 0, err.decode()
        done = time.monotonic()
        await wait_for(pilot, lambda: "ON" in row_of(app, "din", 3), 3.0, what="DIN 3 painted ON")
        # Painted within a poll period or two (0.2 s) on a loaded test machine; bench_io measures p99.
        assert time.monotonic() - done < 1.5
        assert "●" in row_of(app, "din", 3) and "OFF" in row_of(app, "din", 4)


async def test_poll_runs_only_while_shown(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_io(pilot, app)
        t0 = time.time()
        await pilot.pause(1.0)
        shown = len(received(app.trace_path, "GPIO_DIN_INQUIRE", since=t0))
        assert shown >= 4  # >= 5 Hz while shown (some slack for a loaded machine)
        await pilot.press("f1")
        await pilot.pause(0.4)  # a poll in flight may still land
        t1 = time.time()
        await pilot.pause(1.0)
        assert received(app.trace_path, "GPIO_DIN_INQUIRE", since=t1) == []
        await pilot.press("f6")
        t2 = time.time()
        await pilot.pause(0.6)
        assert received(app.trace_path, "GPIO_DIN_INQUIRE", since=t2)


async def test_toggle_dout_reaches_the_simulator(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_io(pilot, app)
        await goto(pilot, app, "dout 5")
        assert app.screen.kind == "dout" and app.screen.port["dout"] == 5
        await pilot.press("enter")
        await wait_for(pilot, lambda: app.simulator.sim.io.dout[4] == 1, what="DOUT 5 on in the simulator")
        await wait_for(pilot, lambda: "ON" in row_of(app, "dout", 5) and not app.store.io.state.io_writes, what="confirmed")
        sent = received(app.trace_path, "GPIO_DOUT_SET")
        assert [r.get("payload") for r in sent] == [{"port": 5, "status": 1}]
        await pilot.press("0")
        await wait_for(pilot, lambda: app.simulator.sim.io.dout[4] == 0, what="DOUT 5 off")
        await wait_for(pilot, lambda: "OFF" in row_of(app, "dout", 5), what="OFF painted")


async def test_forcing_in_run_mode_asks_naming_port_and_name(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(100, 30)) as pilot:
        await until_io(pilot, app)
        sim = app.simulator.sim

        def name_it():  # named on the controller (another pendant): the controller pushes the table
            sim.io_functions.set_names("dout", ["", "", "", "", "gripper close"])
            sim.push("DOUT_ANNOTATION_NAME_RESPOND", {"name": sim.io_functions.names("dout")})

        await sim_call(app, name_it)
        await wait_for(pilot, lambda: app.store.io.name("dout", 5) == "gripper close", what="name pushed")
        await sim_call(app, app.simulator.sim.set_mode, 2)
        await wait_for(pilot, lambda: app.store.state.mode == 2, what="run mode")
        await goto(pilot, app, "dout 5")
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        assert app.screen.question == "DOUT 5 gripper close: set ON in run mode?"
        await pilot.press("n")  # anything but y cancels
        await wait_for(pilot, lambda: not isinstance(app.screen, Confirm), what="closed")
        await pilot.pause(0.3)
        assert app.simulator.sim.io.dout[4] == 0 and received(app.trace_path, "GPIO_DOUT_SET") == []
        assert "not changed (cancelled)" in screen_text(app)
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation again")
        await pilot.press("y")
        await wait_for(pilot, lambda: app.simulator.sim.io.dout[4] == 1, what="DOUT 5 on after y")


async def test_absent_ports_and_ports_outside_the_board(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_io(pilot, app)
        # 16/16/4/4: the AIN array is padded with -1 (no such port): shown absent, never OFF or 0 V
        assert "0.00 V" in row_of(app, "ain", 4)
        assert "--" in row_of(app, "ain", 5) and "V" not in row_of(app, "ain", 5)
        assert app.screen.query_one("#io-grid").lines[0][4][0].startswith("AIN 4")
        await goto(pilot, app, "ain 5")
        text = screen_text(app)
        assert "No such port: AIN 5 does not exist (this controller has AIN 1..4)" in text
        assert app.screen.query_one("#io-input").has_class("-open")  # the typed text is kept
        await pilot.press("escape")
        await goto(pilot, app, "dout 17")
        assert "DOUT 17 does not exist" in screen_text(app)
        await pilot.press("escape")
        await goto(pilot, app, "x5")
        assert "'x5' is not a port" in screen_text(app)


async def test_names_edited_and_shown_after_a_reconnect(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(160, 48)) as pilot:  # wide: whole names
        await until_io(pilot, app)
        await goto(pilot, app, "din 3")
        await pilot.press("e")
        await wait_for(pilot, lambda: app.screen.query(ParamForm), what="name form")
        await pilot.press("enter")  # edit the name row
        await type_text(pilot, "part present")
        await pilot.press("enter", "ctrl+s")
        sim = app.simulator.sim
        await wait_for(pilot, lambda: sim.io_functions.names("din")[2] == "part present", what="name set")
        await wait_for(pilot, lambda: app.store.io.name("din", 3) == "part present", what="name read back")
        await pilot.press("escape")
        await wait_for(pilot, lambda: "part present" in row_of(app, "din", 3), what="name shown")

        port, old = app.port, app.simulator
        app.simulator = None
        await asyncio.to_thread(old.stop)
        await wait_for(pilot, lambda: app.store.state.conn is Conn.LOST, 3.0, what="link lost")
        await wait_for(pilot, lambda: "STALE" in app.screen.query_one("#io-grid").lines[0][0][0], what="stale shown")
        new = EmbeddedSimulator(SimConfig(port=port, file_port=0, control_port=None, preset="ready",
                                          state_dir=str(tmp_path / "sim-state"), trace=str(tmp_path / "t2.jsonl")))
        await asyncio.to_thread(new.start)
        app.simulator = new
        app.store.io.state.io_names.clear()  # what is shown now can only come from the new link
        await until_io(pilot, app)
        await wait_for(pilot, lambda: "part present" in row_of(app, "din", 3), 5.0, what="name after reconnect")


async def test_bad_input_refused_in_the_form(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_io(pilot, app)
        await goto(pilot, app, "din 2")
        await pilot.press("e", "enter")
        await type_text(pilot, "x" * 17)
        await pilot.press("enter", "ctrl+s")
        await text_with(pilot, app, "names are at most 16 characters")
        assert received(app.trace_path, "DIN_ANNOTATION_NAME_SET") == []
        await pilot.press("escape")
        await pilot.press("escape")
        await wait_for(pilot, lambda: not app.screen.query(ParamForm), what="form closed")

        await goto(pilot, app, "aout 1")
        await pilot.press("enter")  # the AOUT form, range-checked with its unit
        await wait_for(pilot, lambda: app.screen.query(ParamForm), what="AOUT form")
        assert "Voltage" in screen_text(app) and "0..10" in screen_text(app) and "V" in screen_text(app)
        await pilot.press("enter")
        await type_text(pilot, "12")
        await pilot.press("enter", "ctrl+s")
        await pilot.pause(0.3)
        assert received(app.trace_path, "ANALOG_OUT_SET") == []
        form = app.screen.query_one(ParamForm)
        assert "value" in form.errors
        await pilot.press("enter", "end", *["backspace"] * 4)
        await type_text(pilot, "2.5")
        await pilot.press("enter", "ctrl+s")
        await wait_for(pilot, lambda: app.simulator.sim.io.aout[0] == 2.5, what="AOUT 1 = 2.5 V")
        await wait_for(pilot, lambda: not form.edits and form.pending is None, what="confirmed in the form")
        await pilot.press("escape")
        await wait_for(pilot, lambda: "2.50 V" in row_of(app, "aout", 1), what="2.50 V shown")


async def test_a_write_the_controller_did_not_take_is_shown(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(100, 30)) as pilot:
        await until_io(pilot, app)
        # DOUT 6 is the controller's 'running' lamp: it refuses a pendant write to it.
        await sim_call(app, app.simulator.sim.io_functions.set_status_outputs, {"startUp": 6})
        await goto(pilot, app, "dout 6")
        before = row_of(app, "dout", 6)
        want_on = "OFF" in before
        await pilot.press("enter")
        await wait_for(pilot, lambda: app.store.io.state.io_writes.get(("dout", 6)) is not None
                       and app.store.io.state.io_writes[("dout", 6)].taken is False, what="judged not taken")
        await text_with(pilot, app, "NOT TAKEN")
        assert "✖" in row_of(app, "dout", 6)
        assert want_on == (app.store.io.state.io_writes[("dout", 6)].want == 1.0)


async def test_io_function_and_port_settings_in_forms(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(100, 40)) as pilot:
        await until_io(pilot, app)
        sim = app.simulator.sim
        await pilot.press("f")  # status-indication outputs and safety monitoring
        await wait_for(pilot, lambda: len(app.screen.query(ParamForm)) == 3, what="function forms")
        top = app.screen.query(ParamForm)[0]
        assert top.current.get("startUp") == 0
        await pilot.press("enter")  # the first row: Controller up
        await type_text(pilot, "9")
        await pilot.press("enter", "ctrl+s")
        await wait_for(pilot, lambda: sim.io_functions.status_outputs().get("startUp") == 9, what="startUp DOUT 9")
        await wait_for(pilot, lambda: not top.edits and top.pending is None, what="read back")
        await wait_for(pilot, lambda: app.store.io.value("dout", 9) == 1, what="the controller drives DOUT 9")
        await pilot.press("escape")
        await wait_for(pilot, lambda: not app.screen.query(ParamForm), what="closed")

        await goto(pilot, app, "dout 4")
        await pilot.press("p")  # DOUT 4: IO reset on stop (three tables) and its triggered message
        await wait_for(pilot, lambda: len(app.screen.query(ParamForm)) == 4, what="port forms")
        reset1 = app.screen.query(ParamForm)[0]
        await pilot.press("right")  # Reset this DOUT: 0 -> 1 (a 0/1 row steps)
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: (sim.io_functions.reset_table(1, 1).get("enable") or [0] * 4)[3:4] == [1],
                       what="reset table 1 enables DOUT 4")
        await wait_for(pilot, lambda: not reset1.edits and reset1.pending is None, what="read back")
        assert received(app.trace_path, "IO_CONTROL_IORESET_SET")[-1]["payload"]["type"] == 1


async def test_forcing_while_a_job_runs_asks_naming_the_job(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(100, 30)) as pilot:
        await until_io(pilot, app)
        sim = app.simulator.sim

        def job_runs():  # the controller reports job Q1 running (as while a program runs)
            sim.io_functions.set_names("dout", ["", "", "", "", "gripper close"])
            sim.push("DOUT_ANNOTATION_NAME_RESPOND", {"name": sim.io_functions.names("dout")})
            sim.push("INSTRUCTION_COMPLETION", {"robot": 1, "jobname": "Q1", "line": 3})
            sim.set_run_status(1, 2)

        await sim_call(app, job_runs)
        await wait_for(pilot, lambda: app.store.state.run_status == 2 and app.store.state.job == "Q1", what="job runs")
        await goto(pilot, app, "dout 5")
        await pilot.press("1")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        assert app.screen.question == "DOUT 5 gripper close: set ON while job Q1 runs?"
        await pilot.press("y")
        await wait_for(pilot, lambda: sim.io.dout[4] == 1, what="DOUT 5 on")


async def test_setting_an_aout_in_remote_mode_asks_first(tmp_path):
    app = io_app(tmp_path)
    async with app.run_test(size=(100, 30)) as pilot:
        await until_io(pilot, app)
        sim = app.simulator.sim
        await sim_call(app, sim.set_mode, 1)
        await wait_for(pilot, lambda: app.store.state.mode == 1, what="remote mode")
        await goto(pilot, app, "aout 2")
        await pilot.press("enter")
        await wait_for(pilot, lambda: app.screen.query(ParamForm), what="AOUT form")
        await pilot.press("enter")
        await type_text(pilot, "3.5")
        await pilot.press("enter", "ctrl+s")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        assert app.screen.question == "AOUT 2: set 3.5 V in remote mode?"
        await pilot.press("n")
        form = app.screen.query_one(ParamForm)
        await wait_for(pilot, lambda: form.pending is None and "cancelled" in form.form_error, what="kept, not sent")
        assert received(app.trace_path, "ANALOG_OUT_SET") == [] and form.edits  # the edit is kept
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation again")
        await pilot.press("y")
        await wait_for(pilot, lambda: sim.io.aout[1] == 3.5, what="AOUT 2 = 3.5 V")


async def test_go_to_typed_in_one_burst_lands_in_the_line(tmp_path):
    """g, the port and enter arriving together (a fast typist, a paste) go to the port: none of
    the typed letters acts on the page (o is "only ON", n "only named")."""
    app = io_app(tmp_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await until_io(pilot, app)
        for key in ("g", "d", "o", "u", "t", "7", "enter"):
            app.simulate_key(key)
        await wait_for(pilot, lambda: app.screen.kind == "dout" and app.screen.port["dout"] == 7, what="DOUT 7 selected")
        assert not app.screen.only_on and not app.screen.only_named
        assert not app.screen.query_one("#io-input").has_class("-open")

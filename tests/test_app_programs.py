"""The Programs page (f4) against the real embedded simulator: every action visible in the list and
on the simulator's disk, transfers MD5-verified both ways, an interrupted upload that leaves the
old job intact, refusals while a job runs, and bad input refused before anything is sent."""

from __future__ import annotations

import asyncio
import hashlib
import time

import pytest

from pendant_helpers import make_app, received, until_live, wait_for
from pendant_tui.widgets.confirm import Confirm
from protocol.jobfiles import parse_job_list


def page(app):
    from screens.programs import ProgramsPage

    assert isinstance(app.screen, ProgramsPage), type(app.screen)
    return app.screen


def names(app) -> list[str]:
    from screens.programs import ProgramsPage

    # The page under a modal (a confirmation) is still in the screen stack.
    scr = next(s for s in reversed(app.screen_stack) if isinstance(s, ProgramsPage))
    return [r.cells[1] for r in scr.table.rows]


def job_dir(app, robot: int = 1):
    return app.simulator.sim.state_dir / "job" / f"R{robot}"


def line(app) -> str:
    return str(page(app).query_one("#pg-line").render())


async def ready(pilot, app):
    await until_live(pilot, app)
    await wait_for(pilot, lambda: app.store.jobs.state.jobs_listed_at is not None, what="first job list")
    await pilot.pause(0.1)


async def type_text(pilot, text: str) -> None:
    for ch in text:
        await pilot.press(ch)


async def clear_input(pilot, app) -> None:
    from textual.widgets import Input

    box = app.screen.query_one(Input)
    for _ in range(len(box.value)):
        await pilot.press("backspace")
    assert box.value == ""


async def select(pilot, app, name: str) -> None:
    await wait_for(pilot, lambda: name in names(app), what=f"{name} listed")
    assert page(app).table.select(name)
    await pilot.pause(0.05)


async def test_create_copy_rename_main_delete_in_the_list_and_on_disk(tmp_path):
    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        await pilot.press("n")
        await type_text(pilot, "Q1")
        await pilot.press("enter")
        await wait_for(pilot, lambda: "Q1.JBR" in names(app), what="Q1 listed")
        assert (job_dir(app) / "Q1.JBR").is_file()
        assert "create Q1.JBR: done" in line(app)

        # copy proposes the numeric suffix
        await select(pilot, app, "Q1.JBR")
        await pilot.press("c")
        from textual.widgets import Input

        assert app.screen.query_one(Input).value == "Q1_1"
        await pilot.press("enter")
        await wait_for(pilot, lambda: "Q1_1.JBR" in names(app), what="copy listed")
        body = lambda n: (job_dir(app) / n).read_bytes().split(b"NOP", 1)[1]  # noqa: E731  (after the header)
        assert body("Q1_1.JBR") == body("Q1.JBR")

        # rename
        await select(pilot, app, "Q1_1.JBR")
        await pilot.press("r")
        await clear_input(pilot, app)
        await type_text(pilot, "Q2")
        await pilot.press("enter")
        await wait_for(pilot, lambda: "Q2.JBR" in names(app) and "Q1_1.JBR" not in names(app), what="renamed")
        assert (job_dir(app) / "Q2.JBR").is_file() and not (job_dir(app) / "Q1_1.JBR").exists()

        # set main: marked in the list, the controller's answer
        await select(pilot, app, "Q2.JBR")
        await pilot.press("asterisk")
        await wait_for(pilot, lambda: app.store.jobs.state.jobs_main.get(1) == "Q2", what="main job Q2")
        row = next(r for r in page(app).table.rows if r.cells[1] == "Q2.JBR")
        assert row.cells[0] == "★"
        from pendant_tui.simulator import jobs as sim_jobs

        assert app.simulator.call(lambda: sim_jobs.store(app.simulator.sim).main_job.get(1)) == "Q2"  # the controller's own

        # delete: the confirmation names the job; "n" keeps it, "y" deletes
        await select(pilot, app, "Q1.JBR")
        await pilot.press("delete")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        assert "Q1.JBR" in app.screen.question
        await pilot.press("n")
        await pilot.pause(0.3)
        assert (job_dir(app) / "Q1.JBR").is_file() and "Q1.JBR" in names(app)
        await pilot.press("delete")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="confirmation")
        await pilot.press("y")
        await wait_for(pilot, lambda: "Q1.JBR" not in names(app), what="deleted")
        assert not (job_dir(app) / "Q1.JBR").exists()
        assert sorted(p.name for p in job_dir(app).iterdir() if p.suffix == ".JBR") == ["Q2.JBR"]


@pytest.mark.parametrize("bad, why", [
    ("a/b", "'/'"), ("..x", "'..'"), ("1abc", "starts with '1'"), ("A" * 31, "31 characters"), ("x", "1 characters"),
])
async def test_a_name_against_the_rule_is_refused_inline_and_nothing_is_sent(tmp_path, bad, why):
    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        t0 = time.time()
        await pilot.press("n")
        await type_text(pilot, bad)
        await pilot.press("enter")
        await pilot.pause(0.2)
        from screens.programs import AskText

        assert isinstance(app.screen, AskText)  # the form stays open, the rule named
        assert why in str(app.screen.query_one("#ask-why").render())
        await pilot.press("escape")
        await pilot.pause(0.2)
        assert not received(app.trace_path, "JOBFILE_CREATE", since=t0)


async def test_refused_while_a_job_runs_before_sending_and_by_the_controller(tmp_path):
    from pendant_tui.simulator import runner

    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        d = job_dir(app)
        d.mkdir(parents=True, exist_ok=True)
        (d / "RUN1.JBR").write_text("NOP\nTIMER T=30.0\nEND\n")
        (d / "OTHER.JBR").write_text("NOP\nEND\n")
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: "RUN1.JBR" in names(app), what="listed")

        def run_it():
            s = app.simulator.sim
            s.mode = 2
            s.robots[1].servo = 1
            runner.start(s, 1, "RUN1")

        app.simulator.call(run_it)
        try:
            await wait_for(pilot, lambda: app.store.jobs.running(1) == "RUN1", what="running job known")
            await wait_for(pilot, lambda: next(r for r in page(app).table.rows if r.cells[1] == "RUN1.JBR").cells[0] == "▶",
                           what="running mark")
            t0 = time.time()
            await select(pilot, app, "RUN1.JBR")
            await pilot.press("delete")  # refused before the confirmation
            await pilot.pause(0.2)
            assert not isinstance(app.screen, Confirm)
            assert "RUN1 is running" in line(app)
            await pilot.press("r")
            await pilot.pause(0.2)
            assert "RUN1 is running" in line(app)
            await pilot.press("x")  # clear all: refused while anything runs
            await pilot.pause(0.2)
            assert not isinstance(app.screen, Confirm) and "is running" in line(app)
            assert not received(app.trace_path, "JOBFILE_DELETE", since=t0)
            assert not received(app.trace_path, "JOBFILE_RENAME", since=t0)
            assert not received(app.trace_path, "JOBFILE_EMPTY", since=t0)

            # the controller's own refusal (the page's view of the running job bypassed): its reason
            # is shown and nothing changes locally
            before = list(names(app))
            out = await app.store.jobs._act(1, "delete RUN1.JBR", "JOBFILE_DELETE", {"robot": 1, "jobfilename": "RUN1"},
                                            lambda n: "RUN1.JBR" not in n)
            assert not out.ok and "refused" in out.text and "RUN1" in out.text
            await pilot.pause(0.2)
            assert names(app) == before and (d / "RUN1.JBR").is_file()
            assert "refused" in line(app)
        finally:
            app.simulator.call(runner.stop, app.simulator.sim, 1)


async def test_export_and_import_round_trip_md5_equal(tmp_path):
    app = make_app(tmp_path, start_page="programs", preset="idle")
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        d = job_dir(app)
        d.mkdir(parents=True, exist_ok=True)
        body = "NOP\n" + "".join(f"TIMER T={n}.0\n" for n in range(8000)) + "END\n"  # over 64 KiB
        (d / "BIG.JBR").write_text(body)
        await pilot.press("ctrl+r")
        await select(pilot, app, "BIG.JBR")
        listed = app.store.jobs.row("BIG.JBR", 1).md5
        await pilot.press("e")
        from textual.widgets import Input

        box = app.screen.query_one(Input)
        box.value = str(out_dir)  # a folder: the job goes into it
        await pilot.press("enter")
        await wait_for(pilot, lambda: (out_dir / "BIG.JBR").is_file(), timeout=10, what="exported")
        data = (out_dir / "BIG.JBR").read_bytes()
        assert hashlib.md5(data).hexdigest() == listed == hashlib.md5((d / "BIG.JBR").read_bytes()).hexdigest()
        await wait_for(pilot, lambda: "verified" in line(app), what="verified")

        # exporting again asks before overwriting the local file; "n" leaves it
        (out_dir / "BIG.JBR").write_text("mine\n")
        await pilot.press("e")
        app.screen.query_one(Input).value = str(out_dir)
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="overwrite question")
        assert "Overwrite" in app.screen.question
        await pilot.press("n")
        await pilot.pause(0.3)
        assert (out_dir / "BIG.JBR").read_text() == "mine\n"

        # import as a new job: the list's MD5 equals the file's
        src = out_dir / "NEW1.JBR"
        src.write_bytes(data)
        await pilot.press("i")
        app.screen.query_one(Input).value = str(src)
        await pilot.press("enter")
        await pilot.pause(0.2)
        assert app.screen.query_one(Input).value == "NEW1.JBR"  # proposed from the file name
        await pilot.press("enter")
        await wait_for(pilot, lambda: "NEW1.JBR" in names(app), timeout=10, what="imported")
        assert app.store.jobs.row("NEW1.JBR", 1).md5 == hashlib.md5(data).hexdigest()
        assert (d / "NEW1.JBR").read_bytes() == data
        await wait_for(pilot, lambda: "verified" in line(app), what="import verified")

        # importing over an existing job asks first
        await pilot.press("i")
        app.screen.query_one(Input).value = str(src)
        await pilot.press("enter")
        await pilot.pause(0.2)
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="replace question")
        assert "NEW1.JBR" in app.screen.question
        await pilot.press("n")


async def test_a_download_whose_md5_differs_is_kept_as_partial(tmp_path):
    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        d = job_dir(app)
        d.mkdir(parents=True, exist_ok=True)
        (d / "Q1.JBR").write_text("NOP\nEND\n")
        await pilot.press("ctrl+r")
        await select(pilot, app, "Q1.JBR")
        (d / "Q1.JBR").write_text("NOP\nTIMER T=1.0\nEND\n")  # changes after the list was read
        target = tmp_path / "Q1.JBR"
        out = await app.store.jobs.export_job("Q1.JBR", target, 1)
        assert not out.ok and "Q1.JBR.partial" in out.text
        assert not target.exists() and (tmp_path / "Q1.JBR.partial").read_text() == "NOP\nTIMER T=1.0\nEND\n"


async def test_an_interrupted_upload_leaves_the_old_job_intact(tmp_path, monkeypatch):
    import protocol.filetransfer as ft

    # Small chunks (valid: the limit is 2048) so the upload lasts long enough to press the cancel key.
    monkeypatch.setattr(ft, "CHUNK", 256)
    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        d = job_dir(app)
        d.mkdir(parents=True, exist_ok=True)
        old = "NOP\nTIMER T=1.0\nEND\n"
        (d / "Q1.JBR").write_text(old)
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: "Q1.JBR" in names(app), what="listed")
        dom = app.store.jobs
        new = ("NOP\n" + "TIMER T=2.0\n" * 200_000 + "END\n").encode()  # ~2.4 MiB
        task = asyncio.ensure_future(dom.import_job("Q1.JBR", new, 1))
        await wait_for(pilot, lambda: dom.state.jobs_transfer is not None, timeout=10, what="transfer started")
        # painted at the app's paint rate, a moment after the state says so
        await wait_for(pilot, lambda: "KiB" in line(app) and "left" in line(app), timeout=3, what="progress shown")
        await pilot.press("escape")  # the cancel key
        out = await asyncio.wait_for(task, 10)
        assert not out.ok and "cancelled" in out.text
        assert (d / "Q1.JBR").read_text() == old
        assert dom.row("Q1.JBR", 1).md5 == hashlib.md5(old.encode()).hexdigest()
        assert not [p for p in d.iterdir() if p.name != "Q1.JBR" and not p.name.startswith(".")]


async def test_bad_local_files_are_refused_before_anything_is_sent(tmp_path):
    from protocol.jobfiles import JobFileProblem, local_target, read_local_job

    (tmp_path / "bin.JBR").write_bytes(b"\xff\xfe\x00")
    (tmp_path / "big.JBR").write_bytes(b"x" * (8 * 1024 * 1024 + 1))
    (tmp_path / "9x.JBR").write_text("NOP\nEND\n")
    for path, why in ((tmp_path, "directory"), (tmp_path / "bin.JBR", "not UTF-8"), (tmp_path / "big.JBR", "over 8 MiB"),
                      (tmp_path / "9x.JBR", "starts with '9'"), (tmp_path / "none.JBR", "no such file")):
        with pytest.raises(JobFileProblem, match=why):
            read_local_job(path)
    with pytest.raises(JobFileProblem, match="no such folder"):
        local_target(tmp_path / "missing" / "x.JBR", "x.JBR")


def test_a_list_with_a_name_twice_and_a_bad_md5_is_shown_marked():
    reply = {"summary": {"jobfilenum": [3]}, "parts": [
        {"robot": 1, "jobfilelist": [{"name": "Q1.JBR", "MD5": "0" * 32}, {"name": "Q1.JBR", "MD5": "1" * 32},
                                     {"name": "Q2.JBR", "MD5": "nothex"}, {"MD5": "x"}, 7]},
        "junk"]}
    by_robot, problems = parse_job_list(reply)
    rows = by_robot[1]
    assert [r.name for r in rows] == ["Q1.JBR", "Q1.JBR", "Q2.JBR"]
    assert all("listed twice" in r.problem for r in rows[:2]) and "bad MD5" in rows[2].problem
    assert any("skipped" in p for p in problems)
    assert parse_job_list(None) == ({}, []) and parse_job_list({"parts": "x"}) == ({}, [])


async def test_a_controller_reply_with_a_duplicate_and_bad_md5_never_crashes_the_page(tmp_path):
    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        dom = app.store.jobs
        by_robot, problems = parse_job_list({"summary": {"jobfilenum": [2]}, "parts": [
            {"robot": 1, "jobfilelist": [{"name": "Q1.JBR", "MD5": "zz"}, {"name": "Q1.JBR", "MD5": "zz"}]}]})
        dom.state.jobs_by_robot = by_robot
        dom.touch("jobs_by_robot")
        dom.set("jobs_problems", problems)
        dom.flush()
        await pilot.pause(0.3)
        rows = page(app).table.rows
        assert len(rows) == 2 and len({r.key for r in rows}) == 2
        assert all("listed twice" in r.cells[1] for r in rows) and all(r.cells[3].startswith("⚠") for r in rows)
        head = str(page(app).query_one("#pg-head").render())
        assert "list problem" in head


async def test_logs_and_configuration_files_listed_and_viewed_with_search(tmp_path):
    from screens.programs import FilePicker, TextViewer

    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        await pilot.press("l")
        await wait_for(pilot, lambda: isinstance(app.screen, FilePicker), what="file list")
        from pendant_tui.widgets.table import BigTable

        await wait_for(pilot, lambda: any(str(r.key).startswith("log/") for r in app.screen.query_one(BigTable).rows),
                       what="a log listed")
        keys = [r.key for r in app.screen.query_one(BigTable).rows]
        assert any(k.startswith("config/") for k in keys)
        asked = lambda: [r["payload"].get("num") for r in received(app.trace_path, "LOGFILE_LIST_INQUIRE")]  # noqa: E731
        assert asked()[-1] == 30
        await pilot.press("n")  # the newest 100 logs
        await wait_for(pilot, lambda: asked()[-1] == 100, what="100 logs asked for")
        await wait_for(pilot, lambda: app.screen.query_one(BigTable).rows, what="listed again")
        keys = [r.key for r in app.screen.query_one(BigTable).rows]
        app.screen.query_one(BigTable).select(next(k for k in keys if k.startswith("log/")))
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen, TextViewer), timeout=8, what="viewer")
        table = app.screen.query_one(BigTable)
        assert len(table.rows) > 1
        await pilot.press("slash")
        await type_text(pilot, "listening")
        await pilot.pause(0.2)
        assert table.view and all("listening" in r.cells[1] for r in table.view)


async def test_clear_all_confirms_twice_and_a_no_keeps_every_job(tmp_path):
    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        d = job_dir(app)
        d.mkdir(parents=True, exist_ok=True)
        for n in ("Q1", "Q2"):
            (d / f"{n}.JBR").write_text("NOP\nEND\n")
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: {"Q1.JBR", "Q2.JBR"} <= set(names(app)), what="listed")
        t0 = time.time()
        await pilot.press("x")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="first question")
        assert "ALL 2 jobs" in app.screen.question
        await pilot.press("y")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm) and "Really" in app.screen.question, what="second question")
        await pilot.press("n")
        await pilot.pause(0.3)
        assert not received(app.trace_path, "JOBFILE_EMPTY", since=t0) and len(list(d.glob("*.JBR"))) == 2
        await pilot.press("x")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm), what="first question")
        await pilot.press("y")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm) and "Really" in app.screen.question, what="second question")
        from pendant_tui.jog import RepeatFilter

        # a y sooner than a first auto-repeat can come is taken for the first y still held
        await asyncio.sleep(max(app.jog.timing.initial_window, RepeatFilter.FIRST_REPEAT_MIN) + 0.1)
        await pilot.press("y")
        await wait_for(pilot, lambda: not names(app), what="list empty")
        assert not list(d.glob("*.JBR"))


async def test_the_robot_selector_shows_each_robots_jobs(tmp_path):
    app = make_app(tmp_path, start_page="programs", preset="idle")
    app.sim_config.robots = 2
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        for robot, name in ((1, "ONE"), (2, "TWO")):
            d = job_dir(app, robot)
            d.mkdir(parents=True, exist_ok=True)
            (d / f"{name}.JBR").write_text("NOP\nEND\n")
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: names(app) == ["ONE.JBR"], what="robot 1's job")
        assert "robot 1 of 2" in str(page(app).query_one("#pg-head").render())
        await pilot.press("o")
        await wait_for(pilot, lambda: names(app) == ["TWO.JBR"], what="robot 2's job")
        assert "robot 2 of 2" in str(page(app).query_one("#pg-head").render())
        # an action on the robot shown goes to that robot
        await pilot.press("n")
        await type_text(pilot, "R2JOB")
        await pilot.press("enter")
        await wait_for(pilot, lambda: "R2JOB.JBR" in names(app), what="created on robot 2")
        assert (job_dir(app, 2) / "R2JOB.JBR").is_file() and not (job_dir(app, 1) / "R2JOB.JBR").exists()


async def test_enter_opens_the_job_in_the_editor_or_says_it_is_not_there_yet(tmp_path):
    from pendant_tui.app import PAGES, page_class

    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        d = job_dir(app)
        d.mkdir(parents=True, exist_ok=True)
        (d / "Q1.JBR").write_text("NOP\nEND\n")
        await pilot.press("ctrl+r")
        await select(pilot, app, "Q1.JBR")
        page(app).table.focus()
        await pilot.press("enter")
        await pilot.pause(0.3)
        if "editor" in PAGES and page_class("editor") is not None:
            await wait_for(pilot, lambda: getattr(app.screen, "PAGE_ID", "") == "editor", what="editor shown")
            assert app.store.jobs.state.jobs_opened == (1, "Q1.JBR")
        else:
            assert "not available yet" in line(app) and "Q1.JBR" in line(app)


async def test_a_closed_file_port_is_said_and_the_list_and_actions_still_work(tmp_path):
    import socket

    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        with socket.socket() as s:  # a port nobody listens on
            s.bind(("127.0.0.1", 0))
            closed = s.getsockname()[1]
        app.store.file_port = closed
        d = job_dir(app)
        d.mkdir(parents=True, exist_ok=True)
        (d / "Q1.JBR").write_text("NOP\nEND\n")
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: "Q1.JBR" in names(app), what="listed")
        out = await app.store.jobs.export_job("Q1.JBR", tmp_path / "Q1.JBR", 1)
        assert not out.ok and "cannot connect to the file port" in out.text and not (tmp_path / "Q1.JBR").exists()
        await pilot.pause(0.1)
        assert "cannot connect to the file port" in line(app)
        out = await app.store.jobs.create("Q2", 1)
        assert out.ok and (d / "Q2.JBR").is_file()


async def test_chinese_and_background_job_names_are_created_with_their_type(tmp_path):
    app = make_app(tmp_path, start_page="programs", preset="idle")
    async with app.run_test(size=(100, 30)) as pilot:
        await ready(pilot, app)
        for name in ("焊接1", "BG1.JBP", "GB1.JBPG"):
            out = await app.store.jobs.create(name, 1)
            assert out.ok, out.text
        await pilot.pause(0.3)
        rows = {r.cells[1]: r.cells[2] for r in page(app).table.rows}
        assert rows == {"焊接1.JBR": "program", "BG1.JBP": "local bg", "GB1.JBPG": "global bg"}
        assert {p.name for p in job_dir(app).iterdir() if not p.name.startswith(".")} >= set(rows)

"""Programs page (f4): the controller's jobs, logs and configuration files, with transfers.

The list is the jobs domain's (``store.jobs``, pendant_tui/domains/jobs.py) for the robot shown
(``o`` steps through the robots): name, type in words, short MD5, size, time, the main job
marked, the running job marked live (from the core's run state). Actions call the domain's
intents; the rules (names, local files) are ``protocol.jobfiles``'s, the same as the command
line's. Names are typed in a small form that refuses a name against the rule inline, naming the
rule; dangerous actions go through the kit's ``Confirm``. This page takes no jog keys.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

from rich.text import Text
from textual import events, on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Input, Static

from pendant_tui import i18n
from pendant_tui.glyphs import g
from pendant_tui.i18n import t
from pendant_tui.widgets.confirm import Confirm
from pendant_tui.widgets.table import BigTable, Column, Row
from protocol import jobfiles
from protocol.jobfiles import JobFileProblem, JobRow
from protocol.models.jobs import NAME_PROBLEM_TEXTS
from screens.base import ALL, IO_LINK_KEY, PendantPage

TYPE_KEYS = {".JBR": "pg.type.program", ".JBP": "pg.type.local", ".JBPG": "pg.type.global"}

COLUMNS = [
    Column("mark", "", "", width=2),
    Column("name", "Name", "名称", width=20, flex=True),
    Column("type", "Type", "类型", width=10),
    Column("md5", "MD5", "MD5", width=8),
    Column("size", "Size", "大小", width=7, align="right"),
    Column("time", "Changed", "修改时间", width=16),
]


def size_text(n: int | None) -> str:
    if n is None:
        return "?"
    if n < 10_000:
        return f"{n} B"
    if n < 10_000_000:
        return f"{n / 1024:.0f} KiB"
    return f"{n / (1024 * 1024):.0f} MiB"


def type_text(suffix: str) -> str:
    key = TYPE_KEYS.get(suffix.upper())
    return t(key) if key else suffix


def job_cells(r: JobRow, main: str, running: str | None) -> tuple[tuple[str, ...], str]:
    """A job's cells and row style: running > main > marked problem."""
    mark = ""
    style = ""
    if r.problem:
        mark, style = g("alarm"), "yellow"
    if main and r.stem == jobfiles.split_job_name(main)[0] and r.suffix == ".JBR":
        mark = g("job.main")
    if running and r.stem == running and r.suffix == ".JBR":
        mark, style = g("job.running"), "bold green"
    md5 = r.md5[:8] if r.md5_ok else (g("alarm") + r.md5[:6] if r.md5 else "")
    when = (r.time or "")[:16]
    name = r.name + (f"  {g('alarm')} {t('pg.problem', why=r.problem)}" if r.problem else "")
    return (mark, name, type_text(r.suffix), md5, size_text(r.size), when), style


def rate_text(bps: float) -> str:
    return f"{bps / (1024 * 1024):.1f} MiB/s" if bps >= 1024 * 1024 else f"{bps / 1024:.0f} KiB/s"


def progress_text(tr) -> str:
    """``upload Q1.JBR 512/1024 KiB 50% 3.2 MiB/s 0:01 left`` (bytes, rate, time left)."""
    pct = 100 * tr.done // tr.total if tr.total else 0
    left = tr.left
    left_s = "?" if left is None else f"{int(left) // 60}:{int(left) % 60:02d}"
    return t("pg.progress", what=t("pg.up" if tr.what == "upload" else "pg.down"), name=tr.name,
             done=tr.done // 1024, total=tr.total // 1024, pct=pct, rate=rate_text(tr.rate), left=left_s)


# ------------------------------------------------------------------ small modals


class AskText(ModalScreen):
    """One line of text (a job name, a local path). ``check(value)`` returns why it is refused (shown
    inline; the form stays open) or None; enter with a good value dismisses with it, escape with None."""

    DEFAULT_CSS = """
    AskText { align: center middle; }
    AskText > Vertical { width: 76; max-width: 96%; height: auto; padding: 1 2; border: heavy $primary; background: $surface; }
    AskText #ask-why { color: $error; height: auto; }
    AskText #ask-hint { color: $text-muted; height: auto; }
    """

    def __init__(self, title: str, value: str = "", check: Callable[[str], str | None] | None = None, hint: str = "") -> None:
        super().__init__()
        self.title_text = title
        self.value = value
        self.check = check or (lambda v: None)
        self.hint = hint

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Static(Text(self.title_text, style="bold"))
            yield Input(value=self.value, id="ask-input")
            yield Static("", id="ask-why")
            yield Static(self.hint or t("pg.ask.keys"), id="ask-hint")

    def on_mount(self) -> None:
        self.query_one(Input).focus()

    @on(Input.Changed)
    def _changed(self, event: Input.Changed) -> None:
        # the rule is named as soon as the text breaks it (not only on enter)
        why = self.check(event.value) if event.value.strip() else None
        self.query_one("#ask-why", Static).update(why or "")

    @on(Input.Submitted)
    def _submitted(self, event: Input.Submitted) -> None:
        event.stop()
        why = self.check(event.value)
        if why:
            self.query_one("#ask-why", Static).update(why)
            return
        self.dismiss(event.value.strip())

    def on_key(self, event: events.Key) -> None:
        if event.key == "escape":
            event.stop()
            self.dismiss(None)


class TextViewer(ModalScreen):
    """A log or configuration file, one table row per line: ``/`` searches (rows with every word)."""

    DEFAULT_CSS = """
    TextViewer { align: center middle; }
    TextViewer > Vertical { width: 100%; height: 100%; border: heavy $primary; background: $surface; }
    TextViewer #tv-title { height: 1; text-style: bold; }
    """

    def __init__(self, title: str, text: str) -> None:
        super().__init__()
        self.title_text = title
        self.text = text

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Static(Text(f"{self.title_text}   {t('pg.viewer.keys')}", no_wrap=True, overflow="ellipsis"), id="tv-title")
            yield BigTable([Column("n", "#", "#", width=5, align="right"), Column("line", "", "", flex=True)], id="tv-lines")

    def on_mount(self) -> None:
        table = self.query_one(BigTable)
        lines = self.text.splitlines() or [""]
        table.rows = [Row(i, (str(i), line)) for i, line in enumerate(lines, 1)]
        table.focus()

    def on_key(self, event: events.Key) -> None:
        table = self.query_one(BigTable)
        if event.key in ("escape", "q") and not table.filter_text and not table.query_one(Input).has_focus:
            event.stop()
            self.dismiss(None)


class FilePicker(ModalScreen):
    """The controller's log and configuration files: enter views one, ``e`` exports it."""

    DEFAULT_CSS = """
    FilePicker { align: center middle; }
    FilePicker > Vertical { width: 80%; min-width: 60; height: 80%; border: heavy $primary; background: $surface; }
    FilePicker #fp-title { height: auto; text-style: bold; }
    """

    LOG_COUNTS = (5, 30, 100)  # 0x5542 asks for the newest 5, 30 or 100

    def __init__(self, page: "ProgramsPage") -> None:
        super().__init__()
        self.page = page
        self.logs = 30

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Static(t("pg.files.title", n=self.logs), id="fp-title")
            yield BigTable([Column("kind", "Kind", "类别", width=8), Column("path", "File", "文件", flex=True)],
                           id="fp-list", empty=t("pg.files.none"))

    def on_mount(self) -> None:
        self.query_one(BigTable).focus()
        self.run_worker(self._load(), exclusive=True)

    async def _load(self) -> None:
        dom = self.page.store.jobs
        self.query_one("#fp-title", Static).update(t("pg.files.title", n=self.logs))
        await dom.load_files(self.logs)
        rows = [Row(p, (t("pg.files.log"), p)) for p in dom.state.jobs_logs]
        rows += [Row(p, (t("pg.files.config"), p)) for p in dom.state.jobs_configs]
        table = self.query_one(BigTable)
        table.empty = dom.state.jobs_files_note or t("pg.files.none")
        table.rows = rows

    @on(BigTable.Activated)
    def _view(self, event: BigTable.Activated) -> None:
        event.stop()
        if event.key:
            self.run_worker(self._open(event.key))

    async def _open(self, path: str) -> None:
        data, why = await self.page.store.jobs.fetch(path)
        if data is None:
            self.app.notify(t("pg.files.failed", path=path, why=why), severity="error", timeout=8, markup=False)
            return
        self.app.push_screen(TextViewer(path, data.decode("utf-8", "replace")))

    def on_key(self, event: events.Key) -> None:
        table = self.query_one(BigTable)
        if table.query_one(Input).has_focus:
            return
        if event.key == "escape" and not table.filter_text:
            event.stop()
            self.dismiss(None)
        elif event.key == "n":
            event.stop()
            self.logs = self.LOG_COUNTS[(self.LOG_COUNTS.index(self.logs) + 1) % len(self.LOG_COUNTS)]
            self.run_worker(self._load(), exclusive=True)
        elif event.key == "e" and table.selected_key:
            event.stop()
            path = table.selected_key
            self.page.ask_path(t("pg.ask.export_file", name=path), path.rsplit("/", 1)[-1],
                               lambda target: self.run_worker(self._export(path, target)))

    async def _export(self, path: str, target: Path) -> None:
        data, why = await self.page.store.jobs.fetch(path)
        if data is None:
            self.app.notify(t("pg.files.failed", path=path, why=why), severity="error", timeout=8, markup=False)
            return
        try:
            jobfiles.write_atomic(target, data)
        except OSError as exc:
            self.app.notify(t("jobs.write_failed", path=target, why=exc.strerror or exc), severity="error", markup=False)
            return
        self.app.notify(t("pg.files.exported", path=path, target=target, size=len(data)), markup=False)


# ------------------------------------------------------------------ the page


class ProgramsPage(PendantPage):
    PAGE_ID = "programs"
    TITLE_KEY = "page.programs"
    WANTS = ("joblist", "io_wait")

    BINDINGS = [
        Binding("n", "new", "pg.act.new.short", id="programs.new"),
        Binding("c", "copy", "pg.act.copy.short", id="programs.copy"),
        Binding("r", "rename", "pg.act.rename.short", id="programs.rename"),
        Binding("delete", "delete", "pg.act.delete.short", id="programs.delete"),
        Binding("asterisk", "main", "pg.act.main.short", key_display="*", id="programs.main"),
        Binding("e", "export", "pg.act.export.short", id="programs.export"),
        Binding("i", "import", "pg.act.import.short", id="programs.import"),
        Binding("a", "export_all", "pg.act.export_all.short", show=False, id="programs.export_all"),
        Binding("l", "files", "pg.act.files.short", id="programs.files"),
        Binding("o", "robot", "pg.act.robot.short", show=False, id="programs.robot"),
        Binding("x", "clear_all", "pg.act.clear.short", show=False, id="programs.clear"),
        Binding("ctrl+r", "refresh", "pg.act.refresh.short", show=False, id="programs.refresh"),
        Binding("escape", "cancel", "pg.act.cancel.short", show=False, id="programs.cancel"),
        # the IO page on the port the running job waits for
        Binding(IO_LINK_KEY, "show_io", "io.act.show.short", show=False, id="programs.io"),
    ]

    DEFAULT_CSS = """
    ProgramsPage #pg-head { height: 1; padding: 0 1; background: $boost; }
    ProgramsPage #pg-list { height: 1fr; }
    ProgramsPage #pg-wait { height: 1; padding: 0 1; display: none; color: $warning; text-style: bold; }
    ProgramsPage #pg-wait.-shown { display: block; }
    ProgramsPage #pg-line { height: 1; padding: 0 1; }
    ProgramsPage #pg-line.-bad { color: $error; }
    ProgramsPage #pg-line.-ok { color: $success; }
    """

    def __init__(self) -> None:
        super().__init__()
        self.robot: int | None = None  # the robot shown (None: the current one)
        self._head = None
        self._line = None
        self.last_paint_at = 0.0  # when rows were last set (the bench reads it)

    def compose_page(self) -> ComposeResult:
        yield Static("", id="pg-head")
        yield Static("", id="pg-wait")  # the running job's wait on an input, while it waits
        yield BigTable(COLUMNS, id="pg-list", empty=t("pg.empty"))
        yield Static("", id="pg-line")

    def on_mount(self) -> None:
        super().on_mount()
        self.query_one(BigTable).focus()

    def relabel(self) -> None:
        table = self.query_one(BigTable)
        table.empty = t("pg.empty")
        table.relabel()
        self.store_changed(ALL)

    # ---------------------------------------------------------------- painting
    @property
    def dom(self):
        return self.store.jobs

    @property
    def shown_robot(self) -> int:
        return self.robot or self.store.state.robot

    @property
    def table(self) -> BigTable:
        return self.query_one("#pg-list", BigTable)

    def on_store_change(self, changed) -> None:
        every = "*" in changed
        st = self.dom.state
        robot = self.shown_robot
        if every or changed & {"jobs_by_robot", "jobs_main", "job", "run_status", "robot", "robot_count", "jobs_problems",
                               "stale", "conn"}:
            main = st.jobs_main.get(robot, "")
            running = self.dom.running(robot)
            rows = []
            seen: dict[str, int] = {}
            for r in self.dom.rows(robot):
                cells, style = job_cells(r, main, running)
                if self.store.state.stale:
                    style = "dim"
                n = seen[r.name] = seen.get(r.name, 0) + 1
                # a name listed twice: both rows shown (marked), keys kept unique for the table
                rows.append(Row(r.name if n == 1 else (r.name, n), cells, style))
            self.table.rows = rows
            self.last_paint_at = time.perf_counter()
            self._paint_head(robot, main, running)
        if every or changed & {"jobs_busy", "jobs_outcome", "jobs_transfer"}:
            self._paint_line()
        if every or changed & {"io_wait", "io_values", "io_names", "io_read_at", "run_status", "job", "stale"}:
            self._paint_wait(robot)

    def _paint_wait(self, robot: int) -> None:
        io = getattr(self.store, "io", None)
        w = io.job_wait() if io is not None else None
        text = ""
        if w is not None and w.robot == robot:
            text = f"{g('job.running')} {t('io.wait.at', line=w.line)}{io.wait_text(w)}  {self.io_link_hint()}"  # the head names the job
        if text == getattr(self, "_wait_text", None):
            return
        self._wait_text = text
        box = self.query_one("#pg-wait", Static)
        shown = box.has_class("-shown")
        box.set_class(bool(text), "-shown")
        # one line, fixed height: a layout pass only when it appears or goes (the seconds tick at 4 Hz)
        box.update(Text(text, no_wrap=True, overflow="ellipsis"), layout=shown != bool(text))

    def _paint_head(self, robot: int, main: str, running: str | None) -> None:
        st = self.dom.state
        robots = self.dom.robots()
        parts = [t("pg.head.robot", n=robot, total=len(robots)) if len(robots) > 1 else t("pg.head.robot1", n=robot)]
        parts.append(t("pg.head.main", name=main or g("none")))
        parts.append(t("pg.head.running", name=running) if running else t("pg.head.idle"))
        if st.jobs_problems:
            parts.append(f"{g('alarm')} {t('pg.head.problems', n=len(st.jobs_problems))}")
        if st.jobs_listed_at is None:
            parts.append(t("pg.head.loading"))
        self.query_one("#pg-head", Static).update(Text(f" {g('sep')} ".join(parts), no_wrap=True, overflow="ellipsis"))

    def _paint_line(self) -> None:
        st = self.dom.state
        line = self.query_one("#pg-line", Static)
        ok = None
        if st.jobs_transfer is not None:
            text = progress_text(st.jobs_transfer) + "  " + t("pg.cancel_hint")
        elif st.jobs_busy:
            text = t("pg.busy", what=st.jobs_busy)
        elif st.jobs_outcome is not None:
            text, ok = st.jobs_outcome.text, st.jobs_outcome.ok
        else:
            text = t("pg.hint")
        line.set_class(ok is False, "-bad")
        line.set_class(ok is True, "-ok")
        line.update(Text(text, no_wrap=True, overflow="ellipsis"))

    # ---------------------------------------------------------------- helpers
    def selected(self) -> JobRow | None:
        key = self.table.selected_key
        name = key[0] if isinstance(key, tuple) else key
        return self.dom.row(name, self.shown_robot) if name else None

    def _say(self, text: str, ok: bool = False) -> None:
        from pendant_tui.domains.jobs import Outcome

        self.dom.set("jobs_outcome", Outcome(ok, text))
        self.dom.flush()

    def _run(self, coro) -> None:
        self.run_worker(coro, group="programs")

    def _need_job(self) -> JobRow | None:
        r = self.selected()
        if r is None:
            self._say(t("pg.no_selection"))
        return r

    @staticmethod
    def name_check(text: str) -> str | None:
        """Why ``text`` is no name for a new job, in the UI's language (None: it is one)."""
        try:
            jobfiles.new_name(text)
        except JobFileProblem as exc:
            code, args = exc.refusal or ("", {})
            return t("pg.name." + code, **args) if code else str(exc)
        return None

    def ask_name(self, title: str, value: str, then: Callable[[str], None]) -> None:
        self.app.push_screen(AskText(title, value, self.name_check), lambda v: then(v) if v else None)

    def ask_path(self, title: str, value: str, then: Callable[[Path], None], folder: bool = False) -> None:
        def check(v: str) -> str | None:
            try:
                p = Path(v).expanduser() if v.strip() else Path(".")
                if folder:
                    if not p.is_dir():
                        return t("pg.path.nodir", path=p)
                    jobfiles.local_target(p, "x")
                else:
                    jobfiles.local_target(p, value)
            except JobFileProblem as exc:
                return str(exc)
            return None

        def done(v: str | None) -> None:
            if v is None:
                return
            p = Path(v).expanduser() if v.strip() else Path(".")
            then(p if folder else jobfiles.local_target(p, value))

        self.app.push_screen(AskText(title, value, check, hint=t("pg.ask.path_keys")), done)

    def confirm(self, question: str, then: Callable[[], None]) -> None:
        self.app.push_screen(Confirm(question), lambda yes: then() if yes else self._say(t("pg.cancelled")))

    # ---------------------------------------------------------------- actions
    def action_new(self) -> None:
        robot = self.shown_robot
        self.ask_name(t("pg.ask.new", robot=robot), "", lambda name: self._run(self.dom.create(name, robot)))

    def action_copy(self) -> None:
        r = self._need_job()
        if r is None:
            return
        robot = self.shown_robot
        self.ask_name(t("pg.ask.copy", name=r.name), self.dom.propose_copy(r.name, robot),
                      lambda new: self._run(self.dom.copy(r.name, new, robot)))

    def action_rename(self) -> None:
        r = self._need_job()
        if r is None:
            return
        robot = self.shown_robot
        why = self.dom.running_refusal(r.name, robot)
        if why:
            self._say(why)
            return
        self.ask_name(t("pg.ask.rename", name=r.name), r.stem, lambda new: self._run(self.dom.rename(r.name, new, robot)))

    def action_delete(self) -> None:
        r = self._need_job()
        if r is None:
            return
        robot = self.shown_robot
        why = self.dom.running_refusal(r.name, robot)
        if why:
            self._say(why)
            return
        self.confirm(t("pg.confirm.delete", name=r.name, robot=robot), lambda: self._run(self.dom.delete(r.name, robot)))

    def action_main(self) -> None:
        r = self._need_job()
        if r is not None:
            self._run(self.dom.set_main(r.name, self.shown_robot))

    def action_clear_all(self) -> None:
        robot = self.shown_robot
        why = self.dom.running_refusal(None, robot)
        if why:
            self._say(why)
            return
        n = len(self.dom.rows(robot))
        self.confirm(t("pg.confirm.clear1", n=n, robot=robot),
                     lambda: self.confirm(t("pg.confirm.clear2", n=n, robot=robot),
                                          lambda: self._run(self.dom.clear_all(robot))))

    def action_export(self) -> None:
        r = self._need_job()
        if r is None:
            return
        if not jobfiles.safe_local_name(r.name):
            self._say(t("pg.unsafe", name=r.name))
            return
        robot = self.shown_robot

        def go(target: Path) -> None:
            run = lambda: self._run(self.dom.export_job(r.name, target, robot))  # noqa: E731
            if target.exists():
                self.confirm(t("pg.confirm.overwrite_local", path=target), run)
            else:
                run()

        self.ask_path(t("pg.ask.export", name=r.name), r.name, go)

    def action_export_all(self) -> None:
        robot = self.shown_robot

        def go(folder: Path) -> None:
            clash = [r.name for r in self.dom.rows(robot) if (folder / r.name).exists()]
            if clash:
                self.confirm(t("pg.confirm.overwrite_all", n=len(clash), path=folder),
                             lambda: self._run(self.dom.export_all(folder, robot, overwrite=True)))
            else:
                self._run(self.dom.export_all(folder, robot))

        self.ask_path(t("pg.ask.export_all", robot=robot), ".", go, folder=True)

    def action_import(self) -> None:
        robot = self.shown_robot

        def check(v: str) -> str | None:
            try:
                jobfiles.read_local_job(v)
            except JobFileProblem as exc:
                return str(exc)
            return None

        def with_name(path: str | None) -> None:
            if not path:
                return
            default = jobfiles.default_job_name(Path(path).name)
            self.ask_name(t("pg.ask.import_name", path=path), default, lambda name: self._import(path, name, robot))

        self.app.push_screen(AskText(t("pg.ask.import"), "", check, hint=t("pg.ask.path_keys")), with_name)

    def _import(self, path: str, name: str, robot: int) -> None:
        try:
            fname, data = jobfiles.read_local_job(path, name)
        except JobFileProblem as exc:
            self._say(str(exc))
            return
        why = self.dom.running_refusal(fname, robot)
        if why:
            self._say(why)
            return
        run = lambda: self._run(self.dom.import_job(fname, data, robot))  # noqa: E731
        if fname in self.dom.names(robot):
            self.confirm(t("pg.confirm.overwrite_job", name=fname, robot=robot), run)
        else:
            run()

    def action_files(self) -> None:
        self.app.push_screen(FilePicker(self))

    def action_robot(self) -> None:
        robots = self.dom.robots()
        cur = self.shown_robot
        self.robot = robots[(robots.index(cur) + 1) % len(robots)] if cur in robots else robots[0]
        self.store_changed(ALL)

    def action_refresh(self) -> None:
        # ctrl+r is also the app's "retry now": while the link is down it keeps that meaning here
        if not self.store.state.connected:
            self.app.action_retry()
            return
        self._run(self.dom.refresh())

    def action_cancel(self) -> None:
        if self.dom.cancel_transfer():
            self._say(t("pg.cancelling"))

    @on(BigTable.Activated)
    def _open(self, event: BigTable.Activated) -> None:
        event.stop()
        if event.table.id != "pg-list":
            return
        r = self.selected()
        if r is None:
            return
        if not self.app.page_available("editor"):
            self._say(t("pg.no_editor", name=r.name))
            return
        self._run(self._open_in_editor(r))

    async def _open_in_editor(self, r: JobRow) -> None:
        robot = self.shown_robot
        await self.dom.open_job(r.name, robot)
        await self.app.action_page("editor")
        opener = getattr(self.app.screen, "open_job", None)
        if opener is not None:
            opener(r.name, robot)


# ------------------------------------------------------------------ strings (registered into i18n)

STRINGS: dict[str, tuple[str, str]] = {
    "pg.type.program": ("program", "程序"),
    "pg.type.local": ("local bg", "局部后台"),
    "pg.type.global": ("global bg", "全局后台"),
    "pg.problem": ("{why}", "{why}"),
    "pg.empty": ("no jobs on this robot (n: new, i: import)", "此机器人没有作业（n：新建，i：导入）"),
    "pg.head.robot": ("robot {n} of {total} (o: next)", "机器人 {n}/{total}（o：下一个）"),
    "pg.head.robot1": ("robot {n}", "机器人 {n}"),
    "pg.head.main": ("main {name}", "主程序 {name}"),
    "pg.head.running": ("running {name}", "运行中 {name}"),
    "pg.head.idle": ("nothing running", "无运行作业"),
    "pg.head.problems": ("{n} list problem(s)", "{n} 个列表问题"),
    "pg.head.loading": ("reading the list...", "正在读取列表..."),
    "pg.hint": ("enter open  n new  c copy  r rename  Del delete  * main  e/i export/import  l logs",
                "enter 打开  n 新建  c 复制  r 重命名  Del 删除  * 主程序  e/i 导出/导入  l 日志"),
    "pg.busy": ("{what}...", "{what}..."),
    "pg.progress": ("{what} {name} {done}/{total} KiB {pct}% {rate} {left} left",
                    "{what} {name} {done}/{total} KiB {pct}% {rate} 剩余 {left}"),
    "pg.up": ("upload", "上传"),
    "pg.down": ("download", "下载"),
    "pg.cancel_hint": ("(esc cancels)", "（esc 取消）"),
    "pg.cancelling": ("cancelling the transfer...", "正在取消传输..."),
    "pg.cancelled": ("cancelled: nothing changed", "已取消：未做更改"),
    "pg.no_selection": ("no job selected", "未选择作业"),
    "pg.no_editor": ("the program editor is not available yet ({name} not opened)", "程序编辑器尚不可用（未打开 {name}）"),
    "pg.unsafe": ("{name} is not a name this pendant writes as a local file", "{name} 不能作为本地文件名"),
    # why a name is no job name (protocol.models.jobs.job_name_refusal), English from the protocol
    "pg.name.empty": (NAME_PROBLEM_TEXTS["empty"], "名称为空：作业名以字母或汉字开头，2-30 个字符，不含路径字符"),
    "pg.name.path": (NAME_PROBLEM_TEXTS["path"], "{name} 含有 {what}：不能含路径字符（/ \\ : * ? \" < > | ..）"),
    "pg.name.control": (NAME_PROBLEM_TEXTS["control"], "{name} 含有控制字符：作业名以字母或汉字开头，2-30 个字符，不含路径字符"),
    "pg.name.length": (NAME_PROBLEM_TEXTS["length"], "{name} 有 {count} 个字符：作业名为 2-30 个字符"),
    "pg.name.first": (NAME_PROBLEM_TEXTS["first"], "{name} 以 {first} 开头：作业名以字母或汉字开头"),
    "pg.name.char": (NAME_PROBLEM_TEXTS["char"], "{name} 含有 {char}：只能用字母、数字、“_”、“-”和汉字"),
    "pg.ask.keys": ("enter = ok, esc = cancel", "enter = 确定，esc = 取消"),
    "pg.ask.path_keys": ("a local path (a folder: the file goes into it); enter = ok, esc = cancel",
                         "本地路径（文件夹：文件放入其中）；enter = 确定，esc = 取消"),
    "pg.ask.new": ("New job on robot {robot}: name (Q1, Q1.JBP for a background job)", "机器人{robot}新建作业：名称（Q1；后台作业 Q1.JBP）"),
    "pg.ask.copy": ("Copy {name} as", "复制 {name} 为"),
    "pg.ask.rename": ("Rename {name} to", "重命名 {name} 为"),
    "pg.ask.export": ("Export {name} to", "导出 {name} 到"),
    "pg.ask.export_all": ("Export all jobs of robot {robot} to the folder", "导出机器人{robot}的全部作业到文件夹"),
    "pg.ask.export_file": ("Export {name} to", "导出 {name} 到"),
    "pg.ask.import": ("Import which local file as a job?", "导入哪个本地文件作为作业？"),
    "pg.ask.import_name": ("Import {path} as the job", "将 {path} 导入为作业"),
    "pg.path.nodir": ("{path} is not a folder", "{path} 不是文件夹"),
    "pg.confirm.delete": ("Delete job {name} of robot {robot}?", "删除机器人{robot}的作业 {name}？"),
    "pg.confirm.clear1": ("Delete ALL {n} jobs of robot {robot}?", "删除机器人{robot}的全部 {n} 个作业？"),
    "pg.confirm.clear2": ("Really delete all {n} jobs of robot {robot}? This cannot be undone.",
                          "确定删除机器人{robot}的全部 {n} 个作业？此操作无法撤销。"),
    "pg.confirm.overwrite_local": ("{path} exists. Overwrite the local file?", "{path} 已存在。覆盖本地文件？"),
    "pg.confirm.overwrite_all": ("{n} file(s) in {path} exist. Overwrite those that differ?", "{path} 中已有 {n} 个文件。覆盖不同的文件？"),
    "pg.confirm.overwrite_job": ("Robot {robot} has a job {name}. Replace it with the local file?", "机器人{robot}已有作业 {name}。用本地文件替换？"),
    "pg.files.title": ("Logs (newest {n}; n: 5/30/100) and configuration files: enter view, e export, esc back",
                       "日志（最新 {n} 个；n：5/30/100）和配置文件：enter 查看，e 导出，esc 返回"),
    "pg.files.none": ("reading the file lists...", "正在读取文件列表..."),
    "pg.files.log": ("log", "日志"),
    "pg.files.config": ("config", "配置"),
    "pg.files.failed": ("{path}: {why}", "{path}：{why}"),
    "pg.files.exported": ("exported {path} to {target} ({size} bytes)", "已导出 {path} 到 {target}（{size} 字节）"),
    "pg.viewer.keys": ("/ search, esc back", "/ 搜索，esc 返回"),
    "pg.act.new": ("Programs: new job", "程序：新建作业"),
    "pg.act.new.short": ("New", "新建"),
    "pg.act.copy": ("Programs: copy the job", "程序：复制作业"),
    "pg.act.copy.short": ("Copy", "复制"),
    "pg.act.rename": ("Programs: rename the job", "程序：重命名作业"),
    "pg.act.rename.short": ("Rename", "重命名"),
    "pg.act.delete": ("Programs: delete the job", "程序：删除作业"),
    "pg.act.delete.short": ("Delete", "删除"),
    "pg.act.main": ("Programs: set as main program", "程序：设为主程序"),
    "pg.act.main.short": ("Main", "主程序"),
    "pg.act.export": ("Programs: export the job to a local file", "程序：导出作业到本地文件"),
    "pg.act.export.short": ("Export", "导出"),
    "pg.act.import": ("Programs: import a local file as a job", "程序：导入本地文件为作业"),
    "pg.act.import.short": ("Import", "导入"),
    "pg.act.export_all": ("Programs: export all jobs of the robot to a folder", "程序：导出机器人全部作业到文件夹"),
    "pg.act.export_all.short": ("Export all", "全部导出"),
    "pg.act.files": ("Programs: logs and configuration files", "程序：日志和配置文件"),
    "pg.act.files.short": ("Logs", "日志"),
    "pg.act.robot": ("Programs: show the next robot's jobs", "程序：显示下一个机器人的作业"),
    "pg.act.robot.short": ("Robot", "机器人"),
    "pg.act.clear": ("Programs: delete all jobs of the robot", "程序：删除机器人全部作业"),
    "pg.act.clear.short": ("Clear all", "全部清空"),
    "pg.act.refresh": ("Programs: re-read the job list", "程序：重新读取作业列表"),
    "pg.act.refresh.short": ("Refresh", "刷新"),
    "pg.act.cancel": ("Programs: cancel the transfer", "程序：取消传输"),
    "pg.act.cancel.short": ("Cancel", "取消"),
}


def _register() -> None:
    for k, v in STRINGS.items():
        i18n.STRINGS.setdefault(k, v)
    for b in ProgramsPage.BINDINGS:
        long_id = b.description[: -len(".short")] if b.description.endswith(".short") else b.description
        i18n.ACTION_DESCRIPTIONS.setdefault(b.id, long_id)


_register()

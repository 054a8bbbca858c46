"""The jobs domain: the controller's job files (the Programs page, f4).

State: the job list per robot (0x5532 -> 0x5533, 0x5534 x N, 0x5535, parsed by
``protocol.jobfiles.parse_job_list``: a name listed twice or a bad MD5 stays, marked), the main
job per robot (0x3118 -> 0x3119, also pushed after 0x3117), the log and configuration file lists
(0x5542/0x5543, 0x5507/0x5508), the transfer in progress and the outcome of the last action.
The running job is the core's (``state.job`` while ``run_status`` is run or pause).

Intents (coroutines; each returns an :class:`Outcome` and leaves it in ``jobs_outcome``): create,
copy, rename, delete, set_main, clear_all, export_job, import_job, export_all, fetch (a log or a
configuration file's text), refresh. Rules, the same as the command line's (protocol.jobfiles):
names are checked before anything is sent; an action on the running job is refused before
sending; every management word gets no reply of its own, so each is confirmed by the next job
list, and a refusal the controller pushes meanwhile (0x2B03/0x2B04) is the outcome, with nothing
changed locally. Transfers use the file port (a connection of their own, protocol.filetransfer),
are verified by MD5 against the job list, show progress above 64 KiB and can be cancelled
(0x5525; the controller keeps its old file). A download whose MD5 differs is kept as
``<name>.partial``, never over the real file.
"""

from __future__ import annotations

import asyncio
import hashlib
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from protocol import jobfiles
from protocol.filetransfer import TransferError, download, upload
from protocol.jobfiles import JobFileProblem, JobRow
from protocol.models.jobs import propose_copy_name

from ..i18n import STRINGS as _I18N, t
from .base import Domain, Poll, num

#: Transfers larger than this show a progress figure (bytes, rate, time left).
PROGRESS_ABOVE = 64 * 1024
REFUSAL_WORDS = ("ERROR_CODE", "WARING_CODE")


@dataclass(frozen=True)
class Outcome:
    ok: bool
    text: str
    at: float = field(default_factory=time.monotonic)


@dataclass(frozen=True)
class Transfer:
    """A transfer in progress: ``what`` ("upload"/"download"), the job or file, bytes done of total."""

    what: str
    name: str
    done: int
    total: int
    started: float

    @property
    def rate(self) -> float:
        """Bytes per second so far."""
        dt = time.monotonic() - self.started
        return self.done / dt if dt > 0 else 0.0

    @property
    def left(self) -> float | None:
        r = self.rate
        return (self.total - self.done) / r if r > 0 else None


@dataclass
class JobsState:
    jobs_by_robot: dict[int, list[JobRow]] = field(default_factory=dict)
    jobs_problems: list[str] = field(default_factory=list)  # what was wrong with the last list
    jobs_listed_at: float | None = None  # monotonic time of the last complete list
    jobs_main: dict[int, str] = field(default_factory=dict)  # robot -> main job name ("" none)
    jobs_busy: str = ""  # the action in flight, in words ("" idle)
    jobs_outcome: Outcome | None = None
    jobs_transfer: Transfer | None = None
    jobs_logs: list[str] = field(default_factory=list)  # file port paths (log/logInfo.0)
    jobs_configs: list[str] = field(default_factory=list)  # file port paths (config/params.json)
    jobs_files_note: str = ""  # why a file list is empty or missing
    jobs_opened: tuple[int, str] | None = None  # (robot, job) last opened (0x3114) for the editor


class JobsDomain(Domain):
    NAME = "jobs"
    STATE = JobsState
    # While the Programs page is shown the list is re-read every 5 s (changes made by another tool
    # push nothing); in the background never.
    POLLS = {"joblist": Poll(fast=5.0, background=None)}

    def __init__(self, core) -> None:
        super().__init__(core)
        self._heard: list[str] | None = None  # refusals collected while an action is confirmed
        self._lock = asyncio.Lock()
        self._list_lock = asyncio.Lock()  # one 0x5532 in flight: its frames carry no request id
        self._transfer_task: asyncio.Task | None = None
        self._last_progress = 0.0
        self._cancelled = False  # the last transfer ended by the cancel key
        self._last_job: Any = None
        self._unsub = core.subscribe(self._core_changed)

    # ---------------------------------------------------------------- what the core calls
    def handlers(self):
        h = {}
        for name in REFUSAL_WORDS:
            h[self._code(name)] = self._refusal
        h[self._code("JOBFILE_MAINJOB_RESPOND")] = self._main_reply
        return h

    @staticmethod
    def _code(name: str) -> int:
        from protocol.catalog import CATALOG

        return CATALOG.code(name)

    async def sync(self) -> None:
        await self.refresh(quiet=True)

    async def poll(self, kind: str) -> None:
        if kind == "joblist" and not self._lock.locked() and not self._list_lock.locked():
            await self.refresh(quiet=True)

    def link_lost(self) -> None:
        self._heard = None

    # ---------------------------------------------------------------- inbound
    def _refusal(self, p: dict, _code: int, raw: Any) -> None:
        if self._heard is None or not isinstance(p, dict):
            return
        robot = num(p.get("robot"))
        if robot in (None, 0) or robot == self._action_robot:
            self._heard.append(str(p.get("data") or p.get("code") or "refused"))

    def _main_reply(self, p: dict, _code: int, _raw: Any) -> None:
        if not isinstance(p, dict):
            return
        robot = num(p.get("robot"), default=self.robot) or self.robot
        name = str(p.get("jobName", p.get("jobname", "")) or "")
        self._set_main(robot, name)

    def _set_main(self, robot: int, name: str) -> None:
        if self.state.jobs_main.get(robot) != name:
            self.state.jobs_main = {**self.state.jobs_main, robot: name}
            self.touch("jobs_main")

    def _core_changed(self, changed) -> None:
        # A job that starts or stops may have changed its file (a run writes nothing, but the
        # running mark must follow at once): the page repaints from the core's fields; the list is
        # re-read when the running job changes.
        if "job" in changed or "run_status" in changed:
            key = (self.core.state.job, self.core.state.run_status)
            if key != self._last_job and self.core.state.connected:
                self._last_job = key
                try:
                    asyncio.get_running_loop().create_task(self.refresh(quiet=True))
                except RuntimeError:
                    pass

    # ---------------------------------------------------------------- reading
    def rows(self, robot: int | None = None) -> list[JobRow]:
        return self.state.jobs_by_robot.get(robot or self.robot, [])

    def names(self, robot: int | None = None) -> set[str]:
        return {r.name for r in self.rows(robot)}

    def row(self, name: str, robot: int | None = None) -> JobRow | None:
        for r in self.rows(robot):
            if r.name == name:
                return r
        return None

    def robots(self) -> list[int]:
        n = self.core.state.robot_count or 0
        listed = sorted(self.state.jobs_by_robot)
        return sorted(set(listed) | set(range(1, n + 1))) or [1]

    def running(self, robot: int | None = None) -> str | None:
        """The job running (or paused) on ``robot``, as a file name stem, or None. The core knows
        the current robot's only."""
        s = self.core.state
        if (robot or self.robot) != s.robot or s.run_status not in (1, 2) or not s.job:
            return None
        return jobfiles.split_job_name(str(s.job))[0]

    def running_refusal(self, name: str | None, robot: int | None = None) -> str | None:
        """Why an action on ``name`` (None: on all jobs) must not be sent while a job runs."""
        run = self.running(robot)
        if run is None:
            return None
        if name is None or jobfiles.split_job_name(name)[0] == run:
            return t("jobs.running", name=run, robot=robot or self.robot)
        return None

    async def refresh(self, quiet: bool = False) -> bool:
        """Re-read the job list (and the main job of every robot listed). False: no answer."""
        async with self._list_lock:
            return await self._refresh(quiet)

    async def _refresh(self, quiet: bool) -> bool:
        reply = await self.ask("JOBFILE_LIST_INQUIRE", None, timeout=10.0)
        if not isinstance(reply, dict):
            if not quiet:
                self._outcome(False, t("jobs.no_list"))
            return False
        by_robot, problems = jobfiles.parse_job_list(reply)
        self.state.jobs_by_robot = by_robot
        self.touch("jobs_by_robot")
        self.set("jobs_problems", problems)
        self.set("jobs_listed_at", time.monotonic())
        for robot in sorted(by_robot) or [self.robot]:
            main = await self.ask("JOBFILE_MAINJOB_", {"robot": robot}, timeout=2.0)
            if isinstance(main, dict):
                self._set_main(robot, str(main.get("jobName", main.get("jobname", "")) or ""))
        self.flush()
        return True

    # ---------------------------------------------------------------- management
    def _outcome(self, ok: bool, text: str) -> "Outcome":
        """The last action's result, in the current language (``text`` comes through ``t``)."""
        out = Outcome(ok, text)
        self.set("jobs_outcome", out)
        self.flush()
        return out

    async def _act(self, robot: int, busy: str, word: str, payload: dict, confirmed) -> Outcome:
        """Send ``word`` (no reply of its own), then the list: the controller's refusal heard
        meanwhile, or ``confirmed(names)``: does the new list show it done?"""
        if self._lock.locked():
            return self._outcome(False, t("jobs.busy", what=self.state.jobs_busy))
        if not self.core.state.connected:
            return self._outcome(False, t("jobs.offline"))
        async with self._lock:
            self._action_robot = robot
            self.set("jobs_busy", busy)
            self.flush()
            self._heard = []
            try:
                await self.ask(word, payload)
                listed = await self.refresh(quiet=True)
                heard, self._heard = self._heard or [], None
            finally:
                self._heard = None
                self.set("jobs_busy", "")
            if heard:
                return self._outcome(False, t("jobs.refused", what=busy, why="; ".join(heard)))
            if not listed:
                return self._outcome(False, t("jobs.unconfirmed", what=busy))
            if not confirmed(self.names(robot)):
                return self._outcome(False, t("jobs.not_shown", what=busy))
            return self._outcome(True, t("jobs.done", what=busy))

    _action_robot = 1

    def _check(self, robot: int, *names: str | None) -> str | None:
        for n in names:
            why = self.running_refusal(n, robot)
            if why:
                return why
        return None

    async def create(self, text: str, robot: int | None = None) -> Outcome:
        robot = robot or self.robot
        try:
            stem, suffix = jobfiles.new_name(text)
        except JobFileProblem as exc:
            return self._outcome(False, str(exc))
        fname = jobfiles.file_name(stem, suffix)
        if fname in self.names(robot):
            return self._outcome(False, t("jobs.taken", robot=robot, name=fname))
        from protocol.models.jobs import create_time

        return await self._act(robot, t("jobs.do.create", name=fname), "JOBFILE_CREATE",
                               {"robot": robot, "jobName": jobfiles.word_name(stem, suffix), "time": create_time()},
                               lambda names: fname in names)

    def propose_copy(self, name: str, robot: int | None = None) -> str:
        stem, suffix = jobfiles.split_job_name(name)
        taken = {jobfiles.split_job_name(n)[0] for n in self.names(robot)}
        return propose_copy_name(stem, taken) + (suffix if suffix != ".JBR" else "")

    async def copy(self, old: str, new: str, robot: int | None = None) -> Outcome:
        robot = robot or self.robot
        try:
            o = jobfiles.existing_name(old)
            n = jobfiles.new_name(new)
        except JobFileProblem as exc:
            return self._outcome(False, str(exc))
        n = (n[0], o[1])  # a copy keeps the suffix
        of, nf = jobfiles.file_name(*o), jobfiles.file_name(*n)
        if of not in self.names(robot):
            return self._outcome(False, t("jobs.missing", robot=robot, name=of))
        if nf in self.names(robot):
            return self._outcome(False, t("jobs.taken", robot=robot, name=nf))
        return await self._act(robot, t("jobs.do.copy", old=of, new=nf), "JOBFILE_COPY",
                               {"robot": robot, "oldjobName": jobfiles.word_name(*o), "newjobName": jobfiles.word_name(*n)},
                               lambda names: nf in names)

    async def rename(self, old: str, new: str, robot: int | None = None) -> Outcome:
        robot = robot or self.robot
        try:
            o = jobfiles.existing_name(old)
            n = jobfiles.new_name(new)
        except JobFileProblem as exc:
            return self._outcome(False, str(exc))
        n = (n[0], o[1])
        of, nf = jobfiles.file_name(*o), jobfiles.file_name(*n)
        why = self._check(robot, of)
        if why:
            return self._outcome(False, why)
        if of not in self.names(robot):
            return self._outcome(False, t("jobs.missing", robot=robot, name=of))
        if nf in self.names(robot):
            return self._outcome(False, t("jobs.taken", robot=robot, name=nf))
        return await self._act(robot, t("jobs.do.rename", old=of, new=nf), "JOBFILE_RENAME",
                               {"robot": robot, "lastname": jobfiles.word_name(*o), "newname": jobfiles.word_name(*n)},
                               lambda names: nf in names and of not in names)

    async def delete(self, name: str, robot: int | None = None) -> Outcome:
        robot = robot or self.robot
        try:
            o = jobfiles.existing_name(name)
        except JobFileProblem as exc:
            return self._outcome(False, str(exc))
        of = jobfiles.file_name(*o)
        why = self._check(robot, of)
        if why:
            return self._outcome(False, why)
        if of not in self.names(robot):
            return self._outcome(False, t("jobs.missing", robot=robot, name=of))
        return await self._act(robot, t("jobs.do.delete", name=of), "JOBFILE_DELETE",
                               {"robot": robot, "jobfilename": jobfiles.word_name(*o)},
                               lambda names: of not in names)

    async def clear_all(self, robot: int | None = None) -> Outcome:
        robot = robot or self.robot
        why = self._check(robot, None)
        if why:
            return self._outcome(False, why)
        if robot != self.robot:
            # 0x3116 clears the *current* robot's jobs: never another robot's by surprise
            return self._outcome(False, t("jobs.clear_other", current=self.robot, robot=robot))
        return await self._act(robot, t("jobs.do.clear", robot=robot), "JOBFILE_EMPTY", {"robot": robot},
                               lambda names: not names)

    async def set_main(self, name: str, robot: int | None = None) -> Outcome:
        robot = robot or self.robot
        try:
            stem, suffix = jobfiles.existing_name(name)
        except JobFileProblem as exc:
            return self._outcome(False, str(exc))
        fname = jobfiles.file_name(stem, suffix)
        if fname not in self.names(robot):
            return self._outcome(False, t("jobs.missing", robot=robot, name=fname))
        out = await self._act(robot, t("jobs.do.main", name=fname), "JOBFILE_MAINJOB_SET", {"robot": robot, "jobName": stem},
                              lambda names: True)
        if not out.ok:
            return out
        main = self.state.jobs_main.get(robot, "")
        if jobfiles.split_job_name(main)[0] != stem:
            return self._outcome(False, t("jobs.main_not", main=main or "-", name=stem))
        return out

    async def open_job(self, name: str, robot: int | None = None) -> Outcome:
        """0x3114 (later edits apply to it) and remember it for the program editor."""
        robot = robot or self.robot
        try:
            stem, suffix = jobfiles.existing_name(name)
        except JobFileProblem as exc:
            return self._outcome(False, str(exc))
        self.queue("JOBFILE_OPEN", {"robot": robot, "jobName": jobfiles.word_name(stem, suffix)})
        self.set("jobs_opened", (robot, jobfiles.file_name(stem, suffix)))
        self.flush()
        return Outcome(True, t("jobs.opened", name=jobfiles.file_name(stem, suffix)))

    # ---------------------------------------------------------------- transfers
    @property
    def transferring(self) -> bool:
        return self._transfer_task is not None and not self._transfer_task.done()

    def cancel_transfer(self) -> bool:
        """The cancel key: abort the transfer in progress (0x5525); both sides stay as they were."""
        if self.transferring:
            self._cancelled = True
            self._transfer_task.cancel()
            return True
        return False

    def _progress(self, what: str, name: str, started: float):
        def cb(done: int, total: int) -> None:
            if total <= PROGRESS_ABOVE:
                return
            now = time.monotonic()
            if done < total and now - self._last_progress < 0.1:
                return  # 10 updates a second are plenty for a figure
            self._last_progress = now
            self.set("jobs_transfer", Transfer(what, name, done, total, started))
            self.flush()

        return cb

    async def _run_transfer(self, coro_fn, what: str, name: str):
        """Run one file port transfer as a cancellable task; TransferError/cancel come back as raised."""
        started = time.monotonic()
        self._cancelled = False
        self._transfer_task = asyncio.ensure_future(coro_fn(self._progress(what, name, started)))
        try:
            return await self._transfer_task
        finally:
            self._transfer_task = None
            self.set("jobs_transfer", None)
            self.flush()

    async def _download(self, path: str, what: str):
        host = self.core.host
        return await self._run_transfer(
            lambda progress: download(host, self.core.file_port, path, timeout=5.0, progress=progress), "download", what)

    async def export_job(self, name: str, target: Path, robot: int | None = None) -> Outcome:
        """Download job ``name`` to ``target`` (the page asked before overwriting); MD5 verified
        against the job list, a mismatch kept as ``<target>.partial``."""
        robot = robot or self.robot
        if self._lock.locked():
            return self._outcome(False, t("jobs.busy", what=self.state.jobs_busy))
        async with self._lock:
            self.set("jobs_busy", t("jobs.do.export", name=name))
            try:
                return await self._export_one(name, Path(target), robot)
            finally:
                self.set("jobs_busy", "")
                self.flush()

    async def _export_one(self, name: str, target: Path, robot: int) -> Outcome:
        row = self.row(name, robot)
        try:
            data = await self._download(jobfiles.job_path(robot, name), name)
        except asyncio.CancelledError:
            return self._outcome(False, t("jobs.export.cancelled", name=name))
        except TransferError as exc:
            return self._outcome(False, t("jobs.export.failed", name=name, why=exc))
        md5 = hashlib.md5(data).hexdigest()
        want = row.md5 if row is not None else ""
        try:
            if want and md5 != want.lower():
                partial = target.with_name(target.name + ".partial")
                jobfiles.write_atomic(partial, data)
                return self._outcome(False, t("jobs.export.md5", name=name, got=md5[:8], want=want[:8], partial=partial.name))
            jobfiles.write_atomic(target, data)
        except OSError as exc:
            return self._outcome(False, t("jobs.write_failed", path=target, why=exc.strerror or exc))
        return self._outcome(True, t("jobs.exported", name=name, path=target, size=len(data), md5=md5[:8]))

    async def export_all(self, folder: Path, robot: int | None = None, overwrite: bool = False) -> Outcome:
        """Every job of ``robot`` into ``folder``; files that exist and differ are kept unless ``overwrite``."""
        robot = robot or self.robot
        if self._lock.locked():
            return self._outcome(False, t("jobs.busy", what=self.state.jobs_busy))
        folder = Path(folder)
        rows = [r for r in self.rows(robot) if jobfiles.safe_local_name(r.name)]
        async with self._lock:
            done = bad = same = 0
            try:
                for r in rows:
                    self.set("jobs_busy", t("jobs.do.export_all", n=done + bad + same + 1, total=len(rows)))
                    target = folder / r.name
                    if target.is_file() and r.md5 and hashlib.md5(target.read_bytes()).hexdigest() == r.md5.lower():
                        same += 1
                        continue
                    if target.exists() and not overwrite:
                        bad += 1
                        continue
                    out = await self._export_one(r.name, target, robot)
                    if self._cancelled:
                        return self._outcome(False, t("jobs.export_all.cancelled", n=done))
                    done += out.ok
                    bad += not out.ok
            finally:
                self.set("jobs_busy", "")
        return self._outcome(bad == 0, t("jobs.exported_all", robot=robot, n=done, path=folder, same=same, bad=bad))

    async def import_job(self, name: str, data: bytes, robot: int | None = None) -> Outcome:
        """Upload ``data`` as job ``name`` (the page checked the file and asked before replacing a
        job), then check the job list's MD5 equals the file's."""
        robot = robot or self.robot
        why = self._check(robot, name)
        if why:
            return self._outcome(False, why)
        problem = jobfiles.job_bytes_problem(name, data)
        if problem:
            return self._outcome(False, problem)
        if self._lock.locked():
            return self._outcome(False, t("jobs.busy", what=self.state.jobs_busy))
        host = self.core.host
        md5 = hashlib.md5(data).hexdigest()
        async with self._lock:
            self.set("jobs_busy", t("jobs.do.import", name=name))
            try:
                await self._run_transfer(lambda progress: upload(host, self.core.file_port, jobfiles.job_path(robot, name), data,
                                                                 timeout=5.0, progress=progress), "upload", name)
            except asyncio.CancelledError:
                self.set("jobs_busy", "")
                await self.refresh(quiet=True)
                row = self.row(name, robot)
                if row is not None and row.md5.lower() == md5:
                    # the cancel came after the last byte and the finish: the controller has it all
                    return self._outcome(True, t("jobs.import.too_late", name=name, size=len(data), md5=md5[:8]))
                return self._outcome(False, t("jobs.import.cancelled", name=name))
            except TransferError as exc:
                self.set("jobs_busy", "")
                await self.refresh(quiet=True)
                return self._outcome(False, t("jobs.import.failed", name=name, why=exc))
            finally:
                self.set("jobs_busy", "")
            listed = await self.refresh(quiet=True)
        row = self.row(name, robot)
        if not listed or row is None:
            return self._outcome(False, t("jobs.import.unlisted", name=name))
        if row.md5.lower() != md5:
            return self._outcome(False, t("jobs.import.md5", name=name, got=row.md5[:8] or "-", want=md5[:8]))
        return self._outcome(True, t("jobs.imported", name=name, size=len(data), md5=md5[:8]))

    # ---------------------------------------------------------------- logs and configuration files
    async def load_files(self, logs: int = 30) -> None:
        """The log (newest ``logs``: 5, 30 or 100) and configuration file lists, as file port paths."""
        note = []
        reply = await self.ask("LOGFILE_LIST_INQUIRE", {"num": logs}, timeout=3.0)
        if isinstance(reply, dict):
            base = str(reply.get("absolutepath") or "log/").lstrip("/")
            base = base if base.endswith("/") else base + "/"
            names = reply.get("logfilelist") or []
            self.set("jobs_logs", [base + str(n) for n in names if isinstance(n, str) and n])
        else:
            note.append(t("jobs.no_logs"))
        reply = await self.ask("CONFIG_FILE_INQUIRY", {}, timeout=3.0)
        if isinstance(reply, dict):
            names = reply.get("filelist") or []
            self.set("jobs_configs", ["config/" + str(n).lstrip("/") for n in names if isinstance(n, str) and n])
        else:
            note.append(t("jobs.no_configs"))
        self.set("jobs_files_note", "; ".join(note))
        self.flush()

    async def fetch(self, path: str) -> tuple[bytes | None, str]:
        """A log or configuration file's bytes over the file port: (data, "") or (None, why)."""
        if self.transferring:
            return None, t("jobs.transfer_busy")
        try:
            return await self._download(path, path.rsplit("/", 1)[-1]), ""
        except asyncio.CancelledError:
            return None, t("jobs.cancelled")
        except TransferError as exc:
            return None, str(exc)


__all__ = ["JobsDomain", "JobsState", "Outcome", "PROGRESS_ABOVE", "Transfer"]


STRINGS: dict[str, tuple[str, str]] = {
    "jobs.no_list": ("the controller did not send the job list", "控制器未发送作业列表"),
    "jobs.busy": ("busy: {what}", "忙：{what}"),
    "jobs.offline": ("not connected to the controller: nothing sent", "未连接控制器：未发送"),
    "jobs.refused": ("{what}: the controller refused: {why}", "{what}：控制器拒绝：{why}"),
    "jobs.unconfirmed": ("{what}: sent, but the job list did not come to confirm it", "{what}：已发送，但未收到作业列表确认"),
    "jobs.not_shown": ("{what}: the job list does not show it done", "{what}：作业列表未显示已完成"),
    "jobs.done": ("{what}: done", "{what}：完成"),
    "jobs.taken": ("robot {robot} already has a job {name}", "机器人{robot}已有作业 {name}"),
    "jobs.missing": ("robot {robot} has no job {name}", "机器人{robot}没有作业 {name}"),
    "jobs.running": ("job {name} is running on robot {robot}: stop it first", "机器人{robot}正在运行作业 {name}：请先停止"),
    "jobs.clear_other": ("clear all works on the current robot ({current}): select robot {robot} first (ctrl+o)",
                         "清空仅作用于当前机器人（{current}）：请先选择机器人{robot}（ctrl+o）"),
    "jobs.main_not": ("the controller's main job is {main}, not {name}", "控制器的主程序是 {main}，不是 {name}"),
    "jobs.do.create": ("create {name}", "新建 {name}"),
    "jobs.do.copy": ("copy {old} to {new}", "复制 {old} 为 {new}"),
    "jobs.do.rename": ("rename {old} to {new}", "重命名 {old} 为 {new}"),
    "jobs.do.delete": ("delete {name}", "删除 {name}"),
    "jobs.do.clear": ("clear all jobs of robot {robot}", "清空机器人{robot}的全部作业"),
    "jobs.do.main": ("set {name} as main", "设 {name} 为主程序"),
    "jobs.do.export": ("export {name}", "导出 {name}"),
    "jobs.do.export_all": ("export all: {n} of {total}", "全部导出：{n}/{total}"),
    "jobs.do.import": ("import {name}", "导入 {name}"),
    "jobs.export.cancelled": ("export of {name} cancelled: nothing written", "已取消导出 {name}：未写入"),
    "jobs.export.failed": ("export of {name} failed: {why}", "导出 {name} 失败：{why}"),
    "jobs.export.md5": ("{name}: MD5 {got} is not the list's {want}: kept as {partial}, nothing overwritten",
                        "{name}：MD5 {got} 与列表的 {want} 不符：保存为 {partial}，未覆盖"),
    "jobs.write_failed": ("cannot write {path}: {why}", "无法写入 {path}：{why}"),
    "jobs.exported": ("exported {name} to {path} ({size} bytes, MD5 {md5} verified)", "已导出 {name} 到 {path}（{size} 字节，MD5 {md5} 已校验）"),
    "jobs.export_all.cancelled": ("export all cancelled after {n} job(s)", "全部导出已取消（已导出 {n} 个）"),
    "jobs.exported_all": ("robot {robot}: {n} exported to {path}, {same} already up to date, {bad} not written",
                          "机器人{robot}：{n} 个已导出到 {path}，{same} 个已是最新，{bad} 个未写入"),
    "jobs.import.cancelled": ("import of {name} cancelled: the controller keeps {name} as it was",
                              "已取消导入 {name}：控制器上的 {name} 保持原样"),
    "jobs.import.too_late": ("the cancel came too late: {name} was already imported ({size} bytes, MD5 {md5} verified)",
                             "取消太晚：{name} 已导入（{size} 字节，MD5 {md5} 已校验）"),
    "jobs.import.failed": ("import of {name} failed: {why}", "导入 {name} 失败：{why}"),
    "jobs.import.unlisted": ("{name} uploaded but not in the job list", "{name} 已上传但不在作业列表中"),
    "jobs.import.md5": ("{name}: the job list shows MD5 {got}, the file is {want}: not verified",
                        "{name}：作业列表的 MD5 为 {got}，文件为 {want}：校验失败"),
    "jobs.imported": ("imported {name} ({size} bytes, MD5 {md5} verified)", "已导入 {name}（{size} 字节，MD5 {md5} 已校验）"),
    "jobs.no_logs": ("no log list from the controller", "控制器未返回日志列表"),
    "jobs.no_configs": ("no configuration file list from the controller", "控制器未返回配置文件列表"),
    "jobs.transfer_busy": ("another transfer is running", "另一个传输正在进行"),
    "jobs.cancelled": ("cancelled", "已取消"),
    "jobs.opened": ("opened {name}", "已打开 {name}"),
}
for _k, _v in STRINGS.items():
    _I18N.setdefault(_k, _v)

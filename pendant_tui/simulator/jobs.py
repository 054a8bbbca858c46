"""Job files of the simulated controller: store, management, editing and the job list.

Job files live per robot under ``<state_dir>/job/R1/`` .. ``R4/`` as ``NAME.JBR`` (main),
``.JBP`` (local background) or ``.JBPG`` (global background), in the text format of
:mod:`pendant_tui.simulator.jobfile` (docs/job-format.md). Every change is written to disk at
once, so a download (port 5000) and the MD5 in the job list always describe the same bytes.

Behaviour the spec leaves open (documented in docs/job-format.md):
- Management and edit words get no reply of their own; a refusal (no such job, name taken, bad
  name, job running) pushes an error message naming the job. The pendant re-reads the list
  (0x5532, whose MD5s change with every edit) or downloads the file to see the result.
- Edits (0x3121-0x3127) apply to the robot's open job (0x3114 open, 0x3113 create opens too).
- Line numbers count from ``NOP`` = 1; an insert at ``pos`` makes the new instruction line
  ``pos`` (clamped between NOP and END).
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import re
import time
from pathlib import Path
from typing import Any

from . import refusals as codes
from .jobfile import Job, JobFormatError, coerce_var, normalize, var_type
from .refusals import Refusal, guard, request_robot
from .registry import handles

log = logging.getLogger("pendant.sim.jobs")

SUFFIXES = ("JBR", "JBP", "JBPG")
MAX_ROBOTS = 4
LIST_CHUNK = 10
_NAME_RE = re.compile(r"^[A-Za-z0-9_\-\u4e00-\u9fff]{1,32}$")


class JobError(Refusal):
    """A refused job operation; ``en``/``zh`` are the operator texts, ``code`` the message code."""

    code = codes.JOB_REFUSED


def split_name(name: Any, suffix: Any = None) -> tuple[str, str]:
    """``"Q1"`` / ``"Q1.JBP"`` (+ optional suffix field) -> (``"Q1"``, ``"JBP"``); refuses bad names."""
    text = str(name or "").strip()
    sfx = str(suffix or "").strip().lstrip(".").upper()
    base, dot, ext = text.rpartition(".")
    if dot and ext.upper() in SUFFIXES:
        text, sfx = base, ext.upper()
    if not sfx:
        sfx = "JBR"
    if sfx not in SUFFIXES:
        raise JobError(f"unknown job file suffix .{sfx} (use JBR, JBP or JBPG)", f"未知作业文件后缀 .{sfx}", codes.JOB_BAD_NAME)
    if not _NAME_RE.match(text):
        raise JobError(
            f"invalid job name {text!r}: 1-32 letters, digits, '_' or '-'",
            f"作业文件名 {text!r} 无效",
            codes.JOB_BAD_NAME,
        )
    return text, sfx


def md5_hex(data: bytes) -> str:
    return hashlib.md5(data).hexdigest()


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


class JobStore:
    """Job files of all robots plus the open/main job per robot."""

    def __init__(self, state_dir: Path | str):
        self.root = Path(state_dir) / "job"
        self.root.mkdir(parents=True, exist_ok=True)
        self.open_job: dict[int, tuple[str, str]] = {}  # robot -> (name, suffix)
        self._cache: dict[Path, tuple[tuple[int, int], Job]] = {}  # path -> ((mtime_ns, size), job)
        self._md5: dict[Path, tuple[tuple[int, int], str]] = {}  # path -> ((mtime_ns, size), MD5)
        self.main_job: dict[int, str] = {}
        meta = self.root / "mainjob.json"
        if meta.exists():
            try:
                self.main_job = {int(k): str(v) for k, v in json.loads(meta.read_text("utf-8")).items()}
            except (ValueError, OSError, AttributeError):
                self.main_job = {}

    # --- paths and files
    def robot_dir(self, robot: int) -> Path:
        return self.root / f"R{robot}"

    def path(self, robot: int, name: str, suffix: str = "JBR") -> Path:
        return self.robot_dir(robot) / f"{name}.{suffix}"

    def exists(self, robot: int, name: str, suffix: str = "JBR") -> bool:
        return self.path(robot, name, suffix).is_file()

    def files(self, robot: int) -> list[Path]:
        d = self.robot_dir(robot)
        if not d.is_dir():
            return []
        return sorted(
            (p for p in d.iterdir() if p.is_file() and p.suffix.lstrip(".").upper() in SUFFIXES),
            key=lambda p: p.name,
        )

    def listing(self, robot: int) -> list[dict]:
        """The job list entries: name, MD5, and (beyond the spec's example) size and file time."""
        out = []
        for p in self.files(robot):
            try:
                st = p.stat()
            except OSError:
                continue  # deleted meanwhile
            stamp = (st.st_mtime_ns, st.st_size)
            hit = self._md5.get(p)
            if hit is None or hit[0] != stamp:
                try:
                    hit = (stamp, md5_hex(p.read_bytes()))
                except OSError:
                    continue
                self._md5[p] = hit
            out.append({
                "name": p.name,
                "MD5": hit[1],
                "size": st.st_size,
                "time": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(st.st_mtime)),
            })
        return out

    def load(self, robot: int, name: str, suffix: str = "JBR") -> Job:
        p = self.path(robot, name, suffix)
        try:
            st = p.stat()
            mtime = (st.st_mtime_ns, st.st_size)  # an upload replaces the file: both change
        except OSError:
            raise JobError(f"job {name} does not exist (robot {robot})", f"作业文件 {name} 不存在", codes.JOB_NOT_FOUND) from None
        hit = self._cache.get(p)
        if hit and hit[0] == mtime:
            return hit[1]
        try:
            job = Job.from_bytes(p.read_bytes(), name=name, robot=robot, suffix=suffix)
        except JobFormatError as exc:
            raise JobError(f"job {name} cannot be read: {exc}", f"作业文件 {name} 格式错误: {exc}", codes.JOB_UNREADABLE) from None
        job.name, job.robot, job.suffix = name, robot, suffix
        self._cache[p] = (mtime, job)
        return job

    def save(self, job: Job) -> None:
        p = self.path(job.robot, job.name, job.suffix)
        _atomic_write(p, job.to_bytes())
        st = p.stat()
        self._cache[p] = ((st.st_mtime_ns, st.st_size), job)

    def _save_meta(self) -> None:
        _atomic_write(self.root / "mainjob.json", json.dumps(self.main_job, sort_keys=True).encode())

    # --- management
    def create(self, robot: int, name: str, suffix: str = "JBR", created: str = "") -> Job:
        if self.exists(robot, name, suffix):
            raise JobError(f"job {name} already exists (robot {robot})", f"作业文件 {name} 已存在", codes.JOB_EXISTS)
        job = Job(name=name, robot=robot, suffix=suffix, created=created)
        self.save(job)
        self.open_job[robot] = (name, suffix)
        return job

    def delete(self, robot: int, name: str, suffix: str = "JBR") -> None:
        p = self.path(robot, name, suffix)
        if not p.is_file():
            raise JobError(f"job {name} does not exist (robot {robot})", f"作业文件 {name} 不存在", codes.JOB_NOT_FOUND)
        p.unlink()
        self._cache.pop(p, None)
        if self.open_job.get(robot) == (name, suffix):
            self.open_job.pop(robot)
        if self.main_job.get(robot) == name:
            self.main_job[robot] = ""
            self._save_meta()

    def rename(self, robot: int, old: str, new: str, suffix: str = "JBR") -> None:
        src, dst = self.path(robot, old, suffix), self.path(robot, new, suffix)
        if not src.is_file():
            raise JobError(f"job {old} does not exist (robot {robot})", f"作业文件 {old} 不存在", codes.JOB_NOT_FOUND)
        if dst.exists():
            raise JobError(f"job {new} already exists (robot {robot})", f"作业文件 {new} 已存在", codes.JOB_EXISTS)
        job = self.load(robot, old, suffix)
        job.name = new
        self.save(job)
        src.unlink()
        self._cache.pop(src, None)
        if self.open_job.get(robot) == (old, suffix):
            self.open_job[robot] = (new, suffix)
        if self.main_job.get(robot) == old:
            self.main_job[robot] = new
            self._save_meta()

    def copy(self, robot: int, old: str, new: str, suffix: str = "JBR") -> None:
        if self.exists(robot, new, suffix):
            raise JobError(f"job {new} already exists (robot {robot})", f"作业文件 {new} 已存在", codes.JOB_EXISTS)
        job = self.load(robot, old, suffix)
        copy = Job.from_text(job.to_text(), name=new, robot=robot, suffix=suffix)
        copy.name = new
        self.save(copy)

    def clear(self, robot: int) -> int:
        n = 0
        for p in self.files(robot):
            p.unlink()
            self._cache.pop(p, None)
            n += 1
        self.open_job.pop(robot, None)
        if self.main_job.get(robot):
            self.main_job[robot] = ""
            self._save_meta()
        return n

    def set_main(self, robot: int, name: str) -> None:
        if name and not any(self.exists(robot, name, s) for s in SUFFIXES):
            raise JobError(f"job {name} does not exist (robot {robot})", f"作业文件 {name} 不存在", codes.JOB_NOT_FOUND)
        self.main_job[robot] = name
        self._save_meta()

    def open(self, robot: int, name: str, suffix: str = "JBR") -> Job:
        job = self.load(robot, name, suffix)
        self.open_job[robot] = (name, suffix)
        return job

    def current(self, robot: int) -> Job:
        if robot not in self.open_job:
            raise JobError(f"no job is open on robot {robot}: open one first", f"机器人{robot}未打开作业文件", codes.JOB_NOT_OPEN)
        name, suffix = self.open_job[robot]
        return self.load(robot, name, suffix)


def store(sim) -> JobStore:
    """The simulator's job store (created on first use, in ``sim.state_dir``)."""
    st = getattr(sim, "_job_store", None)
    if st is None:
        st = JobStore(sim.state_dir)
        sim._job_store = st
    return st


# ------------------------------------------------------------------------------------- helpers


def refuse(sim, robot: int, exc: JobError) -> None:
    sim.message("error", exc.code, exc.en, exc.zh, robot=robot)


def _robot(sim, req) -> int:
    """The request's robot; without a ``robot`` field (0x3121 has none) the current robot."""
    return request_robot(sim, req, JobError, codes.JOB_NO_ROBOT)


def robot_count(sim) -> int:
    robots = getattr(sim, "robots", None)
    try:
        n = len(robots) if robots is not None else 1
    except TypeError:
        n = 1
    return max(1, min(MAX_ROBOTS, n))


def _get(req, *keys: str, default: Any = None) -> Any:
    for k in keys:
        v = req.get(k)
        if v is not None:
            return v
    # case-insensitive fallback: clients drift between jobName / jobname / JobName
    if isinstance(req.payload, dict):
        lower = {str(k).lower(): v for k, v in req.payload.items()}
        for k in keys:
            if k.lower() in lower:
                return lower[k.lower()]
    return default


def _suffix(req) -> Any:
    return _get(req, "suffixname", "suffix")


def is_running(sim, robot: int) -> bool:
    from . import runner

    return runner.is_running(sim, robot)


def _guard_not_running(sim, robot: int, name: str | None = None) -> None:
    from . import runner

    running = runner.running_job(sim, robot)
    if running is not None and (name is None or running == name):
        raise JobError(
            f"job {running} is running on robot {robot}: stop it before changing it",
            f"机器人{robot}正在运行作业 {running}，请先停止",
            codes.JOB_RUNNING,
        )


#: Turn a JobError into an error message (the operator sees why); never a traceback.
_guarded = guard(JobError, refuse)


# ----------------------------------------------------------------------------- management words


@handles("JOBFILE_CREATE")
@_guarded
def _create(sim, req):
    robot = _robot(sim, req)
    name, sfx = split_name(_get(req, "jobName", "jobname", "name"), _suffix(req))
    store(sim).create(robot, name, sfx, created=str(_get(req, "time", default="") or ""))
    log.info("robot %d: job %s.%s created", robot, name, sfx)


@handles("JOBFILE_OPEN")
@_guarded
def _open(sim, req):
    robot = _robot(sim, req)
    name, sfx = split_name(_get(req, "jobName", "jobname", "name"), _suffix(req))
    store(sim).open(robot, name, sfx)


@handles("JOBFILE_DELETE")
@_guarded
def _delete(sim, req):
    robot = _robot(sim, req)
    name, sfx = split_name(_get(req, "jobfilename", "jobName", "jobname", "name"), _suffix(req))
    _guard_not_running(sim, robot, name)
    store(sim).delete(robot, name, sfx)
    log.info("robot %d: job %s.%s deleted", robot, name, sfx)


@handles("JOBFILE_RENAME")
@_guarded
def _rename(sim, req):
    robot = _robot(sim, req)
    old, sfx = split_name(_get(req, "lastname", "oldname", "oldjobName"), _suffix(req))
    new, _ = split_name(_get(req, "newname", "newjobName"), sfx)
    _guard_not_running(sim, robot, old)
    store(sim).rename(robot, old, new, sfx)
    log.info("robot %d: job %s.%s renamed to %s", robot, old, sfx, new)


@handles("JOBFILE_COPY")
@_guarded
def _copy(sim, req):
    robot = _robot(sim, req)
    old, sfx = split_name(_get(req, "oldjobName", "oldjobname", "lastname"), _suffix(req))
    new, _ = split_name(_get(req, "newjobName", "newjobname", "newname"), sfx)
    store(sim).copy(robot, old, new, sfx)
    log.info("robot %d: job %s.%s copied to %s", robot, old, sfx, new)


@handles("JOBFILE_EMPTY")
@_guarded
def _empty(sim, req):
    robot = _robot(sim, req)
    _guard_not_running(sim, robot)
    n = store(sim).clear(robot)
    sim.message("info", codes.JOBS_DELETED, f"{n} job files of robot {robot} deleted", f"已删除机器人{robot}的{n}个作业文件", robot=robot)


def _main_payload(sim, robot: int) -> dict:
    return {"robot": robot, "jobName": store(sim).main_job.get(robot, "")}


@handles("JOBFILE_MAINJOB_SET")
@_guarded
def _main_set(sim, req):
    robot = _robot(sim, req)
    raw = _get(req, "jobName", "jobname", default="") or ""
    name = split_name(raw)[0] if str(raw).strip() else ""
    store(sim).set_main(robot, name)
    log.info("robot %d: main job %s", robot, name or "(none)")
    sim.push("JOBFILE_MAINJOB_RESPOND", _main_payload(sim, robot))


@handles("JOBFILE_MAINJOB_")
@_guarded
def _main_inquire(sim, req):
    robot = _robot(sim, req)
    sim.reply(req, "JOBFILE_MAINJOB_RESPOND", _main_payload(sim, robot))


# ------------------------------------------------------------------------------------ the list


@handles("JOBFILE_LIST_INQUIRE")
def _list(sim, req):
    st = store(sim)
    n = robot_count(sim)
    per_robot = [st.listing(r) for r in range(1, n + 1)]
    sim.reply(
        req,
        "JOBFILE_SUM_RESPOND",
        {
            "absolutepath": [f"/job/R{r}/" for r in range(1, n + 1)],
            "jobfilenum": [len(x) for x in per_robot],
        },
    )
    for r, files in enumerate(per_robot, 1):
        for i in range(0, len(files), LIST_CHUNK):
            part = files[i : i + LIST_CHUNK]
            sim.reply(req, "JOBFILE_LIST_RESPOND", {"robot": r, "listnum": len(part), "jobfilelist": part})
    sim.reply(req, "JOBFILE_LIST_FINISH", {})


# ------------------------------------------------------------------------------------- editing


def _pos(req) -> int:
    v = _get(req, "pos", "line", "num")
    try:
        return int(float(v))
    except (TypeError, ValueError):
        raise JobError("the edit has no line number 'pos'", "缺少行号 pos", codes.JOB_BAD_EDIT) from None


def _cmd(req) -> dict:
    cmd = _get(req, "cmd", "instruction")
    if isinstance(cmd, str):
        try:
            cmd = json.loads(cmd)
        except json.JSONDecodeError:
            raise JobError("'cmd' is not instruction JSON", "指令格式错误", codes.JOB_BAD_EDIT) from None
    if isinstance(cmd, list) and len(cmd) == 1:
        cmd = cmd[0]
    try:
        return normalize(cmd)
    except JobFormatError as exc:
        raise JobError(f"cannot insert that instruction: {exc}", f"指令无法识别: {exc}", codes.JOB_BAD_EDIT) from None


def _editable(sim, req) -> Job:
    robot = _robot(sim, req)
    job = store(sim).current(robot)
    _guard_not_running(sim, robot, job.name)
    return job


def _wrong(sim, job: Job, line: int, insert: bool) -> int:
    """The wrong-edit fault (pendant sim-fault wrong-edit): this one edit lands a line off."""
    faults = getattr(sim, "faults", None)
    if not getattr(faults, "wrong_edit", 0):
        return line
    faults.wrong_edit -= 1
    last = job.line_count if insert else job.line_count - 1
    wrong = line + 1 if line + 1 <= last else line - 1
    if wrong < 2:
        return line  # a one-line job has nowhere else to put it: the fault waits for the next edit
    log.warning("fault wrong-edit: job %s line %d edited as line %d", job.name, line, wrong)
    return wrong


@handles("JOB_INSERT_INSTR")
@_guarded
def _insert(sim, req):
    job = _editable(sim, req)
    instr = _cmd(req)
    line = min(max(_pos(req), 2), job.line_count)  # between NOP and END
    line = _wrong(sim, job, line, insert=True)
    job.instructions.insert(line - 2, instr)
    store(sim).save(job)


@handles("JOB_MODIFY_INSTR")
@_guarded
def _modify(sim, req):
    job = _editable(sim, req)
    line = _pos(req)
    if job.instruction_at(line) is None:
        raise JobError(f"job {job.name} has no instruction on line {line}", f"作业 {job.name} 第{line}行无指令", codes.JOB_BAD_EDIT)
    line = _wrong(sim, job, line, insert=False)
    job.instructions[line - 2] = _cmd(req)
    store(sim).save(job)


@handles("JOB_ERASE_INSTR")
@_guarded
def _erase(sim, req):
    job = _editable(sim, req)
    line = _pos(req)
    if job.instruction_at(line) is None:
        raise JobError(f"job {job.name} has no instruction on line {line}", f"作业 {job.name} 第{line}行无指令", codes.JOB_BAD_EDIT)
    line = _wrong(sim, job, line, insert=False)
    del job.instructions[line - 2]
    store(sim).save(job)


def _robotpos(req, job: Job) -> tuple[str, dict]:
    rp = _get(req, "robotpos", "robotPos", "RobotPos", "position")
    if isinstance(rp, str):
        try:
            rp = json.loads(rp)
        except json.JSONDecodeError:
            rp = None
    if not isinstance(rp, dict):
        raise JobError("the point edit has no 'robotpos' object", "缺少 robotpos", codes.JOB_BAD_EDIT)
    rp = dict(rp)
    name = None
    for k in ("name", "posName", "positionId", "varname", "posname"):
        if isinstance(rp.get(k), str) and rp[k].strip():
            name = rp.pop(k).strip()
            break
    if name is None and isinstance(rp.get("key"), str) and rp["key"].strip():
        name = rp["key"].strip()
    if name is None:
        n = 1
        while f"P{n:04d}" in job.points:
            n += 1
        name = f"P{n:04d}"
    data = rp.get("data", rp.get("pos"))
    if not isinstance(data, list) or not all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in data
    ):
        raise JobError(f"point {name} has no 'data' list of finite numbers", f"点 {name} 数据无效", codes.JOB_BAD_EDIT)
    rp["data"] = [float(x) for x in data]
    rp.pop("pos", None)
    rp.setdefault("ctype", 0)
    return name, rp


@handles("JOB_INSERT_POS", "JOB_MODIFY_POS")
@_guarded
def _point(sim, req):
    job = _editable(sim, req)
    name, rp = _robotpos(req, job)
    job.points[name] = rp
    store(sim).save(job)


@handles("JOB_MODIFY_VALUEVAR")
@_guarded
def _value_var(sim, req):
    job = _editable(sim, req)
    name = str(_get(req, "varName", "varname", default="") or "").strip()
    if not re.match(r"^[BID]\d{1,4}$", name, re.I):
        raise JobError(f"invalid local variable name {name!r} (B001, I001, D001...)", f"局部变量名 {name!r} 无效", codes.JOB_BAD_EDIT)
    vtype = _get(req, "varType", "vartype")
    try:
        vtype = int(float(vtype)) if vtype is not None else var_type(name)
    except (TypeError, ValueError):
        vtype = var_type(name)
    note = _get(req, "varNote", "note")
    old = job.variables.get(name.upper(), {})
    raw = _get(req, "varValue", "value", default=0)
    try:
        ok = math.isfinite(float(raw))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise JobError(f"local variable {name}: 'varValue' must be a finite number", f"局部变量 {name} 数值无效", codes.JOB_BAD_EDIT)
    want = var_type(name)
    if vtype != want:
        raise JobError(f"local variable {name} is varType {want}, not {vtype}", f"局部变量 {name} 的类型为{want}，不是{vtype}", codes.JOB_BAD_EDIT)
    if want == 2 and not float(raw).is_integer():
        raise JobError(f"local variable {name} is an int: {raw!r} is not a whole number", f"局部变量 {name} 为整型：{raw!r} 不是整数", codes.JOB_BAD_EDIT)
    if want == 1 and float(raw) not in (0.0, 1.0):
        raise JobError(f"local variable {name} is a bool: {raw!r} is not 0 or 1", f"局部变量 {name} 为布尔型：{raw!r} 不是0或1", codes.JOB_BAD_EDIT)
    job.variables[name.upper()] = {
        "value": coerce_var(name, raw, vtype),
        "note": str(note) if note is not None else old.get("note", ""),
    }
    store(sim).save(job)


def resolve_point(sim, robot: int, job: str | None, name: str):
    """For the core's go-to words: ``(values, coord)`` of a job point or a global point, or None."""
    pname = str(name or "").strip().upper()
    if not pname:
        return None
    if pname.startswith("G"):
        from .vars import point_target  # G001 and GP0001 are one point; a tool mismatch is refused

        return point_target(sim, robot, pname)
    st = store(sim)
    try:
        if job:
            jname, sfx = split_name(job)
            j = st.load(robot, jname, sfx)
        else:
            j = st.current(robot)
    except JobError:
        return None
    p = j.points.get(pname)
    if p is None:
        for k, v in j.points.items():
            if k[:1].upper() == pname[:1] and k[1:].lstrip("0") == pname[1:].lstrip("0"):
                p = v
                break
    if p is None:
        return None
    return [float(x) for x in p.get("data", [])], int(p.get("ctype", 0))

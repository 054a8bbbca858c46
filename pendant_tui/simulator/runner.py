"""Running jobs: the interpreter behind 0x2501 (start), 0x2503 (stop), 0x2401 (step/pause/restart),
0x2403/0x2405 (reverse), cycle count (0x5011-0x5013), run time (0x5022/0x5023) and the current line
(0x3503/0x3504, 0x9104-0x9106).

- Run mode: 0x2501 needs servo ready (or already running); the servo goes to running (3) for the
  run and back to ready (1) when it stops, however it stops. Remote mode behaves the same.
- Teach mode: 0x2501 runs the one line given (a trial run of that line) and needs servo running
  (deadman held), like a jog. The cursor then moves to the next line.
- 0x2401 ``type`` 0 = step mode (each start runs one line), 1 = pause a running job (motion stops,
  the job stays on its line, 0x3D03 status 1), 2 = restart: continuous mode, and resume a paused job.
- 0x3501 ``{robot, jobname, num}`` is pushed as each line completes; 0x3D03 ``{robot, status}``
  (0 stop, 1 pause, 2 run) on every run-state change. An error (unreachable point, limit, missing
  point, division by zero...) pushes an error message naming the job and line, and stops.
- Conditions (IF/ELSEIF/WHILE/UNTIL/JUMP ... IF) are expressions over variables, IO and numbers:
  ``I001==3``, ``D002>=1.5 && IN#(3)==ON``, ``!(B001) || GI001<10``.
"""

from __future__ import annotations

import asyncio
import logging
import math
import re
import time
from typing import Any

from . import refusals as codes
from .jobfile import NAMES, Job, coerce_var, var_type
from .refusals import Refusal, guard, request_robot
from .registry import handles
from .state import MODE_REMOTE, MODE_RUN, MODE_TEACH, RUN_PAUSE, RUN_RUNNING, RUN_STOP, SERVO_READY, SERVO_RUNNING

log = logging.getLogger("pendant.sim.jobs")

#: the shortest time one non-motion line takes: bounds the push rate of a tight loop
LINE_TIME = 0.002


class RunError(Refusal):
    """A refused or failed run; ``en``/``zh`` are the operator texts, ``code`` the message code."""

    code = codes.RUN_REFUSED


# ------------------------------------------------------------------------ adapters to the core


def _robot_state(sim, robot: int):
    return sim.robot(robot)


def _servo(sim, robot: int) -> int:
    return int(_robot_state(sim, robot).servo)


def _mode(sim, robot: int) -> int:
    return int(sim.mode)


def _set_servo(sim, robot: int, value: int) -> None:
    sim.set_servo(robot, value)


def _set_run_status(sim, robot: int, status: int) -> None:
    sim.set_run_status(robot, status)


def _io(sim):
    return sim.io


def _set_output(sim, kind: str, port: int, value: Any) -> None:
    getattr(sim, f"set_{kind}")(port, value)  # pushes the IO state (0x3603 / 0x360B)


def _read_input(sim, kind: str, port: int) -> Any:
    values = getattr(_io(sim), kind)
    if not 1 <= port <= len(values):
        raise RunError(f"{kind.upper()} port {port} does not exist (1..{len(values)})", f"{kind.upper()}端口{port}不存在")
    return values[port - 1]


def _base_pose(sim, robot: int, target: dict) -> list[float]:
    """A point as a TCP pose in the base frame (what linear and circular moves take)."""
    from .kinematics import mat_mul, mat_to_pose, pose_to_mat

    motion = sim.motion
    ctype = int(_num(target.get("ctype", 0)))
    data = [float(x) for x in target.get("data", [])]
    if ctype == 0:
        joints = motion.to_joints(robot, data, 0)  # checks the soft limits
        return mat_to_pose(motion.tcp(robot, joints))
    if len(data) < 6:
        raise RunError(f"a Cartesian point needs 6 values, it has {len(data)}", f"笛卡尔点需要6个数值")
    if ctype == 3:
        user = _robot_state(sim, robot).user_frame()
        return mat_to_pose(mat_mul(pose_to_mat(user), pose_to_mat(data[:6])))
    return data[:6]


def _num(v: Any, default: float = 0.0) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return default


def _override(sim, robot: int) -> float:
    """The pendant's speed % scales a job like a real controller's override (inching codes: 10 %)."""
    sp = int(getattr(_robot_state(sim, robot), "speed", 100) or 100)
    return (sp if 1 <= sp <= 100 else 10) / 100.0


async def _move(sim, robot: int, kind: str, target: dict, speed: float, unit: int, acc: float, dec: float, via: dict | None = None):
    motion = sim.motion
    r = _robot_state(sim, robot)
    acc_pct = max(1.0, min(100.0, acc or 100.0))
    if kind == "joint":
        pct = speed if unit == 2 else speed * (10.0 if unit == 0 else 1.0) / r.cart_max_vel * 100.0
        pct = max(0.1, min(100.0, pct))
        ctype = int(_num(target.get("ctype", 0)))
        data = [float(x) for x in target.get("data", [])]
        if ctype == 0:
            await motion.move_joint(robot, data, pct, acc_pct)
        else:
            await motion.move_joint_to_pose(robot, data, pct, acc_pct, coord=3 if ctype == 3 else 1)
        return
    mm_s = speed * 10.0 if unit == 0 else speed if unit == 1 else r.cart_max_vel * speed / 100.0
    end = _base_pose(sim, robot, target)
    if kind == "linear":
        await motion.move_linear(robot, end, mm_s, acc_pct)
    else:
        await motion.move_circular(robot, _base_pose(sim, robot, via), end, mm_s, acc_pct)


def _stop_motion(sim, robot: int) -> None:
    motion = getattr(sim, "motion", None)
    if motion is not None:
        try:
            motion.stop(robot, "job stopped")
        except Exception:  # noqa: BLE001 - stopping must never raise into the stop path
            log.exception("motion stop failed")


def _motion_error_types() -> tuple[type[BaseException], ...]:
    from .motion import MotionError

    return (MotionError,)


# ----------------------------------------------------------------------------- conditions


_TOKEN = re.compile(
    r"\s*(?:(?P<num>-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)|(?P<io>(?:IN|OT|AI|AO)#\(\s*\d+\s*\))|"
    r"(?P<op>==|!=|<>|>=|<=|&&|\|\||[<>!()=])|(?P<word>[A-Za-z_][A-Za-z0-9_]*))"
)


def _tokens(text: str) -> list[tuple[str, str]]:
    out, pos = [], 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise RunError(f"cannot read the condition {text!r} at {text[pos:]!r}", f"条件 {text!r} 无法识别")
        kind = m.lastgroup
        out.append((kind, m.group(kind)))
        pos = m.end()
        while pos < len(text) and text[pos].isspace():
            pos += 1
    return out


class _Cond:
    def __init__(self, run: "JobRun", text: str):
        self.run = run
        self.text = text
        self.toks = _tokens(text)
        self.i = 0

    def peek(self) -> tuple[str, str] | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self) -> tuple[str, str]:
        t = self.peek()
        if t is None:
            raise RunError(f"the condition {self.text!r} ends too early", f"条件 {self.text!r} 不完整")
        self.i += 1
        return t

    def evaluate(self) -> bool:
        if not self.toks:
            return True
        v = self.or_()
        if self.peek() is not None:
            raise RunError(f"unexpected {self.peek()[1]!r} in the condition {self.text!r}", f"条件 {self.text!r} 有误")
        return bool(v)

    def or_(self):
        v = self.and_()
        while self.peek() and (self.peek()[1] == "||" or self.peek()[1].upper() == "OR"):
            self.take()
            r = self.and_()
            v = bool(v) or bool(r)
        return v

    def and_(self):
        v = self.cmp()
        while self.peek() and (self.peek()[1] == "&&" or self.peek()[1].upper() == "AND"):
            self.take()
            r = self.cmp()
            v = bool(v) and bool(r)
        return v

    def cmp(self):
        left = self.term()
        t = self.peek()
        if t and t[0] == "op" and t[1] in ("==", "=", "!=", "<>", ">", "<", ">=", "<="):
            op = self.take()[1]
            right = self.term()
            return {
                "==": lambda a, b: math.isclose(a, b, abs_tol=1e-9),
                "=": lambda a, b: math.isclose(a, b, abs_tol=1e-9),
                "!=": lambda a, b: not math.isclose(a, b, abs_tol=1e-9),
                "<>": lambda a, b: not math.isclose(a, b, abs_tol=1e-9),
                ">": lambda a, b: a > b,
                "<": lambda a, b: a < b,
                ">=": lambda a, b: a >= b,
                "<=": lambda a, b: a <= b,
            }[op](float(left), float(right))
        return left

    def term(self):
        kind, text = self.take()
        if kind == "num":
            return float(text)
        if kind == "io":
            io_kind = {"IN": "din", "OT": "dout", "AI": "ain", "AO": "aout"}[text[:2].upper()]
            port = int(text[text.index("(") + 1 : text.index(")")])
            return float(_read_input(self.run.sim, io_kind, port))
        if kind == "op" and text == "(":
            v = self.or_()
            if self.take()[1] != ")":
                raise RunError(f"missing ')' in the condition {self.text!r}", f"条件 {self.text!r} 缺少 )")
            return v
        if kind == "op" and text == "!":
            return not bool(self.term())
        if kind == "word":
            up = text.upper()
            if up in ("ON", "TRUE", "HIGH"):
                return 1.0
            if up in ("OFF", "FALSE", "LOW"):
                return 0.0
            if up == "NOT":
                return not bool(self.term())
            return float(self.run.get_var(up))
        raise RunError(f"unexpected {text!r} in the condition {self.text!r}", f"条件 {self.text!r} 有误")


# ------------------------------------------------------------------------------------ the run


class JobRun:
    """One robot's job run: the line cursor, runtime variables, and the task executing it."""

    def __init__(self, sim, robot: int, job: Job):
        self.sim = sim
        self.robot = robot
        self.job = job
        self.lines: list[dict | None] = [None, *job.instructions, None]  # index 0 = NOP (line 1)
        self.variables: dict[str, Any] = {k.upper(): v.get("value", 0) for k, v in job.variables.items()}
        self.line = 1
        self.task: asyncio.Task | None = None
        self.status = RUN_STOP
        self.speed_override = 100.0
        self.cycle_count = 0
        self.run_time = 0.0
        self._since: float | None = None
        self.trial = False
        self.mode = MODE_RUN
        self.queue = False  # a 0x50B4 instruction queue (more lines may be appended)
        self.pendant = getattr(sim, "pendant", None)  # the connection that started it (None: no pendant)
        self._analyse()

    @property
    def cycle_total(self) -> int:
        return _ctrl(self.sim, self.robot).cycle_total

    # --- structure
    def _analyse(self) -> None:
        self.labels: dict[str, int] = {}
        self.block_next: dict[int, int] = {}  # IF/ELSEIF/ELSE line -> next branch line (or ENDIF)
        self.block_end: dict[int, int] = {}  # IF/ELSEIF/ELSE/WHILE/UNTIL line -> END line
        self.loop_head: dict[int, int] = {}  # ENDWHILE/ENDUNTIL line -> WHILE/UNTIL line
        stack: list[tuple[str, int, list[int]]] = []
        for idx, ins in enumerate(self.lines):
            line = idx + 1
            if ins is None or ins.get("logout"):
                continue
            name = NAMES.get(ins.get("type"), "")
            if name == "LABEL":
                self.labels[str(ins.get("label", "")).upper()] = line
            elif name in ("IF", "WHILE", "UNTIL"):
                stack.append((name, line, [line]))
            elif name in ("ELSEIF", "ELSE"):
                if not stack or stack[-1][0] != "IF":
                    raise RunError(f"{name} without IF", f"{name} 缺少 IF", )
                stack[-1][2].append(line)
            elif name in ("ENDIF", "ENDWHILE", "ENDUNTIL"):
                want = {"ENDIF": "IF", "ENDWHILE": "WHILE", "ENDUNTIL": "UNTIL"}[name]
                if not stack or stack[-1][0] != want:
                    raise RunError(f"{name} without {want}", f"{name} 缺少 {want}")
                _, head, branches = stack.pop()
                chain = branches + [line]
                for a, b in zip(chain, chain[1:]):
                    self.block_next[a] = b
                for b in branches:
                    self.block_end[b] = line
                if want != "IF":
                    self.loop_head[line] = head
        if stack:
            name, line, _ = stack[-1]
            raise RunError(f"{name} on line {line} is never closed", f"第{line}行 {name} 未结束")

    # --- variables
    def get_var(self, name: str) -> float:
        n = name.upper()
        if n.startswith("G"):
            from .vars import vars_store

            var = vars_store(self.sim).get_var(n)
            if var is None:
                raise RunError(f"global variable {n} does not exist", f"全局变量 {n} 不存在")
            return float(var["value"])
        if n not in self.variables:
            if re.match(r"^[BID]\d{1,4}$", n):
                return 0.0  # local numeric variables start at 0
            raise RunError(f"unknown variable {n}", f"未知变量 {n}")
        return float(self.variables[n])

    def set_var(self, name: str, value: float) -> None:
        n = name.upper()
        if not re.match(r"^G?[BID]\d{1,4}$", n):
            raise RunError(f"{n} is not a numeric variable (B001, I001, D001, GI001...)", f"{n} 不是数值变量")
        if not math.isfinite(value) or abs(value) > 1e15:
            raise RunError(f"{n} would become {value:g}: out of range", f"{n} 数值溢出")
        if n.startswith("G"):
            from .vars import vars_store

            vars_store(self.sim).set_var(n, value)
        else:
            self.variables[n] = coerce_var(n, value, var_type(n))

    def value(self, v: Any) -> float:
        if isinstance(v, str) and v.strip():
            try:
                return float(v)
            except ValueError:
                return self.get_var(v.strip())
        try:
            return float(v)
        except (TypeError, ValueError):
            return 0.0

    def para(self, p: dict | None, default: float = 0.0) -> float:
        if not isinstance(p, dict):
            return default
        if p.get("varname"):
            return self.get_var(str(p["varname"]))
        return self.value(p.get("data", default))

    # --- points
    def point(self, ins: dict, line: int) -> dict:
        if isinstance(ins.get("RobotPos"), dict):
            return dict(ins["RobotPos"])
        name = str(ins.get("positionId", "") or "").strip().upper()
        if not name:
            raise RunError(f"line {line} has no target point", f"第{line}行没有目标点")
        if name.startswith("G"):
            from .vars import vars_store

            p = vars_store(self.sim).point(self.robot, name)
            if p is None and name.startswith("GP"):
                p = vars_store(self.sim).point(self.robot, "G" + name[2:].lstrip("0").zfill(3))
            if p is None:
                raise RunError(f"global point {name} does not exist", f"全局点 {name} 不存在")
            return {"ctype": int(p.get("coord", 0)), "data": list(p.get("pos", []))}
        pts = self.job.points
        p = pts.get(name)
        if p is None:
            for k, v in pts.items():
                if k.upper()[:1] == name[:1] and k[1:].lstrip("0") == name[1:].lstrip("0"):
                    p = v
                    break
        if p is None:
            raise RunError(f"point {name} is not defined in job {self.job.name}", f"作业 {self.job.name} 中点 {name} 未定义")
        return dict(p)

    # --- timing
    def _clock_start(self) -> None:
        self._since = time.monotonic()

    def _clock_stop(self) -> None:
        if self._since is not None:
            self.run_time += time.monotonic() - self._since
            self._since = None

    def elapsed(self) -> float:
        extra = time.monotonic() - self._since if self._since is not None else 0.0
        return self.run_time + extra


class RobotJobs:
    """Per-robot run control that outlives a single run (cursor, cycle setting, modes)."""

    def __init__(self) -> None:
        self.run: JobRun | None = None
        self.cycle_total = 1
        self.step = False
        self.socket_open = False  # 0x50B1 socket (API) motion mode
        self.reverse = False
        self.cursor_job = ""
        self.cursor_line = 1
        self.last_run_time = 0.0
        self.last_count = 0


def _ctrl(sim, robot: int) -> RobotJobs:
    table = getattr(sim, "_job_runs", None)
    if table is None:
        table = sim._job_runs = {}
    if robot not in table:
        ctl = table[robot] = RobotJobs()
        from .vars import vars_store

        saved = vars_store(sim).tables.get("cycle_total", {}).get(str(robot))
        if isinstance(saved, int) and saved >= 0:
            ctl.cycle_total = saved  # 0x5011 survives a restart
    return table[robot]


def run_of(sim, robot: int) -> JobRun | None:
    ctl = getattr(sim, "_job_runs", {}).get(robot)
    if ctl is None or ctl.run is None or ctl.run.status == RUN_STOP:
        return None
    return ctl.run


def running_job(sim, robot: int) -> str | None:
    run = run_of(sim, robot)
    return run.job.name if run is not None else None


def is_running(sim, robot: int) -> bool:
    return run_of(sim, robot) is not None


# -------------------------------------------------------------------------------- execution


def _what(run, zh: bool = False) -> str:
    """What a message is about: "job Q1", or the instructions run without a job file (no name)."""
    if run.job.name:
        return f"作业 {run.job.name}" if zh else f"job {run.job.name}"
    return "无文件指令" if zh else "instruction queue"


def _fail(sim, robot: int, en: str, zh: str, code: int = codes.RUN_FAILED) -> None:
    sim.message("error", code, en, zh, robot=robot)
    _log(sim, f"robot {robot}: {en}")


def _log(sim, text: str) -> None:
    """The controller log (log/logInfo.0, listed by 0x5542 and downloadable)."""
    from .files import append_log

    append_log(sim.state_dir, text)


async def _execute_line(run: JobRun, line: int) -> int | None:
    """Run one line; return the next line to run (None: this run ends here)."""
    sim, robot = run.sim, run.robot
    n_lines = len(run.lines)
    ins = run.lines[line - 1] if 1 <= line <= n_lines else None
    if line == n_lines:  # END
        return None
    if ins is None or ins.get("logout"):  # NOP, commented out
        await asyncio.sleep(0)
        return line + 1
    name = NAMES.get(ins.get("type"), "")
    nxt = line + 1
    if name in ("MOVJ", "MOVL", "MOVC", "MOVCA", "IMOV", "MOVS"):
        await _motion_line(run, line, ins, name)
        return nxt
    await asyncio.sleep(LINE_TIME)
    g = ins.get
    if name == "TIMER":
        await _sleep(run, run.value(g("time", 0)))
    elif name == "DOUT":
        _set_output(sim, "dout", int(run.value(g("port", 0))), 1 if run.value(g("value", 0)) else 0)
    elif name == "PULSEOUT":
        port = int(run.value(g("port", 0)))
        _set_output(sim, "dout", port, 1)
        try:
            await _sleep(run, run.value(g("time", 0)))
        finally:
            _set_output(sim, "dout", port, 0)
    elif name == "AOUT":
        _set_output(sim, "aout", int(run.value(g("port", 0))), float(run.value(g("value", 0))))
    elif name in ("DIN", "AIN"):
        kind = "din" if name == "DIN" else "ain"
        run.set_var(str(g("varname", "")), float(_read_input(sim, kind, int(run.value(g("port", 0))))))
    elif name == "WAIT":
        port, want = int(run.value(g("port", 0))), 1 if run.value(g("value", 1)) else 0
        timeout = run.value(g("time", 0))
        _read_input(sim, "din", port)  # refuses a port that does not exist
        io = _io(sim)
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout if timeout > 0 else None
        while io.din[port - 1] != want:
            _check_servo(run)
            left = 0.1 if deadline is None else min(0.1, deadline - loop.time())
            if left <= 0:
                break  # WAIT with a timeout goes on when the time is up
            await io.wait_for(lambda: io.din[port - 1] == want, left)
    elif name == "SPEED":
        sp = run.value(g("speed", 100))
        if not 0 < sp <= 100:
            raise RunError(f"SPEED {sp:g} is outside 1..100 %", f"速度 {sp:g} 超出 1..100%")
        run.speed_override = sp
    elif name in ("SET", "ADD", "SUB", "MUL", "DIV", "MOD"):
        var = str(g("varname", ""))
        v = run.value(g("value", 0))
        cur = run.get_var(var) if name != "SET" else 0.0
        if name in ("DIV", "MOD") and v == 0:
            raise RunError(f"{name} {var} by zero", f"{var} 除以零")
        result = {
            "SET": lambda: v,
            "ADD": lambda: cur + v,
            "SUB": lambda: cur - v,
            "MUL": lambda: cur * v,
            "DIV": lambda: cur / v,
            "MOD": lambda: math.fmod(cur, v),
        }[name]()
        run.set_var(var, result)
    elif name == "LABEL":
        pass
    elif name == "JUMP":
        label = str(g("label", "")).upper()
        if label not in run.labels:
            raise RunError(f"JUMP to *{label}: no such LABEL", f"标签 *{label} 不存在")
        if not g("condition") or _Cond(run, str(g("condition"))).evaluate():
            return run.labels[label]
    elif name == "IF":
        if not _Cond(run, str(g("condition", ""))).evaluate():
            # walk the ELSEIF chain; ELSE or ENDIF ends it
            t = run.block_next[line]
            while NAMES.get((run.lines[t - 1] or {}).get("type")) == "ELSEIF":
                if _Cond(run, str(run.lines[t - 1].get("condition", ""))).evaluate():
                    return t + 1
                t = run.block_next[t]
            return t + 1
    elif name in ("ELSE", "ELSEIF"):
        return run.block_end[line] + 1  # reached from a taken branch: skip to after ENDIF
    elif name == "ENDIF":
        pass
    elif name in ("WHILE", "UNTIL"):
        cond = _Cond(run, str(g("condition", ""))).evaluate()
        if (name == "WHILE" and not cond) or (name == "UNTIL" and cond):
            return run.block_end[line] + 1
    elif name in ("ENDWHILE", "ENDUNTIL"):
        return run.loop_head[line]
    elif name == "CRAFTLINE":
        sim.push("CRAFT_JUMP_LINE_NUM", {"robot": robot, "num": int(run.value(g("line", 0)))})
    elif name in ("ARCON", "ARCOF"):
        from .crafts import job_arc

        job_arc(sim, robot, name == "ARCON")
    elif name == "CMDNOTE":
        pass
    else:
        sim.message(
            "warning",
            codes.RUN_NOT_SIMULATED,
            f"{_what(run)} line {line}: {name or 'instruction ' + str(g('type'))} is not simulated, skipped",
            f"{_what(run, True)} 第{line}行：指令未仿真，已跳过",
            robot=robot,
        )
    return nxt


def _check_servo(run: JobRun) -> None:
    # a job never carries on after the servo left running (deadman, mode change, fault)
    if _servo(run.sim, run.robot) != SERVO_RUNNING:
        raise RunError("the servo is no longer running", "伺服未运行")
    # losing the pendant that started the job stops it (the core stops all motion then too)
    p = run.pendant
    if p is not None and (getattr(run.sim, "pendant", None) is not p or getattr(p, "link_lost", False) or getattr(p, "closed", False)):
        raise RunError("the pendant that started the job was lost", "启动作业的示教器已断开")


async def _sleep(run: JobRun, seconds: float) -> None:
    loop = asyncio.get_running_loop()
    end = loop.time() + max(0.0, seconds)
    while True:
        _check_servo(run)
        left = end - loop.time()
        if left <= 0:
            return
        await asyncio.sleep(min(0.05, left))


async def _motion_line(run: JobRun, line: int, ins: dict, name: str) -> None:
    sim, robot = run.sim, run.robot
    target = run.point(ins, line)
    v = run.para(ins.get("ParaV"), 10.0)
    unit = int((ins.get("ParaV") or {}).get("m_vUnit", 2 if name == "MOVJ" else 1))
    acc = run.para(ins.get("ParaACC"), 10.0)
    dec = run.para(ins.get("ParaDEC"), 10.0)
    speed = v * run.speed_override / 100.0 * _override(sim, robot)
    if name == "IMOV":
        # incremental: the point is an offset from where the robot is (joints, or a base-frame pose)
        ctype = int(_num(target.get("ctype", 0)))
        off = [float(x) for x in target.get("data", [])]
        if ctype == 0:
            cur = list(_robot_state(sim, robot).joints)
            dest = [c + (off[i] if i < len(off) else 0.0) for i, c in enumerate(cur)]
            await _move(sim, robot, "joint", {"ctype": 0, "data": dest}, speed, unit, acc, dec)
        else:
            cur = sim.motion.position(robot, 1)
            dest = [c + (off[i] if i < len(off) else 0.0) for i, c in enumerate(cur[:6])]
            await _move(sim, robot, "linear", {"ctype": 1, "data": dest}, speed, unit, acc, dec)
    elif name == "MOVJ":
        await _move(sim, robot, "joint", target, speed, unit, acc, dec)
    elif name in ("MOVC", "MOVCA"):
        # An arc runs through this point to the next line's point when that is MOVC too;
        # otherwise (the first or a lone MOVC) the robot goes there in a straight line.
        nxt = run.lines[line] if line < len(run.lines) else None
        if nxt is not None and NAMES.get(nxt.get("type")) in ("MOVC", "MOVCA") and not nxt.get("logout") and line > 1 \
                and NAMES.get((run.lines[line - 2] or {}).get("type")) in ("MOVC", "MOVCA"):
            await _move(sim, robot, "circular", run.point(nxt, line + 1), speed, unit, acc, dec, via=target)
        else:
            await _move(sim, robot, "linear", target, speed, unit, acc, dec)
    else:
        await _move(sim, robot, "linear", target, speed, unit, acc, dec)


def _prev_motion_line(run: JobRun, line: int) -> int | None:
    for ln in range(min(line, len(run.lines)) - 1, 1, -1):
        ins = run.lines[ln - 1]
        if ins is not None and not ins.get("logout") and NAMES.get(ins.get("type")) in ("MOVJ", "MOVL", "MOVC", "MOVCA", "IMOV", "MOVS"):
            return ln
    return None


async def _run_loop(run: JobRun, start: int, single: bool) -> None:
    sim, robot = run.sim, run.robot
    ctl = _ctrl(sim, robot)
    motion_errors = _motion_error_types()
    line = start
    stop_reason = "end"
    try:
        while True:
            _check_servo(run)
            run.line = line
            ctl.cursor_line = line
            if ctl.reverse:
                # reverse: only motion lines run, backwards from the line before the cursor
                ln = _prev_motion_line(run, line)
                if ln is None:
                    break
                ins = run.lines[ln - 1]
                run.line = ctl.cursor_line = ln
                await _motion_line(run, ln, ins, NAMES.get(ins.get("type")))
                sim.push("INSTRUCTION_COMPLETION", {"robot": robot, "jobname": run.job.name, "num": ln})
                line = ln
                if single or ctl.step:
                    break
                continue
            nxt = await _execute_line(run, line)
            sim.push("INSTRUCTION_COMPLETION", {"robot": robot, "jobname": run.job.name, "num": line})
            if nxt is None and run.trial:  # a trial of the END line: nothing to count
                ctl.cursor_line = 1
                break
            if nxt is None:  # END: one cycle done
                run.cycle_count += 1
                ctl.last_count = run.cycle_count
                sim.push("CYCLE_COUNT_RESPOND", _cycle_payload(sim, robot))
                total = ctl.cycle_total
                if single or ctl.step or run.trial or (total and run.cycle_count >= total):
                    ctl.cursor_line = 1
                    break
                line = 1
                continue
            line = nxt
            if single or ctl.step:
                ctl.cursor_line = line
                stop_reason = "step"
                break
    except asyncio.CancelledError:
        stop_reason = "cancelled"
        raise
    except RunError as exc:
        stop_reason = "error"
        _fail(sim, robot, f"{_what(run)} line {run.line}: {exc.en}", f"{_what(run, True)} 第{run.line}行：{exc.zh}")
    except motion_errors as exc:  # type: ignore[misc]
        stop_reason = "error"
        en, zh = getattr(exc, "text_en", str(exc)), getattr(exc, "text_zh", str(exc))
        _fail(sim, robot, f"{_what(run)} line {run.line}: {en}", f"{_what(run, True)} 第{run.line}行：{zh}")
    except ValueError as exc:  # e.g. an IO port that does not exist
        stop_reason = "error"
        _fail(sim, robot, f"{_what(run)} line {run.line}: {exc}", f"{_what(run, True)} 第{run.line}行：{exc}")
    except Exception as exc:  # noqa: BLE001 - a bug must stop the run, not leave the robot "running"
        stop_reason = "error"
        log.exception("job run failed")
        _fail(sim, robot, f"{_what(run)} line {run.line}: internal error {exc!r}", f"{_what(run, True)} 第{run.line}行：内部错误")
    finally:
        if stop_reason != "cancelled":
            _finish(sim, robot, run, {"end": "ended", "step": "stepped", "error": "stopped by an error"}.get(stop_reason, "stopped"))


def _finish(sim, robot: int, run: JobRun, how: str = "stopped") -> None:
    """Every way a run ends comes here: motion stopped, status 0, servo back to ready in run mode."""
    ctl = _ctrl(sim, robot)
    _stop_motion(sim, robot)
    _arc_off(sim, robot)
    run._clock_stop()
    ctl.last_run_time = run.run_time
    run.status = RUN_STOP
    _set_run_status(sim, robot, RUN_STOP)
    _log(sim, f"robot {robot}: job {run.job.name or '(no file)'} {how} at line {run.line} after {run.run_time:.1f} s")
    if not run.trial and _servo(sim, robot) == SERVO_RUNNING and _mode(sim, robot) != MODE_TEACH:
        _set_servo(sim, robot, SERVO_READY)
    io_functions = getattr(sim, "io_functions", None)
    if io_functions is not None and not run.trial:  # IO reset on stop (0x2F0D), by how the run stopped
        cause = "mode" if run.mode != _mode(sim, robot) else {"stopped by an error": "error", "stopped": "stop"}.get(how)
        if cause is not None:
            io_functions.job_stopped(robot, cause)


def _arc_off(sim, robot: int) -> None:
    st = getattr(sim, "_craft_store", None)
    if st is not None and robot in st.arc_by_job:
        from .crafts import job_arc

        job_arc(sim, robot, False)


def _cycle_payload(sim, robot: int) -> dict:
    ctl = _ctrl(sim, robot)
    count = ctl.run.cycle_count if ctl.run is not None else ctl.last_count
    return {"robot": robot, "count": count, "index": ctl.cycle_total}


def _line_payload(sim, robot: int) -> dict:
    ctl = _ctrl(sim, robot)
    run = ctl.run
    if run is not None and run.status != RUN_STOP:
        return {"robot": robot, "jobname": run.job.name, "num": run.line}
    return {"robot": robot, "jobname": ctl.cursor_job, "num": ctl.cursor_line}


def start(sim, robot: int, name: str, line: int | None = None, continue_run: bool = False) -> None:
    """Start (or resume) a job; raises RunError with the reason when it may not run."""
    from . import jobs

    ctl = _ctrl(sim, robot)
    current = ctl.run
    if current is not None and current.status == RUN_RUNNING:
        raise RunError(f"job {current.job.name} is already running on robot {robot}", f"机器人{robot}正在运行作业 {current.job.name}", codes.RUN_BUSY)
    mode, servo = _check_can_run(sim, robot)
    # a paused job resumes in the mode it was started in; after a mode change it starts afresh
    resume = (
        current is not None
        and current.status == RUN_PAUSE
        and current.mode == mode
        and (continue_run or not name or name == current.job.name)
    )
    if current is not None and current.status == RUN_PAUSE and not resume:
        stop(sim, robot)
    if resume:
        run = current
        start_line = run.line
    else:
        if not name:
            name = ctl.cursor_job or jobs.store(sim).main_job.get(robot, "")
        if not name:
            raise RunError("no job given and no main job set", "未指定作业文件")
        try:
            jname, sfx = jobs.split_name(name)
            job = jobs.store(sim).load(robot, jname, sfx)
        except jobs.JobError as exc:
            raise RunError(exc.en, exc.zh, exc.code) from None
        try:
            run = JobRun(sim, robot, job)
        except RunError as exc:  # IF without ENDIF and the like: say which job
            raise RunError(f"job {jname}: {exc.en}", f"作业 {jname}：{exc.zh}", codes.JOB_UNREADABLE) from None
        if continue_run and ctl.cursor_job == jname:
            start_line = ctl.cursor_line
        elif line and line > 0:
            start_line = int(line)
        else:
            start_line = 1
        if not 1 <= start_line <= len(run.lines):
            raise RunError(f"job {jname} has no line {start_line} (1..{len(run.lines)})", f"作业 {jname} 没有第{start_line}行")
        ctl.cursor_job = jname
    run.trial = mode == MODE_TEACH
    _launch(sim, robot, run, start_line, mode, "resumed" if resume else "started")


def _check_can_run(sim, robot: int) -> tuple[int, int]:
    """(mode, servo) when a run may start now; RunError saying why not."""
    mode = _mode(sim, robot)
    servo = _servo(sim, robot)
    if mode == MODE_TEACH:
        if servo != SERVO_RUNNING:
            raise RunError("teach mode: hold the deadman (servo running) to try a line", "示教模式下请按住使能开关", codes.RUN_NOT_READY)
    elif mode in (MODE_RUN, MODE_REMOTE):
        if servo not in (SERVO_READY, SERVO_RUNNING):
            state = {0: "off", 2: "in error"}.get(servo, str(servo))
            raise RunError(f"the servo is {state}: switch it on (ready) before running a job", "伺服未就绪，无法运行作业", codes.RUN_NOT_READY)
    else:
        raise RunError(f"unknown operation mode {mode}", "未知模式", codes.RUN_NOT_READY)
    return mode, servo


def _launch(sim, robot: int, run: JobRun, start_line: int, mode: int, how: str) -> None:
    ctl = _ctrl(sim, robot)
    run.mode = mode
    ctl.run = run
    run.status = RUN_RUNNING
    if mode != MODE_TEACH and _servo(sim, robot) == SERVO_READY:
        _set_servo(sim, robot, SERVO_RUNNING)
    run._clock_start()
    _set_run_status(sim, robot, RUN_RUNNING)
    _log(sim, f"robot {robot}: job {run.job.name or '(no file)'} {how} at line {start_line}")
    # the core's spawn: its tasks are cancelled when the simulator stops
    spawn = getattr(sim, "_spawn", None)
    coro = _run_loop(run, start_line, single=run.trial)
    run.task = spawn(coro, f"job-{robot}-{run.job.name}") if spawn else asyncio.get_running_loop().create_task(coro)


def run_instructions(sim, robot: int, instructions: list[dict], append: bool = False) -> None:
    """Run instructions without a job file (0x3001, and the 0x50B4 queue: ``append`` adds to a
    queue that is still running). Points must be inline (RobotPos) or global."""
    from .jobfile import normalize, JobFormatError

    try:
        cmds = [normalize(c) for c in instructions]
    except JobFormatError as exc:
        raise RunError(f"instruction refused: {exc}", f"指令无法识别：{exc}") from None
    ctl = _ctrl(sim, robot)
    current = ctl.run
    if append and current is not None and current.status == RUN_RUNNING and current.queue:
        current.lines[-1:-1] = cmds  # before the END of the queue, which it has not reached yet
        current._analyse()
        return
    if current is not None and current.status == RUN_RUNNING:
        raise RunError(f"job {current.job.name} is running on robot {robot}", f"机器人{robot}正在运行作业", codes.RUN_BUSY)
    if current is not None and current.status == RUN_PAUSE:
        stop(sim, robot)
    mode, _ = _check_can_run(sim, robot)
    run = JobRun(sim, robot, Job(name="", robot=robot, instructions=cmds))
    run.queue = append
    run.trial = False  # every line runs, in teach mode too (deadman held)
    _launch(sim, robot, run, 1, mode, "queue started" if append else "instruction started")


def stop(sim, robot: int) -> bool:
    """Stop the robot's job (running or paused); False if none."""
    ctl = _ctrl(sim, robot)
    run = ctl.run
    if run is None or run.status == RUN_STOP:
        return False
    task = run.task
    run.task = None
    if task is not None and not task.done():
        task.cancel()
    _finish(sim, robot, run)
    return True


def pause(sim, robot: int) -> bool:
    ctl = _ctrl(sim, robot)
    run = ctl.run
    if run is None or run.status != RUN_RUNNING:
        return False
    task = run.task
    run.task = None
    if task is not None and not task.done():
        task.cancel()
    _stop_motion(sim, robot)
    run._clock_stop()
    run.status = RUN_PAUSE
    _set_run_status(sim, robot, RUN_PAUSE)
    return True


def stop_all(sim) -> None:
    """For the core: stop every robot's job (pendant lost, simulator stopping, servo fault)."""
    for robot in list(getattr(sim, "_job_runs", {})):
        stop(sim, robot)


# ------------------------------------------------------------------------------------ handlers


def _robot_of(sim, req) -> int:
    return request_robot(sim, req, RunError, codes.RUN_NO_ROBOT)


def _int(v: Any, default: int = 0) -> int:
    try:
        return int(float(v))
    except (TypeError, ValueError):
        return default


def _refused(sim, robot: int, exc: RunError) -> None:
    _fail(sim, robot, exc.en, exc.zh, exc.code)


_guard = guard(RunError, _refused)


@handles("START_JOB_RUN")
@_guard
def _start(sim, req):
    robot = _robot_of(sim, req)
    name = req.get("jobname", req.get("jobName", "")) or ""
    cont = req.get("continueRun", req.get("conntinueRun", 0))
    start(sim, robot, str(name), _int(req.get("line", 0)), bool(_int(cont)))


@handles("STOP_JOB_RUN")
@_guard
def _stop(sim, req):
    robot = req.robot
    if req.get("robot") in (0, "0"):
        stop_all(sim)
        return
    stop(sim, _robot_of(sim, req))


@handles("JOBEXE_MODE_SET")
@_guard
def _exe_mode(sim, req):
    t = _int(req.get("type"), None)
    if t is None:  # defaulting to 0 silently put every later run into step mode
        raise RunError("JOBEXE_MODE_SET needs a type (0 step, 1 pause, 2 continuous)", "JOBEXE_MODE_SET缺少type")
    robots = [r for r in range(1, 5) if r in getattr(sim, "_job_runs", {})] if req.get("robot") in (0, "0") else [_robot_of(sim, req)]
    for robot in robots:
        ctl = _ctrl(sim, robot)
        if t == 0:
            ctl.step = True
        elif t == 1:
            pause(sim, robot)
        elif t == 2:
            ctl.step = False
            run = ctl.run
            if run is not None and run.status == RUN_PAUSE:
                start(sim, robot, run.job.name, continue_run=True)
        else:
            raise RunError(f"unknown execution mode {t} (0 step, 1 stop, 2 restart)", f"未知执行模式 {t}")


def _reverse_payload(sim, robot: int) -> dict:
    return {"robot": robot, "switch": _ctrl(sim, robot).reverse}


@handles("REVERSEORDER_RUN")
@_guard
def _reverse(sim, req):
    robot = _robot_of(sim, req)
    ctl = _ctrl(sim, robot)
    v = req.get("switch", req.get("reverse", req.get("value")))
    if v is None:
        ctl.reverse = not ctl.reverse  # a bare switch press toggles
    else:
        ctl.reverse = v if isinstance(v, bool) else str(v).strip().lower() in ("1", "true", "1.0")
    sim.push("REVERSEORDER_RUN_RESPOND", _reverse_payload(sim, robot))


@handles("REVERSEORDER_RUN_INQUIRE")
@_guard
def _reverse_q(sim, req):
    robot = _robot_of(sim, req)
    sim.reply(req, "REVERSEORDER_RUN_RESPOND", _reverse_payload(sim, robot))


@handles("CYCLE_INDEX_SET")
@_guard
def _cycle_set(sim, req):
    robot = _robot_of(sim, req)
    n = _int(req.get("index", 1), -1)
    if n < 0:
        raise RunError("cycle count must be 0 (endless) or more", "循环次数无效")
    _ctrl(sim, robot).cycle_total = n
    from .vars import vars_store

    st = vars_store(sim)
    st.tables.setdefault("cycle_total", {})[str(robot)] = n
    st.save_tables()
    sim.push("CYCLE_COUNT_RESPOND", _cycle_payload(sim, robot))


@handles("CYCLE_COUNT_INQUIRE")
@_guard
def _cycle_q(sim, req):
    robot = _robot_of(sim, req)
    sim.reply(req, "CYCLE_COUNT_RESPOND", _cycle_payload(sim, robot))


@handles("RUNNING_TIME_INQUIRE")
@_guard
def _time_q(sim, req):
    robot = _robot_of(sim, req)
    ctl = _ctrl(sim, robot)
    t = ctl.run.elapsed() if ctl.run is not None and ctl.run.status != RUN_STOP else ctl.last_run_time
    sim.reply(req, "RUNNING_TIME_RESPOND", {"robot": robot, "time": round(t, 3)})


@handles("INSTRUCTION_SHOW_INQUIRE")
@_guard
def _line_q(sim, req):
    robot = _robot_of(sim, req)
    sim.reply(req, "INSTRUCTION_SHOW_RESPOND", _line_payload(sim, robot))


def _row_payload(sim, robot: int) -> dict:
    p = _line_payload(sim, robot)
    return {"robot": robot, "jobfilename": p["jobname"], "num": p["num"]}


@handles("CURRENTROWRUN_SET")
@_guard
def _row_set(sim, req):
    from . import jobs

    robot = _robot_of(sim, req)
    ctl = _ctrl(sim, robot)
    if is_running(sim, robot):
        raise RunError("cannot move the current line while the job runs", "作业运行中，无法设置当前行")
    name = str(req.get("jobfilename", req.get("jobname", "")) or ctl.cursor_job)
    num = _int(req.get("num", 1), 1)
    if name:
        try:
            jname, sfx = jobs.split_name(name)
            job = jobs.store(sim).load(robot, jname, sfx)
        except jobs.JobError as exc:
            raise RunError(exc.en, exc.zh, exc.code) from None
        if not 1 <= num <= job.line_count:
            raise RunError(f"job {jname} has no line {num} (1..{job.line_count})", f"作业 {jname} 没有第{num}行")
        ctl.cursor_job = jname
    ctl.cursor_line = num
    sim.push("CURRENTROWRUN_RESPOND", _row_payload(sim, robot))


@handles("CURRENTROWRUN_INQUIRE")
@_guard
def _row_q(sim, req):
    robot = _robot_of(sim, req)
    sim.reply(req, "CURRENTROWRUN_RESPOND", _row_payload(sim, robot))


@handles("FILE_INSTRUCTION")
@_guard
def _file_instruction(sim, req):
    """0x3001: run one instruction without a job file (the payload is the instruction, plus robot)."""
    robot = _robot_of(sim, req)
    p = req.payload if isinstance(req.payload, dict) else {}
    cmd = p.get("cmd") if isinstance(p.get("cmd"), dict) else {k: v for k, v in p.items() if k not in ("robot", "time")}
    run_instructions(sim, robot, [cmd])


def _socket_payload(sim, robot: int) -> dict:
    return {"robot": robot, "open": bool(_ctrl(sim, robot).socket_open)}


@handles("SOCKET_MOTION_MODE_SET")
@_guard
def _socket_mode(sim, req):
    robot = _robot_of(sim, req)
    v = req.get("open", False)
    on = v if isinstance(v, bool) else str(v).strip().lower() in ("1", "true", "1.0")
    ctl = _ctrl(sim, robot)
    ctl.socket_open = on
    if not on and ctl.run is not None and ctl.run.queue:
        stop(sim, robot)  # closing the mode ends the queue: nothing keeps moving
    sim.reply(req, "SOCKET_MOTION_MODE_RESPOND", _socket_payload(sim, robot))


@handles("SOCKET_MOTION_QUEUE_SEND")
@_guard
def _socket_queue(sim, req):
    robot = _robot_of(sim, req)
    if not _ctrl(sim, robot).socket_open:
        raise RunError("socket motion mode is off: open it (0x50B1) first", "socket运动模式未开启")
    data = req.get("data")
    if not isinstance(data, list) or not data:
        raise RunError("the queue needs 'data': a list of instructions", "队列须为指令列表")
    run_instructions(sim, robot, data, append=True)

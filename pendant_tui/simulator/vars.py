"""Global points and variables, local (job) point/variable queries, keyed parameter tables, and
the tool (7 points) and user frame (3 points) calibration words.

Persisted in ``<state_dir>/vars.json`` (global points per robot, global variables) and
``<state_dir>/tables.json`` (remote job files, vision ranges, interference zones, recorded
calibration points: parameters that exist once per robot/number, which a flat parameter store
would overwrite). Both are validated on load: an entry that does not fit is dropped with a logged
warning (and the defaults stand), never served; nothing non-finite is stored.

Names (docs/points-and-frames.md): global points are answered as ``GP0001`` (the name job files
and pendants of this controller family write); ``G001``, ``G1`` and ``gp1`` are read as the same
point. Global variables are ``GB001`` bool, ``GI001`` int, ``GD001`` double (the spec's types
1-3) and ``GS001`` string (type 4, its text in ``varString``, as 24.03 controllers do).

Global point values on the wire (0x5603/0x5606) are 8 numbers: ``[coord, configuration, a1..a6]``
(the spec shows 8 with "pad the last two with 0 for a 4-axis robot"). Local variables and points
are answered from the job named in the query (``jobname``, an extension), else the job running
on that robot, else its open job.
"""

from __future__ import annotations

import json
import logging
import math
import re
from typing import Any

from protocol.catalog import CATALOG

from . import refusals as codes
from .calibration import TOOL_POINTS, CalibrationError, tool_from_poses, user_frame_from_points
from .jobfile import coerce_var, var_type
from .registry import handles
from .refusals import Refusal, guard
from .state import Persistence

log = logging.getLogger("pendant.sim.vars")

POINT_MAX = 9999  #: global points GP0001..GP9999
VAR_MAX = 999  #: global variables GI001..GI999 (and GB, GD, GS)
NOTE_MAX = 128
STRING_MAX = 128
INT_LIMIT = 2**31 - 1
DOUBLE_LIMIT = 1e15  #: as the job runner's overflow check
#: a reply stays under the 16-bit frame length; longer lists answer in pages (``start`` / ``next``)
REPLY_BUDGET = 60000

_GP = re.compile(r"^GP?0*(\d{1,4})$")
_GV = re.compile(r"^G([BIDS])0*(\d{1,3})$")
VAR_TYPE_OF = {"B": 1, "I": 2, "D": 3, "S": 4}
VAR_PREFIX = {1: "GB", 2: "GI", 3: "GD", 4: "GS"}
VAR_TYPE_WORD = {1: "bool", 2: "int", 3: "double", 4: "string"}


class VarError(Refusal):
    code = codes.VAR_REFUSED


def point_name(name: Any) -> str:
    """``G001`` / ``G1`` / ``GP0001`` / ``gp1`` -> ``GP0001``; VarError naming the bad name."""
    text = str(name if name is not None else "").strip().upper()
    m = _GP.match(text)
    n = int(m.group(1)) if m else 0
    if not m or not 1 <= n <= POINT_MAX:
        raise VarError(
            f"invalid global point name {text!r}: use GP0001..GP{POINT_MAX} (G001 is read as GP0001)",
            f"全局点名 {text!r} 无效：应为 GP0001..GP{POINT_MAX}",
        )
    return f"GP{n:04d}"


def var_name(name: Any) -> tuple[str, int]:
    """``GI1`` / ``GI001`` / ``gi0001`` -> (``GI001``, 2); VarError naming the bad name."""
    text = str(name if name is not None else "").strip().upper()
    m = _GV.match(text)
    n = int(m.group(2)) if m else 0
    if not m or not 1 <= n <= VAR_MAX:
        raise VarError(
            f"invalid global variable name {text!r}: use GB001 (bool), GI001 (int), GD001 (double) or GS001 (string), "
            f"numbers 1-{VAR_MAX}",
            f"全局变量名 {text!r} 无效：应为 GB001、GI001、GD001 或 GS001",
        )
    return f"G{m.group(1)}{n:03d}", VAR_TYPE_OF[m.group(1)]


def _finite(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        return None
    try:
        f = float(v)
    except ValueError:
        return None
    return f if math.isfinite(f) else None


def check_var_value(name: str, vtype: int, value: Any, text: Any = None) -> float | int | str:
    """The value variable ``name`` of type ``vtype`` stores, or VarError saying why it does not fit."""
    if vtype == 4:
        s = "" if text is None else text
        if not isinstance(s, str) or "\n" in s or len(s) > STRING_MAX:
            raise VarError(f"global variable {name} is a string: 'varString' must be one line of at most {STRING_MAX} characters",
                           f"全局变量 {name} 为字符串：varString 须为一行且不超过{STRING_MAX}个字符")
        return s
    f = _finite(value)
    if f is None:
        raise VarError(f"global variable {name}: {value!r} is not a finite number", f"全局变量 {name}：{value!r} 不是有效数值")
    if vtype == 1:
        if f not in (0.0, 1.0):
            raise VarError(f"global variable {name} is a bool: {value!r} is not 0 or 1", f"全局变量 {name} 为布尔型：{value!r} 不是0或1")
        return int(f)
    if vtype == 2:
        if not f.is_integer():
            raise VarError(f"global variable {name} is an int: {value!r} is not a whole number", f"全局变量 {name} 为整型：{value!r} 不是整数")
        if abs(f) > INT_LIMIT:
            raise VarError(f"global variable {name} is an int: {value!r} is beyond +/-{INT_LIMIT}", f"全局变量 {name} 为整型：{value!r} 超出范围")
        return int(f)
    if abs(f) > DOUBLE_LIMIT:
        raise VarError(f"global variable {name}: {value!r} is beyond +/-{DOUBLE_LIMIT:g}", f"全局变量 {name}：{value!r} 超出范围")
    return f


def check_note(what: str, note: Any) -> str:
    if note is None:
        return ""
    if not isinstance(note, (str, int, float)) or isinstance(note, bool):
        raise VarError(f"{what}: the note must be text", f"{what}：注释必须是文本")
    note = str(note)
    if "\n" in note or "\r" in note or len(note) > NOTE_MAX:
        raise VarError(f"{what}: the note must be one line of at most {NOTE_MAX} characters", f"{what}：注释须为一行且不超过{NOTE_MAX}个字符")
    return note


def _clean_point(p: Any) -> dict | None:
    """A stored global point, or None when it does not fit (load-time validation)."""
    if not isinstance(p, dict):
        return None
    coord = p.get("coord", 0)
    pos = p.get("pos")
    if isinstance(coord, bool) or not isinstance(coord, int) or coord not in (0, 1, 2, 3):
        return None
    if not isinstance(pos, list) or not 1 <= len(pos) <= 16 or any(_finite(x) is None or isinstance(x, str) for x in pos):
        return None
    out = {"coord": coord, "pos": [float(x) for x in pos]}
    for key, lo, hi in (("configuration", 0, 2**31 - 1), ("tool", 0, 9), ("user", 0, 9)):
        v = p.get(key, 0)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            return None
        out[key] = v
    note = p.get("note", "")
    if not isinstance(note, str) or "\n" in note or len(note) > NOTE_MAX:
        return None
    out["note"] = note
    return out


def _clean_var(name: str, v: Any) -> dict | None:
    if not isinstance(v, dict):
        return None
    try:
        _, vtype = var_name(name)
        value = check_var_value(name, vtype, v.get("value"), v.get("value"))
        note = check_note(name, v.get("note", ""))
    except VarError:
        return None
    return {"type": vtype, "value": value, "note": note}


class VarStore:
    def __init__(self, state_dir):
        self.persist = Persistence(state_dir)
        #: what load-time validation dropped (also logged): "vars.json: point 1/GP0003: ..." lines
        self.load_problems: list[str] = []
        self.points: dict[str, dict[str, dict]] = {}
        self.variables: dict[str, dict] = {}
        self._load_vars(self.persist.load("vars", {}))
        tables = self.persist.load("tables", {})
        self.tables: dict[str, dict[str, Any]] = _clean_tables(tables if isinstance(tables, dict) else {}, self._problem)

    def _problem(self, text: str) -> None:
        self.load_problems.append(text)
        log.warning("simulator state: %s (dropped; defaults stand)", text)

    def _load_vars(self, raw: Any) -> None:
        if not isinstance(raw, dict):
            if raw:
                self._problem("vars.json is not an object")
            return
        points = raw.get("points", {})
        for robot, pts in (points.items() if isinstance(points, dict) else ()):
            if not (isinstance(robot, str) and robot.isdigit() and 1 <= int(robot) <= 4) or not isinstance(pts, dict):
                self._problem(f"vars.json: points of robot {robot!r} are not a table")
                continue
            for name, p in pts.items():
                try:
                    canon = point_name(name)  # older files kept G001 next to GP0001
                except VarError:
                    self._problem(f"vars.json: robot {robot} point {name!r}: not a global point name")
                    continue
                clean = _clean_point(p)
                if clean is None:
                    self._problem(f"vars.json: robot {robot} point {name}: invalid values")
                    continue
                self.points.setdefault(robot, {})[canon] = clean
        variables = raw.get("variables", {})
        for name, v in (variables.items() if isinstance(variables, dict) else ()):
            try:
                canon, _ = var_name(name)
            except VarError:
                self._problem(f"vars.json: variable {name!r}: not a global variable name")
                continue
            clean = _clean_var(canon, v)
            if clean is None:
                self._problem(f"vars.json: variable {name}: invalid value or note")
                continue
            self.variables[canon] = clean

    def save(self) -> None:
        self.persist.save("vars", {"points": self.points, "variables": self.variables})

    def save_tables(self) -> None:
        self.persist.save("tables", self.tables)

    # --- global points
    def robot_points(self, robot: int) -> dict[str, dict]:
        return self.points.setdefault(str(robot), {})

    def set_point(self, robot: int, name: str, coord: int, pos: list[float], note: str, *, configuration: int = 0,
                  tool: int = 0, user: int = 0) -> None:
        self.robot_points(robot)[point_name(name)] = {"coord": coord, "pos": [float(x) for x in pos], "note": note,
                                                      "configuration": configuration, "tool": tool, "user": user}
        self.save()

    def clear_point(self, robot: int, name: str) -> bool:
        gone = self.robot_points(robot).pop(point_name(name), None) is not None
        if gone:
            self.save()
        return gone

    def point(self, robot: int, name: str) -> dict | None:
        try:
            return self.robot_points(robot).get(point_name(name))
        except VarError:
            return None

    @staticmethod
    def wire_value(p: dict) -> list[float]:
        pos = [float(x) for x in p.get("pos", [])][:6]
        pos += [0.0] * (6 - len(pos))
        return [float(p.get("coord", 0)), float(p.get("configuration", 0)), *pos]

    # --- global variables
    def set_var(self, name: str, value: Any, note: str | None = None, vtype: int | None = None) -> dict:
        """Store a variable (the job runner's path: a value is coerced to the variable's type)."""
        canon, ntype = var_name(name)
        old = self.variables.get(canon, {})
        vtype = ntype if vtype in (None, 0) else vtype
        var = {
            "type": vtype,
            "value": value if vtype == 4 else coerce_var(canon, value, vtype),
            "note": old.get("note", "") if note is None else str(note),
        }
        self.variables[canon] = var
        self.save()
        return var

    def get_var(self, name: str) -> dict | None:
        try:
            return self.variables.get(var_name(name)[0])
        except VarError:
            return None


def vars_store(sim) -> VarStore:
    st = getattr(sim, "_var_store", None)
    if st is None:
        st = VarStore(sim.state_dir)
        sim._var_store = st
    return st


def _num(v: Any, default: float = 0.0) -> float:
    f = _finite(v)
    return default if f is None else f


def _int(v: Any, default: int = 0) -> int:
    f = _finite(v)
    return default if f is None else int(f)


def _err(sim, robot: int, en: str, zh: str, code: int = codes.VAR_REFUSED) -> None:
    sim.message("error", code, en, zh, robot=robot)


def _refuse(sim, robot: int, exc: Refusal) -> None:
    _err(sim, robot, exc.en, exc.zh, exc.code)


_guarded = guard(VarError, _refuse)


def _paged(items: list[tuple[str, Any]], start: Any, size_of) -> tuple[list[tuple[str, Any]], str | None]:
    """The items from ``start`` (a name; None: the first) that fit in one reply, and the name of the
    first one left out (None when all fit)."""
    if start:
        items = [it for it in items if it[0] >= str(start).strip().upper()]
    used, out = 0, []
    for k, v in items:
        used += size_of(k, v)
        if used > REPLY_BUDGET and out:
            return out, k
        out.append((k, v))
    return out, None


# -------------------------------------------------------------------------------- global points


@handles("GLOBAL_ALLPOSITION_INQUIRE")
def _all_points(sim, req):
    """0x5603 ``{robot, globalPosition, note, tool, user}`` in name order; past ~60 KB the answer
    stops and ``next`` names the first point left out (ask again with ``start``: an extension)."""
    st = vars_store(sim)
    pts = sorted(st.robot_points(req.robot).items())
    page, nxt = _paged(pts, req.get("start"), lambda k, v: 70 + 14 * len(v.get("pos", [])) + len(v.get("note", "").encode()))
    payload = {
        "robot": req.robot,
        "globalPosition": {k: st.wire_value(v) for k, v in page},
        "note": {k: v.get("note", "") for k, v in page},
        "tool": {k: v.get("tool", 0) for k, v in page},
        "user": {k: v.get("user", 0) for k, v in page},
    }
    if nxt is not None:
        payload["next"] = nxt
    sim.reply(req, "GLOBAL_ALLPOSITION_RESPOUND", payload)


def _point_payload(sim, robot: int, name: str) -> dict:
    st = vars_store(sim)
    p = st.point(robot, name)
    out = {
        "robot": robot,
        "posName": name,
        "posValue": st.wire_value(p) if p else [],
        "posNote": p.get("note", "") if p else "",
    }
    if p:
        out["tool"], out["user"] = p.get("tool", 0), p.get("user", 0)
    return out


def _frame_number(sim, robot: int, req, key: str, current: int, defined: dict, what: str, name: str) -> int:
    raw = req.get(key)
    num = current if raw is None else _int(raw, -1)
    if not 0 <= num <= 9:
        raise VarError(f"global point {name}: '{key}' must be 0-9, not {raw!r}", f"全局点 {name}：{key} 必须为0-9")
    if num != 0 and num not in defined:
        raise VarError(
            f"global point {name}: {what} {num} is not defined: set or calibrate it first, or use another {what}",
            f"全局点 {name}：{'工具' if what == 'tool' else '用户坐标'}{num}未定义",
        )
    return num


@handles("GLOBAL_POSITION_SET")
@_guarded
def _set_point(sim, req):
    """0x5604: store a point (``pos: []`` clears it). A Cartesian point keeps the tool (and a user
    point the user frame) it was taught with: ``tool``/``user`` fields, else the current ones."""
    name = point_name(req.get("posName"))
    if req.robot not in sim.robots:
        raise VarError(f"global point {name}: robot {req.robot} does not exist", f"全局点 {name}：机器人{req.robot}不存在")
    st = vars_store(sim)
    pos = req.get("pos")
    if pos == []:
        st.clear_point(req.robot, name)
        sim.push("GLOBAL_POSITION_RESPOUND", _point_payload(sim, req.robot, name))
        return
    if not isinstance(pos, list) or not 1 <= len(pos) <= 16 or any(isinstance(x, (bool, str)) or _finite(x) is None for x in pos):
        raise VarError(f"global point {name}: 'pos' must be a list of 1-16 finite numbers", f"全局点 {name}：pos 必须是1-16个有效数值")
    coord = _int(req.get("coord", 0), -1)
    if coord not in (0, 1, 2, 3) or isinstance(req.get("coord"), bool):
        raise VarError(f"global point {name}: 'coord' must be 0 joint, 1 base, 2 tool or 3 user, not {req.get('coord')!r}",
                       f"全局点 {name}：coord 必须为0-3")
    if coord != 0 and len(pos) < 6:
        raise VarError(f"global point {name}: a Cartesian point needs six values [x, y, z, A, B, C]", f"全局点 {name}：笛卡尔点需要6个数值")
    r = sim.robot(req.robot)
    tool = user = 0
    if coord != 0:
        tool = _frame_number(sim, req.robot, req, "tool", r.tool, r.tools, "tool", name)
    if coord == 3:
        user = _frame_number(sim, req.robot, req, "user", r.user, r.users, "user frame", name)
    config = _int(req.get("configuration", 0), -1)
    if not 0 <= config <= 2**31 - 1:
        raise VarError(f"global point {name}: 'configuration' must be a whole number 0 or more", f"全局点 {name}：configuration 无效")
    note = check_note(f"global point {name}", req.get("note", ""))
    st.set_point(req.robot, name, coord, [float(x) for x in pos], note, configuration=config, tool=tool, user=user)
    sim.push("GLOBAL_POSITION_RESPOUND", _point_payload(sim, req.robot, name))


@handles("GLOBAL_POSITION_INQUIRE")
def _get_point(sim, req):
    try:
        name = point_name(req.get("posName"))
    except VarError:
        name = str(req.get("posName", "") or "")  # no such point: answered empty, like an undefined one
    sim.reply(req, "GLOBAL_POSITION_RESPOUND", _point_payload(sim, req.robot, name))


def point_target(sim, robot: int, name: str) -> tuple[list[float], int] | None:
    """``(values, coord)`` of a global point for a go-to, or None when it is not defined. A point
    taught with another tool (or user frame) than the current one is refused (MotionError): moving
    the current TCP to it would not reach the taught place."""
    from .motion import MotionError

    p = vars_store(sim).point(robot, name)
    if p is None:
        return None
    canon = point_name(name)
    r = sim.robot(robot)
    if p["coord"] != 0 and p.get("tool", 0) != r.tool:
        raise MotionError(f"point {canon} was taught with tool {p.get('tool', 0)}, the current tool is {r.tool}: select tool {p.get('tool', 0)}",
                          f"点{canon}以工具{p.get('tool', 0)}示教，当前工具为{r.tool}")
    if p["coord"] == 3 and p.get("user", 0) != r.user:
        raise MotionError(f"point {canon} is in user frame {p.get('user', 0)}, the current user frame is {r.user}: select user frame {p.get('user', 0)}",
                          f"点{canon}在用户坐标{p.get('user', 0)}中，当前用户坐标为{r.user}")
    return list(p["pos"]), int(p["coord"])


# ----------------------------------------------------------------------------- global variables


def _var_payload(sim, name: str, vtype: int) -> dict:
    var = vars_store(sim).get_var(name)
    out = {"varType": vtype, "varName": name, "varNote": var.get("note", "") if var else ""}
    if vtype == 4:
        out["varValue"] = 0.0
        out["varString"] = str(var["value"]) if var else ""
    else:
        out["varValue"] = float(var["value"]) if var else 0.0
    return out


def _typed_name(req) -> tuple[str, int]:
    name, vtype = var_name(req.get("varName"))
    given = req.get("varType")
    if given is not None and _int(given, -1) != vtype:
        raise VarError(
            f"global variable {name} is a {VAR_TYPE_WORD[vtype]} (varType {vtype}), not varType {given!r}",
            f"全局变量 {name} 的类型为{vtype}，不是{given!r}",
        )
    return name, vtype


@handles("GLOBAL_VARIANT_SET")
@_guarded
def _set_var(sim, req):
    """0x5607: one variable; the value must fit its type (GI001 refuses 1.5). Pushes 0x560C, the
    changed variable (docs/points-and-frames.md: the spec names no push for this word)."""
    name, vtype = _typed_name(req)
    value = check_var_value(name, vtype, req.get("varValue", 0), req.get("varString"))
    note = req.get("varNote")
    note = None if note is None else check_note(f"global variable {name}", note)
    vars_store(sim).set_var(name, value, note, vtype)
    sim.push("GLOBAL_VARIANT_RESPOUND", _var_payload(sim, name, vtype))


@handles("GLOBAL_VARIANT_INQUIRE")
def _list_vars(sim, req):
    """0x5609: the variables of ``varType`` in name order (paged like 0x5603 past ~60 KB)."""
    vtype = _int(req.get("varType"), 2)
    if vtype not in VAR_PREFIX:
        _err(sim, req.robot, f"global variables: varType must be 1 bool, 2 int, 3 double or 4 string, not {req.get('varType')!r}",
             "全局变量：varType 必须为1-4")
        return sim.reply(req, "GLOBAL_VARIANT_RESPOND", {"varType": vtype, "varNum": 0, "varList": []})
    prefix = VAR_PREFIX[vtype]
    st = vars_store(sim)
    rows = sorted((k, v) for k, v in st.variables.items() if k.startswith(prefix))
    page, nxt = _paged(rows, req.get("start"), lambda k, v: 60 + len(str(v["value"]).encode()) + len(v.get("note", "").encode()))
    items = []
    for k, v in page:
        item = {"varName": k, "varNote": v.get("note", "")}
        if vtype == 4:
            item["varValue"], item["varString"] = 0.0, str(v["value"])
        else:
            item["varValue"] = float(v["value"])
        items.append(item)
    payload = {"varType": vtype, "varNum": len(items), "varList": items}
    if nxt is not None:
        payload["next"] = nxt
    sim.reply(req, "GLOBAL_VARIANT_RESPOND", payload)


@handles("GLOBAL_VARIANT_INQUIRE_560B")
def _get_var(sim, req):
    try:
        name, vtype = _typed_name(req)
    except VarError:
        # no such variable (or the wrong varType for its name): answered empty, like an unset one
        name, vtype = str(req.get("varName", "") or ""), _int(req.get("varType"), 3)
        sim.reply(req, "GLOBAL_VARIANT_RESPOUND", {"varType": vtype, "varName": name, "varValue": 0.0, "varNote": ""})
        return
    sim.reply(req, "GLOBAL_VARIANT_RESPOUND", _var_payload(sim, name, vtype))


# ------------------------------------------------------------------------------ local variables


def _local_context(sim, robot: int, jobname: Any = None):
    """(job name, points, variables) of the named job, else the running job, else the open job;
    None when there is none (a named job that does not exist raises VarError)."""
    from . import jobs, runner

    run = runner.run_of(sim, robot)
    if jobname:
        name, sfx = jobs.split_name(jobname)
        if run is not None and run.job.name == name:
            return run.job.name, run.job.points, run.variables
        try:
            job = jobs.store(sim).load(robot, name, sfx)
        except jobs.JobError as exc:
            raise VarError(exc.en, exc.zh) from None
        return job.name, job.points, {k: v.get("value", 0) for k, v in job.variables.items()}
    if run is not None:
        return run.job.name, run.job.points, run.variables
    try:
        job = jobs.store(sim).current(robot)
    except jobs.JobError:
        return None
    return job.name, job.points, {k: v.get("value", 0) for k, v in job.variables.items()}


def _jobname(req) -> Any:
    return req.get("jobname", req.get("jobName"))


def _local_point(sim, req, reply_name: str, width: int):
    name = str(req.get("varname", req.get("varName", "")) or "").strip().upper()
    pos: list[float] = []
    job = ""
    try:
        ctx = _local_context(sim, req.robot, _jobname(req))
    except VarError as exc:
        _refuse(sim, req.robot, exc)
        ctx = None
    if ctx is not None:
        job, points, _ = ctx
        p = points.get(name)
        if p is None and name[:1] in "PE":
            # P001 and P0001 name the same point
            digits = name[1:]
            for k in points:
                if k[:1] == name[:1] and k[1:].lstrip("0") == digits.lstrip("0"):
                    p = points[k]
                    break
        if p is not None:
            data = [float(x) for x in p.get("data", [])]
            pos = [float(p.get("ctype", 0)), 0.0, *data]
            pos = (pos + [0.0] * width)[:width]
    sim.reply(req, reply_name, {"robot": req.robot, "jobname": job, "varname": name, "pos": pos})


@handles("LOCAL_POS_P_VAR_INQUIRE")
def _local_p(sim, req):
    _local_point(sim, req, "LOCAL_POS_P_VAR_RESPOND", 8)


@handles("LOCAL_POS_E_VAR_INQUIRE")
def _local_e(sim, req):
    _local_point(sim, req, "LOCAL_POS_E_VAR_RESPOND", 11)


@handles("LOCAL_POS_VALUE_VAR_INQUIRE")
def _local_value(sim, req):
    name = str(req.get("varname", req.get("varName", "")) or "").strip().upper()
    vtype = _int(req.get("vartype", req.get("varType")), var_type(name)) or var_type(name)
    job, exists, value = "", False, 0
    try:
        ctx = _local_context(sim, req.robot, _jobname(req))
    except VarError as exc:
        _refuse(sim, req.robot, exc)
        ctx = None
    if ctx is not None:
        job, _, variables = ctx
        if name in variables:
            exists, value = True, variables[name]
    sim.reply(
        req,
        "LOCAL_POS_VALUE_VAR_RESPOND",
        {"robot": req.robot, "isExist": exists, "jobname": job, "vartype": vtype, "varname": name, "value": value},
    )


# ------------------------------------------------------------------------ keyed parameter tables


def _table(sim, table: str, key: str) -> Any:
    return vars_store(sim).tables.get(table, {}).get(key)


def _store_table(sim, table: str, key: str, value: Any) -> None:
    st = vars_store(sim)
    st.tables.setdefault(table, {})[key] = value
    st.save_tables()


_EMPTY_RANGE = {"maxX": "", "maxY": "", "maxZ": "", "minX": "", "minY": "", "minZ": ""}


def _remote_default(robot: int) -> dict:
    return {"robot": robot, "jobFile": [{"name": "", "times": 1} for _ in range(10)], "remoteDefaultSpeed": 15}


@handles("REMOTE_JOBFILE_SET")
def _remote_set(sim, req):
    if not isinstance(req.payload, dict) or not isinstance(req.get("jobFile"), list):
        return _err(sim, req.robot, "remote job files: 'jobFile' must be a list of {name, times}", "远程作业文件格式错误")
    entries = []
    for e in req.get("jobFile")[:10]:
        e = e if isinstance(e, dict) else {}
        entries.append({"name": str(e.get("name", "") or ""), "times": max(0, _int(e.get("times", 1), 1))})
    entries += [{"name": "", "times": 1} for _ in range(10 - len(entries))]
    value = {"robot": req.robot, "jobFile": entries, "remoteDefaultSpeed": _int(req.get("remoteDefaultSpeed", 15), 15)}
    _store_table(sim, "remote_jobfile", str(req.robot), value)
    sim.push("REMOTE_JOBFILE_RESPOND", value)


@handles("REMOTE_JOBFILE_INQUIRE")
def _remote_get(sim, req):
    sim.reply(req, "REMOTE_JOBFILE_RESPOND", _table(sim, "remote_jobfile", str(req.robot)) or _remote_default(req.robot))


@handles("RESERVE_EXE_STATE_INQUIRE")
def _reserve(sim, req):
    """The reservation queue is the remote job list; the running remote job is ``current``."""
    from . import runner

    remote = _table(sim, "remote_jobfile", str(req.robot)) or _remote_default(req.robot)
    run = runner.run_of(sim, req.robot)
    current = {"station": 0, "name": "", "times": 0, "count": 0, "status": 0}
    if run is not None:
        current = {"station": 1, "name": run.job.name, "times": run.cycle_total, "count": run.cycle_count, "status": 2}
    queue = [
        {"station": i + 1, "name": e["name"], "times": e["times"], "count": 0, "status": 3 if e["name"] else 0}
        for i, e in enumerate(remote["jobFile"])
    ]
    sim.reply(req, "RESERVE_EXE_STATE_RESPOND", {"robot": req.robot, "current": current, "queue": queue})


def _range_values(src: Any) -> dict | None:
    if not isinstance(src, dict):
        return None
    out = {}
    for k in _EMPTY_RANGE:
        v = src.get(k, "")
        out[k] = "" if v in ("", None) else str(v)
    return out


@handles("VISION_RANGE_SET")
def _vision_range_set(sim, req):
    rng = _range_values(req.get("visionRange"))
    if rng is None:
        return _err(sim, req.robot, "vision range: 'visionRange' must be an object", "视觉范围格式错误")
    key = f"{req.robot}:{_int(req.get('visionNum', 0))}"
    _store_table(sim, "vision_range", key, rng)
    sim.push("VISION_RANGE_RESPOND", rng)


@handles("VISION_RANGE_INQUIRE")
def _vision_range_get(sim, req):
    key = f"{req.robot}:{_int(req.get('visionNum', 0))}"
    sim.reply(req, "VISION_RANGE_RESPOND", _table(sim, "vision_range", key) or dict(_EMPTY_RANGE))


def _zone_default(robot: int, num: int) -> dict:
    return {"robot": robot, "num": num, "param": {**_EMPTY_RANGE, "port": 0, "value": 0, "enable": False}}


@handles("ROBOT_INTERFERRANGE_SET")
def _zone_set(sim, req):
    num = _int(req.get("num", 1), 1)
    param = req.get("param")
    if isinstance(param, list) and param and isinstance(param[0], dict):
        param = param[0]
    if not isinstance(param, dict):
        return _err(sim, req.robot, f"interference zone {num}: 'param' must be an object", f"干涉区{num}格式错误")
    value = _zone_default(req.robot, num)
    value["param"].update(_range_values(param) or {})
    value["param"]["port"] = _int(param.get("port", 0))
    value["param"]["value"] = 1 if _int(param.get("value", 0)) else 0
    en = param.get("enable", False)
    value["param"]["enable"] = en if isinstance(en, bool) else str(en).lower() in ("1", "true")
    _store_table(sim, "interference", f"{req.robot}:{num}", value)
    sim.push("ROBOT_INTERFERRANGE_RESPOND", value)


@handles("ROBOT_INTERFERRANGE_INQUIRE")
def _zone_get(sim, req):
    num = _int(req.get("num", 1), 1)
    sim.reply(req, "ROBOT_INTERFERRANGE_RESPOND", _table(sim, "interference", f"{req.robot}:{num}") or _zone_default(req.robot, num))


# --------------------------------------------------------------------------- tool and user calibration
#
# Tool (7 points, calibration.py): 0x3802 {toolNum, pointNum 0..6} records the robot's current
# joints as that point and answers 0x3803 {pointNum, pos} (the joints); 0x3812 -> 0x3813 reads a
# recorded point back; 0x3814 -> 0x3815 {state: [0/1 x 7]}; 0x3816 clears one point (pointNum 7 or
# more: all). 0x3801 {toolNum} computes the tool from the points and sets it (0x3807 pushed);
# 0x3804 {result, toolNum, error (RMS mm), maxError, tool} answers, or {result: false, reason}.
# User frame (3 points): 0x3C03 {userNum, inquire O|X|Y} records the current TCP (base frame, current
# tool) as that point and answers 0x3C04 {userNum, inquire, status, pos}; 0x3C08 O/X/Y reads it
# back (core.py); 0x3C01 {userNum, cacl?} computes the frame from ``cacl`` (three poses) or the
# recorded points and sets it (0x3C09 pushed); 0x3C02 {result, status {O, X, Y}, userNum, pos,
# xyAngle} answers, or {result: false, status, reason}. 0x3006 goes to a recorded point.


def _cal(sim) -> dict:
    return vars_store(sim).tables.setdefault("tool_calibration", {})


def _tool_num(sim, req) -> int:
    raw = req.get("toolNum", 1)
    num = _int(raw, -1)
    if not 1 <= num <= 9:
        raise VarError(f"tool calibration: toolNum must be 1-9 (tool 0 is the bare flange), not {raw!r}",
                       f"工具标定：工具号必须为1-9（工具0为法兰），不是{raw!r}", codes.TOOL_CALIBRATION_FAILED)
    return num


def _tool_key(sim, req) -> tuple[str, int]:
    return f"{req.robot}:{_tool_num(sim, req)}", _int(req.get("pointNum", 0), -1)


def _marks(pts: dict) -> list[int]:
    return [1 if str(i) in pts else 0 for i in range(TOOL_POINTS)]


@handles("TOOLCALIBRATION_INQUIRE")
@_guarded
def _tool_record(sim, req):
    key, n = _tool_key(sim, req)
    if not 0 <= n < TOOL_POINTS:
        raise VarError(f"tool calibration point {req.get('pointNum')!r} does not exist (0..6)", f"工具标定点{n}不存在",
                       codes.TOOL_CALIBRATION_FAILED)
    joints = [float(x) for x in sim.robot(req.robot).joints]
    _cal(sim).setdefault(key, {})[str(n)] = joints
    vars_store(sim).save_tables()
    sim.reply(req, "TOOLCALIBRATION_RESPOND", {"pointNum": n, "pos": joints})


@handles("TOOL_CALIBRATION_POINTS_POS_INQUIRE")
@_guarded
def _tool_point(sim, req):
    key, n = _tool_key(sim, req)
    pos = _cal(sim).get(key, {}).get(str(n), [0.0] * 6)
    sim.reply(req, "TOOL_CALIBRATION_POINTS_POS_RESPOND", {"pointNum": n, "pos": pos})


@handles("TOOL_CALIBRATION_MARK_INQUIRE")
@_guarded
def _tool_marks(sim, req):
    key, _ = _tool_key(sim, req)
    sim.reply(req, "TOOL_CALIBRATION_MARK_RESPOND", {"state": _marks(_cal(sim).get(key, {}))})


@handles("TOOL_CALIBRATION_MARK_CLEAR")
@_guarded
def _tool_clear(sim, req):
    key, n = _tool_key(sim, req)
    pts = _cal(sim).get(key, {})
    if 0 <= n < TOOL_POINTS:
        pts.pop(str(n), None)
    else:
        pts.clear()
    vars_store(sim).save_tables()
    sim.push("TOOL_CALIBRATION_MARK_RESPOND", {"state": _marks(pts)})


@handles("TOOLCALIBRATION_SET")
def _tool_calc(sim, req):
    from . import core

    robot = req.robot

    def fail(num, en: str, zh: str):
        label = f"tool {num}" if num is not None else "tool"
        _err(sim, robot, f"{label} calibration failed: {en}", f"工具{num if num is not None else ''}标定失败：{zh}",
             codes.TOOL_CALIBRATION_FAILED)
        out = {"result": False, "error": -1.0, "reason": en}
        if num is not None:
            out["toolNum"] = num
        sim.push("TOOLCALIBRATION_RESULT", out)

    try:
        num = _tool_num(sim, req)
    except VarError as exc:
        return fail(None, exc.en, exc.zh)
    if robot not in sim.robots:
        return fail(num, f"robot {robot} does not exist", f"机器人{robot}不存在")
    pts = _cal(sim).get(f"{robot}:{num}", {})
    missing = [i for i in range(TOOL_POINTS) if str(i) not in pts]
    if missing:
        return fail(num, f"points {', '.join(map(str, missing))} are not recorded", f"标定点{', '.join(map(str, missing))}未记录")
    r = sim.robot(robot)
    kin = sim.motion.kin(robot)
    flanges = [kin.fk_mat([float(x) for x in pts[str(i)]][: r.axes], [0.0] * 6) for i in range(TOOL_POINTS)]
    try:
        res = tool_from_poses(flanges)
    except CalibrationError as exc:
        return fail(num, exc.en, exc.zh)
    old = sim.params.find(CATALOG.code("TOOLPARAMETER_SET"), {"toolNum": num, "robot": robot}) or {}
    note = old.get("tool", {}).get("note", "") if isinstance(old.get("tool"), dict) else ""
    tool = {k: round(v, 6) for k, v in zip(("x", "y", "z", "A", "B", "C"), res.pose)}
    payload = {"robot": robot, "toolNum": num, "tool": {**tool, "note": note}}
    problem = core.apply_tool(sim, payload)
    if problem:
        return fail(num, problem, problem)
    sim.params.put(CATALOG.code("TOOLPARAMETER_SET"), payload)
    sim.params.save()
    sim.push("TOOLPARAMETER_RESPOND", {"robot": robot, "toolNum": num, "tool": {**tool, "note": note}})
    sim.push("TOOLCALIBRATION_RESULT", {"result": True, "toolNum": num, "error": round(res.rms, 4),
                                        "maxError": round(res.max_error, 4), "tool": tool})
    sim.message("info", codes.CALIBRATED,
                f"tool {num} calibrated: TCP error {res.rms:.3f} mm RMS, {res.max_error:.3f} mm at point {res.worst}",
                f"工具{num}标定完成：TCP误差{res.rms:.3f}mm（均方根），点{res.worst}误差{res.max_error:.3f}mm", robot=robot)


def _ucal(sim) -> dict:
    return vars_store(sim).tables.setdefault("user_calibration", {})


def _user_num(req) -> int:
    raw = req.get("userNum", 1)
    num = _int(raw, -1)
    if not 1 <= num <= 9:
        raise VarError(f"user frame calibration: userNum must be 1-9 (user 0 is the base frame), not {raw!r}",
                       f"用户坐标标定：用户号必须为1-9（用户0为基坐标），不是{raw!r}", codes.USER_CALIBRATION_FAILED)
    return num


def user_calibration_point(sim, robot: int, num: int, which: str) -> list[float] | None:
    """The recorded O/X/Y point of user frame ``num`` (base-frame TCP pose), or None."""
    p = _ucal(sim).get(f"{robot}:{num}", {}).get(which)
    return [float(x) for x in p] if p else None


def _ustatus(sim, robot: int, num: int) -> dict[str, bool]:
    pts = _ucal(sim).get(f"{robot}:{num}", {})
    return {k: k in pts for k in "OXY"}


@handles("USERCALIBRATION_RECORD")
@_guarded
def _user_record(sim, req):
    num = _user_num(req)
    which = str(req.get("inquire", "") or "").strip().upper()
    if which not in ("O", "X", "Y"):
        raise VarError(f"user frame {num} calibration: 'inquire' must be \"O\", \"X\" or \"Y\", not {req.get('inquire')!r}",
                       f"用户坐标{num}标定：inquire 必须为 O、X 或 Y", codes.USER_CALIBRATION_FAILED)
    robot = req.robot
    if robot not in sim.robots:
        raise VarError(f"user frame {num} calibration: robot {robot} does not exist", f"机器人{robot}不存在", codes.USER_CALIBRATION_FAILED)
    pose = [round(v, 6) for v in sim.motion.position(robot, 1)]
    _ucal(sim).setdefault(f"{robot}:{num}", {})[which] = pose
    vars_store(sim).save_tables()
    sim.reply(req, "USERCALIBRATION_RECORD_RESPOND", {"userNum": num, "inquire": which, "status": True, "pos": pose})


def _given_points(cacl: Any) -> list[list[float]] | None:
    """The three poses of ``cacl`` when the pendant sent real ones (the spec's example is all zeros)."""
    if not isinstance(cacl, list) or len(cacl) != 3:
        return None
    out = []
    for p in cacl:
        if not isinstance(p, list) or len(p) < 3 or any(_finite(x) is None or isinstance(x, (bool, str)) for x in p):
            return None
        out.append([float(x) for x in p[:6]] + [0.0] * (6 - min(6, len(p))))
    return None if all(not any(p) for p in out) else out


@handles("USERCALIBRATION_CALC")
def _user_calc(sim, req):
    from . import core

    robot = req.robot

    def fail(num, en: str, zh: str, status=None):
        label = f"user frame {num}" if num is not None else "user frame"
        _err(sim, robot, f"{label} calibration failed: {en}", f"用户坐标{num if num is not None else ''}标定失败：{zh}",
             codes.USER_CALIBRATION_FAILED)
        out = {"result": False, "status": status or {k: False for k in "OXY"}, "reason": en}
        if num is not None:
            out["userNum"] = num
        sim.reply(req, "USERCALIBRATION_RESULT", out)

    try:
        num = _user_num(req)
    except VarError as exc:
        return fail(None, exc.en, exc.zh)
    if robot not in sim.robots:
        return fail(num, f"robot {robot} does not exist", f"机器人{robot}不存在")
    given = _given_points(req.get("cacl"))
    if given is not None:
        # points sent with the request count as recorded (0x3C08 O/X/Y and 0x3006 find them)
        _ucal(sim)[f"{robot}:{num}"] = {k: [round(v, 6) for v in p] for k, p in zip("OXY", given)}
        vars_store(sim).save_tables()
    status = _ustatus(sim, robot, num)
    missing = [k for k in "OXY" if not status[k]]
    if missing:
        return fail(num, f"point{'s' if len(missing) > 1 else ''} {', '.join(missing)} not recorded (0x3C03)",
                    f"{'、'.join(missing)}点未记录", status)
    o, x, y = (user_calibration_point(sim, robot, num, k) for k in "OXY")
    try:
        res = user_frame_from_points(o, x, y)
    except CalibrationError as exc:
        return fail(num, exc.en, exc.zh, status)
    pose = [round(v, 6) for v in res.pose]
    payload = {"robot": robot, "userNum": num, "pos": pose}
    problem = core.apply_user(sim, payload)
    if problem:
        return fail(num, problem, problem, status)
    sim.params.put(CATALOG.code("USERPARAMETER_SET"), payload)
    sim.params.save()
    sim.motion.jog_stop(robot)
    sim.reply(req, "USERCALIBRATION_RESULT", {"result": True, "status": status, "userNum": num, "pos": pose,
                                              "xyAngle": round(res.xy_angle, 3)})
    sim.push("USERPOSDATA_RESPOND", {"inquire": "Calibration", "pos": pose, "status": True, "userNum": num})


# --- load-time validation of tables.json -------------------------------------------------------------------


def _clean_remote(v: Any) -> Any:
    if not isinstance(v, dict) or not isinstance(v.get("jobFile"), list) or len(v["jobFile"]) != 10:
        return None
    for e in v["jobFile"]:
        if not isinstance(e, dict) or not isinstance(e.get("name"), str) or not isinstance(e.get("times"), int) or e["times"] < 0:
            return None
    return v if isinstance(v.get("robot"), int) and isinstance(v.get("remoteDefaultSpeed"), int) else None


def _clean_range(v: Any) -> Any:
    return v if isinstance(v, dict) and set(v) == set(_EMPTY_RANGE) and all(isinstance(x, str) for x in v.values()) else None


def _clean_zone(v: Any) -> Any:
    if not isinstance(v, dict) or not isinstance(v.get("param"), dict):
        return None
    p = v["param"]
    ok = all(isinstance(p.get(k), str) for k in _EMPTY_RANGE) and isinstance(p.get("port"), int) \
        and p.get("value") in (0, 1) and isinstance(p.get("enable"), bool)
    return v if ok else None


def _finite_list(v: Any, lo: int, hi: int) -> bool:
    return isinstance(v, list) and lo <= len(v) <= hi and all(
        not isinstance(x, (bool, str)) and _finite(x) is not None for x in v)


def _clean_tool_points(v: Any) -> Any:
    if not isinstance(v, dict):
        return None
    return {k: [float(x) for x in p] for k, p in v.items() if k in {str(i) for i in range(TOOL_POINTS)} and _finite_list(p, 1, 16)}


def _clean_user_points(v: Any) -> Any:
    if not isinstance(v, dict):
        return None
    return {k: [float(x) for x in p] for k, p in v.items() if k in ("O", "X", "Y") and _finite_list(p, 6, 6)}


def _clean_count(v: Any) -> Any:
    return v if isinstance(v, int) and not isinstance(v, bool) and v >= 0 else None


_TABLE_CHECKS = {
    "remote_jobfile": _clean_remote,
    "vision_range": _clean_range,
    "interference": _clean_zone,
    "tool_calibration": _clean_tool_points,
    "user_calibration": _clean_user_points,
    "cycle_total": _clean_count,
}


def _clean_tables(raw: dict, report) -> dict:
    out: dict[str, dict] = {}
    for table, entries in raw.items():
        check = _TABLE_CHECKS.get(table)
        if check is None or not isinstance(entries, dict):
            report(f"tables.json: unknown or malformed table {table!r}")
            continue
        for key, value in entries.items():
            clean = check(value)
            if clean is None:
                report(f"tables.json: {table} {key}: invalid entry")
                continue
            out.setdefault(table, {})[key] = clean
    return out

"""Global positions and variables, local variable queries, and keyed parameter tables.

Persisted in ``<state_dir>/vars.json`` (global points per robot, global variables) and
``<state_dir>/tables.json`` (remote job files, vision ranges, interference zones: parameters
that exist once per robot/number, which a flat parameter store would overwrite).

Global point values on the wire (0x5603/0x5606) are 8 numbers: ``[coord, 0, a1..a6]`` (the spec
shows 8 with "pad the last two with 0 for a 4-axis robot"; we put the coordinate mode first).
Local variables and points are answered from the job running on that robot, else its open job.
"""

from __future__ import annotations

import math
import re
from typing import Any

from protocol.catalog import CATALOG

from . import refusals as codes
from .jobfile import coerce_var, var_type
from .registry import handles
from .state import Persistence

_GP = re.compile(r"^G(P)?\d{1,4}$", re.I)
_GV = re.compile(r"^G[BID]\d{1,4}$", re.I)


class VarStore:
    def __init__(self, state_dir):
        self.persist = Persistence(state_dir)
        raw = self.persist.load("vars", {}) or {}
        self.points: dict[str, dict[str, dict]] = raw.get("points", {}) if isinstance(raw, dict) else {}
        self.variables: dict[str, dict] = raw.get("variables", {}) if isinstance(raw, dict) else {}
        tables = self.persist.load("tables", {})
        self.tables: dict[str, dict[str, Any]] = tables if isinstance(tables, dict) else {}

    def save(self) -> None:
        self.persist.save("vars", {"points": self.points, "variables": self.variables})

    def save_tables(self) -> None:
        self.persist.save("tables", self.tables)

    # --- global points
    def robot_points(self, robot: int) -> dict[str, dict]:
        return self.points.setdefault(str(robot), {})

    def set_point(self, robot: int, name: str, coord: int, pos: list[float], note: str) -> None:
        self.robot_points(robot)[name] = {"coord": coord, "pos": pos, "note": note}
        self.save()

    def point(self, robot: int, name: str) -> dict | None:
        return self.robot_points(robot).get(name)

    @staticmethod
    def wire_value(p: dict) -> list[float]:
        pos = [float(x) for x in p.get("pos", [])][:6]
        pos += [0.0] * (6 - len(pos))
        return [float(p.get("coord", 0)), 0.0, *pos]

    # --- global variables
    def set_var(self, name: str, value: Any, note: str | None = None, vtype: int | None = None) -> dict:
        old = self.variables.get(name, {})
        var = {
            "type": vtype or var_type(name),
            "value": coerce_var(name, value, vtype),
            "note": old.get("note", "") if note is None else str(note),
        }
        self.variables[name] = var
        self.save()
        return var

    def get_var(self, name: str) -> dict | None:
        return self.variables.get(name.upper())


def vars_store(sim) -> VarStore:
    st = getattr(sim, "_var_store", None)
    if st is None:
        st = VarStore(sim.state_dir)
        sim._var_store = st
    return st


def _num(v: Any, default: float = 0.0) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return default


def _int(v: Any, default: int = 0) -> int:
    try:
        return int(float(v))
    except (TypeError, ValueError):
        return default


def _err(sim, robot: int, en: str, zh: str, code: int = codes.VAR_REFUSED) -> None:
    sim.message("error", code, en, zh, robot=robot)


# -------------------------------------------------------------------------------- global points


@handles("GLOBAL_ALLPOSITION_INQUIRE")
def _all_points(sim, req):
    st = vars_store(sim)
    pts = st.robot_points(req.robot)
    sim.reply(
        req,
        "GLOBAL_ALLPOSITION_RESPOUND",
        {
            "robot": req.robot,
            "globalPosition": {k: st.wire_value(v) for k, v in sorted(pts.items())},
            "note": {k: v.get("note", "") for k, v in sorted(pts.items())},
        },
    )


def _point_payload(sim, robot: int, name: str) -> dict:
    st = vars_store(sim)
    p = st.point(robot, name)
    return {
        "robot": robot,
        "posName": name,
        "posValue": st.wire_value(p) if p else [],
        "posNote": p.get("note", "") if p else "",
    }


@handles("GLOBAL_POSITION_SET")
def _set_point(sim, req):
    name = str(req.get("posName", "") or "").strip().upper()
    if not _GP.match(name):
        return _err(sim, req.robot, f"invalid global point name {name!r} (G001 / GP0001)", f"全局点名 {name!r} 无效")
    pos = req.get("pos")
    if not isinstance(pos, list) or not pos or not all(isinstance(x, (int, float, str)) for x in pos):
        return _err(sim, req.robot, f"global point {name}: 'pos' must be a list of numbers", f"全局点 {name} 数据无效")
    try:
        values = [float(x) for x in pos]
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) for v in values):
        return _err(sim, req.robot, f"global point {name}: 'pos' must be a list of finite numbers", f"全局点 {name} 数据无效")
    vars_store(sim).set_point(req.robot, name, _int(req.get("coord", 0)), values, str(req.get("note", "") or ""))
    sim.push("GLOBAL_POSITION_RESPOUND", _point_payload(sim, req.robot, name))


@handles("GLOBAL_POSITION_INQUIRE")
def _get_point(sim, req):
    name = str(req.get("posName", "") or "").strip().upper()
    sim.reply(req, "GLOBAL_POSITION_RESPOUND", _point_payload(sim, req.robot, name))


# ----------------------------------------------------------------------------- global variables

_TYPE_PREFIX = {1: "GB", 2: "GI", 3: "GD"}


def _var_payload(sim, name: str, vtype: int) -> dict:
    var = vars_store(sim).get_var(name)
    return {
        "varType": vtype,
        "varName": name,
        "varValue": float(var["value"]) if var else 0.0,
        "varNote": var.get("note", "") if var else "",
    }


@handles("GLOBAL_VARIANT_SET")
def _set_var(sim, req):
    name = str(req.get("varName", "") or "").strip().upper()
    if not _GV.match(name):
        return _err(sim, req.robot, f"invalid global variable name {name!r} (GB001, GI001, GD001)", f"全局变量名 {name!r} 无效")
    vtype = _int(req.get("varType"), var_type(name)) or var_type(name)
    value = _num(req.get("varValue", 0), math.nan)
    if not math.isfinite(value):
        return _err(sim, req.robot, f"global variable {name}: 'varValue' must be a finite number", f"全局变量 {name} 数值无效")
    vars_store(sim).set_var(name, value, req.get("varNote"), vtype)
    sim.push("GLOBAL_VARIANT_RESPOUND", _var_payload(sim, name, vtype))


@handles("GLOBAL_VARIANT_INQUIRE")
def _list_vars(sim, req):
    vtype = _int(req.get("varType"), 2)
    prefix = _TYPE_PREFIX.get(vtype, "G")
    st = vars_store(sim)
    items = [
        {"varName": k, "varValue": float(v["value"]), "varNote": v.get("note", "")}
        for k, v in sorted(st.variables.items())
        if k.startswith(prefix)
    ]
    sim.reply(req, "GLOBAL_VARIANT_RESPOND", {"varType": vtype, "varNum": len(items), "varList": items})


@handles("GLOBAL_VARIANT_INQUIRE_560B")
def _get_var(sim, req):
    name = str(req.get("varName", "") or "").strip().upper()
    vtype = _int(req.get("varType"), var_type(name)) or var_type(name)
    sim.reply(req, "GLOBAL_VARIANT_RESPOUND", _var_payload(sim, name, vtype))


# ------------------------------------------------------------------------------ local variables


def _local_context(sim, robot: int):
    """(job name, points, variables) of the running job, else the open job, else None."""
    from . import jobs, runner

    run = runner.run_of(sim, robot)
    if run is not None:
        return run.job.name, run.job.points, run.variables
    try:
        job = jobs.store(sim).current(robot)
    except jobs.JobError:
        return None
    return job.name, job.points, {k: v.get("value", 0) for k, v in job.variables.items()}


def _local_point(sim, req, reply_name: str, width: int):
    name = str(req.get("varname", req.get("varName", "")) or "").strip().upper()
    ctx = _local_context(sim, req.robot)
    pos: list[float] = []
    job = ""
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
    ctx = _local_context(sim, req.robot)
    job, exists, value = "", False, 0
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
# Tool (7 points): 0x3802 {toolNum, pointNum 0..6} records the robot's current joints as that point
# and answers 0x3803 {pointNum, pos} (the joints); 0x3812 -> 0x3813 reads a recorded point back;
# 0x3814 -> 0x3815 {state: [0/1 x 7]}; 0x3816 clears one point (pointNum 7 or more: all).
# 0x3801 {toolNum} computes the tool from the points: 0..3 the tool tip on one fixed spot in four
# orientations (-> TCP position, least squares), 4 the reference, 5 moved straight along the wanted
# tool +X, 6 moved straight along the wanted tool +Z (-> orientation); the result is set as that tool
# (0x3807 pushed) and 0x3804 {result, error} answers (error: the position fit's RMS in mm).
# (User frame calibration, 0x3C01/0x3C03, is the core's.)

TOOL_POINTS = 7


def _sub3(a, b):
    return [a[i] - b[i] for i in range(3)]


def _cross3(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _norm3(a):
    n = math.sqrt(sum(x * x for x in a))
    return [x / n for x in a] if n > 1e-9 else None


def _solve(a: list[list[float]], b: list[float]) -> list[float] | None:
    """Gaussian elimination with partial pivoting; None when (nearly) singular."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        if abs(m[piv][col]) < 1e-9:
            return None
        m[col], m[piv] = m[piv], m[col]
        for r in range(n):
            if r != col:
                f = m[r][col] / m[col][col]
                for k in range(col, n + 1):
                    m[r][k] -= f * m[col][k]
    return [m[i][n] / m[i][i] for i in range(n)]


def tcp_from_points(flanges: list[list[list[float]]]) -> tuple[list[float], float] | None:
    """Tool tip offset t (flange frame) with R_i t + p_i = c for every flange pose; (t, rms) or None."""
    # least squares on [R_i  -I] [t; c] = -p_i, through the normal equations (6 x 6)
    rows, rhs = [], []
    for f in flanges:
        for i in range(3):
            rows.append([f[i][0], f[i][1], f[i][2]] + [-1.0 if j == i else 0.0 for j in range(3)])
            rhs.append(-f[i][3])
    ata = [[sum(r[i] * r[j] for r in rows) for j in range(6)] for i in range(6)]
    atb = [sum(r[i] * v for r, v in zip(rows, rhs)) for i in range(6)]
    sol = _solve(ata, atb)
    if sol is None:
        return None
    res = [sum(r[k] * sol[k] for k in range(6)) - v for r, v in zip(rows, rhs)]
    rms = math.sqrt(sum(x * x for x in res) / len(flanges))
    return sol[:3], rms


def _cal(sim) -> dict:
    return vars_store(sim).tables.setdefault("tool_calibration", {})


def _tool_key(req) -> tuple[str, int]:
    return f"{req.robot}:{_int(req.get('toolNum', 1), 1)}", _int(req.get("pointNum", 0))


@handles("TOOLCALIBRATION_INQUIRE")
def _tool_record(sim, req):
    key, n = _tool_key(req)
    if not 0 <= n < TOOL_POINTS:
        return _err(sim, req.robot, f"tool calibration point {n} does not exist (0..6)", f"工具标定点{n}不存在")
    joints = [float(x) for x in sim.robot(req.robot).joints]
    _cal(sim).setdefault(key, {})[str(n)] = joints
    vars_store(sim).save_tables()
    sim.reply(req, "TOOLCALIBRATION_RESPOND", {"pointNum": n, "pos": joints})


@handles("TOOL_CALIBRATION_POINTS_POS_INQUIRE")
def _tool_point(sim, req):
    key, n = _tool_key(req)
    pos = _cal(sim).get(key, {}).get(str(n), [0.0] * 6)
    sim.reply(req, "TOOL_CALIBRATION_POINTS_POS_RESPOND", {"pointNum": n, "pos": pos})


@handles("TOOL_CALIBRATION_MARK_INQUIRE")
def _tool_marks(sim, req):
    key, _ = _tool_key(req)
    pts = _cal(sim).get(key, {})
    sim.reply(req, "TOOL_CALIBRATION_MARK_RESPOND", {"state": [1 if str(i) in pts else 0 for i in range(TOOL_POINTS)]})


@handles("TOOL_CALIBRATION_MARK_CLEAR")
def _tool_clear(sim, req):
    key, n = _tool_key(req)
    pts = _cal(sim).get(key, {})
    if 0 <= n < TOOL_POINTS:
        pts.pop(str(n), None)
    else:
        pts.clear()
    vars_store(sim).save_tables()
    sim.push("TOOL_CALIBRATION_MARK_RESPOND", {"state": [1 if str(i) in pts else 0 for i in range(TOOL_POINTS)]})


@handles("TOOLCALIBRATION_SET")
def _tool_calc(sim, req):
    from . import core
    from .kinematics import mat_to_pose

    robot = req.robot
    num = _int(req.get("toolNum", 1), 1)
    pts = _cal(sim).get(f"{robot}:{num}", {})
    missing = [i for i in range(TOOL_POINTS) if str(i) not in pts]

    def fail(en: str, zh: str):
        _err(sim, robot, f"tool {num} calibration failed: {en}", f"工具{num}标定失败：{zh}", codes.TOOL_CALIBRATION_FAILED)
        sim.push("TOOLCALIBRATION_RESULT", {"result": False, "toolNum": num, "error": -1.0})

    if missing:
        return fail(f"points {', '.join(map(str, missing))} are not recorded", f"标定点{missing}未记录")
    r = sim.robot(robot)
    kin = sim.motion.kin(robot)
    flanges = [kin.fk_mat([float(x) for x in pts[str(i)]][: r.axes], [0.0] * 6) for i in range(TOOL_POINTS)]
    fit = tcp_from_points(flanges[:4])
    if fit is None:
        return fail("points 0-3 need four clearly different orientations", "点0-3姿态差别太小")
    t, rms = fit
    p4, p5, p6 = ([f[i][3] for i in range(3)] for f in flanges[4:7])
    x = _norm3(_sub3(p5, p4))
    z = _norm3(_sub3(p6, p4))
    if x is None or z is None or abs(sum(a * b for a, b in zip(x, z))) > 0.99:
        return fail("points 5 and 6 must move away from point 4 in two different directions", "点5、6方向无效")
    y = _norm3(_cross3(z, x))
    x = _cross3(y, z)
    r4 = [row[:3] for row in flanges[4][:3]]
    # tool rotation in the flange frame: R4^T [x y z]
    cols = [x, y, z]
    rt = [[sum(r4[k][i] * cols[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    pose = mat_to_pose([rt[0] + [t[0]], rt[1] + [t[1]], rt[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]])
    payload = {"robot": robot, "toolNum": num, "tool": {k: round(v, 6) for k, v in zip(("x", "y", "z", "A", "B", "C"), pose)}}
    problem = core.apply_tool(sim, payload)
    if problem:
        return fail(problem, problem)
    sim.params.put(CATALOG.code("TOOLPARAMETER_SET"), payload)
    sim.params.save()
    sim.push("TOOLPARAMETER_RESPOND", {"robot": robot, "toolNum": num, "tool": {**payload["tool"], "note": ""}})
    sim.push("TOOLCALIBRATION_RESULT", {"result": True, "toolNum": num, "error": round(rms, 3)})

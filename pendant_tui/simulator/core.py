"""Core handlers: heartbeat, the servo/mode/deadman state machine, jog, positions, motor values,
robot parameters that take effect (DH, joints, Cartesian, jog speeds, tool and user frames), IO,
direct moves and go-home/go-to.
"""

from __future__ import annotations

import asyncio
import logging
import math
from typing import Any

from protocol.catalog import CATALOG

from .motion import MotionError, MotionStopped
from .registry import Request, handles
from .state import (
    COORD_CART,
    COORD_JOINT,
    COORD_USER,
    INCH_STEPS,
    MAX_TOOLS,
    MAX_USERS,
    MODE_TEACH,
    ROBOT_TYPE_CODES,
    SERVO_ERROR,
    SERVO_READY,
    SERVO_RUNNING,
    SERVO_STOP,
    normalise_level,
)

log = logging.getLogger("pendant.sim.core")

VERSION = "pendant-sim 0.1 (RTL-22.07 protocol)"


def _register(*names: str):
    """``handles`` that tolerates names the catalog does not (yet) have: they are logged and skipped."""
    present = [n for n in names if n in CATALOG]
    missing = [n for n in names if n not in CATALOG]

    def deco(fn):
        if missing:
            log.warning("catalog has no %s: simulator handler %s not registered for it", ", ".join(missing), fn.__name__)
        return handles(*present)(fn) if present else fn

    return deco


def _int(value: Any, default: int | None = None) -> int | None:
    try:
        if isinstance(value, bool):
            return int(value)
        return int(float(value))
    except (TypeError, ValueError):
        return default


def _float(value: Any, default: float | None = None) -> float | None:
    try:
        f = float(value)
    except (TypeError, ValueError):
        return default
    return f if math.isfinite(f) else default


def _floats(values: Any) -> list[float] | None:
    if not isinstance(values, (list, tuple)):
        return None
    out = []
    for v in values:
        f = _float(v)
        if f is None:
            return None
        out.append(f)
    return out


def _w(x: float) -> float:
    """A wire number: always a double (``1.0``), rounded like the controller's 6 decimals."""
    v = round(float(x), 6)
    return 0.0 if v == 0 else v


def warn(sim, robot: int, code: int, en: str, zh: str) -> None:
    sim.message("warning", code, en, zh, robot=robot)


# --- heartbeat -------------------------------------------------------------------------------------------


@_register("HEARTBEAT_RECV")
def heartbeat(sim, req: Request) -> None:
    # an echo: the same value back (raw bytes when it was not a JSON object)
    sim.reply(req, "HEARTBEAT_SEND", req.payload if isinstance(req.payload, dict) else req.raw)


# --- servo, mode, deadman, speed, coordinate ----------------------------------------------------------------


def servo_payload(sim, robot: int) -> dict:
    return {"mode": sim.multi_mode, "robot": robot, "status": sim.robot(robot).servo}


@_register("SERVO_STATUS_SET")
def servo_set(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    r = sim.robot(robot)
    status = _int(req.get("status"))
    if status not in (SERVO_STOP, SERVO_READY):
        warn(sim, robot, 1101, f"servo status can only be set to 0 (stop) or 1 (ready), not {req.get('status')!r}",
             f"伺服状态只能设置为0（停止）或1（就绪），不能为{req.get('status')!r}")
        return
    if r.servo == SERVO_ERROR:
        warn(sim, robot, 1102, f"robot {robot} servo is in error: clear it with fault reset first",
             f"机器人{robot}伺服错误：请先清除报警")
        return
    if status == SERVO_STOP:
        sim.set_servo(robot, SERVO_STOP)
        return
    if sim.mode == MODE_TEACH and sim.deadman and robot == sim.current_robot:
        sim.set_servo(robot, SERVO_RUNNING)
    elif r.servo != SERVO_RUNNING or sim.mode == MODE_TEACH:
        sim.set_servo(robot, SERVO_READY)


@_register("SERVO_STATUS_INQUIRE")
def servo_inquire(sim, req: Request) -> None:
    sim.reply(req, "SERVO_STATUS_RESPOND", servo_payload(sim, sim.robot_of(req)))


@_register("OPERATION_MODE_SET")
def mode_set(sim, req: Request) -> None:
    mode = _int(req.get("mode"))
    if mode not in (0, 1, 2):
        warn(sim, sim.current_robot, 1201, f"operation mode must be 0 (teach), 1 (remote) or 2 (run), not {req.get('mode')!r}",
             f"操作模式必须为0（示教）、1（远程）或2（运行）")
        return
    if mode != sim.mode:
        sim.set_mode(mode)


@_register("OPERATION_MODE_INQUIRE")
def mode_inquire(sim, req: Request) -> None:
    sim.reply(req, "OPERATION_MODE_RESPOND", {"mode": sim.mode})


@_register("DEADMAN_STATUS_SET")
def deadman_set(sim, req: Request) -> None:
    value = _int(req.get("deadman"))
    if value not in (0, 1):
        warn(sim, sim.current_robot, 1301, f"deadman must be 0 or 1, not {req.get('deadman')!r}", "使能状态必须为0或1")
        return
    r = sim.robot(sim.current_robot)
    if value and sim.mode == MODE_TEACH and r.servo == SERVO_STOP:
        warn(sim, sim.current_robot, 1302, f"robot {sim.current_robot} servo is stopped: set it ready (servo 1) before enabling",
             f"机器人{sim.current_robot}伺服停止：请先设置伺服就绪")
    if value and sim.mode == MODE_TEACH and r.servo == SERVO_ERROR:
        warn(sim, sim.current_robot, 1303, f"robot {sim.current_robot} servo is in error: fault reset first",
             f"机器人{sim.current_robot}伺服错误：请先清除报警")
    sim.set_deadman(value)


@_register("DEADMAN_STATUS_INQUIRE")
def deadman_inquire(sim, req: Request) -> None:
    sim.reply(req, "DEADMAN_STATUS_RESPOND", {"deadman": sim.deadman})


@_register("SPEED_SET")
def speed_set(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    r = sim.robot(robot)
    speed = _int(req.get("speed"))
    if speed is None or not (1 <= speed <= 100 or speed in INCH_STEPS):
        warn(sim, robot, 1401, f"speed must be 1-100 % or 101/102/103 (inching), not {req.get('speed')!r}",
             f"速度必须为1-100%或101/102/103（微动）")
        return
    sim.set_speed(robot, speed)


@_register("SPEED_INQUIRE")
def speed_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    sim.reply(req, "SPEED_RESPOND", {"robot": robot, "speed": sim.robot(robot).speed})


@_register("COORD_MODE_SET")
def coord_set(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    coord = _int(req.get("coord"))
    if coord not in (0, 1, 2, 3):
        warn(sim, robot, 1501, f"coordinate must be 0 joint, 1 Cartesian, 2 tool or 3 user, not {req.get('coord')!r}",
             "坐标系必须为0关节、1直角、2工具或3用户")
        return
    set_coord(sim, robot, coord)


def set_coord(sim, robot: int, coord: int) -> None:
    sim.set_coord(robot, coord)


@_register("COORD_MODE_INQUIRE")
def coord_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    sim.reply(req, "COORD_MODE_RESPOND", {"coord": sim.robot(robot).coord, "robot": robot})


@_register("TOOLNUMBER_SWITCH")
def tool_switch(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    num = _int(req.get("curToolNum"))
    if num is None or not 0 <= num < MAX_TOOLS:
        warn(sim, robot, 1601, f"tool number must be 0-{MAX_TOOLS - 1}, not {req.get('curToolNum')!r}", f"工具号必须为0-{MAX_TOOLS - 1}")
        return
    sim.set_tool(robot, num)


@_register("TOOLNUMBER_INQUIRE")
def tool_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    sim.reply(req, "TOOLNUMBER_RESPOND", {"curToolNum": sim.robot(robot).tool, "robot": robot})


@_register("USERCOORDINATE_SWITCH")
def user_switch(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    num = _int(req.get("userNum", req.get("curUserNum")))
    if num is None or not 0 <= num < MAX_USERS:
        warn(sim, robot, 1602, f"user frame number must be 0-{MAX_USERS - 1}, not {req.get('userNum')!r}", f"用户坐标号必须为0-{MAX_USERS - 1}")
        return
    sim.set_user(robot, num)


@_register("USERCOORDINATE_INQUIRE")
def user_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    sim.reply(req, "USERCOORDINATE_RESPOND", {"curUserNum": sim.robot(robot).user, "robot": robot})


@_register("ROBOT_SWITCH")
def robot_switch(sim, req: Request) -> None:
    robot = _int(req.get("robot"))
    mode = _int(req.get("mode"), sim.multi_mode)
    if robot not in sim.robots:
        warn(sim, sim.current_robot, 1701, f"no robot {req.get('robot')!r}: this controller has {len(sim.robots)}",
             f"没有机器人{req.get('robot')!r}：控制器共有{len(sim.robots)}台")
        return
    if mode not in (0, 1):
        mode = 0
    if robot == sim.current_robot and mode == sim.multi_mode:
        return
    old = sim.current_robot
    sim.motion.jog_stop(old)
    sim.current_robot = robot
    sim.multi_mode = mode
    # the enabling switch belongs to the robot being taught: the old one falls back to ready
    if old != robot and sim.robot(old).servo == SERVO_RUNNING and sim.mode == MODE_TEACH:
        sim.set_servo(old, SERVO_READY)
    if sim.mode == MODE_TEACH and sim.deadman and sim.robot(robot).servo == SERVO_READY:
        sim.set_servo(robot, SERVO_RUNNING)
    sim.push("ROBOT_RESPOND", {"mode": mode, "robot": robot})


@_register("ROBOT_INQUIRE")
def robot_inquire(sim, req: Request) -> None:
    sim.reply(req, "ROBOT_RESPOND", {"mode": sim.multi_mode, "robot": sim.current_robot})


@_register("FAULT_RESET")
def fault_reset(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    r = sim.robot(robot)
    if r.servo == SERVO_ERROR:
        sim.set_servo(robot, SERVO_STOP)
    sim.faults.silence_until = 0.0
    sim.reply(req, "FAULT_RESET_RESPOND", {"clearErrflag": True, "robot": robot})


@_register("PROGRAMRUN_STATUS_INQUIRE")
def run_status_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    sim.reply(req, "PROGRAMRUN_STATUS_RESPOND", {"robot": robot, "status": sim.robot(robot).run_status})


# --- controller identity -----------------------------------------------------------------------------------


@_register("VERSIONNUM_INQUIRE")
def version_inquire(sim, req: Request) -> None:
    sim.reply(req, "VERSIONNUM_RESPOND", {"version": VERSION})


@_register("ROBOT_TYPE_INQUIRE")
def robot_type_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    rt = sim.robot(robot).robot_type
    sim.reply(req, "ROBOT_TYPE_RESPOND", {"robot": robot, "robotType": rt, "type": ROBOT_TYPE_CODES.get(rt, 0)})


@_register("ROBOTTYPE_AXISMAP_INQUIRE")
def axismap_inquire(sim, req: Request) -> None:
    """0x2E16: each robot's type, its servos, and its external (sync) axes: ``syncSum`` is how
    a pendant learns the external-axis count (0x2901 axes 8 onwards)."""
    robots, servo = [], 0
    for _n, r in sorted(sim.robots.items()):
        own = list(range(servo + 1, servo + r.axes + 1))
        servo += r.axes
        sync = list(range(servo + 1, servo + r.external_axes + 1))
        servo += r.external_axes
        robots.append({"robotType": r.robot_type, "servoMap": own, "syncSum": r.external_axes,
                       "syncGroupSum": 1 if sync else 0, "syncMap": [sync] if sync else []})
    sim.reply(req, "ROBOTTYPE_AXISMAP_RESPOND", {"servoSum": servo, "sum": len(robots), "robot": robots})


@_register("ROBOT_SUM_INQUIRE")
def robot_sum_inquire(sim, req: Request) -> None:
    sim.reply(req, "ROBOT_SUM_RESPOND", {"sum": len(sim.robots)})


@_register("CONTROLLER_LIMIT_INQUIRE")
def controller_limit_inquire(sim, req: Request) -> None:
    types = {t: any(r.robot_type == t for r in sim.robots.values()) for t in ("R_GENERAL_6S", "R_SCARA", "R_FOURAXIS_PALLET")}
    craft = {k: True for k in ("pallet", "weld", "lasercut", "polish", "spray", "search", "pun", "vision")}
    # both spellings of the robot-type field are in use (docs/protocol.md)
    sim.reply(req, "CONTROLLER_LIMIT_RESPOND", {"craft": craft, "robotsum": len(sim.robots), "robottype": types, "robottypes": types})


@_register("CONTROLLER_INIT_FINISH_INQUIRE")
def init_finish_inquire(sim, req: Request) -> None:
    sim.reply(req, "CONTROLLER_INIT_FINISH_RESPOND", {"finishinit": True})


@_register("SERVO_CONNECT_INQUIRE")
def servo_connect_inquire(sim, req: Request) -> None:
    sim.reply(req, "SERVO_CONNECT_RESPOND", {"servoConnect": 1})  # 1: virtual servo


# --- jog -------------------------------------------------------------------------------------------------------


@_register("JOG_OPERATION_MOVE")
def jog_move(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    axis = _int(req.get("axis"))
    direction = _float(req.get("direction"))
    if axis is None or direction is None:
        warn(sim, robot, 2101, f"jog needs an axis and a direction, got {req.payload!r}", "点动需要轴号和方向")
        return
    if direction == 0:
        sim.motion.jog_stop(robot, axis)
        return
    err = sim.motion.jog(robot, axis, 1 if direction > 0 else -1)  # gamepads send -1..1: use the sign
    if err is not None:
        sim.refuse(err, robot, 2102)


@_register("JOG_OPERATION_STOP")
def jog_stop(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    axis = _int(req.get("axis"))
    if axis is None:
        # {} (or no data) means every axis; in teach mode it ends a direct move too (a running job
        # in run mode is stopped with 0x2503, not by a pendant's routine stop-all)
        if sim.mode == MODE_TEACH:
            sim.motion.jog_stop(robot)  # also releases refused/stopped presses (motion.stop keeps them)
            sim.motion.stop(robot, "0x2902 stop all")
        else:
            sim.motion.jog_stop(robot)
    else:
        sim.motion.jog_stop(robot, axis)
        sim.motion.stop_held(robot, "0x2902")  # a held go-to is one motion: any release ends it


# --- positions and motor values ---------------------------------------------------------------------------------


def angles_in_degrees(sim) -> bool:
    """0x50A4 isDeg: the unit of angles in ``pos``. The simulator's default is degrees."""
    stored = sim.params.find(CATALOG.code("ISDEG_PARAM_SET")) if "ISDEG_PARAM_SET" in CATALOG else None
    if isinstance(stored, dict) and "isDeg" in stored:
        return bool(normalise_level(stored["isDeg"]))
    return True


def angle_mask(r, coord: int, n: int) -> list[bool]:
    if coord == COORD_JOINT:
        mask = [True] * n
        if r.robot_type == "R_SCARA" and n > 2:
            mask[2] = False  # the quill is prismatic (mm)
        return mask
    return [False, False, False, True, True, True] + [True] * max(0, n - 6)


def wire_position(sim, robot: int, coord: int) -> tuple[list[float], list[float]]:
    """``pos`` (angles per isDeg) and ``posDeg`` for a robot in a coordinate frame."""
    r = sim.robot(robot)
    if coord == COORD_JOINT:
        robot_part = list(r.joints[: r.axes])
        robot_part += [0.0] * (6 - len(robot_part))  # clients expect six values for a 4-axis robot too
        values = robot_part + list(r.joints[r.axes :])
    else:
        values = sim.motion.position(robot, coord) + list(r.joints[r.axes :])
    deg = [_w(v) for v in values]
    if angles_in_degrees(sim):
        return deg, deg
    mask = angle_mask(r, coord, len(values))
    return [_w(math.radians(v)) if m else _w(v) for v, m in zip(values, mask)], deg


def wire_to_degrees(sim, robot: int, values: list[float], coord: int) -> list[float]:
    """An inbound ``pos`` in the isDeg unit, converted to degrees."""
    if angles_in_degrees(sim):
        return values
    r = sim.robot(robot)
    mask = angle_mask(r, coord, len(values))
    return [math.degrees(v) if m else v for v, m in zip(values, mask)]


@_register("CURRENTPOS_INQUIRE")
def position_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    r = sim.robot(robot)
    asked = _int(req.get("coord"), -1)
    coord = r.coord if asked not in (0, 1, 2, 3) else asked
    pos, deg = wire_position(sim, robot, coord)
    if sim.faults.freezing():  # fault "freeze": the answer of when it began, while motion goes on
        pos, deg = sim.faults.frozen.setdefault((robot, coord), (pos, deg))
    sim.reply(req, "CURRENTPOS_RESPOND", {
        "configuration": 0, "coord": asked if asked in (-1, 0, 1, 2, 3) else -1, "curCoord": coord,
        "pos": pos, "posDeg": deg, "robot": robot, "tool": r.tool, "user": r.user,
    })


RATIO = 100.0  # gear ratio used to turn joint deg/s into motor rpm


def motor_values(sim, robot: int) -> dict[str, list[float]]:
    """Plausible motor figures from the motion: rpm, torque (gravity + inertia + friction), load %."""
    r = sim.robot(robot)
    n = r.axes
    q, v = r.joints, r.velocity
    acc = r.accel
    rpm = [x * RATIO / 6.0 for x in v]
    max_rpm = [a.max_vel * RATIO / 6.0 for a in r.axis]
    if r.robot_type == "R_SCARA":
        grav = [0.0, 0.0, 45.0, 0.0]
        max_t = [60.0, 40.0, 80.0, 10.0]
    else:
        q2, q3 = math.radians(q[1]), math.radians(q[2])
        # upper arm ~ vertical at J2 = 0, forearm ~ horizontal at J3 = 0
        grav = [0.0, 90.0 * math.sin(q2) + 45.0 * math.cos(q2 + q3), 45.0 * math.cos(q2 + q3), 0.0,
                4.0 * math.cos(q2 + q3 + math.radians(q[4])), 0.0]
        max_t = [320.0, 320.0, 160.0, 40.0, 40.0, 20.0]
    inertia = [0.08, 0.1, 0.04, 0.005, 0.005, 0.002][:n] if n == 6 else [0.08, 0.04, 0.02, 0.002]
    theo = [grav[i] + inertia[i] * acc[i] + 0.05 * v[i] for i in range(n)]
    servo_on = r.servo == SERVO_RUNNING
    torq = [t if servo_on else 0.0 for t in theo]
    load = [min(100.0, abs(t) / m * 100.0) for t, m in zip(torq, max_t)]
    return {
        "vel": [_w(x) for x in rpm[:n]] + [0.0] * (6 - n),
        "maxVel": [_w(x) for x in max_rpm[:n]] + [0.0] * (6 - n),
        "torq": [_w(x) for x in torq] + [0.0] * (6 - n),
        "theoTorq": [_w(x) for x in theo] + [0.0] * (6 - n),
        "maxTorq": [_w(x) for x in max_t] + [0.0] * (6 - n),
        "maxTheoTorq": [_w(x) for x in max_t] + [0.0] * (6 - n),
        "load": [_w(x) for x in load] + [0.0] * (6 - n),
        "loadSync": [_w(abs(x) / 10.0) for x in v[n:]],
        "tracking": [_w(abs(x) * 0.002) for x in v],
    }


@_register("CURRENTVEL_INQUIRE")
def vel_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    m = motor_values(sim, robot)
    sim.reply(req, "CURRENTVEL_RESPOND", {"maxVel": m["maxVel"], "robot": robot, "vel": m["vel"]})


@_register("CURRENTTORQ_INQUIR")
def torq_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    m = motor_values(sim, robot)
    sim.reply(req, "CURRENTTORQ_RESPON", {"maxTheoTorq": m["maxTheoTorq"], "maxTorq": m["maxTorq"], "robot": robot,
                                          "theoTorq": m["theoTorq"], "torq": m["torq"]})


@_register("CURRENTTRACKINGERROR_INQUIRE")
def tracking_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    m = motor_values(sim, robot)
    sim.reply(req, "CURRENTTRACKINGERROR_RESPOND", {"MaxTrackingError": [1.0] * len(m["tracking"]), "robot": robot,
                                                    "trackingError": m["tracking"]})


@_register("MOTOR_LOAD_")
def load_inquire(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    m = motor_values(sim, robot)
    sim.reply(req, CATALOG.get(req.command).reply or req.command + 1, {"motorOverload": m["load"], "motorOverloadSync": m["loadSync"], "robot": robot})


# --- robot parameters that take effect ------------------------------------------------------------------------


def _store(sim, req: Request, payload: dict) -> None:
    sim.params.put(req.command, payload)
    sim.params.save()


def _robot_for_param(sim, payload: Any) -> int:
    if isinstance(payload, dict) and "robot" in payload:
        n = _int(payload.get("robot"))
        if n in sim.robots:
            return n
    return sim.current_robot


def _joint_doc(sim, robot: int, axis_num: int) -> dict:
    r = sim.robot(robot)
    a = r.axis[axis_num - 1]
    doc = {
        "AxisDirection": 1, "AxisNum": axis_num, "BackLash": 0.0, "DeRatedVel": -a.max_vel, "Direction": 1,
        "EncoderResolution": 17, "MaxAcc": a.max_acc, "MaxDeRotSpeed": -round(a.max_vel * RATIO / 6.0),
        "MaxDecel": -a.max_acc, "MaxRotSpeed": round(a.max_vel * RATIO / 6.0), "NegSWLimit": a.neg_limit,
        "PosSWLimit": a.pos_limit, "RatedDeRotSpeed": -3000, "RatedRotSpeed": 3000, "RatedVel": a.max_vel,
        "ReducRatio": RATIO, "SingleTurn": 0,
    }
    doc.update(a.extra)
    for k in ("NegSWLimit", "PosSWLimit", "RatedVel", "DeRatedVel", "MaxAcc", "MaxDecel", "BackLash"):
        doc[k] = float(doc[k])
    return {"Joint": doc, "robot": robot}


def apply_joint(sim, payload: dict) -> str | None:
    """0x3B01: soft limits, rated velocity and acceleration of one axis. Returns a problem or None."""
    j = payload.get("Joint", payload)
    if not isinstance(j, dict):
        return "field 'Joint' must be an object"
    robot = _robot_for_param(sim, payload)
    r = sim.robot(robot)
    n = _int(j.get("AxisNum"))
    if n is None or not 1 <= n <= r.all_axes:
        return f"field 'AxisNum' must be 1-{r.all_axes}"
    a = r.axis[n - 1]
    new = {}
    for key, attr in (("PosSWLimit", "pos_limit"), ("NegSWLimit", "neg_limit"), ("RatedVel", "max_vel"), ("MaxAcc", "max_acc")):
        if key in j:
            f = _float(j[key])
            if f is None:
                return f"field 'Joint.{key}' must be a number"
            new[attr] = f
    lo = new.get("neg_limit", a.neg_limit)
    hi = new.get("pos_limit", a.pos_limit)
    if lo >= hi:
        return f"field 'Joint.NegSWLimit' ({lo:g}) must be below 'Joint.PosSWLimit' ({hi:g})"
    if new.get("max_vel", 1) <= 0 or new.get("max_acc", 1) <= 0:
        return "fields 'Joint.RatedVel' and 'Joint.MaxAcc' must be positive"
    for attr, v in new.items():
        setattr(a, attr, v)
    for k, v in j.items():
        if k not in ("AxisNum", "PosSWLimit", "NegSWLimit", "RatedVel", "MaxAcc", "DeRatedVel", "MaxDecel"):
            a.extra[k] = v
    q = r.joints[n - 1]
    if not lo <= q <= hi:
        warn(sim, robot, 3101, f"robot {robot} J{n} is at {q:.3f}, outside its new soft limits [{lo:g}, {hi:g}]: jog it back inside",
             f"机器人{robot}轴{n}当前{q:.3f}超出新的软限位[{lo:g}, {hi:g}]")
    return None


@_register("JOINTPARAMETER_SET")
def joint_set(sim, req: Request) -> None:
    payload = req.payload if isinstance(req.payload, dict) else {}
    problem = apply_joint(sim, payload)
    robot = _robot_for_param(sim, payload)
    if problem:
        sim.message("error", 1003, f"JOINTPARAMETER_SET refused, nothing changed: {problem}", f"关节参数设置被拒绝：{problem}", robot=robot)
        return
    axis = _int(payload.get("Joint", payload).get("AxisNum"))
    _store(sim, req, {**payload, "robot": robot})
    sim.push("JOINTPARAMETER_RESPOND", _joint_doc(sim, robot, axis))


@_register("JOINTPARAMETER_INQUIRE")
def joint_inquire(sim, req: Request) -> None:
    robot = _robot_for_param(sim, req.payload)
    r = sim.robot(robot)
    n = _int(req.get("AxisNum", req.get("axisNum")), 1)
    if not 1 <= n <= r.all_axes:
        warn(sim, robot, 3102, f"no axis {n} (robot {robot} has {r.all_axes})", f"没有轴{n}")
        return
    sim.reply(req, "JOINTPARAMETER_RESPOND", _joint_doc(sim, robot, n))


def apply_decare(sim, payload: dict) -> str | None:
    d = payload.get("Decare", payload)
    if not isinstance(d, dict):
        return "field 'Decare' must be an object"
    r = sim.robot(_robot_for_param(sim, payload))
    vel, acc = _float(d.get("MaxVel", r.cart_max_vel)), _float(d.get("MaxAcc", r.cart_max_acc))
    if vel is None or vel <= 0:
        return "field 'Decare.MaxVel' must be a positive number"
    if acc is None or acc <= 0:
        return "field 'Decare.MaxAcc' must be a positive number"
    r.cart_max_vel, r.cart_max_acc = vel, acc
    return None


def _decare_doc(sim, robot: int) -> dict:
    r = sim.robot(robot)
    stored = sim.params.find(CATALOG.code("DECAREPARAMETER_SET")) or {}
    d = dict(stored.get("Decare", {})) if isinstance(stored.get("Decare"), dict) else {}
    d.update({"MaxVel": float(r.cart_max_vel), "MaxAcc": float(r.cart_max_acc)})
    d.setdefault("MaxDec", float(r.cart_max_acc))
    d.setdefault("MaxJerk", 10000.0)
    return {"Decare": d}


@_register("DECAREPARAMETER_SET")
def decare_set(sim, req: Request) -> None:
    payload = req.payload if isinstance(req.payload, dict) else {}
    problem = apply_decare(sim, payload)
    if problem:
        sim.message("error", 1003, f"DECAREPARAMETER_SET refused, nothing changed: {problem}", f"笛卡尔参数设置被拒绝：{problem}")
        return
    _store(sim, req, payload)
    sim.push("DECAREPARAMETER_RESPOND", _decare_doc(sim, _robot_for_param(sim, payload)))


@_register("DECAREPARAMETER_INQUIRE")
def decare_inquire(sim, req: Request) -> None:
    sim.reply(req, "DECAREPARAMETER_RESPOND", _decare_doc(sim, _robot_for_param(sim, req.payload)))


def _jog_joint_payload(payload: dict) -> dict:
    # the spec's example wraps the object in another pair of braces; clients send it flat or nested
    if "AxisNum" not in payload:
        for v in payload.values():
            if isinstance(v, dict) and "AxisNum" in v:
                return v
    return payload


def apply_jog_joint(sim, payload: dict) -> str | None:
    p = _jog_joint_payload(payload)
    r = sim.robot(_robot_for_param(sim, payload))
    n = _int(p.get("AxisNum"))
    if n is None or not 1 <= n <= r.all_axes:
        return f"field 'AxisNum' must be 1-{r.all_axes}"
    speed, acc = _float(p.get("MaxSpeed", r.axis[n - 1].jog_speed)), _float(p.get("MaxAcc", r.axis[n - 1].jog_acc))
    if speed is None or speed <= 0:
        return "field 'MaxSpeed' must be a positive number"
    if acc is None or acc <= 0:
        return "field 'MaxAcc' must be a positive number"
    r.axis[n - 1].jog_speed, r.axis[n - 1].jog_acc = speed, acc
    return None


@_register("JOG_JOINTPARAMETER_SET")
def jog_joint_set(sim, req: Request) -> None:
    payload = req.payload if isinstance(req.payload, dict) else {}
    problem = apply_jog_joint(sim, payload)
    if problem:
        sim.message("error", 1003, f"JOG_JOINTPARAMETER_SET refused, nothing changed: {problem}", f"关节点动参数设置被拒绝：{problem}")
        return
    p = _jog_joint_payload(payload)
    robot = _robot_for_param(sim, payload)
    _store(sim, req, {**p, "robot": robot})
    sim.push("JOG_JOINTPARAMETER_RESPOND", _jog_joint_doc(sim, robot, _int(p["AxisNum"])))


def _jog_joint_doc(sim, robot: int, n: int) -> dict:
    a = sim.robot(robot).axis[n - 1]
    return {"AxisNum": n, "MaxAcc": float(a.jog_acc), "MaxSpeed": float(a.jog_speed)}


@_register("JOG_JOINTPARAMETER_INQUIRE")
def jog_joint_inquire(sim, req: Request) -> None:
    robot = _robot_for_param(sim, req.payload)
    r = sim.robot(robot)
    n = _int(req.get("AxisNum"), 1)
    if not 1 <= n <= r.all_axes:
        warn(sim, robot, 3102, f"no axis {n} (robot {robot} has {r.all_axes})", f"没有轴{n}")
        return
    sim.reply(req, "JOG_JOINTPARAMETER_RESPOND", _jog_joint_doc(sim, robot, n))


def apply_jog_rect(sim, payload: dict) -> str | None:
    r = sim.robot(_robot_for_param(sim, payload))
    speed, acc = _float(payload.get("MaxSpeed", r.jog_rect_speed)), _float(payload.get("MaxAcc", r.jog_rect_acc))
    if speed is None or speed <= 0:
        return "field 'MaxSpeed' must be a positive number (mm/s)"
    if acc is None or acc <= 0:
        return "field 'MaxAcc' must be a positive number (mm/s2)"
    r.jog_rect_speed, r.jog_rect_acc = speed, acc
    return None


@_register("JOG_RECTPARAMETER_SET")
def jog_rect_set(sim, req: Request) -> None:
    payload = req.payload if isinstance(req.payload, dict) else {}
    problem = apply_jog_rect(sim, payload)
    if problem:
        sim.message("error", 1003, f"JOG_RECTPARAMETER_SET refused, nothing changed: {problem}", f"直角点动参数设置被拒绝：{problem}")
        return
    _store(sim, req, payload)
    r = sim.robot(_robot_for_param(sim, payload))
    sim.push("JOG_RECTPARAMETER_RESPOND", {"MaxAcc": float(r.jog_rect_acc), "MaxSpeed": float(r.jog_rect_speed)})


@_register("JOG_RECTPARAMETER_INQUIRE")
def jog_rect_inquire(sim, req: Request) -> None:
    r = sim.robot(_robot_for_param(sim, req.payload))
    sim.reply(req, "JOG_RECTPARAMETER_RESPOND", {"MaxAcc": float(r.jog_rect_acc), "MaxSpeed": float(r.jog_rect_speed)})


def apply_dh(sim, payload: dict) -> str | None:
    problem = sim.params.check(CATALOG.code("DHPARAMETER_SET"), payload)  # all of it is stored: pitch too
    if problem:
        return problem
    robot = _robot_for_param(sim, payload)
    r = sim.robot(robot)
    link = payload.get("Link", {})
    if isinstance(link, list):  # the spec's example writes Link as a list of {"axisN": {...}}
        merged: dict = {}
        for item in link:
            if isinstance(item, dict):
                merged.update(item)
        link = merged
    if not isinstance(link, dict):
        return "field 'Link' must be an object of axisN: {a, d, theta}"
    clean: dict[str, dict[str, float]] = {}
    for k, v in link.items():
        if not isinstance(v, dict):
            return f"field 'Link.{k}' must be an object"
        for kk, vv in v.items():
            f = _float(vv)
            if f is None:
                return f"field 'Link.{k}.{kk}' must be a number"
            clean.setdefault(k, {})[kk] = f
    merged_dh = {k: dict(v) for k, v in r.dh.items()}
    for k, v in clean.items():
        merged_dh.setdefault(k, {}).update(v)
    from .kinematics import build_kinematics

    try:
        k = build_kinematics(r.robot_type, merged_dh, bool(payload.get("upsideDown", r.upside_down)))
        k.fk(r.joints[: r.axes])
    except (ValueError, ArithmeticError) as exc:
        return f"DH parameters give no valid kinematics: {exc}"
    r.dh = merged_dh
    if "upsideDown" in payload:
        r.upside_down = bool(payload["upsideDown"])
    sim.motion.invalidate(robot)
    return None


def _dh_doc(sim, robot: int) -> dict:
    from .kinematics import DEFAULT_DH_6S, DEFAULT_DH_SCARA

    r = sim.robot(robot)
    base = DEFAULT_DH_SCARA if r.robot_type == "R_SCARA" else DEFAULT_DH_6S
    link = {k: {kk: float(vv) for kk, vv in v.items()} for k, v in base.items()}
    for k, v in r.dh.items():
        link.setdefault(k, {}).update({kk: float(vv) for kk, vv in v.items()})
    stored = sim.params.find(CATALOG.code("DHPARAMETER_SET")) or {}
    if r.robot_type == "R_SCARA":
        couple = {"Couple_Coe_2_3": 0.0, "Couple_Coe_2_4": 0.0, "Couple_Coe_3_4": 0.0}
    else:
        couple = {"Couple_Coe_4_5": 0.0, "Couple_Coe_4_6": 0.0, "Couple_Coe_5_6": 0.0}
    if isinstance(stored.get("CoupleCoe"), dict):
        couple.update(stored["CoupleCoe"])
    return {"CoupleCoe": couple, "Link": link, "pitch": float(stored.get("pitch", 10.0) or 0.0), "robot": robot,
            "upsideDown": r.upside_down}


@_register("DHPARAMETER_SET")
def dh_set(sim, req: Request) -> None:
    payload = req.payload if isinstance(req.payload, dict) else {}
    problem = apply_dh(sim, payload)
    if problem:
        sim.message("error", 1003, f"DHPARAMETER_SET refused, nothing changed: {problem}", f"DH参数设置被拒绝：{problem}")
        return
    robot = _robot_for_param(sim, payload)
    _store(sim, req, {**payload, "robot": robot})
    sim.push("DHPARAMETER_RESPOND", _dh_doc(sim, robot))


@_register("DHPARAMETER_INQUIRE")
def dh_inquire(sim, req: Request) -> None:
    sim.reply(req, "DHPARAMETER_RESPOND", _dh_doc(sim, _robot_for_param(sim, req.payload)))


_FRAME_KEYS = ("x", "y", "z", "A", "B", "C")


def apply_tool(sim, payload: dict) -> str | None:
    robot = _robot_for_param(sim, payload)
    num = _int(payload.get("toolNum"))
    if num is None or not 1 <= num < MAX_TOOLS:
        return f"field 'toolNum' must be 1-{MAX_TOOLS - 1} (tool 0 is the bare flange)"
    tool = payload.get("tool", {})
    if not isinstance(tool, dict):
        return "field 'tool' must be an object {x, y, z, A, B, C, note}"
    values = []
    for k in _FRAME_KEYS:
        f = _float(tool.get(k, 0.0))
        if f is None:
            return f"field 'tool.{k}' must be a number"
        values.append(f)
    sim.robot(robot).tools[num] = values
    return None


def _tool_doc(sim, robot: int, num: int) -> dict:
    r = sim.robot(robot)
    values = r.tools.get(num, [0.0] * 6)
    stored = sim.params.find(CATALOG.code("TOOLPARAMETER_SET"), {"toolNum": num, "robot": robot}) or {}
    note = stored.get("tool", {}).get("note", "") if isinstance(stored.get("tool"), dict) else ""
    tool = {k: float(v) for k, v in zip(_FRAME_KEYS, values)}
    tool["note"] = note
    return {"robot": robot, "tool": tool, "toolNum": num}


@_register("TOOLPARAMETER_SET")
def tool_set(sim, req: Request) -> None:
    payload = req.payload if isinstance(req.payload, dict) else {}
    problem = apply_tool(sim, payload)
    if problem:
        sim.message("error", 1003, f"TOOLPARAMETER_SET refused, nothing changed: {problem}", f"工具参数设置被拒绝：{problem}")
        return
    robot = _robot_for_param(sim, payload)
    _store(sim, req, {**payload, "robot": robot})
    sim.motion.jog_stop(robot)
    sim.push("TOOLPARAMETER_RESPOND", _tool_doc(sim, robot, _int(payload["toolNum"])))


@_register("TOOLPARAMETER_INQUIRE")
def tool_param_inquire(sim, req: Request) -> None:
    robot = _robot_for_param(sim, req.payload)
    num = _int(req.get("toolNum"), sim.robot(robot).tool)
    sim.reply(req, "TOOLPARAMETER_RESPOND", _tool_doc(sim, robot, num))


def apply_user(sim, payload: dict) -> str | None:
    robot = _robot_for_param(sim, payload)
    num = _int(payload.get("userNum"))
    if num is None or not 1 <= num < MAX_USERS:
        return f"field 'userNum' must be 1-{MAX_USERS - 1} (user 0 is the base frame)"
    pos = _floats(payload.get("pos"))
    if pos is None or len(pos) < 6:
        return "field 'pos' must be six numbers [x, y, z, A, B, C]"
    sim.robot(robot).users[num] = pos[:6]
    return None


@_register("USERPARAMETER_SET")
def user_set(sim, req: Request) -> None:
    payload = req.payload if isinstance(req.payload, dict) else {}
    problem = apply_user(sim, payload)
    if problem:
        sim.message("error", 1003, f"USERPARAMETER_SET refused, nothing changed: {problem}", f"用户坐标设置被拒绝：{problem}")
        return
    robot = _robot_for_param(sim, payload)
    _store(sim, req, {**payload, "robot": robot})
    sim.motion.jog_stop(robot)
    num = _int(payload["userNum"])
    sim.push("USERPOSDATA_RESPOND", _user_doc(sim, robot, num, "Calibration"))


def _user_doc(sim, robot: int, num: int, inquire: str) -> dict:
    r = sim.robot(robot)
    if inquire in ("O", "X", "Y"):
        from .vars import user_calibration_point  # recorded by 0x3C03 (vars.py)

        pose = user_calibration_point(sim, robot, num, inquire)
        return {"inquire": inquire, "pos": pose or [0.0] * 6, "status": pose is not None, "userNum": num}
    return {"inquire": inquire, "pos": [float(x) for x in r.users.get(num, [0.0] * 6)], "status": num in r.users,
            "userNum": num}


@_register("USERPOSDATA_INQUIRE")
def user_param_inquire(sim, req: Request) -> None:
    robot = _robot_for_param(sim, req.payload)
    num = _int(req.get("userNum"), sim.robot(robot).user)
    inquire = req.get("inquire", "Calibration")
    sim.reply(req, "USERPOSDATA_RESPOND", _user_doc(sim, robot, num, str(inquire)))


_APPLIERS = {
    "DHPARAMETER_SET": apply_dh,
    "JOINTPARAMETER_SET": apply_joint,
    "DECAREPARAMETER_SET": apply_decare,
    "JOG_JOINTPARAMETER_SET": apply_jog_joint,
    "JOG_RECTPARAMETER_SET": apply_jog_rect,
    "TOOLPARAMETER_SET": apply_tool,
    "USERPARAMETER_SET": apply_user,
}


def apply_stored(sim, name: str) -> None:
    """Re-apply persisted parameters of group ``name`` at start-up."""
    fn = _APPLIERS.get(name)
    if fn is None or name not in CATALOG:
        return
    key = sim.params.key_for(CATALOG.code(name))
    for payload in list(sim.params.values.get(key, [])):
        if isinstance(payload, dict) and "robot" in payload and _int(payload.get("robot")) not in sim.robots:
            continue  # saved by a run with more robots
        if isinstance(payload, dict):
            try:
                problem = fn(sim, payload) if name != "DHPARAMETER_SET" else _apply_dh_offline(sim, payload)
            except Exception as exc:  # a bad state file must not stop start-up
                problem = str(exc)
            if problem:
                log.warning("ignoring stored %s: %s", name, problem)


def _apply_dh_offline(sim, payload: dict) -> str | None:
    # at load time there is no motion engine yet: apply without invalidating its cache
    robot = _robot_for_param(sim, payload)
    r = sim.robot(robot)
    link = payload.get("Link", {})
    if isinstance(link, dict):
        for k, v in link.items():
            if isinstance(v, dict):
                r.dh.setdefault(k, {}).update({kk: float(vv) for kk, vv in v.items() if _float(vv) is not None})
    if "upsideDown" in payload:
        r.upside_down = bool(payload["upsideDown"])
    return None


def apply_param(sim, code: int) -> None:
    """Hook from the generic parameter store after a SET was stored (nothing core needs yet)."""
    return None


# --- IO: iofunc.py (ports, names, boards, IO function settings) ------------------------------------------


# --- direct moves, go home, go to -------------------------------------------------------------------------------


def _move_ready(sim, robot: int, what: str, req: Request | None = None) -> None:
    r = sim.robot(robot)
    if req is not None and req.stops != sim.motion.stops:
        # the move's task runs after the frames read with it: a 0x2902 (or any stop) sent after
        # the move must win, as it does on the wire
        raise MotionError(f"{what} not started: a stop came after it", f"{what}未执行：其后收到了停止")
    if sim.mode != MODE_TEACH:
        raise MotionError(f"{what} refused: direct moves need teach mode", f"{what}被拒绝：需要示教模式")
    if r.servo != SERVO_RUNNING:
        raise MotionError(f"{what} refused: robot {robot} servo is not running (status {r.servo}); hold the deadman",
                          f"{what}被拒绝：机器人{robot}伺服未运行（状态{r.servo}）")
    if sim.motion.is_moving(robot):
        raise MotionError(f"{what} refused: robot {robot} is already moving", f"{what}被拒绝：机器人{robot}正在运动")


async def _run_move(sim, robot: int, what: str, start_move) -> bool:
    """Run ``start_move(on_start)`` with 0x3D03 pushes at start and end (only once it really starts);
    stops are reported as info (False), refusals propagate as MotionError; True when it arrived."""
    started = False

    def on_start() -> None:
        nonlocal started
        started = True
        sim.set_run_status(robot, 2)

    try:
        await start_move(on_start)
        return True
    except MotionStopped as exc:
        sim.message("info", 4501, f"{what}: {exc.text_en}", f"{what}：{exc.text_zh}", robot=robot)
        return False
    finally:
        if started:
            sim.set_run_status(robot, 0)


def _target(sim, robot: int, values: Any, coord: int) -> list[float]:
    pos = _floats(values)
    if not pos:
        raise MotionError("move refused: field 'pos' must be a list of numbers", "运动被拒绝：pos必须是数值列表")
    return wire_to_degrees(sim, robot, pos, coord)


def _cart_target(sim, robot: int, values: Any, coord: int) -> list[float]:
    """A target as a base-frame TCP pose."""
    pos = _target(sim, robot, values, coord)
    if coord == COORD_JOINT:
        joints = sim.motion.to_joints(robot, pos, COORD_JOINT)
        return sim.kin(robot).fk(joints[: sim.robot(robot).axes], sim.robot(robot).tool_frame())
    if coord == COORD_USER:
        from .kinematics import mat_mul, mat_to_pose, pose_to_mat

        return mat_to_pose(mat_mul(pose_to_mat(sim.robot(robot).user_frame()), pose_to_mat(pos[:6])))
    if len(pos) < 6:
        raise MotionError("move refused: a Cartesian target needs six values", "运动被拒绝：笛卡尔目标需要六个数值")
    return pos[:6]


@_register("ROBOTMOVEJOINT")
async def movej(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    _move_ready(sim, robot, "MOVJ", req)
    coord = _int(req.get("coord"), 0)
    vel = _float(req.get("vel"), 10.0)
    if not 1 <= vel <= 100:
        raise MotionError(f"MOVJ refused: vel must be 1-100 %, not {req.get('vel')!r}", "MOVJ被拒绝：速度必须为1-100%")
    joints = sim.motion.to_joints(robot, _target(sim, robot, req.get("pos"), coord), coord if coord in (0, 1, 2, 3) else 0)
    await _run_move(sim, robot, "MOVJ", lambda cb: sim.motion.move_joint(robot, joints, vel, on_start=cb))


@_register("ROBOTMOVELINEAR")
async def movel(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    _move_ready(sim, robot, "MOVL", req)
    coord = _int(req.get("coord"), 1)
    vel = _float(req.get("vel"), 50.0)
    if vel < 1:
        raise MotionError(f"MOVL refused: vel must be at least 1 mm/s, not {req.get('vel')!r}", "MOVL被拒绝：速度至少1mm/s")
    pose = _cart_target(sim, robot, req.get("pos"), coord)
    await _run_move(sim, robot, "MOVL", lambda cb: sim.motion.move_linear(robot, pose, vel, on_start=cb))


@_register("ROBOTMOVECIRULAR")
async def movec(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    _move_ready(sim, robot, "MOVC", req)
    coord = _int(req.get("coord"), 1)
    vel = _float(req.get("vel"), 50.0)
    if vel < 1:
        raise MotionError(f"MOVC refused: vel must be at least 1 mm/s", "MOVC被拒绝：速度至少1mm/s")
    via = _cart_target(sim, robot, req.get("posOne"), coord)
    end = _cart_target(sim, robot, req.get("posTwo"), coord)
    await _run_move(sim, robot, "MOVC", lambda cb: sim.motion.move_circular(robot, via, end, vel, on_start=cb))


@_register("ROBOTMOVESPLINE")
async def movs(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    _move_ready(sim, robot, "MOVS", req)
    coord = _int(req.get("coord"), 1)
    vel = _float(req.get("vel"), 50.0)
    points = req.get("pos")
    if not isinstance(points, list) or len(points) < 4:
        raise MotionError("MOVS refused: a spline needs at least 4 points", "MOVS被拒绝：样条曲线至少需要4个点")
    poses = [_cart_target(sim, robot, p, coord) for p in points]

    async def run(cb):
        # the spline is approximated by straight segments through its points
        for i, pose in enumerate(poses):
            await sim.motion.move_linear(robot, pose, vel, on_start=cb if i == 0 else None)

    await _run_move(sim, robot, "MOVS", run)


def _default_speed(sim, robot: int) -> float:
    s = sim.robot(robot).speed
    return float(s) if 1 <= s <= 100 else 10.0


@_register("GO_HOME")
async def go_home(sim, req: Request) -> None:
    robot = sim.robot_of(req)
    _move_ready(sim, robot, "go home", req)
    r = sim.robot(robot)
    with_external = _int(req.get("type"), 0) == 1
    target = [0.0] * r.axes + ([0.0] * r.external_axes if with_external else list(r.joints[r.axes :]))
    if r.robot_type == "R_SCARA":
        target[1] = 60.0  # elbow bent: the stretched-out zero is singular
    await _run_move(sim, robot, "go home", lambda cb: sim.motion.move_joint(robot, target, _default_speed(sim, robot), on_start=cb))


@_register("GO_RESET_POSITION")
async def go_reset(sim, req: Request) -> None:
    await go_home(sim, req)


def _instruction_target(sim, robot: int, payload: dict) -> tuple[str, list[float], int]:
    """(kind, values, coord) from an instruction JSON (both schemas of docs/protocol.md)."""
    cmd = payload
    for key in ("cmd", "instruction", "command"):
        if isinstance(payload.get(key), dict):
            cmd = payload[key]
    itype = _int(cmd.get("type"), 1)
    pos = cmd.get("RobotPos") or cmd.get("robotpos") or cmd.get("pos")
    if isinstance(pos, dict):
        values, coord = pos.get("data"), _int(pos.get("ctype"), 0)
    elif isinstance(pos, list):
        values, coord = pos, _int(cmd.get("coord"), 0)
    else:
        name = cmd.get("positionId") or cmd.get("posName")
        if not name:
            raise MotionError("no target: the instruction has neither 'positionId' nor 'RobotPos'",
                              "指令中没有目标点（positionId 或 RobotPos）")
        resolved = _resolve_point(sim, robot, payload.get("jobName") or payload.get("jobname"), name)
        if resolved is None:
            raise MotionError(f"point {name} is not defined", f"点{name}未定义")
        values, coord = resolved
    kind = "linear" if itype == 2 else "joint"
    return kind, _floats(values) or [], coord if coord in (0, 1, 2, 3) else 0


def _resolve_point(sim, robot: int, job: str | None, name: str):
    """A job/global point: jobs.py may provide ``resolve_point(sim, robot, job, name) -> (values, coord)``."""
    from . import jobs

    fn = getattr(jobs, "resolve_point", None)
    if fn is None:
        return None
    found = fn(sim, robot, job, name)
    if found is None:
        return None
    if isinstance(found, dict):
        return found.get("pos") or found.get("values"), _int(found.get("coord"), 0)
    return found


def goto_speeds(sim, robot: int) -> tuple[float, float]:
    """Go-to speeds at the current speed %: (joint %, Cartesian mm/s). Like a jog: the Cartesian
    speed is 0x2607 MaxSpeed x speed %, capped at 250 mm/s and 0x3B04 MaxVel; inching speeds
    (101-103) go at 1 %."""
    from .motion import CART_JOG_CAP

    r = sim.robot(robot)
    pct = float(r.speed) if 1 <= r.speed <= 100 else 1.0
    return pct, max(0.1, min(r.jog_rect_speed, CART_JOG_CAP, r.cart_max_vel) * pct / 100.0)


async def _held_go(sim, req: Request, what: str, held: Any, prepare) -> None:
    """Go to a point, hold-to-run: the pendant resends the same word while its key is held.

    The first word starts the move (``prepare()`` -> ``start(on_start, held)``, raising MotionError
    when refused); each resend moves the jog watchdog's deadline on (``motion.hold``), so a gap
    longer than ``jog_timeout`` stops the robot, and so does any 0x2902. A refused or finished move
    stays latched while its resends keep coming: one warning, no restart at the target."""
    robot = sim.robot_of(req)
    if sim.motion.hold(robot, held):
        return
    try:
        _move_ready(sim, robot, what, req)
        try:
            start = prepare(robot)
        except MotionError as exc:
            raise MotionError(f"{what} refused: {exc.text_en}", f"{what}被拒绝：{exc.text_zh}") from None
        arrived = await _run_move(sim, robot, what, lambda cb: start(cb, held))
    except MotionStopped:
        raise
    except MotionError:
        sim.motion.latch_held(robot, held)
        raise
    if arrived:
        sim.motion.latch_held(robot, held)


def _held_key(req: Request) -> str:
    """What identifies one held go-to: the word and its payload (a resend repeats both)."""
    import json

    payload = req.payload if isinstance(req.payload, dict) else {}
    return req.name + json.dumps({k: v for k, v in payload.items() if k != "time"}, sort_keys=True, default=str)


def _joint_start(sim, robot: int, joints: list[float]):
    pct, _ = goto_speeds(sim, robot)
    return lambda cb, held: sim.motion.move_joint(robot, joints, pct, on_start=cb, held=held)


@_register("GO_POSITION")
async def go_position(sim, req: Request) -> None:
    """0x3003: go to the instruction's target (MOVL: a straight line, else joint-interpolated) at the
    current speed, hold-to-run."""

    def prepare(robot: int):
        if not isinstance(req.payload, dict):
            raise MotionError("payload must be an instruction object", "数据无效")
        kind, values, coord = _instruction_target(sim, robot, req.payload)
        if not values:
            raise MotionError("no target position in the instruction", "指令中没有目标点")
        if kind == "linear":
            pose = _cart_target(sim, robot, values, coord)
            _, mm_s = goto_speeds(sim, robot)
            return lambda cb, held: sim.motion.move_linear(robot, pose, mm_s, on_start=cb, held=held)
        return _joint_start(sim, robot, sim.motion.to_joints(robot, values, coord))

    await _held_go(sim, req, "go to position", _held_key(req), prepare)


@_register("GO_JOB_POSITION")
async def go_job_point(sim, req: Request) -> None:
    """0x3005: go to a point of a job (or a global point), hold-to-run."""

    def prepare(robot: int):
        job = req.get("jobName", req.get("jobname"))
        name = req.get("posName")
        resolved = _resolve_point(sim, robot, job, name) if name else None
        if resolved is None:
            raise MotionError(f"point {name!r} of job {job!r} not found", f"作业{job!r}中找不到点{name!r}")
        values, coord = resolved
        return _joint_start(sim, robot, sim.motion.to_joints(robot, [float(x) for x in values], coord))

    await _held_go(sim, req, "go to point", _held_key(req), prepare)


@_register("GO_USER_CALIBRATION_POSITION")
async def go_user_point(sim, req: Request) -> None:
    """0x3006: go to a recorded user frame calibration point (posType 0 O, 1 X, 2 Y), hold-to-run."""

    def prepare(robot: int):
        num = _int(req.get("userNum"), 1)
        which = "OXY"[_int(req.get("posType"), 0) % 3]
        doc = _user_doc(sim, robot, num, which)
        if not doc["status"]:
            raise MotionError(f"user frame {num} has no recorded {which} point", f"用户坐标{num}没有记录{which}点")
        return _joint_start(sim, robot, sim.motion.to_joints(robot, doc["pos"], COORD_CART))

    await _held_go(sim, req, "go to calibration point", _held_key(req), prepare)


@_register("POS_TRANS_COORD")
def pos_trans_coord(sim, req: Request) -> None:
    """Convert a point between frames. The spec's example ``pos`` has 8 values; we read it as
    ``[source coord, configuration, six values]`` (the layout of stored points) and answer the same way."""
    robot = _robot_for_param(sim, req.payload)
    values = _floats(req.get("pos"))
    target = _int(req.get("targetCoord"), 1)
    if not values or len(values) < 8 or target not in (0, 1, 2, 3):
        warn(sim, robot, 2801, "position conversion refused: pos must be [coord, configuration, 6 values] and targetCoord 0-3",
             "坐标转换被拒绝：pos格式或目标坐标系无效")
        return
    source = int(values[0])
    if source not in (0, 1, 2, 3):
        warn(sim, robot, 2801, f"position conversion refused: unknown source coordinate {source}", f"坐标转换被拒绝：未知坐标系{source}")
        return
    r = sim.robot(robot)
    try:
        joints = sim.motion.to_joints(robot, values[2:8], source)
    except MotionError as exc:
        sim.refuse(exc, robot, 2802)
        return
    saved = r.joints
    try:
        r.joints = joints  # evaluate the frames at that point, not at the robot's position
        out = sim.motion.position(robot, target)
    finally:
        r.joints = saved
    if target == COORD_JOINT:
        out = out[:6] + [0.0] * (6 - len(out[:6]))
    sim.reply(req, "POS_TRANS_COORD_RESPOND", {"name": req.get("name", ""), "pos": [float(target), values[1]] + [_w(v) for v in out[:6]],
                                                "robot": robot})


# --- reboot and factory reset -------------------------------------------------------------------------------


@_register("REBOOT_CONTROLLER")
async def reboot(sim, req: Request) -> None:
    """A restart as the pendant sees it: motion stops, servos off, the connection drops; state is kept."""
    sim.message("info", 5061, "controller restarting", "控制器正在重启")
    sim.motion.stop(None, "controller restart")
    await asyncio.sleep(0.2)  # let the message reach the pendant
    for i in sim.robots:
        if sim.robot(i).servo != SERVO_STOP:
            sim.set_servo(i, SERVO_STOP, force=False)
    sim.deadman = 0
    sim.mode = MODE_TEACH
    sim.save_state()
    conn = req.connection
    if conn is not None and not conn.closed:
        conn.writer.transport.abort()
        conn.close()


@_register("RETURN_FACTORY_SET")
def factory_reset(sim, req: Request) -> None:
    """Parameters back to their defaults (DH, joints, jog speeds, tools, user frames, stored params).
    Job files and variables are not parameters and stay."""
    from .state import default_axes

    if any(r.servo == SERVO_RUNNING for r in sim.robots.values()) or sim.motion.is_moving():
        warn(sim, sim.current_robot, 5064, "factory reset refused: stop the servo first", "恢复出厂设置被拒绝：请先停止伺服")
        return
    sim.params.values.clear()
    sim.params.save()
    for i, r in sim.robots.items():
        r.axis = default_axes(r.robot_type, r.external_axes)
        r.tools.clear()
        r.users.clear()
        r.dh = {}
        r.upside_down = False
        r.cart_max_vel, r.cart_max_acc, r.jog_rect_speed, r.jog_rect_acc = 1000.0, 3000.0, 100.0, 400.0
        sim.set_tool(i, 0)
        sim.set_user(i, 0)
    sim.motion.invalidate()
    sim.message("info", 5064, "parameters restored to factory defaults", "参数已恢复出厂设置")

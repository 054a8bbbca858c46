"""Controller state: heartbeat, servo, modes, deadman, speed, jog, positions, messages, run status,
controller information (version, robot type/count, function limits), cycle count and run time."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import AfterValidator, AliasChoices, Field

from .base import (
    MAX_EXTERNAL_AXES,
    ROBOT_AXES,
    Bool,
    Check,
    Coord,
    Direction,
    Flag01,
    Float,
    FloatList,
    Int,
    JobName,
    OneOf,
    Payload,
    Range,
    Robot,
    RobotOrAll,
    Str,
    is_inbound,
)

# -- link ---------------------------------------------------------------------------------------


class Heartbeat(Payload):
    """0x7266 (pendant -> controller) and its echo 0x7267: ``{"time": epoch ms}``."""

    time: Annotated[Int, Range(0)]


class Empty(Payload):
    """A payload with no fields (``{}``; the spec's "data: 无")."""


class RobotRef(Payload):
    """``{"robot": n}``: the many per-robot inquiries (speed, coord, positions, run status...)."""

    # One spec example spells it "ronot" (0x2A06); accept that on input.
    robot: Robot = Field(1, validation_alias=AliasChoices("robot", "ronot"))


# -- servo, modes, deadman, speed ------------------------------------------------------------------

SERVO_STATES = {0: "stop", 1: "ready", 2: "error", 3: "running"}
OPERATION_MODES = {0: "teach", 1: "remote", 2: "run"}
COORDS = {0: "joint", 1: "cartesian", 2: "tool", 3: "user"}
RUN_STATES = {0: "stopped", 1: "paused", 2: "running"}


class ServoStatusSet(Payload):
    """0x2001: ask for servo stop (0) or ready (1). Error (2) and running (3) cannot be requested."""

    robot: Robot = 1
    status: Annotated[Int, OneOf(0, 1)]


class ServoStatus(Payload):
    """0x2003 (reply/push): ``mode`` 0 single / 1 multi robot, ``status`` 0 stop 1 ready 2 error 3 running."""

    mode: Flag01 = 0
    robot: Robot = 1
    status: Annotated[Int, Range(0, 3)]

    @property
    def state_name(self) -> str:
        return SERVO_STATES.get(self.status, f"unknown ({self.status})")


class OperationMode(Payload):
    """0x2101 set / 0x2103 reply: 0 teach, 1 remote, 2 run (repeat)."""

    mode: Annotated[Int, Range(0, 2)]

    @property
    def mode_name(self) -> str:
        return OPERATION_MODES.get(self.mode, f"unknown ({self.mode})")


class TeachType(Payload):
    """0x2104 set / 0x2106 reply: 0 jog teaching, 1 drag (hand-guided) teaching."""

    teachType: Flag01


class CoordMode(Payload):
    """0x2201 set / 0x2203 reply: 0 joint, 1 Cartesian, 2 tool, 3 user."""

    robot: Robot = 1
    coord: Coord

    @property
    def coord_name(self) -> str:
        return COORDS.get(self.coord, f"unknown ({self.coord})")


class Deadman(Payload):
    """0x2301 set / 0x2303 reply: deadman (enabling switch) 0 off, 1 on."""

    deadman: Flag01


class DeadmanMode(Payload):
    """0x2304 set / 0x2306 reply: 0 software-triggered, 1 hardware (IO ``deadmanPort``)."""

    deadmanMode: Flag01
    deadmanPort: Annotated[Int, Range(1)] | None = None


def _speed_ok(v: int) -> bool:
    return 1 <= v <= 100 or 101 <= v <= 103


INCHING_STEPS = {101: 0.1, 102: 0.01, 103: 0.001}


class Speed(Payload):
    """0x2601 set / 0x2603 reply: 1..100 % continuous; 101/102/103 = 0.1/0.01/0.001 deg (mm) inching."""

    robot: Robot = 1
    speed: Annotated[Int, Check(_speed_ok, "must be 1..100 (percent) or 101..103 (inching)")]

    @property
    def inching_step(self) -> float | None:
        """Degrees (mm) per press in inching mode, or None for continuous jog."""
        return INCHING_STEPS.get(self.speed)

    @property
    def label(self) -> str:
        step = self.inching_step
        return f"inch {step:g}" if step is not None else f"{self.speed}%"


class JogJointParameter(Payload):
    """0x2604 set / 0x2606 reply: max jog speed (deg/s) and acceleration of joint ``AxisNum``."""

    AxisNum: Annotated[Int, Range(1, ROBOT_AXES + MAX_EXTERNAL_AXES)]
    MaxSpeed: Annotated[Float, Check(lambda v: 0 < v < 1e5, "must be more than 0")]
    MaxAcc: Annotated[Float, Check(lambda v: 0 < v < 1e6, "must be more than 0")]


class JogJointQuery(Payload):
    """0x2605: jog parameters of joint ``AxisNum``."""

    AxisNum: Annotated[Int, Range(1, ROBOT_AXES + MAX_EXTERNAL_AXES)]


class JogRectParameter(Payload):
    """0x2607 set / 0x2609 reply: Cartesian jog max speed (mm/s) and acceleration (mm/s2)."""

    MaxSpeed: Annotated[Float, Check(lambda v: 0 < v < 1e5, "must be more than 0")]
    MaxAcc: Annotated[Float, Check(lambda v: 0 < v < 1e6, "must be more than 0")]


class JogSensitivity(Payload):
    """0x260A set / 0x260C reply: jog sensitivity in degrees."""

    Sensitivity: Annotated[Float, Check(lambda v: 0 < v <= 10, "must be more than 0 (degrees)")]


class DhParameter(Payload):
    """0x3A01: DH parameters of ``robot``. ``Link`` maps ``axisN`` to its ``{a, d, theta, alpha}``
    (numbers; the spec's example also writes it as a list of one-key objects), ``pitch`` is the
    screw pitch, ``upsideDown`` a ceiling mount, ``CoupleCoe`` the axis coupling coefficients."""

    robot: Robot | None = None
    Link: dict[str, dict[str, Float]] | list[dict[str, dict[str, Float]]] | None = None
    pitch: Float | None = None
    upsideDown: Bool | None = None
    CoupleCoe: dict[str, Float] | None = None


class InterpolationMode(Payload):
    """0x2801 set / 0x2803 reply: run parameters (``interpolationMethod`` 0 S-curve, 1 trapezoid)."""

    interpolationMethod: Flag01 = 1
    absolutePosResolution: Annotated[Float, Check(lambda v: v >= 0, "must be 0 or more")] = 0.01
    runDelayTime: Annotated[Float, Check(lambda v: v >= 0, "must be 0 or more")] = 0
    stopTime: Annotated[Float, Check(lambda v: v >= 0, "must be 0 or more")] = 0


# -- jog, fault reset, robot switch -----------------------------------------------------------------


def _axis_ok(value: int, info) -> int:
    if value is None or is_inbound(info):
        return value
    ext = MAX_EXTERNAL_AXES
    if info.context and info.context.get("external_axes") is not None:
        ext = int(info.context["external_axes"])
    hi = ROBOT_AXES + ext
    if not 1 <= value <= hi:
        raise ValueError(f"must be 1..{hi} (robot axes 1..{ROBOT_AXES}, external axes from {ROBOT_AXES + 1})")
    return value


Axis = Annotated[Int, AfterValidator(_axis_ok)]


class JogStart(Payload):
    """0x2901: jog ``axis`` (1..7 robot, 8.. external) in ``direction`` -1/1. Resent while held; no reply.

    Pass ``JogStart.outbound({"external_axes": n}, axis=..., direction=...)`` to bound the axis by the
    robot's real external-axis count (default bound: 7 + MAX_EXTERNAL_AXES).
    """

    axis: Axis
    direction: Direction


class JogStop(Payload):
    """0x2902: stop jogging ``axis``; no axis (``{}``) means every axis."""

    axis: Axis | None = None


class FaultReset(RobotRef):
    """0x3201: clear servo errors of ``robot``."""


class FaultResetResult(Payload):
    """0x3202 (reply to 0x3201): ``{robot, clearErrflag}``."""

    robot: Robot = 1
    clearErrflag: Bool = False


class RobotSwitch(Payload):
    """0x5001 set / 0x5003 reply: current robot; ``mode`` 0 single, 1 multi-robot."""

    mode: Flag01 = 0
    robot: Robot


# -- positions and motor data -----------------------------------------------------------------------


class CurrentPosQuery(Payload):
    """0x2A02: position of ``robot`` in ``coord`` (-1 = the controller's current coordinate system)."""

    robot: Robot = 1
    coord: Annotated[Int, Range(-1, 3)] = -1


class CurrentPos(Payload):
    """0x2A03: ``pos`` in ``coord``; 6 or 7 robot values plus any external axes."""

    robot: Robot = 1
    coord: Annotated[Int, Range(-1, 3)] = -1
    pos: FloatList
    configuration: Int | None = None


class MotorVelocity(Payload):
    """0x2A05: motor speeds (six values even for 4-axis robots) and their maxima."""

    robot: Robot = 1
    vel: FloatList = Field(default_factory=list)
    maxVel: FloatList = Field(default_factory=list)


class MotorTorque(Payload):
    """0x2A07: actual/theoretical torque and their maxima."""

    robot: Robot = 1
    torq: FloatList = Field(default_factory=list)
    theoTorq: FloatList = Field(default_factory=list)
    maxTorq: FloatList = Field(default_factory=list)
    maxTheoTorq: FloatList = Field(default_factory=list)


class TrackingError(Payload):
    """0x2A09: following error per axis and its maximum."""

    robot: Robot | None = None
    trackingError: FloatList = Field(default_factory=list)
    MaxTrackingError: FloatList = Field(default_factory=list)


class MotorLoad(Payload):
    """0x2A0B: motor load rate (%) of the robot's axes and of its external axes."""

    robot: Robot = 1
    motorOverload: FloatList = Field(default_factory=list)
    motorOverloadSync: FloatList = Field(default_factory=list)


# -- messages -------------------------------------------------------------------------------------

MESSAGE_KINDS = {0: "info", 1: "warning", 2: "error", 3: "important"}


class MessagePrompt(Payload):
    """0x2B01: ``kind`` 0 message, 1 warning, 2 error, 3 important; ``text``."""

    kind: Annotated[Int, Range(0, 3)] = 0
    text: Str = ""

    @property
    def severity(self) -> str:
        return MESSAGE_KINDS.get(self.kind, "info")


class ControllerMessage(Payload):
    """0x2B03 error / 0x2B04 warning / 0x2B05 info, and 0x6010..0x6210: ``{code, data, kind, robot}``.

    ``data`` is the text (often Chinese). Real controllers vary the types, so everything is optional
    and loosely typed on input.
    """

    code: Int | Str = 0
    data: Any = ""
    kind: Int | Str | None = None
    robot: Int | None = None

    @property
    def text(self) -> str:
        d = self.data
        if isinstance(d, str):
            return d
        if isinstance(d, dict):
            for key in ("text", "en", "zh", "msg", "message"):
                if isinstance(d.get(key), str):
                    return d[key]
        return "" if d is None else str(d)


# -- program run status and line pushes --------------------------------------------------------------


class ProgramRunStatus(Payload):
    """0x3D03 (reply/push): 0 stopped, 1 paused, 2 running."""

    robot: Robot = 1
    status: Annotated[Int, Range(0, 2)] = Field(validation_alias=AliasChoices("status", "state", "runStatus"))

    @property
    def state_name(self) -> str:
        return RUN_STATES.get(self.status, f"unknown ({self.status})")


class JobLine(Payload):
    """0x3501 line completed / 0x3504 current line reply: ``{robot, jobname, num}``."""

    robot: Robot = 1
    jobname: Str = Field("", validation_alias=AliasChoices("jobname", "jobName", "jobfilename"))
    num: Annotated[Int, Range(0)] = 0


class CraftJumpLine(Payload):
    """0x3502: CRAFTLINE reached, jump to line ``num``."""

    robot: Robot = 1
    num: Annotated[Int, Range(0)] = 0


class RobGroupStateQuery(Payload):
    """0x9102: run state of ``robot`` for job ``jobfilename``."""

    robot: Robot = 1
    jobfilename: Str = Field("", validation_alias=AliasChoices("jobfilename", "jobname", "jobName"))


class CurrentRowRun(Payload):
    """0x9104 set / 0x9106 reply: current line ``num`` of ``jobfilename``."""

    robot: Robot = 1
    jobfilename: JobName = Field(validation_alias=AliasChoices("jobfilename", "jobname", "jobName"))
    num: Annotated[Int, Range(0)] = 0


# -- controller information -----------------------------------------------------------------------


class Version(Payload):
    """0x3402 / 0x3403: controller version text."""

    version: Str = ""


class ControllerInit(Payload):
    """0x4306: has the controller finished initialising."""

    finishinit: Bool = False


class RobotType(Payload):
    """0x2E03: robot type code."""

    type: Int


class RobotSum(Payload):
    """0x2E06: number of robots on this controller."""

    sum: Annotated[Int, Range(1, 4)]


class ControlCycle(Payload):
    """0x2E07 set / 0x2E09 reply: communication (control) cycle."""

    controlCycle: Annotated[Int, Range(1)]


class ControllerLimits(Payload):
    """0x2E0C: function limits: robot count, licensed robot types and crafts (name -> enabled)."""

    robotsum: Int = 1
    robottype: dict[str, Bool] = Field(default_factory=dict, validation_alias=AliasChoices("robottype", "robottypes"))
    craft: dict[str, Bool] = Field(default_factory=dict)

    def craft_enabled(self, name: str) -> bool:
        return bool(self.craft.get(name, False))


class CycleIndexSet(Payload):
    """0x5011: total cycle count ``index`` (0 = endless)."""

    robot: Robot = 1
    index: Annotated[Int, Range(0)]


class CycleCount(Payload):
    """0x5013: cycles done (``count``) of ``index`` (0 = endless)."""

    robot: Robot = 1
    count: Annotated[Int, Range(0)] = 0
    index: Annotated[Int, Range(0)] = 0


class RunningTime(Payload):
    """0x5023: run time so far."""

    robot: Robot = 1
    time: Float = 0


class JobExeMode(Payload):
    """0x2401: job execution mode ``type`` 0 step, 1 stop, 2 restart; ``robot`` 0 = all (stop only)."""

    type: Annotated[Int, Range(0, 2)]
    robot: RobotOrAll = 1


class ReverseOrder(Payload):
    """0x2403 set / 0x2406 reply: ``switch`` false forward, true reverse order."""

    robot: Robot | None = None
    switch: Bool = False


class StartJob(Payload):
    """0x2501: run ``jobname`` of ``robot`` from ``line``; ``continueRun`` 1 continue, 0 restart."""

    robot: Robot = 1
    jobname: JobName = Field(validation_alias=AliasChoices("jobname", "jobName"))
    line: Annotated[Int, Range(0)] = 1
    continueRun: Flag01 = Field(0, validation_alias=AliasChoices("continueRun", "conntinueRun"))


class StopJob(RobotRef):
    """0x2503: stop the running job of ``robot``."""


__all__ = [n for n, v in list(globals().items()) if isinstance(v, type) and issubclass(v, Payload)] + [
    "SERVO_STATES",
    "OPERATION_MODES",
    "COORDS",
    "RUN_STATES",
    "MESSAGE_KINDS",
    "INCHING_STEPS",
]

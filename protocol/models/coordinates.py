"""Tool frames (0x3801..0x3816) and user frames (0x3C01..0x3C0F): numbers, parameters, calibration."""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import Field

from .base import Bool, Check, Float, FloatList, Int, OneOf, Payload, Range, Robot, Str

#: Tool and user frame numbers (0 = none: flange / base).
ToolNum = Annotated[Int, Range(0, 9)]
UserNum = Annotated[Int, Range(0, 9)]
Finite = Annotated[Float, Check(math.isfinite, "must be a finite number")]
Pose6 = Annotated[FloatList, Check(lambda v: len(v) == 6 and all(math.isfinite(x) for x in v), "must be 6 finite numbers")]
Note = Annotated[Str, Check(lambda s: len(s) <= 64 and "\n" not in s, "at most 64 characters, one line")]


# -- tool ---------------------------------------------------------------------------------------------


class ToolNumber(Payload):
    """0x380A switch / 0x380C reply: current tool ``curToolNum`` of ``robot``."""

    robot: Robot = 1
    curToolNum: ToolNum


class ToolFrame(Payload):
    """A tool's TCP offset ``x y z`` (mm) and orientation ``A B C`` (deg), with a note."""

    note: Note = ""
    x: Finite = 0
    y: Finite = 0
    z: Finite = 0
    A: Finite = 0
    B: Finite = 0
    C: Finite = 0


class ToolParameter(Payload):
    """0x3805 set / 0x3807 reply: parameters of tool ``toolNum``."""

    toolNum: ToolNum
    tool: ToolFrame = Field(default_factory=ToolFrame)


class ToolQuery(Payload):
    """0x3806 parameters / 0x3801 calibrate / 0x3814 calibration marks: of tool ``toolNum``."""

    toolNum: ToolNum


class ToolCalibrationPointQuery(Payload):
    """0x3802 / 0x3812: calibration point ``pointNum`` (0..6) of tool ``toolNum``."""

    pointNum: Annotated[Int, Range(0, 6)]
    toolNum: Annotated[Int, Range(1, 9)]  #: tool 0 is the bare flange: nothing to calibrate


class ToolCalibrationPoint(Payload):
    """0x3803 / 0x3813: a calibration point's position."""

    pointNum: Int = 0
    pos: FloatList = Field(default_factory=list)


class CalibrationResult(Payload):
    """0x3804 (tool) result of the calibration calculation. Extensions (the simulator's): ``toolNum``,
    ``error`` (RMS distance of the spot poses' tips from their common spot, mm; -1 on failure),
    ``maxError`` (the largest of those, mm), ``tool`` (the values set), ``reason`` (why it failed)."""

    result: Bool = False
    toolNum: Int | None = None
    error: Float | None = None
    maxError: Float | None = None
    tool: ToolFrame | None = None
    reason: Str | None = None


class ToolCalibrationMarks(Payload):
    """0x3815: which of the 7 calibration points are recorded (1) or not (0)."""

    state: list[Int] = Field(default_factory=list)


class ToolCalibrationMarkClear(Payload):
    """0x3816: forget calibration point ``pointNum`` of tool ``toolNum``."""

    toolNum: Annotated[Int, Range(1, 9)]
    pointNum: Annotated[Int, Range(0, 6)]


# -- user ---------------------------------------------------------------------------------------------


class UserNumberSwitch(Payload):
    """0x3C0A: select user frame ``userNum`` for ``robot``."""

    robot: Robot = 1
    userNum: UserNum


class UserNumber(Payload):
    """0x3C0C: current user frame ``curUserNum`` of ``robot``."""

    robot: Robot = 1
    curUserNum: UserNum


class UserParameter(Payload):
    """0x3C07: set user frame ``userNum`` to ``pos`` (x y z A B C)."""

    userNum: UserNum
    pos: Pose6


class UserPosDataQuery(Payload):
    """0x3C08: user frame data: the frame itself (``Calibration``) or a taught point O/X/Y."""

    userNum: UserNum
    inquire: Annotated[Str, OneOf("Calibration", "O", "X", "Y")] = "Calibration"


class UserPosData(Payload):
    """0x3C09: reply to 0x3C08."""

    userNum: Int = 0
    inquire: Str = "Calibration"
    status: Bool = False
    pos: FloatList = Field(default_factory=list)


class UserCalibrationCalc(Payload):
    """0x3C01: compute user frame ``userNum`` from three taught points O, X, Y (field spelled ``cacl``;
    without it, or all zeros as in the spec's example, the points recorded with 0x3C03)."""

    userNum: Annotated[Int, Range(1, 9)]
    cacl: Annotated[list[Pose6], Check(lambda v: len(v) == 3, "needs 3 points (O, X, Y)")] | None = None


class UserCalibrationResult(Payload):
    """0x3C02: result and which points (O/X/Y) are recorded. Extensions: ``userNum``, ``pos`` (the
    frame set), ``xyAngle`` (deg between O->X and O->Y), ``reason`` (why it failed)."""

    result: Bool = False
    status: dict[str, Bool] = Field(default_factory=dict)
    userNum: Int | None = None
    pos: FloatList | None = None
    xyAngle: Float | None = None
    reason: Str | None = None


class UserCalibrationRecordQuery(Payload):
    """0x3C03: record the current TCP as calibration point O, X or Y of user frame ``userNum``
    (answered by 0x3C04 with the recorded position)."""

    userNum: Annotated[Int, Range(1, 9)]
    inquire: Annotated[Str, OneOf("O", "X", "Y")]


class UserCalibrationRecord(Payload):
    """0x3C04: reply to 0x3C03."""

    userNum: Int = 0
    inquire: Str = ""
    status: Bool = False
    pos: FloatList = Field(default_factory=list)


class UserAnnotation(Payload):
    """0x3C0D set / 0x3C0F reply: note of user frame ``userNum``."""

    userNum: UserNum
    note: Note = ""


class UserQuery(Payload):
    """0x3C0E: note of user frame ``userNum``."""

    userNum: UserNum


__all__ = [
    "CalibrationResult",
    "ToolCalibrationMarkClear",
    "ToolCalibrationMarks",
    "ToolCalibrationPoint",
    "ToolCalibrationPointQuery",
    "ToolFrame",
    "ToolNumber",
    "ToolParameter",
    "ToolQuery",
    "UserAnnotation",
    "UserCalibrationCalc",
    "UserCalibrationRecord",
    "UserCalibrationRecordQuery",
    "UserCalibrationResult",
    "UserNumber",
    "UserNumberSwitch",
    "UserParameter",
    "UserPosData",
    "UserPosDataQuery",
    "UserQuery",
]

"""Direct moves (0x4501..0x4504) and go-home / go-to-point commands (0x3001..0x3007)."""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import AliasChoices, Field, ValidationInfo, model_validator

from .base import (
    MAX_EXTERNAL_AXES,
    ROBOT_AXES,
    Check,
    Coord,
    Float,
    Int,
    JobName,
    OneOf,
    Payload,
    Range,
    Robot,
    Str,
    field_error,
    is_inbound,
)
from .instructions import Instruction

_MAX_VALUES = ROBOT_AXES + MAX_EXTERNAL_AXES


def _pos_ok(v: list[float]) -> bool:
    return 6 <= len(v) <= _MAX_VALUES and all(math.isfinite(x) for x in v)


#: A target position: 6 or 7 robot values plus external axes, all finite.
Pos = Annotated[list[Float], Check(_pos_ok, f"must be 6..{_MAX_VALUES} finite numbers (6 or 7 robot values + external axes)")]


class MoveJoint(Payload):
    """0x4501 MOVJ to ``pos`` in ``coord`` at ``vel`` % (1..100). No reply: watch 0x3D03 / poll 0x2A02."""

    robot: Robot = 1
    vel: Annotated[Int, Range(1, 100)]
    coord: Coord = 0
    pos: Pos


class MoveLinear(Payload):
    """0x4502 MOVL to ``pos`` at ``vel`` mm/s (an integer of 1 or more)."""

    robot: Robot = 1
    vel: Annotated[Int, Range(1, 10000)]
    coord: Coord = 0
    pos: Pos


class MoveCircular(Payload):
    """0x4503 MOVC through ``posOne`` (via point) to ``posTwo`` (target) at ``vel`` mm/s."""

    robot: Robot = 1
    vel: Annotated[Int, Range(1, 10000)]
    coord: Coord = 0
    posOne: Pos
    posTwo: Pos


class MoveSpline(Payload):
    """0x4504 MOVS through ``pos`` (at least 4 points) at ``vel`` mm/s. ``size`` defaults to len(pos)."""

    robot: Robot = 1
    vel: Annotated[Int, Range(1, 10000)]
    coord: Coord = 0
    size: Int | None = None
    pos: list[Pos]

    @model_validator(mode="after")
    def _size(self, info: ValidationInfo):
        if is_inbound(info):
            return self
        if len(self.pos) < 4:
            raise field_error("pos", "a spline needs at least 4 points")
        if self.size is None:
            self.size = len(self.pos)
        elif self.size != len(self.pos):
            raise field_error("size", f"is {self.size} but pos has {len(self.pos)} points")
        return self


class GoHome(Payload):
    """0x3002: go home; ``type`` 0 robot only, 1 robot and external axes."""

    robot: Robot = 1
    type: Annotated[Int, OneOf(0, 1)] = 0


class RobotInstruction(Payload):
    """0x3001 run one instruction / 0x3003 go to position / 0x3004 go to sync position.

    The spec splices the instruction JSON into the object next to ``robot``
    (``{"robot": 1, cmd->toJson()}``), so ``wire_dict()`` does that; a ``cmd`` key is read too.
    """

    robot: Robot = 1
    cmd: Instruction

    @model_validator(mode="before")
    @classmethod
    def _unsplice(cls, data: Any) -> Any:
        if isinstance(data, dict) and "cmd" not in data and "type" in data:
            rest = dict(data)
            robot = rest.pop("robot", 1)
            return {"robot": robot, "cmd": rest}
        return data

    def wire_dict(self) -> dict[str, Any]:
        return {"robot": self.robot, **self.cmd.wire_dict()}


class GoJobPosition(Payload):
    """0x3005: move to point ``posName`` of job ``jobName`` (``suffixname`` .JBR/.JBP/.JBPG)."""

    robot: Robot = 1
    jobName: JobName = Field(validation_alias=AliasChoices("jobName", "jobname"))
    suffixname: Annotated[Str, OneOf(".JBR", ".JBP", ".JBPG")] = Field(
        ".JBR", validation_alias=AliasChoices("suffixname", "suffix")
    )
    posName: Annotated[Str, Check(lambda s: 0 < len(s) <= 16 and s.isalnum(), "must be a point name like P001")]


class GoUserCalibrationPosition(Payload):
    """0x3006: move to a user-frame calibration point: ``posType`` 0 origin, 1 X, 2 Y."""

    robot: Robot = 1
    userNum: Annotated[Int, Range(0, 9)]
    posType: Annotated[Int, Range(0, 2)] = 0


__all__ = [
    "GoHome",
    "GoJobPosition",
    "GoUserCalibrationPosition",
    "MoveCircular",
    "MoveJoint",
    "MoveLinear",
    "MoveSpline",
    "Pos",
    "RobotInstruction",
]

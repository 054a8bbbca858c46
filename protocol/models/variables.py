"""Global positions and variables (0x5602..0x560C), local (job) variables (0x5612..0x5619) and the
job-local value edit 0x3127."""

from __future__ import annotations

import math
import re
from datetime import datetime
from typing import Annotated

from pydantic import AliasChoices, Field, ValidationInfo, model_validator

from .base import Bool, Check, Coord, Float, FloatList, Int, Payload, Range, Robot, Str, field_error, is_inbound

#: varType / vartype: 1 bool, 2 int, 3 double.
VAR_TYPES = {1: "bool", 2: "int", 3: "double"}
VAR_PREFIX_TYPES = {"B": 1, "I": 2, "D": 3, "R": 3}

_GLOBAL_POINT = re.compile(r"^G[P]?\d{1,5}$")
_LOCAL_POINT = re.compile(r"^[PE]\d{1,5}$")
_VAR = re.compile(r"^G?[BIDR]\d{1,5}$")


def var_type_of(name: str) -> int | None:
    """1 bool / 2 int / 3 double from a variable name's prefix (``I001``, ``GD002``), or None."""
    n = name.upper()
    if n.startswith("G") and len(n) > 1 and n[1] in VAR_PREFIX_TYPES:
        n = n[1:]
    return VAR_PREFIX_TYPES.get(n[:1])


def edit_time() -> str:
    """The ``time`` field of edit commands (0x3121..0x3127): local time as ``2020.02.26 10:11:06``."""
    return datetime.now().strftime("%Y.%m.%d %H:%M:%S")


VarType = Annotated[Int, Range(1, 3)]
GlobalPointName = Annotated[Str, Check(lambda s: bool(_GLOBAL_POINT.match(s)), "must be a global point name like G001 or GP0001")]
LocalPointName = Annotated[Str, Check(lambda s: bool(_LOCAL_POINT.match(s)), "must be a local point name like P001 or E001")]
VarName = Annotated[Str, Check(lambda s: bool(_VAR.match(s)), "must be a variable name like I001, D001, B001, GI001")]
Note = Annotated[Str, Check(lambda s: len(s) <= 128 and "\n" not in s, "at most 128 characters, one line")]
PosValues = Annotated[FloatList, Check(lambda v: 0 < len(v) <= 16 and all(math.isfinite(x) for x in v), "must be 1..16 finite numbers")]


def _check_value(vtype: int, value: float, field: str):
    if not math.isfinite(value):
        raise field_error(field, "must be a finite number")
    if vtype == 1 and value not in (0, 1):
        raise field_error(field, "a bool variable is 0 or 1")
    if vtype == 2 and not float(value).is_integer():
        raise field_error(field, "an int variable needs a whole number")


class GlobalAllPositions(Payload):
    """0x5603: every global point of ``robot`` (name -> values, four-axis robots pad with 0) and notes."""

    robot: Robot = 1
    globalPosition: dict[str, FloatList] = Field(default_factory=dict)
    note: dict[str, Str] = Field(default_factory=dict)


class GlobalPositionSet(Payload):
    """0x5604: store global point ``posName``."""

    robot: Robot = 1
    posName: GlobalPointName
    coord: Coord = 0
    pos: PosValues
    note: Note = ""


class GlobalPositionQuery(Payload):
    """0x5605: one global point."""

    robot: Robot = 1
    posName: GlobalPointName


class GlobalPosition(Payload):
    """0x5606: one global point's values and note."""

    robot: Robot = 1
    posName: Str = ""
    posValue: FloatList = Field(default_factory=list)
    posNote: Str = ""


class GlobalVariantSet(Payload):
    """0x5607: set global variable ``varName`` (all values travel as doubles)."""

    varName: VarName
    varType: VarType
    varValue: Float
    varNote: Note = ""

    @model_validator(mode="after")
    def _fits(self, info: ValidationInfo):
        if not is_inbound(info):
            _check_value(self.varType, self.varValue, "varValue")
        return self


class GlobalVariantTypeQuery(Payload):
    """0x5608: all global variables of ``varType``."""

    varType: VarType


class VarEntry(Payload):
    varName: Str = ""
    varValue: Float = 0
    varNote: Str = ""


class GlobalVariantList(Payload):
    """0x5609: the global variables of ``varType`` (``varNum`` 0..100)."""

    varType: VarType = 1
    varNum: Int = 0
    varList: list[VarEntry] = Field(default_factory=list)


class GlobalVariantQuery(Payload):
    """0x560B: one global variable."""

    varType: VarType
    varName: VarName


class GlobalVariant(Payload):
    """0x560C: one global variable's value and note."""

    varType: VarType = 1
    varName: Str = ""
    varValue: Float = 0
    varNote: Str = ""


class LocalPosQuery(Payload):
    """0x5612 (P points) / 0x5615 (E points, with external axes): a point of the open job."""

    robot: Robot = 1
    varname: LocalPointName = Field(validation_alias=AliasChoices("varname", "varName"))


class LocalPos(Payload):
    """0x5613 / 0x5616: the point's values."""

    robot: Robot = 1
    jobname: Str = Field("", validation_alias=AliasChoices("jobname", "jobName"))
    varname: Str = Field("", validation_alias=AliasChoices("varname", "varName"))
    pos: FloatList = Field(default_factory=list)


class LocalValueQuery(Payload):
    """0x5618: a numeric variable of the open job (``vartype`` 1 bool, 2 int, 3 double)."""

    robot: Robot = 1
    vartype: VarType = Field(validation_alias=AliasChoices("vartype", "varType"))
    varname: VarName = Field(validation_alias=AliasChoices("varname", "varName"))


class LocalValue(Payload):
    """0x5619: the variable's value (``isExist`` false when the job has no such variable)."""

    robot: Robot = 1
    isExist: Bool = False
    jobname: Str = Field("", validation_alias=AliasChoices("jobname", "jobName"))
    vartype: VarType = Field(1, validation_alias=AliasChoices("vartype", "varType"))
    varname: Str = Field("", validation_alias=AliasChoices("varname", "varName"))
    value: Float = 0


class ModifyValueVar(Payload):
    """0x3127: change a numeric variable of the open job."""

    varType: VarType
    varName: VarName
    varValue: Float
    time: Str = Field(default_factory=edit_time)

    @model_validator(mode="after")
    def _fits(self, info: ValidationInfo):
        if not is_inbound(info):
            _check_value(self.varType, self.varValue, "varValue")
        return self


__all__ = [
    "GlobalAllPositions",
    "GlobalPosition",
    "GlobalPositionQuery",
    "GlobalPositionSet",
    "GlobalVariant",
    "GlobalVariantList",
    "GlobalVariantQuery",
    "GlobalVariantSet",
    "GlobalVariantTypeQuery",
    "LocalPos",
    "LocalPosQuery",
    "LocalValue",
    "LocalValueQuery",
    "ModifyValueVar",
    "VAR_TYPES",
    "VarEntry",
    "edit_time",
    "var_type_of",
]

"""Global positions and variables (0x5602..0x560C), local (job) variables (0x5612..0x5619) and the
job-local value edit 0x3127.

Global points are named ``GP0001`` (job files, controllers) or ``G001`` (the spec's examples): both
name point 1. Global variables: ``GB`` bool (varType 1), ``GI`` int (2), ``GD`` double (3), ``GS``
string (4, text in ``varString``: not in the 22.07 spec, as 24.03 controllers send it). Fields
marked "extension" are the simulator's (docs/points-and-frames.md); a controller ignores them.
"""

from __future__ import annotations

import math
import re
from datetime import datetime
from typing import Annotated

from pydantic import AliasChoices, Field, ValidationInfo, model_validator

from .base import Bool, Check, Coord, Float, FloatList, Int, JobName, Payload, Range, Robot, Str, field_error, is_inbound

#: varType / vartype: 1 bool, 2 int, 3 double (4 string: global GS variables only).
VAR_TYPES = {1: "bool", 2: "int", 3: "double", 4: "string"}
VAR_PREFIX_TYPES = {"B": 1, "I": 2, "D": 3, "R": 3}
GLOBAL_VAR_TYPES = {"B": 1, "I": 2, "D": 3, "S": 4}

_GLOBAL_POINT = re.compile(r"^GP?(\d{1,4})$", re.I)
_GLOBAL_VAR = re.compile(r"^G([BIDS])(\d{1,4})$", re.I)
_LOCAL_POINT = re.compile(r"^[PE]\d{1,5}$")
_VAR = re.compile(r"^G?[BIDR]\d{1,5}$")


def var_type_of(name: str) -> int | None:
    """1 bool / 2 int / 3 double from a variable name's prefix (``I001``, ``GD002``), or None."""
    n = name.upper()
    if n.startswith("G") and len(n) > 1 and n[1] in GLOBAL_VAR_TYPES:
        return GLOBAL_VAR_TYPES[n[1]]
    return VAR_PREFIX_TYPES.get(n[:1])


def _global_point_ok(s: str) -> bool:
    m = _GLOBAL_POINT.match(s)
    return bool(m) and 1 <= int(m.group(1)) <= 9999


def _global_var_ok(s: str) -> bool:
    m = _GLOBAL_VAR.match(s)
    return bool(m) and 1 <= int(m.group(2)) <= 999


def edit_time() -> str:
    """The ``time`` field of edit commands (0x3121..0x3127): local time as ``2020.02.26 10:11:06``."""
    return datetime.now().strftime("%Y.%m.%d %H:%M:%S")


VarType = Annotated[Int, Range(1, 3)]
GlobalPointName = Annotated[Str, Check(_global_point_ok, "must be a global point name GP0001..GP9999 (or G001)")]
GlobalVarName = Annotated[Str, Check(_global_var_ok, "must be a global variable name like GB001, GI001, GD001 or GS001 (1-999)")]
GlobalVarType = Annotated[Int, Range(1, 4)]
FrameNum = Annotated[Int, Range(0, 9)]
LocalPointName = Annotated[Str, Check(lambda s: bool(_LOCAL_POINT.match(s)), "must be a local point name like P001 or E001")]
VarName = Annotated[Str, Check(lambda s: bool(_VAR.match(s)), "must be a variable name like I001, D001, B001, GI001")]
Note = Annotated[Str, Check(lambda s: len(s) <= 128 and "\n" not in s, "at most 128 characters, one line")]
PosValues = Annotated[FloatList, Check(lambda v: 0 < len(v) <= 16 and all(math.isfinite(x) for x in v), "must be 1..16 finite numbers")]
#: a global point's values; an empty list clears the point (extension)
PointValues = Annotated[FloatList, Check(lambda v: len(v) <= 16 and all(math.isfinite(x) for x in v), "must be 0..16 finite numbers")]


def _check_value(vtype: int, value: float, field: str):
    if not math.isfinite(value):
        raise field_error(field, "must be a finite number")
    if vtype == 1 and value not in (0, 1):
        raise field_error(field, "a bool variable is 0 or 1")
    if vtype == 2 and not float(value).is_integer():
        raise field_error(field, "an int variable needs a whole number")


class GlobalAllPositionsQuery(Payload):
    """0x5602: every global point of ``robot``; ``start``: the first name of a later page (extension)."""

    robot: Robot = 1
    start: GlobalPointName | None = None


class GlobalAllPositions(Payload):
    """0x5603: every global point of ``robot`` (name -> ``[coord, configuration, six values]``, four-axis
    robots pad with 0) and notes; ``tool``/``user`` per point and ``next`` (the first point of the
    next page, when the list did not fit in one frame) are extensions."""

    robot: Robot = 1
    globalPosition: dict[str, FloatList] = Field(default_factory=dict)
    note: dict[str, Str] = Field(default_factory=dict)
    tool: dict[str, Int] | None = None
    user: dict[str, Int] | None = None
    next: Str | None = None


class GlobalPositionSet(Payload):
    """0x5604: store global point ``posName`` (``pos: []`` clears it). Extensions: ``configuration``,
    and the ``tool`` (Cartesian points) and ``user`` (user points) they were taught with."""

    robot: Robot = 1
    posName: GlobalPointName
    coord: Coord = 0
    pos: PointValues
    note: Note = ""
    configuration: Annotated[Int, Range(0, 2**31 - 1)] | None = None
    tool: FrameNum | None = None
    user: FrameNum | None = None

    @model_validator(mode="after")
    def _cartesian_has_six(self, info: ValidationInfo):
        if not is_inbound(info) and self.pos and self.coord != 0 and len(self.pos) < 6:
            raise field_error("pos", "a Cartesian point needs six values [x, y, z, A, B, C]")
        return self


class GlobalPositionQuery(Payload):
    """0x5605: one global point."""

    robot: Robot = 1
    posName: GlobalPointName


class GlobalPosition(Payload):
    """0x5606: one global point's values and note (``posValue`` empty: not defined);
    ``tool``/``user`` are extensions."""

    robot: Robot = 1
    posName: Str = ""
    posValue: FloatList = Field(default_factory=list)
    posNote: Str = ""
    tool: Int | None = None
    user: Int | None = None


def _check_global(name: str, vtype: int, value: float, text: str | None):
    want = var_type_of(name)
    if want is not None and want != vtype:
        raise field_error("varType", f"{name.upper()} is a {VAR_TYPES[want]} variable: varType {want}")
    if vtype == 4:
        if text is None:
            raise field_error("varString", f"{name.upper()} is a string variable: give its text in varString")
        if "\n" in text or len(text) > 128:
            raise field_error("varString", "at most 128 characters, one line")
    else:
        _check_value(vtype, value, "varValue")
        if vtype == 2 and abs(value) > 2**31 - 1:
            raise field_error("varValue", "an int variable is within +/-2147483647")


class GlobalVariantSet(Payload):
    """0x5607: set global variable ``varName`` (numbers travel as doubles; GS text in ``varString``)."""

    varName: GlobalVarName
    varType: GlobalVarType
    varValue: Float = 0
    varString: Str | None = None
    varNote: Note = ""

    @model_validator(mode="after")
    def _fits(self, info: ValidationInfo):
        if not is_inbound(info):
            _check_global(self.varName, self.varType, self.varValue, self.varString)
        return self


class GlobalVariantTypeQuery(Payload):
    """0x5608: all global variables of ``varType``; ``start``: the first name of a later page (extension)."""

    varType: GlobalVarType
    start: GlobalVarName | None = None


class VarEntry(Payload):
    varName: Str = ""
    varValue: Float = 0
    varString: Str | None = None
    varNote: Str = ""


class GlobalVariantList(Payload):
    """0x5609: the global variables of ``varType`` (``varNum`` 0..100; ``next`` as in 0x5603)."""

    varType: GlobalVarType = 1
    varNum: Int = 0
    varList: list[VarEntry] = Field(default_factory=list)
    next: Str | None = None


class GlobalVariantQuery(Payload):
    """0x560B: one global variable."""

    varType: GlobalVarType
    varName: GlobalVarName

    @model_validator(mode="after")
    def _type_fits_name(self, info: ValidationInfo):
        want = var_type_of(self.varName)
        if not is_inbound(info) and want is not None and want != self.varType:
            raise field_error("varType", f"{self.varName.upper()} is a {VAR_TYPES[want]} variable: varType {want}")
        return self


class GlobalVariant(Payload):
    """0x560C: one global variable's value and note (pushed after 0x5607 too)."""

    varType: GlobalVarType = 1
    varName: Str = ""
    varValue: Float = 0
    varString: Str | None = None
    varNote: Str = ""


class LocalPosQuery(Payload):
    """0x5612 (P points) / 0x5615 (E points, with external axes): a point of the open job."""

    robot: Robot = 1
    varname: LocalPointName = Field(validation_alias=AliasChoices("varname", "varName"))
    #: the job to read (extension; without it: the running job, else the open one)
    jobname: JobName | None = Field(None, validation_alias=AliasChoices("jobname", "jobName"))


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
    jobname: JobName | None = Field(None, validation_alias=AliasChoices("jobname", "jobName"))  #: as in 0x5612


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
    "GLOBAL_VAR_TYPES",
    "GlobalAllPositions",
    "GlobalAllPositionsQuery",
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

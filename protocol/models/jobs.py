"""Job files: list (0x5532..0x5535), file operations (0x3111..0x3119) and program edits
(0x3121..0x3125: insert/modify/delete instructions, insert/modify points)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any

from pydantic import AliasChoices, Field, field_validator

from .base import Check, Int, JobName, Payload, Range, Robot, Str, _safe_name
from .instructions import Instruction, RobotPos
from .variables import edit_time

#: Job file suffixes: main program, local background, global background.
JOB_SUFFIXES = (".JBR", ".JBP", ".JBPG")


def create_time() -> str:
    """0x3113's ``time`` (``JAN 24 18:32:12:2018`` in the spec)."""
    return datetime.now().strftime("%b %d %H:%M:%S:%Y").upper()


def _listish(v: Any) -> Any:
    # The spec writes these as {"/job/R1/", ...}: accept a dict's values (or keys) as the list.
    if isinstance(v, dict):
        vals = list(v.values())
        return vals if all(not isinstance(x, bool) for x in vals) and vals else list(v.keys())
    return v


class JobFileSum(Payload):
    """0x5533: per robot, its job directory and number of job files."""

    absolutepath: list[Str] = Field(default_factory=list)
    jobfilenum: list[Int] = Field(default_factory=list)

    @field_validator("absolutepath", "jobfilenum", mode="before")
    @classmethod
    def _as_list(cls, v: Any) -> Any:
        return _listish(v)


class JobFileEntry(Payload):
    name: Str = ""
    MD5: Str = Field("", validation_alias=AliasChoices("MD5", "md5"))

    @property
    def stem(self) -> str:
        """The name without its suffix (``Q1`` for ``Q1.JBR``)."""
        return self.name.rsplit(".", 1)[0] if "." in self.name else self.name

    @property
    def suffix(self) -> str:
        return "." + self.name.rsplit(".", 1)[1] if "." in self.name else ""


class JobFileList(Payload):
    """0x5534: up to 10 job files of ``robot`` (several frames per robot)."""

    robot: Robot = 1
    listnum: Int = 0
    jobfilelist: list[JobFileEntry] = Field(default_factory=list)


class JobFileDelete(Payload):
    """0x3111: delete job ``jobfilename``."""

    robot: Robot = 1
    jobfilename: JobName = Field(validation_alias=AliasChoices("jobfilename", "jobname", "jobName"))


class JobFileRename(Payload):
    """0x3112: rename job ``lastname`` to ``newname``."""

    robot: Robot = 1
    lastname: JobName
    newname: JobName


class JobFileCreate(Payload):
    """0x3113: create job ``jobName``."""

    robot: Robot = 1
    jobName: JobName = Field(validation_alias=AliasChoices("jobName", "jobname"))
    time: Str = Field(default_factory=create_time)


class JobFileOpen(Payload):
    """0x3114: open job ``jobName`` (later edits 0x3121.. apply to it)."""

    robot: Robot = 1
    jobName: JobName = Field(validation_alias=AliasChoices("jobName", "jobname"))


class JobFileCopy(Payload):
    """0x3115: copy job ``oldjobName`` to ``newjobName``."""

    robot: Robot = 1
    oldjobName: JobName = Field(validation_alias=AliasChoices("oldjobName", "oldjobname"))
    newjobName: JobName = Field(validation_alias=AliasChoices("newjobName", "newjobname"))


class MainJob(Payload):
    """0x3117 set / 0x3119 reply: the robot's main job (``""`` = none)."""

    robot: Robot = 1
    jobName: Annotated[Str, Check(lambda s: s == "" or _safe_name(s), "must be empty (no main job) or a plain job name")] = Field(
        "", validation_alias=AliasChoices("jobName", "jobname")
    )


class InsertInstruction(Payload):
    """0x3121: insert ``cmd`` at line ``pos`` of the open job."""

    pos: Annotated[Int, Range(1)]
    cmd: Instruction
    time: Str = Field(default_factory=edit_time)


class ModifyInstruction(Payload):
    """0x3122: replace line ``pos`` with ``cmd``; ``paraFlag`` 0 single, 1 batch, 2 end of batch."""

    pos: Annotated[Int, Range(1)]
    cmd: Instruction
    paraFlag: Annotated[Int, Range(0, 2)] = 0
    time: Str = Field(default_factory=edit_time)


class EraseInstruction(Payload):
    """0x3123: delete line ``pos`` of the open job."""

    pos: Annotated[Int, Range(1)]
    time: Str = Field(default_factory=edit_time)


class PositionEdit(Payload):
    """0x3124 insert / 0x3125 modify a point of the open job (``robotpos.key`` is its name)."""

    robotpos: RobotPos = Field(validation_alias=AliasChoices("robotpos", "RobotPos", "robotPos"))
    time: Str = Field(default_factory=edit_time)


__all__ = [
    "EraseInstruction",
    "InsertInstruction",
    "JOB_SUFFIXES",
    "JobFileCopy",
    "JobFileCreate",
    "JobFileDelete",
    "JobFileEntry",
    "JobFileList",
    "JobFileOpen",
    "JobFileRename",
    "JobFileSum",
    "MainJob",
    "ModifyInstruction",
    "PositionEdit",
    "create_time",
]

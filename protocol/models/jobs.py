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


#: The largest job file the pendant sends (a listing of ~100,000 lines; controllers hold less).
MAX_JOB_BYTES = 8 * 1024 * 1024
#: The vendor pendant's name rule, said the way a refusal says it.
NAME_RULE = "a job name starts with a letter or a Chinese character, has 2-30 characters, and no path characters"
_PATH_CHARS = set('/\\:*?"<>|')


def _cjk(c: str) -> bool:
    return "\u4e00" <= c <= "\u9fff" or "\u3400" <= c <= "\u4dbf"


#: Why a name is not a job name, by code (:func:`job_name_refusal`); a user interface translates by code.
NAME_PROBLEM_TEXTS: dict[str, str] = {
    "empty": "the name is empty: " + NAME_RULE,
    "path": "{name} contains {what}: no path characters (/ \\ : * ? \" < > | ..)",
    "control": "{name} contains a control character: " + NAME_RULE,
    "length": "{name} has {count} characters: a job name has 2-30",
    "first": "{name} starts with {first}: a job name starts with a letter or a Chinese character",
    "char": "{name} contains {char}: only letters, digits, '_', '-' and Chinese characters",
}


def job_name_refusal(name: str) -> tuple[str, dict[str, Any]] | None:
    """Why ``name`` (without its suffix) is not a job name the vendor pendant would create, as
    (code, args) for :data:`NAME_PROBLEM_TEXTS`, or None.

    The rule: starts with a letter or a Chinese character, 2-30 characters, letters, digits,
    ``_``, ``-`` and Chinese characters only (no path characters, no ``..``)."""
    if not name:
        return "empty", {}
    bad_path = sorted({c for c in name if c in _PATH_CHARS})
    if bad_path or ".." in name:
        what = " ".join(repr(c) for c in bad_path) if bad_path else "'..'"
        return "path", {"name": repr(name), "what": what}
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        return "control", {"name": repr(name)}
    if not 2 <= len(name) <= 30:
        return "length", {"name": repr(name), "count": len(name)}
    first = name[0]
    if not ((first.isascii() and first.isalpha()) or _cjk(first)):
        return "first", {"name": repr(name), "first": repr(first)}
    odd = [c for c in name if not ((c.isascii() and (c.isalnum() or c in "_-")) or _cjk(c))]
    if odd:
        return "char", {"name": repr(name), "char": repr(odd[0])}
    return None


def job_name_problem(name: str) -> str | None:
    """Why ``name`` (without its suffix) is not a job name the vendor pendant would create (the
    English text of :func:`job_name_refusal`), or None."""
    refusal = job_name_refusal(name)
    return None if refusal is None else NAME_PROBLEM_TEXTS[refusal[0]].format(**refusal[1])


def propose_copy_name(name: str, taken: set[str] | frozenset[str] = frozenset()) -> str:
    """The name a copy of ``name`` gets: ``Q1_1``, ``Q1_2``... (the first one not ``taken``),
    cut so it stays within 30 characters."""
    n = 1
    while True:
        tail = f"_{n}"
        candidate = name[: 30 - len(tail)] + tail
        if candidate not in taken:
            return candidate
        n += 1


def split_job_name(name: str, default_suffix: str = ".JBR") -> tuple[str, str]:
    """``Q1`` / ``Q1.JBP`` -> (``Q1``, ``.JBP``); the suffix is upper-cased when it is a job suffix."""
    stem, dot, ext = name.rpartition(".")
    if dot and "." + ext.upper() in JOB_SUFFIXES:
        return stem, "." + ext.upper()
    return name, default_suffix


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
    """One job file; ``size`` (bytes) and ``time`` (``YYYY-MM-DD HH:MM:SS``, last change) when the
    controller says (the simulator does; the spec's example has name and MD5 only)."""

    name: Str = ""
    MD5: Str = Field("", validation_alias=AliasChoices("MD5", "md5"))
    size: Int | None = None
    time: Str | None = None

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
    "MAX_JOB_BYTES",
    "NAME_RULE",
    "job_name_problem",
    "propose_copy_name",
    "split_job_name",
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

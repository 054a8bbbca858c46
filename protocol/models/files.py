"""File transfer (port 5000: 0x5501..0x5525) and the config/log file lists (0x5507/0x5508, 0x5542/0x5543)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from .base import Bool, Check, Int, OneOf, Payload, Range, Str

#: The controller's answers to an upload/download request.
ANSWERS = ("yes", "busy", "nofile", "no")  # "no": name refused (bad path)
#: Largest raw chunk (0x5512 / 0x5522 frame data).
CHUNK_SIZE = 2048


def _path_ok(p: str) -> bool:
    parts = p.replace("\\", "/").split("/")
    return (
        0 < len(p) <= 255
        and "\\" not in p
        and not p.startswith("/")
        and all(part not in ("", ".", "..") for part in parts)
        and not any(ord(c) < 32 for c in p)
    )


#: A controller file path like ``job/R1/Q1.JBR``: relative, no ``..``, no backslashes.
FilePath = Annotated[Str, Check(_path_ok, "must be a relative path like job/R1/Q1.JBR (no .., no leading /)")]


class UploadRequest(Payload):
    """0x5501: pendant asks to upload ``name`` of ``size`` bytes."""

    name: FilePath
    size: Annotated[Int, Range(0, 1 << 31)]


class TransferAnswer(Payload):
    """0x5502: the controller's answer to an upload: ``yes`` / ``busy``."""

    answer: Annotated[Str, OneOf(*ANSWERS)] = "yes"

    @property
    def accepted(self) -> bool:
        return self.answer == "yes"


class DownloadRequest(Payload):
    """0x5504: pendant asks for file ``name``."""

    name: FilePath


class DownloadAnswer(Payload):
    """0x5505: ``yes`` (``size`` bytes follow as 0x5522 chunks) / ``busy`` / ``nofile``."""

    answer: Annotated[Str, OneOf(*ANSWERS)] = "yes"
    name: Str = ""
    size: Annotated[Int, Range(0)] = 0

    @property
    def accepted(self) -> bool:
        return self.answer == "yes"


class TransferFinish(Payload):
    """0x5513 (upload done) / 0x5523 (download received): ``{"finish": true}``."""

    finish: Bool = True


class ConfigFileQuery(Payload):
    """0x5507: which configuration files to list (``global`` is a Python keyword: ``global_``)."""

    isExport: Bool = True
    start: Bool = True
    robot: Bool = True
    global_: Bool = Field(True, alias="global")
    variant: Bool = True
    craft: Bool = True


class ConfigFileList(Payload):
    """0x5508: configuration file names."""

    filenum: Int = 0
    filelist: list[Str] = Field(default_factory=list)


class LogFileQuery(Payload):
    """0x5542: the most recent ``num`` log files (5, 30 or 100)."""

    num: Annotated[Int, OneOf(5, 30, 100)] = 5


class LogFileList(Payload):
    """0x5543: log file names under ``absolutepath``."""

    absolutepath: Str = ""
    logfilenum: Int = 0
    logfilelist: list[Str] = Field(default_factory=list)


__all__ = [
    "ANSWERS",
    "CHUNK_SIZE",
    "ConfigFileList",
    "ConfigFileQuery",
    "DownloadAnswer",
    "DownloadRequest",
    "FilePath",
    "LogFileList",
    "LogFileQuery",
    "TransferAnswer",
    "TransferFinish",
    "UploadRequest",
]

#!/usr/bin/env python3
"""Generate ``protocol/catalog.json`` from the protocol spec plus the hand-written tables below.

Usage: ``python tools/build_catalog.py [--spec SPEC | SPEC] [--check] [--oddities] [--out PATH]``.
SPEC is the vendor's protocol specification (a text file, not part of this repository); without
the argument it is taken from the ``PENDANT_SPEC`` environment variable.
``--check`` exits 1 (and writes nothing) when the committed JSON differs from what the spec gives now.

What comes from the spec: every command word (the body's sections and the appendix table 附件1),
the spec's symbolic names, the Chinese descriptions and the appendix groups (功能类型).
What comes from this file: English text, areas, names where the spec has none (or a mixed-case or
duplicate one), reply rules and the few words only real traffic shows (docs/protocol.md).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SPEC_ENV = "PENDANT_SPEC"  # where the specification is when no path is given
DEFAULT_OUT = REPO / "protocol" / "catalog.json"

#: The frame sync word: written in the spec's frame table like a command word, but it is none.
NOT_COMMANDS = {0x4E66}

_CODE = re.compile(r"0[xX]([0-9A-Fa-f]{4})(?![0-9A-Fa-f])")
_IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_CJK = re.compile(r"[\u4e00-\u9fff]")
_BOOKMARK = re.compile(r"\[bookmark: [^\]]*\]")
_UPPER_SNAKE = re.compile(r"^[A-Z][A-Z0-9_]*$")
APPENDIX_MARK = "附件1"


@dataclass
class SpecEntry:
    """What the spec says about one command word."""

    code: int
    spec_name: str | None = None
    #: Description next to the word in the body (the sentence before it, or text on its line).
    body_desc: str = ""
    #: The body's section heading (``[bookmark: _Toc...]`` line) the word is defined under.
    section: str = ""
    #: A reply word the body names after the payload ("返回0x4108").
    spec_reply: int | None = None
    #: The appendix row's 功能 and 功能类型 (carried down from the row that names it).
    app_desc: str = ""
    group: str = ""
    in_body: bool = False
    in_appendix: bool = False
    line: int = 0
    oddities: list[str] = field(default_factory=list)


def _clean(text: str) -> str:
    text = _BOOKMARK.sub("", text).replace("\u3000", " ").replace("\t", " ")
    text = re.sub(r"//\s*注释不全", "", text)
    text = re.sub(r"\s+", " ", text).strip()
    return text.strip(" *:：,，;；").strip()


def _trim_desc(text: str) -> str:
    """Drop the spec's boiler-plate tails ("…，发送下面命令：") so the description reads as a phrase."""
    text = _clean(text)
    text = re.sub(r"[，,]?\s*(则)?(发送|返回)下面(的)?命令[:：]?$", "", text)
    text = re.sub(r"[，,]\s*发送$", "", text)
    return text.strip(" :：,，")


def _is_prose(line: str) -> bool:
    s = line.strip()
    if not s or not _CJK.search(s) or _CODE.search(s):
        return False
    if s[0] in "{}[\"“'/" and not s.startswith("[bookmark"):
        return False
    if "//" in s or "->" in s or s.endswith((",", "{", "}")):  # a JSON line with a remark
        return False
    if s.lower().startswith("data") or "：" in s[:1]:
        return False
    return True


def _spec_name(rest: str) -> str | None:
    """The symbolic name written after a code on its line (before any ``//`` comment)."""
    rest = rest.split("//", 1)[0]
    # One name is split by a stray space in the spec ("MOTOR_LOAD_ RATE_INQUIRE").
    rest = re.sub(r"([A-Z]_) ([A-Z])", r"\1\2", rest)
    for m in _IDENT.finditer(rest):
        word = m.group(0)
        if "_" in word or (word.isupper() and len(word) >= 6):
            return word
    return None


def parse_spec(text: str) -> dict[int, SpecEntry]:
    lines = text.split("\n")
    try:
        app_start = next(i for i, l in enumerate(lines) if APPENDIX_MARK in l and "bookmark" in l)
    except StopIteration:
        app_start = len(lines)
    entries: dict[int, SpecEntry] = {}

    section = ""
    last: SpecEntry | None = None
    for i, line in enumerate(lines[:app_start]):
        if line.lstrip().startswith("[bookmark: _Toc"):
            section = _clean(line)
        m = _CODE.search(line)
        if not m:
            continue
        code = int(m.group(1), 16)
        if code in NOT_COMMANDS:
            continue
        prefix, rest = line[: m.start()], line[m.end():]
        before = _clean(prefix).lower()
        if before.endswith("同") or before.endswith("data"):  # "data：同0x4701": a reference
            continue
        name = _spec_name(rest)
        if before.endswith("返回") and not name and last is not None and last.code != code:
            # "返回0x4108" under a payload: the word the controller answers the previous one with.
            if last.spec_reply is None:
                last.spec_reply = code
            continue
        entry = entries.get(code)
        if entry is not None:
            entry.oddities.append(f"defined again at line {i + 1}")
            if entry.spec_name or not name:
                continue
            # The first definition had no name (0x3121): the later one fills it in.
            entry.spec_name = name
            continue
        entry = entries[code] = SpecEntry(code=code, in_body=True, section=section, line=i + 1)
        entry.spec_name = name
        last = entry
        desc = _clean(prefix)
        if not _CJK.search(desc):
            # Text after the name: before a "//" remark, unless the line is only a remark.
            tail = rest.split("//", 1)[0] if _CJK.search(rest.split("//", 1)[0]) or entry.spec_name else rest
            if entry.spec_name:
                tail = tail.replace(entry.spec_name, " ", 1)
            tail = re.sub(r"[A-Za-z_]+ [A-Za-z_]+|[()（）]", " ", tail.replace("//", " "))
            desc = _clean(tail) if _CJK.search(tail) else ""
        if not desc:
            for j in range(i - 1, max(i - 4, -1), -1):
                if _is_prose(lines[j]):
                    desc = lines[j]
                    break
                if lines[j].strip() and lines[j].strip() not in ("}", "｝"):
                    break
        entry.body_desc = _trim_desc(desc)

    # Appendix: one table row per blank-line separated block: code / 功能 / 功能类型 (often empty:
    # the group runs on from the row above). A block with text only opens a new group.
    group = ""
    block: list[str] = []
    for line in lines[app_start + 1:] + [""]:
        # Only ASCII blanks separate rows: an empty cell is written as U+3000, which str.strip eats.
        if line.strip(" \t\r"):
            block.append(line)
            continue
        if not block:
            continue
        cells, block = block, []
        m = _CODE.match(cells[0].strip().lstrip("*"))
        if not m:
            if len(cells) == 1 and _CJK.search(cells[0]):
                group = _clean(cells[0])
            continue
        code = int(m.group(1), 16)
        if code in NOT_COMMANDS:
            continue
        desc = _clean(cells[1]) if len(cells) > 1 else ""
        if len(cells) > 2 and _clean(cells[2]):
            group = _clean(cells[2])
        entry = entries.setdefault(code, SpecEntry(code=code))
        if entry.in_appendix:
            entry.oddities.append(f"listed twice in the appendix ({desc or 'no text'})")
            if entry.app_desc:
                continue
        entry.in_appendix = True
        entry.app_desc = desc
        entry.group = group
    # Body-only words: take the group of the appendix row just below them in the same 16-word
    # block (the body's own headings are too sparse: everything from 0x3801 to 0x4164 sits
    # under "工具手标定").
    listed = sorted(c for c, e in entries.items() if e.in_appendix)
    for code, entry in entries.items():
        if entry.group:
            continue
        below = [c for c in listed if c < code and c >> 4 == code >> 4]
        if below:
            entry.group = entries[below[-1]].group
    return entries


# --------------------------------------------------------------------------------------------
# Hand-written tables: what the spec does not say (or says inconsistently).
# --------------------------------------------------------------------------------------------

#: Names where the spec gives none, a mixed-case one, or one split by a stray space. These are
#: fixed: other modules code against them. (Duplicated spec names get ``_XXXX`` automatically.)
NAME_OVERRIDES: dict[int, str] = {
    0x2501: "START_JOB_RUN",
    0x2A0A: "MOTOR_LOAD_",  # spec: "MOTOR_LOAD_ RATE_INQUIRE"; the fixed name predates the fix
    0x2A0B: "MOTOR_LOAD__2A0B",  # spec: "MOTOR_LOAD_ RATE_RESPOND"
    0x2B01: "MESSAGE_PROMPT",
    0x2D05: "SERVO_MAPPING_OPTIONS_INQUIRE",
    0x2D06: "SERVO_MAPPING_OPTIONS_RESPOND",
    0x3005: "GO_JOB_POSITION",
    0x3006: "GO_USER_CALIBRATION_POSITION",
    0x3814: "TOOL_CALIBRATION_MARK_INQUIRE",
    0x3815: "TOOL_CALIBRATION_MARK_RESPOND",
    0x3816: "TOOL_CALIBRATION_MARK_CLEAR",
    0x4001: "WELDEQUIPMENT_SET",
    0x4024: "WELD_PARAM_NOTES_INQUIRE",
    0x4025: "WELD_PARAM_NOTES_RESPOND",
    0x4130: "SENSOR_LASER_PARAM_SET",
    0x4131: "SENSOR_LASER_PARAM_INQUIRE",
    0x4132: "SENSOR_LASER_PARAM_RESPOND",
    0x4133: "SENSOR_TYPE_SET",
    0x4134: "SENSOR_TYPE_INQUIRE",
    0x4135: "SENSOR_TYPE_RESPOND",
    0x4136: "SENSOR_TRACK_TABLE_SET",
    0x4137: "SENSOR_TRACK_TABLE_INQUIRE",
    0x4138: "SENSOR_TRACK_TABLE_RESPOND",
    0x4139: "SENSOR_SEEK_TABLE_SET",
    0x413A: "SENSOR_SEEK_TABLE_INQUIRE",
    0x413B: "SENSOR_SEEK_TABLE_RESPOND",
    0x413C: "SENSOR_TABLE_COPY",
    0x413D: "SENSOR_TABLE_CLEAR",
    0x4149: "SENSOR_LASER_CALIBRATED_INQUIRE",
    0x414A: "SENSOR_LASER_CALIBRATED_RESPOND",
    0x4160: "SEEK_ARC_PARAM_SET",
    0x4161: "SEEK_ARC_PARAM_INQUIRE",
    0x4162: "SEEK_ARC_PARAM_RESPOND",
    0x4163: "SEEK_ARC_LASER_CALIBRATED_INQUIRE",
    0x4164: "SEEK_ARC_LASER_CALIBRATED_RESPOND",
    0x50B1: "SOCKET_MOTION_MODE_SET",
    0x50B3: "SOCKET_MOTION_MODE_RESPOND",
    0x50B4: "SOCKET_MOTION_QUEUE_SEND",
    0x5525: "SEND_INTERRUPT",  # spec: SendInterrupt_
    0x7034: "SYNCPOSITIONER_ZERO_OFFSET_SET",
    0x7277: "TEACHBOX_STATE_RECV",  # spec: TeachBoxState_Recv
    0x7278: "TEACHBOX_RECONNECT",
    0x7503: "DRAG_RESERVED_7503",
}

#: Extra names: the spec's misspellings corrected, and the plain names people look for.
ALIASES: dict[int, tuple[str, ...]] = {
    0x2A06: ("CURRENTTORQ_INQUIRE",),
    0x2A07: ("CURRENTTORQ_RESPOND",),
    0x2B04: ("WARNING_CODE",),
    0x2F41: ("DIN_TRIGGER_MSG_SET",),
    0x3118: ("JOBFILE_MAINJOB_INQUIRE",),
    0x4109: ("VISION_DEBUGGING_POS_CLEAR",),
    0x4221: ("PAL_SIMPLE_SWITCH",),
    0x4227: ("SIMPLE_PAL_GRIPPER_PARM_SET",),
    0x4228: ("SIMPLE_PAL_GRIPPER_PARM_INQUIRE",),
    0x4229: ("SIMPLE_PAL_GRIPPER_PARM_RESPOND",),
    0x422A: ("SIMPLE_PAL_PARM_COPY",),
    0x422B: ("SIMPLE_PAL_PARM_CLEAR",),
    0x422C: ("PAL_PARM_RESET",),
    0x4501: ("MOVJ",),
    0x4502: ("MOVL",),
    0x4503: ("MOVC", "ROBOTMOVECIRCULAR"),
    0x4504: ("MOVS",),
    0x4702: ("SPRAY_ANALOGGROUP_INQUIRE",),
    0x4703: ("SPRAY_ANALOGGROUP_RESPOND",),
    0x4812: ("TRACK_CONVEYOR_CALIBRATION_INQUIRE",),
    0x5603: ("GLOBAL_ALLPOSITION_RESPOND",),
    0x5606: ("GLOBAL_POSITION_RESPOND",),
    0x560B: ("GLOBAL_VARIANT_ONE_INQUIRE",),
    0x560C: ("GLOBAL_VARIANT_ONE_RESPOND",),
    0x6010: ("SERVER_ERROR",),
    0x6110: ("WARNING_TYPE",),
    0x7027: ("SYNCPOSITIONER_ENCODE_OVERFLOW_PARM_SET",),
    0x7028: ("SYNCPOSITIONER_ENCODE_OVERFLOW_PARM_INQUIRE",),
    0x7029: ("SYNCPOSITIONER_ENCODE_OVERFLOW_PARM_RESPOND",),
    0x7502: ("DRAG_TRAJ_RESPOND",),
    0x7709: ("BRAKE_AVOIDCRUSHED_PARAM_RESPOND",),
}

#: Words the spec does not list but real controllers use (docs/protocol.md).
EXTRA: list[dict] = [
    {"code": 0x3202, "name": "FAULT_RESET_RESPOND", "kind": "respond", "direction": "to_pendant",
     "zh": "清除伺服错误：控制器回复 {robot, clearErrflag}"},
    {"code": 0x5512, "name": "UPLOAD_FILE_DATA", "kind": "action", "direction": "to_controller",
     "zh": "文件传输：上传文件数据块（原始字节，每块最多2048字节）"},
    {"code": 0x5513, "name": "UPLOAD_FILE_FINISH", "kind": "action", "direction": "both",
     "zh": "文件传输：上传完成 {finish: true}"},
    {"code": 0x5522, "name": "DOWNLOAD_FILE_DATA", "kind": "push", "direction": "to_pendant",
     "zh": "文件传输：下载文件数据块（原始字节）"},
    {"code": 0x5523, "name": "DOWNLOAD_FILE_FINISH", "kind": "action", "direction": "to_controller",
     "zh": "文件传输：下载接收完成 {finish: true}"},
]

#: Area (English short form of the spec's section / appendix group) by code range, first match.
AREAS: list[tuple[int, int, str]] = [
    (0x7266, 0x7278, "link"),
    (0x2000, 0x20FF, "servo"), (0x2100, 0x21FF, "mode"), (0x2200, 0x22FF, "coordinate"),
    (0x2300, 0x23FF, "deadman"), (0x2400, 0x25FF, "job"), (0x2600, 0x2603, "speed"),
    (0x2604, 0x26FF, "jog"), (0x2800, 0x28FF, "motion"), (0x2900, 0x29FF, "jog"),
    (0x2A00, 0x2AFF, "position"), (0x2B00, 0x2BFF, "message"), (0x2C00, 0x2CFF, "remote"),
    (0x2D00, 0x2DFF, "servo"), (0x2E00, 0x2EFF, "robot"), (0x2F00, 0x2FFF, "io"),
    (0x3001, 0x3001, "job"), (0x3002, 0x30FF, "motion"), (0x3100, 0x31FF, "job"),
    (0x3200, 0x32FF, "servo"), (0x3300, 0x33FF, "encoder"), (0x3400, 0x34FF, "system"),
    (0x3500, 0x35FF, "job"), (0x3600, 0x36FF, "io"), (0x3800, 0x38FF, "tool"),
    (0x3A00, 0x3BFF, "parameters"), (0x3C00, 0x3CFF, "user_frame"), (0x3D00, 0x3DFF, "job"),
    (0x3E00, 0x3EFF, "robot"), (0x3F00, 0x3FFF, "range"), (0x4000, 0x40FF, "welding"),
    (0x4100, 0x412F, "vision"), (0x4130, 0x414F, "sensor"), (0x4150, 0x417F, "arc_tracking"),
    (0x4180, 0x41FF, "msgcomm"), (0x4200, 0x42FF, "palletizing"), (0x4300, 0x43FF, "system"),
    (0x4400, 0x44FF, "laser_cutting"), (0x4500, 0x45FF, "motion"), (0x4600, 0x46FF, "polishing"),
    (0x4700, 0x47FF, "spraying"), (0x4800, 0x48FF, "conveyor"), (0x5000, 0x5003, "robot"),
    (0x5010, 0x504F, "status"), (0x5050, 0x506F, "system"), (0x5070, 0x507F, "servo"),
    (0x5080, 0x509F, "job"), (0x50A0, 0x50AF, "parameters"), (0x50B0, 0x50BF, "motion"),
    (0x5500, 0x55FF, "file"), (0x5600, 0x56FF, "variables"), (0x5700, 0x571F, "modbus"),
    (0x5720, 0x572F, "data_upload"), (0x5730, 0x573F, "screwdriver"), (0x6000, 0x62FF, "alarm"),
    (0x7000, 0x70FF, "external_axis"), (0x7100, 0x72FF, "calibration"), (0x7300, 0x73FF, "mouse3d"),
    (0x7400, 0x74FF, "dynamics"), (0x7500, 0x75FF, "drag"), (0x7600, 0x76FF, "identification"),
    (0x7700, 0x77FF, "brake"), (0x7800, 0x78FF, "polishing"), (0x9100, 0x91FF, "status"),
]

#: Kinds the name does not tell.
KIND_OVERRIDES: dict[int, str] = {
    # Sent by the controller on its own.
    **{c: "push" for c in (0x2B01, 0x2B03, 0x2B04, 0x2B05, 0x2F16, 0x3501, 0x3502, 0x505C, 0x505F,
                           0x6010, 0x6020, 0x6030, 0x6040, 0x6110, 0x6210, 0x7277, 0x7278,
                           0x7608, 0x760A, 0x5525)},
    # Results the controller sends back after a calculation or an action.
    **{c: "respond" for c in (0x2A0B, 0x3804, 0x3C02, 0x4054, 0x5535, 0x7004, 0x7104, 0x7106,
                              0x7204, 0x7206, 0x7267)},
    **{c: "inquire" for c in (0x2A0A, 0x3118, 0x7266)},
    # Switches and mode words that head a SET/INQUIRE/RESPOND group without "_SET" in the name.
    **{c: "set" for c in (0x2402, 0x2403, 0x4221)},
}

#: Direction overrides (default: set/inquire/action to_controller, respond/push to_pendant).
DIRECTION_OVERRIDES: dict[int, str] = {
    0x5525: "both",
    0x5513: "both",  # the pendant ends an upload with it; controllers answer with the same word
}

#: Replies that are not "inquiry + 1" (None: no reply at all); docs/protocol.md.
REPLY_OVERRIDES: dict[int, int | None] = {
    0x3201: 0x3202,
    0x50B1: 0x50B3,
    0x5532: 0x5533,
    0x7266: 0x7267,
    0x5501: 0x5502,
    0x5504: 0x5505,
    0x5507: 0x5508,
    0x5542: 0x5543,
    0x2901: None, 0x2902: None,  # jog: no reply; watch 0x3D03, poll 0x2A02
    0x4501: None, 0x4502: None, 0x4503: None, 0x4504: None,  # direct moves: no reply
}
REPLY_OVERRIDES.update({
    0x3C01: 0x3C02,  # user frame calculation -> result
    0x4112: 0x4113,  # trial picture -> picture data
    0x7105: 0x7106,  # apply 20-point result -> applied
    0x7205: 0x7206,  # apply 4-point result -> applied
})
#: The push that answers a SET when it is not the SET's own RESPOND word (calculation results).
RESPOND_OVERRIDES: dict[int, int] = {
    0x3801: 0x3804, 0x4051: 0x4054, 0x7001: 0x7004, 0x7101: 0x7104, 0x7201: 0x7204,
    # setting one global variable pushes that variable (0x560C), as 0x5604 pushes its point (0x5606);
    # the spec names no push for 0x5607, and 0x5609 (the whole list of a type) is only the nearer word
    0x5607: 0x560C,
}
#: The spec's own heading where neither the appendix nor a bookmark heading gives one.
SECTION_OVERRIDES: dict[int, str] = {
    **{c: "API通讯相关" for c in (0x50B1, 0x50B3, 0x50B4)},
    **{c: "系统自动备份" for c in (0x5065, 0x5066, 0x5067, 0x5068)},
}
#: Codes whose appendix 功能 text is shifted by one row against the body: use the body's.
PREFER_BODY_ZH = {0x2501, 0x3C02, 0x3C03, 0x3C04}
REPLY_MORE: dict[int, tuple[int, ...]] = {0x5532: (0x5534, 0x5535)}

#: Generic cell texts that say nothing without their group.
_GENERIC_ZH = {"查询", "返回", "回复", "响应", "设置", "发送", "成功", "复制", "清空", "控制器返回",
               "控制器回复", "返回查询结果", "获取时发送", "设置时发送", "数据返回格式", "查询回复格式",
               "控制器返会查询结果", "示教器返回查询结果", "响应查询", "查询参数", "设置参数", "DOUT"}
_KIND_ZH = {"set": "设置", "inquire": "查询", "respond": "返回", "action": "操作", "push": "通知"}
_KIND_EN = {"set": "Set", "inquire": "Query", "respond": "Reply with"}
_SUFFIX = re.compile(r"_(SET|INQUIRE|INQUIR|INQUIRY|RESPOND|RESPOUND|RESPON|RESPONMD|SRESPOND)$")
#: English noun phrase per name stem; the entry text is "Set …" / "Query …" / "Reply with …".
STEM_EN: dict[str, str] = {
    "SERVO_STATUS": "the servo status (0 stop, 1 ready, 2 error, 3 running)",
    "OPERATION_MODE": "the operation mode (0 teach, 1 remote, 2 run)",
    "TEACHTYPE": "the teach type (0 jog, 1 drag teaching)",
    "COORD_MODE": "the jog coordinate frame",
    "DEADMAN_STATUS": "the deadman (servo power on/off) state",
    "DEADMAN_MODE": "the deadman trigger mode (software or hardware IO port)",
    "JOBEXE_MODE": "the job execution mode",
    "REVERSEORDER_RUN": "whether jobs run in forward or reverse order",
    "SPEED": "the global speed percentage (101-103: inching steps)",
    "JOG_JOINTPARAMETER": "the joint jog speeds",
    "JOG_RECTPARAMETER": "the Cartesian jog speeds",
    "JOG_SENSITIVITY": "the jog sensitivity",
    "INTERPOLATION_MODE": "the interpolation (run parameter) mode",
    "CURRENTPOS": "the current robot position",
    "CURRENTVEL": "the current motor speeds",
    "CURRENTTORQ": "the current motor torques",
    "CURRENTTRACKINGERROR": "the current following error (current-driven servos)",
    "POS_TRANS_COORD": "a position converted to another coordinate frame",
    "TRACKINTERROR": "the following-error limits",
    "REMOTE_JOBFILE": "the remote-mode job files",
    "SERVO_MAPPING": "the servo mapping (provisional)",
    "SERVO_MAPPING_OPTIONS": "the selectable servo mapping options (provisional)",
    "ROBOT_TYPE": "the robot type",
    "ROBOT_SUM": "the number of robots",
    "CONTROL_CYCLE": "the robot communication cycle",
    "CONTROLLER_LIMIT": "the controller's function limits",
    "SLAVETYPE_LIST": "the EtherCAT slave list",
    "COROBOT": "the number of cooperating robots",
    "ROBOTTYPE_AXISMAP": "the robot type and axis mapping",
    "DRIVENSHAFT": "the driven (slave) axes",
    "ENINAME": "the ENI file name",
    "IO_CONTROL": "the IO function settings",
    "IO_CONTROL_RESETPOS": "the reset (safe) point position",
    "IO_CONTROL_RESET": "the reset point settings",
    "IO_CONTROL_POS": "the current position for the reset point page",
    "IO_CONTROL_OUTPUT": "the status indication outputs",
    "IO_CONTROL_IORESET": "the IO output reset settings",
    "IO_FUNCTION": "the IO function states",
    "IO_CONTROL_RESETPORT": "the reset point IO ports",
    "IO_CONTROL_RESETSAFEDEV": "the safe point tolerance",
    "RESERVE_EXE_STATE": "the reserved (queued) execution state in remote mode",
    "IO_TYPE": "the IO board model",
    "IO_SAFE_CHECK": "the safety monitoring settings",
    "IN_TRIGGER_MSG": "the messages triggered by digital inputs",
    "DIN_TRIGGER_MSG": "the messages triggered by digital inputs",
    "DOUT_TRIGGER_MSG": "the messages triggered by digital outputs",
    "DIN_ANNOTATION_NAME": "the digital input annotations (configuration file)",
    "DOUT_ANNOTATION_NAME": "the digital output annotations (configuration file)",
    "AIN_ANNOTATION_NAME": "the analog input annotations (configuration file)",
    "AOUT_ANNOTATION_NAME": "the analog output annotations (configuration file)",
    "JOBFILE_MAINJOB": "the main job file",
    "NEP_FUNCTION": "the NEP servo collision detection and drag teaching settings",
    "NEP_FUNCTION_CLEAR": "the result of clearing an NEP servo collision",
    "ENCODER_RESET": "the result of an encoder reset",
    "ENCODER_UNDERVOL": "the encoder battery under-voltage state",
    "ENCODER_ZERO_OFFSET": "the encoder zero offsets",
    "ENCODER_SINGLE": "the encoder single-turn values",
    "VERSIONNUM": "the controller version",
    "INSTRUCTION_SHOW": "the job line currently running",
    "GPIO_DOUT": "the digital outputs",
    "GPIO_DIN": "the digital inputs",
    "ANALOG_OUT": "the analog outputs",
    "ANALOG_IN": "the analog inputs",
    "TOOLCALIBRATION": "the tool calibration points",
    "TOOLPARAMETER": "the tool parameters",
    "TOOLNUMBER": "the current tool number",
    "TOOL_CALIBRATION_POINTS_POS": "the recorded tool calibration point positions",
    "TOOL_CALIBRATION_MARK": "which tool calibration points are recorded",
    "DHPARAMETER": "the DH parameters",
    "JOINTPARAMETER": "the joint parameters",
    "DECAREPARAMETER": "the Cartesian parameters",
    "ENCODE_OVERFLOW_PARM": "the encoder multi-turn overflow counting settings",
    "USERCALIBRATION_RECORD": "a recorded user frame calibration point",
    "USERPARAMETER": "the user frame parameters",
    "USERPOSDATA": "the user frame data",
    "USERCOORDINATE": "the current user frame number",
    "USERANNOTATION": "the user frame annotations",
    "PROGRAMRUN_STATUS": "the program run status (0 stopped, 1 paused, 2 running)",
    "PRESET_ROBOT": "the preset robot model",
    "ROBOT_RANGE": "the robot working range",
    "VISION_RANGE": "the vision range",
    "ROBOT_INTERFERRANGE": "the interference zones",
    "WELDEQUIPMENT": "the welding equipment settings",
    "CURVOLMATCH": "the welding current/voltage matching",
    "WELDPARAMETER": "the welding parameters",
    "WELDCONTROL": "the welding control",
    "WEAVPARAMETER": "the weaving parameters",
    "WELDFACTCURVOL": "the measured current/voltage for matching",
    "WELDIOPORT": "the welding IO ports",
    "WELDSTATE": "the welding state",
    "WELD_SHOTPARM": "the spot welding parameters",
    "WELD_HANDOP": "the welder manual operation mode",
    "WELD_MACHINE_CHOOSE": "the welder model selection",
    "WELD_MACHINE_CONNECT_STATUS": "the welder communication status",
    "WELD_PARAM_NOTES": "the welding and weaving parameter notes",
    "CYLDINTERSEC_WELDING_CALIBRATION": "the intersecting-line welding workpiece frame calibration",
    "CYLDINTERSEC_WELDING_PARAMETER": "the intersecting-line workpiece parameters",
    "CYLDINTERSEC_WELDINGGUN_PARAMETER": "the intersecting-line welding torch parameters",
    "CYLDINTERSEC_WITHSYNCPOSFLAG": "whether intersecting-line welding uses a positioner",
    "VISION_PARAMETER": "the vision parameters",
    "VISION_POS_PARAMETER": "the vision position parameters",
    "VISION_DEBUGGING_POS": "the vision debugging point list",
    "VISION_GESTURE_CALIBRATION": "the vision pose calibration",
    "VISION_TAKE_PICTURE": "the result of a trial vision picture",
    "VISION_IPPARAM": "the vision network IP settings",
    "SENSOR_LASER_PARAM": "the laser sensor tracking parameters",
    "SENSOR_TYPE": "the seam finding/tracking sensor type",
    "SENSOR_TRACK_TABLE": "a seam tracking parameter table",
    "SENSOR_SEEK_TABLE": "a seam finding parameter table",
    "SENSOR_LASER_CALIBRATE": "the laser sensor calibration records",
    "SENSOR_LASER_CALIBRATE_RECORD": "the result of recording a laser sensor calibration point",
    "SENSOR_LASER_CALIBRATE_CALCULATE": "the calculated laser sensor calibration",
    "SENSOR_LASER_CALIBRATED": "whether the laser sensor is calibrated",
    "TRACK_ARC_COMMPARAM": "the arc tracking communication parameters",
    "TRACK_ARC_LATERALCOMPENPARAM": "the arc tracking lateral (left/right) compensation",
    "TRACK_ARC_VERTICALCOMPENPARAM": "the arc tracking vertical (up/down) compensation",
    "SEEK_ARC_PARAM": "the arc seam finding parameters",
    "SEEK_ARC_LASER_CALIBRATED": "whether the laser is calibrated (arc seam finding)",
    "MSGCOMM_PARAM": "the MSG communication network parameters",
    "PAL_GRIPPER_PARM": "the palletizing gripper parameters",
    "PAL_PALLET_PARM": "the pallet parameters",
    "PAL_POS_PARM": "the palletizing position parameters",
    "PAL_WORKPIECE_PARM": "the palletizing workpiece parameters",
    "PAL_APPRO_PARM": "the palletizing approach parameters",
    "PAL_OVERLAP_PARM": "the palletizing overlap mode parameters",
    "PAL_PLANE_PARM": "the palletizing plane mode parameters",
    "PAL_PLANE_CUSTOM_TRANS": "a plane mode pattern converted to a custom template",
    "PAL_PLANE_PREVIEW": "the plane mode preview",
    "PAL_STATE": "the palletizing state",
    "PAL_IS_SIMPLE": "which palletizing type is in use",
    "PAL_SIMPLE_POS": "the simple palletizing positions",
    "PAL_PLANE_CUSTOM_ROTATE_PREVIEW": "an unsaved drag/rotate preview of the custom pattern",
    "PAL_POINTDEBUG_FLOORDATA": "all workpiece data for point debugging",
    "PAL_POINTDEBUG_ONEPOS": "one workpiece position (point debugging)",
    "CONTROLLER_IP": "the controller IP settings",
    "CONTROLLER_INIT_FINISH": "whether controller initialisation has finished",
    "LASER_IOPORT": "the laser cutting IO ports",
    "LASER_EQUIPMENT": "the laser cutting global parameters",
    "LASER_ANALOGMATCH": "the laser cutting analog matching",
    "LASER_CUTPARM": "the laser cutting parameters",
    "LASER_STATE": "the laser cutting state",
    "LASER_SHOTPARM": "the laser spot-shot parameters",
    "LASER_HANDOP": "the laser cutting manual operation",
    "LASER_FACTCURVOL": "the measured values during laser analog matching",
    "POLISH_PARAM": "the polishing parameters",
    "SPRAY_ANALOGGROUP": "the spraying analog settings",
    "SPRAY_ANALOGROUP": "the spraying analog settings",
    "SPRAY_DIGIT_PARM": "the spraying digital settings",
    "SPRAY_SEQUENTIAL": "the spraying timing settings",
    "SPRAY_TRAJECTORY": "the spraying trajectory parameters",
    "SPRAY_HAND_OPERATION": "the spraying manual operation selections and buttons",
    "SPRAY_CUR_ANALOG": "the spraying manual analog values",
    "SPRAY_CUR_OILTIME": "the spraying manual paint-flow test time",
    "TRACK_CONVEYOR_CONVEYORPARAM": "the conveyor tracking conveyor parameters",
    "TRACK_CONVEYOR_POSCHECKPARAM": "the conveyor workpiece detection parameters",
    "TRACK_CONVEYOR_REALTIME": "the live conveyor encoder value and speed",
    "RACK_CONVEYOR_CALIBRATION": "the calibrated conveyor points",
    "TRACK_CONVEYOR_CALIBRATION": "the calibrated conveyor points",
    "TRACK_CONVEYOR_SENSORPOS": "the conveyor sensor position",
    "TRACK_CONVEYOR_SENSORPOS_CALIBRATION": "the conveyor sensor position calibration",
    "TRACK_CONVEYOR_SENSOR_GRABGESTURE": "the conveyor sensor tracking grab pose",
    "TRACK_CONVEYOR_POSITION": "the conveyor tracking position parameters",
    "TRACK_CONVEYOR_POSITION_CALIBRATION": "the calibrated conveyor tracking position",
    "ROBOT": "the current robot",
    "CYCLE_INDEX": "the job cycle count",
    "CYCLE_COUNT": "the job cycle count",
    "RUNNING_TIME": "the running time",
    "REMOTE_CONNECT": "the remote-mode connection state",
    "SERVO_CONNECT": "the servo connection state",
    "IDENTIFY_NUMBER": "the controller ID (license)",
    "USE_REST_DAYS": "the remaining licensed days",
    "LICENSE_SERIAL": "the license serial (update the license)",
    "RETURN_FACTORY": "a factory reset",
    "CONTROLLER_BACKUP": "the controller's automatic backups",
    "CONTROLLER_BACKUP_RESTORE": "the result of restoring a backup",
    "SERVO_INSIDE_PARM": "the servo drive internal parameters",
    "SELF_START_RUN": "the auto-start program settings",
    "COMMAND_LIST": "the program instruction order",
    "OPERATE_PARAM": "the operation parameters",
    "ISDEG_PARAM": "whether angles are shown in degrees",
    "SOCKET_MOTION_MODE": "the socket direct motion control mode (on/off)",
    "REQUEST_UPLOAD": "an answer to an upload request (yes/busy)",
    "REQUEST_DOWNLOAD": "an answer to a download request (yes/busy/nofile)",
    "CONFIG_FILE": "the configuration file directory (count and names)",
    "JOBFILE_LIST": "the job file list",
    "JOBFILE_SUM": "the job file count",
    "LOGFILE_LIST": "the log file list",
    "GLOBAL_ALLPOSITION": "all global position variables",
    "GLOBAL_POSITION": "a global position variable",
    "GLOBAL_VARIANT": "the global numeric variables",
    "LOCAL_POS_P_VAR": "the local P position variables",
    "LOCAL_POS_E_VAR": "the local E position variables",
    "LOCAL_POS_VALUE_VAR": "the local numeric variables",
    "EXTERN_PROGRAM": "the Modbus programs",
    "MODBUS_TYPE": "the Modbus parameters",
    "MODBUS_ENABLE": "Modbus enable",
    "MODBUS_CONNECT": "the Modbus connection state",
    "DATAUPLOAD_ENABLE": "whether data upload is enabled",
    "DATAUPLOAD_PARM": "the data upload contents",
    "DATAUPLOAD_FORMAT": "the data upload format",
    "SCREWDRIVER_PARM": "the electric screwdriver parameters",
    "SCREWDRIVER_IOSTATUS": "the electric screwdriver IO states",
    "SCREWDRIVER_TWISTRES": "the electric screwdriver fastening result",
    "SYNCPOSITIONER_CALIBRATION": "the positioner frame calibration",
    "SYNCPOSITIONER_TYPEANDCALIBRATIONRESULT": "the calibration results of all external axes",
    "SYNCPOSITIONER_COORD": "the positioner coordinate frame",
    "SYNCPOSITIONER_COORDNUM": "the current cooperating external axis",
    "SYNCTRACK": "the ground track parameters",
    "SYNC_POS": "the current external axis position",
    "COOPERATIVE": "whether dual-robot cooperation is enabled",
    "JOINTPARAMETER_SYNCPOSITIONER": "the external axis joint parameters",
    "JOG_JOINTPARAMETER_SYNCPOSITIONER": "the external axis joint jog speeds",
    "SYNCPOSITIONER_ENCODER_RESET": "the result of an external axis zero-point reset",
    "SYNCPOSITIONER_ZERO_OFFSET": "the external axis zero offsets",
    "SYNCPOSITIONER_SINGLE_ENCODER": "the external axis single-turn values",
    "SYNCPOSITIONER_CALIBRATION_RESULT": "the external axis calibration result",
    "CALIBRATION_20POINTS": "the 20-point calibration points",
    "CALIBRATION_20POINTS_STATUS": "the 20-point calibration point status",
    "CALIBRATION_20POINTS_POS": "the recorded 20-point calibration positions",
    "CALIBRATION_4POINTS": "the 4-point (link length) calibration points",
    "THREED_MOUSE": "the 3D mouse settings",
    "THREED_MOUSE_SETZERO": "the 3D mouse zero",
    "THREED_MOUSE_SIGN_DIRECTION": "the 3D mouse axis directions",
    "DYNA_PARAM": "the dynamics parameters",
    "DYNA_PARAM_IDENTIFY": "the dynamics identification result",
    "COLLISION_DETECTION": "whether collision detection is enabled",
    "COLLISION_DETECTION_PARAM": "the collision detection parameters",
    "TORQ_FEEDBACK": "the torque feed-forward settings",
    "DRAG_TRAJ": "the recorded drag trajectories",
    "DRAG_PARAM": "the drag teaching parameters",
    "DRAG_TRAJ_PARAM": "the drag trajectory recording parameters",
    "DRAG_TRAJ_RECORD": "whether a drag trajectory is being recorded",
    "DRAG_MODE": "the drag mode (none, 3D mouse, torque, sensor)",
    "TRAJECTORY_PARAM": "the identification trajectory parameters",
    "SAFE_CHECK": "the identification safety check",
    "IDENTITY": "the identification (errors, sent ten times)",
    "BRAKE_AVOIDCRUSHED": "whether the brake anti-crush function is enabled",
    "BRAKE_AVOIDCRUSHED_DELAY": "the brake anti-crush delay",
    "BRAKE_AVOIDCRUSHED_PARAM": "the brake anti-crush parameters",
    "BRAKE_AVOIDCRUSHED_RECORDTORQ": "the torques recorded for brake anti-crush",
    "SIDIER_POLISH_START": "the side polishing start state",
    "ROBGROUP_STATE": "the robots' run states",
    "CURRENTROWRUN": "the run-from-current-line setting",
}

#: English text for words the stem templates do not fit.
EN: dict[int, str] = {
    0x2311: "Servo power on (deadman pressed)",
    0x2314: "Servo power off (deadman released)",
    0x2402: "Switch job running without a job file on or off",
    0x2403: "Switch reverse-order job running on or off",
    0x2501: "Start running a job file (robot, job name, line, continue flag)",
    0x2503: "Stop the running job",
    0x2901: "Jog an axis (axis, direction); resend while the key is held",
    0x2902: "Stop jogging an axis",
    0x2A0A: "Query the motor load rates",
    0x2A0B: "Reply with the motor load rates",
    0x2A12: "Convert a position to another coordinate frame",
    0x2B01: "Message for the operator (kind: message, warning, error, important)",
    0x2B03: "Error message (code, text)",
    0x2B04: "Warning message (code, text)",
    0x2B05: "Information message (code, text)",
    0x2F16: "The robot is not at the safe point (sent by the controller)",
    0x2F17: "Move back to the reset (safe) point",
    0x3001: "Job file instruction: send an instruction to run without a job file",
    0x3002: "Go home (robot alone or with external axes)",
    0x3003: "Move to a position given as instruction JSON",
    0x3004: "Move the robot and positioner to a position given as instruction JSON",
    0x3005: "Move to a point of a job file",
    0x3006: "Move to a user frame calibration point",
    0x3007: "Move to the reset position",
    0x3111: "Delete a job file",
    0x3112: "Rename a job file",
    0x3113: "Create a job file",
    0x3114: "Open a job file",
    0x3115: "Copy a job file",
    0x3116: "Clear the current robot's job files",
    0x3117: "Set a job file as the main program",
    0x3118: "Query the main job file",
    0x3119: "Reply with the main job file",
    0x3121: "Insert an instruction into a job file",
    0x3122: "Modify an instruction of a job file",
    0x3123: "Delete an instruction from a job file",
    0x3124: "Insert a position into a job file",
    0x3125: "Modify a position of a job file",
    0x3127: "Modify a local numeric variable of a job file",
    0x3201: "Clear servo errors (fault reset)",
    0x3206: "Clear an NEP servo collision",
    0x3301: "Reset (zero) the encoders",
    0x3501: "A job instruction finished: jump to its line (robot, job name, line)",
    0x3502: "A CRAFTLINE instruction ran: jump to its line",
    0x3503: "Query which job line is running (on connect)",
    0x3804: "Tool calibration result (calculation finished)",
    0x380A: "Switch the current tool number",
    0x3816: "Clear the tool calibration point marks",
    0x3C01: "Calculate the user frame calibration",
    0x3C02: "User frame calibration result",
    0x3C03: "Record a user frame calibration point",
    0x3C0A: "Switch the current user frame number",
    0x4010: "Start analog (current/voltage) matching",
    0x4018: "Set the welding current and voltage directly",
    0x4054: "Intersecting-line workpiece frame calibration result",
    0x4108: "Reply with the vision debugging point list",
    0x4109: "Clear the vision debugging point list",
    0x410A: "Take a picture (vision debugging)",
    0x410B: "Calculate the offset (vision debugging)",
    0x410C: "Move to the selected vision debugging point",
    0x4110: "Calibrate the vision pose",
    0x4112: "Take a trial picture (vision)",
    0x413C: "Copy a seam finding/tracking parameter table",
    0x413D: "Clear a seam finding/tracking parameter table",
    0x4142: "Record a laser sensor calibration point",
    0x4144: "Move to a laser sensor calibration point",
    0x4145: "Calculate the laser sensor calibration",
    0x4147: "Clear the laser sensor calibration records",
    0x4148: "Cancel the laser sensor calibration",
    0x4183: "Connect the MSGCOMM network device",
    0x4184: "Close the MSGCOMM network device",
    0x421D: "Copy palletizing parameters",
    0x421E: "Clear palletizing parameters",
    0x421F: "Copy a layer pattern (palletizing)",
    0x4221: "Switch the palletizing type (full or simple)",
    0x4227: "Set the simple palletizing gripper parameters",
    0x4228: "Query the simple palletizing gripper parameters",
    0x4229: "Reply with the simple palletizing gripper parameters",
    0x422A: "Copy simple palletizing parameters",
    0x422B: "Clear simple palletizing parameters",
    0x422C: "Reset the palletizing",
    0x4244: "Shift a whole layer (palletizing point debugging)",
    0x4245: "Apply to the same layers (palletizing point debugging)",
    0x424A: "Save the point debugging data from the buffer to file",
    0x424D: "Move to a workpiece position (palletizing point debugging)",
    0x4501: "Move the robot in joint motion (MOVJ)",
    0x4502: "Move the robot in a straight line (MOVL)",
    0x4503: "Move the robot along an arc (MOVC)",
    0x4504: "Move the robot along a spline (MOVS)",
    0x4810: "Calculate the conveyor user frame",
    0x4811: "Record a conveyor frame calibration point",
    0x4814: "Clear the conveyor calibration",
    0x4815: "Cancel the conveyor calibration",
    0x481A: "Calibrate the conveyor sensor position",
    0x481E: "Calibrate the conveyor sensor tracking grab pose",
    0x4820: "Clear the conveyor sensor position calibration",
    0x4821: "Cancel the conveyor sensor position calibration",
    0x4822: "Calculate the conveyor sensor position",
    0x4833: "Calibrate the conveyor tracking position",
    0x4835: "Copy conveyor parameters",
    0x4836: "Clear conveyor parameters",
    0x4837: "Move to a given conveyor position",
    0x5001: "Switch the current robot",
    0x5057: "Update the license (serial)",
    0x5059: "Reply with the result of a license update",
    0x505C: "The controller is disabled (license expired)",
    0x505F: "Reminder of the remaining licensed days",
    0x5061: "Reboot the controller",
    0x5064: "Restore factory settings",
    0x5067: "Restore a controller backup",
    0x50B4: "Send a queue of job instructions (socket direct motion)",
    0x5501: "Request to upload a file (name, size) (file port)",
    0x5502: "Answer an upload request (yes or busy)",
    0x5504: "Request to download a file (name) (file port)",
    0x5505: "Answer a download request (yes, busy or nofile; name, size)",
    0x5525: "A file transfer was interrupted (network error)",
    0x5533: "Reply with the job file count (first frame of the job file list)",
    0x5534: "Reply with part of the job file list (at most 10 files, per robot)",
    0x5535: "The job file list is complete",
    0x560B: "Query one global variable",
    0x560C: "Reply with one global variable",
    0x5714: "Enable or disable Modbus",
    0x6010: "Server error",
    0x6020: "Robot error",
    0x6030: "Controller error",
    0x6040: "Memory error",
    0x6110: "Warning type",
    0x6210: "Information type",
    0x7004: "Positioner frame calibration result",
    0x7009: "Switch the current cooperating external axis",
    0x7027: "Set the external axis encoder multi-turn overflow counting",
    0x7028: "Query the external axis encoder multi-turn overflow counting",
    0x7029: "Reply with the external axis encoder multi-turn overflow counting",
    0x7031: "Set the external axis zero point (encoder reset)",
    0x7035: "Set the external axis single-turn values",
    0x7104: "20-point calibration result (calculation finished)",
    0x7105: "Apply the 20-point calibration result as the zero point",
    0x7106: "The 20-point calibration result was applied",
    0x7109: "Clear the 20-point calibration status",
    0x710C: "Move (MOVJ) to a 20-point calibration point",
    0x7204: "4-point calibration result (calculation finished)",
    0x7205: "Apply the 4-point calibration result",
    0x7206: "The 4-point calibration result was applied",
    0x7266: "Heartbeat check (time stamp); the controller echoes it",
    0x7267: "Heartbeat answer (the same time stamp)",
    0x7277: "Teach pendant state (pendant unplugged)",
    0x7278: "Teach pendant plugged in again: communication restored",
    0x7304: "Set the 3D mouse zero",
    0x7307: "Set the 3D mouse axis directions",
    0x730A: "Page back (3D mouse)",
    0x7404: "Start dynamics parameter identification",
    0x7503: "Drag teaching word listed in the appendix without a description",
    0x750C: "Play back a drag trajectory",
    0x750D: "Save a drag trajectory",
    0x750E: "Delete a drag trajectory",
    0x750F: "Set the drag mode (none, 3D mouse, torque, sensor)",
    0x7604: "Start the identification safety check",
    0x7605: "The identification safety check finished",
    0x7606: "Start identification",
    0x7607: "Identification errors (sent ten times)",
    0x7608: "Identification finished",
    0x7609: "Identification trajectory Z maximum and minimum",
    0x760A: "Identification stopped on an error",
    # Words only real traffic shows (no spec text; docs/protocol.md).
    0x3202: "Reply to a fault reset (robot, clear-error flag)",
    0x5512: "Upload file data chunk (raw bytes, at most 2048) (file port)",
    0x5513: "Upload finished (file port)",
    0x5522: "Download file data chunk (raw bytes) (file port)",
    0x5523: "Download received (finish) (file port)",
}


def _stem(name: str) -> tuple[str, str | None]:
    """Name without its dedup code and SET/INQUIRE/RESPOND suffix, and that suffix's kind."""
    base = re.sub(r"_[0-9A-F]{4}$", "", name)
    m = _SUFFIX.search(base)
    if not m:
        return base, None
    word = m.group(1)
    kind = "set" if word == "SET" else "inquire" if word.startswith("INQUIR") else "respond"
    return base[: m.start()], kind


def _area(code: int) -> str:
    for lo, hi, area in AREAS:
        if lo <= code <= hi:
            return area
    raise ValueError(f"no area for 0x{code:04X}: add a range to AREAS")


def _zh(e: SpecEntry, kind: str) -> str:
    desc = ""
    cands = (e.body_desc, e.app_desc) if e.code in PREFER_BODY_ZH else (e.app_desc, e.body_desc)
    for cand in cands:
        cand = cand.strip("/ -》").strip()
        if cand and _CJK.search(cand):
            desc = cand
            break
    label = e.group or e.section
    if (not desc or desc in _GENERIC_ZH) and label and label not in desc:
        return f"{label}：{desc or _KIND_ZH[kind]}"
    return desc or label or _KIND_ZH[kind]


def build(spec_text: str) -> list[dict]:
    spec = parse_spec(spec_text)
    rows: dict[int, dict] = {}
    used: set[str] = set()
    spec_names: dict[str, list[int]] = {}
    for e in spec.values():
        if e.spec_name:
            spec_names.setdefault(e.spec_name.upper(), []).append(e.code)

    for code in sorted(spec):
        e = spec[code]
        if code in SECTION_OVERRIDES:
            e.group = SECTION_OVERRIDES[code]
        name = NAME_OVERRIDES.get(code)
        if name is None:
            if not (e.spec_name and _UPPER_SNAKE.match(e.spec_name)):
                raise ValueError(f"0x{code:04X}: the spec gives no usable name; add one to NAME_OVERRIDES")
            name = e.spec_name if e.spec_name not in used else f"{e.spec_name}_{code:04X}"
        used.add(name)
        rows[code] = {"code": code, "name": name, "entry": e, "source": "spec"}
    for extra in EXTRA:
        rows[extra["code"]] = {**extra, "entry": None, "source": "notes"}

    by_name = {r["name"]: c for c, r in rows.items()}

    # Kind: the override, the name's suffix, or a switch word heading a NAME_INQUIRE at +1.
    for code, r in rows.items():
        if "kind" in r and r["source"] == "notes":
            continue
        stem, kind = _stem(r["name"])
        nxt = rows.get(code + 1)
        if kind is None and nxt is not None:
            nstem, nkind = _stem(nxt["name"])
            if nkind == "inquire" and nstem.startswith(stem.rsplit("_", 1)[0]) and r["name"].startswith(nstem):
                kind = "set"
        r["kind"] = KIND_OVERRIDES.get(code, kind or "action")

    def respond_for(code: int, stem: str, span: int = 3) -> int | None:
        for c in range(code + 1, code + span + 1):
            other = rows.get(c)
            if other and other["kind"] == "respond" and _stem(other["name"])[0] == stem:
                return c
        return None

    for code, r in rows.items():
        kind = r["kind"]
        r.setdefault("direction", DIRECTION_OVERRIDES.get(
            code, "to_pendant" if kind in ("respond", "push") else "to_controller"))
        e: SpecEntry | None = r["entry"]
        stem = _stem(r["name"])[0]
        reply = respond = None
        if code in REPLY_OVERRIDES:
            reply = REPLY_OVERRIDES[code]
        elif kind == "inquire":
            nxt = rows.get(code + 1)
            if nxt is not None and nxt["kind"] == "respond":
                reply = code + 1
            else:
                reply = (e.spec_reply if e else None) or respond_for(code, stem)
        elif kind == "action":
            reply = (e.spec_reply if e else None) or respond_for(code, r["name"], 2)
        if kind == "set":
            respond = RESPOND_OVERRIDES.get(code) or reply or respond_for(code, stem)
            nxt, nxt2 = rows.get(code + 1), rows.get(code + 2)
            if respond is None and nxt is not None and nxt["kind"] == "inquire":
                # SET, INQUIRE, RESPOND in a row whose names differ (IO_CONTROL_RESETPOS_SET...).
                respond = respond_for(code + 1, _stem(nxt["name"])[0])
                if respond is None and nxt2 is not None and nxt2["kind"] == "respond":
                    respond = code + 2
            if respond is None and e is not None:
                respond = e.spec_reply
        r["reply"], r["respond"] = reply, respond
        r["reply_more"] = REPLY_MORE.get(code, ())

    out = []
    for code in sorted(rows):
        r = rows[code]
        e = r["entry"]
        aliases: list[str] = []
        if e is not None and e.spec_name and e.spec_name != r["name"] and len(spec_names[e.spec_name.upper()]) == 1:
            aliases.append(e.spec_name)
        aliases += [a for a in ALIASES.get(code, ()) if a not in aliases]
        stem, skind = _stem(r["name"])
        en = EN.get(code)
        if en is None and skind and stem in STEM_EN:
            en = f"{_KIND_EN[skind]} {STEM_EN[stem]}"
        if en is None:
            raise ValueError(f"0x{code:04X} {r['name']}: no English text; add it to EN or STEM_EN")
        row = {
            "code": f"0x{code:04X}",
            "name": r["name"],
            "area": _area(code),
            "kind": r["kind"],
            "direction": r["direction"],
        }
        if r["reply"] is not None:
            row["reply"] = f"0x{r['reply']:04X}"
        if r["reply_more"]:
            row["reply_more"] = [f"0x{c:04X}" for c in r["reply_more"]]
        if r["respond"] is not None:
            row["respond"] = f"0x{r['respond']:04X}"
        if aliases:
            row["aliases"] = aliases
        row["zh"] = r["zh"] if e is None else _zh(e, r["kind"])
        row["en"] = en
        section = SECTION_OVERRIDES.get(code) or (e.group or e.section if e is not None else "")
        if section:
            row["section"] = section
        if r["source"] != "spec":
            row["source"] = r["source"]
        out.append(row)
    _check(out)
    return out


def _check(rows: list[dict]) -> None:
    names: dict[str, str] = {}
    for row in rows:
        for n in (row["name"], *row.get("aliases", ())):
            key = n.upper()
            if key in names and names[key] != row["code"]:
                raise ValueError(f"name {n} used by {names[key]} and {row['code']}")
            names[key] = row["code"]
    codes = {row["code"] for row in rows}
    for row in rows:
        for field_ in ("reply", "respond"):
            if field_ in row and row[field_] not in codes:
                raise ValueError(f"{row['code']} {field_} {row[field_]} is not in the catalog")


def render(rows: list[dict]) -> str:
    """One object per line: diffs stay readable and reviewers can grep."""
    return "[\n" + ",\n".join(json.dumps(r, ensure_ascii=False) for r in rows) + "\n]\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec", nargs="?", help=f"the protocol specification (text); default ${SPEC_ENV}")
    ap.add_argument("--spec", dest="spec_opt", metavar="SPEC", help="the same, as an option")
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    ap.add_argument("--check", action="store_true", help="only compare with the committed JSON")
    ap.add_argument("--oddities", action="store_true", help="list what the spec says twice or only once")
    args = ap.parse_args(argv)
    given = args.spec_opt or args.spec or os.environ.get(SPEC_ENV)
    if not given:
        print(f"build_catalog: no spec given: pass its path (--spec PATH) or set {SPEC_ENV}", file=sys.stderr)
        return 2
    spec = Path(given).expanduser()
    if not spec.is_file():
        print(f"build_catalog: spec not found: {spec}", file=sys.stderr)
        return 2
    if args.oddities:
        entries = parse_spec(spec.read_text(encoding="utf-8"))
        body_only = [f"0x{c:04X}" for c, e in sorted(entries.items()) if not e.in_appendix]
        app_only = [f"0x{c:04X}" for c, e in sorted(entries.items()) if not e.in_body]
        print(f"{len(entries)} words; body only ({len(body_only)}): {' '.join(body_only)}")
        print(f"appendix only ({len(app_only)}): {' '.join(app_only)}")
        for c, e in sorted(entries.items()):
            notes = e.oddities + ([] if e.spec_name else ["no name in the spec"])
            if notes:
                print(f"0x{c:04X} {e.spec_name or '-'}: {'; '.join(notes)}")
        return 0
    text = render(build(spec.read_text(encoding="utf-8")))
    out = Path(args.out)
    if args.check:
        same = out.is_file() and out.read_text(encoding="utf-8") == text
        print("catalog.json is up to date" if same else f"{out} differs from the spec build", file=sys.stderr)
        return 0 if same else 1
    out.write_text(text, encoding="utf-8")
    print(f"wrote {out} ({text.count(chr(10)) - 2} commands)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Which protocol generation a controller speaks, settled before any other word goes out.

Controllers shipped today speak RTL-24.03, which renumbered the protocol: many of our RTL-22.07
words exist there with other meanings (our servo query 0x2002 is their "set robot type and servo
mapping"). So a new connection first asks with words that mean nothing harmful in either
generation, and only a controller that answers as RTL-22.07 gets anything else.

The order (docs/generation.md says why):

1. ``VERSIONNUM_INQUIRE`` (22.07 0x3402) ``{"version": ""}``. Every 22.07 controller knows it; a
   24.03 controller does not (it answers an unknown word with the 0x1110 push "指令[0x3402]不存在").
   ``VERSIONNUM_RESPOND`` (0x3403) -> RTL-22.07, unless its ``rtlVersion`` clearly names a later
   generation ("24.03.16").
2. On a 0x1110 rejection, or after ``step`` seconds without any answer, ask the 24.03 version word
   ``SYSTEM_VERSION_INQUIRE`` (0x1010) ``{"version": ""}``, which our catalog does not have. Its
   answer ``SYSTEM_VERSION_RESPOND`` (0x1011) names the version -> RTL-24.03 (or another generation).
3. Rejected and no version named within ``step`` -> an unrecognised controller. Nothing at all until
   the caller's deadline -> no verdict (``NONE``): the caller treats it as a port that does not answer.

:class:`Probe` is that logic without I/O (the client sends what it returns and feeds it every
inbound frame); the few 24.03 words it needs are data in :data:`RTL2403`, the one place for them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from .catalog import CATALOG, Catalog, Command
from .frames import ProtocolError

GEN_2207 = "22.07"  # the generation this package speaks (protocol/catalog.json)
GEN_2403 = "24.03"
GEN_OTHER = "other"  # answers, but not as RTL-22.07, and not recognisably as RTL-24.03
GEN_NONE = "none"  # no answer to either version word

#: The RTL-24.03 words the probe and the simulator's 24.03 mode need (docs/generation.md). Not part of CATALOG: that is RTL-22.07, where these numbers mean nothing.
RTL2403 = Catalog(
    [
        Command(0x1010, "SYSTEM_VERSION_INQUIRE", "system", "上位机查询当前系统版本号", "Query the system version (RTL-24.03)",
                "to_controller", "inquire", reply=0x1011, source="rtl2403"),
        Command(0x1011, "SYSTEM_VERSION_RESPOND", "system", "控制器回复当前系统版本号",
                "System version: rtlVersion, version, ... (RTL-24.03)", "to_pendant", "respond", source="rtl2403"),
        Command(0x1110, "ERROR_PUSH", "system", "报错信息提示 (error)",
                "Error push {code, data, kind, param, robot}; code 28680 = no such command (RTL-24.03)",
                "to_pendant", "push", source="rtl2403"),
        Command(0x1200, "HEARTBEAT_RECV", "link", "收到心跳", "Heartbeat (RTL-24.03)", "to_controller", "inquire",
                reply=0x1201, source="rtl2403"),
        Command(0x1201, "HEARTBEAT_SEND", "link", "回应心跳", "Heartbeat answer (RTL-24.03)", "to_pendant", "respond",
                source="rtl2403"),
    ]
)
#: 0x1110 ``code`` for "指令[0x....]不存在" (no such command).
NO_SUCH_COMMAND = 28680

VERSION_2207 = CATALOG.code("VERSIONNUM_INQUIRE")
VERSION_2207_REPLY = CATALOG.code("VERSIONNUM_RESPOND")
VERSION_2403 = RTL2403.code("SYSTEM_VERSION_INQUIRE")
VERSION_2403_REPLY = RTL2403.code("SYSTEM_VERSION_RESPOND")
ERROR_2403 = RTL2403.code("ERROR_PUSH")
#: Every word a probe may send, in the order it may send them.
PROBE_WORDS = (VERSION_2207, VERSION_2403)
#: Both version words take the same request: an empty string is documented for both.
PROBE_PAYLOAD = {"version": ""}

_RTL = re.compile(r"^\s*(?:rtl[-_ ]?)?v?(\d{2})\.(\d{2})", re.IGNORECASE)
_RTL_IN_TEXT = re.compile(r"rtl[-_ ]?(\d{2})\.(\d{2})", re.IGNORECASE)
_WORD_IN_TEXT = re.compile(r"0x([0-9a-fA-F]{4})")


def named_generation(rtl_version: Any = "", version: Any = "") -> str | None:
    """"YY.MM" named by a version text ("24.03.16", "RTL-22.07.05", "rtl-24.03-6.0.9"), or None.

    ``rtlVersion`` counts when it starts with YY.MM; ``version`` only with an explicit "RTL-" (it is
    usually a build string such as "v1.0-rc1-67-gf34dae7").
    """
    m = _RTL.match(rtl_version) if isinstance(rtl_version, str) else None
    if m is None and isinstance(version, str):
        m = _RTL_IN_TEXT.search(version)
    return f"{m.group(1)}.{m.group(2)}" if m else None


@dataclass(frozen=True)
class Verdict:
    """What the probe learnt. ``ok``: the controller speaks RTL-22.07 and may be sent anything."""

    generation: str  # GEN_2207, GEN_2403, GEN_OTHER or GEN_NONE
    #: "version" (answered a version word), "rejected" (said it does not know 0x3402 and named no
    #: version), "no-version" (sent frames, answered no version word), "silent", "skipped" (not probed)
    reason: str
    version: str = ""  # the controller's "version" text
    rtl_version: str = ""  # its "rtlVersion"
    named: str | None = None  # the YY.MM its version names, if any
    word: int | None = None  # the reply word that settled it
    frames: int = 0  # frames seen during the probe
    rejected: tuple[int, ...] = field(default=())  # words it answered with "no such command"

    @property
    def ok(self) -> bool:
        return self.generation == GEN_2207

    @property
    def answered(self) -> bool:
        """The controller said something during the probe (a skipped probe proves nothing)."""
        return self.frames > 0

    @property
    def version_text(self) -> str:
        rtl, v = self.rtl_version, self.version
        if rtl and v and rtl not in v:
            return f"{rtl} ({v})"
        return rtl or v or "?"

    def describe(self) -> str:
        """One English sentence for an operator (the pendant UI has its own translations)."""
        tail = "this pendant speaks RTL-22.07; nothing but the version queries was sent"
        if self.generation == GEN_2207:
            return f"RTL-22.07 controller, version {self.version_text}"
        if self.generation == GEN_2403:
            return f"RTL-24.03 controller, version {self.version_text}; {tail}"
        if self.generation == GEN_NONE:
            return "no answer to the version queries (0x3402, 0x1010)"
        if self.reason == "version":
            return f"controller of another protocol generation ({self.named or '?'}), version {self.version_text}; {tail}"
        if self.reason == "rejected":
            return (
                "unrecognised controller: it rejected the RTL-22.07 version query 0x3402 as an unknown command "
                f"and named no version; {tail}"
            )
        return f"unrecognised controller: it sent {self.frames} frame(s) but answered no version query; {tail}"


class GenerationMismatch(ProtocolError):
    """The controller does not speak RTL-22.07: nothing but the probe was sent. ``.verdict`` says what it is."""

    def __init__(self, verdict: Verdict, message: str | None = None):
        super().__init__(message or verdict.describe())
        self.verdict = verdict


def verdict_from_2207_version(payload: Any, frames: int = 1) -> Verdict:
    """A 0x3403 answer: RTL-22.07, unless its version clearly names a later generation."""
    p = payload if isinstance(payload, dict) else {}
    version = str(p.get("version", "") if p else (payload if isinstance(payload, str) else ""))
    rtl = str(p.get("rtlVersion", "") or "")
    named = named_generation(rtl, version)
    gen = GEN_2207
    if named is not None and int(named[:2]) >= 23:  # older numbering (21.xx) still answers as 22.07 does
        gen = GEN_2403 if named.startswith("24.") else GEN_OTHER
    return Verdict(gen, "version", version, rtl, named, VERSION_2207_REPLY, frames)


def verdict_from_2403_version(payload: Any, frames: int = 1, rejected: tuple[int, ...] = ()) -> Verdict:
    """A 0x1011 answer: RTL-24.03 numbering; another generation if its rtlVersion says so."""
    p = payload if isinstance(payload, dict) else {}
    version = str(p.get("version", "") or "")
    rtl = str(p.get("rtlVersion", "") or "")
    named = named_generation(rtl, version)
    gen = GEN_2403 if named is None or named.startswith("24.") else GEN_OTHER
    return Verdict(gen, "version", version, rtl, named, VERSION_2403_REPLY, frames, rejected)


def rejected_word(payload: Any) -> int | None:
    """The word a 0x1110 "no such command" push rejects (``param[0]``, else "指令[0x3402]" in ``data``)."""
    if not isinstance(payload, dict) or payload.get("code") not in (NO_SUCH_COMMAND, str(NO_SUCH_COMMAND)):
        return None
    param = payload.get("param")
    if isinstance(param, list) and param and isinstance(param[0], int) and not isinstance(param[0], bool):
        return param[0]
    m = _WORD_IN_TEXT.search(str(payload.get("data", "")))
    return int(m.group(1), 16) if m else None


class Probe:
    """The detection without I/O. ``start()`` -> words to send; ``feed(code, payload, now)`` for every
    inbound frame and ``tick(now)`` at ``wake`` -> more words to send; ``verdict`` once settled;
    ``finish()`` at the caller's deadline. Words are ``(code, payload)`` pairs."""

    def __init__(self, step: float = 1.0):
        self.step = step
        self.verdict: Verdict | None = None
        self.frames = 0
        self.rejected: list[int] = []
        self.sent: list[int] = []
        self._asked_2403_at: float | None = None
        self._started = 0.0

    def start(self, now: float) -> list[tuple[int, dict]]:
        self._started = now
        return self._send(VERSION_2207)

    @property
    def wake(self) -> float | None:
        """When ``tick`` has something to do (None: only a frame or the deadline can move it on)."""
        if self.verdict is not None:
            return None
        if self._asked_2403_at is None:
            return self._started + self.step
        if self.rejected:
            return self._asked_2403_at + self.step
        return None

    def _send(self, code: int) -> list[tuple[int, dict]]:
        self.sent.append(code)
        return [(code, dict(PROBE_PAYLOAD))]

    def _ask_2403(self, now: float) -> list[tuple[int, dict]]:
        if self._asked_2403_at is not None:
            return []
        self._asked_2403_at = now
        return self._send(VERSION_2403)

    def feed(self, code: int, payload: Any, now: float) -> list[tuple[int, dict]]:
        if self.verdict is not None:
            return []
        self.frames += 1
        if code == VERSION_2207_REPLY:
            if VERSION_2207 in self.rejected:  # contradicts itself: not a controller we can trust
                self.verdict = Verdict(GEN_OTHER, "rejected", frames=self.frames, rejected=tuple(self.rejected))
            else:
                self.verdict = verdict_from_2207_version(payload, self.frames)
            return []
        if code == VERSION_2403_REPLY and VERSION_2403 in self.sent:
            self.verdict = verdict_from_2403_version(payload, self.frames, tuple(self.rejected))
            return []
        if code == ERROR_2403:
            word = rejected_word(payload)
            if word is not None:
                self.rejected.append(word)
                if word == VERSION_2403:  # it knows neither version word
                    self.verdict = Verdict(GEN_OTHER, "rejected", frames=self.frames, rejected=tuple(self.rejected))
                    return []
                return self._ask_2403(now)
        return []

    def tick(self, now: float) -> list[tuple[int, dict]]:
        if self.verdict is not None:
            return []
        if self._asked_2403_at is None and now >= self._started + self.step:
            return self._ask_2403(now)
        if self.rejected and self._asked_2403_at is not None and now >= self._asked_2403_at + self.step:
            self.verdict = Verdict(GEN_OTHER, "rejected", frames=self.frames, rejected=tuple(self.rejected))
        return []

    def finish(self) -> Verdict:
        """The verdict at the caller's deadline."""
        if self.verdict is None:
            if self.rejected:
                self.verdict = Verdict(GEN_OTHER, "rejected", frames=self.frames, rejected=tuple(self.rejected))
            elif self.frames:
                self.verdict = Verdict(GEN_OTHER, "no-version", frames=self.frames)
            else:
                self.verdict = Verdict(GEN_NONE, "silent")
        return self.verdict


SKIPPED = Verdict(GEN_2207, "skipped")

"""The IO domain: boards (0x2F22/0x2F23), the four kinds' values (0x3601..0x360B) and names
(0x2F47..0x2F52), the IO function settings, and the operator's writes.

Values are polled (kind "io": DIN, DOUT, AIN, AOUT, one chained poll of four questions) only
while a page wants them (the IO page, >= 5 Hz); hidden, nothing is asked. Pushes of the arrays
(a controller sends them after a write) are read the same way.

Writes: ``set_dout`` / ``set_aout`` send the SET and record what was asked for
(``io_writes[(kind, port)]``). The next read decides: the wanted value -> confirmed (dropped);
a read that started after the write still showing something else -> ``not taken`` (kept, with
what the controller holds, until the next write of that port). ``-1`` from the controller means
"no such port": ``None`` in :meth:`IoDomain.value`, never "off".

Which IO a job line or an alarm refers to (one place for the Status, Programs and Program editor
pages): :func:`instruction_port` (the port of an IO instruction; a WAIT is the one instruction the
runner blocks on), :func:`alarm_ports` (ports an alarm text names), :meth:`IoDomain.job_wait` (the
running job's WAIT that is not satisfied yet) and the texts :meth:`IoDomain.wait_text`,
:meth:`IoDomain.port_note`, :meth:`IoDomain.line_note`. The "io_wait" poll (wanted by those pages)
costs nothing on the wire unless a job with a WAIT line runs: then 0x3503 (the line running now)
and, while that line is a WAIT, the DIN array; the "io_alarm" poll (the Status page) reads a kind
only while a current alarm names one of its ports.
The job's listing comes from the Program editor when it has the job open, else it is read once
per run over the file port.
"""

from __future__ import annotations

import asyncio
import re
import time
from dataclasses import dataclass, field
from typing import Annotated, Any

from pydantic import ValidationError

from protocol.filetransfer import download
from protocol.jobedit import job_instructions
from protocol.jobfiles import job_path
from protocol.models.base import Check, Flag01, Int, OneOf, Payload, PayloadError, Str
from protocol.models.io import (
    ANALOG_MAX,
    ANALOG_MIN,
    IO_KINDS,
    IO_MESSAGE_MAX,
    IO_NAME_MAX,
    AoutSet,
    DoutSet,
    IoNames,
    IoReset,
    IoSafeCheck,
    IoStatusOutputs,
    IoTriggerMessages,
    IoType,
    Port,
)
from protocol.models.jobs import split_job_name

from ..glyphs import g
from ..i18n import STRINGS as _I18N, stale_mark, t
from .base import C, Domain, Poll, first, num

#: kind -> (INQUIRE, RESPOND, payload key)
VALUE_WORDS = {
    "din": ("GPIO_DIN_INQUIRE", "GPIO_DIN_RESPOND", "status"),
    "dout": ("GPIO_DOUT_INQUIRE", "GPIO_DOUT_RESPOND", "status"),
    "ain": ("ANALOG_IN_INQUIRE", "ANALOG_IN_RESPOND", "value"),
    "aout": ("ANALOG_OUT_INQUIRE", "ANALOG_OUT_RESPOND", "value"),
}
#: kind -> (SET, INQUIRE, RESPOND) of the port names
NAME_WORDS = {kind: tuple(f"{kind.upper()}_ANNOTATION_NAME_{w}" for w in ("SET", "INQUIRE", "RESPOND")) for kind in IO_KINDS}
DIGITAL = ("din", "dout")
OUTPUTS = ("dout", "aout")
#: A read must start this long after a write to judge it (the SET is sent by the core's sender task).
JUDGE_AFTER = 0.05
#: The "io_wait" poll's period while a page showing job waits is shown (s): a wait is shown, and
#: gone once its input came, within this plus one answer.
WAIT_PERIOD = 0.25
#: After a failed read of the running job's listing, try again only this much later (s).
LISTING_RETRY = 5.0
KIND_LABEL = {"din": "DIN", "dout": "DOUT", "ain": "AIN", "aout": "AOUT"}

#: IO function settings: id -> (SET, INQUIRE, RESPOND, model, inquire payload needs robot/type)
SETTINGS = {
    "status_outputs": ("IO_CONTROL_OUTPUT_SET", "IO_CONTROL_OUTPUT_INQUIRE", "IO_CONTROL_OUTPUT_RESPOND", IoStatusOutputs),
    "reset": ("IO_CONTROL_IORESET_SET", "IO_CONTROL_IORESET_INQUIRE", "IO_CONTROL_IORESET_RESPOND", IoReset),
    "safety": ("IO_SAFE_CHECK_SET", "IO_SAFE_CHECK_INQUIRE", "IO_SAFE_CHECK_RESPOND", IoSafeCheck),
    "din_messages": ("IN_TRIGGER_MSG_SET", "DIN_TRIGGER_MSG_INQUIRE", "DIN_TRIGGER_MSG_RESPOND", IoTriggerMessages),
    "dout_messages": ("DOUT_TRIGGER_MSG_SET", "DOUT_TRIGGER_MSG_INQUIRE", "DOUT_TRIGGER_MSG_RESPOND", IoTriggerMessages),
}


class IoNameEdit(Payload):
    """What the name form edits: one port's name (the SET carries the whole table)."""

    port: Port
    name: Annotated[Str, Check(lambda s: len(s) <= IO_NAME_MAX, f"names are at most {IO_NAME_MAX} characters")] = ""


class IoPortReset(Payload):
    """What the reset form edits: one DOUT's entry of one IO reset table (0x2F0D)."""

    type: Annotated[Int, OneOf(1, 2, 3)] = 1
    enable: Flag01 = 0
    value: Flag01 = 0


class IoPortMessage(Payload):
    """What the message form edits: one port's entry of the IO-triggered messages (0x2F41/0x2F44)."""

    enable: Flag01 = 0
    value: Flag01 = 1
    msg: Annotated[Str, Check(lambda s: len(s) <= IO_MESSAGE_MAX, f"messages are at most {IO_MESSAGE_MAX} characters")] = ""


@dataclass
class IoWrite:
    want: float  # 0/1 for a DOUT, volts for an AOUT
    sent_at: float  # time.monotonic()
    taken: bool | None = None  # None: not read back yet; False: the controller kept ``got``
    got: float | None = None


@dataclass(frozen=True)
class PortRef:
    """One port a job line or an alarm refers to."""

    kind: str  # "din" "dout" "ain" "aout"
    port: int
    wait: bool = False  # a WAIT: the job stops on this line until the input is ``want``
    want: float | None = None  # the level a WAIT waits for (None: given by a variable)
    timeout: float = 0.0  # a WAIT's T= in seconds (0: waits for ever)


#: instruction name -> the kind of port it uses
_INSTRUCTION_KIND = {"WAIT": "din", "DIN": "din", "DOUT": "dout", "PULSEOUT": "dout", "AIN": "ain", "AOUT": "aout"}


def instruction_port(ins: Any) -> PortRef | None:
    """The port an IO instruction uses (None: not an IO line, commented out, or the port is a
    variable). A WAIT is the one instruction the runner blocks on (simulator/runner.py)."""
    name = getattr(ins, "name", "")
    kind = _INSTRUCTION_KIND.get(name)
    port = getattr(ins, "port", None)
    if kind is None or getattr(ins, "logout", False) or not isinstance(port, int) or isinstance(port, bool) or port < 1:
        return None
    if name != "WAIT":
        return PortRef(kind, port)
    v = ins.value
    want = 1.0 if v is None else (float(v >= 0.5) if isinstance(v, (int, float)) and not isinstance(v, bool) else None)
    timeout = ins.time if isinstance(ins.time, (int, float)) and ins.time > 0 else 0.0
    return PortRef("din", port, wait=True, want=want, timeout=float(timeout))


#: "DIN 5", "DOUT port 17", "IN#(5)", "数字输入5": the ways controller texts name a port
_PORT_WORDS = (
    (re.compile(r"\b(DIN|DOUT|AIN|AOUT)\s*(?:port\s*)?(\d+)", re.I), {"din": "din", "dout": "dout", "ain": "ain", "aout": "aout"}),
    (re.compile(r"\b(IN|OT|AI|AO)#\((\d+)\)", re.I), {"in": "din", "ot": "dout", "ai": "ain", "ao": "aout"}),
    (re.compile(r"(数字输入|数字输出|模拟输入|模拟输出)\s*(?:端口)?\s*(\d+)"), {"数字输入": "din", "数字输出": "dout", "模拟输入": "ain", "模拟输出": "aout"}),
)


def alarm_ports(text: str) -> list[PortRef]:
    """The ports a controller message names, in order, each once ("IO quick stop: DIN 3 = 1...")."""
    found: list[tuple[int, PortRef]] = []
    for pattern, kinds in _PORT_WORDS:
        for m in pattern.finditer(text or ""):
            found.append((m.start(), PortRef(kinds[m.group(1).lower()], int(m.group(2)))))
    out: list[PortRef] = []
    for _at, ref in sorted(found, key=lambda x: x[0]):
        if ref not in out:
            out.append(ref)
    return out


@dataclass(frozen=True)
class JobWait:
    """The running job stands on a WAIT whose input is not at its level yet (as last read)."""

    job: str
    robot: int
    line: int
    ref: PortRef
    since: float  # time.monotonic() when the pendant first saw it waiting there
    checked: float  # time.monotonic() of the read that found it still waiting


@dataclass
class IoState:
    io_boards: IoType | None = None  # 0x2F23; None until read
    io_values: dict[str, list[float]] = field(default_factory=dict)  # kind -> wire list (-1 = no port)
    io_names: dict[str, list[str]] = field(default_factory=dict)  # kind -> names ("" = unnamed)
    io_read_at: dict[str, float] = field(default_factory=dict)  # kind -> monotonic time of the last read
    io_writes: dict[tuple[str, int], IoWrite] = field(default_factory=dict)
    io_settings: dict[str, dict] = field(default_factory=dict)  # settings key -> the controller's payload
    io_error: str = ""  # the last refused write or failed read, in words
    io_wait: JobWait | None = None  # the running job's unsatisfied WAIT ("io_wait" poll)


class IoDomain(Domain):
    NAME = "io"
    STATE = IoState
    # 0.15 s, not 0.2: a change the controller does not push is painted within 200 ms (period +
    # answer + the app's <= 50 ms paint coalescing; bench/bench_io.py). Hidden: not polled at all.
    # "io_wait": the running job's wait (Status, Programs, Program editor); "io_alarm": the ports the
    # current alarms name (Status page). Both cost nothing on the wire while there is nothing to show.
    POLLS = {"io": Poll(fast=0.15, background=None), "io_wait": Poll(fast=WAIT_PERIOD, background=None),
             "io_alarm": Poll(fast=WAIT_PERIOD, background=None)}

    def __init__(self, core) -> None:
        super().__init__(core)
        # the running job's instructions: ((robot, STEM), [Instruction] | None, read at)
        self._listing: tuple[tuple[int, str], list | None, float] | None = None
        self._wait_scan: tuple[Any, bool] = (None, False)  # (listing, has a WAIT line)
        self._unsub = core.subscribe(self._core_changed)

    def handlers(self):
        out = {C("IO_TYPE_RESPOND"): self._on_boards}
        for kind, (_q, resp, key) in VALUE_WORDS.items():
            out[C(resp)] = lambda p, code, raw, kind=kind, key=key: self._on_values(kind, key, p)
        for kind, (_s, _q, resp) in NAME_WORDS.items():
            out[C(resp)] = lambda p, code, raw, kind=kind: self._on_names(kind, p)
        out[C("INSTRUCTION_COMPLETION")] = self._on_line_done
        return out

    def _on_line_done(self, p: Any, code: int, raw: Any) -> None:
        # The WAIT's line finished (the input came, or its T= ran out): not waiting any more.
        w = self.state.io_wait
        if w is not None and isinstance(p, dict) and num(first(p, "num", "line")) == w.line:
            self.set("io_wait", None)

    def _core_changed(self, changed: set[str]) -> None:
        if changed & {"run_status", "job", "conn"} and not self._job_runs():
            self._listing = None  # the next run is read afresh (the job may be edited meanwhile)

    def _job_runs(self) -> bool:
        s = self.core.state
        return s.run_status == 2 and s.connected

    # ---------------------------------------------------------------- inbound
    def _on_boards(self, p: Any, code: int, raw: Any) -> None:
        if not isinstance(p, dict):
            return
        try:
            boards = IoType.inbound(p)
        except (PayloadError, ValidationError, ValueError, TypeError):
            return
        self.set("io_boards", boards)

    def _on_values(self, kind: str, key: str, p: Any) -> None:
        values = p.get(key) if isinstance(p, dict) else None
        if not isinstance(values, list):
            return
        out = [-1.0 if (v := num(x, float)) is None else v for x in values]
        if kind in DIGITAL:
            out = [-1.0 if v < 0 else (1.0 if v >= 0.5 else 0.0) for v in out]
        self.set_values(kind, out)

    def set_values(self, kind: str, values: list[float]) -> None:
        self.state.io_read_at[kind] = time.monotonic()
        self.touch("io_read_at")
        self.set_value_list(kind, values)
        for (k, port), w in list(self.state.io_writes.items()):
            if k == kind and self.value(kind, port) == w.want:
                del self.state.io_writes[(k, port)]  # confirmed by the read (or, not taken, set since)
                self.touch("io_writes")

    def set_value_list(self, kind: str, values: list[float]) -> None:
        if self.state.io_values.get(kind) != values:
            self.state.io_values[kind] = values
            self.touch("io_values")

    def _on_names(self, kind: str, p: Any) -> None:
        names = p.get("name") if isinstance(p, dict) else None
        if not isinstance(names, list):
            return
        names = [x if isinstance(x, str) else "" for x in names]
        if self.state.io_names.get(kind) != names:
            self.state.io_names[kind] = names
            self.touch("io_names")

    # ---------------------------------------------------------------- what the core calls
    async def sync(self) -> None:
        await asyncio.gather(self.ask("IO_TYPE_INQUIRE"), *(self.ask(w[1]) for w in NAME_WORDS.values()))

    async def poll(self, kind: str) -> None:
        if kind == "io_wait":
            await self._poll_wait()
            return
        if kind == "io_alarm":
            await self._read_kinds({r.kind for a in self.core.state.alarms for r in alarm_ports(a.text)})
            return
        started = time.monotonic()
        await asyncio.gather(*(self.ask(q) for q, _r, _k in VALUE_WORDS.values()))
        self._judge(started)

    def _judge(self, read_started: float) -> None:
        """Writes sent before this read started and still not showing: not taken."""
        for (kind, port), w in self.state.io_writes.items():
            if w.taken is None and w.sent_at < read_started - JUDGE_AFTER and kind in self.state.io_values:
                got = self.value(kind, port)
                if got != w.want:
                    w.taken, w.got = False, got
                    self.touch("io_writes")
        self.flush()

    async def _poll_wait(self) -> None:
        """Which line runs now and, while it is a WAIT, its input's values."""
        kinds: set[str] = set()
        wait: JobWait | None = None
        known = str(self.core.state.job or "")  # unknown until a line finished (0x3501) or 0x3503 answered
        lines = await self._listing_of(self.robot, known) if self._job_runs() and known else None
        # a job with no WAIT line never waits, and one not read cannot be named: nothing to ask
        if self._job_runs() and (not known or lines is not None and self._has_wait(lines)):
            reply = await self.ask("INSTRUCTION_SHOW_INQUIRE", {}, timeout=1.0)
            line = num(first(reply, "num", "line")) if isinstance(reply, dict) else None
            job = str(first(reply, "jobname", "jobName", default="") or known) if isinstance(reply, dict) else ""
            robot = num(reply.get("robot"), default=self.robot) if isinstance(reply, dict) else self.robot
            if (robot, split_job_name(job)[0].upper()) != (self.robot, split_job_name(known)[0].upper()):
                lines = await self._listing_of(robot, job)
            ins = lines[line - 2] if lines and line and 2 <= line <= len(lines) + 1 else None
            ref = instruction_port(ins)
            if ref is not None and ref.wait:
                kinds.add(ref.kind)
                old = self.state.io_wait
                same = old is not None and (old.job, old.robot, old.line, old.ref) == (job, robot, line, ref)
                now = time.monotonic()
                wait = JobWait(job, robot, line, ref, old.since if same else now, now)
        await self._read_kinds(kinds)
        if wait is not None and not self._still_waiting(wait):
            wait = None
        self.set("io_wait", wait)
        self.flush()

    async def _read_kinds(self, kinds: set[str]) -> None:
        """Read these kinds' arrays, unless read within half a period (by the other watch, or the IO page)."""
        for kind in sorted(kinds):
            if time.monotonic() - self.state.io_read_at.get(kind, -1e9) > WAIT_PERIOD / 2:
                await self.ask(VALUE_WORDS[kind][0], timeout=1.0)
        self.flush()

    def _has_wait(self, lines: list) -> bool:
        if self._wait_scan[0] is not lines:  # scanned once per listing, not at every poll
            self._wait_scan = (lines, any((r := instruction_port(i)) is not None and r.wait for i in lines))
        return self._wait_scan[1]

    async def _listing_of(self, robot: int, job: str) -> list | None:
        """The instructions of ``job`` (NOP and END left out): the Program editor's when it has the
        job open, else the job file's, read once per run over the file port; None: not readable."""
        stem = split_job_name(job)[0]
        if not stem:
            return None
        ed = getattr(self.core, "editor", None)
        if ed is not None and ed.state.ed_lines and ed.state.ed_robot == robot and ed.stem.upper() == stem.upper():
            return ed.state.ed_lines
        key = (robot, stem.upper())
        cached = self._listing
        if cached is None or cached[0] != key or (cached[1] is None and time.monotonic() - cached[2] > LISTING_RETRY):
            try:
                data = await download(self.core.host, self.core.file_port, job_path(robot, stem + ".JBR"), timeout=3.0)
                lines = job_instructions(data)
            except Exception:  # a TransferError, a listing that does not parse: no wait shown, retried later
                lines = None
            self._listing = cached = (key, lines, time.monotonic())
        return cached[1]

    def _still_waiting(self, w: JobWait) -> bool:
        v = self.value(w.ref.kind, w.ref.port)
        if v is not None and w.ref.want is not None and (v >= 0.5) == (w.ref.want >= 0.5):
            return False  # the input is there: the runner goes on (its 0x3501 follows)
        return not (w.ref.timeout and time.monotonic() - w.since > w.ref.timeout)

    def link_lost(self) -> None:
        self.set("io_wait", None)
        # Nothing read on the old link counts as current: every value shows stale until re-read.
        self.state.io_read_at.clear()
        self.touch("io_read_at")

    # ---------------------------------------------------------------- reading
    def count(self, kind: str) -> int:
        """Ports of ``kind`` the controller reports (boards, else the array's real entries)."""
        b = self.state.io_boards
        if b is not None and b.portNum:
            return b.totals()[kind]
        return sum(1 for v in self.state.io_values.get(kind, ()) if v != -1)

    def value(self, kind: str, port: int) -> float | None:
        """The port's value (0/1, volts); None: no such port (-1) or never read."""
        vals = self.state.io_values.get(kind)
        if not vals or not 1 <= port <= len(vals):
            return None
        v = vals[port - 1]
        return None if v == -1 else v

    def name(self, kind: str, port: int) -> str:
        names = self.state.io_names.get(kind, [])
        return names[port - 1] if 1 <= port <= len(names) else ""

    def stale(self, kind: str) -> bool:
        """Not live: the link is down / not re-read, or this kind not read since the link came up."""
        return self.core.state.stale or kind not in self.state.io_read_at

    def board_of(self, kind: str, port: int) -> tuple[int, int] | None:
        b = self.state.io_boards
        return b.board_of(kind, port) if b is not None else None

    def port_problem(self, kind: str, port: int) -> str | None:
        """Why ``port`` cannot be used (words), None when it exists."""
        n = self.count(kind)
        if not 1 <= port <= n or self.value(kind, port) is None and kind in self.state.io_values:
            return t("io.why.no_port", kind=kind.upper(), port=port, n=n) if n else t("io.why.no_kind", kind=kind.upper())
        return None

    # ---------------------------------------------------------------- what IO a job line or an alarm refers to
    def job_wait(self) -> JobWait | None:
        """The running job's WAIT whose input is not at its level yet, or None."""
        w = self.state.io_wait
        s = self.core.state
        if w is None or not self._job_runs() or split_job_name(str(s.job))[0].upper() != split_job_name(w.job)[0].upper():
            return None
        return w if self._still_waiting(w) else None

    def linked_port(self) -> PortRef | None:
        """The port a page's IO link key opens: the one the job waits on, else the newest alarm's."""
        w = self.job_wait()
        if w is not None:
            return w.ref
        for a in reversed(self.core.state.alarms):
            for ref in alarm_ports(a.text):
                if self.port_problem(ref.kind, ref.port) is None:
                    return ref
        return None

    def port_label(self, kind: str, port: int) -> str:
        """``DIN 5 «gripper closed»`` (``DIN 5`` when unnamed)."""
        name = self.name(kind, port)
        if not name:
            return f"{KIND_LABEL[kind]} {port}"
        return t("io.ref.named", kind=KIND_LABEL[kind], port=port, name=name, open=g("quote.open"), close=g("quote.close"))

    def level_text(self, kind: str, v: float | None) -> str:
        if v is None:
            return t("io.ref.unknown")
        if kind in DIGITAL:
            return t("io.on") if v >= 0.5 else t("io.off")
        return f"{v:.2f} V"

    def wait_text(self, w: JobWait | None = None) -> str:
        """``waiting for DIN 5 «gripper closed» = ON (now OFF, 3.2 s)`` for the running job's wait."""
        w = w or self.job_wait()
        if w is None:
            return ""
        ref = w.ref
        now = stale_mark(self.level_text(ref.kind, self.value(ref.kind, ref.port)), self.stale(ref.kind))
        secs = f"{max(0.0, w.checked - w.since):.1f}"
        args = dict(port=self.port_label(ref.kind, ref.port), now=now, secs=secs, limit=f"{ref.timeout:g}")
        if ref.want is None:
            return t("io.wait.any.limit" if ref.timeout else "io.wait.any", **args)
        return t("io.wait.limit" if ref.timeout else "io.wait", want=self.level_text(ref.kind, ref.want), **args)

    def port_note(self, ref: PortRef) -> str:
        """``DIN 3 «light curtain» now ON`` for a port an alarm names (empty: no such port here)."""
        if self.port_problem(ref.kind, ref.port) is not None:
            return ""
        v = self.value(ref.kind, ref.port)
        now = stale_mark(self.level_text(ref.kind, v), self.stale(ref.kind)) if v is not None else ""
        return t("io.ref.now", port=self.port_label(ref.kind, ref.port), now=now) if now else self.port_label(ref.kind, ref.port)

    def alarm_note(self, text: str) -> str:
        """The notes of every port an alarm names, joined (empty: it names none)."""
        return "; ".join(n for n in (self.port_note(r) for r in alarm_ports(text)) if n)

    def line_note(self, job: str, robot: int, line: int, ins: Any, link: str = "") -> str:
        """What a job line's detail says about its IO: while ``job`` waits on an input, the live
        wait (on another line than ``line``: which one) and ``link``, the page's IO link hint; else
        the port the line uses with its name (empty: not an IO line, or its port has no name)."""
        w = self.job_wait()
        if w is not None and w.robot == robot and split_job_name(w.job)[0].upper() == split_job_name(job or "")[0].upper():
            where = "" if w.line == line else t("io.wait.at", line=w.line)
            return f"{where}{self.wait_text(w)}  {link}".rstrip()
        ref = instruction_port(ins)
        # an unnamed port adds nothing to the line ("OT#(5)" says DOUT 5 already)
        return self.port_label(ref.kind, ref.port) if ref is not None and self.name(ref.kind, ref.port) else ""

    # ---------------------------------------------------------------- intents
    def set_dout(self, port: int, on: bool) -> str | None:
        """Set DOUT ``port``; None when sent, else why not (nothing sent)."""
        why = self.port_problem("dout", port)
        if why:
            return why
        try:
            payload = DoutSet.strict({"port": port, "status": 1 if on else 0}).wire_dict()
        except PayloadError as exc:
            return str(exc)
        return self._write("dout", port, 1.0 if on else 0.0, "GPIO_DOUT_SET", payload)

    def set_aout(self, port: int, volts: Any) -> str | None:
        """Set AOUT ``port`` to ``volts`` (ANALOG_MIN..ANALOG_MAX V); None when sent, else why not."""
        why = self.port_problem("aout", port)
        if why:
            return why
        try:
            payload = AoutSet.strict({"port": port, "value": volts}).wire_dict()
        except PayloadError as exc:
            return f"AOUT {port}: {exc} ({ANALOG_MIN:g}..{ANALOG_MAX:g} V)"
        return self._write("aout", port, float(payload["value"]), "ANALOG_OUT_SET", payload)

    def _write(self, kind: str, port: int, want: float, word: str, payload: dict) -> str | None:
        if not self.queue(word, payload):
            return t("io.why.offline")
        self.state.io_writes[(kind, port)] = IoWrite(want, time.monotonic())
        self.touch("io_writes")
        self.flush()
        return None

    async def set_name(self, kind: str, port: int, text: str) -> tuple[bool, str]:
        """Rename one port (the SET carries the whole table); (taken, why) after the read-back."""
        try:
            IoNameEdit.strict({"port": port, "name": text})
        except PayloadError as exc:
            return False, str(exc)
        if not 1 <= port <= max(self.count(kind), 1):
            return False, t("io.why.no_port.short", kind=kind.upper(), port=port)
        set_word, inquire, _resp = NAME_WORDS[kind]
        try:
            payload = IoNames.strict(IoNames.with_name(self.state.io_names.get(kind, []), port, text).wire_dict()).wire_dict()
        except PayloadError as exc:
            return False, str(exc)
        if not self.queue(set_word, payload):
            return False, t("io.why.offline")
        await asyncio.sleep(JUDGE_AFTER)  # the sender task writes the SET before the INQUIRE goes out
        reply = await self.ask(inquire)
        if reply is None:
            return False, t("io.why.no_readback")
        taken = self.name(kind, port) == text
        return taken, "" if taken else t("io.why.kept", name=self.name(kind, port))

    async def read_setting(self, key: str, query: dict | None = None) -> dict | None:
        """INQUIRE one IO function setting; its payload (also in ``io_settings[key]``) or None."""
        _set, inquire, _resp, _model = SETTINGS[key]
        reply = await self.ask(inquire, query)
        if isinstance(reply, dict):
            self.state.io_settings[key] = reply
            self.touch("io_settings")
            self.flush()
            return reply
        return None

    async def write_setting(self, key: str, payload: dict, query: dict | None = None) -> dict | None:
        """SET one IO function setting, then read it back (the read-back, None when none came)."""
        set_word = SETTINGS[key][0]
        if not self.queue(set_word, payload):
            return None
        await asyncio.sleep(JUDGE_AFTER)
        return await self.read_setting(key, query)


STRINGS: dict[str, tuple[str, str]] = {
    # refusals the page shows as they are (already in the UI language)
    "io.why.no_port": ("{kind} {port} does not exist (this controller has {kind} 1..{n})", "{kind} {port} 不存在（此控制器有 {kind} 1..{n}）"),
    "io.why.no_port.short": ("{kind} {port} does not exist", "{kind} {port} 不存在"),
    "io.why.no_kind": ("this controller reports no {kind}", "此控制器未报告 {kind}"),
    "io.why.offline": ("not connected to the controller", "未连接控制器"),
    "io.why.no_readback": ("the controller did not answer the read-back", "控制器未应答回读"),
    "io.why.kept": ("the controller kept {name!r}", "控制器保持 {name!r}"),
    "io.on": ("ON", "开"),
    "io.off": ("OFF", "关"),
    "io.ref.named": ("{kind} {port} {open}{name}{close}", "{kind} {port}「{name}」"),
    "io.ref.unknown": ("not read yet", "未读取"),
    "io.ref.now": ("{port} now {now}", "{port} 当前 {now}"),
    "io.wait": ("waiting for {port} = {want} (now {now}, {secs} s)", "等待 {port} = {want}（当前 {now}，已等 {secs} 秒）"),
    "io.wait.limit": ("waiting for {port} = {want} (now {now}, {secs} of {limit} s)", "等待 {port} = {want}（当前 {now}，已等 {secs}/{limit} 秒）"),
    "io.wait.any": ("waiting for {port} (now {now}, {secs} s)", "等待 {port}（当前 {now}，已等 {secs} 秒）"),
    "io.wait.any.limit": ("waiting for {port} (now {now}, {secs} of {limit} s)", "等待 {port}（当前 {now}，已等 {secs}/{limit} 秒）"),
    "io.wait.at": ("line {line}: ", "第 {line} 行："),  # before a wait text: the space is the language's
    "io.link": ("{key}: IO page", "{key}：IO 页面"),
    "io.link.none": ("Nothing here names an IO port (no WAIT running, no alarm naming a port).",
                     "此处没有涉及 IO 端口的内容（无正在等待的 WAIT，无涉及端口的报警）。"),
    "io.act.show": ("Show the IO port (IO page)", "显示 IO 端口（IO 页面）"),
    "io.act.show.short": ("IO", "IO"),
}
for _k, _v in STRINGS.items():
    _I18N.setdefault(_k, _v)

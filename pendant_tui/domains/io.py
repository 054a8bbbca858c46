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
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError

from typing import Annotated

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

from .base import C, Domain, Poll, num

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


@dataclass
class IoState:
    io_boards: IoType | None = None  # 0x2F23; None until read
    io_values: dict[str, list[float]] = field(default_factory=dict)  # kind -> wire list (-1 = no port)
    io_names: dict[str, list[str]] = field(default_factory=dict)  # kind -> names ("" = unnamed)
    io_read_at: dict[str, float] = field(default_factory=dict)  # kind -> monotonic time of the last read
    io_writes: dict[tuple[str, int], IoWrite] = field(default_factory=dict)
    io_settings: dict[str, dict] = field(default_factory=dict)  # settings key -> the controller's payload
    io_error: str = ""  # the last refused write or failed read, in words


class IoDomain(Domain):
    NAME = "io"
    STATE = IoState
    # 0.15 s, not 0.2: a change the controller does not push is painted within 200 ms (period +
    # answer + the app's <= 50 ms paint coalescing; bench/bench_io.py). Hidden: not polled at all.
    POLLS = {"io": Poll(fast=0.15, background=None)}

    def handlers(self):
        out = {C("IO_TYPE_RESPOND"): self._on_boards}
        for kind, (_q, resp, key) in VALUE_WORDS.items():
            out[C(resp)] = lambda p, code, raw, kind=kind, key=key: self._on_values(kind, key, p)
        for kind, (_s, _q, resp) in NAME_WORDS.items():
            out[C(resp)] = lambda p, code, raw, kind=kind: self._on_names(kind, p)
        return out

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

    def link_lost(self) -> None:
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
            return f"{kind.upper()} {port} does not exist (this controller has {kind.upper()} 1..{n})" if n else (
                f"this controller reports no {kind.upper()}")
        return None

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
            return "not connected to the controller"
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
            return False, f"{kind.upper()} {port} does not exist"
        set_word, inquire, _resp = NAME_WORDS[kind]
        try:
            payload = IoNames.strict(IoNames.with_name(self.state.io_names.get(kind, []), port, text).wire_dict()).wire_dict()
        except PayloadError as exc:
            return False, str(exc)
        if not self.queue(set_word, payload):
            return False, "not connected to the controller"
        await asyncio.sleep(JUDGE_AFTER)  # the sender task writes the SET before the INQUIRE goes out
        reply = await self.ask(inquire)
        if reply is None:
            return False, "the controller did not answer the read-back"
        taken = self.name(kind, port) == text
        return taken, "" if taken else f"the controller kept {self.name(kind, port)!r}"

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

"""Digital and analog IO (0x3601..0x360B), IO names (0x2F47..0x2F52), the IO board model
(0x2F21..0x2F23) and the IO function settings: status-indication outputs (0x2F09..0x2F0B), IO reset
on stop (0x2F0D..0x2F0F), safety monitoring (0x2F31..0x2F33), messages triggered by inputs and
outputs (0x2F41..0x2F46).

Port numbers are 1-based on the wire (0x3601: "端口号，从1开始"). In the function settings a port
field of 0 means "no port assigned" (the spec's examples are all 0 for unused functions).
What the spec leaves open and what the simulator chose: docs/io.md.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import Field, ValidationInfo, model_validator

from .base import Bool, Check, Flag01, Float, Int, IoLevel, OneOf, Payload, Range, Robot, Str, field_error, is_inbound

#: The controller's IO name and IO-triggered message tables hold 32 entries (more when a kind has more ports).
IO_NAME_SLOTS = 32
#: Longest port name the controller takes (characters): 32 names of Chinese text still fit one
#: 2000-byte frame (16 x 3 bytes each + quoting).
IO_NAME_MAX = 16
#: Longest IO-triggered message text (characters).
IO_MESSAGE_MAX = 64
#: Analog IO range in volts (0x3607 "1.33v"; the simulator's boards are 0-10 V).
ANALOG_MIN, ANALOG_MAX = 0.0, 10.0
ANALOG_UNIT = "V"
#: Boards a controller reports in 0x2F23 (besides virtual IO), and ports of one kind on one board.
MAX_IO_BOARDS = 4
MAX_BOARD_PORTS = 32
#: The four kinds, in the order of 0x2F23 ``portNum`` ([DIN, DOUT, AIN, AOUT] per board).
IO_KINDS = ("din", "dout", "ain", "aout")

Port = Annotated[Int, Range(1, 4096)]
#: A port in a function setting: 0 = none assigned.
PortOrNone = Annotated[Int, Range(0, 4096)]


def _finite(v: float) -> bool:
    return math.isfinite(v)


class DoutSet(Payload):
    """0x3601: set digital output ``port`` (from 1) to ``status`` 0 low / 1 high."""

    port: Port
    status: Annotated[IoLevel, OneOf(0, 1)]


class IoStatus(Payload):
    """0x3603 DOUT / 0x3606 DIN: one level per port: 0 low, 1 high, -1 no such port.

    Controllers send doubles (``1.0``, ``-1.0``) and sometimes strings; inbound values are
    normalised to -1/0/1.
    """

    status: list[Annotated[IoLevel, OneOf(-1, 0, 1)]] = Field(default_factory=list)

    def level(self, port: int) -> int | None:
        """Level of ``port`` (1-based): 0/1, or None when the port does not exist."""
        if 1 <= port <= len(self.status):
            v = self.status[port - 1]
            return None if v < 0 else v
        return None

    @property
    def port_count(self) -> int:
        return sum(1 for v in self.status if v >= 0)


class AoutSet(Payload):
    """0x3607: set analog output ``port`` (from 1) to ``value`` (volts, ANALOG_MIN..ANALOG_MAX)."""

    port: Port
    value: Annotated[Float, Check(_finite, "must be a finite number"), Range(ANALOG_MIN, ANALOG_MAX)]


class AnalogValues(Payload):
    """0x3609 AOUT / 0x360B AIN: one value per port (-1: no such port, as for digital IO)."""

    value: list[Float] = Field(default_factory=list)

    def get(self, port: int) -> float | None:
        """Value of ``port`` (1-based) in volts, or None when the port does not exist (-1)."""
        if 1 <= port <= len(self.value):
            v = self.value[port - 1]
            return None if v == -1 else v
        return None


class IoNames(Payload):
    """0x2F47..0x2F52: names (annotations) of DIN/DOUT/AIN/AOUT ports, 32 entries, "" = unnamed."""

    name: list[Annotated[Str, Check(lambda s: len(s) <= IO_NAME_MAX, f"names are at most {IO_NAME_MAX} characters")]] = (
        Field(default_factory=list)
    )

    def get(self, port: int) -> str:
        """Name of ``port`` (1-based), "" when unnamed."""
        return self.name[port - 1] if 1 <= port <= len(self.name) else ""

    @classmethod
    def with_name(cls, names: list[str], port: int, text: str) -> "IoNames":
        """A SET payload: ``names`` with ``port`` renamed, padded to the controller's 32 slots."""
        out = list(names) + [""] * max(0, max(IO_NAME_SLOTS, port) - len(names))
        out[port - 1] = text
        return cls(name=out)


# -- IO board model (0x2F21..0x2F23) ----------------------------------------------------------------------


class SerialAnalog(Payload):
    """The serial analog IO module of 0x2F21/0x2F23 (``isConnect`` only in the reply)."""

    type: Annotated[Str, OneOf("SUPER_ANAIO", "DAC_ANAIO")] = "SUPER_ANAIO"
    port: Annotated[Int, Range(1, 16)] = 1
    baudRate: Annotated[Int, OneOf(9600, 19200, 38400, 57600, 115200)] = 115200
    isConnect: Bool | None = None


class IoTypeSet(Payload):
    """0x2F21: how many virtual IO boards to use (``simuNum``) and the serial analog module."""

    simuNum: Annotated[Int, Range(0, 1)] | None = None  # None: left as it is
    serialAnalog: SerialAnalog | None = None


class IoType(Payload):
    """0x2F23: the IO boards: ``num`` boards (virtual ones included, last), their ``type`` names and
    ``portNum`` ``[[DIN, DOUT, AIN, AOUT], ...]`` per board; ``simuNum`` of them are virtual IO.

    Port numbers of the 0x3603/0x3606/0x3609/0x360B arrays run on from board to board in this order
    (board 2's first DIN is board 1's DIN count + 1)."""

    num: Annotated[Int, Range(0, MAX_IO_BOARDS + 1)] = 0
    type: list[Str] = Field(default_factory=list)
    portNum: list[list[Annotated[Int, Range(0, MAX_BOARD_PORTS)]]] = Field(default_factory=list)
    simuNum: Annotated[Int, Range(0, 1)] = 0
    serialAnalog: SerialAnalog | None = None

    def totals(self) -> dict[str, int]:
        """Ports of each kind over all boards: ``{"din": 16, "dout": 16, "ain": 4, "aout": 4}``."""
        out = dict.fromkeys(IO_KINDS, 0)
        for board in self.portNum:
            for kind, n in zip(IO_KINDS, board):
                out[kind] += max(0, int(n))
        return out

    def board_of(self, kind: str, port: int) -> tuple[int, int] | None:
        """(board from 1, port on that board from 1) of a global port number, None if no such port."""
        i = IO_KINDS.index(kind)
        first = 1
        for b, board in enumerate(self.portNum, 1):
            n = int(board[i]) if len(board) > i else 0
            if first <= port < first + n:
                return b, port - first + 1
            first += n
        return None


# -- IO function settings ---------------------------------------------------------------------------------


class RobotStatusOutputs(Payload):
    """One robot's status-indication outputs in 0x2F09 ``outPut`` (DOUT port numbers, 0 = none)."""

    faultIsFickler: Flag01 | None = None  # the fault lamp blinks (1) or stays on (0)
    fault: PortOrNone | None = None
    running: PortOrNone | None = None
    suspeed: PortOrNone | None = None  # paused (the spec's spelling)
    stop: PortOrNone | None = None
    IOenable: PortOrNone | None = None
    quickStopOut1: PortOrNone | None = None
    quickStopOut2: PortOrNone | None = None
    mainJobFirstLine: PortOrNone | None = None
    continuable: PortOrNone | None = None
    program1: PortOrNone | None = None
    program2: PortOrNone | None = None
    program3: PortOrNone | None = None
    program4: PortOrNone | None = None
    program5: PortOrNone | None = None


#: The port fields of RobotStatusOutputs (everything but faultIsFickler).
ROBOT_STATUS_OUTPUTS = tuple(f for f in RobotStatusOutputs.model_fields if f != "faultIsFickler")
#: The controller-wide status-indication outputs of 0x2F09.
STATUS_OUTPUTS = ("startUp", "teachOut", "runOut", "remoteOut")


class IoStatusOutputs(Payload):
    """0x2F09 / 0x2F0B: DOUT ports that show the controller's state: power on, teach/run/remote mode,
    and per robot (``outPut``, one entry per robot, up to 4) fault, running, paused, stopped..."""

    startUp: PortOrNone | None = None
    teachOut: PortOrNone | None = None
    runOut: PortOrNone | None = None
    remoteOut: PortOrNone | None = None
    outPut: Annotated[list[RobotStatusOutputs], Check(lambda v: len(v) <= 4, "at most 4 robots")] | None = None


class IoResetQuery(Payload):
    """0x2F0E: which IO reset table (``type`` 1 job stop, 2 stop by a mode change, 3 stop on a program error)."""

    robot: Robot = 1
    type: Annotated[Int, OneOf(1, 2, 3)] = 1


class IoReset(IoResetQuery):
    """0x2F0D / 0x2F0F: the DOUTs reset when a job stops: ``enable[i]`` 1 = DOUT i+1 is set to ``value[i]``."""

    enable: list[Flag01] = Field(default_factory=list)
    value: list[Flag01] = Field(default_factory=list)

    @model_validator(mode="after")
    def _same_length(self, info: ValidationInfo):
        if not is_inbound(info) and len(self.enable) != len(self.value):
            raise field_error("value", f"must have one entry per 'enable' entry ({len(self.enable)}), not {len(self.value)}")
        return self


class SafeScreen(Payload):
    """0x2F31 ``safeScreen`` (light curtain): DIN ``port1``/``port2`` reading ``value1``/``value2`` trips it."""

    enable: Bool = False
    port1: PortOrNone = 0
    value1: Flag01 = 1
    port2: PortOrNone = 0
    value2: Flag01 = 1


class QuickStop(SafeScreen):
    """0x2F31 ``quickStop`` (IO emergency stop); ``shieldFlag1/2`` mask a channel (for ``shieldTime`` s)."""

    time: Annotated[Float, Range(0, 3600)] = 60
    shieldFlag1: Bool = False
    shieldFlag2: Bool = False
    shieldTime: Annotated[Int, Range(0, 3600)] = 30


class IoSafeCheck(Payload):
    """0x2F31 / 0x2F33: safety monitoring of one robot (0x2F32 asks with ``{robot}``)."""

    robot: Robot = 1
    safeScreen: SafeScreen | None = None
    quickStop: QuickStop | None = None


_MsgText = Annotated[Str, Check(lambda s: len(s) <= IO_MESSAGE_MAX, f"messages are at most {IO_MESSAGE_MAX} characters")]


class IoTriggerMessages(Payload):
    """0x2F41/0x2F43 (DIN) and 0x2F44/0x2F46 (DOUT): ``msg[i]`` is shown when port i+1 turns to
    ``value[i]`` and ``enable[i]`` is 1 (32 entries)."""

    enable: list[Flag01] = Field(default_factory=list)
    value: list[Flag01] = Field(default_factory=list)
    msg: list[_MsgText] = Field(default_factory=list)

    def entry(self, port: int) -> tuple[int, int, str]:
        """(enable, value, msg) of ``port`` (1-based); a missing entry is disabled."""
        i = port - 1

        def at(lst, default):
            return lst[i] if 0 <= i < len(lst) else default

        return int(at(self.enable, 0)), int(at(self.value, 0)), str(at(self.msg, ""))


__all__ = [
    "DoutSet", "IoStatus", "AoutSet", "AnalogValues", "IoNames", "IO_NAME_SLOTS", "IO_NAME_MAX", "IO_MESSAGE_MAX",
    "ANALOG_MIN", "ANALOG_MAX", "ANALOG_UNIT", "MAX_IO_BOARDS", "MAX_BOARD_PORTS", "IO_KINDS",
    "SerialAnalog", "IoTypeSet", "IoType", "RobotStatusOutputs", "ROBOT_STATUS_OUTPUTS", "STATUS_OUTPUTS",
    "IoStatusOutputs", "IoResetQuery", "IoReset", "SafeScreen", "QuickStop", "IoSafeCheck", "IoTriggerMessages",
]

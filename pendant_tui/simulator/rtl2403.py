"""``pendant sim --generation 24.03``: a controller of the renumbered RTL-24.03 protocol, as far as a
pendant's generation probe can tell (docs/generation.md).

It answers the version word (0x1010 -> 0x1011) and the heartbeat (0x1200 -> 0x1201) and every other
word, our RTL-22.07 ones included, with the 0x1110 "no such command" push, as such a controller
does. It carries out nothing: the mode exists so that the pendant's refusal to talk to it is tested.
"""

from __future__ import annotations

import time
from typing import Any

from protocol.generation import NO_SUCH_COMMAND, RTL2403

GENERATIONS = ("22.07", "24.03")
RTL_VERSION = "24.03.16"  # a version seen in the vendor's manuals ("RTL-24.03.16")
VERSION = "pendant-sim 0.1 (24.03 mode)"

_VERSION_Q = RTL2403.code("SYSTEM_VERSION_INQUIRE")
_HEARTBEAT = RTL2403.code("HEARTBEAT_RECV")


def is_word(command: int) -> bool:
    """A word this mode may send (the simulator's RTL-22.07 pushes are dropped in this mode)."""
    return RTL2403.get(command) is not None


def no_such_command(command: int) -> dict[str, Any]:
    """The 0x1110 payload rejecting ``command`` (the vendor's example, param[1] unexplained there)."""
    return {"code": NO_SUCH_COMMAND, "data": f"指令[0x{command:04X}]不存在", "kind": 2, "param": [command, 3], "robot": 0}


def answer(command: int, payload: Any) -> list[tuple[int, Any]]:
    """The frames a 24.03 controller sends back for one received frame: ``[(code, payload)]``."""
    if command == _VERSION_Q:
        return [(RTL2403.code("SYSTEM_VERSION_RESPOND"), {
            "configFileVersionMismatch": False,
            "jobFileVersion": "1.0",
            "rtlVersion": RTL_VERSION,
            "sysClock": time.strftime("%Y-%m-%d %H:%M:%S"),
            "version": VERSION,
        })]
    if command == _HEARTBEAT:
        t = payload.get("time") if isinstance(payload, dict) else None
        return [(RTL2403.code("HEARTBEAT_SEND"), {"time": t})]
    return [(RTL2403.code("ERROR_PUSH"), no_such_command(command))]

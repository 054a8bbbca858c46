"""The simulator's control socket: JSON lines on loopback, for tests, demos and the CLI.

This is not part of the controller protocol (a real controller has no such port); it stands in for
the outside world: wiring a sensor to a DIN, or pulling a cable. One request per line, one answer per
line::

    {"op": "din", "port": 3, "value": 1}        -> {"ok": true, "result": "DIN 3 = 1"}
    {"op": "ain", "port": 1, "value": 2.5}
    {"op": "fault", "kind": "silence", "arg": 2}  (kinds: drop, silence, freeze, garbage, delay, servo-error, alarm, wrong-edit, clear)
    {"op": "dout", "port": 5}                   -> {"ok": true, "result": 1}   (no value: a read)
    {"op": "wire", "dout": 5, "din": 7, "delay": 0.3}   (DOUT 5 drives DIN 7 0.3 s later; "invert": true)
    {"op": "status"}                            -> {"ok": true, "result": {...}}
errors: {"ok": false, "error": "DIN port 40 does not exist (1..16)"}
"""

from __future__ import annotations

import asyncio
import json
import logging
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from .server import Simulator

log = logging.getLogger("pendant.sim.control")


def execute(sim: "Simulator", request: Any) -> Any:
    """Run one control request; raises ValueError with an operator-readable text."""
    if not isinstance(request, dict):
        raise ValueError("a control request is a JSON object with an 'op'")
    op = str(request.get("op", "")).lower()
    if op in ("din", "dout", "ain", "aout"):
        values = getattr(sim.io, op)
        if request.get("port") is None and request.get("value") is None:
            return list(values)  # read every port of the kind
        try:
            port = int(request["port"])
        except (KeyError, TypeError, ValueError, OverflowError):
            raise ValueError(f"{op}: 'port' must be a port number") from None
        value = request.get("value")
        if value is None:  # a read: what the controller has now (outputs the pendant or a job wrote)
            if not 1 <= port <= len(values):
                raise ValueError(f"{op.upper()} port {port} does not exist (1..{len(values)})")
            return values[port - 1]
        setter = {"din": sim.set_din, "dout": sim.set_dout, "ain": sim.set_ain, "aout": sim.set_aout}[op]
        try:
            setter(port, value)
        except (TypeError,) as exc:
            raise ValueError(f"{op}: bad value {value!r}: {exc}") from None
        current = getattr(sim.io, op)[port - 1]
        return f"{op.upper()} {port} = {current}"
    if op in ("wire", "unwire", "wires"):
        return _wiring(sim, op, request)
    if op == "fault":
        return sim.fault(str(request.get("kind", "")), request.get("arg"))
    if op == "status":
        return {
            "port": sim.port,
            "file_port": sim.file_port,
            "pendant": sim.pendant.peer if sim.pendant else None,
            "mode": sim.mode,
            "deadman": sim.deadman,
            "current_robot": sim.current_robot,
            "robots": {
                str(i): {"servo": r.servo, "speed": r.speed, "coord": r.coord, "tool": r.tool, "user": r.user,
                         "joints": [round(x, 4) for x in r.joints], "run_status": r.run_status}
                for i, r in sim.robots.items()
            },
            "io": {"din": sim.io.din, "dout": sim.io.dout, "ain": sim.io.ain, "aout": sim.io.aout,
                   "boards": sim.io_functions.io_type()["portNum"], "wires": [w.text() for w in sim.io_functions.wires]},
            "messages": [m["data"] for m in sim.messages[-10:]],
            "state_problems": list(getattr(sim, "state_problems", [])),  # what was wrong with the saved state
            "ticks": sim.motion.ticks if sim.motion else 0,
            "tick_seconds": sim.motion.tick_seconds if sim.motion else 0.0,
        }
    raise ValueError(f"unknown op {op!r} (din, dout, ain, aout, wire, unwire, wires, fault, status)")


def _wiring(sim: "Simulator", op: str, request: dict) -> Any:
    """``wire`` {dout, din, delay, invert}: DOUT drives DIN after delay s; ``unwire`` {dout}; ``wires``."""
    from .iofunc import MAX_WIRE_DELAY, Wire

    f = sim.io_functions
    if op == "wires":
        return [w.text() for w in f.wires]
    try:
        dout = int(request["dout"])
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{op}: 'dout' must be a port number") from None
    if op == "unwire":
        return f"{f.remove_wires(dout)} wire(s) from DOUT {dout} removed"
    try:
        din = int(request["din"])
        delay = float(request.get("delay", 0) or 0)
    except (KeyError, TypeError, ValueError):
        raise ValueError("wire: 'din' must be a port number and 'delay' a number of seconds") from None
    if not 0 <= delay <= MAX_WIRE_DELAY:
        raise ValueError(f"wire: the delay must be 0-{MAX_WIRE_DELAY:g} s, not {delay:g}")
    w = f.add_wire(Wire(dout, din, delay, bool(request.get("invert"))))
    return f"DOUT {w.dout} drives DIN {w.din}{' inverted' if w.invert else ''} after {w.delay:g} s"


#: the longest request line read (asyncio's default stream limit); a longer one is refused
MAX_LINE = 64 * 1024


def error_text(exc: Exception) -> str:
    """An exception as the operator reads it: str() of a KeyError quotes its key, nothing else is touched."""
    if isinstance(exc, KeyError) and exc.args:
        return str(exc.args[0])
    return str(exc) or type(exc).__name__


class ControlServer:
    def __init__(self, sim: "Simulator"):
        self.sim = sim
        self._server: asyncio.base_events.Server | None = None

    async def start(self, host: str, port: int) -> int:
        # loopback only: the control socket bypasses every safety rule of the pendant port
        self._server = await asyncio.start_server(self._client, "127.0.0.1", port, limit=MAX_LINE)
        return self._server.sockets[0].getsockname()[1]

    async def stop(self) -> None:
        if self._server is not None:
            self._server.close()
            try:
                await asyncio.wait_for(self._server.wait_closed(), 2.0)
            except asyncio.TimeoutError:
                pass
            self._server = None

    async def _client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            while True:
                try:
                    line = await reader.readline()
                except ValueError:  # asyncio.LimitOverrunError: no newline within MAX_LINE bytes
                    answer = {"ok": False, "error": f"request line longer than {MAX_LINE // 1024} KiB: refused"}
                    writer.write(json.dumps(answer).encode("utf-8") + b"\n")
                    await writer.drain()
                    break  # the rest of that line cannot be told from the next request: hang up
                if not line:
                    break
                try:
                    request = json.loads(line)
                    answer = {"ok": True, "result": execute(self.sim, request)}
                except (ValueError, KeyError) as exc:
                    answer = {"ok": False, "error": error_text(exc)}
                except Exception as exc:  # noqa: BLE001 - one bad request must not end the control port
                    log.exception("control request %r failed", line[:200])
                    answer = {"ok": False, "error": f"simulator error: {error_text(exc)}"}
                writer.write(json.dumps(answer, ensure_ascii=False).encode("utf-8") + b"\n")
                await writer.drain()
        except (ConnectionError, OSError):
            pass
        finally:
            writer.close()


async def request(host: str, port: int, payload: dict, timeout: float = 5.0) -> dict:
    """Send one control request and return the answer (used by the CLI)."""
    reader, writer = await asyncio.wait_for(asyncio.open_connection(host, port), timeout)
    try:
        writer.write(json.dumps(payload).encode("utf-8") + b"\n")
        await writer.drain()
        line = await asyncio.wait_for(reader.readline(), timeout)
    finally:
        writer.close()
    if not line:
        raise ConnectionError("the simulator closed the control connection without answering")
    return json.loads(line)

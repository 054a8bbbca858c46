"""Frame traces: one JSON object per line for every frame in and out.

Line format (shared by the client and the simulator)::

    {"t": 1765650000.123, "dir": "rx", "cmd": 8195, "name": "SERVO_STATUS_RESPOND", "payload": {...}}

``t`` unix seconds (float), ``dir`` "rx" (received by the writing process) or "tx" (sent by it),
``cmd`` the command word (int), ``name`` its catalog name, ``payload`` the decoded JSON (null for
empty data or data that is not JSON) and ``hex`` the data bytes, present only when the data is not JSON.
"""

from __future__ import annotations

import json
import os
import threading
import time
from typing import IO, Any, Iterator

from .catalog import CATALOG
from .frames import Frame, ProtocolError, decode_payload, payload_bytes

DIRECTIONS = ("rx", "tx")


def trace_record(direction: str, command: int, data: bytes, t: float | None = None) -> dict[str, Any]:
    """The trace object for one frame (what ``TraceWriter`` writes, as a dict)."""
    if direction not in DIRECTIONS:
        raise ValueError(f"trace direction must be 'rx' or 'tx', not {direction!r}")
    record: dict[str, Any] = {
        "t": time.time() if t is None else t,
        "dir": direction,
        "cmd": command,
        "name": CATALOG.name(command),
    }
    try:
        record["payload"] = decode_payload(data, command)
    except ProtocolError:
        record["payload"] = None
        record["hex"] = data.hex()
    return record


class TraceWriter:
    """Appends frames to a JSONL trace. Thread-safe (the embedded simulator writes from its own thread).

    ``path_or_file``: a path (opened for append, closed by ``close()``) or an open text file
    (left open). Each line is flushed, so ``tail -f`` shows frames live.
    """

    def __init__(self, path_or_file: str | os.PathLike | IO[str]):
        if isinstance(path_or_file, (str, os.PathLike)):
            self._file: IO[str] = open(path_or_file, "a", encoding="utf-8")
            self._owned = True
            self.path: str | None = os.fspath(path_or_file)
        else:
            self._file = path_or_file
            self._owned = False
            self.path = getattr(path_or_file, "name", None)
        self._lock = threading.Lock()
        self.closed = False

    def write(self, direction: str, frame: Frame | tuple[int, Any], t: float | None = None) -> None:
        """Record one frame: a ``Frame`` or ``(command, data)`` where data is bytes or a payload."""
        if isinstance(frame, Frame):
            command, data = frame.command, frame.data
        else:
            command, data = frame
            if not isinstance(data, bytes):
                data = payload_bytes(data)
        line = json.dumps(trace_record(direction, command, data, t), ensure_ascii=False, separators=(",", ":"))
        with self._lock:
            if self.closed:
                return
            self._file.write(line + "\n")
            self._file.flush()

    def close(self) -> None:
        with self._lock:
            if self.closed:
                return
            self.closed = True
            if self._owned:
                self._file.close()

    def __enter__(self) -> "TraceWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def record_data(record: dict[str, Any]) -> bytes:
    """The frame data a trace record stands for (exact for ``hex`` records; compact JSON otherwise)."""
    if record.get("hex") is not None:
        return bytes.fromhex(record["hex"])
    payload = record.get("payload")
    return payload_bytes(payload) if payload is not None else b""


def read_trace(source: str | os.PathLike | IO[str]) -> Iterator[dict[str, Any]]:
    """Records of a JSONL trace (path or open text file). Raises ProtocolError naming the bad line."""
    if isinstance(source, (str, os.PathLike)):
        with open(source, encoding="utf-8") as f:
            yield from _records(f)
    else:
        yield from _records(source)


def _records(lines: IO[str]) -> Iterator[dict[str, Any]]:
    for lineno, line in enumerate(lines, 1):
        line = line.strip()
        if not line:
            continue
        try:
            record = json.loads(line)
        except ValueError as exc:
            raise ProtocolError(f"trace line {lineno} is not JSON: {exc}") from None
        if not isinstance(record, dict) or not isinstance(record.get("cmd"), int):
            raise ProtocolError(f"trace line {lineno} is not a trace record (no integer 'cmd')")
        yield record

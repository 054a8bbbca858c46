"""The simulated controller's file port (5000 on a real controller): upload, download, file lists.

Same framing as the command port. Exactly as docs/protocol.md describes it:

- Upload: ``0x5501 {name, size}`` -> ``0x5502 {answer: "yes"|"busy"|"no"}`` then the pendant sends
  ``0x5512`` frames of raw bytes (at most 2048 each) and ``0x5513 {finish: true}``. The simulator
  stores the file when it has ``size`` bytes and the finish, and (an extension a real controller
  may not make) answers the finish with ``0x5513 {finish: true, success, name, size, MD5}``. Short
  or long data, a refused name or a dropped link discard the upload; the simulator then sends
  ``0x5525 {reason}``.
- Download: ``0x5504 {name}`` -> ``0x5505 {answer: "yes"|"busy"|"nofile", name, size}`` then
  ``0x5522`` chunks of at most 2048 bytes; the pendant answers ``0x5523 {finish: true}`` when it
  has ``size`` bytes.
- ``0x5525`` from either side aborts the transfer in progress. One transfer at a time, across all
  connections: a second request while one runs is answered ``busy``.
- ``0x5507`` -> ``0x5508 {filenum, filelist}`` (configuration files) and ``0x5542 {num}`` ->
  ``0x5543 {absolutepath, logfilenum, logfilelist}`` (newest first) are answered here and on the
  command port.

File names: ``job/R1/Q1.JBR`` (job files, the same bytes the job list's MD5 describes),
``log/logInfo.0`` (logs), ``config/params.json`` or just ``params.json`` (configuration: the state
directory's JSON documents); anything else is kept under ``files/``. Names with ``..``, an absolute
path, a backslash or a drive are refused, and so are names that would replace one of the
controller's own directories (``job``, ``log``, ``files``, ``config``, or any existing directory) and
paths through a symbolic link in the state directory (for reads and writes alike).

Abuse limits: a transfer must make progress (a chunk's worth of bytes, or its end) every
``IDLE_TIMEOUT`` seconds, or it is abandoned and its connection closed, so a client trickling a byte
at a time cannot hold the only transfer slot; at most ``MAX_CONNECTIONS`` connections at once, and a
connection without a frame for ``CONN_IDLE`` seconds is closed. A failed upload leaves no partial file.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import logging
import os
import re
import time
from pathlib import Path, PurePosixPath
from typing import Any

from protocol.catalog import CATALOG
from protocol.frames import MAX_RECV_LEN, FrameDecoder, ProtocolError, encode_frame

from .registry import handles
from .state import write_atomic

# The server imports this module when it starts; importing the other job/craft modules here
# registers their handlers before the first frame arrives.
from . import crafts as _crafts, jobs as _jobs, runner as _runner, vars as _vars  # noqa: E402,F401

log = logging.getLogger("pendant.sim.files")

CHUNK = 2048
#: the largest file the simulator accepts (a controller's flash is not unbounded either)
MAX_FILE = 64 * 1024 * 1024
#: how long a started transfer may go without progress (a chunk's worth of bytes) before it is abandoned
IDLE_TIMEOUT = 10.0
#: connections served at once (each transfer opens its own; more is a flood)
MAX_CONNECTIONS = 8
#: a connection that sends no frame for this long (and has no transfer running) is closed
CONN_IDLE = 30.0
#: top-level names that are the controller's own directories: never replaced by an uploaded file
RESERVED = ("job", "log", "files", "config")
#: how long a sent download waits for the pendant's 0x5523 before the port is free again
FINISH_WAIT = 2.0
JOB_SUFFIXES = ("JBR", "JBP", "JBPG")

C = CATALOG.code


class PathRefused(ValueError):
    pass


def controller_json(payload: Any) -> bytes:
    """Reply style of a real controller: compact, sorted keys, raw UTF-8, trailing newline."""
    return (json.dumps(payload, separators=(",", ":"), sort_keys=True, ensure_ascii=False) + "\n").encode("utf-8")


def _frame(name: str, payload: Any) -> bytes:
    data = payload if isinstance(payload, (bytes, bytearray)) else controller_json(payload)
    # chunks are at most CHUNK by construction; a long list must still go out (frames allow 65535)
    return encode_frame(C(name), bytes(data), max_len=MAX_RECV_LEN)


def resolve(state_dir: Path | str, name: Any) -> Path:
    """Map a controller file name to a path in the state dir; PathRefused for anything unsafe."""
    root = Path(state_dir)
    text = str(name or "").strip()
    if not text:
        raise PathRefused("empty file name")
    if "\\" in text or "\x00" in text or re.match(r"^[A-Za-z]:", text):
        raise PathRefused(f"file name {text!r} is not allowed")
    if text.startswith("/job/") or text.startswith("/log/"):
        text = text[1:]  # the job list's absolutepath style (/job/R1/) names the same files
    p = PurePosixPath(text)
    if p.is_absolute():
        raise PathRefused(f"absolute path {text!r} is not allowed")
    parts = p.parts
    if not parts or any(part in ("..", ".", "") for part in parts):
        raise PathRefused(f"file name {text!r} is not allowed")
    path = _map(root, text, parts)
    # a symbolic link anywhere below the state dir would lead reads and writes outside it
    probe = path
    while probe != root and root in probe.parents:
        if probe.is_symlink():
            raise PathRefused(f"{text!r} goes through a symbolic link ({probe.relative_to(root)}): refused")
        probe = probe.parent
    if path.is_dir():
        raise PathRefused(f"{text!r} is a directory of the controller, not a file")
    return path


def _map(root: Path, text: str, parts: tuple[str, ...]) -> Path:
    if len(parts) == 1 and parts[0] in RESERVED:
        raise PathRefused(f"{text!r} is a directory of the controller, not a file name")
    if parts[0] == "job":
        if len(parts) != 3 or not re.match(r"^R[1-4]$", parts[1]):
            raise PathRefused(f"job files are named job/R1/NAME.JBR, not {text!r}")
        stem, dot, ext = parts[2].rpartition(".")
        if not dot or ext.upper() not in JOB_SUFFIXES or not re.match(r"^[A-Za-z0-9_\-\u4e00-\u9fff]{1,32}$", stem):
            raise PathRefused(f"{parts[2]!r} is not a job file name (NAME.JBR / .JBP / .JBPG)")
        return root / "job" / parts[1] / f"{stem}.{ext.upper()}"
    if parts[0] == "log":
        if len(parts) != 2:
            raise PathRefused(f"log files are named log/NAME, not {text!r}")
        return root.joinpath(*parts)
    if parts[0] == "config":
        parts = parts[1:]
        if len(parts) != 1:
            raise PathRefused(f"configuration files are named config/NAME.json, not {text!r}")
    if len(parts) == 1 and parts[0].endswith(".json"):
        return root / parts[0]
    return root.joinpath("files", *parts)


def config_files(state_dir: Path | str) -> list[str]:
    return sorted(p.name for p in Path(state_dir).glob("*.json") if p.is_file() and not p.is_symlink())


def log_files(state_dir: Path | str, num: int = 100) -> list[str]:
    d = Path(state_dir) / "log"
    if not d.is_dir():
        return []
    files = sorted((p for p in d.iterdir() if p.is_file() and not p.is_symlink()), key=lambda p: p.stat().st_mtime,
                   reverse=True)
    return [p.name for p in files[: max(0, num)]]


def append_log(state_dir: Path | str, text: str) -> None:
    """One line in the controller log (``log/logInfo.0``, rotated: logs.py), which the log list offers."""
    from .logs import append

    append(state_dir, text)


def config_payload(state_dir) -> dict:
    files = config_files(state_dir)
    return {"filenum": len(files), "filelist": files}


def log_payload(state_dir, num: Any) -> dict:
    try:
        n = int(float(num))
    except (TypeError, ValueError):
        n = 5
    files = log_files(state_dir, n)
    return {"absolutepath": "log/", "logfilenum": len(files), "logfilelist": files}


# Also on the command port (the spec lists them with file transfer; pendants ask on either port).
@handles("CONFIG_FILE_INQUIRY")
def _config_list(sim, req):
    sim.reply(req, "CONFIG_FILE_RESPOND", config_payload(sim.state_dir))


@handles("LOGFILE_LIST_INQUIRE")
def _log_list(sim, req):
    sim.reply(req, "LOGFILE_LIST_RESPOND", log_payload(sim.state_dir, req.get("num", 5)))


class _Transfer:
    def __init__(self, kind: str, conn: "_Conn", name: str, path: Path, size: int):
        self.kind = kind
        self.conn = conn
        self.name = name
        self.path = path
        self.size = size
        self.buf = bytearray()
        self.last = time.monotonic()
        self.sent_all = False  # download: every chunk is out, waiting for the pendant's 0x5523
        #: progress deadline: bytes moved at the last progress and when (a chunk's worth, or the end)
        self.mark = 0
        self.progress_at = self.last

    def moved(self, done: int) -> None:
        """``done`` bytes are through: progress when a chunk's worth (or the rest) came since the mark."""
        self.last = time.monotonic()
        if done - self.mark >= min(CHUNK, self.size - self.mark):
            self.mark = done
            self.progress_at = self.last


class _Conn:
    def __init__(self, server: "FileServer", reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        self.server = server
        self.reader = reader
        self.writer = writer
        self.decoder = FrameDecoder()
        self.peer = writer.get_extra_info("peername")

    def send(self, name: str, payload: Any) -> None:
        if not self.writer.is_closing():
            self.writer.write(_frame(name, payload))

    def close_soon(self) -> None:
        """Close after what is queued is out (or at once when the peer does not read)."""
        transport = self.writer.transport
        if transport.get_write_buffer_size():
            transport.abort()
        else:
            self.writer.close()


class FileServer:
    """The file port. ``await start(host, port)`` (port 0: ephemeral, see ``.port``), ``await stop()``."""

    def __init__(self, sim):
        self.sim = sim
        self.port: int | None = None
        self.host: str | None = None
        self._server: asyncio.base_events.Server | None = None
        self._conns: set[_Conn] = set()
        self._tasks: set[asyncio.Task] = set()
        self.transfer: _Transfer | None = None
        self._watchdog: asyncio.Task | None = None

    @property
    def state_dir(self) -> Path:
        return Path(self.sim.state_dir)

    async def start(self, host: str = "127.0.0.1", port: int = 0) -> None:
        self._server = await asyncio.start_server(self._serve, host, port)
        sock = self._server.sockets[0]
        self.host, self.port = sock.getsockname()[:2]
        self._watchdog = asyncio.get_running_loop().create_task(self._idle_watch())
        log.info("file port listening on %s:%s", self.host, self.port)

    async def stop(self) -> None:
        if self._watchdog is not None:
            self._watchdog.cancel()
            self._watchdog = None
        if self._server is not None:
            self._server.close()
            self._server = None
        for conn in list(self._conns):
            conn.writer.close()
        for t in list(self._tasks):
            t.cancel()
        if self._tasks:
            await asyncio.gather(*self._tasks, return_exceptions=True)
        self.transfer = None

    async def _idle_watch(self) -> None:
        while True:
            await asyncio.sleep(min(0.5, IDLE_TIMEOUT / 4))
            t = self.transfer
            if t is not None and t.sent_all and time.monotonic() - t.last > FINISH_WAIT:
                self.transfer = None  # a pendant that never sends 0x5523 does not block the port
            elif t is not None and time.monotonic() - t.progress_at > IDLE_TIMEOUT:
                # a byte now and then is not progress: the slot is freed and the laggard let go
                log.warning("file transfer %s: no progress for %.0f s (%d of %d bytes): abandoned",
                            t.name, IDLE_TIMEOUT, t.mark, t.size)
                t.conn.send("SEND_INTERRUPT", {"reason": "transfer made no progress for too long", "name": t.name})
                self.transfer = None
                t.conn.close_soon()

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        conn = _Conn(self, reader, writer)
        if len(self._conns) >= MAX_CONNECTIONS:
            log.warning("file port: refusing %s: %d connections open already", conn.peer, len(self._conns))
            writer.transport.abort()
            return
        self._conns.add(conn)
        task = asyncio.current_task()
        if task is not None:
            self._tasks.add(task)
        try:
            while True:
                try:
                    data = await asyncio.wait_for(reader.read(65536), CONN_IDLE)
                except asyncio.TimeoutError:
                    if self.transfer is not None and self.transfer.conn is conn:
                        continue  # its transfer's own deadline applies
                    log.info("file port: closing %s, silent for %.0f s", conn.peer, CONN_IDLE)
                    break
                if not data:
                    break
                for frame in conn.decoder.feed(data):
                    await self._handle(conn, frame)
                await writer.drain()
        except (ConnectionError, asyncio.IncompleteReadError):
            pass
        except asyncio.CancelledError:
            pass
        finally:
            if self.transfer is not None and self.transfer.conn is conn:
                log.info("file transfer %s dropped with the connection", self.transfer.name)
                self.transfer = None  # a partial upload is never stored
            self._conns.discard(conn)
            if task is not None:
                self._tasks.discard(task)
            try:
                writer.close()
            except Exception:  # noqa: BLE001
                pass

    # --- dispatch
    async def _handle(self, conn: _Conn, frame) -> None:
        code = frame.command
        if self.sim.config.generation != "22.07":  # a 24.03 file port speaks 0x1Dxx: ours are unknown there
            from .rtl2403 import answer

            try:
                payload = frame.json()
            except ProtocolError:  # raw chunks
                payload = None
            for word, reply in answer(code, payload):
                conn.send(word, reply)
            return
        try:
            if code == C("REQUEST_UPLOAD_FILE"):
                self._upload_request(conn, frame.json())
            elif code == C("UPLOAD_FILE_DATA"):
                self._upload_data(conn, frame.data)
            elif code == C("UPLOAD_FILE_FINISH"):
                self._upload_finish(conn)
            elif code == C("REQUEST_DOWNLOAD_FILE"):
                await self._download_request(conn, frame.json())
            elif code == C("DOWNLOAD_FILE_FINISH"):
                if self.transfer is not None and self.transfer.conn is conn and self.transfer.kind == "down":
                    self.transfer = None
            elif code == C("SEND_INTERRUPT"):
                if self.transfer is not None and self.transfer.conn is conn:
                    log.info("file transfer %s interrupted by the pendant", self.transfer.name)
                    self.transfer = None
            elif code == C("CONFIG_FILE_INQUIRY"):
                conn.send("CONFIG_FILE_RESPOND", config_payload(self.state_dir))
            elif code == C("LOGFILE_LIST_INQUIRE"):
                p = frame.json() if frame.data.strip() else {}
                conn.send("LOGFILE_LIST_RESPOND", log_payload(self.state_dir, (p or {}).get("num", 5) if isinstance(p, dict) else 5))
            elif code == C("HEARTBEAT_RECV"):  # 0x7266 from the pendant, echoed as 0x7267
                conn.send("HEARTBEAT_SEND", frame.json() if frame.data.strip() else {})
            else:
                log.debug("file port: ignoring %s", CATALOG.name(code))
        except (ValueError, ProtocolError) as exc:  # a payload that is not the JSON it should be
            log.info("file port: bad %s: %s", CATALOG.name(code), exc)
            if code == C("REQUEST_UPLOAD_FILE"):
                conn.send("REQUEST_UPLOAD_RESPOND", {"answer": "no", "reason": "the request is not JSON {name, size}"})
            elif code == C("REQUEST_DOWNLOAD_FILE"):
                conn.send("REQUEST_DOWNLOAD_RESPOND", {"answer": "nofile", "name": "", "size": 0})

    # --- upload
    def _busy(self, conn: _Conn) -> bool:
        t = self.transfer
        if t is None:
            return False
        if t.conn is conn and (t.sent_all or (t.kind == "up" and not t.buf)):
            # the same pendant moves on: its download is out (0x5523 skipped) or its upload never began
            self.transfer = None
            return False
        return True

    def _upload_request(self, conn: _Conn, p: Any) -> None:
        p = p if isinstance(p, dict) else {}
        name = str(p.get("name", "") or "")
        if self._busy(conn):
            conn.send("REQUEST_UPLOAD_RESPOND", {"answer": "busy"})
            return
        try:
            size = int(float(p.get("size", -1)))
        except (TypeError, ValueError):
            size = -1
        try:
            path = resolve(self.state_dir, name)
            if not 0 <= size <= MAX_FILE:
                raise PathRefused(f"size {p.get('size')!r} is not a file size (0..{MAX_FILE})")
        except PathRefused as exc:
            conn.send("REQUEST_UPLOAD_RESPOND", {"answer": "no", "name": name, "reason": str(exc)})
            return
        self.transfer = _Transfer("up", conn, name, path, size)
        conn.send("REQUEST_UPLOAD_RESPOND", {"answer": "yes"})

    def _upload_data(self, conn: _Conn, data: bytes) -> None:
        t = self.transfer
        if t is None or t.conn is not conn or t.kind != "up":
            return  # stray data: nothing was agreed
        if len(data) > CHUNK or len(t.buf) + len(data) > t.size:
            self.transfer = None
            conn.send("SEND_INTERRUPT", {"reason": "more data than announced or a chunk over 2048 bytes", "name": t.name})
            return
        t.buf += data
        t.moved(len(t.buf))

    def _upload_finish(self, conn: _Conn) -> None:
        t = self.transfer
        if t is None or t.conn is not conn or t.kind != "up":
            return
        self.transfer = None
        if len(t.buf) != t.size:
            conn.send("SEND_INTERRUPT", {"reason": f"received {len(t.buf)} of {t.size} bytes", "name": t.name})
            return
        data = bytes(t.buf)
        try:
            resolve(self.state_dir, t.name)  # again: a link or directory may have appeared meanwhile
            write_atomic(t.path, data)  # a temporary file renamed into place, removed on failure
        except PathRefused as exc:
            conn.send("UPLOAD_FILE_FINISH", {"finish": True, "success": False, "name": t.name, "reason": str(exc)})
            return
        except OSError as exc:
            conn.send("UPLOAD_FILE_FINISH", {"finish": True, "success": False, "name": t.name, "reason": str(exc)})
            return
        log.info("file %s uploaded (%d bytes)", t.name, len(data))
        conn.send(
            "UPLOAD_FILE_FINISH",
            {"finish": True, "success": True, "name": t.name, "size": len(data), "MD5": hashlib.md5(data).hexdigest()},
        )

    # --- download
    async def _download_request(self, conn: _Conn, p: Any) -> None:
        p = p if isinstance(p, dict) else {}
        name = str(p.get("name", "") or "")
        if self._busy(conn):
            conn.send("REQUEST_DOWNLOAD_RESPOND", {"answer": "busy", "name": name, "size": 0})
            return
        try:
            path = resolve(self.state_dir, name)
            data = _read_nofollow(path) if path.is_file() else None
        except (PathRefused, OSError):
            data = None
        if data is None:
            conn.send("REQUEST_DOWNLOAD_RESPOND", {"answer": "nofile", "name": name, "size": 0})
            return
        t = _Transfer("down", conn, name, path, len(data))
        self.transfer = t
        conn.send("REQUEST_DOWNLOAD_RESPOND", {"answer": "yes", "name": name, "size": len(data)})
        # Chunks go out from their own task so an interrupt (0x5525) from the pendant is read meanwhile.
        task = asyncio.get_running_loop().create_task(self._send_chunks(conn, t, data))
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    async def _send_chunks(self, conn: _Conn, t: _Transfer, data: bytes) -> None:
        try:
            for i in range(0, len(data), CHUNK):
                if self.transfer is not t:
                    return  # interrupted
                conn.send("DOWNLOAD_FILE_DATA", data[i : i + CHUNK])
                await conn.writer.drain()
                t.moved(min(len(data), i + CHUNK))
            t.sent_all = True
            t.last = time.monotonic()
        except (ConnectionError, OSError):
            if self.transfer is t:
                self.transfer = None


def _read_nofollow(path: Path) -> bytes:
    """Read a file, refusing a symbolic link even one made after ``resolve`` looked."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as fh:
        return fh.read()

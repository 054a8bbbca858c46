"""File transfer on the controller's file port (5000): upload and download one file.

    data = await download(host, 5000, "job/R1/Q1.JBR")
    await upload(host, 5000, "job/R1/Q1.JBR", data)

Each call opens its own connection and closes it. Errors are :class:`TransferError` subclasses
with a text an operator can read: :class:`TransferBusy` (the controller is busy with another
transfer), :class:`NoSuchFile`, :class:`TransferRefused` (bad name), :class:`TransferInterrupted`
(0x5525, a dropped link or a short file), :class:`TransferTimeout`. Connection failures are
``TransferError`` too (an ``OSError`` subclass, like the client's ``ConnectError``).

Protocol (docs/protocol.md): upload 0x5501 ``{name, size}`` -> 0x5502 ``{answer}``, 0x5512 raw
chunks of at most 2048 bytes, 0x5513 ``{finish: true}``; download 0x5504 ``{name}`` -> 0x5505
``{answer, name, size}``, 0x5522 chunks until ``size`` bytes, then 0x5523 ``{finish: true}``.
After an upload's finish the simulator acknowledges with 0x5513 ``{success, MD5}``; a real
controller may stay silent, which counts as success after ``ack_wait`` seconds.
"""

from __future__ import annotations

import asyncio
import hashlib
from typing import Any, Callable

#: ``progress(done_bytes, total_bytes)``: called as chunks go out / come in (the page's progress bar).
Progress = Callable[[int, int], None]

from .catalog import CATALOG
from .frames import Frame, FrameDecoder, encode_frame
from .generation import ERROR_2403, GEN_OTHER, GenerationMismatch, Verdict, rejected_word

DEFAULT_FILE_PORT = 5000  # the controller's file port
CHUNK = 2048
C = CATALOG.code


class TransferError(OSError):
    """A file transfer failed; ``str()`` says what and why."""


class TransferBusy(TransferError):
    pass


class NoSuchFile(TransferError):
    pass


class TransferRefused(TransferError):
    pass


class TransferInterrupted(TransferError):
    pass


class TransferTimeout(TransferError):
    pass


class WrongFilePort(TransferError, GenerationMismatch):
    """The file port rejected our request word as an unknown command (an RTL-24.03 file port speaks
    0x1Dxx): nothing else was sent. There is no version word on this port, so no probe runs here."""

    def __init__(self, verdict: Verdict, message: str):  # not OSError's (errno, strerror) pair
        GenerationMismatch.__init__(self, verdict, message)


class _Link:
    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        self.reader = reader
        self.writer = writer
        self.decoder = FrameDecoder()
        self.pending: list[Frame] = []

    @classmethod
    async def open(cls, host: str, port: int, timeout: float) -> "_Link":
        try:
            reader, writer = await asyncio.wait_for(asyncio.open_connection(host, port), timeout)
        except asyncio.TimeoutError:
            raise TransferTimeout(f"no answer from the file port {host}:{port} within {timeout:g} s") from None
        except OSError as exc:
            raise TransferError(f"cannot connect to the file port {host}:{port}: {exc.strerror or exc}") from None
        return cls(reader, writer)

    def send(self, name: str, payload: Any = None) -> None:
        self.writer.write(encode_frame(C(name), payload, max_len=CHUNK + 64))

    async def next(self, timeout: float, what: str) -> Frame:
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while not self.pending:
            left = deadline - loop.time()
            if left <= 0:
                raise TransferTimeout(f"the controller did not answer ({what}) within {timeout:g} s")
            try:
                data = await asyncio.wait_for(self.reader.read(65536), left)
            except asyncio.TimeoutError:
                raise TransferTimeout(f"the controller did not answer ({what}) within {timeout:g} s") from None
            except OSError as exc:
                raise TransferInterrupted(f"the connection broke during {what}: {exc}") from None
            if not data:
                raise TransferInterrupted(f"the controller closed the connection during {what}")
            self.pending.extend(self.decoder.feed(data))
        return self.pending.pop(0)

    async def close(self) -> None:
        try:
            self.writer.close()
            await self.writer.wait_closed()
        except OSError:
            pass


def _json(frame: Frame) -> dict:
    try:
        v = frame.json()
    except Exception:  # noqa: BLE001 - a non-JSON answer is a protocol error, reported as such
        v = None
    return v if isinstance(v, dict) else {}


def _interrupted(frame: Frame, name: str) -> TransferInterrupted:
    reason = _json(frame).get("reason")
    return TransferInterrupted(f"transfer of {name} interrupted by the controller" + (f": {reason}" if reason else ""))


async def _answer(link: "_Link", reply: str, what: str, name: str, timeout: float) -> tuple[dict, str]:
    """Wait for the controller's answer to an upload/download request: (payload, answer word).

    Raises on an interrupt or a busy controller, the same for both directions.
    """
    while True:
        f = await link.next(timeout, what)
        if f.command == C(reply):
            break
        if f.command == C("SEND_INTERRUPT"):
            raise _interrupted(f, name)
        word = rejected_word(_json(f)) if f.command == ERROR_2403 else None
        if word is not None:
            raise WrongFilePort(
                Verdict(GEN_OTHER, "rejected", frames=1, rejected=(word,)),
                f"the file port answered {what} 0x{word:04X} with 'no such command' (0x{ERROR_2403:04X} "
                f"{_json(f).get('data', '')}), as an RTL-24.03 controller does; this pendant speaks RTL-22.07; "
                "nothing else was sent",
            )
    p = _json(f)
    answer = str(p.get("answer", "")).lower()
    if answer == "busy":
        raise TransferBusy(f"the controller is busy with another transfer; try {name} again shortly")
    return p, answer


async def upload(
    host: str, file_port: int, name: str, data: bytes, *, timeout: float = 5.0, ack_wait: float = 1.0,
    progress: Progress | None = None,
) -> str:
    """Send ``data`` as file ``name``; returns its hex MD5. Raises a TransferError on failure.
    Cancelling the task sends 0x5525 and closes the link: the controller keeps its old file."""
    data = bytes(data)
    link = await _Link.open(host, file_port, timeout)
    try:
        link.send("REQUEST_UPLOAD_FILE", {"name": name, "size": len(data)})
        p, answer = await _answer(link, "REQUEST_UPLOAD_RESPOND", "upload request", name, timeout)
        if answer != "yes":
            reason = p.get("reason") or f"answer {answer or 'missing'!r}"
            raise TransferRefused(f"upload of {name} refused: {reason}")
        for i in range(0, len(data), CHUNK):
            link.send("UPLOAD_FILE_DATA", data[i : i + CHUNK])
            if i % (CHUNK * 16) == 0:
                await link.writer.drain()
                # drain() does not yield while the socket takes everything: without this a large
                # upload holds the event loop (a frozen screen, a cancel key read only at the end)
                await asyncio.sleep(0)
                if progress is not None:
                    progress(i, len(data))
        link.send("UPLOAD_FILE_FINISH", {"finish": True})
        await link.writer.drain()
        try:
            while True:
                f = await link.next(ack_wait, "upload finish")
                if f.command == C("SEND_INTERRUPT"):
                    raise _interrupted(f, name)
                if f.command == C("UPLOAD_FILE_FINISH"):
                    ack = _json(f)
                    if ack.get("success") is False:
                        raise TransferInterrupted(f"the controller could not store {name}: {ack.get('reason', 'no reason given')}")
                    break
        except TransferTimeout:
            pass  # a controller that does not acknowledge: the data went out, count it done
        except TransferInterrupted as exc:
            if "closed the connection" not in str(exc):
                raise
        if progress is not None:
            progress(len(data), len(data))
        return hashlib.md5(data).hexdigest()
    except asyncio.CancelledError:
        try:
            link.send("SEND_INTERRUPT", {})
        except OSError:
            pass
        raise
    except OSError as exc:
        if isinstance(exc, TransferError):
            raise
        raise TransferInterrupted(f"the connection broke during the upload of {name}: {exc}") from None
    finally:
        await link.close()


async def download(
    host: str, file_port: int, name: str, *, timeout: float = 5.0, progress: Progress | None = None
) -> bytes:
    """Fetch file ``name`` (e.g. ``job/R1/Q1.JBR``); returns its bytes. Raises a TransferError.
    Cancelling the task sends 0x5525 (the controller stops sending)."""
    link = await _Link.open(host, file_port, timeout)
    try:
        link.send("REQUEST_DOWNLOAD_FILE", {"name": name})
        p, answer = await _answer(link, "REQUEST_DOWNLOAD_RESPOND", "download request", name, timeout)
        if answer == "nofile":
            raise NoSuchFile(f"the controller has no file {name}")
        if answer != "yes":
            raise TransferRefused(f"download of {name} refused (answer {answer or 'missing'!r})")
        try:
            size = int(float(p.get("size", 0)))
        except (TypeError, ValueError):
            raise TransferRefused(f"the controller announced {name} without a usable size") from None
        buf = bytearray()
        chunks = 0
        while len(buf) < size:
            f = await link.next(timeout, f"download of {name} ({len(buf)} of {size} bytes)")
            if f.command == C("DOWNLOAD_FILE_DATA"):
                buf += f.data
                chunks += 1
                if chunks % 16 == 0:
                    await asyncio.sleep(0)  # a reader with data at hand never yields: let the loop run
                if progress is not None:
                    progress(len(buf), size)
            elif f.command == C("SEND_INTERRUPT"):
                raise _interrupted(f, name)
        if len(buf) != size:
            link.send("SEND_INTERRUPT", {})
            raise TransferInterrupted(f"{name}: received {len(buf)} bytes, {size} announced")
        link.send("DOWNLOAD_FILE_FINISH", {"finish": True})
        await link.writer.drain()
        return bytes(buf)
    except asyncio.CancelledError:
        try:
            link.send("SEND_INTERRUPT", {})
        except OSError:
            pass
        raise
    finally:
        await link.close()

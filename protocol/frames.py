"""Wire framing: ``4E 66 | LEN u16 BE | CMD u16 BE | DATA | CRC32 u32 BE``.

LEN counts DATA only; the CRC (standard CRC-32) covers LEN+CMD+DATA, every byte after the sync word.
"""

from __future__ import annotations

import json
import struct
from typing import Any

import crcmod

SYNC = b"\x4e\x66"
SYNC_WORD = 0x4E66
HEADER_LEN = 6  # sync + len + cmd
CRC_LEN = 4
OVERHEAD = HEADER_LEN + CRC_LEN
MAX_RECV_LEN = 0xFFFF
#: The controller documents 2000 bytes as its maximum frame data.
DEFAULT_MAX_SEND_LEN = 2000

# Standard CRC-32 (the zlib polynomial, reflected, init/xorout 0xFFFFFFFF).
crc32 = crcmod.mkCrcFun(0x104C11DB7, initCrc=0, rev=True, xorOut=0xFFFFFFFF)

_HEAD = struct.Struct(">HH")
_CRC = struct.Struct(">I")
_PREFIX = struct.Struct(">2sHH")


class ProtocolError(Exception):
    """Bad data from or for the wire: non-JSON payload, oversize frame, unknown command."""


def _json_bytes(payload: Any) -> bytes:
    return json.dumps(payload, separators=(",", ":"), ensure_ascii=True).encode("ascii")


def payload_bytes(payload: Any) -> bytes:
    """The DATA bytes for a payload: dict/list -> compact ASCII JSON, bytes as is, None -> empty."""
    if payload is None:
        return b""
    if isinstance(payload, (bytes, bytearray, memoryview)):
        return bytes(payload)
    if isinstance(payload, str):
        return payload.encode("utf-8")
    dump = getattr(payload, "wire_dict", None)  # pydantic outbound models
    if dump is not None:
        return _json_bytes(dump())
    return _json_bytes(payload)


def encode_frame(command: int, payload: Any = None, *, max_len: int = DEFAULT_MAX_SEND_LEN) -> bytes:
    """Build one frame. Refuses data longer than ``max_len`` (the controller's limit)."""
    data = payload_bytes(payload)
    n = len(data)
    if n > max_len:
        raise ProtocolError(
            f"frame data for command 0x{command:04X} is {n} bytes, over the {max_len}-byte limit"
        )
    if not 0 <= command <= 0xFFFF:
        raise ProtocolError(f"command word {command!r} is not a 16-bit value")
    body = _HEAD.pack(n, command) + data
    return SYNC + body + _CRC.pack(crc32(body))


class Frame:
    """One decoded frame. ``data`` is raw bytes; ``json()`` parses on demand."""

    __slots__ = ("command", "data", "_json")

    def __init__(self, command: int, data: bytes):
        self.command = command
        self.data = data
        self._json: Any = _UNSET

    def json(self) -> Any:
        """Decoded JSON (trailing newline stripped; empty data -> None). Raises ProtocolError."""
        value = self._json
        if value is _UNSET:
            value = self._json = decode_payload(self.data, self.command)
        return value

    def is_json(self) -> bool:
        try:
            self.json()
        except ProtocolError:
            return False
        return True

    @property
    def entry(self):
        """This command's catalog entry, or None for a word the catalog does not know."""
        from .catalog import CATALOG

        return CATALOG.get(self.command)

    @property
    def name(self) -> str:
        entry = self.entry
        return entry.name if entry is not None else f"UNKNOWN_{self.command:04X}"

    def to_bytes(self) -> bytes:
        return encode_frame(self.command, self.data, max_len=MAX_RECV_LEN)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Frame) and other.command == self.command and other.data == self.data

    def __hash__(self) -> int:
        return hash((self.command, self.data))

    def __repr__(self) -> str:
        return f"Frame(0x{self.command:04X} {self.name}, {self.data[:60]!r}{'...' if len(self.data) > 60 else ''})"


_UNSET = object()


def decode_payload(data: bytes, command: int | None = None) -> Any:
    """Parse frame data as JSON the tolerant way (trailing newline/NULs, UTF-8; empty -> None)."""
    if not data:
        return None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProtocolError(_what(command) + f"data is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    text = text.rstrip("\r\n\x00 \t")
    if not text:
        return None
    try:
        return json.loads(text)
    except ValueError as exc:
        raise ProtocolError(_what(command) + f"data is not JSON: {exc}") from None


def _what(command: int | None) -> str:
    return "" if command is None else f"frame 0x{command:04X}: "


class DecoderStats:
    __slots__ = ("frames", "bad_crc", "skipped_bytes", "lookahead_recoveries")

    def __init__(self) -> None:
        self.frames = 0
        self.bad_crc = 0
        self.skipped_bytes = 0
        self.lookahead_recoveries = 0

    def as_dict(self) -> dict[str, int]:
        return {k: getattr(self, k) for k in self.__slots__}

    def __repr__(self) -> str:
        return f"DecoderStats({self.as_dict()})"


class FrameDecoder:
    """Stream decoder: feed it bytes as they arrive, get whole frames back.

    Resynchronises byte by byte on garbage and bad CRCs. When the frame at the head is incomplete,
    it looks ahead for a later complete, CRC-valid frame, so a false sync word with a huge length
    never delays or swallows a real frame behind it. ``feed`` never raises.
    """

    def __init__(self, max_len: int = MAX_RECV_LEN, max_buffer: int = 4 * (MAX_RECV_LEN + OVERHEAD)):
        self.max_len = max_len
        self.max_buffer = max_buffer
        self.stats = DecoderStats()
        self._buf = bytearray()
        # Position up to which look-ahead already found nothing, for the current head.
        self._scanned = 0

    @property
    def buffered(self) -> int:
        return len(self._buf)

    def reset(self) -> None:
        self._buf.clear()
        self._scanned = 0

    def feed(self, data: bytes) -> list[Frame]:
        try:
            return self._feed(data)
        except Exception:  # pragma: no cover - defensive: a decoder bug must not kill the link
            self.stats.skipped_bytes += len(self._buf)
            self.reset()
            return []

    def _feed(self, data: bytes) -> list[Frame]:
        buf = self._buf
        buf += data
        out: list[Frame] = []
        pos = 0
        n = len(buf)
        stats = self.stats
        head_unpack = _HEAD.unpack_from
        crc_unpack = _CRC.unpack_from
        max_len = self.max_len
        while True:
            if n - pos < 2:
                break
            if buf[pos] != 0x4E or buf[pos + 1] != 0x66:
                nxt = buf.find(SYNC, pos + 1)
                if nxt < 0:
                    # Keep a trailing 0x4E: it may be the first half of a sync word.
                    keep = n - 1 if buf[n - 1] == 0x4E else n
                    stats.skipped_bytes += keep - pos
                    pos = keep
                    break
                stats.skipped_bytes += nxt - pos
                pos = nxt
                self._scanned = 0
            if n - pos < HEADER_LEN:
                break
            length, command = head_unpack(buf, pos + 2)
            if length > max_len:
                pos = self._skip_one(pos)
                continue
            end = pos + HEADER_LEN + length + CRC_LEN
            if end > n:
                # Incomplete head: is there a complete valid frame further on?
                later = self._lookahead(pos, n)
                if later < 0:
                    break
                stats.lookahead_recoveries += 1
                stats.skipped_bytes += later - pos
                pos = later
                self._scanned = 0
                continue
            body_end = end - CRC_LEN
            if crc32(memoryview(buf)[pos + 2 : body_end]) != crc_unpack(buf, body_end)[0]:
                stats.bad_crc += 1
                pos = self._skip_one(pos)
                continue
            out.append(Frame(command, bytes(buf[pos + HEADER_LEN : body_end])))
            stats.frames += 1
            pos = end
            self._scanned = 0
        if pos:
            del buf[:pos]
            if self._scanned:
                self._scanned = max(0, self._scanned - pos)
        if len(buf) > self.max_buffer:
            # Only reachable with a bogus head and no valid frame after it: drop the head.
            drop = len(buf) - self.max_buffer
            stats.skipped_bytes += drop
            del buf[:drop]
            self._scanned = 0
        return out

    def _skip_one(self, pos: int) -> int:
        self.stats.skipped_bytes += 1
        self._scanned = 0
        return pos + 1

    def _lookahead(self, pos: int, n: int) -> int:
        """Offset of the first complete CRC-valid frame after ``pos``, or -1."""
        buf = self._buf
        view = memoryview(buf)
        start = max(pos + 1, self._scanned)
        # Where the next call must start again: the first candidate that may still complete.
        resume = -1
        try:
            while True:
                cand = buf.find(SYNC, start)
                if cand < 0 or n - cand < OVERHEAD:
                    break
                length = (buf[cand + 2] << 8) | buf[cand + 3]
                end = cand + HEADER_LEN + length + CRC_LEN
                if length <= self.max_len:
                    if end <= n:
                        body_end = end - CRC_LEN
                        if crc32(view[cand + 2 : body_end]) == _CRC.unpack_from(buf, body_end)[0]:
                            return cand
                    elif resume < 0:
                        resume = cand
                start = cand + 1
        finally:
            view.release()
        tail = max(pos + 1, n - OVERHEAD + 1)
        self._scanned = tail if resume < 0 else min(resume, tail)
        return -1


def parse_hex(text: str) -> bytes:
    """Bytes from hex text: spaces, newlines, ``0x`` prefixes and ``:``/``,`` separators allowed."""
    cleaned = text.replace("0x", " ").replace("0X", " ")
    for sep in ":,;-":
        cleaned = cleaned.replace(sep, " ")
    digits = "".join(cleaned.split())
    if len(digits) % 2:
        raise ProtocolError("hex text has an odd number of digits")
    try:
        return bytes.fromhex(digits)
    except ValueError as exc:
        raise ProtocolError(f"not hex: {exc}") from None

"""Wire framing: ``4E 66 | LEN u16 BE | CMD u16 BE | DATA | CRC32 u32 BE``.

LEN counts DATA only; the CRC (standard CRC-32) covers LEN+CMD+DATA, every byte after
the sync word.
"""

from __future__ import annotations

import json
import json.encoder
import json.scanner
import struct
from heapq import heappop, heappush

import crcmod
from typing import Any

SYNC = b"\x4e\x66"
SYNC_WORD = 0x4E66
HEADER_LEN = 6  # sync + len + cmd
CRC_LEN = 4
OVERHEAD = HEADER_LEN + CRC_LEN
MAX_RECV_LEN = 0xFFFF
#: The controller documents 2000 bytes as its maximum frame data.
DEFAULT_MAX_SEND_LEN = 2000

#: Standard CRC-32 (reflected 0x04C11DB7, init/xorout 0xFFFFFFFF), the function the controller uses.
#: crcmod as the project specifies; tests check it against zlib.crc32. It costs ~6 us more per
#: 2000-byte frame than zlib, a few percent of decoding one (bench/bench_protocol.py).
crc32 = crcmod.mkCrcFun(0x104C11DB7, initCrc=0, rev=True, xorOut=0xFFFFFFFF)


def _register_fun():
    """crcmod's C function and table behind ``crc32``: ``fun(data, 0xFFFFFFFF, table) ^ 0xFFFFFFFF``
    is the CRC. The decoder calls it directly, skipping crc32's Python wrapper (~190 ns a check,
    half the cost of a small frame). Checked against the standard check value, else the wrapper."""
    d = getattr(crc32, "__defaults__", None)
    if d and len(d) == 3 and callable(d[2]):
        _, table, fun = d
        try:
            if fun(b"123456789", 0xFFFFFFFF, table) ^ 0xFFFFFFFF == 0xCBF43926:
                return fun, table
        except Exception:  # noqa: BLE001 - another crcmod layout: use the public function
            pass
    return (lambda data, reg, table: crc32(data) ^ 0xFFFFFFFF), None  # pragma: no cover


_crc_reg, _CRC_TABLE = _register_fun()

_HEAD = struct.Struct(">HH")
_CRC = struct.Struct(">I")
_PREFIX = struct.Struct(">HHH")  # sync, len, cmd

# JSON codec hot paths. json.dumps()/JSONEncoder.encode build a C encoder object on every call,
# and json.loads goes through two Python layers and a regex; the C encoder/scanner made once here
# do the same work in about half the time (the codec benchmark's small frames are dominated by it).
# allow_nan=False: NaN/Infinity are not JSON and a controller would drop the frame silently.
def _unserialisable(obj: Any) -> Any:
    raise TypeError(f"Object of type {type(obj).__name__} is not JSON serializable")


_c_encoder = getattr(json.encoder, "c_make_encoder", None)
if _c_encoder is not None:
    _c_encode = _c_encoder(None, _unserialisable, json.encoder.encode_basestring_ascii, None, ":", ",", False, False, False)

    def _encode_json(payload: Any) -> str:
        return "".join(_c_encode(payload, 0))

else:  # pragma: no cover - Pythons without the C accelerator
    _encode_json = json.JSONEncoder(separators=(",", ":"), ensure_ascii=True, allow_nan=False).encode

_c_scanner = getattr(json.scanner, "c_make_scanner", None)
_scan_json = (_c_scanner or json.scanner.py_make_scanner)(json.JSONDecoder())


class ProtocolError(Exception):
    """Bad data from or for the wire: non-JSON payload, oversize frame, unknown command."""


def _json_bytes(payload: Any) -> bytes:
    try:
        return _encode_json(payload).encode("ascii")
    except (TypeError, ValueError, RecursionError) as exc:
        raise ProtocolError(f"payload cannot be sent as JSON: {exc}") from None


def payload_bytes(payload: Any) -> bytes:
    """The DATA bytes for a payload: dict/list -> compact ASCII JSON, bytes as is, str as UTF-8, None -> empty."""
    if payload is None:
        return b""
    if isinstance(payload, (bytes, bytearray, memoryview)):
        return bytes(payload)
    if isinstance(payload, str):
        return payload.encode("utf-8")
    if type(payload) is not dict and type(payload) is not list:
        dump = getattr(payload, "wire_dict", None)  # pydantic outbound models
        if dump is not None:
            return _json_bytes(dump())
    return _json_bytes(payload)


def encode_frame(command: int, payload: Any = None, *, max_len: int = DEFAULT_MAX_SEND_LEN) -> bytes:
    """Build one frame. Refuses data longer than ``max_len`` (the controller's limit)."""
    if type(command) is not int or not 0 <= command <= 0xFFFF:
        if isinstance(command, bool) or not isinstance(command, int) or not 0 <= command <= 0xFFFF:
            raise ProtocolError(f"command word {command!r} is not a 16-bit integer")
    if type(payload) is dict:  # the common case, inlined
        try:
            data = _encode_json(payload).encode("ascii")
        except (TypeError, ValueError, RecursionError) as exc:
            raise ProtocolError(f"payload cannot be sent as JSON: {exc}") from None
    else:
        data = payload_bytes(payload)
    n = len(data)
    if n > max_len:
        raise ProtocolError(
            f"frame data for command 0x{command:04X} is {n} bytes, over the {max_len}-byte limit"
        )
    body = _HEAD.pack(n, command) + data
    return SYNC + body + _CRC.pack(crc32(body))


_catalog = None


def _catalog_get(code: int):
    # Imported on first use: catalog imports this module.
    global _catalog
    if _catalog is None:
        from .catalog import CATALOG

        _catalog = CATALOG
    return _catalog.get(code)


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
        return _catalog_get(self.command)

    @property
    def name(self) -> str:
        entry = _catalog_get(self.command)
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
    try:
        value, end = _scan_json(text, 0)
    except (StopIteration, ValueError, RecursionError):
        return _decode_slow(text, command)
    if end != len(text) and text[end:].strip("\r\n\x00 \t"):
        return _decode_slow(text, command)
    return value


def _decode_slow(text: str, command: int | None) -> Any:
    """Leading whitespace, trailing NULs, errors: the general path, with a clear message."""
    text = text.strip("\r\n\x00 \t")  # C strings sent with their terminator, stray newlines
    if not text:
        return None
    try:
        return json.loads(text)
    except ValueError as exc:
        raise ProtocolError(_what(command) + f"data is not JSON: {exc}") from None
    except RecursionError:
        raise ProtocolError(_what(command) + "data is JSON nested too deeply") from None


def _what(command: int | None) -> str:
    return "" if command is None else f"frame 0x{command:04X}: "


class DecoderStats:
    """Counters: frames decoded, frames dropped for a bad CRC, bytes skipped while resynchronising,
    times a complete frame was found behind an incomplete (false) head, and failed frames skipped
    whole because the decoder's work budget was spent (a flood of false sync words)."""

    __slots__ = ("frames", "bad_crc", "skipped_bytes", "lookahead_recoveries", "work_limited")

    def __init__(self) -> None:
        self.frames = 0
        self.bad_crc = 0
        self.skipped_bytes = 0
        self.lookahead_recoveries = 0
        self.work_limited = 0

    def as_dict(self) -> dict[str, int]:
        return {k: getattr(self, k) for k in self.__slots__}

    def __repr__(self) -> str:
        return f"DecoderStats({self.as_dict()})"


#: Data words whose DATA is raw bytes (file chunks): a raw chunk may hold complete frames, so a head
#: with one of these words is never looked past (see FrameDecoder). Catalog names, resolved on first use.
RAW_DATA_WORDS = ("UPLOAD_FILE_DATA", "DOWNLOAD_FILE_DATA")
_raw_codes: frozenset[int] | None = None


def raw_data_codes() -> frozenset[int]:
    global _raw_codes
    if _raw_codes is None:
        from .catalog import CATALOG

        _raw_codes = frozenset(CATALOG.code(name) for name in RAW_DATA_WORDS)
    return _raw_codes


# Work budget against floods of false sync words (docs/framing.md). Units: one byte through the CRC.
# Every byte fed earns WORK_PER_BYTE units (the bank holds at most WORK_BANK); work on a candidate
# that turns out not to be a frame costs its CRC'd bytes plus WORK_PER_CANDIDATE (the Python step,
# ~0.5 us, is worth ~200 bytes of crcmod's CRC). Valid frames cost nothing. While the bank is empty
# the decoder skips a failed frame whole instead of byte by byte and waits for an incomplete head
# instead of looking past it, so its cost stays O(bytes fed) on any input.
WORK_PER_BYTE = 4
WORK_PER_CANDIDATE = 200
WORK_BANK = 4 * (MAX_RECV_LEN + OVERHEAD)


class FrameDecoder:
    """Stream decoder: feed it bytes as they arrive, get whole frames back. The rules, and which
    applies where, are in docs/framing.md.

    Resynchronises byte by byte on garbage and bad CRCs. When the frame at the head is incomplete,
    it looks ahead for a later complete, CRC-valid frame, so a false sync word with a huge length
    never delays or swallows a real frame behind it: that frame comes out in the same ``feed`` that
    completes it. The look-ahead is safe only where frame data cannot hold a frame (JSON text), so a
    head whose word carries raw bytes (``RAW_DATA_WORDS``, the file chunks) is awaited whole and
    never searched past, and the look-ahead stops before such a frame still arriving: a chunk that
    holds frames decodes to exactly itself however it is split. ``exact=True`` awaits every head
    (no look-ahead at all): then any frame decodes to itself, and garbage with a false head delays
    what follows until that head's length is in. ``feed`` never raises.

    Work per byte is bounded (``WORK_PER_BYTE``): under a flood of false sync words a failed frame
    is skipped whole (``stats.work_limited``) and heads are awaited; frames inside the flood, or
    less than one maximal frame after it, may be lost; frames after that are decoded.

    ``max_len`` caps the LEN accepted on receive (default 65535, the field's range: real controllers
    send more than the documented 2000). The buffer never holds more than one maximal frame plus
    the last feed.
    """

    def __init__(
        self,
        max_len: int = MAX_RECV_LEN,
        max_buffer: int = 4 * (MAX_RECV_LEN + OVERHEAD),
        *,
        exact: bool = False,
        raw_words: frozenset[int] | None = None,
    ):
        self.max_len = max_len
        self.max_buffer = max_buffer
        self.exact = exact
        self.raw_words = raw_data_codes() if raw_words is None else frozenset(raw_words)
        self.stats = DecoderStats()
        self._buf = bytearray()
        self._credit = WORK_BANK
        # Look-ahead state for an incomplete head kept at offset 0 between feeds: how far the
        # buffer was searched for sync words, and the candidates found there that may still
        # complete (a heap of (end, offset)).
        self._la_valid = False
        self._la_scanned = 0
        self._la_pending: list[tuple[int, int]] = []
        self._la_block = 0  # end of an incomplete raw-data candidate: not searched past before it

    @property
    def buffered(self) -> int:
        return len(self._buf)

    def reset(self) -> None:
        self._buf.clear()
        self._la_valid = False
        self._la_pending = []

    def feed(self, data: bytes) -> list[Frame]:
        try:
            return self._feed(data)
        except Exception:  # pragma: no cover - defensive: a decoder bug must not kill the link
            self.stats.skipped_bytes += len(self._buf)
            self.reset()
            return []

    def _feed(self, data: bytes) -> list[Frame]:
        buf = self._buf
        if type(data) is not bytes:
            data = bytes(data)
        credit = self._credit + WORK_PER_BYTE * len(data)
        self._credit = credit if credit < WORK_BANK else WORK_BANK
        out: list[Frame] = []
        if buf:
            # Leftover from the last read: decode in the bytearray only until past the leftover,
            # then go on in the new bytes themselves (frames slice out of bytes with one copy).
            old = len(buf)
            buf += data
            pos, kept = self._scan(buf, 0, old, out)
            if kept or pos < old:
                self._finish(buf, pos, kept, out)
                return out
            del buf[:]
            pos -= old
        else:
            pos = 0
        # Look-ahead state belongs to a head kept at offset 0 of the buffer, not to ``data``.
        self._la_valid = False
        pos, kept = self._scan(data, pos, len(data), out)
        self._finish(data, pos, kept, out)
        return out

    def _scan(self, src: bytes | bytearray, pos: int, limit: int, out: list[Frame]) -> tuple[int, bool]:
        """Decode frames starting before ``limit``; returns (position, head kept for look-ahead)."""
        n = len(src)
        append = out.append
        stats = self.stats
        prefix = _PREFIX.unpack_from
        crc_unpack = _CRC.unpack_from
        crc_reg = _crc_reg
        table = _CRC_TABLE
        max_len = self.max_len
        is_bytes = type(src) is bytes
        view = memoryview(src)
        # Literals rather than the named constants: this loop is the receive hot path.
        # 10 = OVERHEAD, 6 = HEADER_LEN, 0x4E66 = SYNC_WORD, 200 = WORK_PER_CANDIDATE; a CRC
        # register xor 0xFFFFFFFF is the CRC.
        count = len(out)
        skipped = bad = limited = 0
        credit = self._credit  # the work budget, kept local in this loop (self._credit at the exits)
        stop = min(limit, n - 9)  # a frame needs 10 bytes: pos < n - 9
        try:
            while pos < stop:
                sync, length, command = prefix(src, pos)
                if sync != 0x4E66:
                    nxt = src.find(SYNC, pos + 1)
                    if nxt < 0:
                        break
                    skipped += nxt - pos
                    pos = nxt
                    continue
                if length > max_len:
                    credit -= 200
                    skipped += 1
                    pos += 1
                    continue
                end = pos + 10 + length
                if end > n:
                    # Incomplete head: wait for it whole, or look for a complete valid frame further on.
                    if self.exact or command in self.raw_words or credit <= 0:
                        if pos:
                            self._la_valid = False  # state of an earlier head, not this one
                        return pos, True
                    self._credit = credit
                    later = self._lookahead(src, view, pos, n)
                    credit = self._credit
                    if later < 0:
                        return pos, True
                    stats.lookahead_recoveries += 1
                    skipped += later - pos
                    pos = later
                    continue
                body_end = end - 4
                if crc_reg(view[pos + 2 : body_end], 0xFFFFFFFF, table) ^ 0xFFFFFFFF != crc_unpack(src, body_end)[0]:
                    bad += 1
                    credit -= length + 200
                    # Resync byte by byte; once the work budget is spent, past the whole false frame.
                    if credit > 0:
                        nxt = src.find(SYNC, pos + 1)
                    else:
                        limited += 1
                        nxt = src.find(SYNC, end)
                    if nxt < 0:
                        nxt = pos + 1 if credit > 0 else end
                        skipped += nxt - pos
                        pos = nxt
                        break
                    skipped += nxt - pos
                    pos = nxt
                    continue
                # Frames hold bytes: slice a bytes source directly, copy out of the bytearray once.
                append(Frame(command, src[pos + 6 : body_end] if is_bytes else bytes(view[pos + 6 : body_end])))
                pos = end
            return pos, False
        finally:
            view.release()
            self._credit = credit
            stats.frames += len(out) - count
            if skipped:
                stats.skipped_bytes += skipped
            if bad:
                stats.bad_crc += bad
                stats.work_limited += limited

    def _finish(self, src: bytes | bytearray, pos: int, kept: bool, out: list[Frame]) -> None:
        """Drop what cannot start a frame, keep the rest in the buffer, carry look-ahead state over."""
        n = len(src)
        stats = self.stats
        if not kept and pos < n and (n - pos < 2 or src[pos] != 0x4E or src[pos + 1] != 0x66):
            # Fewer than a frame's worth of bytes, or garbage without a sync word: drop what
            # cannot start a frame. A trailing 0x4E may be the first half of a sync word.
            nxt = src.find(SYNC, pos + 1)
            if nxt < 0:
                nxt = n - 1 if src[n - 1] == 0x4E else n
            stats.skipped_bytes += nxt - pos
            pos = nxt
        if not kept:
            self._la_valid = False
        elif pos and self._la_valid:
            self._la_shift(pos)
        buf = self._buf
        if src is buf:
            if pos:
                del buf[:pos]
        elif pos < n:
            buf += memoryview(src)[pos:]
        if len(buf) > self.max_buffer:  # pragma: no cover - unreachable with max_len < max_buffer
            drop = len(buf) - self.max_buffer
            stats.skipped_bytes += drop
            del buf[:drop]
            self._la_valid = False

    def _la_shift(self, by: int) -> None:
        self._la_scanned -= by
        self._la_block -= by
        self._la_pending = [(e - by, c - by) for e, c in self._la_pending]  # still a heap

    def _lookahead(self, src, view, pos: int, n: int) -> int:
        """Offset of the first complete CRC-valid frame after the head at ``pos``, or -1.

        Work done for the same head in earlier feeds is kept (``pos`` 0 only: a kept head is always
        at the start of the buffer), so a large incomplete head costs O(new bytes) per feed. Each
        candidate checked is charged to the work budget; when it is spent the search stops where it
        is (and resumes there when the budget allows) and the head is awaited meanwhile.

        An incomplete candidate with a raw-data word stops the search until it completes: its data
        may hold complete frames, which must not come out instead of it.
        """
        if pos == 0 and self._la_valid:
            scanned = self._la_scanned
            pending = self._la_pending
            block = self._la_block
        else:
            scanned = pos + 1
            pending = []
            block = 0
        raw_words = self.raw_words
        max_len = self.max_len
        crc_unpack = _CRC.unpack_from
        credit = self._credit
        found = -1
        # Earlier candidates that have completed since, in order of their ends; all are checked
        # (the first valid one in stream order wins), unless the budget runs out first.
        while pending and pending[0][0] <= n:
            end, cand = heappop(pending)
            if _crc_reg(view[cand + 2 : end - CRC_LEN], 0xFFFFFFFF, _CRC_TABLE) ^ 0xFFFFFFFF == crc_unpack(src, end - CRC_LEN)[0]:
                if found < 0 or cand < found:
                    found = cand
            else:
                credit -= end - cand + WORK_PER_CANDIDATE
                if credit <= 0:
                    break
        while found < 0 and credit > 0 and block <= n:
            cand = src.find(SYNC, scanned)
            if cand < 0:
                scanned = max(scanned, n - 1)
                break
            if n - cand < HEADER_LEN:
                scanned = cand  # its length is not in yet: look again next time
                break
            scanned = cand + 1
            credit -= WORK_PER_CANDIDATE
            length = (src[cand + 2] << 8) | src[cand + 3]
            if length > max_len:
                continue
            end = cand + OVERHEAD + length
            if end <= n:
                if _crc_reg(view[cand + 2 : end - CRC_LEN], 0xFFFFFFFF, _CRC_TABLE) ^ 0xFFFFFFFF == crc_unpack(src, end - CRC_LEN)[0]:
                    found = cand
                    break
                credit -= length
            else:
                heappush(pending, (end, cand))
                if (src[cand + 4] << 8) | src[cand + 5] in raw_words:
                    block = end
        self._credit = credit
        self._la_block = block
        self._la_valid = found < 0
        self._la_scanned = scanned
        self._la_pending = pending
        return found


def parse_hex(text: str) -> bytes:
    """Bytes from hex text: spaces, newlines, ``0x`` prefixes and ``:``/``,`` separators allowed."""
    cleaned = text.replace("0x", " ").replace("0X", " ")
    for sep in ":,;-":
        cleaned = cleaned.replace(sep, " ")
    digits = "".join(cleaned.split())
    if len(digits) % 2:
        raise ProtocolError("hex text has an odd number of digits")
    bad = next((c for c in digits if c not in "0123456789abcdefABCDEF"), None)
    if bad is not None:  # say which character, in the user's terms rather than fromhex()'s
        raise ProtocolError(f"not hex: {bad!r} is not a hex digit")
    return bytes.fromhex(digits)

"""Frame codec: the spec's example frames, CRC, and the stream decoder under garbage and splits,
frames that hold frames (exact decoding), and the decoder's work on crafted garbage."""

from __future__ import annotations

import math
import random
import sys
import zlib

import crcmod
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from protocol import CATALOG
import protocol.frames as frames_module
from protocol.frames import (
    DEFAULT_MAX_SEND_LEN,
    MAX_RECV_LEN,
    OVERHEAD,
    SYNC,
    WORK_BANK,
    WORK_PER_BYTE,
    Frame,
    FrameDecoder,
    ProtocolError,
    crc32,
    decode_payload,
    encode_frame,
    parse_hex,
    payload_bytes,
    raw_data_codes,
)

SERVO_SET = CATALOG.code("SERVO_STATUS_SET")
SERVO_R = CATALOG.code("SERVO_STATUS_RESPOND")

# The two example frames at the top of the vendor's protocol specification.
SPEC_WITH_NEWLINE = (
    "4e 66 00 17 20 01 7b 22 72 6f 62 6f 74 22 3a 31 2c 22 73 74 61 74 75 73 22 3a 30 7d 0a 6b 92 6d ff"
)
SPEC_WITHOUT_NEWLINE = (
    "4e 66 00 16 20 01 7b 22 72 6f 62 6f 74 22 3a 31 2c 22 73 74 61 74 75 73 22 3a 30 7d 53 dd eb 72"
)

reference_crc = crcmod.mkCrcFun(0x104C11DB7, initCrc=0, rev=True, xorOut=0xFFFFFFFF)


# ------------------------------------------------------------ the spec's frames


def test_spec_example_with_newline_byte_for_byte():
    expected = parse_hex(SPEC_WITH_NEWLINE)
    assert encode_frame(SERVO_SET, b'{"robot":1,"status":0}\n') == expected
    (frame,) = FrameDecoder().feed(expected)
    assert frame.command == SERVO_SET and frame.name == "SERVO_STATUS_SET"
    assert frame.data == b'{"robot":1,"status":0}\n'
    assert frame.json() == {"robot": 1, "status": 0}
    assert expected[-4:].hex() == "6b926dff"


def test_spec_example_without_newline_byte_for_byte():
    expected = parse_hex(SPEC_WITHOUT_NEWLINE)
    # A dict is sent as compact JSON in its own key order, without a newline: the spec's second frame.
    assert encode_frame(SERVO_SET, {"robot": 1, "status": 0}) == expected
    (frame,) = FrameDecoder().feed(expected)
    assert frame.json() == {"robot": 1, "status": 0}
    assert frame.to_bytes() == expected
    assert expected[-4:].hex() == "53ddeb72"


def test_crc_is_the_standard_crc32():
    assert crc32(b"123456789") == 0xCBF43926 == reference_crc(b"123456789")
    body = parse_hex(SPEC_WITH_NEWLINE)[2:-4]
    assert crc32(body) == 0x6B926DFF


@given(st.binary(max_size=3000))
def test_crc_matches_crcmod(data):
    assert crc32(data) == reference_crc(data) == zlib.crc32(data)


# ------------------------------------------------------------------ encoding


def test_send_limit_default_2000_and_configurable():
    assert DEFAULT_MAX_SEND_LEN == 2000
    assert len(encode_frame(SERVO_SET, b"x" * 2000)) == 2000 + OVERHEAD
    with pytest.raises(ProtocolError, match="2001 bytes, over the 2000-byte limit"):
        encode_frame(SERVO_SET, b"x" * 2001)
    assert len(encode_frame(SERVO_SET, b"x" * 5000, max_len=8000)) == 5000 + OVERHEAD
    with pytest.raises(ProtocolError, match="over the 100-byte limit"):
        encode_frame(SERVO_SET, {"text": "y" * 200}, max_len=100)


@pytest.mark.parametrize("command", [-1, 0x10000, "SERVO_STATUS_SET", 1.0, True, None])
def test_bad_command_word_refused(command):
    with pytest.raises(ProtocolError, match="16-bit"):
        encode_frame(command, {})


def _circular():
    d = {}
    d["self"] = d
    return d


@pytest.mark.parametrize("payload", [{"v": math.nan}, {"v": math.inf}, {"v": object()}, {1j: 1}, [math.nan], _circular()])
def test_unsendable_payload_is_a_protocol_error(payload):
    with pytest.raises(ProtocolError, match="cannot be sent as JSON"):
        encode_frame(SERVO_SET, payload)


def test_payload_bytes_kinds():
    class Outbound:
        def wire_dict(self):
            return {"robot": 1, "status": 1}

    assert payload_bytes(None) == b""
    assert payload_bytes(b"\x00\x01") == b"\x00\x01"
    assert payload_bytes(bytearray(b"ab")) == b"ab"
    assert payload_bytes("伺服") == "伺服".encode()
    assert payload_bytes({"text": "伺服"}) == b'{"text":"\\u4f3a\\u670d"}'  # ASCII-escaped on the wire
    assert payload_bytes([1, 2.5]) == b"[1,2.5]"
    assert payload_bytes(Outbound()) == b'{"robot":1,"status":1}'


def test_decode_payload_tolerance():
    assert decode_payload(b"") is None
    assert decode_payload(b"\n") is None
    assert decode_payload(b'{"a":1}\n') == {"a": 1}
    assert decode_payload(b'{"a":1}\x00') == {"a": 1}
    assert decode_payload(b'{"a":1}\r\n\x00\x00') == {"a": 1}
    assert decode_payload('{"text":"伺服未连接"}\n'.encode()) == {"text": "伺服未连接"}
    with pytest.raises(ProtocolError, match="not UTF-8"):
        decode_payload(b"\xff\xfe{}", SERVO_R)
    with pytest.raises(ProtocolError, match=r"frame 0x.*: data is not JSON"):
        decode_payload(b'{"robot"=1}', SERVO_R)
    assert decode_payload(b' \r\n {"a": [1, 2.5, "x"]} ') == {"a": [1, 2.5, "x"]}
    assert decode_payload(b"0") == 0 and decode_payload(b"null\n") is None
    with pytest.raises(ProtocolError, match="Extra data"):
        decode_payload(b'{"a":1} {"b":2}')
    with pytest.raises(ProtocolError, match="data is not JSON"):
        decode_payload(b'{"a":1')
    with pytest.raises(ProtocolError, match="nested too deeply"):
        decode_payload(b"[" * 100000 + b"]" * 100000)


def test_frame_json_is_cached_and_names():
    frame = Frame(SERVO_R, b'{"robot":1,"status":3}')
    assert frame.json() is frame.json()
    assert frame.is_json()
    assert not Frame(SERVO_R, b"\x01").is_json()
    unknown = next(code for code in range(0xFFFF, 0, -1) if CATALOG.get(code) is None)
    assert Frame(unknown, b"").name == f"UNKNOWN_{unknown:04X}"
    assert Frame(unknown, b"").entry is None
    assert Frame(SERVO_R, b"x") == Frame(SERVO_R, b"x") and len({Frame(SERVO_R, b"x"), Frame(SERVO_R, b"x")}) == 1


def test_parse_hex():
    assert parse_hex("4e 66\n00 17") == b"\x4e\x66\x00\x17"
    assert parse_hex("0x4E,0x66:00-17") == b"\x4e\x66\x00\x17"
    with pytest.raises(ProtocolError, match="odd number"):
        parse_hex("4e 6")
    with pytest.raises(ProtocolError, match="not hex: 'z' is not a hex digit"):  # not fromhex()'s wording
        parse_hex("zz")
    with pytest.raises(ProtocolError, match="'g' is not a hex digit"):
        parse_hex("4e 6g")


# ------------------------------------------------------------------ decoding


def test_several_frames_in_one_read_and_one_frame_in_many():
    frames = [encode_frame(SERVO_R, {"robot": r, "status": 1}) for r in range(1, 5)]
    dec = FrameDecoder()
    assert [f.json()["robot"] for f in dec.feed(b"".join(frames))] == [1, 2, 3, 4]
    out = []
    for byte in b"".join(frames):
        out += dec.feed(bytes([byte]))
    assert [f.json()["robot"] for f in out] == [1, 2, 3, 4]
    assert dec.buffered == 0
    assert dec.stats.frames == 8


def test_accepts_bytearray_and_memoryview():
    frame = encode_frame(SERVO_R, {"robot": 1})
    dec = FrameDecoder()
    assert dec.feed(bytearray(frame))[0].data == b'{"robot":1}'
    got = dec.feed(memoryview(frame))
    assert type(got[0].data) is bytes


def test_stray_sync_byte_does_not_stall():
    frame = encode_frame(SERVO_R, {"robot": 1, "status": 2})
    dec = FrameDecoder()
    assert dec.feed(b"\x4e" + frame) == [Frame(SERVO_R, b'{"robot":1,"status":2}')]
    # A trailing 0x4E may be half a sync word: kept until the next byte says otherwise.
    assert dec.feed(b"xx\x4e") == []
    assert dec.buffered == 1
    assert dec.feed(frame[1:]) == [Frame(SERVO_R, b'{"robot":1,"status":2}')]
    assert dec.feed(b"\x4e\x4e\x4e" + frame)[0].command == SERVO_R


def test_corrupted_crc_dropped_and_counted():
    good = encode_frame(SERVO_R, {"robot": 1, "status": 1})
    bad = bytearray(encode_frame(SERVO_R, {"robot": 2, "status": 1}))
    bad[-2] ^= 0x01
    bad_data = bytearray(encode_frame(SERVO_R, {"robot": 3, "status": 1}))
    bad_data[8] ^= 0x20
    dec = FrameDecoder()
    out = dec.feed(b"abc" + bytes(bad) + good + bytes(bad_data) + good)
    assert [f.json()["robot"] for f in out] == [1, 1]
    assert dec.stats.as_dict() == {
        "frames": 2,
        "bad_crc": 2,
        "skipped_bytes": 3 + len(bad) + len(bad_data),
        "lookahead_recoveries": 0,
        "work_limited": 0,
    }


def test_lengths_up_to_65535_accepted_on_receive():
    big = encode_frame(SERVO_R, b"z" * MAX_RECV_LEN, max_len=MAX_RECV_LEN)
    dec = FrameDecoder()
    out = []
    for i in range(0, len(big), 1460):  # as TCP segments
        out += dec.feed(big[i : i + 1460])
    assert len(out) == 1 and len(out[0].data) == 65535
    real_1737 = encode_frame(SERVO_R, {"text": "a" * 1725}, max_len=MAX_RECV_LEN)
    assert FrameDecoder().feed(real_1737)[0].json()["text"] == "a" * 1725


def test_receive_cap_configurable():
    frame = encode_frame(SERVO_R, b"q" * 3000, max_len=MAX_RECV_LEN)
    small = encode_frame(SERVO_R, {"robot": 1})
    dec = FrameDecoder(max_len=2000)
    assert dec.feed(frame + small) == [Frame(SERVO_R, b'{"robot":1}')]


def test_false_sync_with_huge_length_before_a_valid_frame():
    frame = encode_frame(SERVO_R, {"robot": 1, "status": 3})
    false_head = SYNC + b"\xff\xff" + b"\x20\x03"
    dec = FrameDecoder()
    stream = b"noise" + false_head + b"more noise" + frame
    outputs = [dec.feed(stream[i : i + 7]) for i in range(0, len(stream), 7)]
    last_chunk = (len(stream) - 1) // 7
    # The frame comes out in the very feed that completes it, not when 64 KiB more arrive.
    assert [i for i, got in enumerate(outputs) if got] == [last_chunk]
    assert outputs[last_chunk] == [Frame(SERVO_R, b'{"robot":1,"status":3}')]
    assert dec.stats.lookahead_recoveries == 1
    # The false head is gone: the next frame is decoded straight away.
    assert dec.feed(frame) == [Frame(SERVO_R, b'{"robot":1,"status":3}')]


def test_two_false_heads_and_later_frames_each_complete_on_time():
    frames = [encode_frame(SERVO_R, {"robot": r}) for r in range(3)]
    stream = SYNC + b"\x40\x00\x00\x01" + b"g" * 5 + SYNC + b"\x30\x00\x00\x02" + b"".join(frames)
    dec = FrameDecoder()
    got = []
    for i in range(len(stream)):
        for f in dec.feed(stream[i : i + 1]):
            got.append((i, f.json()["robot"]))
    ends = []
    offset = len(stream) - sum(map(len, frames))
    for f in frames:
        offset += len(f)
        ends.append(offset - 1)
    assert got == [(ends[0], 0), (ends[1], 1), (ends[2], 2)]


def test_garbage_only_keeps_the_buffer_bounded():
    dec = FrameDecoder()
    rnd = random.Random(7)
    for _ in range(200):
        dec.feed(bytes(rnd.randrange(256) for _ in range(997)))
        assert dec.buffered <= MAX_RECV_LEN + OVERHEAD + 997
    head = SYNC + b"\xff\xfe\x00\x00"
    dec = FrameDecoder()
    for _ in range(100):
        dec.feed(head + b"\x00" * 1000)
        assert dec.buffered <= MAX_RECV_LEN + OVERHEAD + 1006


# ------------------------------------------------------------ property tests

frame_specs = st.tuples(st.integers(0, 0xFFFF), st.binary(max_size=300))
garbage = st.binary(max_size=40)
# A false head with a raw-data word is awaited whole, not looked past (tested on its own below).
false_heads = st.tuples(st.integers(0, 0xFFFF), st.integers(0, 0xFFFF).filter(lambda c: c not in raw_data_codes())).map(
    lambda lc: SYNC + lc[0].to_bytes(2, "big") + lc[1].to_bytes(2, "big")
)


@st.composite
def streams(draw):
    """Valid frames with garbage (sometimes containing false sync words) before each one."""
    specs = draw(st.lists(frame_specs, max_size=8))
    parts, frames = [], []
    for cmd, data in specs:
        junk = draw(garbage)
        if draw(st.booleans()):
            junk += draw(false_heads) + draw(garbage)
        parts.append(junk)
        frame = encode_frame(cmd, data, max_len=MAX_RECV_LEN)
        parts.append(frame)
        frames.append((cmd, data))
    parts.append(draw(garbage))
    return parts, frames


def _split(data: bytes, cuts: list[int]) -> list[bytes]:
    points = sorted({c % (len(data) + 1) for c in cuts} | {0, len(data)})
    return [data[a:b] for a, b in zip(points, points[1:])]


def _garbage_forms_no_frame(parts) -> bool:
    """True unless some garbage part holds a complete CRC-valid frame by itself (then it is real)."""
    for i in range(0, len(parts), 2):
        if FrameDecoder().feed(parts[i]):
            return False
    return True


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(streams(), st.lists(st.integers(0, 10**6), max_size=30))
def test_valid_frames_always_recovered_in_the_feed_that_completes_them(stream, cuts):
    parts, frames = stream
    assume(_garbage_forms_no_frame(parts))
    data = b"".join(parts)
    # Where each valid frame ends in the stream.
    ends, offset = [], 0
    for i, part in enumerate(parts):
        offset += len(part)
        if i % 2 == 1:
            ends.append(offset)
    dec = FrameDecoder()
    got, fed = [], 0
    for chunk in _split(data, cuts):
        start, fed = fed, fed + len(chunk)
        for frame in dec.feed(chunk):
            got.append((frame.command, frame.data, start, fed))
    assert [(c, d) for c, d, _, _ in got] == frames
    for (_, _, start, stop), end in zip(got, ends):
        assert start < end <= stop  # emitted by the feed holding the frame's last byte
    assert dec.stats.frames == len(frames)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=4000), st.lists(st.integers(0, 10**6), max_size=20))
def test_random_bytes_never_raise(data, cuts):
    dec = FrameDecoder()
    for chunk in _split(data, cuts):
        for frame in dec.feed(chunk):
            assert isinstance(frame.data, bytes)
            try:
                frame.json()
            except ProtocolError:
                pass
    assert dec.buffered <= len(data)


@settings(max_examples=200, deadline=None)
@given(st.lists(frame_specs, min_size=1, max_size=5), st.integers(0, 10**6), st.integers(0, 7))
def test_corrupted_frame_never_hides_the_next_one(specs, where, bit):
    encoded = [encode_frame(c, d, max_len=MAX_RECV_LEN) for c, d in specs]
    victim = bytearray(encoded[0])
    index = 2 + where % (len(victim) - 2)  # anywhere after the sync word
    victim[index] ^= 1 << bit
    dec = FrameDecoder()
    out = dec.feed(bytes(victim) + b"".join(encoded[1:]))
    expected = [(c, d) for c, d in specs[1:]]
    # A flipped length bit may make the corrupted head swallow later frames only if they also
    # fail to complete a valid frame behind it; the look-ahead recovers them.
    assert [(f.command, f.data) for f in out] == expected


# ------------------------------------------------- frames that hold frames (exact decoding)

RAW_WORDS = sorted(raw_data_codes())
UPLOAD_DATA = CATALOG.code("UPLOAD_FILE_DATA")
small_frames = st.tuples(st.integers(0, 0xFFFF), st.binary(max_size=60)).map(
    lambda cd: encode_frame(cd[0], cd[1], max_len=MAX_RECV_LEN)
)


@st.composite
def data_holding_frames(draw):
    """Raw data (a capture, a trace, a file of frames): complete frames, with bytes between."""
    parts = []
    for frame in draw(st.lists(small_frames, min_size=1, max_size=4)):
        parts.append(draw(st.binary(max_size=6)))
        parts.append(frame)
    parts.append(draw(st.binary(max_size=6)))
    return b"".join(parts)


def _two_reads_every_offset(make, outer: bytes) -> list[list[Frame]]:
    results = []
    for cut in range(len(outer) + 1):
        dec = make()
        results.append(dec.feed(outer[:cut]) + dec.feed(outer[cut:]))
        assert dec.buffered == 0
    return results


def test_raw_data_words_are_the_file_chunks():
    assert raw_data_codes() == {CATALOG.code("UPLOAD_FILE_DATA"), CATALOG.code("DOWNLOAD_FILE_DATA")}


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 0xFFFF), data_holding_frames())
def test_exact_decoder_a_frame_holding_frames_decodes_to_itself_split_anywhere(command, data):
    outer = encode_frame(command, data, max_len=MAX_RECV_LEN)
    for got in _two_reads_every_offset(lambda: FrameDecoder(exact=True), outer):
        assert got == [Frame(command, data)]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(RAW_WORDS), data_holding_frames())
def test_raw_data_word_holding_frames_decodes_to_itself_on_any_decoder(command, data):
    outer = encode_frame(command, data, max_len=MAX_RECV_LEN)
    for got in _two_reads_every_offset(FrameDecoder, outer):
        assert got == [Frame(command, data)]


@settings(max_examples=60, deadline=None)
@given(st.lists(data_holding_frames(), min_size=1, max_size=4), st.lists(st.integers(0, 10**6), max_size=12))
def test_exact_decoder_chunks_of_a_file_of_frames_come_out_whole(chunks, cuts):
    stream = b"".join(encode_frame(UPLOAD_DATA, c, max_len=MAX_RECV_LEN) for c in chunks)
    dec = FrameDecoder(exact=True)
    got = [f for part in _split(stream, cuts) for f in dec.feed(part)]
    assert [f.data for f in got] == chunks and dec.buffered == 0


@settings(max_examples=150, deadline=None)
@given(garbage, false_heads, garbage, data_holding_frames(), st.lists(st.integers(0, 10**6), max_size=4))
def test_a_raw_chunk_behind_garbage_is_never_looked_into(junk, head, junk2, data, cuts):
    # The look-ahead past a false head must not hand out a frame from inside a chunk still arriving.
    assume(_garbage_forms_no_frame([junk + head + junk2]))
    stream = junk + head + junk2 + encode_frame(UPLOAD_DATA, data, max_len=MAX_RECV_LEN)
    dec = FrameDecoder()
    got = [f for part in _split(stream, cuts) for f in dec.feed(part)]
    assert got == [Frame(UPLOAD_DATA, data)]


def test_look_ahead_stays_on_json_words_and_is_off_in_exact_mode():
    """The trade-off, pinned: a false head with a JSON word is looked past (the frame behind it comes
    out at once); the exact decoder waits for the head's length, then finds the same frame."""
    frame = encode_frame(SERVO_R, {"robot": 1})
    false_head = SYNC + b"\x00\x40" + SERVO_R.to_bytes(2, "big")
    assert FrameDecoder().feed(false_head + frame) == [Frame(SERVO_R, b'{"robot":1}')]
    exact = FrameDecoder(exact=True)
    assert exact.feed(false_head + frame) == []
    assert exact.feed(b"\x00" * 0x40) == [Frame(SERVO_R, b'{"robot":1}')]
    raw_head = SYNC + b"\x00\x40" + UPLOAD_DATA.to_bytes(2, "big")
    dec = FrameDecoder()
    assert dec.feed(raw_head + frame) == []  # could be a chunk holding this frame: wait for it
    assert dec.feed(b"\x00" * 0x40) == [Frame(SERVO_R, b'{"robot":1}')]


# ------------------------------------------------- work on crafted garbage (counted, not timed)

_rnd = random.Random(11)
GARBAGE = {
    "4E 66": b"\x4e\x66" * 32768,
    "4E 66 FF FF": b"\x4e\x66\xff\xff" * 65536,
    "4E 66 00 00": b"\x4e\x66\x00\x00" * 16384,
    "4E 66 + random length": b"".join(b"\x4e\x66" + _rnd.randbytes(2) for _ in range(16384)),
    "10-byte frames, bad CRC": b"".join(b"\x4e\x66\x00\x00\x20\x03" + _rnd.randbytes(4) for _ in range(6554)),
    "random": _rnd.randbytes(65536),
}


def _decoder_work(monkeypatch, dec: FrameDecoder, chunks) -> tuple[int, int]:
    """(bytes put through the CRC, Python and C calls made) while ``dec`` decodes ``chunks``."""
    crc_bytes = [0]
    for name in ("crc32", "_crc_reg"):  # whichever the decoder calls
        real = getattr(frames_module, name, None)
        if real is not None:

            def counting(data, *args, _real=real):
                crc_bytes[0] += len(data)
                return _real(data, *args)

            monkeypatch.setattr(frames_module, name, counting)
    calls = [0]

    def profile(frame, event, arg):
        if event == "call" or event == "c_call":
            calls[0] += 1

    sys.setprofile(profile)
    try:
        for chunk in chunks:
            dec.feed(chunk)
    finally:
        sys.setprofile(None)
    return crc_bytes[0], calls[0]


@pytest.mark.parametrize("exact", [False, True], ids=["default", "exact"])
@pytest.mark.parametrize("read", [65536, 1460])
@pytest.mark.parametrize("name", list(GARBAGE))
def test_work_on_crafted_garbage_is_linear_in_its_size(monkeypatch, name, read, exact):
    data = GARBAGE[name]
    chunks = [data[i : i + read] for i in range(0, len(data), read)]
    crc_bytes, calls = _decoder_work(monkeypatch, FrameDecoder(exact=exact), chunks)
    # The budget: a bank of WORK_BANK, WORK_PER_BYTE per byte fed, and at most each byte once more
    # in a false frame skipped whole. Before the budget, "4E 66" cost 20,000 CRC bytes per byte.
    assert crc_bytes <= WORK_BANK + (WORK_PER_BYTE + 1) * len(data)
    assert calls <= len(data)  # fewer than one call per byte; a 10-byte frame takes about five


def test_frames_after_a_flood_are_decoded(monkeypatch):
    frames = [encode_frame(SERVO_R, {"robot": r, "status": 1}) for r in range(20)]
    flood = GARBAGE["4E 66 FF FF"] + GARBAGE["10-byte frames, bad CRC"] * 4
    # Every false frame in the flood ends within one maximal frame after it.
    stream = flood + b"\x00" * (MAX_RECV_LEN + OVERHEAD) + b"".join(frames)
    for exact in (False, True):
        dec = FrameDecoder(exact=exact)
        got = [f for i in range(0, len(stream), 4096) for f in dec.feed(stream[i : i + 4096])]
        assert [f.json()["robot"] for f in got] == list(range(20))
        assert dec.stats.work_limited > 0

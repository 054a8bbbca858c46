"""Protocol benchmarks: frame codec throughput and client request round trip on loopback.

Run: ``.venv/bin/python bench/bench_protocol.py [--quick]``. Prints figures, asserts nothing.

Codec figures compare ``protocol.frames`` (encode_frame; FrameDecoder.feed in 64 KiB reads, as the
client reads; Frame.json) with a minimal baseline measured in the same run: struct + zlib.crc32 +
json with a prebuilt compact encoder, no validation, no resync, whole buffer at once. Target: the
full codec within 1.5x of the baseline.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import random
import statistics
import struct
import sys
import time
import zlib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from protocol import CATALOG, ControllerClient, FrameDecoder, encode_frame  # noqa: E402
from protocol.frames import MAX_RECV_LEN  # noqa: E402

SERVO_Q = CATALOG.code("SERVO_STATUS_INQUIRE")
SERVO_R = CATALOG.code("SERVO_STATUS_RESPOND")
READ_SIZE = 65536

# ------------------------------------------------------------------ baseline

_PREFIX = struct.Struct(">HHH")
_HEAD = struct.Struct(">HH")
_CRC = struct.Struct(">I")
_dumps = json.JSONEncoder(separators=(",", ":")).encode
_loads = json.loads


def base_encode(cmd: int, payload) -> bytes:
    data = _dumps(payload).encode()
    body = _HEAD.pack(len(data), cmd) + data
    return b"\x4e\x66" + body + _CRC.pack(zlib.crc32(body))


def base_decode(buf: bytes) -> list:
    out = []
    pos, n = 0, len(buf)
    while pos + 10 <= n:
        _, length, cmd = _PREFIX.unpack_from(buf, pos)
        end = pos + 10 + length
        if zlib.crc32(buf[pos + 2 : end - 4]) != _CRC.unpack_from(buf, end - 4)[0]:
            raise ValueError("bad crc")
        out.append((cmd, _loads(buf[pos + 6 : end - 4])))
        pos = end
    return out


def base_frames(buf: bytes) -> list:
    """Baseline framing alone (no JSON)."""
    out = []
    pos, n = 0, len(buf)
    while pos + 10 <= n:
        _, length, cmd = _PREFIX.unpack_from(buf, pos)
        end = pos + 10 + length
        if zlib.crc32(buf[pos + 2 : end - 4]) != _CRC.unpack_from(buf, end - 4)[0]:
            raise ValueError("bad crc")
        out.append((cmd, buf[pos + 6 : end - 4]))
        pos = end
    return out


def full_frames(buf: bytes) -> list:
    dec = FrameDecoder()
    out = []
    for i in range(0, len(buf), READ_SIZE):
        out += dec.feed(buf[i : i + READ_SIZE])
    return out


def full_decode(buf: bytes) -> list:
    dec = FrameDecoder()
    out = []
    for i in range(0, len(buf), READ_SIZE):
        for frame in dec.feed(buf[i : i + READ_SIZE]):
            out.append((frame.command, frame.json()))
    return out


# ------------------------------------------------------------------ payloads


def payload_of_size(frame_size: int, seed: int = 0) -> dict:
    """A realistic-looking payload whose frame is about ``frame_size`` bytes."""
    rnd = random.Random(seed)
    if frame_size <= 40:
        return {"robot": 1, "status": rnd.randrange(4)}
    payload = {"robot": 1, "coord": 0, "pos": [round(rnd.uniform(-180, 180), 6) for _ in range(7)]}
    while len(_dumps(payload)) + 10 < frame_size - 100:
        key = f"v{len(payload)}"
        payload[key] = [round(rnd.uniform(-1000, 1000), 4) for _ in range(4)] + [f"name{rnd.randrange(999)}"]
    # pad to the exact size with a string
    gap = frame_size - 10 - len(_dumps(payload)) - len(',"pad":""')
    if gap > 0:
        payload["pad"] = "x" * gap
    return payload


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def bench_codec(label: str, frames: list[tuple[int, dict]], repeat: int) -> None:
    n = len(frames)
    encoded = [encode_frame(c, p, max_len=MAX_RECV_LEN) for c, p in frames]
    assert encoded == [base_encode(c, p) for c, p in frames]  # same bytes, so the comparison is fair
    stream = b"".join(encoded)
    assert full_decode(stream) == base_decode(stream)

    def enc_full():
        for c, p in frames:
            encode_frame(c, p, max_len=MAX_RECV_LEN)

    def enc_base():
        for c, p in frames:
            base_encode(c, p)

    t_enc_full = best_of(enc_full, repeat)
    t_enc_base = best_of(enc_base, repeat)
    t_dec_full = best_of(lambda: full_decode(stream), repeat)
    t_dec_base = best_of(lambda: base_decode(stream), repeat)
    t_frm_full = best_of(lambda: full_frames(stream), repeat)
    t_frm_base = best_of(lambda: base_frames(stream), repeat)
    t_full = t_enc_full + t_dec_full
    t_base = t_enc_base + t_dec_base
    avg = len(stream) / n
    print(
        f"{label:<22} {avg:7.0f} B | encode {n / t_enc_full:>9,.0f}/s ({t_enc_full / t_enc_base:4.2f}x) "
        f"| decode {n / t_dec_full:>9,.0f}/s ({t_dec_full / t_dec_base:4.2f}x) "
        f"| enc+dec {n / t_full:>9,.0f}/s vs base {n / t_base:>9,.0f}/s = {t_full / t_base:4.2f}x "
        f"| {len(stream) / t_dec_full / 1e6:6.1f} MB/s decoded "
        f"| framing alone {n / t_frm_full:>9,.0f}/s ({t_frm_full / t_frm_base:4.2f}x)"
    )


def bench_resync(repeat: int) -> None:
    """Decoder cost under hostile input: garbage between frames, and false heads with big lengths."""
    rnd = random.Random(3)
    frame = encode_frame(SERVO_R, payload_of_size(200))
    parts = []
    for _ in range(2000):
        parts.append(bytes(rnd.randrange(256) for _ in range(rnd.randrange(0, 30))))
        if rnd.random() < 0.2:
            parts.append(b"\x4e\x66\xff\xf0\x20\x03")
        parts.append(frame)
    stream = b"".join(parts)
    for read in (READ_SIZE, 1460, 64):

        def run():
            dec = FrameDecoder()
            got = 0
            for i in range(0, len(stream), read):
                got += len(dec.feed(stream[i : i + read]))
            assert got == 2000, got

        t = best_of(run, repeat)
        print(f"resync, {read:>5}-byte reads: {2000 / t:>9,.0f} frames/s ({len(stream) / t / 1e6:5.1f} MB/s) "
              f"with garbage and false 65 KiB heads between frames")


# ------------------------------------------------------------------ round trip


async def bench_round_trip(count: int) -> None:
    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        dec = FrameDecoder()
        while data := await reader.read(READ_SIZE):
            for f in dec.feed(data):
                if f.command == SERVO_Q:
                    writer.write(encode_frame(SERVO_R, {"robot": f.json()["robot"], "status": 1}))

    server = await asyncio.start_server(serve, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]

    # Baseline: the same exchange with bare asyncio streams and the bare codec.
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    bare = []
    req = base_encode(SERVO_Q, {"robot": 1})
    for _ in range(count):
        t = time.perf_counter()
        writer.write(req)
        head = await reader.readexactly(6)
        length = int.from_bytes(head[2:4], "big")
        rest = await reader.readexactly(length + 4)
        _loads(rest[:-4])
        bare.append(time.perf_counter() - t)
    writer.close()
    await writer.wait_closed()

    # protocol="22.07": this server answers only the servo query, not the generation probe
    client = ControllerClient(heartbeat_interval=None, link_timeout=None, reconnect=False, protocol="22.07")
    await client.connect("127.0.0.1", port)
    # Warm-up: the first request imports the payload models (pydantic) for outbound validation.
    for _ in range(50):
        await client.request(SERVO_Q, {"robot": 1})
    samples = []
    for _ in range(count):
        t = time.perf_counter()
        await client.request(SERVO_Q, {"robot": 1})
        samples.append(time.perf_counter() - t)
    t = time.perf_counter()
    await asyncio.gather(*(client.request(SERVO_Q, {"robot": 1}) for _ in range(count)))
    concurrent = time.perf_counter() - t
    await client.close()
    server.close()
    await server.wait_closed()

    def pct(xs, q):
        xs = sorted(xs)
        return xs[min(len(xs) - 1, int(q * len(xs)))] * 1e6

    print(
        f"client request round trip, loopback, {count} sequential: p50 {pct(samples, 0.5):6.0f} us, "
        f"p99 {pct(samples, 0.99):6.0f} us, mean {statistics.mean(samples) * 1e6:6.0f} us, max {max(samples) * 1e6:6.0f} us "
        f"(bare asyncio + codec: p50 {pct(bare, 0.5):5.0f} us, p99 {pct(bare, 0.99):5.0f} us)"
    )
    print(f"client, {count} concurrent same-word requests: {count / concurrent:,.0f} requests/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames and repeats")
    args = parser.parse_args()
    scale = 5 if args.quick else 1
    repeat = 3 if args.quick else 7
    print(f"Python {sys.version.split()[0]}, best of {repeat}")
    for size, count in ((30, 20000), (200, 20000), (2000, 4000)):
        payload = payload_of_size(size)
        frames = [(SERVO_R, payload)] * (count // scale)
        bench_codec(f"{size}-byte frames", frames, repeat)
    rnd = random.Random(1)
    sizes = [30, 200, 2000]
    mixed = [(SERVO_R, payload_of_size(rnd.choices(sizes, weights=(70, 25, 5))[0], seed=i)) for i in range(10000 // scale)]
    bench_codec(f"{len(mixed)} mixed frames", mixed, repeat)
    bench_resync(repeat)
    asyncio.run(bench_round_trip(2000 // scale))


if __name__ == "__main__":
    main()

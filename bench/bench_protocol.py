"""Protocol benchmarks: frame codec throughput, decoder cost on crafted garbage, and client request
round trip on loopback.

Run: ``.venv/bin/python bench/bench_protocol.py [--quick]``. Prints figures, asserts nothing.
Every figure is the median of several runs; codec and garbage figures are CPU time of this process
(single-threaded, CPU-bound work: on a shared machine wall time mostly measures the neighbours).

Codec figures compare ``protocol.frames`` (encode_frame; FrameDecoder.feed in 64 KiB reads, as the
client reads; Frame.json) with a minimal baseline measured in the same run: struct + zlib.crc32 +
json with a prebuilt compact encoder, no validation, no resync, whole buffer at once. Payloads are
realistic controller replies of 50-2000 bytes (bench/payloads.py: position arrays, Chinese text in
raw UTF-8, job lists, global points), decoded as a controller writes them (sorted keys, trailing
newline) and encoded as the pendant writes them. Target: the full codec within 1.5x of the baseline.

Garbage figures: the decoder on crafted byte patterns (a sync word every 2-4 bytes, false frames
of up to 64 KiB; docs/framing.md), against the same decoder on random bytes in the same run.
Target: at least 10 MB/s on every pattern, and no single 64 KiB read costing more than ~10 ms.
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
sys.path.insert(0, str(Path(__file__).resolve().parent))

from payloads import controller_bytes, realistic  # noqa: E402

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


def median_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def medians_alternating(fns: list, repeat: int) -> list[float]:
    """Median CPU time of each function, run in turn ``repeat`` times (subject and baseline side by
    side, so a change of load on a shared machine hits both alike)."""
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t = time.process_time()
            fn()
            times[i].append(time.process_time() - t)
    return [statistics.median(ts) for ts in times]


def bench_codec(label: str, frames: list[tuple[int, dict]], repeat: int) -> None:
    """Encode the payloads as the pendant sends them; decode them as a controller sends them."""
    n = len(frames)
    encoded = [encode_frame(c, p, max_len=MAX_RECV_LEN) for c, p in frames]
    assert encoded == [base_encode(c, p) for c, p in frames]  # same bytes, so the comparison is fair
    stream = b"".join(encode_frame(c, controller_bytes(p), max_len=MAX_RECV_LEN) for c, p in frames)
    assert full_decode(stream) == base_decode(stream)

    def enc_full():
        for c, p in frames:
            encode_frame(c, p, max_len=MAX_RECV_LEN)

    def enc_base():
        for c, p in frames:
            base_encode(c, p)

    t_enc_full, t_enc_base, t_dec_full, t_dec_base, t_frm_full, t_frm_base = medians_alternating(
        [enc_full, enc_base, lambda: full_decode(stream), lambda: base_decode(stream),
         lambda: full_frames(stream), lambda: base_frames(stream)], repeat
    )
    t_full = t_enc_full + t_dec_full
    t_base = t_enc_base + t_dec_base
    avg = len(stream) / n
    print(
        f"{label:<26} {avg:6.0f} B | encode {n / t_enc_full:>8,.0f}/s ({t_enc_full / t_enc_base:4.2f}x) "
        f"| decode {n / t_dec_full:>8,.0f}/s ({t_dec_full / t_dec_base:4.2f}x) "
        f"| enc+dec {t_full / t_base:4.2f}x base "
        f"| {len(stream) / t_dec_full / 1e6:5.1f} MB/s decoded "
        f"| framing alone {n / t_frm_full:>8,.0f}/s ({t_frm_full / t_frm_base:4.2f}x)"
    )


def garbage_patterns(size: int) -> dict[str, bytes]:
    rnd = random.Random(5)
    return {
        "4E 66 (false 20 KB frames)": b"\x4e\x66" * (size // 2),
        "4E 66 FF FF (false 64 KiB)": b"\x4e\x66\xff\xff" * (size // 4),
        "4E 66 00 00 (false empty)": b"\x4e\x66\x00\x00" * (size // 4),
        "4E 66 + random length": b"".join(b"\x4e\x66" + rnd.randbytes(2) for _ in range(size // 4)),
        "10-byte frames, bad CRC": b"".join(b"\x4e\x66\x00\x00\x20\x03" + rnd.randbytes(4) for _ in range(size // 10)),
        "10-byte frames, valid": encode_frame(SERVO_R, b"") * (size // 10),
        "4E 66 FF FF, then frames": b"\x4e\x66\xff\xff" * (size // 8)
        + bytes(MAX_RECV_LEN + 10)
        + encode_frame(SERVO_R, controller_bytes(realistic()[1][2])) * (size // 2 // 180),
    }


def bench_garbage(repeat: int, size: int) -> None:
    """MB/s of FrameDecoder on crafted input, and its slowest single read (how long it holds the
    loop). CPU time of this process (the decoder is single-threaded and CPU-bound; on a shared
    machine wall time mostly measures the neighbours), pattern and baseline runs alternating."""
    rnd = random.Random(9)
    baseline = rnd.randbytes(size)
    clock = time.process_time

    def run(data: bytes, read: int) -> tuple[float, float]:
        dec = FrameDecoder()
        worst = 0.0
        t0 = clock()
        for i in range(0, len(data), read):
            t = clock()
            dec.feed(data[i : i + read])
            worst = max(worst, clock() - t)
        return clock() - t0, worst

    for read in (READ_SIZE, 1460):
        print(f"garbage, {read:>5}-byte reads, {size >> 10} KiB each (CPU time; baseline: random bytes, same decoder)")
        for name, data in garbage_patterns(size).items():
            runs, base = [], []
            for _ in range(repeat):
                runs.append(run(data, read))
                base.append(run(baseline, read)[0])
            t = statistics.median(r[0] for r in runs)
            worst = statistics.median(r[1] for r in runs)
            t_base = statistics.median(base)
            mbs = len(data) / t / 1e6
            print(f"  {name:<28} {mbs:7.1f} MB/s ({t / len(data) * size / t_base:5.1f}x the time of random bytes, {size / t_base / 1e6:5.0f} MB/s) "
                  f"| slowest read {worst * 1e3:6.2f} ms | {'meets' if mbs >= 10 else 'MISSES'} the 10 MB/s goal")


def bench_resync(repeat: int) -> None:
    """Decoder cost under hostile input: garbage between frames, and false heads with big lengths."""
    rnd = random.Random(3)
    _, code, payload = realistic()[1]  # a position reply, ~180 bytes
    frame = encode_frame(code, controller_bytes(payload))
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

        t = median_of(run, repeat)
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
    repeat = 3 if args.quick else 7  # medians
    print(f"Python {sys.version.split()[0]}, median of {repeat} runs")
    kinds = [k for k in realistic() if len(controller_bytes(k[2])) >= 50]
    for label, code, payload in kinds:
        bench_codec(label, [(code, payload)] * (4000 // scale), repeat)
    # The mix: every kind equally often, values varied (seeded), 50-2000 bytes each.
    mixed = [(code, payload) for seed in range(600 // scale) for _, code, payload in realistic(seed) if len(controller_bytes(payload)) >= 50]
    bench_codec(f"{len(mixed)} mixed frames", mixed, repeat)
    bench_resync(repeat)
    bench_garbage(repeat, (256 << 10) if args.quick else (1 << 20))
    asyncio.run(bench_round_trip(2000 // scale))


if __name__ == "__main__":
    main()

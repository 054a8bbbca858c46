"""The file port's framing against the real simulator: files made of frames travel byte for byte
(a raw-data chunk is never looked into, on either end), and a file-port client sending crafted
garbage does not cost the command-port pendant its link (the decoder's work is bounded, so the
simulator's shared loop keeps running)."""

from __future__ import annotations

import asyncio
import hashlib
import random
import time

import pytest

from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig
from protocol.catalog import CATALOG
from protocol.client import ConnectionState, ControllerClient
from protocol.filetransfer import download, upload
from protocol.frames import MAX_RECV_LEN, OVERHEAD, FrameDecoder, encode_frame

from pendant_helpers import SIM_HOST, sim  # noqa: F401 - the fixture

C = CATALOG.code


def file_of_frames(size: int, seed: int = 1) -> bytes:
    """A capture-like file: frames of 40-400 bytes back to back, so every 2048-byte chunk of it
    holds several complete, valid frames (file chunk words among them)."""
    rnd = random.Random(seed)
    words = [C("SERVO_STATUS_RESPOND"), C("UPLOAD_FILE_DATA"), C("DOWNLOAD_FILE_DATA"), C("HEARTBEAT_SEND")]
    out = bytearray()
    while len(out) < size:
        out += encode_frame(rnd.choice(words), rnd.randbytes(rnd.randrange(30, 390)), max_len=MAX_RECV_LEN)
    return bytes(out[:size])


async def test_a_file_made_of_frames_uploads_and_downloads_byte_for_byte(sim):  # noqa: F811
    data = file_of_frames(1 << 20)
    for name in ("capture/frames.bin", "trace/run.jsonl.bin"):
        md5 = await upload(SIM_HOST, sim.file_port, name, data, timeout=10.0)
        assert md5 == hashlib.md5(data).hexdigest()
        stored = (sim.state_dir / "files" / name).read_bytes()
        assert hashlib.md5(stored).hexdigest() == md5
        for _ in range(3):  # reads split chunks at different places each time
            assert await download(SIM_HOST, sim.file_port, name, timeout=10.0) == data


GARBAGE = [
    b"\x4e\x66" * 32768,  # 64 KiB: every other byte a sync word, each false frame 20 KB long
    b"\x4e\x66\xff\xff" * 65536,  # 256 KiB: every fourth byte a sync word of a maximal frame
    b"\x4e\x66\x00\x00" * 65536,  # 256 KiB: dense empty false frames
]


@pytest.fixture
def threaded_sim(tmp_path):
    """The simulator in its own thread and loop, as `pendant sim` runs beside a pendant."""
    emb = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=tmp_path, preset="ready"))
    emb.start()
    yield emb
    emb.stop()


async def test_garbage_on_the_file_port_does_not_cost_the_pendant_its_link(threaded_sim):
    emb = threaded_sim
    states: list[ConnectionState] = []
    client = ControllerClient(heartbeat_interval=0.3, link_timeout=1.5, reconnect=False)
    client.on_state_change(lambda state, detail: states.append(state))
    await client.connect(SIM_HOST, emb.port)
    reader, writer = await asyncio.open_connection(SIM_HOST, emb.file_port)
    try:
        flood = b"".join(GARBAGE) * 2
        # After the flood: one maximal frame of padding (every false frame ends within it), then a
        # heartbeat the file port echoes: its echo says the simulator has read through it all.
        tail = b"\x00" * (MAX_RECV_LEN + OVERHEAD) + encode_frame(C("HEARTBEAT_RECV"), {"time": 1})

        async def send_flood():
            for i in range(0, len(flood), 65536):
                writer.write(flood[i : i + 65536])
                await writer.drain()
            writer.write(tail)
            await writer.drain()

        async def read_echo():
            dec = FrameDecoder(exact=True)
            while True:
                data = await reader.read(65536)
                assert data, "the file port closed the connection"
                for f in dec.feed(data):
                    if f.command == C("HEARTBEAT_SEND"):
                        return f.json()

        sender = asyncio.ensure_future(send_flood())
        echo = asyncio.ensure_future(asyncio.wait_for(read_echo(), 30.0))
        slowest = 0.0
        answered = 0
        while not echo.done():
            t = time.monotonic()
            reply = await client.request("SERVO_STATUS_INQUIRE", {"robot": 1}, timeout=1.5)
            slowest = max(slowest, time.monotonic() - t)
            assert reply["robot"] == 1
            answered += 1
            await asyncio.sleep(0.05)
        assert echo.result() == {"time": 1}
        await sender
        assert answered >= 1
        assert ConnectionState.LOST not in states and client.state == ConnectionState.CONNECTED, (states, slowest)
    finally:
        writer.close()
        await client.close()

"""The simulator's file port with protocol.filetransfer and raw frames: upload/download round trip
with MD5, chunk sizes, path traversal, nofile/busy/interrupt, config and log lists."""

from __future__ import annotations

import asyncio
import hashlib

import pytest

from pendant_tui.simulator.server import SimConfig, Simulator
from protocol.catalog import CATALOG
from protocol.client import ControllerClient
from protocol.filetransfer import NoSuchFile, TransferBusy, TransferError, TransferRefused, download, upload
from protocol.frames import FrameDecoder, encode_frame

HOST = "127.0.0.1"
C = CATALOG.code


@pytest.fixture
async def sim(tmp_path):
    s = Simulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=tmp_path, preset="ready"))
    await s.start()
    yield s
    await s.stop()


class Raw:
    """A bare file-port connection speaking frames (to look at what the wire carries)."""

    def __init__(self, reader, writer):
        self.reader, self.writer = reader, writer
        self.decoder = FrameDecoder()
        self.frames = []

    @classmethod
    async def open(cls, port):
        return cls(*await asyncio.open_connection(HOST, port))

    def send(self, name, payload=None):
        self.writer.write(encode_frame(C(name), payload, max_len=4096))

    async def next(self, timeout=2.0):
        while not self.frames:
            data = await asyncio.wait_for(self.reader.read(65536), timeout)
            assert data, "connection closed"
            self.frames.extend(self.decoder.feed(data))
        return self.frames.pop(0)

    async def close(self):
        self.writer.close()


async def job_md5s(sim) -> dict[str, str]:
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    try:
        r = await c.request("JOBFILE_LIST_INQUIRE", {})
    finally:
        await c.close()
    return {e["name"]: e["MD5"] for part in r["parts"] for e in part["jobfilelist"]}


async def test_upload_download_round_trip_and_list_md5(sim):
    text = "; pendant job file\nJOB UP\nROBOT 1\n/INST\nNOP\nTIMER T=0.5\nDOUT OT#(2) ON\nEND\n/POS\n/VAR\n"
    data = text.encode() + b"; padding line\n" * 400  # several chunks
    md5 = await upload(HOST, sim.file_port, "job/R1/UP.JBR", data)
    assert md5 == hashlib.md5(data).hexdigest()
    assert await download(HOST, sim.file_port, "job/R1/UP.JBR") == data
    assert (await job_md5s(sim))["UP.JBR"] == md5
    # binary data round-trips byte for byte under files/
    blob = bytes(range(256)) * 33
    await upload(HOST, sim.file_port, "backup/blob.bin", blob)
    assert await download(HOST, sim.file_port, "backup/blob.bin") == blob


async def test_download_chunks_are_at_most_2048_bytes(sim):
    data = b"x" * 5000
    await upload(HOST, sim.file_port, "job/R1/BIG.JBR", data)
    raw = await Raw.open(sim.file_port)
    try:
        raw.send("REQUEST_DOWNLOAD_FILE", {"name": "job/R1/BIG.JBR"})
        first = await raw.next()
        assert first.command == C("REQUEST_DOWNLOAD_RESPOND")
        assert first.json() == {"answer": "yes", "name": "job/R1/BIG.JBR", "size": 5000}
        assert first.data.endswith(b"\n")  # controller reply style
        sizes = []
        while sum(sizes) < 5000:
            f = await raw.next()
            assert f.command == C("DOWNLOAD_FILE_DATA")
            sizes.append(len(f.data))
        assert sizes == [2048, 2048, 904]
        raw.send("DOWNLOAD_FILE_FINISH", {"finish": True})
    finally:
        await raw.close()


@pytest.mark.parametrize("name", ["../x.JBR", "job/R1/../../evil.JBR", "/etc/passwd", "job\\R1\\Q.JBR", "C:/x", "job/R9/Q.JBR", "job/R1/a.b.JBR", "job/R1/Q.exe", ""])
async def test_path_traversal_and_bad_names_refused(sim, name):
    with pytest.raises(TransferRefused):
        await upload(HOST, sim.file_port, name, b"data")
    with pytest.raises(NoSuchFile):
        await download(HOST, sim.file_port, name or "x")
    assert not (sim.state_dir.parent / "evil.JBR").exists()


async def test_nofile_busy_and_interrupt(sim):
    with pytest.raises(NoSuchFile, match="no file job/R1/NONE.JBR"):
        await download(HOST, sim.file_port, "job/R1/NONE.JBR")
    raw = await Raw.open(sim.file_port)
    try:
        raw.send("REQUEST_UPLOAD_FILE", {"name": "job/R1/HALF.JBR", "size": 100})
        assert (await raw.next()).json() == {"answer": "yes"}
        raw.send("UPLOAD_FILE_DATA", b"y" * 40)
        await raw.writer.drain()
        await asyncio.sleep(0.05)
        # one transfer at a time: another connection is told busy
        with pytest.raises(TransferBusy):
            await upload(HOST, sim.file_port, "job/R1/OTHER.JBR", b"z")
        with pytest.raises(TransferBusy):
            await download(HOST, sim.file_port, "job/R1/HALF.JBR")
        raw.send("SEND_INTERRUPT", {})
        await raw.writer.drain()
        await asyncio.sleep(0.05)
    finally:
        await raw.close()
    assert not (sim.state_dir / "job" / "R1" / "HALF.JBR").exists()  # a partial upload is never stored
    await upload(HOST, sim.file_port, "job/R1/OTHER.JBR", b"z")  # free again


async def test_short_upload_is_reported_and_dropped_link_frees_the_port(sim):
    raw = await Raw.open(sim.file_port)
    raw.send("REQUEST_UPLOAD_FILE", {"name": "job/R1/SHORT.JBR", "size": 10})
    assert (await raw.next()).json()["answer"] == "yes"
    raw.send("UPLOAD_FILE_DATA", b"abc")
    raw.send("UPLOAD_FILE_FINISH", {"finish": True})
    f = await raw.next()
    assert f.command == C("SEND_INTERRUPT") and "3 of 10" in f.json()["reason"]
    raw.send("REQUEST_UPLOAD_FILE", {"name": "job/R1/SHORT.JBR", "size": 10})
    assert (await raw.next()).json()["answer"] == "yes"
    await raw.close()  # the link drops mid-transfer
    await asyncio.sleep(0.05)
    await upload(HOST, sim.file_port, "job/R1/SHORT.JBR", b"0123456789")
    assert not (sim.state_dir / "job" / "R1" / "OTHER.JBR").exists()


async def test_config_and_log_lists_and_download(sim):
    sim.save_state()  # writes the state directory's JSON documents
    from pendant_tui.simulator.files import append_log

    append_log(sim.state_dir, "controller started")
    raw = await Raw.open(sim.file_port)
    try:
        raw.send("CONFIG_FILE_INQUIRY", {"isExport": True, "start": True, "robot": True, "global": True, "variant": True, "craft": True})
        cfg = (await raw.next()).json()
        assert cfg["filenum"] == len(cfg["filelist"]) and "robots.json" in cfg["filelist"]
        raw.send("LOGFILE_LIST_INQUIRE", {"num": 5})
        logs = (await raw.next()).json()
        assert logs == {"absolutepath": "log/", "logfilenum": 1, "logfilelist": ["logInfo.0"]}
    finally:
        await raw.close()
    assert b"controller started" in await download(HOST, sim.file_port, "log/logInfo.0")
    assert (await download(HOST, sim.file_port, "config/robots.json")).startswith(b"{")
    # the command port answers the same lists
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    got = []
    c.subscribe("LOGFILE_LIST_RESPOND", lambda f, p: got.append(p))
    try:
        await c.send("LOGFILE_LIST_INQUIRE", {"num": 5}, validate=False)
        for _ in range(50):
            if got:
                break
            await asyncio.sleep(0.02)
        assert got and got[0]["logfilelist"] == ["logInfo.0"]
    finally:
        await c.close()


async def test_connect_error_is_clear():
    with pytest.raises(TransferError, match="cannot connect to the file port"):
        await download(HOST, 1, "job/R1/Q1.JBR", timeout=1.0)


async def test_garbage_and_non_json_requests_get_answers_not_silence(sim):
    raw = await Raw.open(sim.file_port)
    try:
        raw.writer.write(b"\x4e\x66garbage\x00\x01" + bytes(range(40)))
        raw.send("REQUEST_UPLOAD_FILE", b"not json")
        f = await raw.next()
        assert f.command == C("REQUEST_UPLOAD_RESPOND") and f.json()["answer"] == "no"
        raw.send("REQUEST_DOWNLOAD_FILE", b"\xff\xfe")
        f = await raw.next()
        assert f.command == C("REQUEST_DOWNLOAD_RESPOND") and f.json()["answer"] == "nofile"
        raw.send("HEARTBEAT_RECV", {"time": 5})
        f = await raw.next()
        assert f.command == C("HEARTBEAT_SEND") and f.json() == {"time": 5}
    finally:
        await raw.close()


async def test_next_request_without_download_finish_is_served(sim):
    await upload(HOST, sim.file_port, "job/R1/TWO.JBR", b"abc")
    raw = await Raw.open(sim.file_port)
    try:
        for _ in range(2):  # this pendant never sends 0x5523: its next request is served anyway
            raw.send("REQUEST_DOWNLOAD_FILE", {"name": "job/R1/TWO.JBR"})
            assert (await raw.next()).json()["answer"] == "yes"
            assert (await raw.next()).data == b"abc"
    finally:
        await raw.close()


async def test_uploaded_job_runs_and_a_broken_one_is_reported(sim):
    good = b"NOP\nDOUT OT#(6) ON\nEND\n"  # a bare listing is a job file too
    bad = b"JOB B\n/INST\nNOP\nFROB 1\nEND\n"
    await upload(HOST, sim.file_port, "job/R1/GOOD.JBR", good)
    await upload(HOST, sim.file_port, "job/R1/BROKEN.JBR", bad)
    assert set(await job_md5s(sim)) == {"GOOD.JBR", "BROKEN.JBR"}
    c = ControllerClient(reconnect=False)
    await c.connect(HOST, sim.port)
    errors, status = [], []
    c.subscribe("ERROR_CODE", lambda f, p: errors.append(p["data"]))
    c.subscribe("PROGRAMRUN_STATUS_RESPOND", lambda f, p: status.append(p["status"]))
    try:
        await c.send("OPERATION_MODE_SET", {"mode": 2})
        await asyncio.sleep(0.05)
        await c.send("START_JOB_RUN", {"robot": 1, "jobname": "GOOD", "line": 1, "continueRun": 0})
        for _ in range(100):
            if status[-1:] == [0]:
                break
            await asyncio.sleep(0.02)
        assert sim.io.dout[5] == 1
        await c.send("START_JOB_RUN", {"robot": 1, "jobname": "BROKEN", "line": 1, "continueRun": 0})
        for _ in range(100):
            if errors:
                break
            await asyncio.sleep(0.02)
        assert errors and "BROKEN" in errors[0] and "line 4" in errors[0]
    finally:
        await c.close()


async def _tiny_controller(behaviour):
    """An in-test file port that answers the way ``behaviour(frame, writer)`` says."""

    async def serve(reader, writer):
        dec = FrameDecoder()
        try:
            while data := await reader.read(65536):
                for f in dec.feed(data):
                    if await behaviour(f, writer) == "close":
                        writer.close()
                        return
        except ConnectionError:
            pass

    server = await asyncio.start_server(serve, HOST, 0)
    return server, server.sockets[0].getsockname()[1]


def _reply(writer, name, payload):
    writer.write(encode_frame(C(name), payload, max_len=4096))


async def test_upload_to_a_controller_that_never_acknowledges_counts_as_done():
    got = bytearray()

    async def silent(f, w):
        if f.command == C("REQUEST_UPLOAD_FILE"):
            _reply(w, "REQUEST_UPLOAD_RESPOND", {"answer": "yes"})
        elif f.command == C("UPLOAD_FILE_DATA"):
            got.extend(f.data)

    server, port = await _tiny_controller(silent)
    try:
        md5 = await upload(HOST, port, "job/R1/Q.JBR", b"q" * 3000, ack_wait=0.2)
        assert md5 == hashlib.md5(b"q" * 3000).hexdigest() and bytes(got) == b"q" * 3000
    finally:
        server.close()


async def test_download_cut_short_is_interrupted_and_busy_is_busy():
    from protocol.filetransfer import TransferInterrupted

    async def short(f, w):
        if f.command == C("REQUEST_DOWNLOAD_FILE"):
            name = f.json()["name"]
            if name == "busy":
                _reply(w, "REQUEST_DOWNLOAD_RESPOND", {"answer": "busy", "name": name, "size": 0})
                return None
            _reply(w, "REQUEST_DOWNLOAD_RESPOND", {"answer": "yes", "name": name, "size": 5000})
            w.write(encode_frame(C("DOWNLOAD_FILE_DATA"), b"x" * 2048, max_len=4096))
            await w.drain()
            return "close"
        return None

    server, port = await _tiny_controller(short)
    try:
        with pytest.raises(TransferInterrupted, match="closed the connection"):
            await download(HOST, port, "job/R1/Q.JBR")
        with pytest.raises(TransferBusy, match="busy"):
            await download(HOST, port, "busy")
    finally:
        server.close()

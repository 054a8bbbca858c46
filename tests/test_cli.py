"""``pendant`` protocol sub-commands, run as real processes against an in-test server in a thread."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from protocol import CATALOG, FrameDecoder, TraceWriter, encode_frame

C = CATALOG.code
HB, HB_ECHO = C("HEARTBEAT_RECV"), C("HEARTBEAT_SEND")
SERVO_Q, SERVO_R = C("SERVO_STATUS_INQUIRE"), C("SERVO_STATUS_RESPOND")
VERSION_Q, VERSION_R = C("VERSIONNUM_INQUIRE"), C("VERSIONNUM_RESPOND")
LIST_Q, LIST_SUM, LIST_PART, LIST_END = (
    C("JOBFILE_LIST_INQUIRE"),
    C("JOBFILE_SUM_RESPOND"),
    C("JOBFILE_LIST_RESPOND"),
    C("JOBFILE_LIST_FINISH"),
)
ENV = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "200"}


class ThreadedController:
    """An RTL-22.07 controller: answers the version query (the tools' generation probe),
    SERVO_STATUS_INQUIRE and JOBFILE_LIST_INQUIRE, echoes heartbeats, records the rest."""

    def __init__(self):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.received: list = []
        self.conns: list[socket.socket] = []
        self._stop = False
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while not self._stop:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)
            threading.Thread(target=self._serve, args=(conn,), daemon=True).start()

    def _serve(self, conn: socket.socket):
        decoder = FrameDecoder()
        try:
            while data := conn.recv(65536):
                for f in decoder.feed(data):
                    self.received.append(f)
                    if f.command == HB:
                        conn.sendall(encode_frame(HB_ECHO, f.json()))
                    elif f.command == VERSION_Q:
                        conn.sendall(encode_frame(VERSION_R, {"version": "fake 1.0", "rtlVersion": "22.07.05"}))
                    elif f.command == SERVO_Q:
                        conn.sendall(encode_frame(SERVO_R, {"robot": f.json()["robot"], "status": 1}))
                    elif f.command == LIST_Q:
                        conn.sendall(
                            encode_frame(LIST_SUM, {"jobfilenum": [1]})
                            + encode_frame(LIST_PART, {"robot": 1, "listnum": 1, "jobfilelist": [{"name": "A.JBR", "MD5": "0"}]})
                            + encode_frame(LIST_END, None)
                        )
        except OSError:
            pass

    def push(self, code, payload):
        for c in list(self.conns):
            try:
                c.sendall(encode_frame(code, payload))
            except OSError:
                pass

    def close(self):
        self._stop = True
        self.sock.close()
        for c in self.conns:
            c.close()


@pytest.fixture
def ctl():
    server = ThreadedController()
    yield server
    server.close()


def pendant(*args: str, stdin: str | None = None, timeout: float = 20.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "pendant_tui.cli", *args],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=ENV,
    )


def assert_one_line_error(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in lines[0]
    assert proc.stdout == ""


def free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


# ------------------------------------------------------------------ send


def test_send_prints_reply_as_one_json_line(ctl):
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "SERVO_STATUS_INQUIRE", '{"robot": 2}')
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.count("\n") == 1
    assert json.loads(proc.stdout) == {"robot": 2, "status": 1}


def test_send_by_hex_code(ctl):
    proc = pendant("send", f"127.0.0.1:{ctl.port}", f"0x{SERVO_Q:04x}", '{"robot":1}')
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == {"robot": 1, "status": 1}


def test_send_multi_frame_reply_is_one_json_value(ctl):
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "JOBFILE_LIST_INQUIRE")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("\n") == 1
    assert json.loads(proc.stdout) == {
        "summary": {"jobfilenum": [1]},
        "parts": [{"robot": 1, "listnum": 1, "jobfilelist": [{"name": "A.JBR", "MD5": "0"}]}],
        "end": None,
    }


def test_send_without_reply_prints_nothing(ctl):
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "JOG_OPERATION_STOP", '{"axis": 1}')
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""
    deadline = time.monotonic() + 2
    while len(ctl.received) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    # the generation probe, then the command
    assert [(f.command, f.json()) for f in ctl.received] == [(VERSION_Q, {"version": ""}), (C("JOG_OPERATION_STOP"), {"axis": 1})]


def test_send_script_runs_over_one_connection_and_stops_its_jog(ctl, tmp_path):
    # A bring-up needs one connection: the controller drops the deadman when its pendant goes.
    script = tmp_path / "s.txt"
    script.write_text(
        "# comment\n"
        'SERVO_STATUS_INQUIRE {"robot": 1}\n'
        "sleep\t0.05\n"  # tabs separate too
        'repeat 3  0.05 JOG_OPERATION_MOVE {"axis": 2, "direction": 1}\n'
        '0x2002 {"robot": 2}\n'
    )
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "--script", str(script))
    assert proc.returncode == 0, proc.stderr
    assert [json.loads(line) for line in proc.stdout.splitlines()] == [
        {"robot": 1, "status": 1},
        {"robot": 2, "status": 1},
    ]
    assert len(ctl.conns) == 1
    words = [f.command for f in ctl.received if f.command != HB]
    assert words.pop(0) == VERSION_Q  # the generation probe comes first
    assert words[:5] == [SERVO_Q, C("JOG_OPERATION_MOVE"), C("JOG_OPERATION_MOVE"), C("JOG_OPERATION_MOVE"), SERVO_Q]
    assert C("JOG_OPERATION_STOP") in words[5:]  # the jogged axis is stopped on the way out


def test_send_watch_prints_pushes_on_stderr(ctl):
    # pendant watch takes the controller's one pendant slot, so send shows the pushes itself
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "SERVO_STATUS_INQUIRE", '{"robot": 1}', "--watch")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == {"robot": 1, "status": 1}
    assert "0x2003 SERVO_STATUS_RESPOND" in proc.stderr and "Traceback" not in proc.stderr


def test_send_script_from_stdin_is_checked_before_connecting(ctl):
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "--script", "-", stdin='SERVO_STATUS_INQUIRE\nsleep x\n')
    assert_one_line_error(proc, "script line 2", "'x'")
    assert proc.returncode == 2
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "--script", "-", stdin="NO_SUCH_WORD\n")
    assert_one_line_error(proc, "script line 1", "NO_SUCH_WORD")
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "--script", "-", stdin="# nothing\n")
    assert_one_line_error(proc, "no commands")
    proc = pendant("send", f"127.0.0.1:{ctl.port}")
    assert_one_line_error(proc, "missing CMD")
    time.sleep(0.1)
    assert ctl.conns == []


def test_send_timeout(ctl):
    t0 = time.monotonic()
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "OPERATION_MODE_INQUIRE", '{"robot": 1}', "--timeout", "0.5")
    assert time.monotonic() - t0 < 5
    assert proc.returncode == 1
    assert_one_line_error(proc, "no OPERATION_MODE_RESPOND reply", "0.5 s")


def test_send_unreachable_host():
    proc = pendant("send", f"127.0.0.1:{free_port()}", "SERVO_STATUS_INQUIRE", '{"robot": 1}', "--timeout", "1")
    assert proc.returncode == 3
    assert_one_line_error(proc, "cannot connect to 127.0.0.1:", "connection refused")


def test_send_unknown_command():
    proc = pendant("send", "127.0.0.1:1", "NO_SUCH_COMMAND")
    assert proc.returncode == 2
    assert_one_line_error(proc, "unknown command 'NO_SUCH_COMMAND'")


def test_send_bare_digits_get_a_hint():
    proc = pendant("send", "127.0.0.1:1", "2002")
    assert_one_line_error(proc, "unknown command '2002'", "write hex with 0x: 0x2002")
    assert proc.returncode == 2
    proc = pendant("send", "127.0.0.1:1", "8194")
    assert_one_line_error(proc, "decimal 8194 is 0x2002")


def test_send_set_without_its_payload_is_refused_before_sending(ctl):
    # Regression: `pendant send HOST SERVO_STATUS_SET` sent empty data and exited 0; the
    # controller's refusal is a push that send never shows
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "SERVO_STATUS_SET")
    assert_one_line_error(proc, "status: required", "give the JSON payload")
    assert proc.returncode == 2
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "JOG_OPERATION_STOP")  # {} / nothing is a valid stop-all
    assert proc.returncode == 0, proc.stderr
    time.sleep(0.1)
    assert [f.command for f in ctl.received if f.command != HB] == [VERSION_Q, C("JOG_OPERATION_STOP")]


def test_send_invalid_json():
    proc = pendant("send", "127.0.0.1:1", "SERVO_STATUS_INQUIRE", "{robot: 1")
    assert proc.returncode == 2
    assert_one_line_error(proc, "invalid JSON payload")


def test_send_invalid_payload_value_is_refused_before_sending(ctl):
    proc = pendant("send", f"127.0.0.1:{ctl.port}", "SERVO_STATUS_SET", '{"robot": 1, "status": "on"}')
    assert proc.returncode == 2
    assert_one_line_error(proc, "status")
    time.sleep(0.1)
    assert ctl.received == []


def test_send_bad_address():
    proc = pendant("send", "127.0.0.1:notaport", "SERVO_STATUS_INQUIRE")
    assert proc.returncode == 2
    assert_one_line_error(proc, "bad port")


# ----------------------------------------------------------------- watch


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 128 + signal.SIGTERM)])
def test_watch_prints_frames_live_until_interrupted(ctl, sig, code):
    proc = subprocess.Popen(
        [sys.executable, "-m", "pendant_tui.cli", "watch", f"127.0.0.1:{ctl.port}", "--hide-heartbeat"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    try:
        deadline = time.monotonic() + 10
        while not ctl.conns and time.monotonic() < deadline:
            time.sleep(0.01)
        assert ctl.conns, "watch did not connect"
        line = proc.stdout.readline()  # the answer to its generation probe: a frame like any other
        assert f"0x{VERSION_R:04X} VERSIONNUM_RESPOND" in line
        ctl.push(SERVO_R, {"robot": 1, "status": 3})
        line = proc.stdout.readline()
        assert f"0x{SERVO_R:04X}" in line
        assert "SERVO_STATUS_RESPOND" in line
        assert '{"robot":1,"status":3}' in line
    finally:
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=10)
    assert proc.returncode == code
    assert "Traceback" not in err


def test_watch_unreachable():
    proc = pendant("watch", f"127.0.0.1:{free_port()}", "--timeout", "1")
    assert proc.returncode == 3
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("pendant watch: cannot connect")


# --------------------------------------------------------------- catalog


def test_catalog_lists_all_and_filters():
    everything = pendant("catalog")
    assert everything.returncode == 0
    assert "SERVO_STATUS_SET" in everything.stdout and "HEARTBEAT_RECV" in everything.stdout
    assert len(everything.stdout.splitlines()) == len(CATALOG)  # piped: one line per command
    servo = pendant("catalog", "servo")
    assert servo.returncode == 0
    assert "SERVO_STATUS_INQUIRE" in servo.stdout and "HEARTBEAT_RECV" not in servo.stdout
    by_code = pendant("catalog", f"0x{SERVO_Q:04X}")
    assert by_code.returncode == 0
    assert "SERVO_STATUS_INQUIRE" in by_code.stdout and "SERVO_STATUS_SET" not in by_code.stdout


def test_catalog_no_match():
    proc = pendant("catalog", "zzzznothing")
    assert proc.returncode == 1
    assert_one_line_error(proc, "no command matches")


# ---------------------------------------------------------------- decode

SPEC_FRAME = "4e 66 00 17 20 01 7b 22 72 6f 62 6f 74 22 3a 31 2c 22 73 74 61 74 75 73 22 3a 30 7d 0a 6b 92 6d ff"


def test_decode_hex_from_stdin():
    proc = pendant("decode", stdin=SPEC_FRAME + "\n" + encode_frame(SERVO_R, {"robot": 1, "status": 1}).hex())
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 2
    assert "SERVO_STATUS_SET" in lines[0] and '{"robot":1,"status":0}' in lines[0]
    assert "SERVO_STATUS_RESPOND" in lines[1]


def test_decode_trace_file(tmp_path):
    path = tmp_path / "t.jsonl"
    with TraceWriter(path) as trace:
        trace.write("tx", (SERVO_Q, {"robot": 1}))
        trace.write("rx", (SERVO_R, b"\x01\x02"))
    proc = pendant("decode", str(path))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert "tx" in lines[0] and "SERVO_STATUS_INQUIRE" in lines[0] and '{"robot":1}' in lines[0]
    assert "rx" in lines[1] and "01 02" in lines[1]


def test_decode_bad_input(tmp_path):
    proc = pendant("decode", stdin="4e 66 zz")
    assert proc.returncode == 2
    assert_one_line_error(proc, "neither hex")
    missing = pendant("decode", str(tmp_path / "missing.txt"))
    assert missing.returncode == 1
    assert_one_line_error(missing, "missing.txt")
    broken = tmp_path / "broken.jsonl"
    broken.write_text('{"t": 1.0, "dir": "rx", "cmd": 1}\n{not json\n')
    proc = pendant("decode", str(broken))
    assert proc.returncode == 2
    assert_one_line_error(proc, "line 2")


def test_decode_raw_capture_and_bad_crc(tmp_path):
    capture = tmp_path / "capture.bin"
    good = encode_frame(SERVO_R, {"robot": 1, "status": 2})
    bad = bytearray(encode_frame(SERVO_R, {"robot": 2, "status": 2}))
    bad[-1] ^= 0xFF
    capture.write_bytes(b"\x00\x01" + bytes(bad) + good)
    proc = pendant("decode", str(capture))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("SERVO_STATUS_RESPOND") == 1 and '"robot":1' in proc.stdout
    assert "1 frame(s) with a bad CRC dropped" in proc.stderr
    only_bad = pendant("decode", stdin=bytes(bad).hex(" "))
    assert only_bad.returncode == 1 and only_bad.stdout == ""
    assert "0 frame(s)" in only_bad.stderr and "Traceback" not in only_bad.stderr


def test_send_to_a_controller_that_hangs_up_is_an_error():
    sock = socket.create_server(("127.0.0.1", 0))
    port = sock.getsockname()[1]

    def busy():
        while True:
            try:
                conn, _ = sock.accept()
            except OSError:
                return
            msg = {"code": 1001, "data": "controller busy: another pendant is connected", "kind": 2, "robot": 1}
            conn.sendall(encode_frame(C("ERROR_CODE"), msg))
            conn.close()

    threading.Thread(target=busy, daemon=True).start()
    try:
        # It hangs up before answering the generation probe: nothing was sent, so it cannot be used.
        proc = pendant("send", f"127.0.0.1:{port}", "SERVO_STATUS_SET", '{"robot": 1, "status": 1}')
        assert proc.returncode == 3
        assert_one_line_error(proc, "before it answered the version query", "controller busy: another pendant is connected")
        # Without the probe the command goes out and the hang-up follows it.
        proc = pendant("send", f"127.0.0.1:{port}", "SERVO_STATUS_SET", '{"robot": 1, "status": 1}', "--protocol", "22.07")
        assert proc.returncode == 1
        assert_one_line_error(proc, "lost after sending", "controller busy: another pendant is connected")
        proc = pendant("send", f"127.0.0.1:{port}", "SERVO_STATUS_INQUIRE", '{"robot": 1}', "--protocol", "22.07")
        assert proc.returncode == 1
        assert_one_line_error(proc, "controller busy")
    finally:
        sock.close()


# ------------------------------------------------------- jobs, get, put (against the real simulator)


@pytest.fixture(scope="module")
def sim():
    from pendant_tui.simulator import EmbeddedSimulator, SimConfig

    emb = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None))
    emb.start()
    yield emb
    emb.stop()


def test_put_then_jobs_shows_its_md5_and_get_returns_the_same_bytes(sim, tmp_path):
    import hashlib

    data = "NOP\nMOVJ P0001 V=20 PL=0\nEND\n".encode()
    src = tmp_path / "CLI1.JBR"
    src.write_bytes(data)
    md5 = hashlib.md5(data).hexdigest()
    fa = f"127.0.0.1:{sim.file_port}"

    put = pendant("put", fa, str(src), "job/R1/CLI1.JBR")
    assert put.returncode == 0, put.stderr
    assert put.stdout.split() == [md5, "job/R1/CLI1.JBR"]

    listed = pendant("jobs", f"127.0.0.1:{sim.port}", "--json")
    assert listed.returncode == 0, listed.stderr
    rows = json.loads(listed.stdout)
    row = next(r for r in rows if r["name"] == "CLI1.JBR")
    assert (row["robot"], row["MD5"], row["size"]) == (1, md5, len(data))  # the simulator also lists size and time

    table = pendant("jobs", f"127.0.0.1:{sim.port}", "--robot", "1")
    assert table.returncode == 0, table.stderr
    line = next(x for x in table.stdout.splitlines() if "CLI1.JBR" in x)
    assert md5 in line and line.split()[0] == "1"
    assert "CLI1.JBR" not in pendant("jobs", f"127.0.0.1:{sim.port}", "--robot", "2", "--json").stdout

    got = subprocess.run(
        [sys.executable, "-m", "pendant_tui.cli", "get", fa, "job/R1/CLI1.JBR", "-"],
        capture_output=True, timeout=20, env=ENV,
    )
    assert got.returncode == 0, got.stderr
    assert got.stdout == data

    dest = tmp_path / "out"
    dest.mkdir()
    to_dir = pendant("get", fa, "job/R1/CLI1.JBR", str(dest))
    assert to_dir.returncode == 0, to_dir.stderr
    assert (dest / "CLI1.JBR").read_bytes() == data


def test_put_from_stdin(sim):
    put = pendant("put", f"127.0.0.1:{sim.file_port}", "-", "notes/readme.txt", stdin="hello\n")
    assert put.returncode == 0, put.stderr
    got = pendant("get", f"127.0.0.1:{sim.file_port}", "notes/readme.txt", "-")
    assert got.stdout == "hello\n"


def test_get_missing_file_is_exit_4(sim):
    proc = pendant("get", f"127.0.0.1:{sim.file_port}", "job/R1/NOPE.JBR", "-")
    assert_one_line_error(proc, "pendant get:", "no file job/R1/NOPE.JBR")
    assert proc.returncode == 4


@pytest.mark.parametrize("name", ["../etc/passwd", "job/R1/../../x.JBR", "/etc/passwd", "files\\..\\..\\x"])
def test_path_traversal_is_refused_before_connecting(name):
    # A port nobody listens on: the refusal must come before any connection attempt.
    for cmd in (("get", f"127.0.0.1:{free_port()}", name, "-"), ("put", f"127.0.0.1:{free_port()}", "-", name)):
        proc = pendant(*cmd, stdin="x")
        assert_one_line_error(proc, "not allowed")
        assert proc.returncode == 2


def test_put_of_a_name_the_controller_refuses(sim, tmp_path):
    src = tmp_path / "x.JBR"
    src.write_text("END\n")
    proc = pendant("put", f"127.0.0.1:{sim.file_port}", str(src), "job/R9/x.JBR")
    assert_one_line_error(proc, "pendant put:", "refused")
    assert proc.returncode == 2


def test_put_missing_source_file(sim, tmp_path):
    proc = pendant("put", f"127.0.0.1:{sim.file_port}", str(tmp_path / "absent.JBR"), "job/R1/A.JBR")
    assert_one_line_error(proc, "absent.JBR")
    assert proc.returncode == 1


def test_get_and_jobs_unreachable():
    assert_one_line_error(pendant("get", f"127.0.0.1:{free_port()}", "job/R1/A.JBR", "-"), "cannot connect")
    proc = pendant("jobs", f"127.0.0.1:{free_port()}", "--timeout", "1")
    assert_one_line_error(proc)
    assert proc.returncode == 3


def test_jobs_against_a_plain_controller(ctl):
    proc = pendant("jobs", f"127.0.0.1:{ctl.port}", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == [{"robot": 1, "name": "A.JBR", "MD5": "0"}]

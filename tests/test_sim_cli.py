"""``pendant sim`` as a process: starts on ephemeral ports, answers, ends cleanly on SIGTERM/SIGINT."""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys

import pytest

from protocol.catalog import CATALOG
from protocol.frames import FrameDecoder, encode_frame


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_pendant_sim_runs_and_stops_cleanly(tmp_path, sig):
    trace = tmp_path / "trace.jsonl"
    proc = subprocess.Popen(
        [sys.executable, "-m", "pendant_tui.cli", "sim", "--port", "0", "--file-port", "0", "--control-port", "0",
         "--state-dir", str(tmp_path / "st"), "--trace", str(trace), "--preset", "ready", "--language", "zh"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        line = proc.stdout.readline()
        m = re.search(r"listening on 127\.0\.0\.1:(\d+)", line)
        assert m, line
        with socket.create_connection(("127.0.0.1", int(m.group(1))), timeout=5) as sock:
            sock.sendall(encode_frame(CATALOG.code("SERVO_STATUS_INQUIRE"), {"robot": 1}))
            dec, frames = FrameDecoder(), []
            while not frames:
                frames = dec.feed(sock.recv(4096))
        assert frames[0].json()["status"] == 3
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "stopping" in out and "Traceback" not in err
    assert (tmp_path / "st" / "robots.json").exists()
    assert '"SERVO_STATUS_RESPOND"' in trace.read_text()


def test_pendant_sim_port_in_use_is_one_line(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        r = subprocess.run([sys.executable, "-m", "pendant_tui.cli", "sim", "--port", str(port), "--file-port", "0",
                            "--control-port", "0", "--state-dir", str(tmp_path)], capture_output=True, text=True, timeout=20)
    assert r.returncode == 3
    assert "cannot start" in r.stderr and "Traceback" not in r.stderr


def test_sim_io_to_a_port_that_never_answers_says_so(tmp_path):
    # Regression: a silent port (e.g. the command port instead of the control port) gave
    # "cannot reach ...: " with an empty reason, since str(TimeoutError()) is "".
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        port = silent.getsockname()[1]
        r = subprocess.run([sys.executable, "-m", "pendant_tui.cli", "sim-io", f"127.0.0.1:{port}", "din", "1", "1",
                            "--timeout", "0.3"], capture_output=True, text=True, timeout=20)
    assert r.returncode == 3
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "no answer" in lines[0] and "0.3 s" in lines[0] and "control port" in lines[0]


@pytest.mark.parametrize("args, text", [
    (["--port", "70000"], "port must be 0 to 65535"),
    (["--port", "0", "--file-port", "-1"], "file port must be 0 to 65535"),
    (["--port", "65535"], "give --control-port"),
])
def test_pendant_sim_port_out_of_range_is_one_line(tmp_path, args, text):
    # Regression: an out-of-range port ended in an OverflowError traceback from bind()
    r = subprocess.run([sys.executable, "-m", "pendant_tui.cli", "sim", "--file-port", "0", *args,
                        "--state-dir", str(tmp_path)], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2
    assert text in r.stderr and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1

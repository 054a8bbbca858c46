"""``pendant sim --host`` beyond loopback warns on stderr that anyone on the network can move the
simulated robot, unless --quiet (issue 8 item 7)."""

from __future__ import annotations

import re
import signal
import subprocess
import sys

import pytest

from pendant_tui.simulator.cli import exposure_warning, is_loopback


def _run_sim(tmp_path, *extra: str) -> tuple[str, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "pendant_tui.cli", "sim", "--port", "0", "--file-port", "0", "--control-port", "0",
         "--state-dir", str(tmp_path / "st"), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        line = proc.stdout.readline()
        assert re.search(r"listening on \S+:\d+", line), line
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    return line + out, err


def test_sim_on_every_interface_warns_on_stderr(tmp_path):
    out, err = _run_sim(tmp_path, "--host", "0.0.0.0")
    m = re.search(r"listening on 0\.0\.0\.0:(\d+) \(files (\d+)", out)
    assert m, out
    assert "WARNING" in err and "every interface" in err and "move the simulated robot" in err
    assert f"command port {m.group(1)} and the file port {m.group(2)}" in err  # the real ports, not 0
    assert "--host 127.0.0.1" in err and "WARNING" not in out  # stderr only


def test_quiet_and_loopback_do_not_warn(tmp_path):
    _, err = _run_sim(tmp_path, "--host", "0.0.0.0", "--quiet")
    assert "WARNING" not in err and "move the simulated robot" not in err
    _, err = _run_sim(tmp_path)  # the default, 127.0.0.1
    assert "move the simulated robot" not in err


@pytest.mark.parametrize("host, local", [("127.0.0.1", True), ("127.1.2.3", True), ("::1", True), ("[::1]", True),
                                         ("localhost", True), ("0.0.0.0", False), ("::", False), ("", False),
                                         ("192.168.1.20", False)])
def test_what_counts_as_loopback(host, local):
    assert is_loopback(host) is local
    assert (exposure_warning(host, 6000, 5000) is None) is local

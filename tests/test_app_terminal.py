"""The real `pendant` process on a pseudo-terminal: it leaves when the terminal goes away.

A closed terminal without SIGHUP (stdin at EOF) would make Textual's input thread spin forever;
the app probes the tty every 250 ms and exits (return code 129) instead.
"""

from __future__ import annotations

import fcntl
import os
import pty
import select
import struct
import subprocess
import sys
import termios
import time


def _spawn(tmp_path, controlling: bool = False):
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    env = dict(os.environ, TERM="xterm-256color", HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path / "cfg"), XDG_DATA_HOME=str(tmp_path / "data"))

    def make_controlling_tty():  # like a terminal emulator or sshd: the pty is the session's tty
        os.setsid()
        fcntl.ioctl(0, termios.TIOCSCTTY, 0)

    proc = subprocess.Popen(
        [sys.executable, "-m", "pendant_tui.cli"],
        stdin=slave,
        stdout=slave,
        stderr=slave,
        env=env,
        start_new_session=not controlling,
        preexec_fn=make_controlling_tty if controlling else None,
    )
    os.close(slave)
    return master, proc


def _read_until(master, needle: bytes, timeout: float) -> bytes:
    buf = b""
    deadline = time.monotonic() + timeout
    while needle not in buf and time.monotonic() < deadline:
        if select.select([master], [], [], 0.1)[0]:
            try:
                buf += os.read(master, 65536)
            except OSError:
                break
    return buf


def test_exits_when_the_terminal_is_gone(tmp_path):
    master, proc = _spawn(tmp_path)
    try:
        out = _read_until(master, b"Connected", 20.0)
        assert b"Connected" in out, out[-400:]
    finally:
        os.close(master)  # the terminal goes away; no SIGHUP (no controlling tty)
    try:
        rc = proc.wait(5)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5)
        raise AssertionError("pendant kept running after its terminal was gone")
    assert rc == 129


def test_sighup_ends_the_process(tmp_path):
    master, proc = _spawn(tmp_path)
    try:
        out = _read_until(master, b"Connected", 20.0)
        assert b"Connected" in out
        proc.send_signal(1)  # SIGHUP, as sshd sends on a dropped session
        # Keep reading like a terminal does, so the app's last writes never block on a full pty.
        deadline = time.monotonic() + 5
        while proc.poll() is None and time.monotonic() < deadline:
            _read_until(master, b"\x00never\x00", 0.1)
        rc = proc.wait(1)
        assert rc == 129
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
        os.close(master)


def test_terminal_closed_with_hangup_exits(tmp_path):
    """A closed terminal window / killed tmux pane: SIGHUP and a dead tty at once (Textual's own
    shutdown can block writing to it; the pendant stops motion and leaves without it)."""
    master, proc = _spawn(tmp_path, controlling=True)
    try:
        out = _read_until(master, b"Connected", 20.0)
        assert b"Connected" in out
        _read_until(master, b"\x00never\x00", 0.3)
    finally:
        os.close(master)  # the kernel hangs up the session: SIGHUP + EIO
    try:
        rc = proc.wait(5)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5)
        raise AssertionError("pendant kept running after its terminal was closed")
    assert rc == 129

#!/usr/bin/env python3
"""Terminal output and CPU of the pendant showing the Status page (and the Messages page),
idle and while the robot moves (a controller-side joint move, as when a program runs).

The pendant runs as a real process in a pseudo-terminal of the given size, against a simulator
in this process (so the bench can move the robot); bytes are what the pendant writes to the
terminal, CPU is the pendant's own (from /proc/PID/stat).

    .venv/bin/python bench/bench_status_page.py [--seconds 5] [--size 80x24] [--robots 4] [--external-axes 3]
"""

from __future__ import annotations

import argparse
import fcntl
import os
import pty
import select
import struct
import sys
import tempfile
import termios
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig  # noqa: E402

TICK = os.sysconf("SC_CLK_TCK")
PENDANT = os.path.join(os.path.dirname(sys.executable), "pendant")


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


class Terminal:
    """A pty running the pendant; counts the bytes it writes."""

    def __init__(self, argv: list[str], cols: int, rows: int, env: dict[str, str]):
        self.pid, self.fd = pty.fork()
        if self.pid == 0:
            os.execve(argv[0], argv, env)
        fcntl.ioctl(self.fd, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))
        self.bytes = 0
        self._stop = False
        self._t = threading.Thread(target=self._pump, daemon=True)
        self._t.start()

    def _pump(self) -> None:
        while not self._stop:
            r, _, _ = select.select([self.fd], [], [], 0.05)
            if r:
                try:
                    data = os.read(self.fd, 65536)
                except OSError:
                    return
                if not data:
                    return
                self.bytes += len(data)
                self._received(data)

    def _received(self, data: bytes) -> None:
        """Each chunk the pendant wrote, as it arrives (on the pump thread): for a bench to keep."""

    def resize(self, cols: int, rows: int) -> None:
        fcntl.ioctl(self.fd, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))  # the kernel sends SIGWINCH

    def send(self, keys: bytes) -> None:
        os.write(self.fd, keys)

    def close(self) -> None:
        try:
            self.send(b"\x11")  # ctrl+q: stops motion, quits
            for _ in range(30):
                pid, _status = os.waitpid(self.pid, os.WNOHANG)
                if pid:
                    break
                time.sleep(0.1)
            else:
                os.kill(self.pid, 9)
                os.waitpid(self.pid, 0)
        finally:
            self._stop = True


def move_back_and_forth(emb: EmbeddedSimulator, moving: threading.Event, restart: bool = False) -> None:
    """J1 and J2 (and E1) back and forth while ``moving`` is set (what a running program looks
    like). A stopped move ends it, or with ``restart`` starts again (the pendant stops all motion
    on a page change)."""
    sim = emb.sim
    r = sim.robot(1)
    sign = 1
    while moving.is_set():
        target = [0.0] * r.all_axes
        target[0], target[1] = 45.0 * sign, 20.0 * sign
        if r.external_axes:
            target[r.axes] = 90.0 * sign
        try:
            emb.call(sim.motion.move_joint, 1, target, 30.0, timeout=20)
        except Exception as exc:  # reported or waited out, not fatal
            if not restart:
                print(f"move failed: {exc}", file=sys.stderr)
                return
            time.sleep(0.2)
        sign = -sign


def measure(term: Terminal, seconds: float) -> tuple[float, float]:
    b0, c0, t0 = term.bytes, cpu_seconds(term.pid), time.monotonic()
    time.sleep(seconds)
    dt = time.monotonic() - t0
    return (term.bytes - b0) / dt, (cpu_seconds(term.pid) - c0) / dt * 100.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--size", default="80x24")
    ap.add_argument("--robots", type=int, default=1, help="robots on the simulated controller (default 1)")
    ap.add_argument("--external-axes", type=int, default=0, help="external axes per robot (default 0)")
    ap.add_argument("--robot-type", default="R_GENERAL_6S", help="R_GENERAL_6S or R_SCARA")
    a = ap.parse_args()
    cols, rows = (int(x) for x in a.size.lower().split("x"))
    emb = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, preset="ready", robots=a.robots,
                                      external_axes=a.external_axes, robot_type=a.robot_type))
    host, port = emb.start()
    sim = emb.sim
    tmp = tempfile.mkdtemp(prefix="bench-status-")
    env = {**os.environ, "XDG_DATA_HOME": tmp, "XDG_CONFIG_HOME": tmp, "TERM": "xterm-256color", "COLORTERM": "truecolor"}
    term = Terminal([PENDANT, "--host", host, "--port", str(port)], cols, rows, env)
    moving = threading.Event()

    try:
        time.sleep(3.0)  # start-up, first complete screen
        startup_bytes = term.bytes
        # Baseline, same run: what one full repaint of this screen costs (a resize forces one).
        term.resize(cols - 1, rows)
        time.sleep(1.0)
        b0 = term.bytes
        term.resize(cols, rows)
        time.sleep(1.0)
        full_frame = max(1, term.bytes - b0)
        idle = measure(term, a.seconds)
        moving.set()
        th = threading.Thread(target=move_back_and_forth, args=(emb, moving), daemon=True)
        th.start()
        time.sleep(0.5)
        move = measure(term, a.seconds)
        moving.clear()
        th.join(20)
        term.send(b"\x1bOR")  # F3: the Messages page
        time.sleep(1.0)
        msgs_idle = measure(term, a.seconds)

        def burst() -> None:
            for i in range(20):
                sim.fault("alarm", f"bench alarm {i}")

        b0 = term.bytes
        emb.call(burst)
        time.sleep(1.0)
        burst_bytes = term.bytes - b0
        print(f"terminal {cols}x{rows}, {a.robots} robot(s) {a.robot_type} + {a.external_axes} external axes, pendant pid {term.pid}")
        print(f"start-up output (3 s):               {startup_bytes / 1024:8.1f} KiB")
        print(f"status page, robot idle:             {idle[0] / 1024:8.2f} KiB/s   CPU {idle[1]:5.1f} %")
        print(f"one full repaint (baseline):         {full_frame / 1024:8.2f} KiB")
        print(f"status page, robot moving (J1+J2):   {move[0] / 1024:8.2f} KiB/s   CPU {move[1]:5.1f} %"
              f"   = {move[0] / full_frame:4.1f} full repaints/s (goal < 20 KiB/s: {move[0] / 1024 / 20:4.2f} of it)")
        print(f"messages page, idle:                 {msgs_idle[0] / 1024:8.2f} KiB/s   CPU {msgs_idle[1]:5.1f} %")
        print(f"messages page, burst of 20 alarms:   {burst_bytes / 1024:8.1f} KiB in 1 s (rows + toasts)")
    finally:
        moving.clear()
        term.close()
        emb.stop()


if __name__ == "__main__":
    main()

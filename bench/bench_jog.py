"""Jog latency, paint latency, terminal output and CPU of the real pendant in a pseudo-terminal.

Runs the simulator in this process (ephemeral loopback port, frame trace on) and the pendant as
a child process on a pty of the given size, talking to it over TCP exactly as to a controller.
Keys are written to the pty like a terminal's auto-repeat; the simulator's trace says when each
frame reached its socket. Prints figures (medians and p99); asserts nothing.

Stop latency is measured twice: with the default release timeout, then after the pendant's own
key-repeat calibration (``k`` on the Jog page, a key held two seconds at this bench's repeat rate),
which is what an operator runs; goal: calibrated stop <= 200 ms. Each is also shown over its
release timeout (the part the pendant adds). Paint latency is measured on the Jog page and on the
heavier Status page (live positions, motor telemetry, history), with the ratio between them.

    .venv/bin/python bench/bench_jog.py [--trials 20] [--size 80x24] [--hold 5]
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import pty
import statistics
import struct
import subprocess
import sys
import tempfile
import termios
import threading
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pendant_tui.jog import JogTiming  # noqa: E402
from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig  # noqa: E402

REPEAT = 1 / 30  # a typical terminal auto-repeat (30 Hz)
INITIAL_DELAY = 0.35  # and its initial delay (under the default 0.75 s window)
F1 = b"\x1bOP"
F2 = b"\x1bOQ"
STOP_GOAL = 0.200  # calibrated last key event -> 0x2902
CTRL_Q = b"\x11"


class Pty:
    """The pendant on a pseudo-terminal; a reader thread records every output chunk with its time."""

    def __init__(self, argv: list[str], cols: int, rows: int, env: dict[str, str]):
        master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))
        self.master = master
        self.t_spawn = time.time()
        self.proc = subprocess.Popen(argv, stdin=slave, stdout=slave, stderr=slave, env=env, start_new_session=True, close_fds=True)
        os.close(slave)
        self.chunks: list[tuple[float, bytes]] = []
        self.lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        while True:
            try:
                data = os.read(self.master, 65536)
            except OSError:
                return
            if not data:
                return
            with self.lock:
                self.chunks.append((time.time(), data))

    def write(self, data: bytes) -> float:
        t = time.time()
        os.write(self.master, data)
        return t

    def output_since(self, t: float) -> bytes:
        with self.lock:
            return b"".join(d for tt, d in self.chunks if tt >= t)

    def bytes_between(self, a: float, b: float) -> int:
        with self.lock:
            return sum(len(d) for tt, d in self.chunks if a <= tt <= b)

    def wait_for(self, needle: bytes, since: float, timeout: float = 10.0) -> float | None:
        """Time of the first output chunk at/after ``since`` that completes ``needle``."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            with self.lock:
                buf = b""
                for tt, d in self.chunks:
                    if tt < since:
                        continue
                    buf += d
                    if needle in buf:
                        return tt
            time.sleep(0.002)
        return None

    def cpu_seconds(self) -> float:
        """utime + stime of the pendant process (from /proc)."""
        with open(f"/proc/{self.proc.pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        tick = os.sysconf("SC_CLK_TCK")
        return (int(fields[11]) + int(fields[12])) / tick

    def close(self) -> None:
        try:
            self.write(CTRL_Q)
            self.proc.wait(5)
        except Exception:
            self.proc.kill()
            self.proc.wait(5)
        try:
            os.close(self.master)
        except OSError:
            pass


def trace_rx(path: Path, name: str, since: float) -> list[float]:
    out = []
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            try:
                r = json.loads(line)
            except ValueError:
                continue
            if r.get("dir") == "rx" and r.get("name") == name and r.get("t", 0) >= since:
                out.append(r["t"])
    return out


def pct(values: list[float], p: float) -> float:
    values = sorted(values)
    k = min(len(values) - 1, max(0, round(p / 100 * (len(values) - 1))))
    return values[k]


def ms(x: float) -> str:
    return f"{x * 1000:7.1f} ms"


def env_for(home: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update(TERM="xterm-256color", COLORTERM="truecolor", HOME=home, XDG_CONFIG_HOME=os.path.join(home, ".config"))
    env.pop("TEXTUAL", None)
    return env


def wait_trace(path: Path, name: str, since: float, timeout: float = 2.0) -> float | None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        ts = trace_rx(path, name, since)
        if ts:
            return ts[0]
        time.sleep(0.005)
    return None


def jog_trials(p: Pty, trace: Path, trials: int) -> tuple[list[float], list[float]]:
    """Hold an axis key ``trials`` times: (key event -> 0x2901, last key event -> 0x2902) latencies."""
    start_lat, stop_lat = [], []
    for i in range(trials):
        key = b"q" if i % 2 == 0 else b"a"  # back and forth: stay inside the soft limits
        p.write(key)  # the press: arms
        time.sleep(INITIAL_DELAY)
        t_rep = p.write(key)  # the first auto-repeat: starts motion
        t_move = wait_trace(trace, "JOG_OPERATION_MOVE", t_rep)
        last = t_rep
        t_end = t_rep + 0.4
        while time.time() < t_end:
            time.sleep(REPEAT)
            last = p.write(key)
        t_stop = wait_trace(trace, "JOG_OPERATION_STOP", last)
        if t_move:
            start_lat.append(t_move - t_rep)
        if t_stop:
            stop_lat.append(t_stop - last)
        time.sleep(0.6)  # keys quiet
    return start_lat, stop_lat


def read_jog_timing(home: str) -> dict:
    path = Path(home) / ".config" / "pendant" / "config.toml"
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh).get("jog", {})
    except (OSError, tomllib.TOMLDecodeError):
        return {}


def calibrate(p: Pty, home: str) -> dict | None:
    """Run the pendant's key-repeat calibration (Jog page ``k``) holding ``x`` for two seconds at
    this bench's repeat rate; returns the [jog] table it saved, or None."""
    t0 = p.write(b"k")
    if p.wait_for(b"Key-repeat", t0, 5.0) is None:  # the calibration box's title
        return None
    time.sleep(0.3)
    p.write(b"x")
    time.sleep(INITIAL_DELAY)
    t_end = time.time() + 2.0
    while time.time() < t_end:
        p.write(b"x")
        time.sleep(REPEAT)
    found = p.wait_for(b"Initial delay", t_end, 5.0)  # the result (first words of its line)
    p.write(b"\r")
    if found is None:
        return None
    jog = read_jog_timing(home)
    return jog if {"repeat_timeout", "measured_initial_delay", "measured_repeat_interval"} <= jog.keys() else None


def paint_trials(p: Pty, sim: EmbeddedSimulator, trials: int) -> list[float]:
    """Simulator mode change -> its new name painted on the terminal (the status bar's RUN/TEACH)."""
    paint = []
    for i in range(trials):
        mode, word = (2, b"RUN") if i % 2 == 0 else (0, b"TEACH")
        t0 = time.time()
        sim.call(sim.sim.set_mode, mode)
        t = p.wait_for(word, t0, 3.0)
        if t:
            paint.append(t - t0)
        time.sleep(0.15)
    return paint


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--size", default="80x24")
    ap.add_argument("--hold", type=float, default=5.0, help="seconds of held jog for the output/CPU figure")
    args = ap.parse_args()
    cols, rows = (int(x) for x in args.size.lower().split("x"))
    home = tempfile.mkdtemp(prefix="pendant-bench-")
    env = env_for(home)
    py = sys.executable

    # -- start-up to first complete screen (embedded simulator, the default `pendant`) ----------
    startups = []
    for _ in range(3):
        p = Pty([py, "-m", "pendant_tui.cli"], cols, rows, env)
        t = p.wait_for(b"No alarms", p.t_spawn, 20.0)  # the status bar's last item: a live, complete bar
        t_live = p.wait_for(b"Connected", p.t_spawn, 20.0)
        if t and t_live:
            startups.append(max(t, t_live) - p.t_spawn)
        p.close()

    trace = Path(home) / "sim-trace.jsonl"
    sim = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, trace=str(trace), preset="ready"))
    host, port = sim.start()
    p = Pty([py, "-m", "pendant_tui.cli", "--host", host, "--port", str(port)], cols, rows, env)
    try:
        if p.wait_for(b"Connected", p.t_spawn, 20.0) is None:
            print("pendant did not connect; output tail:", p.output_since(0)[-500:])
            return
        time.sleep(0.5)
        p.write(F2)
        if p.wait_for(b"Ready to jog", time.time() - 1, 10.0) is None:
            print("jog page not ready; is the simulator in teach mode with servo running?")
            return
        time.sleep(0.6)

        # -- key event -> 0x2901, last key event -> 0x2902 (default release timeout) ----------
        start_lat, stop_lat = jog_trials(p, trace, args.trials)
        default_timeout = read_jog_timing(home).get("repeat_timeout", JogTiming().repeat_timeout)

        # -- the pendant's key-repeat calibration, then the stop latency again ------------------
        cal = calibrate(p, home)
        cal_stop: list[float] = []
        if cal:
            time.sleep(0.6)
            _, cal_stop = jog_trials(p, trace, args.trials)

        # -- simulator state change -> painted on screen: Jog page, then Status page ----------
        paint = paint_trials(p, sim, args.trials)
        p.write(F1)
        time.sleep(1.5)  # the Status page up, its polls and history running
        paint_status = paint_trials(p, sim, args.trials)
        p.write(F2)
        time.sleep(0.3)
        # set_mode dropped the deadman; get back to a jog-ready state
        sim.call(sim.sim.set_mode, 0)
        sim.call(sim.sim.set_deadman, 1)
        time.sleep(0.8)

        # -- idle output ----------------------------------------------------------------------
        t0 = time.time()
        c0 = p.cpu_seconds()
        time.sleep(3.0)
        idle_bytes = p.bytes_between(t0, time.time()) / 3.0
        idle_cpu = (p.cpu_seconds() - c0) / 3.0

        # -- output and CPU while jogging (jog page live, positions moving) --------------------
        p.write(b"q")
        time.sleep(INITIAL_DELAY)
        t0 = time.time()
        c0 = p.cpu_seconds()
        while time.time() - t0 < args.hold:
            p.write(b"q")
            time.sleep(REPEAT)
        t1 = time.time()
        jog_bytes = p.bytes_between(t0, t1) / (t1 - t0)
        jog_cpu = (p.cpu_seconds() - c0) / (t1 - t0)
        moves = trace_rx(trace, "JOG_OPERATION_MOVE", t0)
        gaps = [b - a for a, b in zip(moves, moves[1:])]
        time.sleep(0.8)
    finally:
        p.close()
        sim.stop()

    print(f"pendant jog bench, terminal {cols}x{rows}, key repeat {1 / REPEAT:.0f} Hz after {INITIAL_DELAY * 1000:.0f} ms")
    if startups:
        print(f"start-up to first complete live screen (embedded simulator): median {ms(statistics.median(startups))}  (n={len(startups)})")
    if start_lat:
        print(f"key event (first repeat) -> 0x2901 at the simulator:   p50 {ms(pct(start_lat, 50))}  p99 {ms(pct(start_lat, 99))}  (n={len(start_lat)})")
    if stop_lat:
        print(f"last key event -> 0x2902 at the simulator, default:   p50 {ms(pct(stop_lat, 50))}  p99 {ms(pct(stop_lat, 99))}  (n={len(stop_lat)}; "
              f"release timeout {default_timeout * 1000:.0f} ms, p50 over it {ms(pct(stop_lat, 50) - default_timeout).strip()})")
    if cal:
        line = f"calibration: initial delay {cal['measured_initial_delay'] * 1000:.0f} ms, repeat {cal['measured_repeat_interval'] * 1000:.1f} ms -> release timeout {cal['repeat_timeout'] * 1000:.0f} ms"
        print(line)
        if cal_stop:
            p50 = pct(cal_stop, 50)
            verdict = "meets" if pct(cal_stop, 99) <= STOP_GOAL else ("p50 meets, p99 misses" if p50 <= STOP_GOAL else "misses")
            print(f"last key event -> 0x2902 at the simulator, calibrated: p50 {ms(p50)}  p99 {ms(pct(cal_stop, 99))}  (n={len(cal_stop)}; "
                  f"p50 over the timeout {ms(p50 - cal['repeat_timeout']).strip()}; {verdict} the {STOP_GOAL * 1000:.0f} ms goal; "
                  f"{p50 / pct(stop_lat, 50) if stop_lat else float('nan'):.2f}x the default)")
    else:
        print("calibration: no result read from the screen/config; calibrated stop latency not measured")
    if paint:
        print(f"simulator state change -> painted, Jog page:          p50 {ms(pct(paint, 50))}  p99 {ms(pct(paint, 99))}  (n={len(paint)})")
    if paint_status:
        ratio = f"; {pct(paint_status, 50) / pct(paint, 50):.2f}x the Jog page" if paint else ""
        print(f"simulator state change -> painted, Status page:       p50 {ms(pct(paint_status, 50))}  p99 {ms(pct(paint_status, 99))}  (n={len(paint_status)}{ratio})")
    if gaps:
        print(f"0x2901 re-send interval while held:                   p50 {ms(pct(gaps, 50))}  max {ms(max(gaps))}")
    print(f"terminal output idle on the jog page:                 {idle_bytes / 1024:7.2f} KiB/s   CPU {idle_cpu * 100:5.1f} %")
    print(f"terminal output while jogging ({args.hold:.0f} s held):          {jog_bytes / 1024:7.2f} KiB/s   CPU {jog_cpu * 100:5.1f} %  (target well under 50 KiB/s)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The IO page with 4 boards x 32 ports per kind: poll rate, input change to paint, terminal
output and CPU of the pendant.

The pendant runs as a real process in a pseudo-terminal, against a simulator in this process
(so the bench can change inputs); bytes are what the pendant writes to the terminal, CPU is the
pendant's own (/proc/PID/stat). An input change is painted when the pendant next writes to the
terminal (nothing else on the page changes: the idle figure shows it). Two ways an input changes:
"pushed" (the simulator sends the DIN array, as after any IO change) and "poll only" (the value
changes under the controller's hands with no push: only the page's >= 5 Hz poll can see it).

Baselines from the same run: one full repaint of the screen (a resize forces one), and the
Status page's idle output (nothing polled for IO).

    .venv/bin/python bench/bench_io.py [--seconds 5] [--size 80x24] [--changes 50]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.dirname(__file__))

from bench_status_page import PENDANT, Terminal, cpu_seconds  # noqa: E402
from pendant_tui.domains.io import IoDomain  # noqa: E402
from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig  # noqa: E402

PERIOD = IoDomain.POLLS["io"].fast

BOARDS = ",".join(["32/32/32/32"] * 4)
F1, F6 = b"\x1bOP", b"\x1b[17~"


class TimedTerminal(Terminal):
    """Also keeps when each write arrived (monotonic)."""

    def __init__(self, *a, **kw):
        self.writes: list[float] = []
        super().__init__(*a, **kw)

    def _received(self, data: bytes) -> None:
        self.writes.append(time.monotonic())


def measure(term: Terminal, seconds: float, during=None) -> tuple[float, float]:
    stop = threading.Event()
    th = threading.Thread(target=during, args=(stop,), daemon=True) if during else None
    b0, c0, t0 = term.bytes, cpu_seconds(term.pid), time.monotonic()
    if th:
        th.start()
    time.sleep(seconds)
    stop.set()
    dt = time.monotonic() - t0
    rate = (term.bytes - b0) / dt, (cpu_seconds(term.pid) - c0) / dt * 100.0
    if th:
        th.join(5)
    return rate


def polls(trace: str, since: float, until: float) -> int:
    n = 0
    with open(trace, encoding="utf-8") as fh:
        for line in fh:
            if '"GPIO_DIN_INQUIRE"' in line:
                rec = json.loads(line)
                if rec.get("dir") == "rx" and since <= rec.get("t", 0) <= until:
                    n += 1
    return n


def latencies(term: TimedTerminal, change, n: int, sim_din1) -> list[float]:
    """Seconds from each input change to the pendant's next terminal write (changes at random
    phases of the poll: a fixed gap that is a multiple of the period would always hit one phase)."""
    rnd = random.Random(12)
    out = []
    for i in range(n):
        time.sleep(0.3 + rnd.random() * 0.3)
        mark = len(term.writes)
        t0 = time.monotonic()
        change(not sim_din1())  # always a real change
        deadline = t0 + 2.0
        while time.monotonic() < deadline and len(term.writes) == mark:
            time.sleep(0.002)
        hits = [w for w in term.writes[mark:] if w >= t0]
        out.append((hits[0] - t0) if hits else float("inf"))
    return out


def pct(xs: list[float], p: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(p / 100 * (len(xs) - 1))))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--size", default="80x24")
    ap.add_argument("--changes", type=int, default=50, help="input changes timed per way (default 50)")
    a = ap.parse_args()
    cols, rows = (int(x) for x in a.size.lower().split("x"))
    tmp = tempfile.mkdtemp(prefix="bench-io-")
    trace = os.path.join(tmp, "trace.jsonl")
    emb = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, preset="ready", io=BOARDS, trace=trace))
    host, port = emb.start()
    sim = emb.sim
    env = {**os.environ, "XDG_DATA_HOME": tmp, "XDG_CONFIG_HOME": tmp, "TERM": "xterm-256color", "COLORTERM": "truecolor"}
    term = TimedTerminal([PENDANT, "--host", host, "--port", str(port)], cols, rows, env)

    def pushed(on: bool) -> None:
        emb.call(sim.set_din, 1, 1 if on else 0)

    def silent(on: bool) -> None:  # no push: the poll has to find it
        emb.call(sim.io.din.__setitem__, 0, 1 if on else 0)

    def toggler(stop: threading.Event) -> None:  # one input toggling at 5 Hz
        on = False
        while not stop.is_set():
            on = not on
            pushed(on)
            stop.wait(0.2)

    try:
        time.sleep(3.0)  # start-up on the Status page
        status_idle = measure(term, a.seconds)
        term.send(F6)
        time.sleep(1.5)
        term.resize(cols - 1, rows)
        time.sleep(1.0)
        b0 = term.bytes
        term.resize(cols, rows)
        time.sleep(1.0)
        full_frame = max(1, term.bytes - b0)
        t0 = time.time()
        idle = measure(term, a.seconds)
        rate = polls(trace, t0, time.time()) / a.seconds
        toggling = measure(term, a.seconds, toggler)
        din1 = lambda: bool(sim.io.din[0])  # noqa: E731
        lat_push = latencies(term, pushed, a.changes, din1)
        lat_poll = latencies(term, silent, a.changes, din1)
        term.send(F1)
        time.sleep(1.0)
        t1 = time.time()
        hidden = measure(term, a.seconds)
        hidden_polls = polls(trace, t1, time.time())
        print(f"terminal {cols}x{rows}, IO boards {BOARDS} (128 ports per kind), pendant pid {term.pid}")
        print(f"one full repaint (baseline):          {full_frame / 1024:8.2f} KiB")
        print(f"status page idle (baseline):          {status_idle[0] / 1024:8.2f} KiB/s   CPU {status_idle[1]:5.1f} %")
        print(f"IO page, nothing changes:             {idle[0] / 1024:8.2f} KiB/s   CPU {idle[1]:5.1f} %   (goal 0 B/s: {idle[0]:.0f} B/s)")
        print(f"IO page, poll rate achieved:          {rate:8.2f} Hz  (goal >= 5 Hz; 4 questions per poll; period set {PERIOD:g} s)")
        print(f"IO page, one DIN toggling at 5 Hz:    {toggling[0] / 1024:8.2f} KiB/s   CPU {toggling[1]:5.1f} %"
              f"   (goal <= 10 KiB/s: {toggling[0] / 1024 / 10:4.2f} of it; = {toggling[0] / full_frame:4.2f} full repaints/s)")
        for what, lat in (("pushed", lat_push), ("poll only", lat_poll)):
            print(f"input change -> paint, {what:9}:     p50 {pct(lat, 50) * 1000:6.1f} ms  p99 {pct(lat, 99) * 1000:6.1f} ms"
                  f"  max {max(lat) * 1000:6.1f} ms  (goal p99 <= 200 ms; n={len(lat)})")
        print(f"status page shown (IO page hidden):   {hidden[0] / 1024:8.2f} KiB/s   CPU {hidden[1]:5.1f} %   IO polls {hidden_polls}")
    finally:
        term.close()
        emb.stop()


if __name__ == "__main__":
    main()

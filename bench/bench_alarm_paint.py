#!/usr/bin/env python3
"""Latency from a controller push to the pendant's terminal showing it: an alarm (0x2B03 error
message) against a state change (0x2603 speed), measured in the same run.

The pendant runs as a real process in a pseudo-terminal, against a simulator in this process.
The clock starts when the simulator sends the push and stops when the pendant has written the
pushed text to the terminal (the alarm's text, in its toast or alarm list; the new speed in the
status bar), so it covers the socket, the client, the store, the app and Textual's paint.

    .venv/bin/python bench/bench_alarm_paint.py [--count 40] [--size 80x24] [--page status] [--moving]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from bench_status_page import PENDANT, Terminal, move_back_and_forth  # noqa: E402

from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig  # noqa: E402

#: CSI / OSC / two-byte escape sequences: what is left is the text the terminal shows
ESCAPES = re.compile(rb"\x1b\[[0-9;?<>=!]*[ -/]*[@-~]|\x1b\][^\x07\x1b]*(?:\x07|\x1b\\)|\x1b[()][0-9A-Za-z]|\x1b[=>78DEHM]")
PAGE_KEYS = {"status": b"\x1bOP", "jog": b"\x1bOQ", "messages": b"\x1bOR"}


class Watcher(Terminal):
    """The pendant's terminal, with a wait for text to appear after a given output offset.

    The time of a sighting is taken on the pty's read thread as the chunk that completes the text
    arrives, not when the waiting thread wakes (which waits for the GIL, held by the simulator's
    thread in this process, and would add its own milliseconds to the pendant's)."""

    def __init__(self, *args, **kw):
        self.out = bytearray()
        self.cond = threading.Condition()
        self._watch: tuple[bytes, int] | None = None
        self._seen_at: float | None = None
        super().__init__(*args, **kw)

    def _received(self, data: bytes) -> None:
        now = time.monotonic()
        with self.cond:
            self.out += data
            if self._watch is not None and self._seen_at is None:
                needle, since = self._watch
                if needle in ESCAPES.sub(b"", bytes(self.out[since:])):
                    self._seen_at = now
            self.cond.notify_all()

    def expect(self, text: str) -> None:
        """Watch for ``text`` in what the pendant writes from now on (call before the push)."""
        with self.cond:
            self._watch = (text.encode("utf-8"), len(self.out))
            self._seen_at = None

    def seen(self, timeout: float = 3.0) -> float | None:
        """monotonic time when the expected text arrived (None: not within ``timeout``)."""
        deadline = time.monotonic() + timeout
        with self.cond:
            try:
                while self._seen_at is None:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        return None
                    self.cond.wait(left)
                return self._seen_at
            finally:
                self._watch = None


def next_speed(prev: int) -> int:
    """A speed 11..89 whose tens and units digits both differ from ``prev``'s."""
    s = prev
    while True:
        s = 11 + (s - 11 + 23) % 79
        if s // 10 != prev // 10 and s % 10 != prev % 10 and s % 10 not in (0, 5):
            return s


def pct(values: list[float], p: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, max(0, round(p / 100 * (len(s) - 1))))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=40, help="pushes of each kind")
    ap.add_argument("--size", default="80x24")
    ap.add_argument("--page", choices=sorted(PAGE_KEYS), default="status")
    ap.add_argument("--gap", type=float, default=0.3, help="seconds between pushes")
    ap.add_argument("--reset-every", type=int, default=10, help="faults reset (x) after this many alarms")
    ap.add_argument("--moving", action="store_true",
                    help="the robot moves meanwhile (J1/J2 back and forth: the pendant paints its telemetry at 20 Hz)")
    a = ap.parse_args()
    # The pty's read thread stamps a sighting once it holds the GIL again after the read; the
    # simulator's thread in this process may hold it for up to the switch interval (5 ms by
    # default), which would be counted as the pendant's.
    sys.setswitchinterval(0.0005)
    cols, rows = (int(x) for x in a.size.lower().split("x"))
    emb = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, preset="ready"))
    host, port = emb.start()
    sim = emb.sim
    tmp = tempfile.mkdtemp(prefix="bench-alarm-")
    env = {**os.environ, "HOME": tmp, "XDG_DATA_HOME": tmp, "XDG_CONFIG_HOME": tmp, "TERM": "xterm-256color",
           "COLORTERM": "truecolor"}
    term = Watcher([PENDANT, "--host", host, "--port", str(port)], cols, rows, env)
    sent: dict[str, float] = {}
    moving = threading.Event()

    def push_alarm(i: int) -> None:
        sent["t"] = time.monotonic()
        sim.fault("alarm", f"bench alarm {i:03d}")

    def push_speed(speed: int) -> None:
        sent["t"] = time.monotonic()
        sim.set_speed(sim.current_robot, speed)

    prev_speed = 10  # the simulator's
    alarm_ms: list[float] = []
    first: set[int] = {0}  # pushes that find no current alarm (the alarm line appears)
    first_ms: list[float] = []
    state_ms: list[float] = []
    missed = {"alarm": 0, "state": 0}
    try:
        term.expect("Speed")
        if term.seen(timeout=15.0) is None:
            sys.exit("the pendant did not show its status bar within 15 s")
        time.sleep(2.0)  # start-up queries answered, first complete screen
        term.send(PAGE_KEYS[a.page])
        time.sleep(1.0)
        if a.moving:
            moving.set()
            threading.Thread(target=move_back_and_forth, args=(emb, moving, True), daemon=True).start()
            time.sleep(0.5)
        for i in range(a.count):
            # The status bar writes only the cells that changed: a speed whose two digits both
            # differ from the last one's puts "NN" on the wire (the "%" after it stays)
            speed = next_speed(prev_speed)
            prev_speed = speed
            term.expect(f"{speed}")
            emb.call(push_speed, speed)
            got = term.seen()
            if got is None:
                missed["state"] += 1
            else:
                state_ms.append((got - sent["t"]) * 1000)
            time.sleep(a.gap)
            term.expect(f"bench alarm {i:03d}")
            emb.call(push_alarm, i)
            got = term.seen()
            if got is None:
                missed["alarm"] += 1
            else:
                alarm_ms.append((got - sent["t"]) * 1000)
                if i in first:
                    first_ms.append(alarm_ms[-1])
            time.sleep(a.gap)
            if i % a.reset_every == a.reset_every - 1:
                # The operator resets the faults (x on the Status page): the alarm line goes, and
                # the next alarm is a first one again (the line appears, the page moves down).
                emb.call(sim.fault, "clear")
                term.send(PAGE_KEYS["status"])
                time.sleep(0.5)
                term.send(b"x")
                time.sleep(0.8)
                term.send(PAGE_KEYS[a.page])
                time.sleep(0.8)
                first.add(i + 1)
    finally:
        moving.clear()
        term.close()
        emb.stop()
    print(f"terminal {cols}x{rows}, {a.page} page, {a.count} pushes of each kind, {a.gap:g} s apart"
          + (", robot moving" if a.moving else ", robot idle"))
    for name, xs in (("state change (0x2603 speed)", state_ms), ("alarm (0x2B03 error message)", alarm_ms)):
        if xs:
            print(f"{name:32s} p50 {pct(xs, 50):6.1f} ms   p99 {pct(xs, 99):6.1f} ms   max {max(xs):6.1f} ms"
                  f"   ({len(xs)} painted, {missed['alarm' if 'alarm' in name else 'state']} missed)")
        else:
            print(f"{name:32s} nothing painted")
    if first_ms:
        print(f"{'of which first alarms (line appears)':32s} p50 {pct(first_ms, 50):6.1f} ms   max {max(first_ms):6.1f} ms   ({len(first_ms)})")
    if alarm_ms and state_ms:
        print(f"alarm / state change:            p50 x{pct(alarm_ms, 50) / pct(state_ms, 50):.2f}   "
              f"p99 x{pct(alarm_ms, 99) / pct(state_ms, 99):.2f}   (target: alarm p99 under 20 ms)")
        print(f"alarm mean {statistics.mean(alarm_ms):.1f} ms, state change mean {statistics.mean(state_ms):.1f} ms")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""What naming a job's WAIT costs on the wire, and how soon it shows and goes.

The Programs page is shown (it wants the "io_wait" poll, as the Status page and the Program editor
do) while the IO page is hidden (its own >= 5 Hz poll of the four kinds is off). Three phases of
``--seconds`` each, the frames of the watch's words counted in the simulator's trace (both ways,
whole frames: header, JSON, CRC):

- idle: no job runs (and no alarm names a port): the watch sends nothing;
- no WAIT: a job with no WAIT line runs: nothing (its listing says it never waits);
- running: a job with a WAIT runs a TIMER line: 0x3503 (which line runs now) each period;
- waiting: the job stands on ``WAIT IN#(5)=ON``: 0x3503 and the DIN array each period.

Plus the job file read once per run over the file port (the Program editor is not open), and
from the run start to the wait shown, from the input coming (driven on the simulator) to the wait
gone, over ``--rounds`` runs. The pendant runs headless (Textual's test driver) against a
simulator in this process.

Then the terminal: the pendant as a real process in an 80x24 pseudo-terminal on its embedded
simulator, the job started with the keys an operator types (f2 n y v: run mode, servo; f4 enter o:
run it from the Program editor), the Status page shown: bytes written to the terminal and the
pendant's CPU while the job waits, against the same page while a job runs a TIMER line (the run
time ticks there too) and with nothing running.

    .venv/bin/python bench/bench_io_wait.py [--seconds 4] [--rounds 10] [--no-terminal]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pendant_tui.app import PendantApp  # noqa: E402
from pendant_tui.config import Config  # noqa: E402
from pendant_tui.domains.io import WAIT_PERIOD  # noqa: E402
from pendant_tui.simulator.server import SimConfig  # noqa: E402
from protocol.frames import encode_frame  # noqa: E402
from protocol.trace import read_trace, record_data  # noqa: E402

WATCH_WORDS = {"INSTRUCTION_SHOW_INQUIRE", "INSTRUCTION_SHOW_RESPOND", "GPIO_DIN_INQUIRE", "GPIO_DIN_RESPOND"}
JOB = "NOP\nTIMER T={timer}\nWAIT IN#(5)=ON T=0.0\nEND\n"


def wire_bytes(trace: str, since: float, until: float) -> tuple[int, int]:
    """(frames, bytes) of the watch's words between two epoch times."""
    n = size = 0
    for rec in read_trace(trace):
        if rec.get("name") in WATCH_WORDS and since <= rec.get("t", 0) <= until:
            n += 1
            size += len(encode_frame(int(rec["cmd"], 16) if isinstance(rec.get("cmd"), str) else rec["cmd"], record_data(rec)))
    return n, size


async def until(pilot, cond, timeout: float = 10.0) -> float:
    t0 = time.perf_counter()
    while not cond():
        if time.perf_counter() - t0 > timeout:
            raise TimeoutError("condition not met")
        await pilot.pause(0.005)
    return time.perf_counter() - t0


def pct(xs: list[float], p: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(p / 100 * (len(xs) - 1))))]


async def main(seconds: float, rounds: int) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="bench-io-wait-"))
    d = tmp / "state" / "job" / "R1"
    d.mkdir(parents=True)
    cfg = Config(path=tmp / "config.toml")
    cfg.messages.log = str(tmp / "messages.jsonl")
    trace = str(tmp / "trace.jsonl")
    sim_cfg = SimConfig(port=0, file_port=0, control_port=None, preset="ready", state_dir=str(tmp / "state"), trace=trace)
    app = PendantApp(cfg, start_page="programs", sim_config=sim_cfg, watch_terminal=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live)
        sim = app.simulator.sim
        io = app.store.io
        from pendant_tui.simulator import runner

        def start(timer: float, job: str = JOB) -> None:
            (d / "W.JBR").write_text(job.format(timer=timer))
            sim.mode = 2
            sim.robots[1].servo = 1
            sim.io.din[4] = 0
            runner.start(sim, 1, "W")

        def din5_on() -> None:
            sim.io.din[4] = 1
            sim.push("GPIO_DIN_RESPOND", {"status": sim.io.wire("din")})  # as an input change does

        print(f"io_wait period {WAIT_PERIOD:g} s, Programs page shown at 80x24, IO page hidden")
        t0 = time.time()
        await pilot.pause(seconds)
        n, b = wire_bytes(trace, t0, time.time())
        print(f"idle (no job):        {n / seconds:5.1f} frames/s {b / seconds:7.0f} B/s")

        app.simulator.call(start, seconds + 1.0, "NOP\nTIMER T={timer}\nEND\n")
        await until(pilot, lambda: app.store.state.run_status == 2)
        await pilot.pause(0.5)
        t0 = time.time()
        await pilot.pause(seconds)
        n, b = wire_bytes(trace, t0, time.time())
        print(f"no WAIT in the job:   {n / seconds:5.1f} frames/s {b / seconds:7.0f} B/s")
        await until(pilot, lambda: app.store.state.run_status == 0)

        app.simulator.call(start, seconds + 2.0)
        await until(pilot, lambda: app.store.state.run_status == 2)
        await pilot.pause(0.5)
        t0 = time.time()
        await pilot.pause(seconds)
        n, b = wire_bytes(trace, t0, time.time())
        print(f"running (TIMER line): {n / seconds:5.1f} frames/s {b / seconds:7.0f} B/s")
        await until(pilot, lambda: io.job_wait() is not None)
        t0 = time.time()
        await pilot.pause(seconds)
        n, b = wire_bytes(trace, t0, time.time())
        print(f"waiting (WAIT line):  {n / seconds:5.1f} frames/s {b / seconds:7.0f} B/s (DIN array of {len(sim.io.din)} ports)")
        app.simulator.call(din5_on)
        await until(pilot, lambda: app.store.state.run_status == 0)
        print(f"job file read per run over the file port: {len((d / 'W.JBR').read_bytes())} B (here)")

        shown, gone = [], []
        for _ in range(rounds):
            app.simulator.call(start, 0.0)
            t = time.perf_counter()
            await until(pilot, lambda: "waiting for DIN 5" in str(app.screen.query_one("#pg-wait").render()))
            shown.append(time.perf_counter() - t)
            await pilot.pause(0.1)
            t = time.perf_counter()
            app.simulator.call(din5_on)
            await until(pilot, lambda: "waiting for" not in str(app.screen.query_one("#pg-wait").render()))
            gone.append(time.perf_counter() - t)
            await until(pilot, lambda: app.store.state.run_status == 0)
        ms = lambda x: f"{x * 1000:.0f} ms"  # noqa: E731
        print(f"run start -> wait shown: median {ms(statistics.median(shown))}, p90 {ms(pct(shown, 90))}, max {ms(max(shown))} ({rounds} runs)")
        print(f"input came -> wait gone: median {ms(statistics.median(gone))}, p90 {ms(pct(gone, 90))}, max {ms(max(gone))}")


def free_port() -> int:
    import socket

    with socket.socket() as sk:
        sk.bind(("127.0.0.1", 0))
        return sk.getsockname()[1]


def terminal(seconds: float) -> None:
    sys.path.insert(0, os.path.dirname(__file__))
    from bench_status_page import PENDANT, Terminal, cpu_seconds  # noqa: F401
    from bench_status_page import measure

    from pendant_tui.simulator import control

    tmp = Path(tempfile.mkdtemp(prefix="bench-io-wait-tty-"))
    jobs = tmp / "pendant" / "sim" / "job" / "R1"
    jobs.mkdir(parents=True)
    (jobs / "W.JBR").write_text("NOP\nWAIT IN#(5)=ON T=0.0\nTIMER T=60.0\nEND\n")
    port = free_port()
    while True:  # the control port is port + 1: both free
        file_port = free_port()
        if file_port not in (port, port + 1):
            break
    env = {**os.environ, "XDG_DATA_HOME": str(tmp), "XDG_CONFIG_HOME": str(tmp), "TERM": "xterm-256color",
           "COLORTERM": "truecolor"}
    class Keeping(Terminal):  # also keeps what was written (to say the wait was on the screen)
        def __init__(self, *a):
            self.seen = bytearray()
            super().__init__(*a)

        def _received(self, data: bytes) -> None:
            self.seen += data
            del self.seen[:-200_000]

    term = Keeping([PENDANT, "--sim-port", str(port), "--sim-file-port", str(file_port)], 80, 24, env)
    F1, F2, F4 = b"\x1bOP", b"\x1bOQ", b"\x1bOS"
    try:
        time.sleep(5.0)  # up and live
        idle = measure(term, seconds)
        for keys, pause in ((F2, 1.0), (b"n", 0.7), (b"y", 0.7), (b"v", 1.0), (F4, 1.5), (b"\r", 2.0), (b"o", 1.5), (F1, 1.5)):
            term.send(keys)
            time.sleep(pause)
        term.seen.clear()
        waiting = measure(term, seconds)
        shown = "waiting for DIN 5".encode() in term.seen
        answer = asyncio.run(control.request("127.0.0.1", port + 1, {"op": "din", "port": 5, "value": 1}))
        time.sleep(1.0)
        timer = measure(term, seconds)
    finally:
        term.close()
    print(f"terminal, Status page at 80x24 (then {answer.get('result')} ended the wait):")
    print(f"  nothing running:      {idle[0]:7.0f} B/s  CPU {idle[1]:4.1f} %")
    print(f"  job waits on DIN 5:   {waiting[0]:7.0f} B/s  CPU {waiting[1]:4.1f} %  (the wait on the screen: {'yes' if shown else 'NO'})")
    print(f"  job runs a TIMER:     {timer[0]:7.0f} B/s  CPU {timer[1]:4.1f} %")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--no-terminal", action="store_true")
    a = ap.parse_args()
    asyncio.run(main(a.seconds, a.rounds))
    if not a.no_terminal:
        terminal(a.seconds)

#!/usr/bin/env python3
"""Simulator costs: tick cost and CPU at idle, while jogging (joint and Cartesian), while running a job;
sustained position queries per second. The simulator runs as a separate process (``pendant sim``), so
its CPU figure is its own (from /proc/PID/stat), not the load generator's.

    .venv/bin/python bench/bench_sim.py [--seconds 3]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from protocol.catalog import CATALOG  # noqa: E402
from protocol.frames import FrameDecoder, encode_frame  # noqa: E402
from pendant_tui.simulator import control  # noqa: E402

TICK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime + stime


class Pendant:
    def __init__(self, reader, writer):
        self.reader, self.writer = reader, writer
        self.dec = FrameDecoder()
        self.counts: dict[str, int] = {}
        self.arrived = asyncio.Event()
        self.task = asyncio.ensure_future(self._read())

    async def _read(self):
        while True:
            data = await self.reader.read(65536)
            if not data:
                return
            for f in self.dec.feed(data):
                self.counts[f.name] = self.counts.get(f.name, 0) + 1
            self.arrived.set()

    def send(self, name, payload=None):
        self.writer.write(encode_frame(CATALOG.code(name), payload))


async def measure(pid, ctl, seconds, load=None):
    st0 = (await control.request("127.0.0.1", ctl, {"op": "status"}))["result"]
    c0, t0 = cpu_seconds(pid), time.monotonic()
    if load is None:
        await asyncio.sleep(seconds)
    else:
        await load(seconds)
    c1, t1 = cpu_seconds(pid), time.monotonic()
    st1 = (await control.request("127.0.0.1", ctl, {"op": "status"}))["result"]
    ticks = st1["ticks"] - st0["ticks"]
    tick_s = st1["tick_seconds"] - st0["tick_seconds"]
    return {
        "cpu_pct": 100.0 * (c1 - c0) / (t1 - t0),
        "ticks_per_s": ticks / (t1 - t0),
        "tick_us": 1e6 * tick_s / ticks if ticks else 0.0,
    }


def row(label, m):
    print(f"  {label:<34} CPU {m['cpu_pct']:5.1f} %   ticks {m['ticks_per_s']:6.1f}/s   tick cost {m['tick_us']:7.1f} us")


async def main(seconds: float) -> None:
    state = tempfile.mkdtemp(prefix="bench-sim-")
    proc = subprocess.Popen(
        [sys.executable, "-m", "pendant_tui.cli", "sim", "--port", "0", "--file-port", "0", "--control-port", "0",
         "--state-dir", state, "--preset", "ready"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
    )
    try:
        line = proc.stdout.readline()
        m = re.search(r"listening on [\d.]+:(\d+) .*control 127\.0\.0\.1:(\d+)", line)
        if not m:
            raise SystemExit(f"simulator did not start: {line!r}")
        port, ctl = int(m.group(1)), int(m.group(2))
        r, w = await asyncio.open_connection("127.0.0.1", port)
        p = Pendant(r, w)
        print(f"simulator pid {proc.pid}, {seconds:g} s per figure")

        async def heartbeats(sec):
            end = time.monotonic() + sec
            while time.monotonic() < end:
                p.send("HEARTBEAT_RECV", {"time": int(time.time() * 1000)})
                await asyncio.sleep(2.0)

        row("idle (pendant connected)", await measure(proc.pid, ctl, seconds, heartbeats))

        def jog(axis, coord):
            async def run(sec):
                p.send("SPEED_SET", {"robot": 1, "speed": 20})
                p.send("COORD_MODE_SET", {"robot": 1, "coord": coord})
                end = time.monotonic() + sec
                direction = 1
                flip = time.monotonic() + 0.5
                while time.monotonic() < end:
                    if time.monotonic() > flip:  # back and forth: stay inside the limits
                        direction, flip = -direction, time.monotonic() + 1.0
                    p.send("JOG_OPERATION_MOVE", {"axis": axis, "direction": direction})
                    p.send("CURRENTPOS_INQUIRE", {"robot": 1, "coord": -1})  # what a pendant polls at 20 Hz
                    await asyncio.sleep(0.05)
                p.send("JOG_OPERATION_STOP", {})
                await asyncio.sleep(0.1)
            return run

        row("jogging J1 (joint frame, 20 Hz)", await measure(proc.pid, ctl, seconds, jog(1, 0)))
        row("jogging X (Cartesian, IK per tick)", await measure(proc.pid, ctl, seconds, jog(1, 1)))
        p.send("COORD_MODE_SET", {"robot": 1, "coord": 0})

        # a job: MOVJ between two points forever (cycle index 0), run mode
        p.send("JOBFILE_CREATE", {"robot": 1, "jobName": "BENCH"})
        movj = lambda pt: {"type": 1, "positionId": pt, "ParaV": {"data": 50, "m_vUnit": 2},  # noqa: E731
                           "ParaACC": {"data": 100}, "ParaDEC": {"data": 100}, "ParaPL": {"data": 0}}
        p.send("JOB_INSERT_INSTR", {"pos": 2, "cmd": movj("P0001")})
        p.send("JOB_INSERT_INSTR", {"pos": 3, "cmd": movj("P0002")})
        p.send("JOB_INSERT_POS", {"robotpos": {"key": "P0001", "ctype": 0, "data": [20, 10, 0, 0, -30, 0]}})
        p.send("JOB_INSERT_POS", {"robotpos": {"key": "P0002", "ctype": 0, "data": [-20, 0, 10, 0, -30, 0]}})
        p.send("SPEED_SET", {"robot": 1, "speed": 100})
        p.send("OPERATION_MODE_SET", {"mode": 2})
        p.send("CYCLE_INDEX_SET", {"robot": 1, "index": 0})
        await asyncio.sleep(0.2)
        p.send("START_JOB_RUN", {"robot": 1, "jobname": "BENCH", "line": 1, "continueRun": 0})
        await asyncio.sleep(0.2)
        before = p.counts.get("INSTRUCTION_COMPLETION", 0)

        async def polling(sec):
            end = time.monotonic() + sec
            while time.monotonic() < end:
                p.send("CURRENTPOS_INQUIRE", {"robot": 1, "coord": -1})
                await asyncio.sleep(0.05)

        job = await measure(proc.pid, ctl, seconds, polling)
        lines = p.counts.get("INSTRUCTION_COMPLETION", 0) - before
        row(f"running a job ({lines} lines done)", job)
        p.send("STOP_JOB_RUN", {"robot": 1})
        p.send("OPERATION_MODE_SET", {"mode": 0})
        await asyncio.sleep(0.2)

        # sustained position queries: keep `window` requests in flight
        for window in (1, 16):
            start_count = p.counts.get("CURRENTPOS_RESPOND", 0)
            c0 = cpu_seconds(proc.pid)
            t0 = time.monotonic()
            sent = 0
            while time.monotonic() - t0 < seconds:
                done = p.counts.get("CURRENTPOS_RESPOND", 0) - start_count
                while sent - done < window:
                    p.send("CURRENTPOS_INQUIRE", {"robot": 1, "coord": 1})
                    sent += 1
                await w.drain()
                p.arrived.clear()
                try:
                    await asyncio.wait_for(p.arrived.wait(), 1.0)
                except asyncio.TimeoutError:
                    break
            dt = time.monotonic() - t0
            done = p.counts.get("CURRENTPOS_RESPOND", 0) - start_count
            cpu = 100.0 * (cpu_seconds(proc.pid) - c0) / dt
            print(f"  position queries, {window:>2} in flight       {done / dt:8.0f} replies/s   simulator CPU {cpu:5.1f} %")
        p.task.cancel()
        w.close()
    finally:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    asyncio.run(main(ap.parse_args().seconds))

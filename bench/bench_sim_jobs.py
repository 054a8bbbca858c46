"""Simulator jobs and file port: figures, printed (no asserts).

    .venv/bin/python bench/bench_sim_jobs.py

- file port throughput: upload and download of a 1 MiB file through protocol.filetransfer;
- job list: 0x5532 round trip with 50 job files (MD5 of each computed per request);
- job runner: lines per second of a non-motion loop (WHILE/ADD/ENDWHILE) and its 0x3501 push rate,
  and the process CPU while it runs.
"""

from __future__ import annotations

import asyncio
import os
import tempfile
import time

from pendant_tui.simulator.server import SimConfig, Simulator
from protocol.client import ControllerClient
from protocol.filetransfer import download, upload

HOST = "127.0.0.1"


async def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        sim = Simulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=d, preset="ready"))
        await sim.start()
        c = ControllerClient(reconnect=False)
        await c.connect(HOST, sim.port)
        try:
            data = os.urandom(1 << 20)
            t = time.perf_counter()
            await upload(HOST, sim.file_port, "files/big.bin", data)
            up = time.perf_counter() - t
            t = time.perf_counter()
            back = await download(HOST, sim.file_port, "files/big.bin")
            down = time.perf_counter() - t
            assert back == data
            print(f"file port: upload 1 MiB {up * 1000:.0f} ms ({1 / up:.1f} MiB/s), download {down * 1000:.0f} ms ({1 / down:.1f} MiB/s)")

            for i in range(50):
                await c.send("JOBFILE_CREATE", {"robot": 1, "jobName": f"J{i:02d}"})
            n = 20
            t = time.perf_counter()
            for _ in range(n):
                await c.request("JOBFILE_LIST_INQUIRE", {})
            print(f"job list with 50 files: {(time.perf_counter() - t) / n * 1000:.2f} ms per 0x5532 round trip")

            loops = 3000
            prog = [
                {"type": 41, "varname": "I001", "value": 0},
                {"type": 13, "condition": f"I001<{loops}"},
                {"type": 42, "varname": "I001", "value": 1},
                {"type": 14},
            ]
            await c.send("JOBFILE_CREATE", {"robot": 1, "jobName": "LOOP"})
            for i, ins in enumerate(prog):
                await c.send("JOB_INSERT_INSTR", {"pos": i + 2, "cmd": ins}, validate=False)
            pushes = 0

            def count(frame, payload):
                nonlocal pushes
                pushes += 1

            c.subscribe("INSTRUCTION_COMPLETION", count)
            done = asyncio.Event()
            c.subscribe("PROGRAMRUN_STATUS_RESPOND", lambda f, p: p.get("status") == 0 and done.set())
            await c.send("OPERATION_MODE_SET", {"mode": 2})
            await asyncio.sleep(0.1)
            cpu0, t = time.process_time(), time.perf_counter()
            await c.send("START_JOB_RUN", {"robot": 1, "jobname": "LOOP", "line": 1, "continueRun": 0})
            await asyncio.wait_for(done.wait(), 120)
            wall, cpu = time.perf_counter() - t, time.process_time() - cpu0
            lines = 3 * loops + 4
            print(
                f"job runner: {lines} lines in {wall:.2f} s = {lines / wall:.0f} lines/s "
                f"(0x3501 pushes received {pushes}), CPU {100 * cpu / wall:.0f}% of one core "
                f"(simulator and client in one process)"
            )
        finally:
            await c.close()
            await sim.stop()


if __name__ == "__main__":
    asyncio.run(main())

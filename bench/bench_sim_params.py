#!/usr/bin/env python3
"""Parameter store under a flood of distinct SETs (issue 8 item 4): time per SET (sent, stored,
RESPOND pushed back) for the first SETs and for the last ones of a run of N distinct SETs of about
1 KB each, the ratio of the two (the baseline is the same run's first SETs), and the size of
params.json (plus its journal) at the end. An in-process simulator on loopback, a raw pendant socket.

    .venv/bin/python bench/bench_sim_params.py [--sets 3000]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from protocol.catalog import CATALOG  # noqa: E402
from protocol.frames import FrameDecoder, encode_frame  # noqa: E402
from pendant_tui.simulator.server import SimConfig, Simulator  # noqa: E402

SET, RESPOND = CATALOG.code("WELDPARAMETER_SET"), CATALOG.code("WELDPARAMETER_RESPOND")
ANSWERS = {RESPOND, CATALOG.code("ERROR_CODE")}  # a SET refused past the bound answers an error


async def run(n: int) -> None:
    state = tempfile.mkdtemp(prefix="bench-params-")
    sim = Simulator(SimConfig(port=0, file_port=None, control_port=None, state_dir=state))
    await sim.start()
    reader, writer = await asyncio.open_connection("127.0.0.1", sim.port)
    dec = FrameDecoder()
    pending: list = []
    parameter = {f"value{i:02d}": 1000.0 + i for i in range(40)}  # ~1 KB of JSON per SET

    async def one(num: int) -> float:
        t0 = time.perf_counter()
        writer.write(encode_frame(SET, {"num": num, "parameter": parameter}, max_len=4096))
        while True:
            while pending:
                if pending.pop(0).command in ANSWERS:
                    return time.perf_counter() - t0
            data = await reader.read(65536)
            if not data:
                raise ConnectionError("simulator closed the connection")
            pending.extend(dec.feed(data))

    times = [await one(i) for i in range(n)]
    first, last = times[: min(100, n)], times[-min(100, n):]
    stored = len(sim.params.values.get(sim.params.key_for(SET), []))
    again = [await one(i % max(1, stored)) for i in range(100)]  # changes of entries that are stored
    writer.close()
    await sim.stop()
    size = sum(os.path.getsize(os.path.join(state, f)) for f in os.listdir(state) if f.startswith("params."))
    p50_first, p50_last = statistics.median(first) * 1000, statistics.median(last) * 1000
    print(f"{n} distinct SETs of ~1 KB: first 100 p50 {p50_first:.2f} ms, last 100 p50 {p50_last:.2f} ms, "
          f"ratio last/first {p50_last / p50_first:.2f}; total {sum(times):.2f} s")
    p50_again = statistics.median(again) * 1000
    print(f"entries stored: {stored}; then 100 changes of stored entries p50 {p50_again:.2f} ms, "
          f"ratio to the first 100 {p50_again / p50_first:.2f}")
    print(f"params.json + journal after stop: {size / 1024:.0f} KiB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=3000)
    args = ap.parse_args()
    asyncio.run(run(args.sets))


if __name__ == "__main__":
    main()

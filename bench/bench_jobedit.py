"""protocol.jobedit and the job list: figures, printed (no asserts).

    .venv/bin/python bench/bench_jobedit.py

- diff_listing on a 1,000- and a 10,000-line job with a few scattered edits, and on a 1,000-line
  rewrite; each against the baseline of parsing the same listing (parse_job_listing) in this run;
- the simulator's 0x5532 round trip with 1,000 jobs on robot 1 (first request: MD5 of every file;
  second: the MD5 cache).
"""

from __future__ import annotations

import asyncio
import tempfile
import time

from protocol.instructions import Instruction
from protocol.jobedit import apply_edits, diff_listing, format_listing, parse_job_listing, same_listing

LINES = [
    "MOVJ P{n:04d} VJ=10% PL=0 ACC=10 DEC=10",
    "MOVL P{n:04d} V=200mm/s PL=0 ACC=20 DEC=20",
    "TIMER T=0.5",
    "DOUT OT#(3) ON",
    "SET I001 {n}",
]


def job(n: int) -> list[Instruction]:
    return [Instruction.from_listing(LINES[k % len(LINES)].format(n=k % 9999 + 1)) for k in range(n)]


def timed(fn, repeat: int = 3) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def diffs() -> None:
    for n in (1000, 10000):
        old = job(n)
        text = format_listing(old)
        base = timed(lambda: parse_job_listing(text))
        new = list(old)
        new[n // 10] = Instruction.from_listing("TIMER T=9.0")
        del new[n // 2]
        new.insert(n - n // 10, Instruction.from_listing("DOUT OT#(4) OFF"))
        edits = diff_listing(old, new)
        assert same_listing(apply_edits(old, edits), new)
        t = timed(lambda: diff_listing(old, new))
        print(f"{n:>6} lines, 3 scattered edits: diff {t * 1000:7.1f} ms ({len(edits)} edits); "
              f"parse baseline {base * 1000:7.1f} ms; ratio {t / base:5.2f}")
    old = job(1000)
    new = [Instruction.from_listing(f"TIMER T={k}.5") for k in range(1000)]
    base = timed(lambda: parse_job_listing(format_listing(old)), 1)
    t = timed(lambda: diff_listing(old, new), 1)
    print(f"  1000 lines, all rewritten: diff {t * 1000:7.1f} ms ({len(diff_listing(old, new))} edits); "
          f"parse baseline {base * 1000:7.1f} ms; ratio {t / base:5.2f}")


async def job_list() -> None:
    from pathlib import Path

    from pendant_tui.simulator.server import SimConfig, Simulator
    from protocol.client import ControllerClient

    with tempfile.TemporaryDirectory() as d:
        r1 = Path(d) / "job" / "R1"
        r1.mkdir(parents=True)
        for k in range(1000):
            (r1 / f"J{k:04d}.JBR").write_text(format_listing(job(20)))
        sim = Simulator(SimConfig(port=0, file_port=None, control_port=None, state_dir=d))
        await sim.start()
        c = ControllerClient(reconnect=False)
        await c.connect("127.0.0.1", sim.port)
        try:
            for label in ("first (MD5 of each file)", "again (MD5 cached)"):
                t = time.perf_counter()
                reply = await c.request("JOBFILE_LIST_INQUIRE", None, timeout=30)
                dt = time.perf_counter() - t
                n = sum(len(p["jobfilelist"]) for p in reply["parts"])
                print(f"0x5532 with 1000 jobs, {label}: {dt * 1000:7.1f} ms, {n} entries in {len(reply['parts'])} frames")
        finally:
            await c.close()
            await sim.stop()


if __name__ == "__main__":
    diffs()
    asyncio.run(job_list())

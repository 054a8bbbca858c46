#!/usr/bin/env python3
"""The program editor's speed targets, against the real simulator, each with a baseline measured
in the same run:

* open a 10,000-line job (0x3114, download, parse, rows painted) <= 1 s;
  baseline: the download and parse alone (what any open costs before the page does anything);
* cursor key to repaint, p99 <= 30 ms, on that job (to the first write, and to the write with the new
  line's detail panel); baseline: the same key on a 10-line job;
* edit to verified <= 300 ms on a 1,000-line job (comment a line: words, barrier, re-read,
  compare); baseline: the barrier (job list) and the re-read alone;
* (figures, no target) the changed-elsewhere check each edit makes first (one job list), and a
  paste of PASTE_N lines (env, default 100) -> verified, and its undo, on the 1,000-line job;
* terminal output while a job runs, 80x24 <= 30 KiB/s (the pendant as a real process in a pty);
  baseline: the Jog page while the same job runs.

    .venv/bin/python bench/bench_editor.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
sys.path.insert(0, HERE)

from editor_helpers import editor_app, job_file  # noqa: E402
from pendant_helpers import until_live, wait_for  # noqa: E402

PASTE_N = int(os.environ.get("PASTE_N", "100"))
P1 = '{"ctype":0,"data":[0,0,0,0,-90,0]}'


def big_job(name: str, n: int) -> str:
    cycle = ["MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10", "TIMER T=0.01", "DOUT OT#(1) ON", "SET I001 3"]
    return job_file(name, [cycle[i % len(cycle)] for i in range(n)], {"P0001": P1})


def pct(values: list[float], p: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, int(round(p / 100 * (len(values) - 1))))]


async def in_process() -> None:
    from protocol.filetransfer import download
    from protocol.jobedit import job_instructions

    tmp = Path(tempfile.mkdtemp(prefix="bench-editor-"))
    jobs = {"BIG.JBR": big_job("BIG", 10_000), "K1.JBR": big_job("K1", 1_000), "S1.JBR": big_job("S1", 8)}
    app = editor_app(tmp, jobs, preset="idle")
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        ed = app.store.editor
        ed.state.ed_job = "-"  # no name prompt: the bench opens the jobs itself
        await app.switch_mode("editor")
        await pilot.pause(0.1)
        page = app.screen
        fport = app.sim_ports["file_port"]

        # baseline: download + parse
        base = []
        for _ in range(3):
            t0 = time.perf_counter()
            data = await download("127.0.0.1", fport, "job/R1/BIG.JBR")
            job_instructions(data)
            base.append(time.perf_counter() - t0)
        opens = []
        for _ in range(3):
            t0 = time.perf_counter()
            await page.open("BIG")
            await pilot.pause(0)  # the rows on screen
            opens.append(time.perf_counter() - t0)
        b, o = min(base), min(opens)
        print(f"open 10,000-line job:        {o * 1000:7.0f} ms   (download+parse baseline {b * 1000:.0f} ms, x{o / b:.2f}; target <= 1000 ms)")

        from textual import events

        driver = app._driver
        writes: list[float] = []
        real_display = app._display

        def display(screen, renderable) -> None:
            # Headless, Textual makes the update but writes nothing: make its terminal text too,
            # as a real terminal would get it, and note when that is done.
            if renderable is not None and hasattr(renderable, "render_segments"):
                renderable.render_segments(app.console)
                writes.append(time.perf_counter())
            real_display(screen, renderable)

        app._display = display

        detail_at: list[float] = []
        real_paint_detail = page._paint_detail

        def paint_detail() -> None:
            before = page._last_detail
            real_paint_detail()
            if page._last_detail != before:
                detail_at.append(time.perf_counter())

        page._paint_detail = paint_detail

        async def keys(n: int) -> tuple[list[float], list[float]]:
            """Per key: to the first terminal write (the cursor row), and to the write that
            carries the detail panel of the new line (the whole answer to the key)."""
            first, whole = [], []
            for i in range(n):
                await asyncio.sleep(0.01)
                before, d_before = len(writes), len(detail_at)
                t0 = time.perf_counter()
                driver.send_message(events.Key("down" if (i // 4) % 2 == 0 else "up", None))
                while time.perf_counter() - t0 < 1.0:
                    if len(writes) > before and len(detail_at) > d_before and writes[-1] >= detail_at[-1]:
                        break
                    await asyncio.sleep(0.0005)
                end = time.perf_counter()
                first.append((writes[before] if len(writes) > before else end) - t0)
                done = [w for w in writes[before:] if len(detail_at) > d_before and w >= detail_at[d_before]]
                whole.append((done[0] if done else end) - t0)
            return first, whole

        big_keys, big_whole = await keys(200)
        await page.open("S1")
        small_keys, small_whole = await keys(200)
        print(f"cursor key -> repaint p99:   {pct(big_keys, 99) * 1000:7.1f} ms   (p50 {statistics.median(big_keys) * 1000:.1f}; "
              f"10-line job baseline p99 {pct(small_keys, 99) * 1000:.1f} ms; target <= 30 ms)")
        print(f"  ... with the detail panel: {pct(big_whole, 99) * 1000:5.1f} ms   (p50 {statistics.median(big_whole) * 1000:.1f}; "
              f"10-line job baseline p99 {pct(small_whole, 99) * 1000:.1f} ms)")

        await page.open("K1")
        verify, barrier = [], []
        for i in range(6):
            t0 = time.perf_counter()
            await ed.toggle_comment([3 + i])
            verify.append(time.perf_counter() - t0)
            assert ed.state.ed_status[0] == "ed.st.verified", ed.state.ed_status
            t0 = time.perf_counter()
            await ed.ask("JOBFILE_LIST_INQUIRE")
            data = await download("127.0.0.1", fport, "job/R1/K1.JBR")
            job_instructions(data)
            barrier.append(time.perf_counter() - t0)
        v, bb = statistics.median(verify), statistics.median(barrier)
        print(f"edit -> verified (1,000):    {v * 1000:7.0f} ms   (max {max(verify) * 1000:.0f}; barrier+re-read baseline "
              f"{bb * 1000:.0f} ms, x{v / bb:.2f}; target <= 300 ms)")
        # the changed-elsewhere check every edit makes first: one job list (what the editor polls)
        lists = []
        for _ in range(20):
            t0 = time.perf_counter()
            assert await ed.check_elsewhere() is False
            lists.append(time.perf_counter() - t0)
        print(f"changed-elsewhere check:     {statistics.median(lists) * 1000:7.1f} ms   (max {max(lists) * 1000:.1f}; "
              f"part of every edit above)")
        # paste 100 lines: one batch of 100 inserts, verified, and its one undo
        ed.copy(list(range(2, 2 + PASTE_N)))
        t0 = time.perf_counter()
        assert await ed.paste(500), ed.state.ed_status
        pv = time.perf_counter() - t0
        t0 = time.perf_counter()
        assert await ed.undo(), ed.state.ed_status
        pu = time.perf_counter() - t0
        print(f"paste {PASTE_N} lines -> verified:  {pv * 1000:7.0f} ms   (its undo {pu * 1000:.0f} ms; 1,000-line job)")


def terminal_output(seconds: float) -> None:
    from bench_status_page import PENDANT, Terminal, measure

    tmp = tempfile.mkdtemp(prefix="bench-editor-pty-")
    jobdir = Path(tmp) / "pendant" / "sim" / "job" / "R1"
    jobdir.mkdir(parents=True)
    loop = ["WHILE 1==1", "TIMER T=0.02", "SET I001 1", "TIMER T=0.02", "ADD I001 1", "TIMER T=0.02", "SUB I001 1", "ENDWHILE"]
    (jobdir / "RUN1.JBR").write_text(job_file("RUN1", loop), encoding="utf-8")
    env = {**os.environ, "XDG_DATA_HOME": tmp, "XDG_CONFIG_HOME": tmp, "TERM": "xterm-256color", "COLORTERM": "truecolor"}
    term = Terminal([PENDANT], 80, 24, env)
    try:
        time.sleep(3.0)
        for keys, pause in ((b"\x1bOQ", 0.5), (b"n", 0.5), (b"y", 1.0), (b"v", 1.0),  # f2, run mode, servo on
                            (b"\x10", 0.5), (b"program editor", 0.8), (b"\r", 1.0), (b"RUN1\r", 2.0), (b"o", 2.0)):
            term.send(keys)
            time.sleep(pause)
        rate, cpu = measure(term, seconds)
        term.send(b"\x1bOQ")  # f2: the Jog page while the same job runs
        time.sleep(1.0)
        base, base_cpu = measure(term, seconds)
        term.send(b" ")  # STOP
        time.sleep(0.3)
        print(f"output while a job runs:     {rate / 1024:7.1f} KiB/s (CPU {cpu:.0f} %; Jog page baseline {base / 1024:.1f} KiB/s, "
              f"x{rate / max(base, 1):.2f}; target <= 30 KiB/s at 80x24)")
    finally:
        term.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    a = ap.parse_args()
    asyncio.run(in_process())
    terminal_output(a.seconds)


if __name__ == "__main__":
    main()

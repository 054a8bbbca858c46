#!/usr/bin/env python3
"""The Programs page with 1,000 jobs on robot 1, and 1 MiB transfers through the jobs domain.

- page open: pressing f4 (from the Status page) until the page's table holds the 1,000 rows and
  the screen has painted; and ctrl+r (a fresh 0x5532 round trip, parsed and painted). Targets:
  <= 1 s. Baseline in the same run: the bare 0x5532 round trip of the protocol client.
- filter keystroke: one key typed into the table's filter until the filtered rows are painted,
  through the test driver (which waits for idle: baseline a cursor key on the same table), and the
  pendant's own work for it (filter pass, visible lines, screen composed). Target <= 50 ms.
- 1 MiB upload (import, then the job list's MD5 checked) and download (export, MD5 checked against
  the list), in MiB/s. Baseline: protocol.filetransfer's bare upload/download of the same bytes.

The pendant runs headless (Textual's test driver) against a simulator in this process.

    .venv/bin/python bench/bench_programs.py [--jobs 1000] [--rounds 5]
"""

from __future__ import annotations

import argparse
import asyncio
import hashlib
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pendant_tui.app import PendantApp  # noqa: E402
from pendant_tui.config import Config  # noqa: E402
from pendant_tui.simulator.server import SimConfig  # noqa: E402
from protocol.filetransfer import download, upload  # noqa: E402


def ms(x: float) -> str:
    return f"{x * 1000:.1f} ms"


async def until(pilot, cond, timeout: float = 20.0) -> None:
    end = time.perf_counter() + timeout
    while not cond():
        if time.perf_counter() > end:
            raise TimeoutError("condition not met")
        await pilot.pause(0.002)


async def main(n_jobs: int, rounds: int) -> int:
    tmp = Path(tempfile.mkdtemp(prefix="bench-programs-"))
    d = tmp / "state" / "job" / "R1"
    d.mkdir(parents=True)
    for n in range(n_jobs):
        (d / f"J{n:04d}.JBR").write_text(f"NOP\nTIMER T={n}.0\nEND\n")
    cfg = Config(path=tmp / "config.toml")
    cfg.messages.log = str(tmp / "messages.jsonl")
    sim = SimConfig(port=0, file_port=0, control_port=None, preset="idle", state_dir=str(tmp / "state"))
    app = PendantApp(cfg, start_page="status", sim_config=sim, watch_terminal=False)
    failed = False
    async with app.run_test(size=(100, 30)) as pilot:
        await until(pilot, lambda: app.store is not None and app.store.state.live)
        dom = app.store.jobs
        await until(pilot, lambda: len(dom.rows(1)) == n_jobs)
        ports = app.sim_ports

        # baseline: the bare 0x5532 round trip on the app's own connection (the simulator takes one pendant)
        base = []
        for _ in range(rounds):
            t = time.perf_counter()
            await app.store.client.request("JOBFILE_LIST_INQUIRE", None, timeout=10)
            base.append(time.perf_counter() - t)

        opens = []
        for _ in range(rounds):
            await pilot.press("f1")
            await pilot.pause(0.05)
            t = time.perf_counter()
            await pilot.press("f4")
            await until(pilot, lambda: getattr(app.screen, "PAGE_ID", "") == "programs" and len(app.screen.table.rows) == n_jobs)
            await pilot.pause(0)  # one paint
            opens.append(time.perf_counter() - t)
        page = app.screen
        refreshes = []
        for _ in range(rounds):
            before = dom.state.jobs_listed_at
            t = time.perf_counter()
            await pilot.press("ctrl+r")
            await until(pilot, lambda: dom.state.jobs_listed_at != before and page.last_paint_at >= t)
            refreshes.append(time.perf_counter() - t)

        # cursor key baseline, then filter keystrokes
        page.table.focus()
        cursor = []
        for _ in range(rounds * 4):
            t = time.perf_counter()
            await pilot.press("down")
            cursor.append(time.perf_counter() - t)
        await pilot.press("slash")
        keys = []
        for ch in "J0999" + "\b" * 5 + "J05":
            t = time.perf_counter()
            await pilot.press("backspace" if ch == "\b" else ch)
            await pilot.pause(0)
            keys.append(time.perf_counter() - t)
        shown = len(page.table.view)
        await pilot.press("escape")
        await pilot.pause(0.1)
        # The same keystrokes without the test driver's wait for idle (which alone costs more than a
        # cursor key's work): the filter pass over the 1,000 rows, the visible lines rendered and
        # the whole screen composed, as the next refresh does.
        body = page.table.body
        work = []
        query = ""
        for ch in "J0999" + "\b" * 5 + "J05":
            query = query[:-1] if ch == "\b" else query + ch
            t = time.perf_counter()
            page.table.filter_text = query
            for y in range(body.size.height):
                body.render_line(y)
            app.screen._compositor.render_full_update()
            work.append(time.perf_counter() - t)
        page.table.filter_text = ""

        print(f"jobs on robot 1: {n_jobs}")
        print(f"baseline 0x5532 round trip (client):   median {ms(statistics.median(base))}")
        o, r = statistics.median(opens), statistics.median(refreshes)
        print(f"page open (f4) to list shown:          median {ms(o)}, max {ms(max(opens))}  (target <= 1000 ms) "
              f"{'OK' if max(opens) <= 1 else 'OVER'}")
        print(f"ctrl+r: list re-read, parsed, painted: median {ms(r)}, max {ms(max(refreshes))} = "
              f"{r / statistics.median(base):.1f}x the bare round trip  (target <= 1000 ms) {'OK' if max(refreshes) <= 1 else 'OVER'}")
        c, k = statistics.median(cursor), statistics.median(keys)
        print(f"cursor key (baseline):                 median {ms(c)}")
        print(f"filter keystroke to repaint (driver):  median {ms(k)}, max {ms(max(keys))} = {k / c:.1f}x a cursor key "
              f"({shown} rows match 'J05'; the driver's own wait is in both)")
        w = statistics.median(work)
        print(f"filter keystroke, the pendant's work:  median {ms(w)}, max {ms(max(work))} (filter + lines + screen; "
              f"target <= 50 ms) {'OK' if max(work) <= 0.05 else 'OVER'}")
        failed |= max(opens) > 1 or max(refreshes) > 1 or max(work) > 0.05

        # 1 MiB transfers
        data = ("NOP\n" + "".join(f"TIMER T={i % 1000}.0\n" for i in range(90_000)) + "END\n").encode()[: 1 << 20]
        data = data[: data.rfind(b"\n") + 1]
        host, fport = app.store.host, ports["file_port"]
        t = time.perf_counter()
        await upload(host, fport, "job/R1/RAW.JBR", data)
        raw_up = time.perf_counter() - t
        t = time.perf_counter()
        got = await download(host, fport, "job/R1/RAW.JBR")
        raw_down = time.perf_counter() - t
        assert got == data
        t = time.perf_counter()
        out = await dom.import_job("BIG.JBR", data, 1)
        up = time.perf_counter() - t
        assert out.ok, out.text
        target = tmp / "BIG.JBR"
        t = time.perf_counter()
        out = await dom.export_job("BIG.JBR", target, 1)
        down = time.perf_counter() - t
        assert out.ok, out.text
        assert hashlib.md5(target.read_bytes()).hexdigest() == hashlib.md5(data).hexdigest()
        mib = len(data) / (1 << 20)
        print(f"upload {mib:.2f} MiB, bare:                {mib / raw_up:.1f} MiB/s ({ms(raw_up)})")
        print(f"import {mib:.2f} MiB + list MD5 check:     {mib / up:.1f} MiB/s ({ms(up)}) = {up / raw_up:.2f}x the bare upload")
        print(f"download {mib:.2f} MiB, bare:              {mib / raw_down:.1f} MiB/s ({ms(raw_down)})")
        print(f"export {mib:.2f} MiB + MD5 check + write:  {mib / down:.1f} MiB/s ({ms(down)}) = {down / raw_down:.2f}x the bare download")
    return 1 if failed else 0


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    sys.exit(asyncio.run(main(a.jobs, a.rounds)))

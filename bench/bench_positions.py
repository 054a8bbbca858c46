#!/usr/bin/env python3
"""The Positions page with 999 global points: page open, filter keystroke -> repaint, and the
terminal output while idle.

1. In process (Textual's headless app, the real embedded simulator over loopback): the time
   from switching to the page until it holds all 999 points (every page of 0x5603 read) and its
   frame is rendered (the compositor's full render), and from a filter keystroke's change of the
   filter line until the filtered frame is rendered. Baselines in the same run:
   opening the Messages page (F3), and moving the table's cursor one row (a repaint of the table).
2. As a real process in a pseudo-terminal (bench/bench_status_page.py's Terminal): the bytes the
   pendant writes while it shows the page and nothing changes.

    .venv/bin/python bench/bench_positions.py [--points 999] [--seconds 5] [--size 80x24]
Goals (issue 9): open <= 300 ms, keystroke -> repaint <= 50 ms, idle output 0 B/s.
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

from bench_status_page import PENDANT, Terminal, measure  # noqa: E402

from pendant_tui.simulator.server import EmbeddedSimulator, SimConfig  # noqa: E402
from pendant_tui.simulator.vars import VarStore  # noqa: E402


def fill(state_dir: str, n: int) -> None:
    st = VarStore(state_dir)
    for i in range(1, n + 1):
        st.robot_points(1)[f"GP{i:04d}"] = {"coord": 0, "pos": [i + 0.123456, -45.5, 30.25, 0.0, -90.0, 180.0],
                                            "note": f"point number {i}", "configuration": 0, "tool": 0, "user": 0}
    st.save()


async def in_process(state_dir: str, n: int, cols: int, rows: int) -> dict[str, list[float]]:
    from pendant_tui.app import PendantApp
    from pendant_tui.config import Config

    cfg = Config(path=os.path.join(state_dir, "config.toml"))
    cfg.messages.log = os.path.join(state_dir, "messages.jsonl")
    sim = SimConfig(port=0, file_port=0, control_port=None, preset="ready", state_dir=state_dir)
    app = PendantApp(cfg, start_page="status", sim_config=sim, watch_terminal=False)
    out: dict[str, list[float]] = {"open": [], "messages": [], "filter": [], "cursor": []}
    async with app.run_test(size=(cols, rows)) as pilot:
        while not (app.store and app.store.state.live):
            await pilot.pause(0.05)
        await pilot.pause(0.5)

        def paint(screen) -> None:
            # what the compositor does for the next frame: render every visible line of the screen
            screen._compositor.render_update(full=True)

        async def settle() -> None:
            await pilot.pause(0.3)

        for _ in range(5):
            await app.action_page("status")
            await settle()
            t0 = time.perf_counter()
            await app.action_page("messages")
            while getattr(app.screen, "PAGE_ID", "") != "messages":
                await asyncio.sleep(0.001)
            await asyncio.sleep(0)
            paint(app.screen)
            out["messages"].append(time.perf_counter() - t0)
            await app.action_page("status")
            await settle()
            app.store.points.state.gpoints_read = False  # as on a fresh link: nothing known yet
            app.store.points.state.gpoints = {}
            t0 = time.perf_counter()
            await app.action_page("positions")
            while not (getattr(app.screen, "PAGE_ID", "") == "positions" and len(app.screen.table().rows) == n):
                await asyncio.sleep(0.001)
            paint(app.screen)
            out["open"].append(time.perf_counter() - t0)
        await settle()
        page = app.screen
        table = page.table()
        for _ in range(10):
            t0 = time.perf_counter()
            table._move_to(table.cursor + 1)
            paint(page)
            out["cursor"].append(time.perf_counter() - t0)
            await asyncio.sleep(0.02)
        await pilot.press("slash")
        await settle()
        box = table.query_one(".bt-filter")
        for typed in ("G", "GP", "GP0", "GP09", "GP0", "GP", "G", ""):
            t0 = time.perf_counter()
            box.value = typed  # what a keystroke in the filter line does
            while table.filter_text != typed:
                await asyncio.sleep(0)
            paint(page)
            out["filter"].append(time.perf_counter() - t0)
            await asyncio.sleep(0.02)
    return out


def idle_output(state_dir: str, cols: int, rows: int, seconds: float) -> tuple[float, float, int]:
    emb = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=None, preset="ready", state_dir=state_dir))
    host, port = emb.start()
    tmp = tempfile.mkdtemp(prefix="bench-positions-")
    env = {**os.environ, "XDG_DATA_HOME": tmp, "XDG_CONFIG_HOME": tmp, "TERM": "xterm-256color", "COLORTERM": "truecolor"}
    term = Terminal([PENDANT, "--host", host, "--port", str(port)], cols, rows, env)
    try:
        time.sleep(3.0)
        term.send(b"\x1b[15~")  # F5
        time.sleep(3.0)
        b0 = term.bytes
        term.resize(cols - 1, rows)  # baseline: one full repaint of this page
        time.sleep(1.0)
        term.resize(cols, rows)
        time.sleep(1.0)
        full = max(1, (term.bytes - b0) // 2)
        rate, cpu = measure(term, seconds)
        return rate, cpu, full
    finally:
        term.close()
        emb.stop()


def ms(values: list[float]) -> str:
    return f"median {statistics.median(values) * 1000:7.1f} ms   max {max(values) * 1000:7.1f} ms"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=999)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--size", default="80x24")
    a = ap.parse_args()
    cols, rows = (int(x) for x in a.size.lower().split("x"))
    state = tempfile.mkdtemp(prefix="bench-positions-state-")
    fill(state, a.points)
    r = asyncio.run(in_process(state, a.points, cols, rows))
    rate, cpu, full = idle_output(state, cols, rows, a.seconds)
    o, m = statistics.median(r["open"][1:]), statistics.median(r["messages"][1:])
    f, c = statistics.median(r["filter"]), statistics.median(r["cursor"])
    print(f"{a.points} global points, terminal {cols}x{rows}")
    print(f"open the Positions page (F5, all points read):  {ms(r['open'][1:])}   goal 300 ms: {o / 0.3:4.2f} of it")
    print(f"  the first open (imports the module, composes the page): {r['open'][0] * 1000:7.1f} ms"
          f"   (Messages page first open: {r['messages'][0] * 1000:.1f} ms)")
    print(f"  baseline, open the Messages page (F3):         {ms(r['messages'][1:])}   ratio {o / m:5.1f}x")
    print(f"filter keystroke -> repaint:                     {ms(r['filter'])}   goal 50 ms: {f / 0.05:4.2f} of it")
    print(f"  baseline, cursor one row down -> repaint:      {ms(r['cursor'])}   ratio {f / c:5.1f}x")
    print(f"idle on the page: {rate:8.1f} B/s   CPU {cpu:5.1f} %   (one full repaint: {full / 1024:.1f} KiB)   goal 0 B/s")


if __name__ == "__main__":
    main()

"""Helpers for the app's Pilot tests (real embedded simulator, real sockets)."""

from __future__ import annotations

import asyncio
import time

import pytest


def screen_text(app) -> str:
    """What a person would read on the screen right now (plain text, one line per row)."""
    strips = app.screen._compositor.render_strips()
    return "\n".join("".join(seg.text for seg in strip) for strip in strips)


async def wait_for(pilot, cond, timeout: float = 5.0, step: float = 0.02, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        await pilot.pause(step)
    raise AssertionError(f"timed out waiting for {what}")


async def until(pilot, cond, timeout: float = 5.0, step: float = 0.02) -> bool:
    """Wait (at most ``timeout``) for ``cond``; no error: the asserts that follow say what is wrong.

    For a screen whose sections paint independently: wait for all of them, then assert each."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        await pilot.pause(step)
    return False


async def text_with(pilot, app, *needles: str, timeout: float = 5.0) -> str:
    """The screen text once every needle is on it (the app paints store changes a frame later;
    after ``timeout`` the text as it is, so the asserts that follow say what is missing)."""
    await until(pilot, lambda: all(n in screen_text(app) for n in needles), timeout)
    return screen_text(app)


def read_trace(path) -> list[dict]:
    """The simulator's JSONL frame trace (``dir`` rx = received by the simulator)."""
    import json

    out = []
    try:
        with open(path, encoding="utf-8") as fh:
            for line in fh:
                line = line.strip()
                if line:
                    try:
                        out.append(json.loads(line))
                    except ValueError:
                        pass  # a line being written right now
    except FileNotFoundError:
        pass
    return out


def received(path, name: str, since: float = 0.0) -> list[dict]:
    return [r for r in read_trace(path) if r.get("dir") == "rx" and r.get("name") == name and r.get("t", 0) >= since]


def make_app(tmp_path, *, start_page: str = "jog", preset: str = "ready", glyphs: str = "unicode", generation: str = "22.07", **timing):
    """A PendantApp on its own embedded simulator (ephemeral port) that traces every frame
    (``generation="24.03"``: a simulator of the renumbered protocol, see simulator/rtl2403.py).

    Symbols in Unicode unless ``glyphs`` says otherwise (not from the test machine's TERM/locale)."""
    from pendant_tui.app import PendantApp
    from pendant_tui.config import Config
    from pendant_tui.jog import JogTiming
    from pendant_tui.simulator.server import SimConfig

    cfg = Config(path=tmp_path / "config.toml")
    cfg.jog = JogTiming(**{"initial_window": 0.6, "repeat_timeout": 0.4, "resend_interval": 0.1, "quiet": 0.6, **timing})
    cfg.connection.reconnect_min = 0.2
    cfg.connection.reconnect_max = 0.5
    cfg.messages.log = str(tmp_path / "messages.jsonl")  # never the user's real message log
    cfg.glyphs = glyphs
    trace = tmp_path / "sim-trace.jsonl"
    sim = SimConfig(port=0, file_port=0, control_port=None, trace=str(trace), preset=preset, jog_timeout=0.5, generation=generation)
    app = PendantApp(cfg, start_page=start_page, sim_config=sim, watch_terminal=False)
    app.trace_path = trace
    return app


async def until_live(pilot, app, timeout: float = 8.0):
    await wait_for(pilot, lambda: app.store is not None and app.store.state.live, timeout, what="store live")


async def bring_up(pilot, app):
    """Servo ready then deadman on, through the jog page's keys, until the servo runs."""
    await until_live(pilot, app)
    s = app.store.state
    if s.servo != 3:
        if s.servo != 1:
            await pilot.press("v")
            await wait_for(pilot, lambda: app.store.state.servo == 1, what="servo ready")
        await pilot.press("b")
        await wait_for(pilot, lambda: app.store.state.servo == 3, what="servo running")
    await pilot.pause(0.05)


async def hold(pilot, key: str, presses: int, interval: float = 0.04):
    """A held key as a terminal delivers it: one press, then auto-repeats ``interval`` apart.

    The events go to the driver as a terminal's would, paced by the clock: ``pilot.press`` waits for
    the whole process to go idle after each key (up to ~1 s on a loaded machine), and such a gap is,
    rightly, a release to the hold engine."""
    from textual import events

    app = pilot.app
    last = time.time()
    for _ in range(presses):
        event = events.Key(key, key if len(key) == 1 else None)
        event.set_sender(app)
        app._driver.send_message(event)
        last = time.time()
        await asyncio.sleep(interval)
    # Let the app handle what was sent, but not ``pilot.pause()``: it waits for the whole process
    # to go idle, which a moving robot (simulator thread, polls, repaints) rarely is for 1 s, and
    # a gap that long after the last repeat is, rightly, a release.
    settle = time.monotonic() + 0.5
    while app._message_queue.qsize() and time.monotonic() < settle:
        await asyncio.sleep(0.005)
    await asyncio.sleep(0.01)
    return last


#: Latches a loaded machine causes: a stalled loop makes key events stale or bursty, a starved
#: simulator thread answers late. The safety net working, not the behaviour a test is about.
LOAD_LATCHES = frozenset({"stale key event", "burst of key events", "no answer", "positions frozen"})


async def hold_until_moving(pilot, key: str, presses: int = 8, attempts: int = 3) -> None:
    """Hold ``key`` until the hold engine moves, for tests about what happens *during* a held
    motion. A start that a loaded machine stopped (a release seen in a late key, a load latch)
    is tried again once the latch has cleared; any other outcome fails at once, with the reason."""
    from pendant_tui.jog import JogState

    app = pilot.app
    seen = []
    for _ in range(attempts):
        await hold(pilot, key, presses)
        jog = app.jog
        if jog.state is JogState.MOVING:
            return
        seen.append(f"{jog.state.value}" + (f" ({jog.latch_reason})" if jog.latch_reason else ""))
        if jog.state is JogState.LATCHED and jog.latch_reason not in LOAD_LATCHES:
            break
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 5.0, what="latch cleared")
    raise AssertionError(f"holding {key!r} did not move: {', '.join(seen)}")


#: Jog timings at their configurable maxima (JogTiming.validated): for tests about *what* stops a
#: jog, not how fast a release is seen, so a loaded machine's gap between two Pilot key presses
#: (or a late event) is not taken for a release or a stalled loop before the trigger under test.
LOADED_JOG = {"initial_window": 1.5, "repeat_timeout": 0.6, "quiet": 2.0, "stale": 1.0}


class LoopStalls:
    """Records when an event loop could not run a short timer on time (a loaded machine).

    Timing checks subtract what the loops themselves could not do: a frame cannot be sent (or
    read) while its loop is stalled. ``watch(loop)`` for another thread's loop (the simulator's).
    """

    TICK = 0.005

    def __init__(self) -> None:
        self.stalls: list[tuple[float, float]] = []  # (start, end) in time.time()
        self._futs: list = []

    async def _run(self) -> None:
        while True:
            t = time.time()
            await asyncio.sleep(self.TICK)
            end = time.time()
            if end - t > self.TICK + 0.01:
                self.stalls.append((t + self.TICK, end))

    def watch(self, loop=None) -> "LoopStalls":
        if loop is None:
            self._futs.append(asyncio.get_running_loop().create_task(self._run()))
        else:
            self._futs.append(asyncio.run_coroutine_threadsafe(self._run(), loop))
        return self

    def stop(self) -> None:
        for f in self._futs:
            f.cancel()

    def during(self, a: float, b: float) -> float:
        """Seconds of stall overlapping [a, b] (time.time())."""
        return sum(max(0.0, min(b, e) - max(a, s)) for s, e in self.stalls)


# -- protocol-level simulator tests (no Textual) ---------------------------------------------------

SIM_HOST = "127.0.0.1"


async def start_sim(state_dir, preset: str = "ready", **config):
    """A real simulator on ephemeral loopback ports, its state in ``state_dir`` (``config``: more SimConfig fields)."""
    from pendant_tui.simulator.server import SimConfig, Simulator

    sim = Simulator(SimConfig(**{"port": 0, "file_port": 0, "control_port": None, "state_dir": state_dir, "preset": preset, **config}))
    await sim.start()
    return sim


@pytest.fixture
async def sim(tmp_path):
    s = await start_sim(tmp_path)
    yield s
    await s.stop()


@pytest.fixture
async def client(sim):
    from protocol.client import ControllerClient

    c = ControllerClient(reconnect=False)
    await c.connect(SIM_HOST, sim.port)
    yield c
    await c.close()

"""Helpers for the app's Pilot tests (real embedded simulator, real sockets)."""

from __future__ import annotations

import asyncio
import time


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

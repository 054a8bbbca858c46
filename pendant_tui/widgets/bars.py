"""Tiny text bars and sparklines for live telemetry (motor speed, torque, load).

Plain characters inside a Rich ``Text`` cell: a whole table of them is one ``Static.update``,
a few hundred bytes, so live values stay cheap on a slow SSH link (a true-colour Sparkline
widget costs ~10x more per repaint). A zero sample draws as a blank, so an idle robot's history
looks the same however many samples were taken (deterministic snapshots, calm screen).
"""

from __future__ import annotations

from collections import deque
from typing import Iterable, Sequence

from ..glyphs import g  # "bar.eighths": 0..8 eighths of a cell; "spark": levels 0..8


def frac(value: float | None, vmax: float | None) -> float:
    """|value| / vmax clamped to 0..1 (0 when either is unknown or vmax is 0)."""
    if value is None or not vmax:
        return 0.0
    return max(0.0, min(1.0, abs(value) / abs(vmax)))


def hbar(fraction: float, width: int) -> str:
    """A horizontal bar of ``width`` cells, ``fraction`` (0..1) of it filled in eighths."""
    if width <= 0:
        return ""
    f = max(0.0, min(1.0, fraction))
    eighths = round(f * width * 8)
    full, part = divmod(eighths, 8)
    cells = g("bar.eighths")
    out = cells[8] * full
    if full < width:
        out += cells[part] if part else ""
    return out.ljust(width)


def spark(values: Iterable[float], width: int, vmax: float | None = None) -> str:
    """The last ``width`` samples as block characters, right-aligned; 0 -> blank."""
    vals = list(values)[-width:] if width > 0 else []
    if not vals:
        return " " * max(0, width)
    top = abs(vmax) if vmax else max((abs(v) for v in vals), default=0.0)
    out = []
    levels = g("spark")
    for v in vals:
        if not top or v == 0:
            out.append(" ")
            continue
        level = max(1, min(8, round(abs(v) / top * 8)))
        out.append(levels[level])
    return "".join(out).rjust(width)


class History:
    """Per-axis ring buffers of recent samples (for sparklines)."""

    def __init__(self, length: int = 60) -> None:
        self.length = length
        self.axes: list[deque[float]] = []

    def add(self, sample: Sequence[float | None]) -> None:
        while len(self.axes) < len(sample):
            self.axes.append(deque(maxlen=self.length))
        for buf, v in zip(self.axes, sample):
            buf.append(0.0 if v is None else float(v))

    def get(self, axis: int) -> deque[float]:
        return self.axes[axis] if axis < len(self.axes) else deque()

    def clear(self) -> None:
        self.axes.clear()

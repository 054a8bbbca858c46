#!/usr/bin/env python3
"""Cost of reading ``store.state`` (the read-only view over the link and every domain) against
the same reads of one plain dataclass (what ``store.state`` was before the store was split by
domain), measured in the same run. Pages read dozens of fields per paint at <= 20 Hz.

    .venv/bin/python bench/bench_store_state.py [--rounds 200000]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import timeit

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pendant_tui.axes import state_layout  # noqa: E402
from pendant_tui.config import Config  # noqa: E402
from pendant_tui.store import Store  # noqa: E402


def flat_copy(view) -> object:
    """One dataclass holding every field of the view (the baseline)."""
    names = [n for n in view.names() if n not in ("connected", "live", "no_answer", "inching")]
    cls = dataclasses.make_dataclass("Flat", [(n, object) for n in names])
    return cls(**{n: getattr(view, n) for n in names})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=200_000)
    args = ap.parse_args()
    store = Store("127.0.0.1", 1, Config())
    view = store.state
    flat = flat_copy(view)
    n = args.rounds
    print(f"{len(view.names())} names in store.state; {n} rounds; best of 5")
    for label, stmt in (
        ("8 field reads", lambda s: (s.servo, s.stale, s.positions, s.conn, s.speed, s.alarms, s.robot, s.mode)),
        ("state_layout(state)", lambda s: state_layout(s)),
    ):
        rounds = n if "reads" in label else n // 10
        base = min(timeit.repeat(lambda: stmt(flat), number=rounds, repeat=5)) / rounds
        cost = min(timeit.repeat(lambda: stmt(view), number=rounds, repeat=5)) / rounds
        print(f"{label:22s} dataclass {base * 1e9:8.0f} ns   view {cost * 1e9:8.0f} ns   ratio {cost / base:5.2f}")


if __name__ == "__main__":
    main()

"""Payload model costs: lenient parse of inbound payloads and strict outbound dumps.

Each model figure is shown against a baseline measured in the same run on the same payload:
inbound, ``json.loads`` of the frame's DATA bytes (the parse every inbound frame pays anyway);
outbound, the compact JSON encoding of the same dict. Payloads are realistic controller replies of
50-2000 bytes (bench/payloads.py: position arrays, Chinese text, job lists, global points).
Figures are medians of several runs. Prints figures; asserts nothing.

Run: .venv/bin/python bench/bench_models.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from payloads import controller_bytes, realistic  # noqa: E402

from protocol.catalog import CATALOG  # noqa: E402
from protocol.frames import FrameDecoder, encode_frame, payload_bytes  # noqa: E402
from protocol.instructions import Instruction  # noqa: E402
from protocol.models import JogStart, dump_outbound, parse_payload  # noqa: E402


def per_call(fn, n: int, repeat: int) -> float:
    """Median over ``repeat`` runs of the time per call of ``fn`` (n calls a run)."""
    fn()  # warm up
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        runs.append((time.perf_counter() - t0) / n)
    return statistics.median(runs)


def row(name: str, dt: float, base: float | None) -> None:
    ratio = f"{dt / base:10.2f}" if base else f"{'-':>10}"
    print(f"{name:46} {dt * 1e6:9.2f} {1 / dt:10.0f} {ratio}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer calls and runs")
    args = ap.parse_args()
    n, repeat = (2000, 3) if args.quick else (10000, 7)
    print(f"Python {sys.version.split()[0]}, median of {repeat} runs of {n} calls")
    print(f"{'case':46} {'us/call':>9} {'calls/s':>10} {'x baseline':>10}")

    loads = json.loads
    for label, code, payload in realistic():
        data = controller_bytes(payload)
        frame = encode_frame(code, data)
        decoded = loads(data)
        base = per_call(lambda: loads(data), n, repeat)
        print(f"-- {label}, {len(data)} bytes of DATA ({CATALOG.name(code)})")
        row("  json.loads(DATA) (baseline)", base, None)
        row("  parse_payload(code, dict)", per_call(lambda: parse_payload(code, decoded), n, repeat), base)
        row("  json.loads + parse_payload", per_call(lambda: parse_payload(code, loads(data)), n, repeat), base)

        def full():
            for f in FrameDecoder().feed(frame):
                parse_payload(f.command, f.json())

        row("  decode frame + Frame.json + parse_payload", per_call(full, n, repeat), base)

    jog = CATALOG.code("JOG_OPERATION_MOVE")
    wire = {"axis": 3, "direction": 1}
    print("-- outbound, jog start (sent every 0.1 s while a jog key is held)")
    base = per_call(lambda: payload_bytes(wire), n, repeat)
    row("  compact JSON of the dict (baseline)", base, None)
    row("  dump_outbound 0x2901 dict", per_call(lambda: dump_outbound(jog, wire), n, repeat), base)
    row("  JogStart(...).wire_dict()", per_call(lambda: JogStart(axis=3, direction=1).wire_dict(), n, repeat), base)
    row("  encode_frame(dump_outbound(...))", per_call(lambda: encode_frame(jog, dump_outbound(jog, wire)), n, repeat), base)

    line = "MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20"
    ins = Instruction.from_listing(line)
    print("-- job listing lines (no baseline: the listing has no cheaper parse)")
    m = max(1, n // 4)
    row("  Instruction.from_listing MOVL", per_call(lambda: Instruction.from_listing(line), m, repeat), None)
    row("  Instruction.to_listing MOVL", per_call(lambda: ins.to_listing(), m, repeat), None)
    row("  Instruction.to_listing(lossless=True)", per_call(lambda: ins.to_listing(lossless=True), m, repeat), None)


if __name__ == "__main__":
    main()

"""Payload model costs: lenient parse of hot inbound payloads and strict outbound dumps.

Prints figures (microseconds per call and calls per second); asserts nothing.
Run: .venv/bin/python bench/bench_models.py
"""

from __future__ import annotations

import json
import time

from protocol.catalog import CATALOG
from protocol.frames import FrameDecoder, encode_frame
from protocol.instructions import Instruction
from protocol.models import JogStart, dump_outbound, parse_payload


def per_call(fn, n: int) -> float:
    fn()  # warm up
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def main() -> None:
    pos = {"coord": 1, "configuration": 0, "pos": [400.0, 0.0, 500.0, 180.0, 0.0, 0.0, 0.0], "robot": 1}
    code_pos = CATALOG.code("CURRENTPOS_RESPOND")
    io = {"status": [1.0, 0.0, -1.0] * 11}
    code_io = CATALOG.code("GPIO_DIN_RESPOND")
    jog = CATALOG.code("JOG_OPERATION_MOVE")
    frame = encode_frame(code_pos, json.dumps(pos).encode())
    line = "MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20"
    ins = Instruction.from_listing(line)
    cases = [
        ("json.loads only (baseline), 0x2A03", lambda: json.loads(json.dumps(pos)), 20000),
        ("parse_payload 0x2A03 position", lambda: parse_payload(code_pos, pos), 20000),
        ("decode frame + parse 0x2A03", lambda: [parse_payload(f.command, f.json()) for f in FrameDecoder().feed(frame)], 20000),
        ("parse_payload 0x3606 DIN x33", lambda: parse_payload(code_io, io), 20000),
        ("dump_outbound 0x2901 dict", lambda: dump_outbound(jog, {"axis": 3, "direction": 1}), 20000),
        ("JogStart(...).wire_dict()", lambda: JogStart(axis=3, direction=1).wire_dict(), 20000),
        ("Instruction.from_listing MOVL", lambda: Instruction.from_listing(line), 5000),
        ("Instruction.to_listing MOVL", lambda: ins.to_listing(), 5000),
        ("Instruction.to_listing(lossless=True)", lambda: ins.to_listing(lossless=True), 5000),
    ]
    base = None
    print(f"{'case':42} {'us/call':>9} {'calls/s':>10} {'x baseline':>10}")
    for name, fn, n in cases:
        dt = per_call(fn, n)
        base = base or dt
        print(f"{name:42} {dt * 1e6:9.2f} {1 / dt:10.0f} {dt / base:10.1f}")


if __name__ == "__main__":
    main()

"""The simulator's loopback control port (what ``pendant sim-io``/``sim-fault`` use) under bad input
(issue 8 item 6): an over-long line is refused in words, no request raises out of the server, and
error texts arrive whole."""

from __future__ import annotations

import asyncio
import json

from pendant_tui.simulator import control
from pendant_tui.simulator.server import SimConfig, Simulator

HOST = "127.0.0.1"


async def _sim(tmp_path) -> Simulator:
    s = Simulator(SimConfig(port=0, file_port=None, control_port=0, state_dir=tmp_path))
    await s.start()
    return s


async def _ask_raw(port: int, line: bytes) -> tuple[list[dict], bool]:
    """Send ``line``; the answers until the server hangs up or goes quiet, and whether it hung up."""
    reader, writer = await asyncio.open_connection(HOST, port)
    answers, closed = [], False
    try:
        writer.write(line)
        await writer.drain()
        while True:
            try:
                got = await asyncio.wait_for(reader.readline(), 1.0)
            except asyncio.TimeoutError:
                break
            except (ConnectionError, OSError):
                closed = True
                break
            if not got:
                closed = True
                break
            answers.append(json.loads(got))
    finally:
        writer.close()
    return answers, closed


async def test_a_200_kb_line_is_refused_in_words_and_the_port_keeps_working(tmp_path):
    loop = asyncio.get_running_loop()
    unhandled: list = []
    previous = loop.get_exception_handler()
    loop.set_exception_handler(lambda lp, ctx: unhandled.append(ctx))
    s = await _sim(tmp_path)
    try:
        answers, closed = await _ask_raw(s.control_port, b'{"op": "status", "pad": "' + b"x" * 200_000 + b'"}\n')
        assert closed and len(answers) == 1, answers
        assert answers[0]["ok"] is False and "longer than 64 KiB" in answers[0]["error"]
        assert (await control.request(HOST, s.control_port, {"op": "status"}))["ok"]
    finally:
        await s.stop()
        loop.set_exception_handler(previous)
    assert not unhandled, unhandled


async def test_error_texts_keep_their_quotes_and_odd_values_are_answered(tmp_path):
    s = await _sim(tmp_path)
    try:
        bad = await control.request(HOST, s.control_port, {"op": "ain", "port": 1, "value": "abc"})
        assert bad["ok"] is False and bad["error"].endswith("'abc'"), bad
        unknown = await control.request(HOST, s.control_port, {"op": "sing"})
        assert unknown["error"].startswith("unknown op 'sing'"), unknown
        answers, _ = await _ask_raw(s.control_port, b'{"op": "din", "port": 1e400, "value": 1}\n')
        assert answers and answers[0]["ok"] is False and "port" in answers[0]["error"], answers
        answers, _ = await _ask_raw(s.control_port, b'{"op": "fault", "kind": "delay", "arg": 1e400}\n')
        assert answers and answers[0]["ok"] is False, answers
    finally:
        await s.stop()

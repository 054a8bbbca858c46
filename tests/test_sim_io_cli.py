"""``pendant sim-io`` reads and writes, ``pendant sim --io/--wire`` (docs/io.md)."""

from __future__ import annotations

import asyncio
import json
import re
import signal
import subprocess
import sys
import time

import pytest

from pendant_helpers import start_sim
from test_sim_io import connect


def pendant(*args: str, timeout: float = 20) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pendant_tui.cli", *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture
async def iosim(tmp_path):
    s = await start_sim(tmp_path, control_port=0)
    yield s
    await s.stop()


async def test_sim_io_prints_what_the_pendant_wrote(iosim):
    c, pushes = await connect(iosim)
    try:
        await c.send("GPIO_DOUT_SET", {"port": 5, "status": 1})
        await c.send("ANALOG_OUT_SET", {"port": 3, "value": 4.5})
        await pushes.wait("ANALOG_OUT_RESPOND", lambda p: p["value"][2] == 4.5)
        addr = f"127.0.0.1:{iosim.control_port}"
        one = await asyncio.to_thread(pendant, "sim-io", addr, "dout", "5")
        assert (one.returncode, one.stdout, one.stderr) == (0, "1\n", "")
        off = await asyncio.to_thread(pendant, "sim-io", addr, "dout", "6")
        assert off.stdout == "0\n"
        analog = await asyncio.to_thread(pendant, "sim-io", addr, "aout", "3")
        assert analog.stdout == "4.5\n"
        every = await asyncio.to_thread(pendant, "sim-io", addr, "dout")
        assert json.loads(every.stdout) == [0, 0, 0, 0, 1] + [0] * 11
    finally:
        await c.close()


async def test_sim_io_sets_inputs_the_pendant_sees(iosim):
    c, pushes = await connect(iosim)
    try:
        addr = f"127.0.0.1:{iosim.control_port}"
        r = await asyncio.to_thread(pendant, "sim-io", addr, "din", "3", "on")
        assert (r.returncode, r.stdout) == (0, "DIN 3 = 1\n")
        await pushes.wait("GPIO_DIN_RESPOND", lambda p: p["status"][2] == 1)
        r = await asyncio.to_thread(pendant, "sim-io", addr, "ain", "2", "3.3")
        assert r.returncode == 0
        await pushes.wait("ANALOG_IN_RESPOND", lambda p: p["value"][1] == 3.3)
    finally:
        await c.close()


@pytest.mark.parametrize("args, text", [
    (["dout", "17"], "DOUT port 17 does not exist (1..16)"),
    (["din", "17", "1"], "DIN port 17 does not exist (1..16)"),
    (["ain", "1", "wet"], "value 'wet' is not a number"),
    (["ain", "1", "10.5"], "10.5 V is outside the analog range 0..10 V"),
    (["din", "1", "maybe"], "level must be 0/1"),
])
async def test_sim_io_refusals_are_one_line_and_change_nothing(iosim, args, text):
    r = await asyncio.to_thread(pendant, "sim-io", f"127.0.0.1:{iosim.control_port}", *args)
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and text in lines[0], r.stderr
    assert iosim.io.din == [0] * 16 and iosim.io.ain == [0.0] * 4


@pytest.mark.parametrize("args, text", [
    (["--io", "16/16/4"], "give DIN/DOUT/AIN/AOUT port counts"),
    (["--io", "8/8/2/2,8/8/2/2,8/8/2/2,8/8/2/2,8/8/2/2"], "at most 4 boards"),
    (["--wire", "5:7:x"], "give DOUT:DIN[:DELAY]"),
    (["--wire", "5:20"], "DIN 20 does not exist"),
])
def test_pendant_sim_bad_io_options_are_one_line(tmp_path, args, text):
    r = pendant("sim", "--port", "0", "--file-port", "0", "--control-port", "0", "--state-dir", str(tmp_path), *args)
    assert r.returncode == 2
    assert text in r.stderr and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_pendant_sim_with_boards_and_a_wire(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "pendant_tui.cli", "sim", "--port", "0", "--file-port", "0", "--control-port", "0",
         "--state-dir", str(tmp_path), "--io", "16/16/4/4,32/32/8/8,virtual:16/16", "--wire", "5:7:0.2"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        line = proc.stdout.readline()
        assert "IO 16/16/4/4,32/32/8/8 + virtual IO, wire 5:7:0.2" in line, line
        control = re.search(r"control 127\.0\.0\.1:(\d+)", line).group(1)
        addr = f"127.0.0.1:{control}"
        assert pendant("sim-io", addr, "dout", "64").stdout == "0\n"  # 16 + 32 + 16 DOUTs
        assert pendant("sim-io", addr, "dout", "65").returncode == 2
        assert pendant("sim-io", addr, "dout", "5", "1").returncode == 0
        time.sleep(0.4)  # past the wire's delay
        assert pendant("sim-io", addr, "din", "7").stdout == "1\n"
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0 and "Traceback" not in err

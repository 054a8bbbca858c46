"""The points domain (pendant_tui/domains/points.py): every page of 999 global points read from the
real simulator, edits read back, refusals in the controller's words, and replies of an unexpected
shape kept where readable, the rest listed and logged, never an exception."""

from __future__ import annotations

import asyncio
import logging
import time

import pytest

from pendant_helpers import start_sim
from pendant_tui.config import Config
from pendant_tui.domains.points import PointsDomain
from pendant_tui.simulator.vars import vars_store
from pendant_tui.store import Store
from protocol.catalog import CATALOG


async def live_store(sim) -> Store:
    store = Store("127.0.0.1", sim.port, Config(), label="simulator")
    await store.start()
    deadline = time.monotonic() + 8
    while not store.state.live:
        assert time.monotonic() < deadline, "store live"
        await asyncio.sleep(0.02)
    return store


async def test_999_points_are_read_page_by_page_and_edits_are_read_back(tmp_path):
    sim = await start_sim(tmp_path)
    st = vars_store(sim)
    for i in range(1, 1000):
        st.robot_points(1)[f"GP{i:04d}"] = {"coord": 0, "pos": [float(i), -45.5, 30.25, 0.0, -90.0, 180.0],
                                            "note": f"point number {i}", "configuration": 0, "tool": 0, "user": 0}
    st.save()
    store = await live_store(sim)
    try:
        dom: PointsDomain = store.points
        out = await dom.read_points()
        assert out.ok and len(dom.state.gpoints) == 999
        assert dom.state.gpoints["GP0999"].values[0] == 999.0 and dom.state.gpoints["GP0999"].note == "point number 999"
        # the controller refuses: its words come back, and the state is what it holds
        out = await dom.set_point({"robot": 1, "posName": "GP0005", "coord": 0, "pos": [1, 2, 3, 4, 5, 6], "note": "two\nlines"})
        assert not out.ok and out.field == "note"  # the model refuses it before sending
        out = await dom.set_var({"varName": "GI001", "varType": 2, "varValue": 1.5})
        assert not out.ok and out.field == "varValue" and "whole number" in out.reason
        out = await dom.set_var({"varName": "GI001", "varType": 2, "varValue": 12, "varNote": "count"})
        assert out.ok and dom.state.gvars["GI001"].value == 12 and dom.state.gvars["GI001"].note == "count"
        out = await dom.clear_point("GP0001")
        assert out.ok and "GP0001" not in dom.state.gpoints
        # a tool that is not defined: refused before sending, naming the field
        out = await dom.set_point({"robot": 1, "posName": "GP0002", "coord": 1, "pos": [400, 0, 500, 180, 0, 0], "tool": 6})
        assert not out.ok and out.field == "tool" and "tool 6 is not defined" in out.reason
    finally:
        await store.close()
        await sim.stop()


def test_replies_of_an_unexpected_shape_are_read_where_they_can_be_and_never_raise(caplog):
    store = Store("127.0.0.1", 1, Config())
    dom: PointsDomain = store.points
    h = store._handlers
    C = CATALOG.code
    caplog.set_level(logging.WARNING)
    odd = [
        ("GLOBAL_POSITION_RESPOUND", {"posName": "GP0003", "posValue": "not a list"}),
        ("GLOBAL_POSITION_RESPOUND", {"posName": "GP0004", "posValue": [0, 0]}),
        ("GLOBAL_POSITION_RESPOUND", {"posValue": [0, 0, 1, 2, 3, 4, 5, 6]}),
        ("GLOBAL_VARIANT_RESPOUND", {"varName": "GD001", "varType": 3, "varValue": "x"}),
        ("GLOBAL_VARIANT_RESPOUND", {"varName": "ZZ1", "varType": 9}),
        ("TOOLPARAMETER_RESPOND", {"toolNum": 2, "tool": [1, 2, 3]}),
        ("TOOLPARAMETER_RESPOND", {"toolNum": 3, "tool": {"x": "a", "y": 1, "z": 2, "A": 0, "B": 0, "C": 0}}),
        ("USERPOSDATA_RESPOND", {"userNum": 2, "inquire": "Calibration", "status": True, "pos": [1, 2]}),
        ("TOOLCALIBRATION_RESULT", {"result": "maybe"}),
    ]
    for name, payload in odd:
        h[C(name)](payload, C(name), payload)  # what the core does with a frame of that word
    # what could be read is there
    h[C("GLOBAL_POSITION_RESPOUND")]({"posName": "GP0007", "posValue": [1, 0, 400, 0, 500, 180, 0, 0], "posNote": "ok"}, 0, None)
    assert dom.state.gpoints["GP0007"].coord == 1 and dom.state.gpoints["GP0007"].values == [400, 0, 500, 180, 0, 0]
    assert "GP0003" not in dom.state.gpoints and "GP0004" not in dom.state.gpoints
    assert dom.state.gvars["GD001"].value == 0.0  # the name and type are known, the value was not a number
    assert dom.state.tools[3].values == [0.0, 1.0, 2.0, 0.0, 0.0, 0.0] and 2 not in dom.state.tools
    assert dom.state.users[2].values is None
    # the rest is listed (the page shows how many) and logged
    problems = " | ".join(dom.state.pt_problems)
    for needle in ("GP0003", "GP0004", "without a point name", "GD001", "ZZ1", "tool answer", "tool 3", "user frame 2"):
        assert needle in problems, needle
    assert "points:" in caplog.text


async def test_learn_takes_the_position_of_the_current_frame(tmp_path):
    sim = await start_sim(tmp_path)
    sim.robot(1).joints[:6] = [10.0, 20.0, 30.0, 0.0, 40.0, 5.0]
    store = await live_store(sim)
    try:
        dom: PointsDomain = store.points
        for coord, stored, src in ((0, 0, 0), (1, 1, 1), (2, 1, 1)):  # the tool frame is answered as the base pose
            store.set_coord(coord)
            deadline = time.monotonic() + 5
            while store.state.coord != coord or not store.state.positions.get(src):
                assert time.monotonic() < deadline, f"frame {coord}"
                await asyncio.sleep(0.02)
            await asyncio.sleep(0.3)  # a position poll in that frame
            out = await dom.learn_point(f"GP000{coord + 1}")
            assert out.ok, out.reason
            pt = dom.state.gpoints[f"GP000{coord + 1}"]
            assert pt.coord == stored and pt.values[:6] == pytest.approx(store.state.positions[src][:6], abs=1e-3)
            assert stored == 0 or pt.tool == 0
    finally:
        await store.close()
        await sim.stop()

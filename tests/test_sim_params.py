"""The simulator's parameter store and state files under bad input (issue 8, items 1-4): every SET is
checked before anything is stored, NaN/Infinity never get in or out, state files are checked on load,
the store is bounded and written incrementally. Real simulator on loopback, real client."""

from __future__ import annotations

import asyncio
import json
import math

import pytest

from pendant_tui.simulator import params as params_mod
from pendant_tui.simulator.server import SimConfig, Simulator, wire_bytes
from protocol.catalog import CATALOG
from protocol.client import ControllerClient

from pendant_helpers import SIM_HOST, client, sim, start_sim  # noqa: F401  (fixtures)

C = CATALOG.code


def strict_json(data: bytes):
    """json.loads that refuses NaN/Infinity, as every JSON parser but Python's does."""
    def refuse(name):
        raise ValueError(f"{name} is not JSON")

    return json.loads(data.decode("utf-8"), parse_constant=refuse) if data.strip() else None


class Inbox:
    """Every frame the client receives (raw data kept), and a wait for a matching one."""

    def __init__(self, client: ControllerClient):
        self.frames: list = []
        self._new = asyncio.Event()
        client.subscribe(None, self._on)

    def _on(self, frame, payload) -> None:
        self.frames.append(frame)
        self._new.set()

    def errors(self) -> list[dict]:
        return [strict_json(f.data) for f in self.frames if f.command == C("ERROR_CODE")]

    async def wait(self, name: str, pred=lambda p: True, timeout: float = 5.0) -> dict:
        """The first frame ``name`` received whose payload matches ``pred`` (a SET's RESPOND push:
        wait for it before asking, or the question's reply may be an earlier push)."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while True:
            for f in self.frames:
                if f.command == C(name) and pred(strict_json(f.data)):
                    return strict_json(f.data)
            left = deadline - loop.time()
            assert left > 0, f"no {name} matching within {timeout}s; got {[x.name for x in self.frames[-10:]]}"
            self._new.clear()
            try:
                await asyncio.wait_for(self._new.wait(), left)
            except asyncio.TimeoutError:
                pass

    async def error(self, needle: str, timeout: float = 5.0) -> dict:
        return await self.wait("ERROR_CODE", lambda p: needle in p["data"], timeout)


async def control_request(sim, payload: dict) -> dict:
    from pendant_tui.simulator import control

    return await control.request(SIM_HOST, sim.control_port, payload)


async def connect(sim) -> ControllerClient:
    c = ControllerClient(reconnect=False)
    await c.connect(SIM_HOST, sim.port)
    return c


# -- item 1: a SET is checked against its model before anything is stored ------------------------


async def test_dh_set_with_a_list_for_pitch_is_refused_and_dh_queries_keep_answering(sim, client):
    inbox = Inbox(client)
    await client.send("DHPARAMETER_SET", {"pitch": [1, 2]}, validate=False)
    err = await inbox.error("DHPARAMETER_SET")
    assert err["code"] == 1003 and "pitch" in err["data"] and "nothing changed" in err["data"]
    dh = await client.request("DHPARAMETER_INQUIRE", {"robot": 1})
    assert dh["pitch"] == 10.0 and dh["Link"]["axis2"]["a"] == 270.0
    assert sim.params.find(C("DHPARAMETER_SET")) is None
    # a valid SET still goes through, and a list pitch after it changes nothing
    await client.send("DHPARAMETER_SET", {"robot": 1, "pitch": 5.0})
    await inbox.wait("DHPARAMETER_RESPOND", lambda p: p["pitch"] == 5.0)
    await client.send("DHPARAMETER_SET", {"robot": 1, "pitch": [1, 2]}, validate=False)
    dh = await client.request("DHPARAMETER_INQUIRE", {"robot": 1})  # answered after the refusal
    assert dh["pitch"] == 5.0
    assert len([e for e in inbox.errors() if "pitch" in e["data"]]) == 2
    assert not [e for e in inbox.errors() if e["code"] == 9000], inbox.errors()


async def test_a_set_without_a_model_is_checked_against_the_spec_examples_shape(sim, client):
    inbox = Inbox(client)
    # 0x4007 WELDPARAMETER_SET: no model; the spec's example says num is a number, parameter an object
    await client.send("WELDPARAMETER_SET", {"num": 1, "parameter": [1, 2]}, validate=False)
    assert "parameter: must be an object" in (await inbox.error("WELDPARAMETER_SET"))["data"]
    await client.send("WELDPARAMETER_SET", {"num": 1, "parameter": {"arcOnVol": "high"}}, validate=False)
    assert "parameter.arcOnVol: must be a number" in (await inbox.error("arcOnVol"))["data"]
    assert sim.params.find(C("WELDPARAMETER_SET"), {"num": 1}) is None
    await client.send("WELDPARAMETER_SET", {"num": 1, "parameter": {"arcOnVol": 12.5}}, validate=False)
    await inbox.wait("WELDPARAMETER_RESPOND")
    got = await client.request("WELDPARAMETER_INQUIRE", {"num": 1})
    assert got["parameter"] == {"arcOnVol": 12.5}


async def test_a_craft_set_whose_handler_stores_it_is_checked_against_the_spec_example(sim, client):
    inbox = Inbox(client)
    # PAL_PLANE_PARM_SET: the crafts handler stores "pallet"; "ranks" is an object in the spec
    await client.send("PAL_PLANE_PARM_SET", {"robot": 1, "craftID": 1, "graphic": 1,
                                             "pallet": {"graphicType": 0, "ranks": "abc"}}, validate=False)
    err = await inbox.error("PAL_PLANE_PARM_SET refused")
    assert "pallet.ranks: must be an object" in err["data"]
    state = await client.request("PAL_STATE_INQUIRE", {"robot": 1, "craftID": 1})
    assert isinstance(state["pallet"], dict)
    assert not [e for e in inbox.errors() if e["code"] == 9000], inbox.errors()


def _write(path, doc) -> None:
    path.write_text(json.dumps(doc), "utf-8")


async def test_stored_entries_that_fail_their_model_are_reported_and_their_defaults_served(tmp_path):
    dh_key = f"0x{params_mod.respond_word(C('DHPARAMETER_SET')) or C('DHPARAMETER_SET'):04X}"
    weld_key = f"0x{params_mod.respond_word(C('WELDPARAMETER_SET')):04X}"
    _write(tmp_path / "params.json", {
        dh_key: [{"pitch": [1, 2], "robot": 1}],
        weld_key: [{"num": 1, "parameter": "broken"}, {"num": 2, "parameter": {"arcOnVol": 3.5}}],
    })
    s = await start_sim(tmp_path)
    try:
        problems = " | ".join(s.state_problems)
        assert "DHPARAMETER" in problems and "pitch" in problems, problems
        assert "WELDPARAMETER" in problems and "parameter" in problems, problems
        c = await connect(s)
        inbox = Inbox(c)
        try:
            assert (await c.request("DHPARAMETER_INQUIRE", {"robot": 1}))["pitch"] == 10.0
            weld1 = await c.request("WELDPARAMETER_INQUIRE", {"num": 1})
            assert isinstance(weld1["parameter"], dict)  # the spec's default, not "broken"
            assert (await c.request("WELDPARAMETER_INQUIRE", {"num": 2}))["parameter"] == {"arcOnVol": 3.5}
            assert not [e for e in inbox.errors() if e["code"] == 9000], inbox.errors()
        finally:
            await c.close()
        saved = json.loads((tmp_path / "params.json").read_text("utf-8"))
        assert "broken" not in json.dumps(saved) and "[1, 2]" not in json.dumps(saved)  # never served again
        assert saved[weld_key] == [{"num": 2, "parameter": {"arcOnVol": 3.5}}]
    finally:
        await s.stop()


# -- item 2: NaN and Infinity ------------------------------------------------------------------


async def test_nan_and_infinity_are_refused_on_input_and_nothing_non_json_goes_out(sim, client):
    inbox = Inbox(client)
    speed = sim.robot(1).speed
    raw = [
        ("SPEED_SET", b'{"robot":1,"speed":NaN}', "speed"),
        ("ISDEG_PARAM_SET", b'{"isDeg":Infinity}', "isDeg"),
        ("WELDPARAMETER_SET", b'{"num":1,"parameter":{"arcOnVol":-Infinity}}', "parameter.arcOnVol"),
        ("WELDPARAMETER_INQUIRE", b'{"num":NaN}', "num"),  # a selector the default would echo back
        ("JOG_JOINTPARAMETER_INQUIRE", b'{"AxisNum":Infinity}', "AxisNum"),
        ("CURRENTPOS_INQUIRE", b'{"robot":NaN,"coord":0}', "robot"),
    ]
    for name, data, field in raw:
        await client.send(name, data, validate=False)  # raw bytes: the client itself refuses NaN
        err = await inbox.error(f"{name} refused")
        assert f"{field}: must be a finite number" in err["data"], err
    # the link is still fine and nothing changed
    assert (await client.request("SPEED_INQUIRE", {"robot": 1}))["speed"] == speed
    assert sim.params.find(C("ISDEG_PARAM_SET")) is None
    for frame in inbox.frames:
        strict_json(frame.data)  # raises on NaN/Infinity: every reply is JSON
    assert not [e for e in inbox.errors() if e["code"] == 9000], inbox.errors()


@pytest.mark.parametrize("data", [b'{"axis":Infinity}', b'{"robot":NaN}'])
async def test_a_stop_with_a_non_finite_field_still_stops(sim, client, data):
    inbox = Inbox(client)
    await client.send("JOG_OPERATION_MOVE", {"axis": 1, "direction": 1})
    loop = asyncio.get_running_loop()
    deadline = loop.time() + 2.0
    while not sim.motion.is_moving() and loop.time() < deadline:
        await asyncio.sleep(0.01)
    assert sim.motion.is_moving(), "the jog never started"
    await client.send("JOG_OPERATION_STOP", data, validate=False)
    stopped_by = loop.time() + 0.15  # well inside the 0.4 s jog watchdog
    while sim.motion.is_moving() and loop.time() < stopped_by:
        await asyncio.sleep(0.01)
    assert not sim.motion.is_moving(), "a stop with a NaN/Infinity field was not obeyed"
    assert "read as {}" in (await inbox.wait("WARING_CODE", lambda p: "JOG_OPERATION_STOP" in p["data"]))["data"]


async def test_non_finite_numbers_are_never_written(sim):
    with pytest.raises(ValueError):
        sim.params.put(C("ISDEG_PARAM_SET"), {"isDeg": math.nan})
    assert sim.params.find(C("ISDEG_PARAM_SET")) is None
    with pytest.raises(ValueError):
        wire_bytes({"value": [1.0, math.inf]})
    with pytest.raises(ValueError):
        sim.persist.save("probe", {"x": math.nan})
    assert not (sim.state_dir / "probe.json").exists()
    sim.params.flush(force=True)
    assert "NaN" not in (sim.state_dir / "params.json").read_text("utf-8")


# -- item 3: state files are type-checked on load ------------------------------------------------


async def test_io_and_robot_state_files_with_wrong_types_are_reported_and_defaults_served(tmp_path):
    _write(tmp_path / "io.json", {"dout": ["on"] * 16, "aout": ["a", "b", 1.5, 2.0]})
    _write(tmp_path / "robots.json", {"1": {"robot_type": "R_GENERAL_6S", "joints": ["x"] * 6, "speed": "fast",
                                            "tool": 42, "coord": 1}})
    # a string among the joints used to stop the simulator from starting
    s = Simulator(SimConfig(port=0, file_port=None, control_port=0, state_dir=tmp_path))
    await s.start()
    try:
        problems = " | ".join(s.state_problems)
        for needle in ("io.json: dout", "io.json: aout", "robots.json: robot 1: joints", "speed", "tool"):
            assert needle in problems, (needle, problems)
        status = await control_request(s, {"op": "status"})  # what pendant sim's control port reports
        assert status["result"]["state_problems"] == s.state_problems
        r = s.robot(1)
        assert r.joints == [0.0] * 6 and r.speed == 10 and r.tool == 0 and r.coord == 1  # coord was valid
        c = await connect(s)
        inbox = Inbox(c)
        try:
            aout = await c.request("ANALOG_OUT_INQUIRE", {})
            assert aout["value"][:4] == [0.0] * 4
            dout = await c.request("GPIO_DOUT_INQUIRE", {})
            assert dout["status"][:16] == [0] * 16
            pos = await c.request("CURRENTPOS_INQUIRE", {"robot": 1, "coord": 0})
            assert pos["pos"][:6] == [0.0] * 6
            assert not [e for e in inbox.errors() if e["code"] == 9000], inbox.errors()
        finally:
            await c.close()
    finally:
        await s.stop()
    saved = json.loads((tmp_path / "io.json").read_text("utf-8"))
    assert saved["dout"] == [0] * 16  # the defaults were written back, not the strings


# -- item 4: bounded store, incremental writes ---------------------------------------------------


async def test_store_entries_are_bounded_by_the_controllers_selector_ranges(sim, client):
    inbox = Inbox(client)
    for n in range(0, 14):  # user frames 0..9 exist
        await client.send("USERANNOTATION_SET", {"userNum": n, "note": f"u{n}"}, validate=False)
    await client.send("USERANNOTATION_SET", {"userNum": 1, "note": "x", "robot": 3}, validate=False)
    err = await inbox.error("robot: must be a whole number 0..1")
    assert "1 robot" in err["data"]
    await inbox.error("userNum: must be")
    key = sim.params.key_for(C("USERANNOTATION_SET"))
    assert sorted(int(e["userNum"]) for e in sim.params.values[key]) == list(range(10))
    # a selector without a fixed range (weld process numbers): at most MAX_ENTRIES entries
    big = {f"v{i}": float(i) for i in range(60)}  # ~1 KB a SET, as in the report
    for n in range(params_mod.MAX_ENTRIES + 20):
        await client.send("WELDPARAMETER_SET", {"num": n, "parameter": big}, validate=False)
    await inbox.error("at most")
    await inbox.wait("WELDPARAMETER_RESPOND", lambda p: p["num"] == params_mod.MAX_ENTRIES - 1)
    assert (await client.request("WELDPARAMETER_INQUIRE", {"num": 0}))["parameter"] == big
    assert len(sim.params.values[sim.params.key_for(C("WELDPARAMETER_SET"))]) == params_mod.MAX_ENTRIES
    # an entry that is stored already can still be changed when the word is full
    await client.send("WELDPARAMETER_SET", {"num": 5, "parameter": {"v0": 9.0}}, validate=False)
    await inbox.wait("WELDPARAMETER_RESPOND", lambda p: p["parameter"] == {"v0": 9.0})
    assert (await client.request("WELDPARAMETER_INQUIRE", {"num": 5}))["parameter"] == {"v0": 9.0}
    sim.params.flush(force=True)
    size = (sim.state_dir / "params.json").stat().st_size
    assert size < 400_000, size


async def test_sets_are_journaled_not_rewritten_each_time_and_survive_a_kill(tmp_path, monkeypatch):
    monkeypatch.setattr(params_mod, "COMPACT_DELAY", 60.0, raising=False)  # no compaction during this test
    _write(tmp_path / "params.json", {})
    before = (tmp_path / "params.json").read_bytes()
    s = await start_sim(tmp_path)
    try:
        c = await connect(s)
        inbox = Inbox(c)
        try:
            for n in range(1, 21):
                await c.send("WELDPARAMETER_SET", {"num": n, "parameter": {"arcOnVol": float(n)}}, validate=False)
            # the RESPOND pushed for the last SET is its acknowledgement
            await inbox.wait("WELDPARAMETER_RESPOND", lambda p: p["num"] == 20 and p["parameter"] == {"arcOnVol": 20.0})
        finally:
            await c.close()
        assert (tmp_path / "params.json").read_bytes() == before  # not rewritten once per SET
        lines = (tmp_path / "params.journal").read_text("utf-8").splitlines()
        assert len(lines) == 20
        # a kill now: a new simulator on the same directory finds every acknowledged SET
        other = Simulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=tmp_path))
        assert other.params.find(C("WELDPARAMETER_SET"), {"num": 20}) == {"num": 20, "parameter": {"arcOnVol": 20.0}}
        assert not other.state_problems
    finally:
        await s.stop()
    # stop flushes: everything in params.json, no journal left
    saved = json.loads((tmp_path / "params.json").read_text("utf-8"))
    assert len(saved[f"0x{s.params.key_for(C('WELDPARAMETER_SET')):04X}"]) == 20
    assert not (tmp_path / params_mod.JOURNAL).exists()


async def test_a_journal_line_cut_short_by_a_kill_is_ignored(tmp_path):
    key = f"0x{params_mod.respond_word(C('WELDPARAMETER_SET')):04X}"
    good = json.dumps({"k": key, "v": {"num": 1, "parameter": {"arcOnVol": 1.0}}})
    (tmp_path / params_mod.JOURNAL).write_text(good + "\n" + good[:25], "utf-8")
    s = Simulator(SimConfig(port=0, file_port=0, control_port=None, state_dir=tmp_path))
    assert s.params.find(C("WELDPARAMETER_SET"), {"num": 1})["parameter"] == {"arcOnVol": 1.0}
    assert not s.state_problems  # an unacknowledged half line is no problem to report
    assert not (tmp_path / params_mod.JOURNAL).exists()  # compacted into params.json at load


async def test_a_factory_reset_is_not_undone_by_the_journal(tmp_path):
    s = await start_sim(tmp_path, preset="idle")
    try:
        c = await connect(s)
        inbox = Inbox(c)
        try:
            await c.send("WELDPARAMETER_SET", {"num": 1, "parameter": {"arcOnVol": 1.0}}, validate=False)
            await inbox.wait("WELDPARAMETER_RESPOND")
            await c.send("RETURN_FACTORY_SET", {})
            await inbox.wait("INFO_CODE", lambda p: "factory" in p["data"])
        finally:
            await c.close()
        # a kill right after the reset: what the journal held before it must not come back
        other = Simulator(SimConfig(port=0, file_port=None, control_port=None, state_dir=tmp_path))
        assert other.params.find(C("WELDPARAMETER_SET"), {"num": 1}) is None
    finally:
        await s.stop()

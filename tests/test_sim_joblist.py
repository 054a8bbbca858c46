"""The simulator's side of the Programs page: 1,000 jobs listed, file times, its own rotated log,
configuration files on disk, and the wrong-edit fault (real simulator, real sockets, no Textual)."""

from __future__ import annotations

import asyncio
import time

from pendant_helpers import SIM_HOST, client, sim  # noqa: F401  (fixtures)

from protocol.filetransfer import download


async def test_a_thousand_jobs_are_listed_once_each_with_size_and_time(sim, client):  # noqa: F811
    d = sim.state_dir / "job" / "R1"
    d.mkdir(parents=True, exist_ok=True)
    for n in range(1000):
        (d / f"J{n:04d}.JBR").write_text(f"NOP\nTIMER T={n}.0\nEND\n")
    reply = await client.request("JOBFILE_LIST_INQUIRE", None, timeout=10)
    assert reply["summary"]["jobfilenum"] == [1000]
    assert all(p["listnum"] == len(p["jobfilelist"]) <= 10 for p in reply["parts"])
    names = [e["name"] for p in reply["parts"] for e in p["jobfilelist"]]
    assert len(names) == 1000 and sorted(set(names)) == sorted(f"J{n:04d}.JBR" for n in range(1000))
    entry = reply["parts"][0]["jobfilelist"][0]
    path = d / entry["name"]
    assert entry["size"] == path.stat().st_size
    assert entry["time"] == time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(path.stat().st_mtime))
    # an edit on disk shows at once (the MD5 cache follows the file)
    path.write_text("NOP\nTIMER T=9.5\nEND\n")
    again = await client.request("JOBFILE_LIST_INQUIRE", None, timeout=10)
    import hashlib

    md5 = {e["name"]: e["MD5"] for p in again["parts"] for e in p["jobfilelist"]}
    assert md5[entry["name"]] == hashlib.md5(path.read_bytes()).hexdigest()


async def test_the_simulator_writes_its_own_log_listed_and_downloadable(sim, client):  # noqa: F811
    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "LOGGED"})
    reply = await client.request("LOGFILE_LIST_INQUIRE", {"num": 5})
    assert reply["logfilelist"][0] == "logInfo.0"
    text = (await download(SIM_HOST, sim.file_port, "log/logInfo.0")).decode()
    assert "simulator listening" in text and "pendant connected" in text and "job LOGGED.JBR created" in text


def test_the_log_rotates_and_keeps_at_most_keep_files(tmp_path):
    from pendant_tui.simulator import logs

    for n in range(40):
        logs.append(tmp_path, f"line {n} " + "x" * 100, max_bytes=1000, keep=3)
    names = sorted(p.name for p in (tmp_path / "log").iterdir())
    assert names == ["logInfo.0", "logInfo.1", "logInfo.2"]
    assert all(p.stat().st_size <= 1000 for p in (tmp_path / "log").iterdir())
    assert "line 39" in (tmp_path / "log" / "logInfo.0").read_text()
    assert "line 0 " not in "".join(p.read_text() for p in (tmp_path / "log").iterdir())  # the oldest went


async def test_a_stopped_simulator_writes_no_more_to_its_log(tmp_path):
    import logging

    from pendant_helpers import start_sim

    a = await start_sim(tmp_path / "a")
    await a.stop()
    before = (tmp_path / "a" / "log" / "logInfo.0").read_text()
    assert "simulator stopping" in before
    logging.getLogger("pendant.sim").warning("after the stop")
    assert (tmp_path / "a" / "log" / "logInfo.0").read_text() == before


def test_records_of_another_event_loop_are_not_this_simulators(tmp_path):
    import logging

    from pendant_tui.simulator import logs

    loop = asyncio.new_event_loop()
    try:
        handler = logs.attach(tmp_path, loop)
        try:
            logging.getLogger("pendant.sim").warning("from outside its loop")
            loop.run_until_complete(asyncio.sleep(0))
            loop.run_until_complete(_log_inside("inside its loop"))
        finally:
            logs.detach(handler)
    finally:
        loop.close()
    text = (tmp_path / "log" / "logInfo.0").read_text()
    assert "inside its loop" in text and "from outside" not in text


async def _log_inside(text: str) -> None:
    import logging

    logging.getLogger("pendant.sim").warning(text)


async def test_configuration_files_exist_on_disk_from_the_start(sim, client):  # noqa: F811
    reply = await client.request("CONFIG_FILE_INQUIRY", {})
    assert reply["filenum"] == len(reply["filelist"]) >= 3
    for name in reply["filelist"]:
        assert (sim.state_dir / name).is_file()
        assert await download(SIM_HOST, sim.file_port, f"config/{name}") == (sim.state_dir / name).read_bytes()


async def test_wrong_edit_fault_puts_the_next_edit_one_line_off_then_edits_are_right(sim, client):  # noqa: F811
    from pendant_tui.simulator import jobs

    await client.send("JOBFILE_CREATE", {"robot": 1, "jobName": "W"})
    for n, t in enumerate((1.0, 2.0, 3.0)):
        await client.send("JOB_INSERT_INSTR", {"pos": 2 + n, "cmd": {"type": 7, "time": t}})
    await client.request("JOBFILE_LIST_INQUIRE", None)  # the inserts are handled before the fault is set
    assert sim.fault("wrong-edit") == "the next job edit will be applied one line off"
    await client.send("JOB_MODIFY_INSTR", {"pos": 2, "cmd": {"type": 7, "time": 9.0}})
    await client.send("JOB_ERASE_INSTR", {"pos": 4})
    await client.request("JOBFILE_LIST_INQUIRE", None)  # every edit handled
    job = jobs.store(sim).load(1, "W")
    assert [i["time"] for i in job.instructions] == [1.0, 9.0]  # line 3 was modified instead of 2
    assert sim.faults.wrong_edit == 0
    await client.request("JOBFILE_LIST_INQUIRE", None)
    sim.fault("wrong-edit")
    sim.fault("clear")
    await client.send("JOB_ERASE_INSTR", {"pos": 2})
    await client.request("JOBFILE_LIST_INQUIRE", None)
    assert [i["time"] for i in jobs.store(sim).load(1, "W").instructions] == [9.0]


async def test_wrong_edit_through_the_control_port(tmp_path):
    from pendant_tui.simulator import control
    from pendant_tui.simulator.server import SimConfig, Simulator

    s = Simulator(SimConfig(port=0, file_port=None, control_port=0, state_dir=tmp_path))
    await s.start()
    try:
        answer = await control.request("127.0.0.1", s.control_port, {"op": "fault", "kind": "wrong-edit"})
        assert answer == {"ok": True, "result": "the next job edit will be applied one line off"}
        assert s.faults.wrong_edit == 1
        bad = await control.request("127.0.0.1", s.control_port, {"op": "fault", "kind": "wrong"})
        assert not bad["ok"] and "wrong-edit" in bad["error"]
    finally:
        await s.stop()
    await asyncio.sleep(0)

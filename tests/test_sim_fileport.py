"""The simulator's file port under abuse (issue 8 item 5): a trickling client loses the transfer slot,
symbolic links and the controller's own directory names are refused, a failed upload leaves no
partial file, connections are capped and idle ones closed. Real simulator, real sockets."""

from __future__ import annotations

import asyncio

import pytest

from pendant_tui.simulator import files
from protocol.catalog import CATALOG
from protocol.filetransfer import NoSuchFile, TransferBusy, TransferRefused, download, upload

from pendant_helpers import SIM_HOST as HOST
from pendant_helpers import sim  # noqa: F401  (fixture)
from test_sim_files import Raw

C = CATALOG.code


async def test_a_client_trickling_bytes_loses_the_transfer_slot(sim, monkeypatch):
    monkeypatch.setattr(files, "IDLE_TIMEOUT", 0.8)
    slow = await Raw.open(sim.file_port)
    try:
        slow.send("REQUEST_UPLOAD_FILE", {"name": "slow.bin", "size": 10_000})
        assert (await slow.next()).json() == {"answer": "yes"}
        with pytest.raises(TransferBusy):
            await upload(HOST, sim.file_port, "other.bin", b"x")

        async def trickle():  # one byte every 0.2 s: traffic, but no progress
            try:
                for _ in range(40):
                    slow.send("UPLOAD_FILE_DATA", b"y")
                    await slow.writer.drain()
                    await asyncio.sleep(0.2)
            except (ConnectionError, OSError):
                pass

        task = asyncio.get_running_loop().create_task(trickle())
        try:
            interrupt = await slow.next(timeout=5.0)
            assert interrupt.command == C("SEND_INTERRUPT") and "progress" in interrupt.json()["reason"]
            # the slot is free while the trickle goes on, and the laggard's connection is closed
            await upload(HOST, sim.file_port, "other.bin", b"x")
            with pytest.raises(AssertionError, match="connection closed"):
                await slow.next(timeout=3.0)
        finally:
            task.cancel()
    finally:
        await slow.close()
    assert (sim.state_dir / "files" / "other.bin").read_bytes() == b"x"
    assert not (sim.state_dir / "files" / "slow.bin").exists()


async def test_steady_chunks_are_progress_even_when_slow(sim, monkeypatch):
    monkeypatch.setattr(files, "IDLE_TIMEOUT", 0.8)
    data = bytes(range(256)) * 24  # 3 chunks
    raw = await Raw.open(sim.file_port)
    try:
        raw.send("REQUEST_UPLOAD_FILE", {"name": "steady.bin", "size": len(data)})
        assert (await raw.next()).json() == {"answer": "yes"}
        for i in range(0, len(data), files.CHUNK):
            await asyncio.sleep(0.5)  # each chunk well inside the deadline, the whole well past it
            raw.send("UPLOAD_FILE_DATA", data[i:i + files.CHUNK])
        raw.send("UPLOAD_FILE_FINISH", {"finish": True})
        done = await raw.next(timeout=3.0)
        assert done.command == C("UPLOAD_FILE_FINISH") and done.json()["success"] is True
    finally:
        await raw.close()
    assert (sim.state_dir / "files" / "steady.bin").read_bytes() == data


async def test_symbolic_links_in_the_state_dir_are_refused_for_reads_and_writes(sim, tmp_path_factory):
    outside = tmp_path_factory.mktemp("outside")
    (outside / "secret.txt").write_text("secret")
    (outside / "evil.json").write_text("{}")
    (sim.state_dir / "files").mkdir(exist_ok=True)
    (sim.state_dir / "files" / "linkdir").symlink_to(outside, target_is_directory=True)
    (sim.state_dir / "files" / "link.txt").symlink_to(outside / "secret.txt")
    (sim.state_dir / "evil.json").symlink_to(outside / "evil.json")
    for name in ("linkdir/secret.txt", "link.txt", "evil.json", "config/evil.json"):
        with pytest.raises(NoSuchFile):
            await download(HOST, sim.file_port, name)
    for name in ("linkdir/new.txt", "link.txt", "evil.json"):
        with pytest.raises(TransferRefused, match="symbolic link"):
            await upload(HOST, sim.file_port, name, b"overwritten")
    assert sorted(p.name for p in outside.iterdir()) == ["evil.json", "secret.txt"]
    assert (outside / "secret.txt").read_text() == "secret" and (outside / "evil.json").read_text() == "{}"
    raw = await Raw.open(sim.file_port)
    try:
        raw.send("CONFIG_FILE_INQUIRY", {})
        assert "evil.json" not in (await raw.next()).json()["filelist"]
    finally:
        await raw.close()


@pytest.mark.parametrize("name", ["log", "job", "files", "config", "log/sub/x.txt"])
async def test_names_of_the_controllers_own_directories_are_refused(sim, name):
    files.append_log(sim.state_dir, "before")
    with pytest.raises(TransferRefused):
        await upload(HOST, sim.file_port, name, b"not a directory")
    assert (sim.state_dir / "log").is_dir()
    files.append_log(sim.state_dir, "after")
    assert "after" in (sim.state_dir / "log" / "logInfo.0").read_text()


async def test_a_failed_upload_leaves_no_partial_file(sim):
    raw = await Raw.open(sim.file_port)
    try:
        raw.send("REQUEST_UPLOAD_FILE", {"name": "x.bin", "size": 3})
        assert (await raw.next()).json() == {"answer": "yes"}
        raw.send("UPLOAD_FILE_DATA", b"abc")
        await raw.writer.drain()
        await asyncio.sleep(0.1)
        (sim.state_dir / "files" / "x.bin").mkdir(parents=True)  # the target became a directory meanwhile
        raw.send("UPLOAD_FILE_FINISH", {"finish": True})
        done = await raw.next()
        assert done.command == C("UPLOAD_FILE_FINISH") and done.json()["success"] is False
    finally:
        await raw.close()
    leftovers = [p.name for p in (sim.state_dir / "files").iterdir() if p.name != "x.bin"]
    assert leftovers == [], leftovers
    assert not list((sim.state_dir / "files" / "x.bin").iterdir())


async def test_connections_are_capped_and_idle_ones_closed(sim, monkeypatch):
    monkeypatch.setattr(files, "CONN_IDLE", 1.0)
    conns = [await asyncio.open_connection(HOST, sim.file_port) for _ in range(files.MAX_CONNECTIONS + 12)]
    try:
        async def closed(reader) -> bool:
            try:
                return await asyncio.wait_for(reader.read(100), 0.5) == b""
            except asyncio.TimeoutError:
                return False
            except (ConnectionError, OSError):
                return True

        states = await asyncio.gather(*(closed(r) for r, _ in conns))
        assert states.count(False) == files.MAX_CONNECTIONS, states  # the first ones stay, the rest are shut
        assert all(states[files.MAX_CONNECTIONS:])
        # idle ones go after CONN_IDLE; then the port serves again
        await asyncio.sleep(1.6)
        assert all(await asyncio.gather(*(closed(r) for r, _ in conns[: files.MAX_CONNECTIONS])))
        await upload(HOST, sim.file_port, "after.bin", b"ok")
    finally:
        for _, w in conns:
            w.close()

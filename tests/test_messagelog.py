"""The persistent message log: file format, sessions, acknowledge, rotation, export, config."""

from __future__ import annotations

import csv
import json
import os

import pytest

from pendant_tui.config import ConfigError, from_dict
from pendant_tui.messagelog import LogEntry, MessageLog, MessagesConfig, default_path, parse_config, short_path
from pendant_tui.store import ControllerMessage

T0 = 1_767_225_600.0  # 2026-01-01 00:00:00 UTC


def entry(i: int, kind: str = "error", **kw) -> LogEntry:
    return LogEntry(time=T0 + i, kind=kind, text=f"message {i}", code=3000 + i, **kw)


def test_entries_are_json_lines_and_come_back_as_history(tmp_path):
    p = tmp_path / "m.jsonl"
    log = MessageLog(p)
    log.add(entry(1, source="ERROR_CODE", command=0x2B03, robot=1))
    log.add(LogEntry(T0 + 2, "warning", "中文 警告", code=None))
    lines = p.read_text("utf-8").splitlines()
    assert [json.loads(x)["kind"] for x in lines] == ["error", "warning"]
    assert json.loads(lines[0]) == {"t": T0 + 1, "kind": "error", "text": "message 1", "code": 3001, "source": "ERROR_CODE",
                                    "cmd": 0x2B03, "robot": 1, "session": log.session}
    assert "中文 警告" in lines[1]  # raw UTF-8, readable with any pager
    assert [e.text for e in log.current()] == ["message 1", "中文 警告"]

    again = MessageLog(p)  # the next start of the app
    assert [(e.kind, e.text, e.code, e.robot) for e in again.history()] == [
        ("error", "message 1", 3001, 1), ("warning", "中文 警告", None, None)]
    assert again.current() == []  # earlier sessions are history, not current


def test_acknowledge_moves_current_to_history_only(tmp_path):
    log = MessageLog(tmp_path / "m.jsonl")
    for i in range(3):
        log.add(entry(i))
    assert len(log.current()) == 3
    assert log.acknowledge() == 3
    assert log.current() == [] and len(log.history()) == 3
    log.add(entry(9, "info"))
    assert [e.text for e in log.current()] == ["message 9"]
    assert log.acknowledge() == 1 and log.acknowledge() == 0


def test_broken_lines_are_skipped_never_raised(tmp_path):
    p = tmp_path / "m.jsonl"
    good = entry(1).to_json()
    p.write_text("\n".join([good, "{not json", "[1, 2]", '{"kind": "error"}', '{"t": "x"}', "[" * 5000,
                            '{"t": 5, "kind": "alien", "text": {"a": 1}}', good]) + "\n", "utf-8")
    log = MessageLog(p)
    assert [e.text for e in log.history()] == ["message 1", '{"a": 1}', "message 1"]
    assert log.history()[1].kind == "info"  # unknown kinds are kept as info, not dropped


def test_rotation_bounds_the_files_and_keeps_reading_the_backups(tmp_path):
    p = tmp_path / "m.jsonl"
    log = MessageLog(p, max_bytes=2048, backups=2)
    for i in range(200):
        log.add(LogEntry(T0 + i, "info", f"line {i:03d} " + "x" * 40))
    files = sorted(x.name for x in tmp_path.iterdir())
    assert files == ["m.jsonl", "m.jsonl.1", "m.jsonl.2"]
    assert all(x.stat().st_size <= 2048 for x in tmp_path.iterdir())
    back = MessageLog(p, max_bytes=2048, backups=2)
    texts = [e.text[:8] for e in back.history()]
    assert texts[-1] == "line 199" and texts == sorted(texts)  # oldest first, across files
    assert 20 < len(texts) < 200  # the oldest rotated away


def test_unwritable_log_reports_in_words_and_keeps_working(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    log = MessageLog(blocker / "sub" / "m.jsonl")
    log.add(entry(1))
    assert log.error and "cannot write" in log.error
    assert [e.text for e in log.current()] == ["message 1"]


def test_export_writes_csv_of_the_given_entries(tmp_path):
    log = MessageLog(tmp_path / "m.jsonl", export_dir=tmp_path / "out", clock=lambda: T0)
    log.add(entry(1, robot=1, source="ERROR_CODE"))
    log.add(LogEntry(T0 + 2, "warning", 'comma, "quote"\nnewline', code=2102))
    path = log.export()
    assert path.parent == tmp_path / "out" and path.suffix == ".csv"
    rows = list(csv.reader(path.open(encoding="utf-8", newline="")))
    assert rows[0] == ["time", "kind", "code", "robot", "source", "current", "text"]
    assert [r[1:5] + r[6:] for r in rows[1:]] == [["error", "3001", "1", "ERROR_CODE", "message 1"],
                                                ["warning", "2102", "", "", 'comma, "quote"\nnewline']]
    assert rows[1][5] == "yes"
    second = log.export([log.history()[1]])  # same second: a new name, never overwritten
    assert second != path and len(list(csv.reader(second.open(encoding="utf-8")))) == 2


def test_controller_messages_are_recorded_with_their_source(tmp_path):
    log = MessageLog(tmp_path / "m.jsonl")
    log.add_controller_message(ControllerMessage(time=T0, severity="warning", text="jog refused", code=2102, robot=1,
                                                 command=0x2B04, source="WARING_CODE"))
    e = log.history()[0]
    assert (e.kind, e.code, e.source, e.command, e.robot) == ("warning", 2102, "WARING_CODE", 0x2B04, 1)


def test_default_path_follows_xdg_and_paths_are_shown_short(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert default_path() == tmp_path / "data" / "pendant" / "messages.jsonl"
    monkeypatch.delenv("XDG_DATA_HOME")
    monkeypatch.setenv("HOME", str(tmp_path))
    assert short_path(default_path()) == os.path.join("~", ".local", "share", "pendant", "messages.jsonl")


def test_config_section(tmp_path):
    cfg = from_dict({"messages": {"log": str(tmp_path / "x.jsonl"), "max_kib": 64, "backups": 1, "export_dir": "/tmp"}})
    assert cfg.messages == MessagesConfig(str(tmp_path / "x.jsonl"), 64, 1, "/tmp")
    log = MessageLog.from_config(cfg.messages)
    assert (log.path, log.max_bytes, log.backups) == (tmp_path / "x.jsonl", 64 * 1024, 1)
    with pytest.raises(ConfigError, match="max_kib"):
        from_dict({"messages": {"max_kib": "big"}})
    with pytest.raises(ConfigError, match="log"):
        from_dict({"messages": {"log": 3}})
    warnings: list[str] = []
    parse_config({"colour": 1}, warnings=warnings)
    assert warnings == ["unknown key messages.colour ignored"]


async def test_link_losses_of_a_real_store_are_logged_once_per_outage(tmp_path):
    """A store pointed at a closed port: one entry for the failed connect, not one per retry."""
    import asyncio
    import socket

    from pendant_tui.config import Config
    from pendant_tui.store import Store

    with socket.socket() as s:  # a loopback port with nobody listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cfg = Config()
    cfg.connection.reconnect_min = cfg.connection.reconnect_max = 0.05
    cfg.connection.timeout = 0.5
    store = Store("127.0.0.1", port, cfg)
    log = MessageLog(tmp_path / "m.jsonl").attach(store)
    await store.start()
    try:
        for _ in range(100):
            await asyncio.sleep(0.02)
            if store.state.conn.value == "lost" and store.state.retry_at:
                break
        await asyncio.sleep(0.3)  # several retries
    finally:
        await store.close()
    links = [e for e in log.history() if e.kind == "link"]
    assert len(links) == 1, [e.text for e in links]
    assert links[0].text.lower().startswith("cannot connect to 127.0.0.1:") and links[0].text.count("127.0.0.1") == 1
    assert links[0].source == "pendant"


def _file_texts(log: MessageLog) -> list[str]:
    out = []
    for p in log.files():
        if p.exists():
            out += [json.loads(x)["text"] for x in p.read_text("utf-8").splitlines() if x.strip()]
    return out


def test_a_long_log_is_held_whole_and_exported_whole(tmp_path):
    """10,000 entries over the live file and its backups: all of them come back and are exported."""
    p = tmp_path / "m.jsonl"
    p.with_name("m.jsonl.2").write_text("".join(entry(i).to_json() + "\n" for i in range(0, 4000)), "utf-8")
    p.with_name("m.jsonl.1").write_text("".join(entry(i).to_json() + "\n" for i in range(4000, 7000)), "utf-8")
    p.write_text("".join(entry(i).to_json() + "\n" for i in range(7000, 10000)), "utf-8")
    log = MessageLog(p, max_bytes=4 * 1024 * 1024, backups=2, export_dir=tmp_path / "out")
    assert len(log.history()) == 10000
    assert [e.text for e in log.history()[:1] + log.history()[-1:]] == ["message 0", "message 9999"]
    rows = list(csv.reader(log.export().open(encoding="utf-8", newline="")))
    assert len(rows) == 1 + 10000 and rows[1][6] == "message 0" and rows[-1][6] == "message 9999"


def test_memory_follows_the_files_through_rotation(tmp_path):
    """What a rotation deletes from disk leaves memory, nothing else: memory is the files, always."""
    p = tmp_path / "m.jsonl"
    log = MessageLog(p, max_bytes=4096, backups=2)
    for i in range(500):
        log.add(LogEntry(T0 + i, "info", f"line {i:03d} " + "x" * 40))
        if i % 37 == 0 or i == 499:
            assert [e.text for e in log.history()] == _file_texts(log), i
    assert 50 < len(log.history()) < 500
    assert [e.text for e in MessageLog(p, max_bytes=4096, backups=2).history()] == _file_texts(log)
    none = MessageLog(tmp_path / "n.jsonl", max_bytes=2048, backups=0)  # no backups: the live file only
    for i in range(100):
        none.add(LogEntry(T0 + i, "info", f"line {i:03d} " + "x" * 40))
    assert [e.text for e in none.history()] == _file_texts(none) and len(none.history()) < 100


def test_an_unwritable_log_is_bounded_in_memory(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    log = MessageLog(blocker / "m.jsonl", keep=100)
    for i in range(250):
        log.add(entry(i))
    assert log.error and [e.text for e in log.history()][::99] == ["message 150", "message 249"]

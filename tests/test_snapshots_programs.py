"""Snapshots of the Programs page (pytest-textual-snapshot; plain ``def`` tests: it runs its own loop).

Deterministic: the jobs are written into the simulator's state directory before it starts, with
fixed contents (so fixed MD5s) and fixed file times; the target shows as "simulator".
Update with ``pytest tests/test_snapshots_programs.py --snapshot-update`` after an intended change.
"""

from __future__ import annotations

import os
import time

import pytest

from pendant_helpers import make_app, until_live, wait_for

STAMP = 1_765_000_000  # a fixed file time for every job


@pytest.fixture(autouse=True)
def _utc(monkeypatch):
    # the list shows file times in local time: the same text in every time zone
    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    yield
    monkeypatch.undo()
    time.tzset()


def _app(tmp_path):
    state = tmp_path / "state"
    d = state / "job" / "R1"
    d.mkdir(parents=True)
    jobs = {"WELD_A.JBR": 3, "WELD_B.JBR": 40, "PICK.JBR": 400, "焊接1.JBR": 12, "BG_IO.JBP": 2, "GLOBAL1.JBPG": 1}
    for name, n in jobs.items():
        p = d / name
        p.write_text("NOP\n" + "".join(f"TIMER T={i}.0\n" for i in range(n)) + "END\n")
        os.utime(p, (STAMP, STAMP))
    app = make_app(tmp_path, start_page="programs", preset="idle")
    app.sim_config.state_dir = str(state)
    return app


def _before(pilot):
    async def run(pilot):
        app = pilot.app
        await until_live(pilot, app)
        await wait_for(pilot, lambda: len(app.screen.table.rows) == 6, what="six jobs listed")
        await app.store.jobs.set_main("PICK.JBR", 1)
        await pilot.pause(0.3)

    return run


def test_programs_page_80x24(snap_compare, tmp_path):
    assert snap_compare(_app(tmp_path), terminal_size=(80, 24), run_before=_before(None))


def test_programs_page_160x48(snap_compare, tmp_path):
    assert snap_compare(_app(tmp_path), terminal_size=(160, 48), run_before=_before(None))


def test_programs_page_chinese_80x24(snap_compare, tmp_path):
    app = _app(tmp_path)
    app.config.language = "zh"
    from pendant_tui import i18n

    i18n.set_language("zh")
    try:
        app.localize_bindings(app)
        assert snap_compare(app, terminal_size=(80, 24), run_before=_before(None))
    finally:
        i18n.set_language("en")

"""Snapshots of the program editor (80x24 English and Chinese, 160x48): a job with a motion line
at the cursor (the detail panel), a commented line, and the syntax check's list.

Deterministic: the job comes from the simulator's state dir, nothing timed is shown.
Update with ``pytest tests/test_snapshots_editor.py --snapshot-update`` after an intended change.
"""

from __future__ import annotations

from editor_helpers import editor_app, job_file, open_editor

JOBS = {
    "Q1.JBR": job_file(
        "Q1",
        [
            "MOVJ P0001 VJ=25% PL=0 ACC=10 DEC=10",
            "MOVL P0002 V=200mm/s PL=1 ACC=20 DEC=20",
            "//DOUT OT#(5) ON",
            "WHILE I001<3",
            "ADD I001 1",
            "MOVJ P0007 VJ=10% PL=0 ACC=10 DEC=10",
            "TIMER T=0.5",
        ],
        {"P0001": '{"ctype":0,"data":[0,0,0,0,-90,0]}', "P0002": '{"ctype":1,"data":[500,0,400,180,0,0]}'},
    )
}


def _before(pilot):
    async def run(pilot):
        app = pilot.app
        page = await open_editor(pilot, app, "Q1")
        page._move_cursor(3)
        await pilot.press("k")
        await pilot.pause(0.3)

    return run


def _zh(snap_compare, tmp_path, size):
    app = editor_app(tmp_path, JOBS, preset="idle")
    app.config.language = "zh"
    from pendant_tui import i18n

    i18n.set_language("zh")
    try:
        app.localize_bindings(app)
        return snap_compare(app, terminal_size=size, run_before=_before(None))
    finally:
        i18n.set_language("en")


def test_editor_80x24(snap_compare, tmp_path):
    app = editor_app(tmp_path, JOBS, preset="idle")
    assert snap_compare(app, terminal_size=(80, 24), run_before=_before(None))


def test_editor_chinese_80x24(snap_compare, tmp_path):
    assert _zh(snap_compare, tmp_path, (80, 24))


def test_editor_160x48(snap_compare, tmp_path):
    app = editor_app(tmp_path, JOBS, preset="ready")
    assert snap_compare(app, terminal_size=(160, 48), run_before=_before(None))

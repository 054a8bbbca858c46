"""Snapshots of the jog page (pytest-textual-snapshot; plain ``def`` tests: it runs its own loop).

Deterministic: the embedded simulator starts at the same pose every time, the target is shown
as "simulator" (never the ephemeral port), and nothing time-dependent is on the page.
Update with ``pytest tests/test_snapshots_jog.py --snapshot-update`` after an intended change.
"""

from __future__ import annotations

from pendant_helpers import make_app, until_live


def _before(pilot):
    async def run(pilot):
        await until_live(pilot, pilot.app)
        await pilot.pause(0.3)  # positions, limits and one paint

    return run


def test_jog_page_idle_80x24(snap_compare, tmp_path):
    app = make_app(tmp_path, preset="idle")
    assert snap_compare(app, terminal_size=(80, 24), run_before=_before(None))


def test_jog_page_ready_160x48(snap_compare, tmp_path):
    app = make_app(tmp_path, preset="ready")
    assert snap_compare(app, terminal_size=(160, 48), run_before=_before(None))


def test_jog_page_chinese_80x24(snap_compare, tmp_path):
    app = make_app(tmp_path, preset="idle")
    app.config.language = "zh"
    from pendant_tui import i18n

    i18n.set_language("zh")
    try:
        app.localize_bindings(app)
        assert snap_compare(app, terminal_size=(80, 24), run_before=_before(None))
    finally:
        i18n.set_language("en")


def test_jog_page_scara_external_axis_chinese_80x24(snap_compare, tmp_path):
    """A SCARA with one external axis: J1-J4 (J3 in mm) and E1 on its own key pair."""
    app = make_app(tmp_path, preset="idle")
    app.sim_config.robot_type = "R_SCARA"
    app.sim_config.external_axes = 1
    app.config.language = "zh"
    from pendant_tui import i18n

    i18n.set_language("zh")
    try:
        app.localize_bindings(app)
        assert snap_compare(app, terminal_size=(80, 24), run_before=_before(None))
    finally:
        i18n.set_language("en")

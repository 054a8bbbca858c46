"""Snapshots of the IO page (pytest-textual-snapshot; plain ``def`` tests: it runs its own loop).

Deterministic: the simulator's IO starts all off; the run-before sets a few ports and names
through the simulator and waits until the page shows them. Update with
``pytest tests/test_snapshots_io.py --snapshot-update`` after an intended change.
"""

from __future__ import annotations

import asyncio

from pendant_helpers import make_app, until_live, wait_for


def _setup(names: dict[str, list[str]]):
    async def run(pilot):
        app = pilot.app
        await until_live(pilot, app)
        sim = app.simulator.sim

        def drive():
            sim.set_din(3, 1)
            sim.set_dout(5, 1)
            sim.set_ain(1, 2.5)
            sim.set_aout(2, 7.25)
            for kind, table in names.items():
                sim.io_functions.set_names(kind, table)
                sim.push(f"{kind.upper()}_ANNOTATION_NAME_RESPOND", {"name": sim.io_functions.names(kind)})

        await asyncio.to_thread(app.simulator.call, drive)
        io = app.store.io
        await wait_for(pilot, lambda: io.value("din", 3) == 1 and io.value("aout", 2) == 7.25 and io.name("dout", 5), what="IO shown")
        await pilot.press("right", "down", "down", "down", "down")  # DOUT 5 selected
        await pilot.pause(0.4)

    return run


EN = {"din": ["", "", "part present", "door closed"], "dout": ["", "", "", "", "gripper close", "gripper open"],
      "ain": ["pressure"], "aout": ["", "spindle speed"]}
ZH = {"din": ["", "", "有料检测", "门已关"], "dout": ["", "", "", "", "夹爪闭合", "夹爪打开"],
      "ain": ["气压"], "aout": ["", "主轴转速"]}


def test_io_page_80x24(snap_compare, tmp_path):
    app = make_app(tmp_path, start_page="io")
    assert snap_compare(app, terminal_size=(80, 24), run_before=_setup(EN))


def test_io_page_160x48(snap_compare, tmp_path):
    app = make_app(tmp_path, start_page="io")
    app.sim_config.io = "16/16/4/4,32/32/8/8"
    assert snap_compare(app, terminal_size=(160, 48), run_before=_setup(EN))


def test_io_page_chinese_80x24(snap_compare, tmp_path):
    app = make_app(tmp_path, start_page="io")
    app.config.language = "zh"
    from pendant_tui import i18n

    i18n.set_language("zh")
    try:
        app.localize_bindings(app)
        assert snap_compare(app, terminal_size=(80, 24), run_before=_setup(ZH))
    finally:
        i18n.set_language("en")

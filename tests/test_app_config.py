"""Config: every key optional, clear errors, calibration writes keep the file; remapped keys work."""

from __future__ import annotations

import time

import pytest

from pendant_helpers import LOADED_JOG, hold, hold_until_moving, make_app, received, until_live, wait_for
from pendant_tui.app import resolve_target, run_app
from pendant_tui.config import Config, ConfigError, load, save_values
from pendant_tui.jog import JogState


def test_missing_default_file_is_all_defaults(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    cfg = load()
    assert cfg.language == "en" and cfg.jog.resend_interval <= 0.2 and cfg.poll.positions_hz >= 10


def test_full_file(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(
        'language = "zh"\ntheme = "nord"\n'
        '[controllers.cell1]\nhost = "10.0.0.5"\nport = 6001\n'
        '[keys]\nstop = "space"\n"jog.axis1.plus" = "1"\n'
        "[jog]\ninitial_window = 0.5\nrepeat_timeout = 0.12\nmeasured_initial_delay = 0.3\n"
        "[poll]\npositions_hz = 15\n[connection]\nreconnect_min = 0.5\n",
        "utf-8",
    )
    cfg = load(p)
    assert cfg.language == "zh" and cfg.theme == "nord"
    assert cfg.controllers["cell1"].host == "10.0.0.5" and cfg.controllers["cell1"].port == 6001
    assert cfg.keys["jog.axis1.plus"] == "1"
    assert cfg.jog.initial_window == 0.5 and cfg.jog.repeat_timeout == 0.12
    assert cfg.poll.positions_hz == 15 and cfg.connection.reconnect_min == 0.5
    assert cfg.warnings == []

    class A:
        host, port = "cell1", None

    assert resolve_target(A, cfg) == ("10.0.0.5", 6001)


@pytest.mark.parametrize(
    "text, words",
    [
        ("language = [", "not valid TOML"),
        ('language = "fr"', "language must be"),
        ("[jog]\nrepeat_timeout = \"fast\"", "jog.repeat_timeout must be a number"),
        ("[controllers.x]\nport = 1", "needs host"),
    ],
)
def test_bad_config_gives_a_clear_error(tmp_path, text, words):
    p = tmp_path / "bad.toml"
    p.write_text(text, "utf-8")
    with pytest.raises(ConfigError, match=words):
        load(p)


def test_unsafe_timing_is_clamped(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[jog]\nresend_interval = 3.0\nrepeat_timeout = 9\n", "utf-8")
    cfg = load(p)
    assert cfg.jog.resend_interval <= 0.2 and cfg.jog.repeat_timeout <= 0.6


def test_run_app_reports_a_bad_config_without_traceback(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("language = [", "utf-8")

    class A:
        host = port = language = None
        config = str(p)

    assert run_app(A) == 2
    err = capsys.readouterr().err
    assert "not valid TOML" in err and "Traceback" not in err


def test_save_values_keeps_comments_and_other_sections(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('# my pendant\nlanguage = "en"  # English\n\n[jog]\n# tuned by hand\nrepeat_timeout = 0.3\n\n[poll]\npositions_hz = 12\n', "utf-8")
    save_values(p, "jog", {"repeat_timeout": 0.15, "initial_window": 0.6})
    text = p.read_text("utf-8")
    assert "# my pendant" in text and "# tuned by hand" in text and "# English" in text
    cfg = load(p)
    assert cfg.jog.repeat_timeout == 0.15 and cfg.jog.initial_window == 0.6 and cfg.poll.positions_hz == 12
    save_values(tmp_path / "new" / "n.toml", "jog", {"quiet": 0.5})
    assert load(tmp_path / "new" / "n.toml").jog.quiet == 0.5


async def test_remapped_jog_key_jogs_and_default_key_does_not(tmp_path):
    app = make_app(tmp_path, **LOADED_JOG)  # a slow Pilot repeat on a loaded machine is not a release
    app.config.keys = {"jog.axis1.plus": "z"}
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await pilot.pause(0.1)
        t0 = time.time()
        await hold_until_moving(pilot, "z", 6)
        assert app.jog.state is JogState.MOVING and app.jog.key.axis == 1
        await wait_for(pilot, lambda: app.jog.state is JogState.IDLE, 2.0)
        assert received(app.trace_path, "JOG_OPERATION_MOVE", since=t0)
        await pilot.pause(0.4)
        t1 = time.time()
        await hold(pilot, "q", 6)  # q is no longer axis 1 +
        assert not received(app.trace_path, "JOG_OPERATION_MOVE", since=t1)


async def test_remapped_binding_and_calibration_writes_config(tmp_path):
    from screens.jog import CalibrationScreen

    app = make_app(tmp_path)
    app.config.keys = {"jog.frame": "n"}
    async with app.run_test(size=(80, 24)) as pilot:
        await until_live(pilot, app)
        await pilot.press("n")
        await wait_for(pilot, lambda: app.store.state.coord == 1, what="frame changed by the remapped key")
        await pilot.press("k")
        await wait_for(pilot, lambda: isinstance(app.screen, CalibrationScreen), what="calibration")
        for _ in range(10):  # a held key: ~50 ms repeats
            await pilot.press("x")
        await wait_for(pilot, lambda: app.screen.result is not None, 3.0, what="measured")
        delay, interval = app.screen.result
        assert 0 < delay < 1 and 0 < interval < 1
        await pilot.press("enter")
    cfg = load(tmp_path / "config.toml")
    assert cfg.jog.repeat_timeout == pytest.approx(app.jog.timing.repeat_timeout, abs=0.001)
    assert "measured_repeat_interval" in (tmp_path / "config.toml").read_text()

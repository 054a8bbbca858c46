"""No test touches the user's real home (issue 8 item 9).

conftest.py points HOME and the XDG dirs into a temp dir for the whole run and fails any test
that writes outside the allowed places; these tests check both halves."""

from __future__ import annotations

import os
import socket
from pathlib import Path

from conftest import GUARD, HOME_VARS, REAL_HOME
from pendant_helpers import text_with, wait_for


def _inside(path, root) -> bool:
    return Path(os.path.realpath(path)).is_relative_to(os.path.realpath(root))


def test_home_and_xdg_dirs_are_a_temp_dir(isolated_home):
    for var in HOME_VARS:
        assert _inside(os.environ[var], isolated_home), var
    assert not _inside(isolated_home, REAL_HOME)
    # The pendant's own defaults follow: its message log, config and simulator state.
    from pendant_tui.config import default_path as config_path
    from pendant_tui.messagelog import default_path as log_path
    from pendant_tui.simulator.state import default_state_dir

    for p in (config_path(), log_path(), default_state_dir()):
        assert _inside(p, isolated_home), p


def test_the_guard_sees_a_write_outside_and_lets_temp_dirs_be(tmp_path):
    assert GUARD.active
    # Where the bring-up test used to write: the real home's message log. (Unless the run's own
    # HOME is a temp dir, as when it is started with HOME pointed at one: then that is allowed.)
    home_log = os.path.join(REAL_HOME, ".local", "share", "pendant", "messages.jsonl")
    if not any(_inside(REAL_HOME, root) for root in GUARD.allowed):
        assert not GUARD.is_allowed(home_log)
    assert GUARD.is_allowed(str(tmp_path / "messages.jsonl"))
    # A real write, through the hook, to a place that is not allowed: recorded. (/proc/self is
    # this process's own and not allowed; the open fails harmlessly, the hook still sees it.)
    before = len(GUARD.violations)
    try:
        open("/proc/self/no-such-file-for-the-guard", "w").close()
    except OSError:
        pass
    assert [ev for ev, p in GUARD.violations[before:] if p.endswith("/no-such-file-for-the-guard")] == ["open"]
    del GUARD.violations[before:]  # that one was on purpose


async def test_pendant_with_default_log_writes_into_the_temp_home(tmp_path, isolated_home):
    """The scenario of the bug: an unreachable controller, the message log at its default path."""
    from pendant_tui.app import PendantApp
    from pendant_tui.config import Config

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    cfg = Config(path=tmp_path / "c.toml")  # messages.log left at its default
    app = PendantApp(cfg, "127.0.0.1", port, start_page="messages", watch_terminal=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: app.store is not None and app.store.state.conn.value == "lost", what="lost")
        await text_with(pilot, app, "Cannot connect")
    log = Path(os.environ["XDG_DATA_HOME"]) / "pendant" / "messages.jsonl"
    assert app.message_log.path == log
    assert f"127.0.0.1:{port}" in log.read_text("utf-8")
    assert _inside(log, isolated_home)

"""Test isolation: no test may touch the user's real home.

For the whole run HOME and the XDG base directories point into one temporary directory (the
pendant's message log, config and the embedded simulator's state all default to paths under
them). A guard watches every file this process writes, from any thread (the embedded simulator
runs in its own): a write outside the allowed places fails the test during which it happened,
and a write between tests fails the run.

Allowed: pytest's temporary directories and the system temp dir; the byte-code caches and the
test tools' own caches in the checkout (.pytest_cache, .hypothesis, snapshot files and report).
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading

import pytest

#: The environment variables that decide where per-user files go.
HOME_VARS = ("HOME", "XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME", "XDG_STATE_HOME")

REAL_HOME = os.path.realpath(os.path.expanduser("~"))
_ROOT = os.path.realpath(os.path.join(os.path.dirname(__file__), ".."))


def _norm(p: str) -> str:
    return os.path.realpath(p)


class WriteGuard:
    """Records writes (open for writing, create, rename, delete) outside the allowed roots."""

    _EVENTS = frozenset({"open", "os.rename", "os.remove", "os.rmdir", "os.mkdir", "os.symlink",
                         "os.link", "os.truncate", "shutil.rmtree", "shutil.copyfile", "shutil.move"})
    _WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC

    def __init__(self) -> None:
        self.allowed: list[str] = []
        self.allowed_names = {"__pycache__"}  # any byte-code cache, wherever a module lives
        self.violations: list[tuple[str, str]] = []
        self.active = False
        self._busy = threading.local()

    def allow(self, *roots: str) -> None:
        for r in roots:
            for p in {os.path.abspath(r), _norm(r)}:
                if p not in self.allowed:
                    self.allowed.append(p)

    def is_allowed(self, path: str) -> bool:
        p = _norm(path)
        if self.allowed_names.intersection(p.split(os.sep)):
            return True
        return any(p == root or p.startswith(root.rstrip(os.sep) + os.sep) for root in self.allowed)

    def __call__(self, event: str, args: tuple) -> None:
        if not self.active or event not in self._EVENTS or getattr(self._busy, "on", False):
            return
        self._busy.on = True  # realpath() below must not re-enter the hook
        try:
            paths: tuple = ()
            if event == "open":
                path, mode, flags = args
                writes = (isinstance(mode, str) and any(c in mode for c in "wax+")) or (
                    isinstance(flags, int) and flags & self._WRITE_FLAGS
                )
                paths = (path,) if writes else ()
            elif event in ("os.rename", "shutil.move"):  # both ends change
                paths = args[:2] if event == "shutil.move" or args[2:4] == (None, None) else ()
            elif event in ("os.symlink", "os.link", "shutil.copyfile"):  # the new name is written
                paths = args[1:2] if event != "os.link" or args[3] is None else ()
            elif event in ("os.remove", "os.rmdir", "os.mkdir"):
                # relative to a directory fd (shutil.rmtree's walk): its "shutil.rmtree" was checked
                paths = args[:1] if args[-1] is None else ()
            else:
                paths = args[:1]
            for p in paths:
                if isinstance(p, int) or p is None:
                    continue  # a file descriptor: its open was checked
                p = os.fsdecode(os.fspath(p))
                if not self.is_allowed(p):
                    self.violations.append((event, _norm(p)))
        except Exception:
            pass  # never break the code under test; an odd argument is not a write we can place
        finally:
            self._busy.on = False


GUARD = WriteGuard()
sys.addaudithook(GUARD)  # cannot be removed: inert (``active`` False) outside the test run


@pytest.fixture(scope="session", autouse=True)
def isolated_home(tmp_path_factory):
    """HOME and the XDG dirs in one temp dir for the whole run; the write guard on."""
    home = tmp_path_factory.mktemp("home")
    mp = pytest.MonkeyPatch()
    mp.setenv("HOME", str(home))
    mp.setenv("XDG_CONFIG_HOME", str(home / ".config"))
    mp.setenv("XDG_DATA_HOME", str(home / ".local" / "share"))
    mp.setenv("XDG_CACHE_HOME", str(home / ".cache"))
    mp.setenv("XDG_STATE_HOME", str(home / ".local" / "state"))
    GUARD.allow(
        str(tmp_path_factory.getbasetemp()),
        tempfile.gettempdir(),
        os.devnull,
        os.path.join(_ROOT, ".pytest_cache"),
        os.path.join(_ROOT, ".hypothesis"),  # hypothesis' example database
        os.path.join(_ROOT, "tests", "__snapshots__"),  # --snapshot-update
        os.path.join(_ROOT, "snapshot_report.html"),  # pytest-textual-snapshot, on a failure
    )
    GUARD.active = True
    try:
        yield home
    finally:
        GUARD.active = False
        mp.undo()
    if GUARD.violations:
        pytest.fail("written outside the test's temporary dirs (between tests): " + _describe(GUARD.violations))


@pytest.fixture(autouse=True)
def no_writes_outside(isolated_home):
    """Fails the test during which anything was written outside the allowed places."""
    GUARD.violations.clear()
    yield
    found, GUARD.violations[:] = list(GUARD.violations), []
    if found:
        pytest.fail("written outside the test's temporary dirs: " + _describe(found))


@pytest.fixture(autouse=True)
def ui_state_reset():
    """The UI language and the glyph column are process-wide: each test starts from the defaults."""
    yield
    from pendant_tui import glyphs, i18n

    i18n.set_language("en")
    glyphs.configure("unicode")


def _describe(found: list[tuple[str, str]]) -> str:
    seen = list(dict.fromkeys(found))
    return "; ".join(f"{ev} {path}" for ev, path in seen[:10]) + (f" (+{len(seen) - 10} more)" if len(seen) > 10 else "")

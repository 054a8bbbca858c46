"""What a newcomer reads: README keys, docs/config.md, --help, the embedded simulator's ports
(issue 8 item 16)."""

from __future__ import annotations

import dataclasses
import re
import socket
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from pendant_helpers import text_with, until_live

ROOT = Path(__file__).resolve().parent.parent


def _bindings():
    """(class name, binding) for every binding with an id: the app's and every page's."""
    from pendant_tui.app import PAGES, PendantApp, page_class

    out, seen = [], set()
    for cls in [PendantApp] + [c for c in (page_class(p) for p in PAGES) if c is not None]:  # None: not there yet
        for bs in cls._merged_bindings.key_to_bindings.values():
            for b in bs:
                if b.id and (cls.__name__, b.id) not in seen:
                    seen.add((cls.__name__, b.id))
                    out.append((cls.__name__, b))
    return out


def test_docs_config_has_every_key_with_its_default():
    from pendant_tui.config import Config

    text = (ROOT / "docs" / "config.md").read_text("utf-8")
    block = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    doc = tomllib.loads(block)
    cfg = Config()
    for key in ("language", "theme", "glyphs"):
        assert doc[key] == getattr(cfg, key), key
    for section in ("jog", "poll", "connection", "messages"):
        want = {f.name: getattr(getattr(cfg, section), f.name) for f in dataclasses.fields(getattr(cfg, section))}
        assert doc[section] == want, section  # every key, with its default, nothing extra
    assert "controllers" in doc and "keys" in doc
    for _cls, b in _bindings():
        assert f"`{b.id}`" in text, b.id  # every binding id the [keys] table can remap


def test_readme_lists_every_key():
    text = (ROOT / "README.md").read_text("utf-8")
    for cls, b in _bindings():
        key = b.key_display or b.key.split(",")[0]
        assert f"`{key}`" in text, (cls, b.id, key)
    assert "docs/config.md" in text and "--sim-port" in text


def test_help_says_where_the_embedded_simulators_ports_are():
    from pendant_tui.cli import build_parser

    text = " ".join(build_parser().format_help().split())
    assert "--sim-port PORT" in text and "--sim-file-port PORT" in text
    assert "the Status page shows them" in text and "sim-io/sim-fault the control port (--sim-port + 1)" in text
    assert "pendant sim-fault 127.0.0.1:6001 alarm" in text


@pytest.mark.parametrize(
    "argv, error",
    [
        (["--sim-port", "70000"], "--sim-port 70000 is not a port number"),
        (["--sim-port", "65535"], "--sim-port 65535 is not a port number"),  # its control port would be 65536
        (["--sim-file-port", "0"], "--sim-file-port 0 is not a port number"),
        (["--host", "127.0.0.1", "--sim-port", "6000"], "not with --host"),
        (["--host", "127.0.0.1", "--file-port", "0"], "--file-port 0 is not a port number"),
        (["--file-port", "5000"], "the embedded simulator's is --sim-file-port"),
    ],
)
def test_bad_sim_ports_are_one_line(argv, error, tmp_path, capsys):
    from pendant_tui.app import run_app
    from pendant_tui.cli import build_parser

    (tmp_path / "c.toml").write_text("", "utf-8")
    args = build_parser().parse_args([*argv, "--config", str(tmp_path / "c.toml")])
    assert run_app(args) == 2
    err = capsys.readouterr().err
    assert error in err and len(err.strip().splitlines()) == 1, err


def _free_pair() -> int:
    """A port p with p and p + 1 free now."""
    for _ in range(50):
        with socket.socket() as a:
            a.bind(("127.0.0.1", 0))
            p = a.getsockname()[1]
            if p >= 65535:
                continue
            try:
                with socket.socket() as b:
                    b.bind(("127.0.0.1", p + 1))
                    return p
            except OSError:
                continue
    raise RuntimeError("no two adjacent free ports")


def _pendant(*argv: str) -> subprocess.CompletedProcess:
    """The pendant's command line, from a second shell."""
    return subprocess.run([sys.executable, "-m", "pendant_tui.cli", *argv], cwd=ROOT, capture_output=True, text=True, timeout=30)


async def test_fixed_sim_ports_are_shown_and_reachable_from_a_second_shell(tmp_path):
    from pendant_tui.app import PendantApp, embedded_sim_config
    from pendant_tui.config import Config

    port = _free_pair()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        file_port = s.getsockname()[1]
    cfg = Config(path=tmp_path / "c.toml")
    cfg.messages.log = str(tmp_path / "messages.jsonl")
    cfg.glyphs = "unicode"
    sim = dataclasses.replace(embedded_sim_config(cfg, port=port, file_port=file_port), state_dir=str(tmp_path / "sim"))
    assert (sim.port, sim.file_port, sim.control_port) == (port, file_port, port + 1)
    app = PendantApp(cfg, start_page="status", sim_config=sim, watch_terminal=False)
    async with app.run_test(size=(100, 30)) as pilot:
        await until_live(pilot, app)
        shown = f"command {port}, files {file_port}, control {port + 1}"
        assert shown in await text_with(pilot, app, shown)
        (tmp_path / "Q9.JBR").write_text("NOP\nEND\n", "utf-8")
        done = await __import__("asyncio").to_thread(_pendant, "put", f"127.0.0.1:{file_port}", str(tmp_path / "Q9.JBR"), "job/R1/Q9.JBR")
        assert done.returncode == 0, done.stderr
        done = await __import__("asyncio").to_thread(_pendant, "sim-fault", f"127.0.0.1:{port + 1}", "alarm", "Collision on axis 3")
        assert done.returncode == 0, done.stderr
        assert "Collision on axis 3" in await text_with(pilot, app, "Collision on axis 3")


def test_the_pendant_command_line_passes_the_sim_ports_to_the_app(tmp_path, monkeypatch):
    import pendant_tui.app as app_module
    from pendant_tui.cli import build_parser

    seen = {}

    class Recorder:
        def __init__(self, cfg, host, port, sim_config=None, **kw):
            seen.update(host=host, sim=sim_config, file_port=kw.get("file_port"))
            self.return_code = 0

        def run(self):
            pass

    monkeypatch.setattr(app_module, "PendantApp", Recorder)
    (tmp_path / "c.toml").write_text("", "utf-8")
    args = build_parser().parse_args(["--sim-port", "6100", "--sim-file-port", "5100", "--config", str(tmp_path / "c.toml")])
    assert app_module.run_app(args) == 0
    assert seen["host"] is None and (seen["sim"].port, seen["sim"].file_port, seen["sim"].control_port) == (6100, 5100, 6101)
    # a real controller's file port goes to the app (the Programs and editor pages' transfers)
    args = build_parser().parse_args(["--host", "10.0.0.7", "--file-port", "5123", "--config", str(tmp_path / "c.toml")])
    assert app_module.run_app(args) == 0
    assert seen["host"] == "10.0.0.7" and seen["file_port"] == 5123

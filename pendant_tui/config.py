"""Pendant configuration: one TOML file, every key optional.

Default location: ``$XDG_CONFIG_HOME/pendant/config.toml`` (``~/.config/pendant/config.toml``).
Every key, its default and its range: docs/config.md (keep it true when adding one; a test
checks that every key is there).

Read with ``tomllib``; written (calibration only) by ``save_values``, which rewrites just the
keys it sets and keeps the rest of the file, comments included.
"""

from __future__ import annotations

import os
import re
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from protocol.filetransfer import DEFAULT_FILE_PORT

from .jog import JogTiming
from .messagelog import MessagesConfig, parse_config as _parse_messages


class ConfigError(Exception):
    """A config file that cannot be used; the text says what and where."""


@dataclass
class Controller:
    name: str
    host: str
    port: int = 6000
    file_port: int = DEFAULT_FILE_PORT  # jobs and files


@dataclass
class PollConfig:
    positions_hz: float = 10.0
    background_positions_s: float = 2.0
    state_s: float = 3.0
    telemetry_hz: float = 4.0


@dataclass
class ConnectionConfig:
    timeout: float = 3.0
    heartbeat_interval: float = 2.0
    link_timeout: float = 6.0
    reconnect_min: float = 1.0
    reconnect_max: float = 10.0


@dataclass
class Config:
    language: str = "en"
    theme: str = "textual-dark"
    glyphs: str = "auto"  # "auto" (from TERM and the locale), "unicode" or "ascii" (pendant_tui/glyphs.py)
    controllers: dict[str, Controller] = field(default_factory=dict)
    keys: dict[str, str] = field(default_factory=dict)
    jog: JogTiming = field(default_factory=JogTiming)
    poll: PollConfig = field(default_factory=PollConfig)
    connection: ConnectionConfig = field(default_factory=ConnectionConfig)
    messages: MessagesConfig = field(default_factory=MessagesConfig)  # [messages]: log file (messagelog.py)
    path: Path | None = None  # where it was read from / calibration writes to
    warnings: list[str] = field(default_factory=list)


def default_path() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "pendant" / "config.toml"


def _fill(obj: Any, table: Any, section: str, warnings: list[str]) -> None:
    if not isinstance(table, dict):
        raise ConfigError(f"[{section}] must be a table")
    known = {f.name: f for f in fields(obj)}
    for key, value in table.items():
        f = known.get(key)
        if f is None:
            warnings.append(f"unknown key {section}.{key} ignored")
            continue
        current = getattr(obj, key)
        if isinstance(current, bool) or not isinstance(value, (int, float)) or isinstance(value, bool):
            raise ConfigError(f"{section}.{key} must be a number, not {value!r}")
        setattr(obj, key, type(current)(value))


def load(path: str | os.PathLike | None = None) -> Config:
    """Read the config (missing default file = all defaults). Raises ConfigError with a clear text."""
    explicit = path is not None
    p = Path(path) if explicit else default_path()
    cfg = Config(path=p)
    if not p.exists():
        if explicit:
            raise ConfigError(f"config file {p} does not exist")
        return cfg
    try:
        data = tomllib.loads(p.read_text("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read ({exc})") from None
    return from_dict(data, cfg)


def from_dict(data: dict[str, Any], cfg: Config | None = None) -> Config:
    cfg = cfg or Config()
    w = cfg.warnings
    for key, value in data.items():
        if key == "language":
            if not isinstance(value, str) or not value.lower().startswith(("en", "zh")):
                raise ConfigError(f'language must be "en" or "zh", not {value!r}')
            cfg.language = "zh" if value.lower().startswith("zh") else "en"
        elif key == "theme":
            if not isinstance(value, str):
                raise ConfigError("theme must be a string")
            cfg.theme = value
        elif key == "glyphs":
            if value not in ("auto", "unicode", "ascii"):
                raise ConfigError(f'glyphs must be "auto", "unicode" or "ascii", not {value!r}')
            cfg.glyphs = value
        elif key == "controllers":
            if not isinstance(value, dict):
                raise ConfigError("[controllers] must be a table of named controllers")
            for name, c in value.items():
                if not isinstance(c, dict) or not isinstance(c.get("host"), str):
                    raise ConfigError(f"controllers.{name} needs host = \"address\"")
                ports = {}
                for k, default in (("port", 6000), ("file_port", DEFAULT_FILE_PORT)):
                    ports[k] = c.get(k, default)
                    if not isinstance(ports[k], int) or isinstance(ports[k], bool) or not 0 < ports[k] < 65536:
                        raise ConfigError(f"controllers.{name}.{k} must be a port number")
                cfg.controllers[name] = Controller(name, c["host"], ports["port"], ports["file_port"])
        elif key == "keys":
            if not isinstance(value, dict) or not all(isinstance(v, str) for v in value.values()):
                raise ConfigError('[keys] maps binding ids to key names, e.g. stop = "space"')
            cfg.keys.update({str(k): v for k, v in value.items()})
        elif key == "jog":
            # measured_* are written by the calibration for the record; they are not settings.
            value = {k: v for k, v in value.items() if not str(k).startswith("measured_")} if isinstance(value, dict) else value
            _fill(cfg.jog, value, "jog", w)
            cfg.jog = cfg.jog.validated()
        elif key == "poll":
            _fill(cfg.poll, value, "poll", w)
        elif key == "connection":
            _fill(cfg.connection, value, "connection", w)
        elif key == "messages":
            try:
                _parse_messages(value, cfg.messages, w)
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
        else:
            w.append(f"unknown key {key} ignored")
    return cfg


# -- writing (calibration) ------------------------------------------------------------------

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key: str) -> str:
    return key if _BARE.match(key) else '"' + key.replace("\\", "\\\\").replace('"', '\\"') + '"'


def toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(round(value, 6))
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def save_values(path: str | os.PathLike, section: str, values: dict[str, Any]) -> Path:
    """Set ``[section] key = value`` lines in the file, keeping every other line as it is."""
    p = Path(path)
    lines = p.read_text("utf-8").splitlines() if p.exists() else []
    header = re.compile(r"^\s*\[\s*" + re.escape(section) + r"\s*\]\s*(#.*)?$")
    any_header = re.compile(r"^\s*\[")
    start = next((i for i, line in enumerate(lines) if header.match(line)), None)
    pending = dict(values)
    if start is None:
        if lines and lines[-1].strip():
            lines.append("")
        lines.append(f"[{section}]")
        lines.extend(f"{_toml_key(k)} = {toml_value(v)}" for k, v in pending.items())
    else:
        end = next((i for i in range(start + 1, len(lines)) if any_header.match(lines[i])), len(lines))
        for i in range(start + 1, end):
            m = re.match(r'^\s*("?)([^"=]+)\1\s*=', lines[i])
            if m and m.group(2).strip() in pending:
                k = m.group(2).strip()
                lines[i] = f"{_toml_key(k)} = {toml_value(pending.pop(k))}"
        insert_at = end
        while insert_at > start + 1 and not lines[insert_at - 1].strip():
            insert_at -= 1
        lines[insert_at:insert_at] = [f"{_toml_key(k)} = {toml_value(v)}" for k, v in pending.items()]
    p.parent.mkdir(parents=True, exist_ok=True)
    text = "\n".join(lines) + "\n"
    tomllib.loads(text)  # never write a file we could not read back
    tmp = p.with_suffix(p.suffix + ".tmp")
    tmp.write_text(text, "utf-8")
    os.replace(tmp, p)
    return p

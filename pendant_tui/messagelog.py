"""The persistent message log: every controller message (and link loss) in a JSON-lines file.

The log outlives the app: on start it reads the previous sessions back (they are *history*);
what arrives in this session and is not acknowledged is *current*. The file is bounded: when it
would grow past ``max_bytes`` it is rotated (``messages.jsonl`` -> ``messages.jsonl.1`` -> ... up
to ``backups`` old files). ``entries`` holds what the files hold, every file: the rotation
bound is the memory bound (about four times the bytes on disk; ``keep`` entries at most, for an
unwritable file or a huge configured one), and an entry leaves memory when its file is rotated
away. A broken line is skipped, an unwritable file is reported once in ``error`` and the log
keeps working in memory: a log problem must never take the pendant down.

Default path: ``$XDG_DATA_HOME/pendant/messages.jsonl`` (``~/.local/share/pendant/...``);
config ``[messages] log = "path"``, ``max_kib``, ``backups``, ``export_dir``.

One line per entry::

    {"t": 1767225600.0, "kind": "error", "code": 3001, "text": "...", "source": "ERROR_CODE",
     "cmd": 11011, "robot": 1, "session": "20260101-000000-1234"}
"""

from __future__ import annotations

import csv
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

#: message kinds, in filter order; "link" is the pendant's own record of the connection
KINDS: tuple[str, ...] = ("error", "warning", "info", "link")


@dataclass
class MessagesConfig:
    log: str = ""  # "" = default_path()
    max_kib: int = 1024  # rotate when the file would grow past this
    backups: int = 3  # rotated files kept
    export_dir: str = ""  # "" = next to the log


def parse_config(table: Any, cfg: MessagesConfig | None = None, warnings: list[str] | None = None) -> MessagesConfig:
    """``[messages]`` of the config file; raises ValueError with a clear text."""
    cfg = cfg or MessagesConfig()
    if not isinstance(table, dict):
        raise ValueError("[messages] must be a table")
    for key, value in table.items():
        if key in ("log", "export_dir"):
            if not isinstance(value, str):
                raise ValueError(f"messages.{key} must be a path string, not {value!r}")
            setattr(cfg, key, value)
        elif key in ("max_kib", "backups"):
            if isinstance(value, bool) or not isinstance(value, int) or value < (1 if key == "max_kib" else 0):
                raise ValueError(f"messages.{key} must be a whole number >= {1 if key == 'max_kib' else 0}, not {value!r}")
            setattr(cfg, key, value)
        elif warnings is not None:
            warnings.append(f"unknown key messages.{key} ignored")
    return cfg


def data_dir() -> Path:
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "pendant"


def default_path() -> Path:
    return data_dir() / "messages.jsonl"


def short_path(p: Path | str) -> str:
    """``~/...`` for paths under the home directory (shorter on screen)."""
    s = str(p)
    home = os.path.expanduser("~")
    if home and home != "/" and (s == home or s.startswith(home + os.sep)):
        return "~" + s[len(home):]
    return s


@dataclass(slots=True)  # a long log is tens of thousands of these
class LogEntry:
    time: float  # epoch seconds
    kind: str  # one of KINDS
    text: str
    code: int | None = None
    source: str = ""  # catalog name of the command word, or "pendant"
    command: int | None = None
    robot: int | None = None
    session: str = ""
    # in memory only
    seq: int = field(default=0, compare=False)
    acked: bool = field(default=False, compare=False)

    def to_json(self) -> str:
        d: dict[str, Any] = {"t": round(self.time, 3), "kind": self.kind, "text": self.text}
        for k, v in (("code", self.code), ("source", self.source), ("cmd", self.command), ("robot", self.robot), ("session", self.session)):
            if v not in (None, ""):
                d[k] = v
        return json.dumps(d, ensure_ascii=False)

    @classmethod
    def from_json(cls, line: str) -> "LogEntry | None":
        """One log line; None for anything that is not a valid entry (never raises)."""
        try:
            d = json.loads(line)
        except (ValueError, RecursionError):
            return None
        if not isinstance(d, dict):
            return None
        try:
            t = float(d["t"])
            kind = str(d.get("kind", "info"))
            text = d.get("text", "")
            text = text if isinstance(text, str) else json.dumps(text, ensure_ascii=False)
        except (KeyError, TypeError, ValueError):
            return None
        if kind not in KINDS:
            kind = "info"
        return cls(
            time=t,
            kind=kind,
            text=text,
            code=_int(d.get("code")),
            source=str(d.get("source", "")),
            command=_int(d.get("cmd")),
            robot=_int(d.get("robot")),
            session=str(d.get("session", "")),
        )


def _int(v: Any) -> int | None:
    if v is None or isinstance(v, bool):
        return None
    try:
        return int(v)
    except (TypeError, ValueError):
        return None


Listener = Callable[[LogEntry], None]


class MessageLog:
    """See module docstring. ``attach(store)`` records the store's messages and link losses."""

    def __init__(
        self,
        path: str | os.PathLike | None = None,
        *,
        max_bytes: int = 1024 * 1024,
        backups: int = 3,
        keep: int = 100_000,
        export_dir: str | os.PathLike | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        self.path = Path(path).expanduser() if path else default_path()
        self.max_bytes = max(1024, int(max_bytes))
        self.backups = max(0, int(backups))
        self.keep = max(100, int(keep))
        self.export_dir = Path(export_dir).expanduser() if export_dir else self.path.parent
        self.clock = clock
        self.session = time.strftime("%Y%m%d-%H%M%S", time.localtime(clock())) + f"-{os.getpid()}"
        self.entries: list[LogEntry] = []  # oldest first: history then this session
        # entries per file of files() (oldest first), so a rotation drops from memory exactly what
        # it deletes from disk
        self._in_file: list[int] = [0] * (self.backups + 1)
        self.error: str | None = None  # last problem writing/reading the file, in words
        self._listeners: list[Listener] = []
        self._seq = 0
        self._unsubs: list[Callable[[], None]] = []
        self._was_live = False
        self._lost_logged = False
        self.load()

    @classmethod
    def from_config(cls, cfg: MessagesConfig | None) -> "MessageLog":
        cfg = cfg or MessagesConfig()
        return cls(cfg.log or None, max_bytes=cfg.max_kib * 1024, backups=cfg.backups, export_dir=cfg.export_dir or None)

    # ------------------------------------------------------------------ reading
    def files(self) -> list[Path]:
        """Log files, oldest first (rotated backups, then the live file)."""
        return [self.path.with_name(f"{self.path.name}.{i}") for i in range(self.backups, 0, -1)] + [self.path]

    def load(self) -> None:
        for i, p in enumerate(self.files()):
            n = 0
            try:
                with open(p, "r", encoding="utf-8", errors="replace") as fh:
                    for line in fh:
                        if line.strip():
                            e = LogEntry.from_json(line)
                            if e is not None:
                                e.acked = True  # earlier sessions are history
                                self._number(e)
                                self.entries.append(e)
                                n += 1
            except FileNotFoundError:
                pass
            except OSError as exc:
                self.error = f"cannot read {short_path(p)}: {exc.strerror or exc}"
            self._in_file[i] = n
        self._drop_oldest(len(self.entries) - self.keep)

    def _drop_oldest(self, n: int) -> None:
        n = min(n, len(self.entries))
        if n <= 0:
            return
        del self.entries[:n]
        for i, k in enumerate(self._in_file):
            take = min(k, n)
            self._in_file[i] -= take
            n -= take

    def _number(self, e: LogEntry) -> None:
        self._seq += 1
        e.seq = self._seq

    # ------------------------------------------------------------------ writing
    def add(self, entry: LogEntry) -> LogEntry:
        if not entry.session:
            entry.session = self.session
        self._number(entry)
        self.entries.append(entry)
        self._write(entry.to_json() + "\n")  # may rotate: then the oldest file's entries leave
        self._in_file[-1] += 1  # (one that could not be written goes with its neighbours)
        self._drop_oldest(len(self.entries) - self.keep)  # nothing rotates while the file is unwritable
        for cb in list(self._listeners):
            try:
                cb(entry)
            except Exception:  # a broken view must not lose the log
                pass
        return entry

    def _write(self, line: str) -> None:
        """Append one line, rotating first when it would not fit."""
        data = line.encode("utf-8")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            try:
                size = self.path.stat().st_size
            except FileNotFoundError:
                size = 0
            if size and size + len(data) > self.max_bytes:
                self._rotate()
            with open(self.path, "ab") as fh:
                fh.write(data)
            self.error = None
        except OSError as exc:
            self.error = f"cannot write {short_path(self.path)}: {exc.strerror or exc}"

    def _rotate(self) -> None:
        names = self.files()  # [.N, ..., .1, live]
        names[0].unlink(missing_ok=True)
        for older, newer in zip(names, names[1:]):  # .N-1 -> .N, ..., live -> .1
            if newer.exists():
                os.replace(newer, older)
        # the oldest file is gone: so are its entries (they are the oldest in memory)
        del self.entries[: min(self._in_file[0], len(self.entries))]
        self._in_file = self._in_file[1:] + [0]

    def listen(self, callback: Listener) -> Callable[[], None]:
        self._listeners.append(callback)
        return lambda: self._listeners.remove(callback) if callback in self._listeners else None

    # ------------------------------------------------------------------ views
    def current(self) -> list[LogEntry]:
        """This session's entries not acknowledged yet (oldest first)."""
        return [e for e in self.entries if not e.acked and e.session == self.session]

    def history(self) -> list[LogEntry]:
        return list(self.entries)

    def acknowledge(self) -> int:
        """Mark every current entry acknowledged (they stay in the history). Returns how many."""
        n = 0
        for e in self.entries:
            if not e.acked and e.session == self.session:
                e.acked = True
                n += 1
        return n

    def export(self, entries: Iterable[LogEntry] | None = None, path: str | os.PathLike | None = None) -> Path:
        """Write ``entries`` (default: all the log holds, every file) as CSV; returns the path.
        Raises OSError on failure."""
        rows = list(self.entries if entries is None else entries)
        if path is None:
            stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(self.clock()))
            path = self.export_dir / f"messages-{stamp}.csv"
            n = 1
            while Path(path).exists():
                n += 1
                path = self.export_dir / f"messages-{stamp}-{n}.csv"
        p = Path(path).expanduser()
        p.parent.mkdir(parents=True, exist_ok=True)
        with open(p, "w", encoding="utf-8", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["time", "kind", "code", "robot", "source", "current", "text"])
            for e in rows:
                w.writerow([
                    time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(e.time)),
                    e.kind,
                    "" if e.code is None else e.code,
                    "" if e.robot is None else e.robot,
                    e.source,
                    "yes" if (not e.acked and e.session == self.session) else "no",
                    e.text,
                ])
        return p

    # ------------------------------------------------------------------ recording a store
    def attach(self, store) -> "MessageLog":
        """Record every controller message of ``store`` and every loss of its link."""
        self._unsubs.append(store.on_message(self.add_controller_message))
        self._unsubs.append(store.subscribe(lambda changed: self._link_changed(store, changed)))
        return self

    def detach(self) -> None:
        for u in self._unsubs:
            try:
                u()
            except Exception:
                pass
        self._unsubs.clear()

    def add_controller_message(self, msg) -> LogEntry:
        kind = msg.severity if msg.severity in KINDS else "info"
        return self.add(LogEntry(
            time=msg.time, kind=kind, text=msg.text or msg.source, code=msg.code,
            source=msg.source, command=msg.command or None, robot=msg.robot,
        ))

    def _link_changed(self, store, changed: set[str]) -> None:
        if "conn" not in changed and "conn_detail" not in changed:
            return
        if getattr(store, "_closing", False):
            return  # our own shutdown is not a lost link
        s = store.state
        conn = getattr(s.conn, "value", str(s.conn))
        if conn == "connected":
            if self._lost_logged:
                self.add(LogEntry(self.clock(), "link", _t("msglog.restored", target=s.target), source="pendant"))
            self._was_live, self._lost_logged = True, False
        elif conn == "lost" and not self._lost_logged:
            # one entry per outage (the retry loop reports every failed attempt)
            key = "msglog.lost" if self._was_live else "msglog.failed"
            detail = s.conn_detail or "?"
            if key == "msglog.failed" and s.target and s.target in detail:
                text = detail[:1].upper() + detail[1:]  # the client already said "cannot connect to <target>: ..."
            else:
                text = _t(key, target=s.target, detail=detail)
            self.add(LogEntry(self.clock(), "link", text, source="pendant"))
            self._lost_logged = True


def _t(key: str, **kw) -> str:
    from .i18n import t

    return t(key, **kw)


def register_strings() -> None:
    from . import i18n

    for k, v in STRINGS.items():
        i18n.STRINGS.setdefault(k, v)


STRINGS: dict[str, tuple[str, str]] = {
    "msglog.lost": ("Link to {target} lost: {detail}", "与 {target} 的连接断开：{detail}"),
    "msglog.failed": ("Cannot connect to {target}: {detail}", "无法连接 {target}：{detail}"),
    "msglog.restored": ("Link to {target} restored", "与 {target} 的连接已恢复"),
}
register_strings()

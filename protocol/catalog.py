"""The command catalog: every command word of the spec, as data (``catalog.json``).

Look-ups by code and by name. Code elsewhere refers to commands by name through this module
(``CATALOG.code("SERVO_STATUS_SET")``), never by scattered hex literals.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from typing import Any, Iterator

from .frames import ProtocolError


class UnknownCommand(ProtocolError, KeyError):
    def __str__(self) -> str:  # KeyError quotes its message; we want it plain
        return str(self.args[0]) if self.args else "unknown command"


@dataclass(frozen=True)
class Command:
    code: int
    name: str
    area: str = ""
    zh: str = ""
    en: str = ""
    #: "to_controller", "to_pendant" or "both"
    direction: str = "both"
    #: "set", "inquire", "respond", "action" or "push"
    kind: str = "action"
    #: The word the controller answers with (None: no reply).
    reply: int | None = None
    #: Extra reply words of a multi-frame reply, in order (e.g. 0x5534, 0x5535 after 0x5533).
    reply_more: tuple[int, ...] = ()
    #: Unused; kept so older code that passes it still works. Models live in ``protocol.models.MODELS``.
    model: str | None = None
    aliases: tuple[str, ...] = field(default=())
    #: For a SET: the word the controller pushes when the state changes (usually its xx03 RESPOND).
    #: A SET gets no direct reply; clients that want confirmation wait for this word.
    respond: int | None = None
    #: The spec's section / appendix group (Chinese), for display and search.
    section: str = ""
    #: "spec" (the vendor's specification lists the word) or "notes" (only real traffic shows it; docs/protocol.md).
    source: str = "spec"

    @property
    def hex(self) -> str:
        return f"0x{self.code:04X}"

    @property
    def answer(self) -> int | None:
        """The word that answers this one: the direct reply, else (for a SET) the pushed RESPOND."""
        return self.reply if self.reply is not None else self.respond

    @property
    def model_cls(self) -> type | None:
        """The payload model class from ``protocol.models.MODELS``, if a colleague has written one."""
        try:
            from . import models
        except ImportError:
            return None
        table = getattr(models, "MODELS", None)
        return table.get(self.code) if isinstance(table, dict) else None

    def describe(self, language: str = "en") -> str:
        if language.startswith("zh"):
            return self.zh or self.en
        return self.en or self.zh


class Catalog:
    def __init__(self, commands: list[Command]):
        self._by_code: dict[int, Command] = {}
        self._by_name: dict[str, Command] = {}
        for cmd in commands:
            if cmd.code in self._by_code:
                raise ValueError(f"duplicate command code {cmd.hex}")
            self._by_code[cmd.code] = cmd
            for name in (cmd.name, *cmd.aliases):
                key = name.upper()
                if key in self._by_name and self._by_name[key].code != cmd.code:
                    raise ValueError(f"duplicate command name {name}")
                self._by_name[key] = cmd

    def __len__(self) -> int:
        return len(self._by_code)

    def __iter__(self) -> Iterator[Command]:
        return iter(sorted(self._by_code.values(), key=lambda c: c.code))

    def __contains__(self, item: int | str) -> bool:
        return self.find(item) is not None

    def get(self, code: int) -> Command | None:
        return self._by_code.get(code)

    def by_code(self, code: int) -> Command | None:
        return self._by_code.get(code)

    def by_name(self, name: str) -> Command | None:
        return self._by_name.get(name.upper())

    def find(self, item: int | str) -> Command | None:
        if isinstance(item, int):
            return self._by_code.get(item)
        text = item.strip()
        if text.lower().startswith("0x"):
            try:
                return self._by_code.get(int(text, 16))
            except ValueError:
                return None
        return self._by_name.get(text.upper())

    def resolve(self, item: int | str) -> Command:
        cmd = self.find(item)
        if cmd is None:
            raise UnknownCommand(f"unknown command {item!r}" if not isinstance(item, int) else f"unknown command 0x{item:04X}")
        return cmd

    def code(self, item: int | str) -> int:
        """The code for a name (or hex text, or int). Unknown ints pass through: the wire allows them."""
        if isinstance(item, int):
            return item
        return self.resolve(item).code

    def name(self, code: int) -> str:
        cmd = self._by_code.get(code)
        return cmd.name if cmd else f"UNKNOWN_{code:04X}"

    def search(self, query: str) -> list[Command]:
        """Commands matching a code (``0x2001``, ``2001``), a name, or a word of a description."""
        q = query.strip()
        exact = self.find(q)
        if exact is None and len(q) == 4:
            try:
                exact = self._by_code.get(int(q, 16))
            except ValueError:
                exact = None
        if exact is not None:
            return [exact]
        if not q:
            return []
        ql = q.lower()
        words = ql.split()
        return [c for c in self if all(w in self._haystack[c.code] for w in words)]

    def by_area(self, area: str) -> list[Command]:
        a = area.lower()
        return [c for c in self if c.area == a]

    def areas(self) -> list[str]:
        return sorted({c.area for c in self._by_code.values()})

    @cached_property
    def _haystack(self) -> dict[int, str]:
        # One lower-cased text per command so a search is a substring test per entry.
        return {
            c.code: "\n".join((c.hex.lower(), c.name.lower(), c.en.lower(), c.zh, c.area, c.section, *(a.lower() for a in c.aliases)))
            for c in self._by_code.values()
        }


def _code(value: Any) -> int | None:
    if value is None:
        return None
    return int(value, 16) if isinstance(value, str) else int(value)


def _load() -> Catalog:
    raw: list[dict[str, Any]] = json.loads(resources.files(__package__).joinpath("catalog.json").read_text("utf-8"))
    commands = []
    for row in raw:
        commands.append(
            Command(
                code=_code(row["code"]),
                name=row["name"],
                area=row.get("area", ""),
                zh=row.get("zh", ""),
                en=row.get("en", ""),
                direction=row.get("direction", "both"),
                kind=row.get("kind", "action"),
                reply=_code(row.get("reply")),
                reply_more=tuple(_code(x) for x in row.get("reply_more", ())),
                model=row.get("model"),
                aliases=tuple(row.get("aliases", ())),
                respond=_code(row.get("respond")),
                section=row.get("section", ""),
                source=row.get("source", "spec"),
            )
        )
    return Catalog(commands)


CATALOG = _load()

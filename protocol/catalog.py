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
    #: Dotted name of the payload model in ``protocol.models``, if any.
    model: str | None = None
    aliases: tuple[str, ...] = field(default=())

    @property
    def hex(self) -> str:
        return f"0x{self.code:04X}"

    @property
    def model_cls(self):
        if not self.model:
            return None
        from . import models

        return getattr(models, self.model, None)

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
        ql = q.lower()
        return [
            c
            for c in self
            if ql in c.name.lower()
            or ql in c.en.lower()
            or ql in c.zh
            or ql in c.area.lower()
            or any(ql in a.lower() for a in c.aliases)
        ]


def _load() -> Catalog:
    raw: list[dict[str, Any]] = json.loads(resources.files(__package__).joinpath("catalog.json").read_text("utf-8"))
    commands = []
    for row in raw:
        commands.append(
            Command(
                code=int(row["code"], 16) if isinstance(row["code"], str) else row["code"],
                name=row["name"],
                area=row.get("area", ""),
                zh=row.get("zh", ""),
                en=row.get("en", ""),
                direction=row.get("direction", "both"),
                kind=row.get("kind", "action"),
                reply=(int(row["reply"], 16) if isinstance(row.get("reply"), str) else row.get("reply")),
                reply_more=tuple(int(x, 16) if isinstance(x, str) else x for x in row.get("reply_more", ())),
                model=row.get("model"),
                aliases=tuple(row.get("aliases", ())),
            )
        )
    return Catalog(commands)


CATALOG = _load()

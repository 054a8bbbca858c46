"""What a payload model's fields are, for anything that edits them (the pendant's forms, a CLI).

``describe(ModelClass)`` walks a model (nested models flattened to dotted paths, as
``PayloadError.fields`` names them) and returns one :class:`FieldDesc` per editable field: its
kind, whether it is required, its default, the range or choices its validators enforce (read from
``base.RULES``, never restated), and its words: label (en/zh), unit and value names, from the
glossary ``protocol/fields.json`` (data: keyed by wire field name, ``Model.field`` entries override).

Validation itself stays in the model: an editor builds a candidate dict and calls
``Model.strict(candidate)``; the ``PayloadError.problems`` it raises name the fields.
"""

from __future__ import annotations

import json
import types
import typing
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from .base import RULES

_GLOSSARY_PATH = Path(__file__).resolve().parent.parent / "fields.json"


@dataclass(frozen=True)
class FieldDesc:
    path: str  # dotted wire name ("tool.x")
    kind: str  # "int" | "float" | "bool" | "str" | "floats" | "other"
    required: bool
    default: Any
    en: str
    zh: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    choices: tuple[Any, ...] | None = None
    #: Words for values (enums): value -> (en, zh)
    names: dict[Any, tuple[str, str]] = field(default_factory=dict)
    #: Never edited by the operator (selectors such as robot or toolNum: the page sets them)
    fixed: bool = False

    def label(self, lang: str = "en") -> str:
        return self.zh if lang == "zh" and self.zh else self.en

    def value_name(self, value: Any, lang: str = "en") -> str | None:
        pair = self.names.get(value)
        if pair is None:
            return None
        return pair[1] if lang == "zh" and pair[1] else pair[0]

    def rule(self) -> str:
        """The allowed values in a few characters: ``1..100``, ``>= 0``, ``0/1/2``."""
        if self.choices is not None:
            return "/".join(str(c) for c in self.choices)
        if self.lo is not None and self.hi is not None:
            return f"{_num(self.lo)}..{_num(self.hi)}"
        if self.lo is not None:
            return f">= {_num(self.lo)}"
        if self.hi is not None:
            return f"<= {_num(self.hi)}"
        return ""


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else str(v)


@lru_cache(maxsize=1)
def glossary() -> dict[str, dict[str, Any]]:
    with open(_GLOSSARY_PATH, encoding="utf-8") as f:
        data = json.load(f)
    return {k: v for k, v in data.items() if not k.startswith("_")}


def _base_kind(annotation: Any) -> tuple[str, type[BaseModel] | None]:
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _base_kind(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        return _base_kind(args[0]) if len(args) == 1 else ("other", None)
    if origin is list:
        (item,) = typing.get_args(annotation) or (Any,)
        kind, _ = _base_kind(item)
        return ("floats" if kind in ("float", "int") else "other"), None
    if isinstance(annotation, type):
        if issubclass(annotation, BaseModel):
            return "model", annotation
        if annotation is bool:
            return "bool", None
        if annotation is int:
            return "int", None
        if annotation is float:
            return "float", None
        if annotation is str:
            return "str", None
    return "other", None


def _rules(info: FieldInfo) -> dict[str, Any]:
    found: dict[str, Any] = {}
    for meta in info.metadata:
        try:
            rule = RULES.get(meta)
        except TypeError:  # unhashable metadata is no rule of ours
            rule = None
        if rule:
            found.update(rule)
    return found


def _words(model: type[BaseModel], name: str, path: str) -> dict[str, Any]:
    g = glossary()
    words: dict[str, Any] = dict(g.get(name, {}))
    words.update(g.get(f"{model.__name__}.{name}", {}))
    words.update(g.get(f"{model.__name__}.{path}", {}) if path != name else {})
    return words


def _value_names(raw: dict[str, Any] | None) -> dict[Any, tuple[str, str]]:
    names: dict[Any, tuple[str, str]] = {}
    for key, pair in (raw or {}).items():
        value: Any = key
        try:
            value = int(key)
        except ValueError:
            pass
        en, zh = (pair + [""])[:2] if isinstance(pair, list) else (str(pair), "")
        names[value] = (en, zh)
    return names


def describe(model: type[BaseModel], fixed: tuple[str, ...] = (), _prefix: str = "") -> list[FieldDesc]:
    """The editable fields of ``model`` in declaration order (nested models flattened).

    ``fixed`` names fields (dotted) the operator does not edit: the page fills them in.
    """
    out: list[FieldDesc] = []
    for name, info in model.model_fields.items():
        path = f"{_prefix}{info.alias or name}"
        kind, sub = _base_kind(info.annotation)
        if kind == "model" and sub is not None:
            out.extend(describe(sub, fixed, _prefix=f"{path}."))
            continue
        rules = _rules(info)
        words = _words(model, name, path)
        default = None if info.is_required() else info.get_default(call_default_factory=True)
        out.append(
            FieldDesc(
                path=path,
                kind=kind,
                required=info.is_required(),
                default=default,
                en=words.get("en", name),
                zh=words.get("zh", ""),
                unit=words.get("unit", ""),
                lo=rules.get("lo"),
                hi=rules.get("hi"),
                choices=rules.get("choices"),
                names=_value_names(words.get("values")),
                fixed=path in fixed,
            )
        )
    return out


def get_path(data: dict[str, Any], path: str, default: Any = None) -> Any:
    """``get_path({"tool": {"x": 1}}, "tool.x")`` -> 1."""
    cur: Any = data
    for part in path.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return default
        cur = cur[part]
    return cur


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    parts = path.split(".")
    cur = data
    for part in parts[:-1]:
        nxt = cur.get(part)
        if not isinstance(nxt, dict):
            nxt = cur[part] = {}
        cur = nxt
    cur[parts[-1]] = value


__all__ = ["FieldDesc", "describe", "get_path", "glossary", "set_path"]

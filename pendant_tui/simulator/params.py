"""The parameter store: every catalog word without a handler of its own.

- A SET word stores its payload (validated against ``protocol.models`` where a model exists; an
  invalid payload changes nothing and pushes an error message naming the field), then pushes the
  group's RESPOND word with the stored value, as real controllers do for every state change.
- An INQUIRE word answers (reply word = inquiry + 1) with what is stored, or with a realistic
  default taken from the spec's example JSON (``defaults.json``, made by ``tools/gen_sim_defaults.py``).
- Entries are keyed by *selector* fields (robot, AxisNum, toolNum, userNum...): a SET for tool 2
  does not overwrite tool 3, and an INQUIRE for tool 3 finds tool 3.
"""

from __future__ import annotations

import copy
import json
import logging
from importlib import resources
from typing import TYPE_CHECKING, Any

from protocol.catalog import CATALOG

if TYPE_CHECKING:  # pragma: no cover
    from .registry import Request
    from .server import Simulator

log = logging.getLogger("pendant.sim.params")

#: Fields that pick *which* parameter set a payload is about (not part of the value itself).
SELECTORS = (
    "robot", "AxisNum", "axisNum", "axis", "toolNum", "userNum", "visionNum", "servoNum", "workPieceNum",
    "calNum", "pointNum", "port", "num", "palletNum", "weldNum", "station", "jobname", "jobName", "varname",
    "varName", "inquire", "name", "index", "group", "craftNum", "laserNum", "sprayNum", "polishNum",
)


def _load_defaults() -> dict[int, Any]:
    try:
        text = resources.files(__package__).joinpath("defaults.json").read_text("utf-8")
    except FileNotFoundError:
        return {}
    raw = json.loads(text)
    out: dict[int, Any] = {}
    for key, value in raw.get("examples", raw).items():
        try:
            out[int(key, 16)] = value
        except (TypeError, ValueError):
            continue
    return out


DEFAULTS = _load_defaults()


def kind_of(code: int) -> str:
    """"inquire", "set", "respond", "push" or "action" (the catalog's kind, else guessed from the name)."""
    entry = CATALOG.get(code)
    if entry is not None and entry.kind in ("set", "inquire", "respond", "push"):
        return entry.kind
    name = entry.name if entry else ""
    if "INQUIR" in name:
        return "inquire"
    if "RESPOND" in name or name.endswith("_RESPON"):
        return "respond"
    if name.endswith("_SET") or "_SET_" in name or name.endswith("_SWITCH"):
        return "set"
    return "action"


def respond_word(code: int) -> int | None:
    from .server import respond_word as rw

    return rw(code)


def _norm(v: Any) -> str:
    if isinstance(v, float) and v.is_integer():
        v = int(v)
    return str(v)


def selectors_of(payload: Any) -> dict[str, str]:
    """Selector fields of a payload, from the top level and one level of nesting (``Joint.AxisNum``)."""
    out: dict[str, str] = {}
    if not isinstance(payload, dict):
        return out
    for k, v in payload.items():
        if k in SELECTORS and isinstance(v, (int, float, str)) and not isinstance(v, bool):
            out[k] = _norm(v)
    for v in payload.values():
        if isinstance(v, dict):
            for k2, v2 in v.items():
                if k2 in SELECTORS and k2 not in out and isinstance(v2, (int, float, str)) and not isinstance(v2, bool):
                    out[k2] = _norm(v2)
    return out


def _overlay(doc: Any, sel: dict[str, str], query: dict) -> Any:
    """Put the query's selector values into a default document (where the document has them)."""
    if not isinstance(doc, dict):
        return doc
    for k, v in query.items():
        if k not in SELECTORS:
            continue
        if k in doc:
            if not isinstance(doc[k], (dict, list)):  # 0x2E19 "robot" is a list of robots, not a selector
                doc[k] = v
        elif k == "robot":
            doc[k] = v
        else:
            for sub in doc.values():
                if isinstance(sub, dict) and k in sub and not isinstance(sub[k], (dict, list)):
                    sub[k] = v
    return doc


class ParamStore:
    def __init__(self, sim: "Simulator"):
        self.sim = sim
        self.values: dict[int, list[Any]] = {}

    # persistence
    def load(self) -> None:
        data = self.sim.persist.load("params", {})
        if isinstance(data, dict):
            for k, v in data.items():
                try:
                    self.values[int(k, 16)] = v if isinstance(v, list) else [v]
                except ValueError:
                    continue

    def save(self) -> None:
        self.sim.persist.save("params", {f"0x{k:04X}": v for k, v in sorted(self.values.items())})

    # values
    def key_for(self, code: int) -> int:
        """Where a group's value lives: its RESPOND word, else the SET word itself."""
        if kind_of(code) == "respond":
            return code
        return respond_word(code) or code

    def put(self, code: int, payload: Any) -> None:
        """Store ``payload`` for the group of SET word ``code`` (replacing the same selectors)."""
        key = self.key_for(code)
        entries = self.values.setdefault(key, [])
        sel = selectors_of(payload)
        for i, e in enumerate(entries):
            if selectors_of(e) == sel:
                entries[i] = copy.deepcopy(payload)
                break
        else:
            entries.append(copy.deepcopy(payload))

    def find(self, code: int, query: Any = None) -> Any | None:
        """The stored value for a group (any word of it) matching the query's selectors, or None."""
        entries = self.values.get(self.key_for(code))
        if not entries:
            return None
        q = selectors_of(query)
        for e in reversed(entries):
            es = selectors_of(e)
            if all(es.get(k, v) == v for k, v in q.items()):
                return copy.deepcopy(e)
        return None

    def default(self, code: int, query: Any = None) -> Any:
        """The spec's example for the group's RESPOND (or SET) word, with the query's selectors filled in."""
        key = self.key_for(code)
        doc = None
        # the RESPOND example first, then the SET example (often the same shape), never the query's
        for c in (key, key - 2, key - 1, code):
            if c in DEFAULTS and (c == key or kind_of(c) in ("respond", "set")):
                doc = copy.deepcopy(DEFAULTS[c])
                break
        if doc is None:
            doc = {}
        if isinstance(query, dict):
            doc = _overlay(doc, selectors_of(query), query)
        return doc

    def get(self, code: int, query: Any = None) -> Any:
        found = self.find(code, query)
        return found if found is not None else self.default(code, query)

    # validation
    def validate(self, code: int, payload: Any) -> str | None:
        """None when valid, else a message naming the bad field."""
        from protocol import models

        cls = models.MODELS.get(code)
        if cls is None:
            return None
        if isinstance(payload, dict):
            # a controller reads the keys it knows: an extra one (often "robot") is no error
            known = _known_keys(cls)
            payload = {k: v for k, v in payload.items() if k in known}
        try:
            cls.strict(payload if payload is not None else {})
        except models.PayloadError as exc:
            return str(exc)
        return None

    # dispatch fallback
    def handle(self, req: "Request") -> None:
        sim = self.sim
        kind = kind_of(req.command)
        if kind == "inquire":
            word = respond_word(req.command)
            if word is None:
                log.debug("no reply word for %s", req.name)
                return
            sim.reply(req, word, self.get(req.command, req.payload))
            return
        if kind == "set":
            if req.payload is not None and not isinstance(req.payload, dict):
                sim.message("error", 1002, f"{req.name}: payload is not a JSON object", f"{req.name}：数据不是JSON对象")
                return
            problem = self.validate(req.command, req.payload)
            if problem is not None:
                sim.message("error", 1003, f"{req.name} refused, nothing changed: {problem}", f"{req.name}被拒绝，未作修改：{problem}", robot=sim.robot_of(req))
                return
            self.put(req.command, req.payload or {})
            self.save()
            word = respond_word(req.command)
            if word is not None:
                sim.push(word, self.get(req.command, req.payload))
            from .core import apply_param

            apply_param(sim, req.command)
            return
        entry = CATALOG.get(req.command)
        if entry is not None and entry.reply is not None:
            sim.reply(req, entry.reply, self.get(entry.reply, req.payload))
            return
        log.debug("ignoring %s (no handler, nothing to store)", req.name)


def _known_keys(cls) -> set[str]:
    """Field names and aliases of a payload model (top level)."""
    keys: set[str] = set()
    for name, field in cls.model_fields.items():
        keys.add(name)
        if field.alias:
            keys.add(field.alias)
        alias = field.validation_alias
        if isinstance(alias, str):
            keys.add(alias)
        elif alias is not None:
            keys.update(c for c in getattr(alias, "choices", ()) if isinstance(c, str))
    return keys

"""The parameter store: every catalog word without a handler of its own.

- A SET word stores its payload (validated against ``protocol.models`` where a model exists; an
  invalid payload changes nothing and pushes an error message naming the field), then pushes the
  group's RESPOND word with the stored value, as real controllers do for every state change.
- An INQUIRE word answers (reply word = inquiry + 1) with what is stored, or with a realistic
  default taken from the spec's example JSON (``defaults.json``, made by ``tools/gen_sim_defaults.py``).
- Entries are keyed by *selector* fields (robot, AxisNum, toolNum, userNum...): a SET for tool 2
  does not overwrite tool 3, and an INQUIRE for tool 3 finds tool 3.
- Every SET is checked before anything changes (``check``): no NaN/infinity anywhere; the payload
  model from ``protocol.models`` where one exists, else the *shape* of the spec's example (a number
  where the example has a number, an object where it has an object...); selectors within what the
  controller has (robots, axes, tools 0-9, users 0-9) and at most ``MAX_ENTRIES`` entries per word.
  Stored entries are checked the same way when the state is loaded: a bad one is reported (logged,
  and kept in ``problems``) and dropped, so its default is served instead.
- Persistence is incremental: each ``put`` appends one JSON line to ``params.journal`` (so an
  acknowledged SET survives even a kill), and ``params.json`` is rewritten (compacted) at most every
  ``COMPACT_DELAY`` seconds, on ``flush()`` and on stop, never once per SET.
"""

from __future__ import annotations

import asyncio
import copy
import json
import logging
import os
import time
from importlib import resources
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from protocol.catalog import CATALOG
from protocol.models.base import non_finite_field

from .state import MAX_TOOLS, MAX_USERS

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


#: Most entries one word keeps (selector combinations): 4 robots x 13 axes fit; a flood does not.
MAX_ENTRIES = 128
#: Longest text selector (a job, variable or device name).
MAX_SELECTOR_TEXT = 64
#: Seconds between a change and the rewrite of params.json (the journal has it meanwhile).
COMPACT_DELAY = 1.0
#: Journal lines after which params.json is rewritten at once.
COMPACT_LINES = 2000
JOURNAL = "params.journal"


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


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float))  # bool too: controllers send 0/1 and false/true alike


_ANY = object()


def _alike(values: list[Any]) -> Any:
    """One shape standing for every item of a list (or value of a map) in an example, else _ANY."""
    if values and all(_is_num(v) for v in values):
        return 0.0
    if values and all(isinstance(v, dict) for v in values):
        merged: dict[str, Any] = {}
        for v in values:
            for k, x in v.items():
                merged.setdefault(k, x)
        return merged
    if values and all(isinstance(v, str) for v in values):
        return ""
    if values and all(isinstance(v, list) for v in values):
        return values[0]
    return _ANY


def shape_problem(example: Any, value: Any, path: str = "") -> str | None:
    """Where ``value`` does not have the shape of the spec's ``example``, in words; None when it fits.

    Only the kinds are checked (number, text, list, object), not ranges or which keys are present.
    Keys the example does not show are free at the top level (a controller ignores what it does not
    know); inside a nested object whose example values are all alike (``Link.axis1..6``, a map of
    numbers) a new key must look like them.
    """
    where = path or "payload"
    if example is None or example is _ANY:
        return None
    if isinstance(example, dict):
        if isinstance(value, list) and value and all(isinstance(x, dict) for x in value):
            # the spec writes some objects as a list of one-key objects (DH Link: [{"axis1": {...}}, ...])
            for i, item in enumerate(value):
                problem = shape_problem(example, item, f"{path}.{i}" if path else str(i))
                if problem:
                    return problem
            return None
        if not isinstance(value, dict):
            return f"{where}: must be an object"
        common = _alike(list(example.values())) if path else _ANY
        for k, v in value.items():
            sub = example.get(k, common)
            problem = shape_problem(sub, v, f"{path}.{k}" if path else str(k))
            if problem:
                return problem
        return None
    if isinstance(example, list):
        if not isinstance(value, list):
            return f"{where}: must be a list"
        item = _alike(example) if example else _ANY
        for i, v in enumerate(value):
            problem = shape_problem(item, v, f"{path}.{i}" if path else str(i))
            if problem:
                return problem
        return None
    if _is_num(example):
        return None if _is_num(value) else f"{where}: must be a number"
    if isinstance(example, str):
        return None if isinstance(value, (str, int, float)) else f"{where}: must be text"
    return None


def _set_words() -> dict[int, list[int]]:
    """Storage key -> the SET words stored under it (to check stored entries against)."""
    out: dict[int, list[int]] = {}
    for entry in CATALOG:
        if kind_of(entry.code) == "set":
            rw = respond_word(entry.code)
            key = entry.code if kind_of(entry.code) == "respond" else (rw or entry.code)
            out.setdefault(key, []).append(entry.code)
    return out


class ParamStore:
    def __init__(self, sim: "Simulator"):
        self.sim = sim
        self.values: dict[int, list[Any]] = {}
        #: what was wrong with the stored state at load (each also logged as a warning)
        self.problems: list[str] = []
        self._sets: dict[int, list[int]] | None = None
        self._count = 0  # entries the files on disk account for (journal included)
        self._journal_lines = 0
        self._compact_at: float | None = None
        self._timer: asyncio.TimerHandle | None = None
        self._sels: dict[int, tuple[Any, dict[str, str]]] = {}

    # persistence
    @property
    def journal_path(self):
        return self.sim.persist.root / JOURNAL

    def load(self) -> None:
        """params.json, then the journal; every entry is checked, a bad one reported and dropped."""
        data = self.sim.persist.load("params", {})
        dropped = False
        if not isinstance(data, dict):
            self._report(f"params.json: not a JSON object, ignored")
            data, dropped = {}, True
        for k, v in data.items():
            try:
                key = int(k, 16)
            except (TypeError, ValueError):
                self._report(f"params.json: {k!r} is not a command word, ignored")
                dropped = True
                continue
            for entry in v if isinstance(v, list) else [v]:
                dropped |= not self._load_entry(key, entry, "params.json")
        journal = self._read_journal()
        for n, (key, entry) in enumerate(journal, 1):
            dropped |= not self._load_entry(key, entry, f"{JOURNAL} line {n}")
        self._count = self._entries()
        if dropped or journal or self.journal_path.exists():
            try:
                self.flush(force=True)  # the file on disk holds only what is served
            except OSError as exc:
                log.warning("could not rewrite params.json: %s", exc)

    def _read_journal(self) -> list[tuple[int, Any]]:
        try:
            text = self.journal_path.read_text("utf-8", errors="replace")
        except FileNotFoundError:
            return []
        except OSError as exc:
            self._report(f"{JOURNAL}: unreadable ({exc}), ignored")
            return []
        out = []
        lines = text.split("\n")
        for n, line in enumerate(lines, 1):
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
                out.append((int(rec["k"], 16), rec["v"]))
            except (ValueError, KeyError, TypeError):
                if n < len(lines) - 1 or text.endswith("\n"):
                    self._report(f"{JOURNAL} line {n}: not an entry, ignored")
                # else: the last line was cut short by a kill mid-write: it was never acknowledged
        return out

    def _load_entry(self, key: int, entry: Any, where: str) -> bool:
        problem = self._stored_problem(key, entry)
        if problem is not None:
            words = "/".join(f"{CATALOG.name(c)} (0x{c:04X})" for c in (self._sets or {}).get(key, [key]))
            self._report(f"{where}: a stored {words} entry is ignored, its default is served: {problem}")
            return False
        self._insert(key, entry)
        return True

    def _stored_problem(self, key: int, entry: Any) -> str | None:
        if not isinstance(entry, dict):
            return "not a JSON object"
        if self._sets is None:
            self._sets = _set_words()
        words = self._sets.get(key) or [key]
        problems = [self.check(code, entry, new_entry=False) for code in words]
        return None if any(p is None for p in problems) else problems[0]

    def _report(self, text: str) -> None:
        log.warning("simulator state: %s", text)
        self.problems.append(text)

    def _entries(self) -> int:
        return sum(len(v) for v in self.values.values())

    def save(self) -> None:
        """Make the store durable. Changes made through ``put`` are in the journal already, so this
        only schedules the rewrite of params.json; anything changed behind ``put``'s back (a factory
        reset clearing ``values``) is written at once."""
        if self._entries() != self._count:
            self.flush(force=True)
            return
        self._schedule()

    def flush(self, force: bool = False) -> None:
        """Rewrite params.json now and empty the journal (on stop, and when the journal is long)."""
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        self._compact_at = None
        written = self.sim.persist.file("params").exists()  # a new state dir gets the file at once
        if not force and written and not self._journal_lines and self._entries() == self._count:
            return
        self.sim.persist.save("params", {f"0x{k:04X}": v for k, v in sorted(self.values.items())})
        try:
            os.unlink(self.journal_path)
        except FileNotFoundError:
            pass
        self._journal_lines = 0
        self._count = self._entries()

    def _schedule(self) -> None:
        if not self._journal_lines:
            return
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:  # no loop (a script): nothing would run the timer
            self.flush()
            return
        if self._journal_lines >= COMPACT_LINES:
            self.flush()
            return
        now = time.monotonic()
        if self._compact_at is None:
            self._compact_at = now + COMPACT_DELAY  # a steady stream of SETs still compacts
        if self._timer is None:
            self._timer = loop.call_at(loop.time() + max(0.0, self._compact_at - now), self._compact_due)

    def _compact_due(self) -> None:
        self._timer = None
        try:
            self.flush()
        except OSError as exc:
            log.warning("could not write params.json: %s", exc)

    def _append(self, key: int, payload: Any) -> None:
        line = json.dumps({"k": f"0x{key:04X}", "v": payload}, ensure_ascii=False, sort_keys=True, allow_nan=False)
        # one write of one line, unbuffered: once it returns the kernel has it, a kill loses nothing
        fd = os.open(self.journal_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            os.write(fd, (line + "\n").encode("utf-8"))
        finally:
            os.close(fd)
        self._journal_lines += 1

    # values
    def key_for(self, code: int) -> int:
        """Where a group's value lives: its RESPOND word, else the SET word itself."""
        if kind_of(code) == "respond":
            return code
        return respond_word(code) or code

    def put(self, code: int, payload: Any) -> None:
        """Store ``payload`` for the group of SET word ``code`` (replacing the same selectors) and
        append it to the journal. Raises ValueError for NaN/infinity (never written) and for a new
        entry past ``MAX_ENTRIES`` (``check`` refuses both before a handler gets this far)."""
        bad = non_finite_field(payload)
        if bad is not None:
            raise ValueError(f"{bad}: must be a finite number")
        key = self.key_for(code)
        if len(self.values.get(key, ())) >= MAX_ENTRIES and not self._has(key, payload):
            raise ValueError(f"{CATALOG.name(code)}: at most {MAX_ENTRIES} entries")
        self._insert(key, payload)
        try:
            self._append(key, payload)
        except OSError as exc:
            log.warning("could not write %s: %s", self.journal_path, exc)
            return
        self._count = self._entries()

    def _has(self, key: int, payload: Any) -> bool:
        sel = selectors_of(payload)
        return any(self._sel(e) == sel for e in self.values.get(key, ()))

    def _sel(self, entry: Any) -> dict[str, str]:
        """``selectors_of(entry)``, remembered per stored entry (a full word is scanned per SET)."""
        hit = self._sels.get(id(entry))
        if hit is not None and hit[0] is entry:
            return hit[1]
        if len(self._sels) > 4 * MAX_ENTRIES + 4 * len(self.values):  # entries dropped behind our back
            self._sels.clear()
        sel = selectors_of(entry)
        self._sels[id(entry)] = (entry, sel)
        return sel

    def _insert(self, key: int, payload: Any) -> None:
        entries = self.values.setdefault(key, [])
        sel = selectors_of(payload)
        for i, e in enumerate(entries):
            if self._sel(e) == sel:
                self._sels.pop(id(e), None)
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
            es = self._sel(e)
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
    def check(self, code: int, payload: Any, *, new_entry: bool = True) -> str | None:
        """Everything a SET must pass before anything changes: None, or what is wrong, naming the field.

        No NaN/infinity; the word's model (or its spec example's shape); selectors in range; and,
        for a selector combination not stored yet (``new_entry``), room under ``MAX_ENTRIES``."""
        from .registry import HANDLERS

        bad = non_finite_field(payload)
        if bad is not None:
            return f"{bad}: must be a finite number (not NaN or infinity)"
        if code in HANDLERS:
            # a handler refuses ranges, states and forms in its own words and codes (and calls this
            # before it changes anything when it stores the payload, as core's DH handler does):
            # here only the types its model says; no model, no check here
            from protocol import models

            return self.validate(code, payload, types_only=True) if code in models.MODELS else None
        problem = self.validate(code, payload)
        if problem is not None:
            return problem
        problem = self._selector_problem(payload)
        if problem is not None:
            return problem
        if new_entry:
            key = self.key_for(code)
            if len(self.values.get(key, ())) >= MAX_ENTRIES and not self._has(key, payload or {}):
                return f"the controller keeps at most {MAX_ENTRIES} sets of this parameter"
        return None

    def _selector_problem(self, payload: Any) -> str | None:
        """Selector values within what this controller has (a store keyed by them stays bounded)."""
        if not isinstance(payload, dict):
            return None
        robots = len(self.sim.robots)
        axes = max((r.all_axes for r in self.sim.robots.values()), default=6)
        ranges = {"robot": (0, robots), "toolNum": (0, MAX_TOOLS - 1), "userNum": (0, MAX_USERS - 1),
                  "AxisNum": (0, axes), "axisNum": (0, axes), "axis": (0, axes)}
        for k, v in _selector_items(payload):
            if isinstance(v, str):
                if len(v) > MAX_SELECTOR_TEXT:
                    return f"{k}: at most {MAX_SELECTOR_TEXT} characters"
                continue
            lo, hi = ranges.get(k, (0, 65535))
            if not (float(v).is_integer() and lo <= v <= hi):
                what = {"robot": f" (this controller has {robots} robot{'s' if robots > 1 else ''})",
                        "toolNum": " (tools 0-9)", "userNum": " (user frames 0-9)"}.get(k, "")
                return f"{k}: must be a whole number {lo}..{hi}{what}"
        return None

    def validate(self, code: int, payload: Any, *, types_only: bool = False) -> str | None:
        """The payload model's verdict (or, for a word without one, its spec example's shape):
        None when valid, else a message naming the bad field. ``types_only``: the model's lenient
        (inbound) reading, which checks types but not ranges."""
        from protocol import models

        cls = models.MODELS.get(code)
        if cls is None:
            example = DEFAULTS.get(code)
            if example is None:
                example = DEFAULTS.get(self.key_for(code))
            return shape_problem(example, payload if payload is not None else {})
        if isinstance(payload, dict):
            # a controller reads the keys it knows: an extra one (often "robot") is no error
            known = _known_keys(cls)
            payload = {k: v for k, v in payload.items() if k in known}
        try:
            if types_only:
                try:
                    cls.inbound(payload if payload is not None else {})
                except ValidationError as exc:
                    wrong = [e for e in exc.errors(include_url=False) if e.get("type") != "missing"]
                    if wrong:  # what is required is the handler's call, what is there must fit
                        raise models.PayloadError.from_validation_error(
                            ValidationError.from_exception_data(exc.title, wrong), cls.__name__) from None
            else:
                cls.strict(payload if payload is not None else {})
        except models.PayloadError as exc:
            return str(exc)
        return None

    def check_input(self, req: "Request") -> str | None:
        """The server's gate for every frame, before any handler: NaN/infinity are refused for every
        word (they are not JSON and would be echoed back), and a SET gets ``check`` in full."""
        payload = req.payload
        if isinstance(payload, (bytes, bytearray)):
            return None  # not JSON: the handler (or the store) says so in its own words
        bad = non_finite_field(payload)
        if bad is not None:
            return f"{bad}: must be a finite number (not NaN or infinity)"
        if kind_of(req.command) == "set" and (payload is None or isinstance(payload, dict)):
            from .registry import HANDLERS

            if req.command not in HANDLERS:  # a handler checks its own input, in its own words
                return self.check(req.command, payload)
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
            # checked by check_input before dispatch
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


def _selector_items(payload: dict):
    """(field, value) of the selectors of a payload, as sent (see ``selectors_of``)."""
    for k, v in payload.items():
        if k in SELECTORS and isinstance(v, (int, float, str)) and not isinstance(v, bool):
            yield k, v
    for v in payload.values():
        if isinstance(v, dict):
            for k2, v2 in v.items():
                if k2 in SELECTORS and k2 not in payload and isinstance(v2, (int, float, str)) and not isinstance(v2, bool):
                    yield k2, v2
